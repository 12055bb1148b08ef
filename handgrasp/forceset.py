"""Finger force sets (FFS): H-representation by hyperplane shifting, and the MIV.

Paper nouns (Inouye & Valero-Cuevas, IJRR 2013; Inouye et al., T-RO 2012):

* **feasible activation set** ``a in [0, 1]^m`` (one activation per tendon / muscle);
* **finger force set (FFS)** ``{A a : C a = 0, 0 <= a <= 1}``, a convex polytope in the finger's
  contact frame (x = palmar = inward contact normal, y = ulnar, z = proximal; forces in N). ``A`` is
  3 x m (fingertip force per tendon at maximal tension) and the optional k x m ``C`` holds the
  static-equilibrium compatibility conditions (human index: the fingertip-torque row, so the FFS is
  the tau_y = 0 slice; robot finger: ``N_l^T R F0``);
* **maximal isotropic value (MIV)**: radius of the largest origin-centred ball inside the FFS
  (Finotello et al. 1998), in N.

Method. ``FFS = {f : (f, 0) in Z'}`` where ``Z'`` is the (3+k)-D zonotope with generators the
columns of ``[A; C]``. The vectorised hyperplane-shifting method (HPSM) gives an exact (redundant)
H-representation of ``Z'``; restricting it to ``(f, 0)`` gives the FFS directly, and the MIV is the
smallest normalised offset (book § fast-hpsm). Vertices come from an
independent route, the exact vertex enumeration of the slice (``slice_vertices``) followed by a 3-D
hull, so the H- and V-representations check each other in the tests.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import numpy.typing as npt
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from .errors import ParameterError
from .params import real_array

__all__ = ["ForceSet", "forcesets_from_basis", "hpsm", "slice_vertices", "numerical_rank"]

#: HPSM cross products below ABS_TOL * (max |g|)^(n-1) are round-off, not normals (book § numerics-thresholds).
HPSM_ABS_TOL = 1e-10
#: Relative singular-value threshold of the explicit rank tests.
RANK_RTOL = 1e-10


def numerical_rank(M: npt.ArrayLike, rtol: float = RANK_RTOL) -> int:
    r"""Numerical rank of ``M`` (singular values above ``rtol * max singular value``).

    Parameters
    ----------
    M : (p, q) array_like
    rtol : float

    Returns
    -------
    int

    Notes
    -----
    With the singular values :math:`\sigma_1 \ge \sigma_2 \ge \dots \ge 0` of ``M``,

    .. math::

        \operatorname{rank}_{\mathrm{rtol}} M = \#\{ i : \sigma_i > \mathrm{rtol}\, \sigma_1 \},

    and 0 for an empty or all-zero ``M``.
    """
    M = np.asarray(M, dtype=float)
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    if s[0] == 0.0:
        return 0
    return int(np.count_nonzero(s > rtol * s[0]))


def hpsm(G: npt.ArrayLike, abs_tol: float = HPSM_ABS_TOL) -> tuple[np.ndarray, np.ndarray]:
    r"""H-representation of the zonotope ``Z = sum_j [0, g_j]`` by vectorised hyperplane shifting.

    Every facet normal of an n-D zonotope is orthogonal to n-1 linearly independent generators, so
    the generalised cross products of all (n-1)-subsets of generators contain every facet normal.
    The offsets are the support function ``h(c) = sum_j max(0, c . g_j)``.

    Parameters
    ----------
    G : (n, m) array
        Generators as columns (n >= 2). The caller must have checked ``rank G == n``; otherwise
        the result does not describe ``Z``.
    abs_tol : float
        Absolute threshold, relative to ``(max_j |g_j|)^(n-1)``, below which a cross product is
        treated as zero (a relative-to-largest threshold would let round-off "normals" through).

    Returns
    -------
    normals : (K, n) array
        Unit outward normals, both signs of every candidate (many rows are redundant).
    offsets : (K,) array
        ``h(normals[i])`` >= 0, so ``Z = {z : normals @ z <= offsets}``.

    Notes
    -----
    The zonotope of the generators :math:`g_1, \dots, g_m \in \mathbb{R}^n` (the columns of
    :math:`G`) is

    .. math::

        Z = \sum_{j=1}^{m} [0, g_j] = \{ G a : a \in [0, 1]^m \}.

    For every (n-1)-subset :math:`S = \{s_1 < \dots < s_{n-1}\}` of the generators, the candidate
    normal is their generalised cross product, whose k-th component is a signed minor of
    :math:`G_S` (the columns in :math:`S`) with row k deleted:

    .. math::

        c_S = \times(g_{s_1}, \dots, g_{s_{n-1}}), \qquad
        (c_S)_k = (-1)^{k+1} \det G_S^{(\hat k)}, \quad k = 1, \dots, n,

    kept when :math:`\lVert c_S \rVert > \mathrm{abs\_tol}\, (\max_j \lVert g_j \rVert)^{n-1}` (the
    generators rescaled by a power of two first). Each kept :math:`\hat c = \pm c_S / \lVert c_S
    \rVert` gets the offset of the support function

    .. math::

        h(c) = \max_{z \in Z} c \cdot z = \sum_{j=1}^{m} \max(0,\, c \cdot g_j),
        \qquad
        Z = \{ z : \hat c \cdot z \le h(\hat c) \ \text{for every kept } \hat c \}

    (book § fast-hpsm).
    """
    G = np.asarray(G, dtype=float)
    n, m = G.shape
    subsets, rows, signs = _hpsm_indices(n, m)
    big = float(np.max(np.abs(G))) if G.size else 0.0
    if subsets.size == 0 or big == 0.0:
        return np.empty((0, n)), np.empty(0)
    # The normals only need directions: scale the generators by an exact power of two to unit
    # size, so that minors and norms of very small (1e-128) or large inputs neither underflow nor
    # overflow; the offsets below use the unscaled generators.
    Gs = np.ldexp(G, -np.frexp(big)[1])
    # (c_S)_k = (-1)^k det(G_S with row k deleted), i.e. det(G[rows[k]][:, S]): all k and all
    # subsets in one stacked determinant call.
    minors = np.transpose(Gs[rows][:, :, subsets], (0, 2, 1, 3))  # (n, S, n-1, n-1)
    with np.errstate(divide="ignore", invalid="ignore"):  # singular minors give det 0: fine
        dets = np.linalg.det(minors)  # (n, S)
    return _hpsm_rows(dets, signs, G, Gs, abs_tol)


def _hpsm_rows(dets: np.ndarray, signs: np.ndarray, G: np.ndarray, Gs: np.ndarray, abs_tol: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`hpsm`'s normals and offsets from the signed minors ``dets`` (n, S) of the scaled ``Gs``."""
    n = G.shape[0]
    c = (dets * signs[:, None]).T  # (S, n)
    gmax = np.max(np.linalg.norm(Gs, axis=0))
    norm = np.linalg.norm(c, axis=1)
    keep = norm > abs_tol * gmax ** (n - 1)
    c = c[keep] / norm[keep, None]
    c = np.vstack([c, -c])
    h = np.maximum(c @ G, 0.0).sum(axis=1)
    return c, h


def _slice_rows(c: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The force rows ``(normals, offsets)`` of the zonotope's H-representation ``(c, h)`` at ``z = (f, 0)``.

    None when no row has a force part (a numerically flat force set). Rows with ``c_f = 0`` read
    ``0 <= h(c)``, which always holds (``h >= 0``): dropped.
    """
    cf = c[:, :3]
    nf = np.linalg.norm(cf, axis=1)
    if nf.size == 0 or nf.max() == 0.0:
        return None
    keep = nf > 1e-12 * nf.max()
    return cf[keep] / nf[keep, None], h[keep] / nf[keep]


def _hpsm_rows_stacked(dets: np.ndarray, signs: np.ndarray, G: np.ndarray, Gs: np.ndarray, abs_tol: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_hpsm_rows` of a stack of fingers (T, ...), padded: the normals of one sign and a mask.

    Returns ``c`` (T, S, n), the offsets ``h_pos`` of ``+c`` and ``h_neg`` of ``-c`` (T, S) and
    ``keep`` (T, S). Finger t's rows of :func:`_hpsm_rows` are ``c[t][keep[t]]`` then their
    negatives, with the offsets ``h_pos[t][keep[t]]`` then ``h_neg[t][keep[t]]``: every entry is
    computed by the same operations on the same numbers (``-c @ G`` is ``-(c @ G)`` exactly).
    """
    n = G.shape[1]
    c = np.transpose(dets * signs[None, :, None], (0, 2, 1))  # (T, S, n)
    gmax = np.max(np.linalg.norm(Gs, axis=1), axis=1)  # (T,)
    norm = np.linalg.norm(c, axis=2)  # (T, S)
    keep = norm > abs_tol * gmax[:, None] ** (n - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.ascontiguousarray(np.where(keep[..., None], c / norm[..., None], 0.0))
    cg = c @ G  # (T, S, m)
    return c, np.maximum(cg, 0.0).sum(axis=2), np.maximum(-cg, 0.0).sum(axis=2), keep


def _slice_rows_stacked(c: np.ndarray, h_pos: np.ndarray, h_neg: np.ndarray, keep: np.ndarray
                        ) -> list[tuple[np.ndarray, np.ndarray] | None]:
    """:func:`_slice_rows` of every finger of :func:`_hpsm_rows_stacked`'s padded rows (None: no force part)."""
    cf = np.ascontiguousarray(c[..., :3])
    nf = np.linalg.norm(cf, axis=2)  # (T, S), the same for +c and -c
    nfmax = np.where(keep, nf, -np.inf).max(axis=1)
    sel = keep & (nf > 1e-12 * nfmax[:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = cf / nf[..., None]
        off_pos, off_neg = h_pos / nf, h_neg / nf
    out: list[tuple[np.ndarray, np.ndarray] | None] = []
    for t in range(len(c)):
        if not keep[t].any() or nfmax[t] == 0.0:
            out.append(None)
            continue
        k = sel[t]
        u = unit[t][k]
        out.append((np.concatenate([u, -u]), np.concatenate([off_pos[t][k], off_neg[t][k]])))
    return out


@functools.lru_cache(maxsize=64)
def _hpsm_indices(n: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n-1)-subsets of range(m) (S, n-1), rows-without-k (n, n-1) and (-1)^k (n,), read-only."""
    subsets = np.array(list(itertools.combinations(range(m), n - 1)), dtype=int).reshape(-1, n - 1)
    rows = np.array([[i for i in range(n) if i != k] for k in range(n)], dtype=int).reshape(n, n - 1)
    signs = np.array([(-1.0) ** k for k in range(n)])
    for a in (subsets, rows, signs):
        a.setflags(write=False)
    return subsets, rows, signs


def slice_vertices(A: npt.ArrayLike, C: npt.ArrayLike | None = None) -> np.ndarray:
    r"""Candidate vertices of ``{A a : C a = 0, 0 <= a <= 1}`` by exact slice enumeration.

    A vertex of ``{a in [0,1]^m : C a = 0}`` (rank C = k) has at most k fractional coordinates, so
    all vertices are found by choosing k free coordinates, setting the others to 0/1 and solving
    (book § methods-ffs). Costs ``C(m, k) * 2^(m-k)`` small solves, vectorised.

    Parameters
    ----------
    A : (3, m) array
        Force per tendon at maximal tension (N).
    C : (k, m) array or None
        Equality constraints; linearly dependent rows are allowed.

    Returns
    -------
    (P, 3) array
        Images ``A a`` of all slice vertices (a superset of the FFS vertices; duplicates possible).

    Notes
    -----
    The slice of the activation cube and its image are

    .. math::

        P = \{ a \in [0, 1]^m : C a = 0 \}, \qquad \mathrm{FFS} = A P = \{ A a : a \in P \}.

    With :math:`k = \operatorname{rank} C` (and :math:`C` replaced by an orthonormal basis of its
    row space), the candidates are, for every k-subset :math:`F` of the tendons with
    :math:`C_F` invertible and every :math:`a_{\bar F} \in \{0, 1\}^{m-k}` on the others,

    .. math::

        a_F = -C_F^{-1} C_{\bar F}\, a_{\bar F}, \qquad \text{kept if } 0 \le a_F \le 1,

    plus :math:`a = 0`; the result is :math:`\{ A a \}` over the kept candidates. For
    :math:`k = 0` it is the image of all :math:`2^m` corners of :math:`[0, 1]^m`.
    """
    A = np.asarray(A, dtype=float)
    m = A.shape[1]
    Ceff = _independent_rows(C, m)
    k = Ceff.shape[0]
    if k == 0:
        corners = np.array(list(itertools.product((0.0, 1.0), repeat=m)))
        return corners @ A.T
    # Only the null space of C matters here: solve with an orthonormal row basis, so that
    # badly scaled (even subnormal) constraint rows cannot turn the solves into inf/NaN.
    Ceff = np.linalg.svd(Ceff, full_matrices=False)[2][:k]
    # a = 0 always satisfies C a = 0: keeping it guarantees a non-empty candidate set.
    pts = [np.zeros((1, 3))]
    scale = 1.0
    for subset in itertools.combinations(range(m), k):
        free = list(subset)
        fixed = [j for j in range(m) if j not in free]
        Cf = Ceff[:, free]
        if numerical_rank(Cf, 1e-12) < k:
            continue
        pat = np.array(list(itertools.product((0.0, 1.0), repeat=len(fixed)))).reshape(-1, len(fixed))
        af = np.linalg.solve(Cf, -(Ceff[:, fixed] @ pat.T)).T  # (2^(m-k), k)
        tol = 1e-12 * max(1.0, scale)
        ok = np.all((af >= -tol) & (af <= 1 + tol), axis=1)
        a = np.zeros((int(ok.sum()), m))
        a[:, free] = np.clip(af[ok], 0.0, 1.0)
        a[:, fixed] = pat[ok]
        pts.append(a @ A.T)
    return np.vstack(pts)


def _independent_rows(C: npt.ArrayLike | None, m: int) -> np.ndarray:
    """Rows spanning the row space of C, scaled by its singular values ((r, m) array)."""
    if C is None:
        return np.zeros((0, m))
    C = np.asarray(C, dtype=float)
    if C.size == 0:
        return np.zeros((0, m))
    _, s, Vt = np.linalg.svd(C, full_matrices=False)
    if s[0] == 0.0:
        return np.zeros((0, m))
    r = int(np.count_nonzero(s > RANK_RTOL * s[0]))
    return s[:r, None] * Vt[:r]


#: Forces the engine computes exactly (N): every scaling law holds to round-off in this range, and
#: the volumes (N^3 for a force set, N^6 for a grasp wrench set) stay finite floating-point numbers.
FORCE_RANGE = (1e-40, 1e40)


def _check_matrix(name: str, M: Any, rows: int | None = None, cols: int | None = None) -> np.ndarray:
    arr = real_array(name, M)
    if arr.ndim != 2:
        raise ParameterError(f"{name} must be a 2-D array, got shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ParameterError(f"{name} must have {rows} rows, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ParameterError(f"{name} must have {cols} columns (one per tendon), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must be finite (no NaN or inf), got {arr!r}")
    return arr


def _readonly(x: npt.ArrayLike) -> np.ndarray:
    x = np.array(x, dtype=float, copy=True)
    x.setflags(write=False)
    return x


def _affine_extreme_points(P: np.ndarray, tol: float) -> tuple[np.ndarray, int, np.ndarray]:
    """Extreme points of a possibly lower-dimensional point cloud.

    Parameters
    ----------
    P : (p, 3) array
    tol : float
        Absolute length below which points coincide / extents vanish.

    Returns
    -------
    V : (v, 3) array
        Extreme points.
    d : int
        Dimension of the affine hull (0..3).
    Vt : (3, 3) array
        Orthonormal basis; its first d rows span the affine hull's directions.
    """
    # Deduplicate on rounded keys but keep the original points (rounding would add noise).
    _, first = np.unique(np.round(P / tol), axis=0, return_index=True)
    P = P[np.sort(first)]
    c = P.mean(axis=0)
    _, s, Vt = np.linalg.svd(P - c, full_matrices=True)
    s = np.r_[s, np.zeros(3 - len(s))]
    d = int(np.count_nonzero(s > max(tol, 1e-9 * s[0])))
    if d == 0:
        return P[:1], 0, Vt
    # Whiten along the principal axes (an affine map keeps the extreme points): Qhull's fixed
    # round-off fails on tiny (e.g. 1e-180) inputs and on very thin (aspect 1e-8) ones.
    X = (P - c) @ Vt[:d].T / s[:d]
    if d == 1:
        return P[[np.argmin(X[:, 0]), np.argmax(X[:, 0])]], 1, Vt
    return P[ConvexHull(X).vertices], d, Vt


@dataclass(frozen=True, eq=False)
class ForceSet:
    r"""A finger force set ``FFS = {A a : C a = 0, 0 <= a <= 1}`` (forces in N, contact frame).

    Construct with :meth:`from_basis`. Immutable; arrays are read-only.

    Attributes
    ----------
    A : (3, m) array
        Fingertip force per tendon at maximal tension (N), contact frame (x = inward normal).
    C : (k, m) array or None
        Equality (slice) constraints as given.
    normals : (K, 3) array
        Unit outward normals of an H-representation ``FFS = {f : normals @ f <= offsets}``.
        **Redundant rows are included** (HPSM returns every candidate normal); this is harmless for
        membership, MIV and halfspace intersection.
    offsets : (K,) array
        Offsets in N (all >= 0, since ``a = 0`` puts the origin in the FFS).
    miv : float
        Maximal isotropic value (N): radius of the largest origin-centred ball in the FFS; 0 if the
        origin is not interior (never NaN).
    degenerate : str or None
        ``None`` if the origin is interior (``miv > 0``), else why not: the FFS has an empty
        interior, or the origin lies on its boundary.
    interior_point : (3,) array or None
        A strictly interior point (the origin when ``miv > 0``), ``None`` for an empty interior.

    Notes
    -----
    With :math:`A \in \mathbb{R}^{3 \times m}` and the optional :math:`C \in \mathbb{R}^{k \times m}`,

    .. math::

        \mathrm{FFS} = \{ A a : C a = 0,\ 0 \le a \le 1 \}
                     = \{ f \in \mathbb{R}^3 : n_k \cdot f \le b_k \ \forall k \},

    with the unit ``normals`` :math:`n_k` and the ``offsets`` :math:`b_k \ge 0`. The MIV is the
    distance from the origin to the nearest facet plane,

    .. math::

        \mathrm{MIV} = \min_k b_k
        = \max \{ r \ge 0 : \lVert f \rVert \le r \Rightarrow f \in \mathrm{FFS} \},

    reported as 0 when the origin is not interior (book § fast-hpsm).
    """

    A: np.ndarray
    C: np.ndarray | None
    normals: np.ndarray
    offsets: np.ndarray
    miv: float
    degenerate: str | None
    interior_point: np.ndarray | None
    _constraints: np.ndarray  # independent rows spanning the row space of C, (r, m)

    @classmethod
    def from_basis(cls, A: npt.ArrayLike, C: npt.ArrayLike | None = None) -> ForceSet:
        r"""Build the FFS from force basis vectors and optional slice constraints.

        Parameters
        ----------
        A : (3, m) array_like
            Force per tendon at maximal tension (N), columns = tendons.
        C : (k, m) array_like or None
            Equality constraints ``C a = 0`` (e.g. the human index tau_y row, in N m; robot
            ``N_l^T R F0``). Dependent rows are allowed.

        Returns
        -------
        ForceSet

        Raises
        ------
        ParameterError (a ValueError)
            Wrong shapes, NaN, inf or complex entries, or tendon forces outside :data:`FORCE_RANGE`.

        Notes
        -----
        The FFS is the :math:`f`-slice at zero of the (3+k)-D zonotope of :math:`[A; C]`,

        .. math::

            \mathrm{FFS} = \{ f : (f, 0) \in Z' \}, \qquad
            Z' = \Big\{ \begin{pmatrix} A \\ C \end{pmatrix} a : a \in [0, 1]^m \Big\},

        so restricting the :func:`hpsm` H-representation :math:`c \cdot z \le h(c)` of :math:`Z'`
        to :math:`z = (f, 0)` gives :math:`c_f \cdot f \le h(c)` (:math:`c_f` the force part of
        :math:`c`), normalised to :math:`n = c_f / \lVert c_f \rVert`,
        :math:`b = h(c) / \lVert c_f \rVert`. Only the null space of :math:`C` matters, so
        :math:`C` is replaced by an orthonormal basis of its row space scaled to the largest force
        column (book § fast-hpsm).
        """
        A = _check_matrix("A", A, rows=3)
        m = A.shape[1]
        if m < 1:
            raise ParameterError(f"A must have at least one column (tendon), got shape {A.shape}")
        if C is not None:
            C = _check_matrix("C", C, cols=m)
        amax = float(np.max(np.abs(A))) if A.size else 0.0
        # the norm of A / amax cannot underflow or overflow where A's own would (1e-200, 1e200)
        big = amax * float(np.max(np.linalg.norm(A / amax, axis=0))) if amax > 0 else 0.0
        if big != 0.0 and not FORCE_RANGE[0] <= big <= FORCE_RANGE[1]:
            raise ParameterError(f"A: the largest tendon force is {big:.3g} N, outside the range the engine "
                                 f"computes exactly, [{FORCE_RANGE[0]:g}, {FORCE_RANGE[1]:g}] N; express the "
                                 "forces in other units (every result scales linearly with them)")
        Ceff = _independent_rows(C, m)
        k = Ceff.shape[0]
        fscale = float(np.linalg.norm(A, axis=0).sum())  # largest reachable force magnitude, N
        # Only the null space of C matters, so the constraint rows may be rescaled freely: give
        # them the size of the force rows (an orthonormal basis times the largest force), so that
        # HPSM's absolute threshold is not fooled by mixed units (N m against N, or 1 against 1e-7).
        if k:
            Cunit = np.linalg.svd(Ceff, full_matrices=False)[2][:k]
            G = np.vstack([A, Cunit * float(np.max(np.linalg.norm(A, axis=0)))])
        else:
            G = A
        rank = numerical_rank(G)
        if fscale == 0.0 or rank < 3 + k:
            # Some nonzero w has w^T A in the row space of C, so w . f = 0 on the FFS: it is flat.
            reason = (f"empty interior: rank [A; C] = {rank} < {3 + k}, "
                      "the force set lies in a plane, line or point")
            return cls._flat(A, C, Ceff, reason, fscale)
        rows_ = _slice_rows(*hpsm(G))
        if rows_ is None:
            return cls._flat(A, C, Ceff, "empty interior: no facet normal survives the rank "
                             "threshold (numerically flat force set)", fscale)
        normals, offsets = rows_
        miv = float(offsets.min())
        if miv > 1e-12 * fscale:
            return cls(_readonly(A), None if C is None else _readonly(C), _readonly(normals),
                       _readonly(offsets), miv, None, _readonly(np.zeros(3)), _readonly(Ceff))
        # Origin not interior: decide "boundary" vs "empty interior" by an explicit Chebyshev LP.
        x, t = _chebyshev_center(normals, offsets)
        if t > 1e-9 * fscale:
            return cls(_readonly(A), None if C is None else _readonly(C), _readonly(normals),
                       _readonly(offsets), 0.0,
                       "origin on the boundary of the force set (MIV = 0)", _readonly(x),
                       _readonly(Ceff))
        return cls._flat(A, C, Ceff, "empty interior: the slice is lower-dimensional "
                         f"(largest inscribed ball radius {abs(t):.3g} N)", fscale)

    @classmethod
    def _flat(cls, A: np.ndarray, C: np.ndarray | None, Ceff: np.ndarray, reason: str,
              fscale: float) -> ForceSet:
        """FFS with empty interior: H-representation from its (exact) slice vertices."""
        tol = 1e-9 * max(fscale, 1e-300)
        V, d, Vt = _affine_extreme_points(slice_vertices(A, Ceff), tol)
        c0 = V.mean(axis=0)
        rows: list[np.ndarray] = []
        offs: list[float] = []
        for w in Vt[d:]:  # equalities w . f = w . c0 as two inequalities
            rows += [w, -w]
            offs += [w @ c0, -(w @ c0)]
        if d == 1:
            u = Vt[0]
            rows += [u, -u]
            offs += [np.max(V @ u), np.max(-V @ u)]
        elif d == 2:
            X = (V - c0) @ Vt[:2].T
            X = X / np.abs(X).max()  # unit extent: avoids underflow in the edge norms
            for i in range(len(X)):  # V is in hull order: consecutive points are edges
                e = X[(i + 1) % len(X)] - X[i]
                nrm = np.array([e[1], -e[0]]) / np.linalg.norm(e)
                if nrm @ (X.mean(axis=0) - X[i]) > 0:
                    nrm = -nrm
                w = nrm @ Vt[:2]
                rows.append(w)
                offs.append(w @ V[i])
        elif d == 3:  # thinner than the LP tolerance but not flat to the SVD: use its hull
            # hull in whitened principal coordinates (tiny or thin sets defeat Qhull's fixed
            # round-off), facets mapped back: n . X + b <= 0 with X = (f - c0) W
            sv = np.linalg.svd(V - c0, compute_uv=False)
            W = Vt[:3].T / sv[:3]
            eq = ConvexHull((V - c0) @ W).equations
            a = eq[:, :3] @ W.T
            b = a @ c0 - eq[:, 3]
            t = np.max(np.abs(a), axis=1)  # W may be huge: normalise without squaring overflow
            a, b = a / t[:, None], b / t
            na = np.linalg.norm(a, axis=1)
            rows, offs = list(a / na[:, None]), list(b / na)
        obj = cls(_readonly(A), None if C is None else _readonly(C),
                  _readonly(np.array(rows, dtype=float).reshape(-1, 3)),
                  _readonly(np.array(offs, dtype=float)), 0.0, reason, None, _readonly(Ceff))
        object.__setattr__(obj, "_flat_vertices", _readonly(V))
        return obj

    @functools.cached_property
    def vertices(self) -> np.ndarray:
        """(V, 3) array: the FFS vertices (N), deduplicated."""
        if self.interior_point is None:
            return self.__dict__["_flat_vertices"]
        # Exact slice enumeration rather than a halfspace intersection of the H-representation:
        # every candidate is a combination of generators (exact to round-off), and thin sets
        # (aspect ratio 1e-8) do not defeat Qhull's dual step.  At most C(m, k) 2^(m-k) points.
        tol = 1e-12 * max(float(np.linalg.norm(self.A, axis=0).sum()), 1e-300)
        V, _, _ = _affine_extreme_points(slice_vertices(self.A, self._constraints), tol)
        return _readonly(V)

    @functools.cached_property
    def volume(self) -> float:
        """float: FFS volume (N^3); 0 for an empty interior."""
        if self.interior_point is None:
            return 0.0
        return float(ConvexHull(self.vertices).volume)

    @property
    def constraints(self) -> np.ndarray:
        """(r, m) array: independent rows spanning the row space of ``C`` (r = rank C)."""
        return self._constraints

    def contains(self, points: npt.ArrayLike, tol: float = 1e-9) -> bool | np.ndarray:
        """Membership test.

        Parameters
        ----------
        points : (3,) or (P, 3) array_like
            Forces (N) in the contact frame.
        tol : float
            Absolute slack (N) on every inequality.

        Returns
        -------
        bool or (P,) bool array
        """
        p = np.asarray(points, dtype=float)
        single = p.ndim == 1
        p = np.atleast_2d(p)
        if p.shape[1] != 3:
            raise ParameterError(f"points must have shape (3,) or (P, 3), got {np.shape(points)}")
        ok = np.all(p @ self.normals.T - self.offsets <= tol, axis=1)
        return bool(ok[0]) if single else ok


def forcesets_from_basis(As: Sequence[npt.ArrayLike], Cs: Sequence[npt.ArrayLike | None]) -> list[ForceSet]:
    r"""Many :meth:`ForceSet.from_basis` at once: each result equals ``ForceSet.from_basis(A, C)``.

    Parameters
    ----------
    As : sequence of (3, m) array_like
        Force basis of each finger (N); ``m`` may differ between fingers.
    Cs : sequence of (k, m) array_like or None
        Slice constraints of each finger (same length as ``As``).

    Returns
    -------
    list of ForceSet
        In input order.

    Raises
    ------
    ParameterError (a ValueError)
        As :meth:`ForceSet.from_basis` for the first bad finger (``As`` and ``Cs`` of different
        lengths named as such).

    Notes
    -----
    Fingers of the same shape are stacked and their singular value decompositions and HPSM minors
    computed by one stacked LAPACK call each, which factors every matrix on its own exactly as the
    single call does; every remaining step runs per finger with the code of
    :meth:`ForceSet.from_basis`, so each result is bit for bit the single-finger one. A finger whose
    force set is not of full dimension with the origin interior, or whose constraint rows are
    dependent, or whose input is malformed, is built by :meth:`ForceSet.from_basis` itself (the
    exact path, with its errors and degenerate-set handling): never a silently different set.
    """
    if len(As) != len(Cs):
        raise ParameterError(f"As and Cs must have the same length, got {len(As)} and {len(Cs)}")
    out: list[ForceSet | None] = [None] * len(As)
    groups: dict[tuple[int, int], list[int]] = {}
    arrays: list[tuple[np.ndarray, np.ndarray] | None] = [None] * len(As)
    for i, (A, C) in enumerate(zip(As, Cs)):
        a = np.asarray(A)
        c = None if C is None else np.asarray(C)
        if (a.dtype != np.float64 or a.ndim != 2 or a.shape[0] != 3 or a.shape[1] < 1 or c is None
                or c.dtype != np.float64 or c.ndim != 2 or c.shape[0] < 1 or c.shape[1] != a.shape[1]):
            out[i] = ForceSet.from_basis(A, C)  # the exact path validates and handles every other case
            continue
        arrays[i] = (a, c)
        groups.setdefault((a.shape[1], c.shape[0]), []).append(i)
    for (m, kc), idx in groups.items():
        A3 = np.stack([arrays[i][0] for i in idx])  # type: ignore[index]
        C3 = np.stack([arrays[i][1] for i in idx])  # type: ignore[index]
        fine = np.all(np.isfinite(A3), axis=(1, 2)) & np.all(np.isfinite(C3), axis=(1, 2))
        amax = np.max(np.abs(A3), axis=(1, 2))
        fine &= amax > 0.0
        # _independent_rows: SVD of C, kept rows above RANK_RTOL of the largest singular value
        _, sC, VtC = np.linalg.svd(np.where(fine[:, None, None], C3, 1.0), full_matrices=False)
        fine &= (sC[:, 0] != 0.0) & np.all(sC > RANK_RTOL * sC[:, :1], axis=1)  # rank C = kc
        Ceff3 = sC[:, :, None] * VtC
        Cunit3 = np.linalg.svd(Ceff3, full_matrices=False)[2][:, :kc]
        # ``svd`` of a stack factors each matrix on its own: the same bits as the single call
        # the largest tendon force of every finger at once, as from_basis computes it (of A / amax)
        with np.errstate(invalid="ignore", divide="ignore"):
            big = amax * np.max(np.linalg.norm(A3 / amax[:, None, None], axis=1), axis=1)
        for j, i in enumerate(idx):
            if not fine[j]:
                out[i] = ForceSet.from_basis(As[i], Cs[i])
            elif not FORCE_RANGE[0] <= big[j] <= FORCE_RANGE[1]:
                out[i] = ForceSet.from_basis(As[i], Cs[i])  # raises the range error
        todo = [(j, i) for j, i in enumerate(idx) if out[i] is None]
        if not todo:
            continue
        js = np.array([j for j, _ in todo])
        colmax = np.max(np.linalg.norm(A3[js], axis=1), axis=1)  # largest force column per finger
        G3 = np.concatenate([A3[js], Cunit3[js] * colmax[:, None, None]], axis=1)  # (T, 3 + kc, m)
        sv = np.linalg.svd(G3, compute_uv=False)
        full = (sv[:, 0] != 0.0) & (np.count_nonzero(sv > RANK_RTOL * sv[:, :1], axis=1) == 3 + kc)
        n = 3 + kc
        subsets, rows, signs = _hpsm_indices(n, m)
        big3 = np.max(np.abs(G3), axis=(1, 2))
        Gs3 = np.ldexp(G3, -np.frexp(big3)[1][:, None, None])
        minors = np.transpose(Gs3[:, rows][:, :, :, subsets], (0, 1, 3, 2, 4))  # (T, n, S, n-1, n-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            dets = np.linalg.det(minors)  # (T, n, S)
        if subsets.size == 0:
            for _, i in todo:
                out[i] = ForceSet.from_basis(As[i], Cs[i])
            continue
        rows_ = _slice_rows_stacked(*_hpsm_rows_stacked(dets, signs, G3, Gs3, HPSM_ABS_TOL))
        fscale = np.linalg.norm(A3[js], axis=1).sum(axis=1)  # (T,)
        for t, (j, i) in enumerate(todo):
            row = rows_[t]
            if not full[t] or row is None:
                out[i] = ForceSet.from_basis(As[i], Cs[i])
                continue
            normals, offsets = row
            miv = float(offsets.min())
            if not miv > 1e-12 * float(fscale[t]):
                out[i] = ForceSet.from_basis(As[i], Cs[i])  # origin on the boundary or flat: exact path
                continue
            Ceff = Ceff3[j]
            out[i] = ForceSet(_readonly(A3[j]), _readonly(C3[j]), _readonly(normals), _readonly(offsets), miv, None,
                              _readonly(np.zeros(3)), _readonly(Ceff))
    return cast("list[ForceSet]", out)


def _chebyshev_center(normals: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and radius of the largest ball in ``{f : normals @ f <= offsets}`` (unit rows)."""
    # variables (f, t): maximise t subject to normals @ f + t <= offsets, 0 <= t.
    nrow = len(offsets)
    res = linprog(np.r_[0.0, 0.0, 0.0, -1.0], A_ub=np.hstack([normals, np.ones((nrow, 1))]),
                  b_ub=offsets, bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    if res.status != 0:
        return np.zeros(3), 0.0
    return res.x[:3], float(res.x[3])
