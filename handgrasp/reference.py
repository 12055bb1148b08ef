"""Slow reference oracle for the grasp-wrench-set metrics: one 6-D Qhull hull.

This is the "naive path" of T-RO 2012 (book § numerics-reference), kept as an independent test
oracle for :mod:`handgrasp.quality`:

1. finger force set (FFS) vertices by exact slice-vertex enumeration (no hyperplane shifting) and
   its H-representation from a 3-D ``ConvexHull``;
2. FOFS ``S3 = FFS ∩ friction pyramid`` by a 3-D ``HalfspaceIntersection``;
3. soft-finger wrenches ``[f ; lambda d x f ± mu_rot (n . f) n]`` of every S3 vertex;
4. the grasp wrench set as the 6-D ``ConvexHull`` of all pairwise vertex sums:
   r_ball = smallest facet offset, V = hull volume.

Qhull options: ``"Qx Qt"`` first, then ``"Qx Qt Q12"``, then ``"QJ"``; only
``scipy.spatial.QhullError`` is caught, every fallback is recorded in the result and announced with
``warnings.warn``. ``Qbb``/``QbB`` are never passed (they rescale the input in place and report the
volume in rescaled coordinates, book § numerics-reference). The rank of the point set is
checked before any hull is attempted. Cost: ~1 s per small robot case, 20-60 s for the human hand.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from .forceset import ForceSet, numerical_rank, slice_vertices
from .friction import FrictionPyramid, friction_pyramid
from .grasp import NORMAL, Contact, grasp_map, pinch_contacts, soft_contact_vertices
from .settings import GraspModel

__all__ = ["reference_metrics", "reference_contact_force_set", "reference_wrenches",
           "QHULL_OPTION_CHAIN"]

#: Options tried in order for the 6-D hull.
QHULL_OPTION_CHAIN = ("Qx Qt", "Qx Qt Q12", "QJ")


def reference_contact_force_set(fs: ForceSet, pyramid: FrictionPyramid) -> np.ndarray:
    r"""S3 vertices (V, 3) from slice enumeration + 3-D hull, independent of HPSM.

    Parameters
    ----------
    fs : ForceSet
        Must have a nonempty interior containing the origin (``fs.miv > 0``).
    pyramid : FrictionPyramid

    Returns
    -------
    (V, 3) array

    Notes
    -----
    .. math::

        \mathrm{FFS} = \operatorname{conv}(\text{slice vertices}), \qquad
        S_3 = \mathrm{FFS} \cap P_K,

    the FFS facets taken from the 3-D hull of :func:`handgrasp.forceset.slice_vertices`.
    """
    pts = slice_vertices(fs.A, fs.constraints)
    hull = ConvexHull(pts)
    eq = hull.equations  # unit outward normals, offsets -eq[:, 3]
    miv = float(np.min(-eq[:, 3]))
    hs = np.vstack([eq, np.hstack([pyramid.normals, np.zeros((len(pyramid.normals), 1))])])
    inter = HalfspaceIntersection(hs, 0.5 * miv * NORMAL).intersections
    return inter[ConvexHull(inter).vertices]


def reference_wrenches(fs: ForceSet, pyramid: FrictionPyramid, contact: Contact, mu_rot: float,
                       ball_radius: float) -> np.ndarray:
    r"""Object wrenches (V, 6) of one finger: every S4 vertex mapped by the grasp map.

    Notes
    -----
    .. math::

        W = G\, S_4 = \operatorname{conv} \{ G s : s \in \operatorname{vert} S_4 \}, \qquad
        G (f, m) = (f', \lambda\, d \times f' + m\, n), \ f' = Q f.
    """
    s4 = soft_contact_vertices(reference_contact_force_set(fs, pyramid), mu_rot)
    return s4 @ grasp_map(contact, ball_radius).T


def reference_metrics(index: ForceSet, thumb: ForceSet, grasp_model: GraspModel
                      ) -> tuple[float, float, np.ndarray | None, str | None, str | None]:
    r"""r_ball (N), volume (N^6), weakest direction, Qhull options used and degeneracy reason.

    The force sets and the grasp model of :func:`handgrasp.grasp_quality` (a nondegenerate case).

    Notes
    -----
    With the finger wrench sets :math:`W_{\mathrm{index}}, W_{\mathrm{thumb}}`
    (:func:`reference_wrenches`),

    .. math::

        \mathrm{GWS} = \operatorname{conv}(W_{\mathrm{index}} \oplus W_{\mathrm{thumb}})
        = \operatorname{conv} \{ u + v : u \in \operatorname{vert} W_{\mathrm{index}},\
                                          v \in \operatorname{vert} W_{\mathrm{thumb}} \}
        = \{ w \in \mathbb{R}^6 : n_k \cdot w \le b_k \ \forall k \},

    one 6-D hull with unit facet normals :math:`n_k`. The metrics are

    .. math::

        r_{\mathrm{ball}} = \min_k b_k, \qquad V = \operatorname{vol}_6(\mathrm{GWS}), \qquad
        \mathrm{CL} = \Big( \frac{6 V}{\pi^3} \Big)^{1/6}

    (``r_ball`` reported as 0 when the origin is not interior; CL, the radius of the 6-ball of
    volume V, is formed from the returned V by :func:`handgrasp.quality.characteristic_length`;
    book § numerics-reference).
    """
    pyr = friction_pyramid(grasp_model)
    mu_rot = grasp_model.mu / grasp_model.torsion_ratio
    r = grasp_model.ball_radius
    ci, ct = pinch_contacts(r)
    W1 = reference_wrenches(index, pyr, ci, mu_rot, r)
    W2 = reference_wrenches(thumb, pyr, ct, mu_rot, r)
    pts = (W1[:, None, :] + W2[None, :, :]).reshape(-1, 6)
    rank = numerical_rank(pts - pts.mean(axis=0))
    if rank < 6:
        return 0.0, 0.0, None, None, f"grasp wrench set is {rank}-D (rank check before hulling)"
    hull, used, errors = None, None, []
    for opts in QHULL_OPTION_CHAIN:
        try:
            hull = ConvexHull(pts.copy(), qhull_options=opts)  # a copy: Qhull never sees the caller's array
            used = opts
            break
        except QhullError as exc:
            errors.append(f"{opts!r}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
    if hull is None:
        raise RuntimeError("6-D Qhull failed with every option: " + "; ".join(errors))
    if used != QHULL_OPTION_CHAIN[0]:
        warnings.warn(f"reference 6-D hull fell back to qhull_options={used!r} after: "
                      + "; ".join(errors) + " (accuracy about 1e-6 relative)", RuntimeWarning,
                      stacklevel=3)
        used = " -> ".join([QHULL_OPTION_CHAIN[0]] + [o for o in QHULL_OPTION_CHAIN[1:]
                                                      if QHULL_OPTION_CHAIN.index(o)
                                                      <= QHULL_OPTION_CHAIN.index(used)])
    offs = -hull.equations[:, -1]
    k = int(np.argmin(offs))
    rb = float(offs[k])
    if rb <= 1e-12 * float(np.max(np.abs(pts))):
        return 0.0, float(hull.volume), None, used, \
            "origin not interior to the grasp wrench set (r_ball = 0)"
    return rb, float(hull.volume), hull.equations[k, :6].copy(), used, None
