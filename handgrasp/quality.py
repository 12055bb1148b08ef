"""Grasp quality of the two-finger pinch: the exact fast evaluation of the GWS metrics.

Paper nouns (IJRR section 2.1; T-RO eq. 2; NCM 2011): the **grasp wrench set** GWS (Minkowski sum
of the two fingers' object wrench sets), its **radius of the largest ball** r_ball (origin-centred,
the "weakest wrench"), its **characteristic length** CL = (6 V / pi^3)^(1/6) (radius of the 6-ball of
equal volume V), and the **grasp quality** GQ = r_ball + CL, all in N.

Method (book § fast-quality): each finger's wrench set lives in a 4-D subspace of R^6; the
two subspaces share a 2-D subspace V (normal force and torsion about the grasp axis). Writing each
finger's contact coordinates as c_i = Z_i x_i + Y_i y_i with G_1 Y_1 = G_2 Y_2 gives GWS = T Q with the
"fibre sum" Q = {(x_1, x_2, y_1 + y_2)}. Then

* the volume follows from Fubini and the 2-D mixed-area identity: only 2-D and 3-D hulls are needed;
* r_ball is the minimum of h_GWS(u) / |u| over a finite candidate set that contains every GWS facet
  normal (cases (a)-(d) of book § fast-inradius). Each candidate is a valid supporting direction, so the
  minimum is exact, and h_GWS is evaluated directly from the vertices.

No Qhull call above 3-D is made. ``method="reference"`` runs the slow 6-D oracle instead
(:mod:`handgrasp.reference`).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull

from . import reference
from ._fastpath import (
    AXIS_TOL,
    BEST_PER_CLASS,
    EMPTY_CONTACT_REASON,
    ENVELOPE_TOL,
    INTERIOR_RTOL,
    NOT_INTERIOR_REASON,
    RANK_REASON,
    SCALE_FLOOR,
    V_PART_RTOL,
    cross3,
    direction_class,
    gws_volume,
    pinch_constants,
    projection_maps,
    torsion_facets,
)
from .errors import ParameterError
from .forceset import ForceSet, numerical_rank
from .grasp import NORMAL, contact_hull, soft_contact_vertices
from .settings import GraspModel, resolve_model

__all__ = ["GraspQuality", "grasp_quality", "characteristic_length", "METHODS", "pinch_constants",
           "fast_metrics", "degeneracy"]

METHODS = ("fast", "reference")


@dataclass(frozen=True, eq=False)
class GraspQuality:
    """Result of :func:`grasp_quality`.

    Attributes
    ----------
    ball_radius : float
        r_ball (N): distance from the origin to the nearest GWS facet (0 if the origin is not
        interior or the case is degenerate). Not the object radius: see ``grasp_model.ball_radius``.
    characteristic_length : float
        CL = (6 V / pi^3)^(1/6) (N).
    value : float
        GQ = r_ball + CL (N).
    volume : float
        GWS volume V (N^6).
    weakest_direction : (6,) array or None
        Unit outward normal of the GWS facet attaining r_ball (object frame, scaled torques), or
        None when degenerate.
    degenerate : str or None
        None, or why r_ball = CL = 0 (or why the origin is not interior).
    method : str
        "fast" or "reference".
    qhull_options : str or None
        Reference path: the Qhull options finally used for the 6-D hull; None on the fast path
        (no hull above 3-D).
    grasp_model : GraspModel
        The grasp model used.
    """

    ball_radius: float
    characteristic_length: float
    value: float
    volume: float
    weakest_direction: np.ndarray | None
    degenerate: str | None
    method: str
    qhull_options: str | None
    grasp_model: GraspModel


def characteristic_length(volume: float) -> float:
    r"""Radius (N) of the 6-ball of volume ``volume`` (N^6): ``(6 V / pi^3)^(1/6)``.

    Notes
    -----
    A 6-ball of radius :math:`\rho` has volume :math:`\pi^3 \rho^6 / 6`, so (negative round-off
    clipped; book § methods-gws, § fast-steps)

    .. math::

        \mathrm{CL}(V) = \left( \frac{6 \max(V, 0)}{\pi^3} \right)^{1/6} .
    """
    return (6.0 * max(volume, 0.0) / math.pi ** 3) ** (1.0 / 6.0)


def degeneracy(index: ForceSet, thumb: ForceSet, grasp_model: GraspModel) -> str | None:
    r"""Reason string why the GWS metrics are zero by construction, or None.

    Notes
    -----
    The reasons, checked in this order (index before thumb), with :math:`\mu_{\mathrm{rot}} = \mu / t`
    and :math:`t` = ``torsion_ratio``:

    .. math::

        \mathrm{MIV}_{\mathrm{index}} = 0, \quad \mathrm{MIV}_{\mathrm{thumb}} = 0, \quad \mu = 0,
        \quad \mu_{\mathrm{rot}} = 0 \ (t = \infty) .

    A finger force set without the origin in its interior (``ForceSet.degenerate``, empty interior
    or MIV 0) puts the origin outside the interior of the GWS; without friction or without torsion
    the GWS is lower-dimensional (each :math:`W_i` is at most 3-D without torsion, so the GWS is at
    most 5-D; book § fast-limits). Then :math:`r_{\mathrm{ball}} = \mathrm{CL} = \mathrm{GQ} = 0`.
    """
    for name, fs in (("index", index), ("thumb", thumb)):
        if fs.degenerate is not None:
            if fs.interior_point is None:
                return f"{name} force set has empty interior ({fs.degenerate})"
            return f"origin on the boundary of the {name} force set (MIV = 0)"
    if grasp_model.mu == 0:
        return "mu = 0: no tangential force, GWS is lower-dimensional"
    if math.isinf(grasp_model.torsion_ratio):
        return "torsion_ratio = inf / zero torsion: GWS is 5-D"
    return None


def grasp_quality(index: ForceSet, thumb: ForceSet, grasp_model: GraspModel | None = None, *,
                  method: str = "fast") -> GraspQuality:
    r"""Grasp quality GQ = r_ball + CL of the two-finger pinch of a ball.

    Parameters
    ----------
    index, thumb : ForceSet
        Finger force sets in their contact frames (x = inward normal, z = proximal).
    grasp_model : GraspModel or None
        Friction ``mu``, ``torsion_ratio`` (``mu_rot = mu / torsion_ratio`` in the lambda-scaled
        wrench space), the pyramid's ``cone_sides`` and ``cone``, and the object's ``ball_radius``
        r (m; also the torque scale length, lambda = 1 / r); ``None``: the paper scenario's
        (:class:`handgrasp.settings.GraspModel`, validated when it is made).
    method : {"fast", "reference"}
        Exact fast path, or the slow 6-D Qhull oracle.

    Returns
    -------
    GraspQuality

    Raises
    ------
    ParameterError (a ValueError)
        A finger that is not a ForceSet, a grasp model that is not a GraspModel, or an unknown
        method (named in the message).

    Notes
    -----
    With the contact sets :math:`S_{3,i} = \mathrm{FFS}_i \cap P_K` (the K-sided friction pyramid),
    the soft-contact sets :math:`S_{4,i} = \{(f, m) : f \in S_{3,i},\ |m| \le \mu_{\mathrm{rot}}\, n
    \cdot f\}` with :math:`\mu_{\mathrm{rot}} = \mu / t` (:math:`t` = ``torsion_ratio``) and the grasp
    maps :math:`G_i` of the antipodal pinch (torques scaled by :math:`1 / r`), the result is
    (book § methods-gws, § fast-steps)

    .. math::

        \mathrm{GWS} = G_{\mathrm{index}} S_{4,\mathrm{index}} \oplus G_{\mathrm{thumb}} S_{4,\mathrm{thumb}}
        = \{ w : u_k \cdot w \le b_k \},\ \lVert u_k \rVert = 1,

        r_{\mathrm{ball}} = \min_k b_k , \qquad
        \mathrm{CL} = \left( \frac{6 V}{\pi^3} \right)^{1/6},\ V = \operatorname{vol}_6 \mathrm{GWS}, \qquad
        \mathrm{GQ} = r_{\mathrm{ball}} + \mathrm{CL} .

    ``weakest_direction`` is the :math:`u_k` attaining the minimum. If the minimum is not positive
    (at most :math:`10^{-12}` times the sum over both fingers of the largest wrench-vertex coordinate
    magnitude), the origin is not interior: :math:`r_{\mathrm{ball}} = 0` with a reason in
    ``degenerate``, while V, CL and GQ = CL are still reported. The cases of :func:`degeneracy`
    give all zeros.
    """
    check_forcesets(index, thumb)
    model = resolve_model(grasp_model)
    if not isinstance(method, str) or method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}, got {method!r}")
    reason = degeneracy(index, thumb, model)
    if reason is not None:
        return GraspQuality(0.0, 0.0, 0.0, 0.0, None, reason, method, None, model)
    if method == "reference":
        rb, vol, wd, opts, reason = reference.reference_metrics(index, thumb, model)
    else:
        rb, vol, wd, reason = fast_metrics(index, thumb, model)
        opts = None
    cl = characteristic_length(vol)
    return GraspQuality(rb, cl, rb + cl, vol, wd, reason, method, opts, model)


def check_forcesets(index: object, thumb: object) -> None:
    """Raise :class:`ParameterError` unless both fingers are :class:`handgrasp.ForceSet` objects."""
    for name, fs in (("index", index), ("thumb", thumb)):
        if not isinstance(fs, ForceSet):
            raise ParameterError(f"{name} must be a handgrasp.ForceSet, got {type(fs).__name__}")


# --------------------------------------------------------------------------------------------
# fast path internals

def _finger_facets(s3: np.ndarray, mu_rot: float, *, tri: np.ndarray | None = None,
                   normals: np.ndarray | None = None, vol3: float | None = None
                   ) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume and facet data of S4 from the 3-D hull of S3 (book § fast-contact-set, § fast-volume).

    ``tri`` (T, 3) indices into s3, ``normals`` (T, 3) unit outward normals and ``vol3`` of the
    boundary triangulation may be passed when already known (:func:`contact_hull`); otherwise the
    hull of s3 is built here.

    Returns vol_4(S4) (contact coordinates), unit facet normals eta (F, 4) and their 3-D measures
    vol3c (F,). Its padded twin is :func:`handgrasp.batch._finger_stage`.
    """
    if tri is None:
        hull = ConvexHull(s3)
        tri, normals, vol3 = hull.simplices, hull.equations[:, :3], hull.volume
    t0, t1, t2 = s3[tri[:, 0]], s3[tri[:, 1]], s3[tri[:, 2]]  # (T, 3) corners
    # cast: typing only; ``normals`` and ``vol3`` come with ``tri`` or from the hull above
    a = cast(np.ndarray, normals)  # unit outward normals
    area = 0.5 * np.linalg.norm(cross3(t1 - t0, t2 - t0), axis=1)
    tsum = t0 + t1 + t2
    g = tsum / 3.0
    # Cone the boundary triangles from an interior point: exact tetrahedral decomposition of S3.
    p0 = s3.mean(axis=0)
    tv = np.abs(np.einsum("ij,ij->i", cross3(t1 - p0, t2 - p0), t0 - p0)) / 6
    tc = (tsum + p0) / 4
    int_nf = float(np.sum(tv * (tc @ NORMAL)))  # integral of n.f over S3
    vol3 = float(cast(float, vol3))
    vol4 = 2.0 * mu_rot * int_nf
    side_eta = np.hstack([a, np.zeros((len(a), 1))])
    side_w = 2.0 * mu_rot * area * np.maximum(g @ NORMAL, 0.0)  # clip round-off below 0
    tors_eta, q = torsion_facets(mu_rot)
    eta = np.vstack([side_eta, tors_eta])
    vol3c = np.r_[side_w, vol3 * q, vol3 * q]
    return vol4, eta, vol3c


def _axes(beta: np.ndarray, tol: float = AXIS_TOL, nb: np.ndarray | None = None
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Group V-directions beta (F, 2) into axes (angle mod pi, within tol rad).

    Returns per-facet axis label (-1 when |beta| ~ 0, :data:`~handgrasp._fastpath.V_PART_RTOL`), sign
    (+1/-1) relative to the axis direction, and the axis unit vectors (A, 2). Its padded twin is
    :func:`handgrasp.batch._axes_batch`.
    """
    if nb is None:
        nb = np.linalg.norm(beta, axis=1)
    ok = nb > V_PART_RTOL * max(nb.max(), SCALE_FLOOR)
    lab = np.full(len(beta), -1)
    if not ok.any():
        return lab, np.ones(len(beta)), np.zeros((0, 2))
    bo, no = beta[ok], nb[ok]
    ang = np.mod(np.arctan2(bo[:, 1], bo[:, 0]), np.pi)
    order = np.argsort(ang)
    sa = ang[order]
    cl = np.zeros(len(sa), dtype=int)
    np.cumsum(np.diff(sa) > tol, out=cl[1:])
    if len(sa) > 1 and sa[0] + np.pi - sa[-1] <= tol:  # wrap-around at pi
        cl[cl == cl[-1]] = 0
    labs = np.empty(len(sa), dtype=int)
    labs[order] = cl
    # Labels are contiguous 0..A-1 in angle order (the wrap-around merges the last one into 0);
    # each axis is taken from its first facet in facet order.
    first = np.full(int(labs.max()) + 1, len(labs))
    np.minimum.at(first, labs, np.arange(len(labs)))
    lab[ok] = labs
    axes = bo[first] / no[first, None]  # first facet of each axis (in facet order)
    sign = np.ones(len(beta))
    sign[ok] = np.sign(np.einsum("ij,ij->i", bo, axes[labs]))
    sign[sign == 0] = 1.0
    return lab, sign, axes


def _projection(X: np.ndarray, Yc: np.ndarray, nu: np.ndarray) -> dict[int, tuple[float, np.ndarray]]:
    """Upper/lower envelope data of B(nu) = conv{(x, nu . y)} (book § fast-volume).

    Returns ``{+1: (H(nu), xi_up), -1: (H(-nu), xi_down)}`` where H is the integral of the upper
    envelope over the x-plane and xi are the x-parts of the envelope facets' normals scaled to a
    unit third component (the nodes of case (c)/(d)).
    """
    pts = np.empty((len(X), 3))
    pts[:, :2] = X
    pts[:, 2] = Yc @ nu
    hull = ConvexHull(pts)
    e = hull.equations
    p0, p1, p2 = (pts[hull.simplices[:, c]] for c in range(3))
    ax = 0.5 * np.abs((p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1])
                      - (p2[:, 0] - p0[:, 0]) * (p1[:, 1] - p0[:, 1]))
    mh = (p0[:, 2] + p1[:, 2] + p2[:, 2]) / 3.0
    up, lo = e[:, 2] > ENVELOPE_TOL, e[:, 2] < -ENVELOPE_TOL
    return {+1: (float(np.sum(ax[up] * mh[up])), e[up, :2] / e[up, 2:3]),
            -1: (float(-np.sum(ax[lo] * mh[lo])), e[lo, :2] / (-e[lo, 2:3]))}


def _projections_from_s3(s3: np.ndarray, tri: np.ndarray, a3: np.ndarray, Lx: np.ndarray, Ly: np.ndarray,
                         Lx3_pinv: np.ndarray, mu_rot: float, nus: npt.ArrayLike, area_moment: np.ndarray
                         ) -> list[dict[int, tuple[float, np.ndarray]]]:
    """Envelope data of B(nu) for several nu as linear images of S3 (no hull; book § fast-volume).

    Valid when the torsion coordinate m is invisible in x (``Lx[:, 3] = 0``, true for the antipodal
    pinch: the torsion about the normal lies in the shared subspace V). Then for
    ``(f, m) in S4`` the point of B(nu) is ``(Lx3 f, l . f + c m)`` with ``Lx3 = Lx[:, :3]``,
    ``(l, c) = nu^T Ly`` and ``|m| <= mu_rot n.f`` (n.f >= 0 on S3), so the upper envelope of B(nu)
    is the upper envelope of the linear image of S3 under ``M_up = [Lx3; l + mu_rot |c| n]`` and
    the lower one that of ``M_lo = [Lx3; l - mu_rot |c| n]``:

    * ``M`` invertible: the boundary triangles of S3 map to boundary triangles of the image, with
      outward normals ``a M^-1``; the envelope is the union of those facing up (down);
    * ``M`` singular (the height row is ``lambda^T Lx3``; this happens exactly for the torsion-facet
      directions of the other finger): the image is flat and the envelope is the plane
      ``z = lambda . x`` over the whole polygon pi A, so H = lambda . (first moment of pi A) and
      there is a single node.

    Parameters
    ----------
    area_moment : (2,) array
        First moment ``integral of x over pi A`` (from the 2-D hull).

    Returns
    -------
    list of dict
        As :func:`_projection`, one per nu.

    Its vectorised twin (every pair and axis at once) is :func:`handgrasp.batch._envelopes`.
    """
    T = s3[tri]  # (T, 3, 3)
    Xt = T @ Lx[:, :3].T  # (T, 3, 2): x-projections of the triangles (shared by all maps)
    ax = 0.5 * np.abs((Xt[:, 1, 0] - Xt[:, 0, 0]) * (Xt[:, 2, 1] - Xt[:, 0, 1])
                      - (Xt[:, 2, 0] - Xt[:, 0, 0]) * (Xt[:, 1, 1] - Xt[:, 0, 1]))
    g = T.sum(axis=1) / 3.0  # (T, 3) triangle centroids in force space
    lc = np.asarray(nus) @ Ly  # (A, 4)
    # Scale of the height rows before the cancellation l -+ mu_rot |c| n (a flat row may be ~0).
    hscale = np.linalg.norm(lc[:, :3], axis=1) + mu_rot * np.abs(lc[:, 3])  # (A,)
    heights, flat, Minv = projection_maps(lc, Lx[:, :3], mu_rot, hscale)  # (A, 2, 3): up, lo rows
    e = np.einsum("tk,abkl->abtl", a3, Minv)  # (A, 2, T, 3) outward normals, unnormalised
    e3 = e[..., 2] / np.linalg.norm(e, axis=3)
    mh = np.einsum("tk,abk->abt", g, heights)  # mean height of every mapped triangle
    lam = heights @ Lx3_pinv  # (A, 2, 2): height rows as functionals of x (used where flat)
    out: list[dict[int, tuple[float, np.ndarray]]] = []
    for k in range(len(lc)):
        if flat[k, 0]:
            upper = (float(lam[k, 0] @ area_moment), -lam[k, 0][None, :])
        else:
            up = e3[k, 0] > ENVELOPE_TOL
            upper = (float(np.sum(ax[up] * mh[k, 0, up])), e[k, 0, up, :2] / e[k, 0, up, 2:3])
        if flat[k, 1]:
            lower = (float(-(lam[k, 1] @ area_moment)), lam[k, 1][None, :])
        else:
            lo = e3[k, 1] < -ENVELOPE_TOL
            lower = (float(-np.sum(ax[lo] * mh[k, 1, lo])), e[k, 1, lo, :2] / (-e[k, 1, lo, 2:3]))
        out.append({+1: upper, -1: lower})
    return out


#: Per-finger blocks of :func:`fast_metrics`, per force set (by identity, dropped with it) and role.
#: A greedy chain moves one finger at a time: the other finger's block is computed once per chain.
_BLOCKS: weakref.WeakKeyDictionary[ForceSet, dict[tuple[int, GraspModel], dict[str, Any] | None]] = \
    weakref.WeakKeyDictionary()


def _finger_block(fs: ForceSet, i: int, cst: dict[str | int, Any], key: GraspModel) -> dict[str, Any] | None:
    """One finger's part of the fast path in role ``i`` (1 index, 2 thumb); None if S3 is flat.

    Cached for the life of the (immutable) force set; every array is read-only, so a cached block
    cannot be changed by a caller and the result is the same bits as a fresh computation. Its
    padded twin (the role-dependent part) is :func:`handgrasp.batch._role_stage`.
    """
    per = _BLOCKS.get(fs)
    if per is None:
        per = _BLOCKS[fs] = {}
    if (i, key) in per:
        return per[(i, key)]
    mu_rot = cst["mu_rot"]
    s3, tri, a3, vol3 = contact_hull(fs.normals, fs.offsets, 0.5 * fs.miv * NORMAL, cst["pyr_hs"])
    if numerical_rank(s3 - s3.mean(axis=0)) < 3:
        per[(i, key)] = None
        return None
    s4 = soft_contact_vertices(s3, mu_rot)
    vol4, eta, vol3c = _finger_facets(s3, mu_rot, tri=tri, normals=a3, vol3=vol3)
    g = cst[i]
    X, Yc = s4 @ g["LxT"], s4 @ g["LyT"]
    hx = ConvexHull(X)
    Pv = X[hx.vertices]  # pi A as a counter-clockwise polygon
    Pn = np.roll(Pv, -1, axis=0)
    cr = Pv[:, 0] * Pn[:, 1] - Pn[:, 0] * Pv[:, 1]
    moment = np.sum((Pv + Pn) * cr[:, None], axis=0) / 6.0  # integral of x over pi A
    beta = eta @ g["Y"]
    nb = np.linalg.norm(beta, axis=1)
    lab, sign, axes = _axes(beta, nb=nb)
    b = dict(s3=s3, tri=tri, a3=a3, s4=s4, W=s4 @ g["GT"], X=X, Yc=Yc, vol4=vol4 / g["detM"], area=hx.volume,
             edges=hx.equations[:, :2], eta=eta, beta=beta, nb=nb,
             w=vol3c * nb / g["detM"], moment=moment, lab=lab, sign=sign, axes=axes,
             a=eta @ g["PbT"], h=np.max(eta @ s4.T, axis=1))
    b["a2"] = np.sum(b["a"] * b["a"], axis=1)
    for v in b.values():
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    per[(i, key)] = b
    return b


def fast_metrics(index: ForceSet, thumb: ForceSet, grasp_model: GraspModel
                 ) -> tuple[float, float, np.ndarray | None, str | None]:
    r"""r_ball (N), volume (N^6), weakest direction and degeneracy reason by the fast method.

    Notes
    -----
    No hull in more than three dimensions (book § fast-steps). In the coordinates of
    book § fast-subspace (index = 1, thumb = 2), the volume is Fubini over the fibre sum with the
    mixed-area identity (book § fast-volume),

    .. math::

        V = \lvert\det\mathcal M\rvert \Big( \operatorname{vol}_4(A_1) \operatorname{area}(\pi A_2)
            + \operatorname{vol}_4(A_2) \operatorname{area}(\pi A_1) + \sum_l w_l\, H_1(\nu_l) \Big),

    summed over the facets :math:`l` of :math:`A_2` with a nonzero V-part, and r_ball is the least
    support value over a finite set :math:`U` of unit candidate normals that contains every GWS facet
    normal (cases (a)-(d), book § fast-inradius), evaluated directly from the wrench vertices:

    .. math::

        r_{\mathrm{ball}} = \min_{u \in U} \Big( \max_{w \in \operatorname{vert} W_1} u \cdot w
            + \max_{w \in \operatorname{vert} W_2} u \cdot w \Big), \qquad W_i = G_i S_{4,i} .

    The minimising :math:`u` is the weakest direction; a minimum below the relative threshold of
    :func:`grasp_quality` gives r_ball 0 and a reason (the volume is kept).
    """
    cst = pinch_constants(grasp_model)
    if cst is None:
        return 0.0, 0.0, None, RANK_REASON
    f: dict[int, dict[str, Any]] = {}
    for i, fs in ((1, index), (2, thumb)):
        block = _finger_block(fs, i, cst, grasp_model)
        if block is None:
            name = "index" if i == 1 else "thumb"
            return 0.0, 0.0, None, EMPTY_CONTACT_REASON.format(name=name)
        f[i] = block
    # Projection hulls B_j(nu) for the axes of the other finger's facets (one hull per +-nu).
    proj: dict[int, list[dict[int, tuple[float, np.ndarray]]]] = {}
    for i, j in ((1, 2), (2, 1)):
        pj: list[dict[int, tuple[float, np.ndarray]]] | None = None
        if cst[j]["x_torsion_free"] and len(f[i]["axes"]):
            pj = _projections_from_s3(f[j]["s3"], f[j]["tri"], f[j]["a3"], cst[j]["Lx"], cst[j]["Ly"],
                                      cst[j]["Lx3_pinv"], cst["mu_rot"], f[i]["axes"], f[j]["moment"])
        if pj is None:
            pj = [_projection(f[j]["X"], f[j]["Yc"], nu) for nu in f[i]["axes"]]
        proj[j] = pj

    # Volume: vol4(A1) area(piA2) + vol4(A2) area(piA1) + sum_l w_l H_1(nu_l) over facets of A2.
    mixed = 0.0
    d2 = f[2]
    for ax in range(len(d2["axes"])):
        for s in (+1, -1):
            sel = (d2["lab"] == ax) & (d2["sign"] == s)
            if sel.any():
                mixed += d2["w"][sel].sum() * proj[1][ax][s][0]
    volume = gws_volume(cst["detT"], f[1]["vol4"], f[1]["area"], f[2]["vol4"], f[2]["area"], mixed)

    # Inradius: candidate facet normals u (book § fast-inradius). Every candidate is a valid supporting
    # direction, so min h_GWS(u)/|u| over a superset of the facet normals is r_ball exactly.
    # Cases (c)/(d) are screened with the separable h(u_kj) = h_i(eta_k) + s_k h_j(psi_j); the few
    # best candidates of every class are then re-evaluated directly from the vertices.
    cands: list[np.ndarray] = []
    for j in (1, 2):  # cases (b) and (a): u acts on x_j only, edges of pi A_j
        cands.append(f[j]["edges"] @ cst[j]["LxPbT"])
    for i, j in ((1, 2), (2, 1)):  # cases (c) and (d): a facet of S4_i plus an envelope facet of B_j
        di, dj, gj = f[i], f[j], cst[j]
        # Direction class of a facet of S4_i: (axis, sign) -> 2 * axis + (sign < 0); -1 if none.
        fcls = direction_class(di["lab"], di["sign"])
        xis, nus, ncls = [], [], []  # nodes of B_j(+-nu) per class: x-parts, V-part nu, class
        for ax in range(len(di["axes"])):
            for s, sk in ((+1, 0), (-1, 1)):
                xi = proj[j][ax][s][1]
                if len(xi):
                    xis.append(xi)
                    nus.append(np.broadcast_to(s * di["axes"][ax], xi.shape))
                    ncls.append(np.full(len(xi), 2 * ax + sk))
        if not xis:
            continue
        node_cls = np.concatenate(ncls)
        kk, jj = np.nonzero(fcls[:, None] == node_cls[None, :])  # all (facet k, node j) pairs per class
        if not kk.size:
            continue
        psi = np.vstack(xis) @ gj["Lx"] + np.vstack(nus) @ gj["Ly"]  # (J, 4) nodes with V-part nu
        b_j = psi @ gj["PbT"]  # (J, 6)
        h_j = np.max(psi @ dj["s4"].T, axis=1)
        b2 = np.einsum("ij,ij->i", b_j, b_j)
        s_k = di["nb"][kk]
        n2 = (di["a2"][kk] + 2 * s_k * np.einsum("ij,ij->i", di["a"][kk], b_j[jj])
              + s_k ** 2 * b2[jj])
        ratio = (di["h"][kk] + s_k * h_j[jj]) / np.sqrt(n2)
        # The BEST_PER_CLASS (4) best screened pairs of every class (sorted by class, then ratio).
        cl = fcls[kk]
        order = np.lexsort((ratio, cl))
        rank = np.arange(len(order)) - np.searchsorted(cl[order], cl[order], side="left")
        best = order[rank < BEST_PER_CLASS]
        cands.append(di["a"][kk[best]] + s_k[best, None] * b_j[jj[best]])
    U = np.vstack(cands)
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    h = np.max(U @ f[1]["W"].T, axis=1) + np.max(U @ f[2]["W"].T, axis=1)
    k = int(np.argmin(h))
    rb = float(h[k])
    scale = float(np.max(np.abs(f[1]["W"])) + np.max(np.abs(f[2]["W"])))
    if rb <= INTERIOR_RTOL * scale:
        return 0.0, volume, None, NOT_INTERIOR_REASON
    return rb, volume, U[k].copy(), None
