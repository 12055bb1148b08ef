"""What the two fast evaluations of the GWS metrics share: the pinch constants, tolerances and kernels.

:mod:`handgrasp.quality` evaluates one index-thumb pair (``fast_metrics``); :mod:`handgrasp.batch`
evaluates many pairs at once on padded arrays (``grasp_quality_batch``, with :mod:`handgrasp.s3batch`).
Both compute the same mathematics (book § fast-quality) and must agree to round-off, with the same
degenerate reasons. This module is the one home of what they share:

* the **pinch constants** (book § fast-subspace, § fast-steps): the grasp maps of the antipodal pinch
  (object frame and torque scaling 1 / r of :mod:`handgrasp.grasp`), the friction pyramid, the split
  off of the shared 2-D subspace V, cached per grasp model (:func:`pinch_constants`);
* every **tolerance** both paths apply (one named constant each; their reasons in book
  § numerics-thresholds), and the number of screened candidates per direction class;
* the **degenerate reasons** both report;
* the **kernels** that are literally the same computation in both (elementwise, so a padded array
  gives the same bits as the per-pair one): cross products, the torsion facets of S4, the direction
  class numbering, the projection maps of the envelopes of B(nu) and the Fubini volume.

Where the per-pair arithmetic differs from the padded one (hulls against triangulations, sorts against
masked minima), each module keeps its own function; the batch one's docstring names its per-pair twin.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from .forceset import numerical_rank
from .friction import friction_pyramid
from .grasp import NORMAL, grasp_map, pinch_contacts
from .settings import GraspModel

__all__ = [
    "AXIS_TOL", "V_PART_RTOL", "ENVELOPE_TOL", "FLAT_RTOL", "TORSION_FREE_RTOL", "INTERIOR_RTOL", "SCALE_FLOOR",
    "BEST_PER_CLASS", "RANK_REASON", "EMPTY_CONTACT_REASON", "NOT_INTERIOR_REASON",
    "pinch_constants", "cross3", "torsion_facets", "direction_class", "projection_maps", "gws_volume",
]

# --------------------------------------------------------------------------------------------
# tolerances (book § numerics-thresholds)

#: rad. Angles of V-directions beta (modulo pi) within this are one direction class (axis): coplanar
#: facets computed from different triangles differ by round-off (~1e-15 rad), distinct directions by far
#: more.
AXIS_TOL = 1e-9
#: Relative to the largest |beta| of the finger: a facet with |beta| at most this has no V-part (no class).
V_PART_RTOL = 1e-12
#: Third component of an envelope facet's unit normal (dimensionless): above +ENVELOPE_TOL the facet is
#: upper, below -ENVELOPE_TOL lower; vertical facets have no projected area and give no node.
ENVELOPE_TOL = 1e-12
#: Relative to (product of the row norms of L_x3) * (|l| + mu_rot |c|), the height row measured before
#: the cancellation l -+ mu_rot |c| n: a projection map M with |det M| at most this is flat (singular).
FLAT_RTOL = 1e-9
#: Relative to |L_x|: |L_x e_4| at most this means the torsion is invisible in x, so the envelopes of
#: B(nu) are linear images of S3 (the hull-free path; true for the antipodal pinch).
TORSION_FREE_RTOL = 1e-12
#: Relative to the wrench scale (sum over both fingers of the largest |wrench-vertex coordinate|, N):
#: r_ball at most this means the origin is not interior to the GWS (r_ball = 0, with a reason).
INTERIOR_RTOL = 1e-12
#: Floor of a scale that multiplies a relative tolerance, so that a zero scale gives a test against a
#: tiny positive number instead of 0 <= 0.
SCALE_FLOOR = 1e-300
#: Screened (c)/(d) candidates per direction class that are re-evaluated from the wrench vertices
#: (book § fast-inradius).
BEST_PER_CLASS = 4

# --------------------------------------------------------------------------------------------
# degenerate reasons (the same strings from both paths)

RANK_REASON = "grasp map [G_index, G_thumb] has rank < 6"
#: ``.format(name="index")`` or ``"thumb"``.
EMPTY_CONTACT_REASON = "{name} contact force set FFS ∩ cone has empty interior"
NOT_INTERIOR_REASON = "origin not interior to the grasp wrench set (r_ball = 0)"


# --------------------------------------------------------------------------------------------
# the pinch

def _geometry(G1: np.ndarray, G2: np.ndarray) -> tuple[dict[int, dict[str, Any]], float, np.ndarray]:
    """Split off the shared 2-D subspace (book § fast-subspace).

    Returns Y_i, Z_i (4 x 2), L_x,i, L_y,i (2 x 4, rows of M_i^-1), |det M_i|, |det T| and
    P = pinv([G_1^T; G_2^T]) (6 x 8).
    """
    H = np.hstack([G1, -G2])
    _, s, Vt = np.linalg.svd(H)
    Kb = Vt[6:].T  # (8, 2) kernel basis: G_1 Y_1 = G_2 Y_2
    Y1, Y2 = Kb[:4], Kb[4:]
    Qy, Ry = np.linalg.qr(Y1)
    Rinv = np.linalg.inv(Ry)
    Y1, Y2 = Y1 @ Rinv, Y2 @ Rinv  # Y1 orthonormal; G_1 Y_1 = G_2 Y_2 kept
    out: dict[int, dict[str, Any]] = {}
    for i, Y in ((1, Y1), (2, Y2)):
        Uf = np.linalg.svd(Y, full_matrices=True)[0]
        Z = Uf[:, 2:]  # orthonormal complement of range(Y)
        M = np.hstack([Z, Y])
        Minv = np.linalg.inv(M)
        out[i] = dict(Y=Y, Z=Z, Lx=Minv[:2], Ly=Minv[2:], detM=abs(np.linalg.det(M)))
    T = np.hstack([G1 @ out[1]["Z"], G2 @ out[2]["Z"], G1 @ Y1])
    P = np.linalg.pinv(np.vstack([G1.T, G2.T]))
    return out, abs(np.linalg.det(T)), P


@functools.lru_cache(maxsize=32)
def pinch_constants(grasp_model: GraspModel) -> dict[str | int, Any] | None:
    """Per-geometry constants of the fast path (book § fast-steps), cached per grasp model.

    Returns None when [G_index, G_thumb] has rank < 6, else a dict with the friction pyramid
    (``pyramid``) and its halfspace rows (``pyr_hs``), mu_rot, and per finger: the grasp map G, Y,
    L = M^-1 (rows L_x, L_y), |det M|, the pseudo-inverse block Pb, L_x Pb^T (case (a)/(b)
    candidates), plus |det T|. All arrays read-only. Also importable as
    :func:`handgrasp.quality.pinch_constants`.
    """
    pyr = friction_pyramid(grasp_model)
    r = grasp_model.ball_radius
    contacts = pinch_contacts(r)
    G = {1: grasp_map(contacts[0], r), 2: grasp_map(contacts[1], r)}
    if numerical_rank(np.hstack([G[1], G[2]])) < 6:
        return None
    geo, detT, P = _geometry(G[1], G[2])
    Pb = {1: P[:, :4], 2: P[:, 4:]}
    out: dict[str | int, Any] = {"pyramid": pyr,
                                 "pyr_hs": np.hstack([pyr.normals, np.zeros((len(pyr.normals), 1))]),
                                 "mu_rot": grasp_model.mu / grasp_model.torsion_ratio, "detT": detT}
    for i in (1, 2):
        g = geo[i]
        out[i] = dict(G=G[i], GT=np.ascontiguousarray(G[i].T), Y=g["Y"], Lx=g["Lx"], Ly=g["Ly"],
                      LxT=np.ascontiguousarray(g["Lx"].T), LyT=np.ascontiguousarray(g["Ly"].T),
                      detM=g["detM"], PbT=np.ascontiguousarray(Pb[i].T),
                      LxPbT=g["Lx"] @ Pb[i].T,
                      # x-coordinates blind to the torsion m: B(nu) is a linear image of S3
                      Lx3_pinv=np.linalg.pinv(g["Lx"][:, :3]),
                      x_torsion_free=bool(np.linalg.norm(g["Lx"][:, 3])
                                          <= TORSION_FREE_RTOL * np.linalg.norm(g["Lx"])))
    for v in [out["pyr_hs"]] + [a for i in (1, 2) for a in out[i].values() if isinstance(a, np.ndarray)]:
        v.setflags(write=False)
    return out


# --------------------------------------------------------------------------------------------
# kernels (elementwise: the same bits on one pair and on padded arrays)

def cross3(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross product over the last axis of (..., 3) arrays (np.cross without its generic overhead)."""
    out = np.empty(np.broadcast_shapes(u.shape, v.shape), dtype=np.result_type(u, v))
    out[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    out[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    out[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return out


def torsion_facets(mu_rot: float) -> tuple[np.ndarray, float]:
    """The two torsion facets of S4 (book § fast-contact-set): unit functionals eta (2, 4) and q.

    ``eta = (-mu_rot n, +-1) / q`` with ``q = sqrt(1 + mu_rot^2)``, the factor from vol_3(S3) to the
    facets' 3-D measure.
    """
    q = math.sqrt(1.0 + mu_rot ** 2)
    eta = np.array([np.r_[-mu_rot * NORMAL, 1.0], np.r_[-mu_rot * NORMAL, -1.0]]) / q
    return eta, q


def direction_class(lab: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """Direction class of facets: ``2 * axis + (sign < 0)``, or -1 for a facet without a V-part."""
    return np.where(lab >= 0, 2 * lab + (sign < 0), -1)


def projection_maps(lc: np.ndarray, Lx3: np.ndarray, mu_rot: float, hscale: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Height rows, flatness and inverses of the maps M_up, M_lo of the envelopes of B(nu) (book § fast-volume).

    ``lc`` (..., 4) are the rows ``(l, c) = nu^T L_y``, ``Lx3 = L_x[:, :3]`` and ``hscale`` (...) the
    height-row scale ``|l| + mu_rot |c|`` (computed by the caller). Returns the height rows
    ``l +- mu_rot |c| n`` (..., 2, 3) (up, lo), the mask of flat maps (..., 2) (:data:`FLAT_RTOL`) and
    the inverses of the maps (..., 2, 3, 3) (the identity's where flat).
    """
    tors = mu_rot * np.abs(lc[..., 3])[..., None] * NORMAL
    heights = np.stack([lc[..., :3] + tors, lc[..., :3] - tors], axis=-2)
    M = np.empty(heights.shape[:-1] + (3, 3))
    M[..., :2, :] = Lx3
    M[..., 2, :] = heights
    det = np.linalg.det(M)
    scale = np.linalg.norm(Lx3, axis=1).prod() * hscale[..., None]
    flat = np.abs(det) <= FLAT_RTOL * np.maximum(scale, SCALE_FLOOR)
    Minv = np.linalg.inv(np.where(flat[..., None, None], np.eye(3), M))
    return heights, flat, Minv


def gws_volume(detT: Any, vol4_1: Any, area_1: Any, vol4_2: Any, area_2: Any, mixed: Any) -> Any:
    """GWS volume (N^6) by Fubini over the fibre sum and the mixed-area identity (book § fast-volume).

    ``|det T| (vol4(A_1) area(pi A_2) + vol4(A_2) area(pi A_1) + mixed)``, ``mixed`` the sum of
    w_l H_1(nu_l) over the facets of A_2; floats or arrays of pairs.
    """
    return detT * (vol4_1 * area_2 + vol4_2 * area_1 + mixed)
