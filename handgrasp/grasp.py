"""Two-finger pinch geometry: contacts, frames, contact force/wrench sets and the grasp map.

Paper nouns (IJRR section 2.1; T-RO section II-A): a ball of radius r (6 cm diameter) pinched by the
**index** finger on top and the **thumb** at the bottom; each finger's **feasible object force set**
(FOFS, here ``S3 = FFS ∩ friction pyramid``); the **soft-finger contact** set
``S4 = {(f, m) : f in S3, |m| <= mu_rot (n . f)}`` with ``mu_rot = mu / torsion_ratio``; the
**object wrench set** ``W = G S4`` of each finger; the **grasp wrench set** ``GWS = W_index ⊕ W_thumb``.

Units: torques are scaled by ``lambda = 1 / r`` so that every wrench coordinate is in N; the
torsion m in contact coordinates is already scaled (physical torsion / r), and ``mu_rot`` is
dimensionless in that scaled space (book § methods-torsion).

Contact coordinates of a finger: ``c = (f_x, f_y, f_z, m)`` with f in its contact frame
(x = inward normal, y, z = proximal). Frames (finger -> object): index x->-Z, y->+Y, z->+X at
``(0, 0, +r)``; thumb x->+Z, y->+Y, z->+X at ``(0, 0, -r)``. (The thumb map is a reflection; by the
invariances of book § methods-invariances only "x = inward normal" matters.)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection

from . import config
from .errors import ParameterError
from .forceset import ForceSet
from .friction import FrictionPyramid, friction_pyramid
from .settings import GraspModel, resolve_model

__all__ = ["Contact", "pinch_contacts", "grasp_map", "contact_force_set", "contact_hull",
           "soft_contact_vertices", "finger_contact_vertices", "contact_sets", "fofs_sum", "resists_wrench",
           "external_wrench_test", "NORMAL"]

#: The inward normal in every contact frame.
NORMAL = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class Contact:
    """A contact on the ball.

    Attributes
    ----------
    name : str
    position : (3,) array
        Contact point d in the object frame (m).
    normal : (3,) array
        Inward unit normal n in the object frame.
    rotation : (3, 3) array
        Contact frame -> object frame (columns: images of the contact x, y, z axes).
    """

    name: str
    position: np.ndarray
    normal: np.ndarray
    rotation: np.ndarray


def pinch_contacts(ball_radius: float | None = None) -> tuple[Contact, Contact]:
    """Index and thumb contacts of the antipodal pinch.

    Parameters
    ----------
    ball_radius : float or None
        r (m); ``None`` = the paper scenario's (``params/paper.yaml``).

    Returns
    -------
    (Contact, Contact)
        index, thumb.
    """
    r = float(config.PAPER["ball_radius"] if ball_radius is None else ball_radius)
    ex, ey, ez = np.eye(3)
    index = Contact("index", r * ez, -ez, np.column_stack([-ez, ey, ex]))
    thumb = Contact("thumb", -r * ez, ez, np.column_stack([ez, ey, ex]))
    return index, thumb


def grasp_map(contact: Contact, ball_radius: float) -> np.ndarray:
    r"""6 x 4 map from soft-contact coordinates (f, m) to the scaled object wrench.

    ``G (f, m) = (Q f, lambda d x (Q f) + m n)`` with ``lambda = 1 / ball_radius``.

    Parameters
    ----------
    contact : Contact
    ball_radius : float
        r (m), the torque scale length.

    Returns
    -------
    (6, 4) array

    Notes
    -----
    With the contact rotation :math:`Q` (contact -> object frame), the contact point :math:`d`, the
    inward normal :math:`n` (object frame) and :math:`\lambda = 1 / r`,

    .. math::

        G \begin{pmatrix} f \\ m \end{pmatrix}
        = \begin{pmatrix} Q f \\ \lambda\, d \times (Q f) + m\, n \end{pmatrix},
        \qquad
        G = \begin{pmatrix} Q & 0 \\ \lambda [d]_\times Q & n \end{pmatrix}
        \in \mathbb{R}^{6 \times 4},

    where :math:`[d]_\times` is the cross-product matrix, :math:`[d]_\times x = d \times x`
    (book § methods-torsion).
    """
    Q, d, n = contact.rotation, contact.position, contact.normal
    skew = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    G = np.zeros((6, 4))
    G[:3, :3] = Q
    G[3:, :3] = skew @ Q / ball_radius
    G[3:, 3] = n
    return G


def contact_force_set(ffs_normals: npt.ArrayLike, ffs_offsets: npt.ArrayLike, interior_point: npt.ArrayLike,
                      pyramid: FrictionPyramid) -> np.ndarray:
    r"""Vertices of ``S3 = FFS ∩ pyramid`` (the FOFS) in the contact frame.

    Parameters
    ----------
    ffs_normals : (K, 3) array
        Unit normals of an H-representation of the FFS (redundant rows allowed).
    ffs_offsets : (K,) array
    interior_point : (3,) array
        A point strictly inside both the FFS and the pyramid, e.g. ``delta * NORMAL`` with
        ``0 < delta < MIV`` (the pyramid apex, the origin, is a vertex of S3).
    pyramid : FrictionPyramid

    Returns
    -------
    (V, 3) array
        Deduplicated vertices (N); the apex (origin) is among them.

    Notes
    -----
    With the FFS rows :math:`n_k \cdot f \le b_k` and the pyramid facets :math:`\nu_l \cdot f \le 0`
    (:func:`handgrasp.friction.friction_pyramid`),

    .. math::

        S_3 = \mathrm{FFS} \cap P_K
            = \{ f \in \mathbb{R}^3 : n_k \cdot f \le b_k \ \forall k,\
                 \nu_l \cdot f \le 0 \ \forall l \},

    whose vertices come from one 3-D halfspace intersection (book § fast-contact-set).
    """
    pyr_hs = np.hstack([pyramid.normals, np.zeros((len(pyramid.normals), 1))])
    return contact_hull(ffs_normals, ffs_offsets, interior_point, pyr_hs)[0]


def contact_hull(ffs_normals: npt.ArrayLike, ffs_offsets: npt.ArrayLike, interior_point: npt.ArrayLike,
                 pyramid_halfspaces: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """S3 = FFS ∩ pyramid: vertices and the boundary triangulation of their 3-D hull.

    Parameters
    ----------
    ffs_normals, ffs_offsets, interior_point :
        As in :func:`contact_force_set`.
    pyramid_halfspaces : (K, 4) array
        ``[pyramid.normals, 0]`` (Qhull halfspace rows ``a . f + 0 <= 0``).

    Returns
    -------
    vertices : (V, 3) array
        Deduplicated vertices (the same array :func:`contact_force_set` returns).
    triangles : (T, 3) int array
        Boundary triangles as indices into ``vertices``.
    normals : (T, 3) array
        Their unit outward normals.
    volume : float
        vol_3(S3).
    """
    hs = np.vstack([np.hstack([ffs_normals, -np.asarray(ffs_offsets)[:, None]]), pyramid_halfspaces])
    pts = HalfspaceIntersection(hs, np.asarray(interior_point, dtype=float)).intersections
    # Degenerate vertices (many planes through the apex) are reported once per dual facet; a 3-D
    # hull keeps one copy of each extreme point. Its triangulation is reused (indices remapped).
    hull = ConvexHull(pts)
    keep = hull.vertices
    idx = np.empty(len(pts), dtype=int)
    idx[keep] = np.arange(len(keep))
    return pts[keep], idx[hull.simplices], hull.equations[:, :3], float(hull.volume)


def soft_contact_vertices(s3_vertices: npt.ArrayLike, mu_rot: float) -> np.ndarray:
    r"""Vertices of the soft-finger contact set S4 in contact coordinates (f, m).

    For fixed f the torsion fibre is ``[-mu_rot n.f, +mu_rot n.f]``, linear in f, so the vertices
    of S4 lie over vertices of S3: ``(v, +mu_rot n.v)`` and ``(v, -mu_rot n.v)``; the apex
    (``n.v = 0``) is kept once.

    Parameters
    ----------
    s3_vertices : (V, 3) array
        Contact-frame forces (N).
    mu_rot : float
        Scaled torsional coefficient, ``mu / torsion_ratio``.

    Returns
    -------
    (V', 4) array

    Notes
    -----
    With the inward normal :math:`n = e_x` of the contact frame,

    .. math::

        S_4 = \{ (f, m) \in \mathbb{R}^4 : f \in S_3,\ |m| \le \mu_{\mathrm{rot}}\, n \cdot f \},
        \qquad \mu_{\mathrm{rot}} = \mu / \text{torsion\_ratio},

    and its vertices are among :math:`(v, \pm \mu_{\mathrm{rot}}\, n \cdot v)` for the vertices
    :math:`v` of :math:`S_3` (book § methods-torsion).
    """
    v = np.asarray(s3_vertices, dtype=float)
    fn = v @ NORMAL
    scale = max(np.max(np.abs(v)), 1e-300)
    apex = np.abs(fn) <= 1e-12 * scale
    top = np.hstack([v, (mu_rot * fn)[:, None]])
    bot = np.hstack([v[~apex], (-mu_rot * fn[~apex])[:, None]])
    return np.vstack([top, bot])


def finger_contact_vertices(fs: ForceSet, pyramid: FrictionPyramid, mu_rot: float) -> tuple[np.ndarray, np.ndarray]:
    r"""S3 vertices (V, 3) and S4 vertices (V', 4) of one finger (from the FFS H-representation).

    The interior point of the halfspace intersection is ``MIV/2`` along the normal
    ({ref}`fast-contact-set`).

    Notes
    -----
    .. math::

        S_3 = \mathrm{FFS} \cap P_K, \qquad
        S_4 = \{ (f, m) : f \in S_3,\ |m| \le \mu_{\mathrm{rot}}\, n \cdot f \},

    the halfspace intersection started from :math:`\tfrac12 \mathrm{MIV}\, n`, which lies strictly
    inside both the FFS and the pyramid.
    """
    s3 = contact_force_set(fs.normals, fs.offsets, 0.5 * fs.miv * NORMAL, pyramid)
    return s3, soft_contact_vertices(s3, mu_rot)


# --------------------------------------------------------------------------------------------
# two-finger wrench tests (IJRR Fig. 1c-e)

def contact_sets(index: ForceSet, thumb: ForceSet, grasp_model: GraspModel | None = None
                 ) -> dict[str, dict[str, np.ndarray]]:
    r"""Per-finger contact sets of the pinch of two force sets, in the object frame.

    Object frame: ball centre at the origin, index contact at (0, 0, +r), thumb at (0, 0, -r);
    index x (palmar) -> -Z, thumb x -> +Z, both z (proximal) -> +X, y -> +Y
    ({ref}`methods-frames` of the book).

    Parameters
    ----------
    index, thumb : ForceSet
        Finger force sets with the origin in their interior (MIV > 0).
    grasp_model : GraspModel or None
        Friction, torsion, pyramid and object radius (m); ``None``: the paper scenario's.

    Returns
    -------
    dict
        ``{"index": {...}, "thumb": {...}}``, each with ``ffs`` (V, 3) FFS vertices and ``fofs``
        (V', 3) vertices of FFS ∩ friction pyramid, both as object-frame forces (N);
        ``wrenches`` (V'', 6) vertices of the finger's object wrench set (forces N, torques
        scaled by 1/r, N); ``position`` (3,) contact point (m); ``normal`` (3,) inward normal.

    Notes
    -----
    For each finger :math:`i` with contact rotation :math:`Q_i` and grasp map :math:`G_i`
    (:func:`grasp_map`), the returned vertices are those of

    .. math::

        Q_i\, \mathrm{FFS}_i, \qquad Q_i\, S_{3,i}, \qquad W_i = G_i\, S_{4,i} \subset \mathbb{R}^6.
    """
    model = resolve_model(grasp_model)
    pyramid = friction_pyramid(model)
    mu_rot = model.mu / model.torsion_ratio
    out: dict[str, dict[str, np.ndarray]] = {}
    for fs, contact in zip((index, thumb), pinch_contacts(model.ball_radius)):
        s3, s4 = finger_contact_vertices(fs, pyramid, mu_rot)
        Q = contact.rotation
        out[contact.name] = {"ffs": fs.vertices @ Q.T, "fofs": s3 @ Q.T,
                             "wrenches": s4 @ grasp_map(contact, model.ball_radius).T,
                             "position": np.array(contact.position), "normal": np.array(contact.normal)}
    return out


def fofs_sum(sets: Mapping[str, Mapping[str, np.ndarray]]) -> np.ndarray:
    r"""Vertices of the Minkowski sum of the two FOFS: the force part of the GWS (IJRR Fig. 1d).

    Parameters
    ----------
    sets : dict
        As returned by :func:`contact_sets`.

    Returns
    -------
    (V, 3) array
        Object-frame forces (N): the extreme points of all pairwise vertex sums.

    Notes
    -----
    .. math::

        Q_1 S_{3,1} \oplus Q_2 S_{3,2}
        = \operatorname{conv} \{ a + b : a \in \operatorname{vert} Q_1 S_{3,1},\
                                          b \in \operatorname{vert} Q_2 S_{3,2} \}.
    """
    a, b = sets["index"]["fofs"], sets["thumb"]["fofs"]
    pts = (a[:, None, :] + b[None, :, :]).reshape(-1, 3)
    return pts[ConvexHull(pts).vertices]


def _wrench_lp(U: np.ndarray, V: np.ndarray, rhs_dir: npt.ArrayLike | None = None, rhs: np.ndarray | None = None,
               cost: npt.ArrayLike | None = None) -> tuple[Any, int, int]:
    """Solve ``U^T l + V^T m (+ t d) = rhs`` over convex weights l, m.

    Maximises t if ``rhs_dir`` is given, else minimises ``cost . (l, m)`` (zero cost: feasibility).
    """
    n1, n2 = len(U), len(V)
    extra = int(rhs_dir is not None)
    cols = [U.T, V.T]
    c = np.zeros(n1 + n2) if cost is None else np.asarray(cost, dtype=float)
    if rhs_dir is not None:
        cols.append(np.asarray(rhs_dir, float)[:, None])
        c = np.append(c, -1.0)  # maximise t
    A_eq = np.vstack([np.hstack(cols),
                      np.hstack([np.ones(n1), np.zeros(n2 + extra)]),
                      np.hstack([np.zeros(n1), np.ones(n2), np.zeros(extra)])])
    b_eq = np.concatenate([np.zeros(6) if rhs is None else rhs, [1.0, 1.0]])
    res = linprog(c, A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    return res, n1, n2


def resists_wrench(external: npt.ArrayLike, sets: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, Any]:
    r"""Can the pinch hold the ball against an external wrench? (IJRR Fig. 1e).

    The grasp is maintained iff ``-external`` lies in the GWS = W_index ⊕ W_thumb, i.e. iff convex
    weights over each finger's wrench-set vertices exist whose two wrenches sum to ``-external``.
    That is decided exactly by one linear program (HiGHS). Among the finger wrenches that balance
    the load it returns those with the least total normal force (the lightest squeeze), so the
    answer is unique in its objective and physically meaningful for a figure.

    Parameters
    ----------
    external : (6,) array_like
        External wrench on the ball, object frame: force (N) and torque / r (N).
    sets : dict
        The pinch's :func:`contact_sets`.

    Returns
    -------
    dict
        ``maintained`` (bool); ``external`` (6,); ``index_wrench``, ``thumb_wrench`` (6,) the
        finger wrenches of the lightest squeeze that holds the load (zeros when not maintained).

    Notes
    -----
    With the finger wrench-set vertices :math:`u_i` (index) and :math:`v_j` (thumb),

    .. math::

        \mathrm{GWS} = W_{\mathrm{index}} \oplus W_{\mathrm{thumb}}, \qquad
        \text{maintained} \iff -w_{\mathrm{ext}} \in \mathrm{GWS},

    decided by the LP

    .. math::

        \min_{\lambda, \kappa \ge 0} \sum_i \lambda_i\, n_1 \cdot u_i^f + \sum_j \kappa_j\, n_2 \cdot v_j^f
        \quad \text{s.t.} \quad
        \sum_i \lambda_i u_i + \sum_j \kappa_j v_j = -w_{\mathrm{ext}},\
        \sum_i \lambda_i = \sum_j \kappa_j = 1,

    with :math:`u^f, v^f` the force parts and :math:`n_1, n_2` the inward normals.
    """
    w = np.asarray(external, dtype=float).reshape(-1)
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise ParameterError(f"external wrench must be 6 finite numbers (force N, torque/r N), got {external!r}")
    U, V = sets["index"]["wrenches"], sets["thumb"]["wrenches"]
    # normal force of each vertex: its force along the contact's inward normal
    cost = np.concatenate([U[:, :3] @ sets["index"]["normal"], V[:, :3] @ sets["thumb"]["normal"]])
    res, n1, _ = _wrench_lp(U, V, rhs=-w, cost=cost)
    ok = res.status == 0
    lam = res.x if ok else np.zeros(len(U) + len(V))
    return {"maintained": bool(ok), "external": w,
            "index_wrench": lam[:n1] @ U, "thumb_wrench": lam[n1:] @ V}


def external_wrench_test(direction: npt.ArrayLike, sets: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, Any]:
    r"""Largest external load along ``direction`` that the pinch resists.

    Solves ``max t`` such that ``-t d`` is in the GWS (an exact LP over the finger wrench vertices).

    Parameters
    ----------
    direction : (6,) array_like
        External wrench direction d (object frame; normalised here).

    Returns
    -------
    dict
        ``max_load`` t* (N, along the unit d), ``direction`` (6,) unit d, ``index_wrench`` and
        ``thumb_wrench`` (6,) the finger wrenches at t*.

    Notes
    -----
    .. math::

        t^* = \max \{ t : -t\, \hat d \in W_{\mathrm{index}} \oplus W_{\mathrm{thumb}} \},
        \qquad \hat d = d / \lVert d \rVert.
    """
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (6,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise ParameterError(f"direction must be 6 finite numbers, not all zero, got {direction!r}")
    d = d / np.linalg.norm(d)
    U, V = sets["index"]["wrenches"], sets["thumb"]["wrenches"]
    res, n1, n2 = _wrench_lp(U, V, rhs_dir=d)
    if res.status != 0:
        raise RuntimeError(f"wrench LP failed unexpectedly: {res.message}")
    return {"max_load": float(res.x[-1]), "direction": d,
            "index_wrench": res.x[:n1] @ U, "thumb_wrench": res.x[n1:n1 + n2] @ V}
