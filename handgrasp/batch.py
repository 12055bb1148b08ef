"""Batch evaluation of the grasp quality: :func:`grasp_quality` for many designs at once.

:func:`grasp_quality_batch` evaluates the same exact fast method as :func:`handgrasp.grasp_quality`
(book § fast-volume: Fubini + 2-D mixed areas for the volume; book § fast-inradius: a finite
candidate set of GWS facet normals for r_ball) on a list of ``(index, thumb)`` pairs. The mathematics is unchanged;
only the bookkeeping differs, so that the per-call Python and numpy overhead (most of the cost of
one evaluation on these tiny inputs) is paid once per batch instead of once per design:

* **per settings** (shared by every pair): the pinch geometry ``pinch_constants`` (cached by
  :mod:`handgrasp.quality`) and the friction pyramid;
* **per distinct finger** (a ForceSet object, keyed by identity within the call): ``S3 = FFS ∩
  pyramid`` with its boundary triangulation, for all fingers at once without Qhull
  (:mod:`handgrasp.s3batch`; a finger it cannot certify, or whose S3 has no interior, gets
  :func:`grasp.contact_hull`, i.e. exactly grasp_quality's S3, reason or Qhull error); then, padded
  over the fingers, the S4 vertices, the facet list of S4 and the tetrahedral integrals;
* **per finger role** (index or thumb: the contact maps differ): the shadow pi A of S3 (area, first
  moment and edge normals from the triangulation and its silhouette, no 2-D hull), the direction
  classes of the facets (:func:`quality._axes` on padded rows), the lifted facet functionals and the
  wrench vertices. A finger that appears in several pairs (crossover grids, MCMC chains) is
  processed once per chunk;
* **per pair**, vectorised over chunks of pairs cut by a cost model (:func:`_chunks`): the projection envelopes B_j(nu)
  (from the S3 triangulation, no hull), the volume, the screened (c)/(d) candidates (the 4 best of
  every direction class, as in :func:`quality.fast_metrics`) and the direct re-evaluation of all
  candidates from the wrench vertices.

The padded operations keep the order of facets, nodes and candidates of quality.py, but the S3
triangulation and round-off differ, so exact ties between symmetric facets may pick another
weakest direction attaining the same r_ball. The pinch constants, tolerances, degenerate reasons and
the kernels that are the same computation in both live in :mod:`handgrasp._fastpath`; each padded
function here names its per-pair twin in quality.py.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Sequence
from typing import Any, cast

import numpy as np
from scipy.spatial import ConvexHull

from . import s3batch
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
from .forceset import RANK_RTOL, ForceSet
from .grasp import NORMAL, contact_hull
from .quality import GraspQuality, characteristic_length, degeneracy, fast_metrics
from .settings import GraspModel, resolve_model

__all__ = ["grasp_quality_batch"]

#: Batches with at most this many non-degenerate pairs are evaluated pair by pair (fast_metrics,
#: exactly grasp_quality): below ~3 pairs that is cheaper than the padded kernel.
_SMALL_BATCH = 2
#: S3 by the vectorised construction of :mod:`handgrasp.s3batch` (False: Qhull for every finger,
#: as grasp_quality does).
_QHULL_FREE_S3 = True


def grasp_quality_batch(pairs: Iterable[Sequence[ForceSet]], grasp_model: GraspModel | None = None
                        ) -> list[GraspQuality]:
    r"""Grasp quality of many two-finger pinches, identical to :func:`grasp_quality` per pair.

    Parameters
    ----------
    pairs : iterable of (ForceSet, ForceSet)
        ``(index, thumb)`` finger force sets (N, contact frames), B pairs. The same ForceSet object
        may appear in several pairs (and in both roles): its per-finger work is done once.
    grasp_model : GraspModel or None
        Grasp model shared by every pair, as in :func:`handgrasp.grasp_quality` (``None``: the paper
        scenario's).

    Returns
    -------
    list of GraspQuality
        B results in input order, each equal to ``grasp_quality(index, thumb, grasp_model)`` (fast
        method) up to round-off: value, ball_radius, characteristic_length and volume agree to
        ~1e-12 relative (the test suite demands 1e-9), the ``degenerate`` reasons are the same strings,
        ``weakest_direction`` is a facet normal attaining r_ball (the same one except for exact ties).
        ``method`` is "fast" and ``qhull_options`` None.

    Raises
    ------
    ParameterError (a ValueError)
        A bad setting (named, as by :func:`grasp_quality`), ``pairs`` not iterable, or an element that
        is not an ``(index, thumb)`` tuple/list of two ForceSets (the message names its position,
        e.g. ``pairs[3]``). Nothing is evaluated then.
    scipy.spatial.QhullError
        Only where :func:`grasp_quality` would raise it for that pair (first such pair in input
        order); the batch is then not returned.

    Notes
    -----
    For every pair :math:`b`, the quantities of :func:`grasp_quality` (book § methods-gws,
    § fast-steps), with :math:`S_4` the soft-contact set of a finger force set:

    .. math::

        \mathrm{GWS}_b = G_{\mathrm{index}} S_4(\mathrm{index}_b) \oplus G_{\mathrm{thumb}} S_4(\mathrm{thumb}_b),
        \qquad
        \mathrm{GQ}_b = r_{\mathrm{ball}}(\mathrm{GWS}_b)
            + \left( \frac{6 \operatorname{vol}_6 \mathrm{GWS}_b}{\pi^3} \right)^{1/6} .

    Degenerate pairs (a force set with MIV 0 or an empty interior, ``mu = 0``, ``torsion_ratio = inf``,
    an empty contact set, or the origin outside the GWS) give the same GraspQuality as
    :func:`grasp_quality`. Pairs are evaluated in chunks of at most 512 pairs, cut by size where that
    saves time (:func:`_chunks`), so memory stays O(chunk * n^2) for n ~ the number of S3 boundary
    triangles (tens); any batch size is fine. Per-finger work is shared within one call, and a finger's
    S3 is kept while its ForceSet lives (ForceSets are immutable). Single-threaded (numpy/scipy only);
    the amortised cost is ~0.3-0.8 ms per evaluation against ~2 ms for a grasp_quality call
    (``benchmarks/bench_batch.py``); batches of one or two non-degenerate pairs are simply evaluated by
    grasp_quality's own code. On a shared machine, single-threaded BLAS (``OPENBLAS_NUM_THREADS=1``) is
    markedly faster for these tiny matrix products.
    """
    model = resolve_model(grasp_model)
    items = _check_pairs(pairs)
    # cast (typing only) at the returns: every entry is set before the list is returned
    out: list[GraspQuality | None] = [None] * len(items)

    def result(k: int, rb: float, vol: float, wd: np.ndarray | None, reason: str | None) -> None:
        cl = characteristic_length(vol)
        out[k] = GraspQuality(rb, cl, rb + cl, vol, wd, reason, "fast", None, model)

    todo: list[int] = []
    for k, (a, b) in enumerate(items):
        reason = degeneracy(a, b, model)
        if reason is not None:
            out[k] = GraspQuality(0.0, 0.0, 0.0, 0.0, None, reason, "fast", None, model)
        else:
            todo.append(k)
    if not todo:
        return cast("list[GraspQuality]", out)
    cst = pinch_constants(model)
    if cst is None:
        for k in todo:
            result(k, 0.0, 0.0, None, RANK_REASON)
        return cast("list[GraspQuality]", out)
    if len(todo) <= _SMALL_BATCH or not (cst[1]["x_torsion_free"] and cst[2]["x_torsion_free"]):
        # a tiny batch (the padded kernel's fixed cost is a few ms), or not the antipodal pinch
        for k in todo:
            result(k, *fast_metrics(items[k][0], items[k][1], model))
        return cast("list[GraspQuality]", out)

    # ---- per distinct finger: S3 and its triangulation (vectorised, Qhull where needed), rank test
    slot: dict[int, int]
    fingers: list[ForceSet]
    slot, fingers = {}, []
    for k in todo:
        for fs in items[k]:
            if id(fs) not in slot:
                slot[id(fs)] = len(fingers)
                fingers.append(fs)
    # a finger's S3 is computed once per ForceSet (_S3_MEMO), so a chain's fixed finger is not redone
    memo_key = (model.mu, model.cone_sides, model.cone)
    hulls: list[s3batch.S3Hull | None] = [None] * len(fingers)
    full = np.zeros(len(fingers), dtype=bool)
    fresh = []
    for n, fs in enumerate(fingers):
        kept = _s3_memo(fs).get(memo_key)
        if kept is None:
            fresh.append(n)
        else:
            hulls[n], full[n] = kept
    if fresh and _QHULL_FREE_S3:
        for n, h in zip(fresh, s3batch.contact_sets([fingers[n] for n in fresh], cst["pyramid"])):
            hulls[n] = h
        full[fresh] = _full_rank([hulls[n] for n in fresh])
    errors: dict[int, Exception] = {}
    for n in fresh:
        fs = fingers[n]
        # Qhull (exactly grasp_quality's S3) where the vectorised S3 was not certified, and where
        # it has no interior, so that the degenerate reason or the Qhull error is grasp_quality's
        if hulls[n] is None or not full[n]:
            try:
                hulls[n] = contact_hull(fs.normals, fs.offsets, 0.5 * fs.miv * NORMAL, cst["pyr_hs"])
                full[n] = _full_rank([hulls[n]])[0]
            except Exception as exc:  # raised below only where grasp_quality would raise it
                errors[n] = exc
                hulls[n] = None
                continue
        _s3_memo(fs)[memo_key] = (hulls[n], bool(full[n]))
    ok_pairs: list[tuple[int, int, int]] = []
    for k in todo:
        si, st = slot[id(items[k][0])], slot[id(items[k][1])]
        for name, s in (("index", si), ("thumb", st)):
            if s in errors:
                raise errors[s]
            if not full[s]:
                result(k, 0.0, 0.0, None, EMPTY_CONTACT_REASON.format(name=name))
                break
        else:
            ok_pairs.append((k, si, st))

    # ---- chunks of pairs by the cost model (padding to the chunk's largest finger)
    # cast: typing only; the hulls read (those of the fingers of ok_pairs: full rank) are not None
    for chunk in _chunks(ok_pairs, cast("list[s3batch.S3Hull]", hulls)):
        fidx = np.unique([s for _, si, st in chunk for s in (si, st)])
        local = {int(f): n for n, f in enumerate(fidx)}
        fd = _finger_stage([cast("s3batch.S3Hull", hulls[f]) for f in fidx], cst["mu_rot"])
        units: dict[int, dict[str, np.ndarray]]
        pidx: dict[int, np.ndarray]
        units, pidx = {}, {}
        for role, col in ((1, 1), (2, 2)):
            idx = np.array([local[c[col]] for c in chunk])
            uniq, inv = np.unique(idx, return_inverse=True)
            units[role] = _role_stage(fd, uniq, cst[role], cst["mu_rot"])
            pidx[role] = inv
        rb, vol, wd = _pair_stage(units, pidx, cst)
        for n, (k, _, _) in enumerate(chunk):
            if wd[n] is None:
                result(k, 0.0, float(vol[n]), None, NOT_INTERIOR_REASON)
            else:
                result(k, float(rb[n]), float(vol[n]), wd[n], None)
    return cast("list[GraspQuality]", out)


#: The S3 hulls already computed per finger force set, by (mu, cone sides, cone kind): a function of the
#: finger and the pyramid alone (ForceSets are immutable), kept while the ForceSet lives, as
#: :data:`handgrasp.quality._BLOCKS` keeps the per-pair path's blocks.
_S3_MEMO: weakref.WeakKeyDictionary[ForceSet, dict[tuple[float, int, str], tuple[s3batch.S3Hull | None, bool]]] = \
    weakref.WeakKeyDictionary()


def _s3_memo(fs: ForceSet) -> dict[tuple[float, int, str], tuple[s3batch.S3Hull | None, bool]]:
    """The S3 hulls already computed for ``fs``."""
    memo = _S3_MEMO.get(fs)
    if memo is None:
        memo = _S3_MEMO[fs] = {}
    return memo


#: Largest number of pairs evaluated in one padded chunk (memory: O(chunk * n^2)).
_CHUNK = 512
#: The cost model that cuts a batch into chunks, in ms of one core: a chunk of P pairs padded to
#: n boundary triangles costs ``_CHUNK_FIXED + P * (_PAIR_COST + _PAIR_COST_N2 * n**2)``. Measured on
#: the paper's Monte Carlo designs with their S3 memoised (``benchmarks/bench_chunks.py``): about
#: 3.7 ms per chunk whatever its size (hundreds of numpy calls), 0.10 ms per pair at 14 triangles and
#: 0.22 ms at 22-36. Fixed numbers, not a run-time measurement, so the chunks (hence the last bits of
#: every result) are a function of the batch alone.
_CHUNK_FIXED = 3.7
_PAIR_COST = 0.09
_PAIR_COST_N2 = 1.15e-4


def _chunks(ok_pairs: list[tuple[int, int, int]], hulls: Sequence[s3batch.S3Hull]
            ) -> list[list[tuple[int, int, int]]]:
    """Split ``(k, index slot, thumb slot)`` triples into the chunks of least modelled cost (``hulls`` by slot).

    The pairs are sorted by size (the larger S3 triangulation of the two fingers), and the sorted
    list is cut where the cost model (:data:`_CHUNK_FIXED` per chunk, the padded size per pair) is
    least: a chunk pays the fixed cost once, and pads each of its pairs to its largest. Cuts fall
    between runs of equal size only (cutting inside a run never lowers the cost), found by dynamic
    programming over the runs; a chunk of more than :data:`_CHUNK` pairs is then cut into equal parts.
    """
    if not ok_pairs:
        return []
    size = np.array([max(len(hulls[si][1]), len(hulls[st][1])) for _, si, st in ok_pairs])
    order = np.argsort(size, kind="stable")
    sizes, counts = np.unique(size, return_counts=True)  # the runs, ascending
    ends = np.cumsum(counts)
    G = len(sizes)
    # best[g]: least cost of the first g runs; cut[g]: where the last chunk of that optimum starts
    best, cut = np.zeros(G + 1), [0] * (G + 1)
    first = np.concatenate([[0], ends[:-1]])  # the first pair of each run
    per_pair = _PAIR_COST + _PAIR_COST_N2 * sizes.astype(float) ** 2
    for g in range(1, G + 1):
        c = best[:g] + _CHUNK_FIXED + (ends[g - 1] - first[:g]) * per_pair[g - 1]
        cut[g] = int(np.argmin(c))  # the first least (ties: the longest last chunk)
        best[g] = c[cut[g]]
    bounds = [G]
    while bounds[-1]:
        bounds.append(cut[bounds[-1]])
    starts = [int(first[h]) if h < G else int(ends[-1]) for h in reversed(bounds)]
    chunks: list[list[tuple[int, int, int]]] = []
    for a, b in zip(starts[:-1], starts[1:]):
        k = -(-(b - a) // _CHUNK)
        for i in range(k):
            part = order[a + (b - a) * i // k:a + (b - a) * (i + 1) // k]
            chunks.append([ok_pairs[n] for n in part])
    return chunks


def _full_rank(hulls: Sequence[s3batch.S3Hull | None]) -> np.ndarray:
    """``numerical_rank(s3 - s3.mean(axis=0)) >= 3`` for every S3 at once (False where None)."""
    ok = [n for n, h in enumerate(hulls) if h is not None]
    full = np.zeros(len(hulls), dtype=bool)
    if not ok:
        return full
    # cast: typing only; the entries ``ok`` are not None
    nV = np.array([len(cast("s3batch.S3Hull", hulls[n])[0]) for n in ok])
    S = _pad_rows([cast("s3batch.S3Hull", hulls[n])[0] for n in ok], int(nV.max()))
    vmask = np.arange(S.shape[1])[None, :] < nV[:, None]
    p0 = np.where(vmask[..., None], S, 0.0).sum(axis=1) / nV[:, None]
    cen = np.where(vmask[..., None], S - p0[:, None, :], 0.0)  # zero rows do not change the rank
    sv = np.linalg.svd(cen, compute_uv=False)  # (F, 3)
    rank = np.where(sv[:, 0] == 0.0, 0, np.count_nonzero(sv > RANK_RTOL * sv[:, :1], axis=1))
    full[ok] = rank >= 3
    return full


def _check_pairs(pairs: Iterable[Sequence[ForceSet]]) -> list[Sequence[ForceSet]]:
    if isinstance(pairs, (str, bytes, ForceSet)):
        raise ParameterError(f"pairs must be an iterable of (index, thumb) ForceSet pairs, got "
                             f"{type(pairs).__name__}")
    try:
        items = list(pairs)
    except TypeError:
        raise ParameterError(f"pairs must be an iterable of (index, thumb) ForceSet pairs, got "
                             f"{type(pairs).__name__}") from None
    for k, p in enumerate(items):
        if not isinstance(p, (tuple, list)) or len(p) != 2:
            raise ParameterError(f"pairs[{k}] must be an (index, thumb) pair of handgrasp.ForceSet, "
                                 f"got {type(p).__name__}"
                                 + (f" of length {len(p)}" if isinstance(p, (tuple, list)) else ""))
        for name, fs in zip(("index", "thumb"), p):
            if not isinstance(fs, ForceSet):
                raise ParameterError(f"pairs[{k}]: {name} must be a handgrasp.ForceSet, got "
                                     f"{type(fs).__name__}")
    return items


# --------------------------------------------------------------------------------------------
# padded helpers

def _pad_rows(arrays: Sequence[np.ndarray], width: int, fill_first: bool = True) -> np.ndarray:
    """Stack ragged (n_i, ...) arrays into (B, width, ...): padding repeats row 0 (or zeros)."""
    a0 = arrays[0]
    out = np.zeros((len(arrays), width) + a0.shape[1:], dtype=a0.dtype)
    for b, a in enumerate(arrays):
        n = len(a)
        out[b, :n] = a
        if fill_first and n < width:
            out[b, n:] = a[0]
    return out


# --------------------------------------------------------------------------------------------
# per finger (role-independent)

def _finger_stage(hulls: Sequence[s3batch.S3Hull], mu_rot: float) -> dict[str, Any]:
    """Padded S3 / S4 / facet data of some fingers.

    Padded twin of :func:`handgrasp.quality._finger_facets` (with :func:`grasp.soft_contact_vertices`).

    Layouts: vertices (F, Vmax), padded with vertex 0; S4 rows (F, 2 Vmax): top copies
    ``(v, +mu_rot n.v)`` then bottom ``(v, -mu_rot n.v)`` (apex once, as
    :func:`grasp.soft_contact_vertices`); facets (F, Tmax + 2): the boundary triangles' side facets
    then, at Tmax and Tmax + 1, the two torsion facets (the relative order of quality.py).
    """
    F = len(hulls)
    nV = np.array([len(h[0]) for h in hulls])
    nT = np.array([len(h[1]) for h in hulls])
    Vmax, Tmax = int(nV.max()), int(nT.max())
    S = _pad_rows([h[0] for h in hulls], Vmax)  # (F, Vmax, 3), padding = vertex 0
    TRI = _pad_rows([h[1] for h in hulls], Tmax, fill_first=False)  # padding = (0, 0, 0)
    A3 = _pad_rows([h[2] for h in hulls], Tmax, fill_first=False)  # padding = 0
    vol3 = np.array([h[3] for h in hulls], dtype=float)
    vmask = np.arange(Vmax)[None, :] < nV[:, None]
    tmask = np.arange(Tmax)[None, :] < nT[:, None]

    # S4 vertices (soft_contact_vertices)
    fn = S[..., 0]  # = s3 @ NORMAL
    scale = np.maximum(np.where(vmask[..., None], np.abs(S), 0.0).max(axis=(1, 2)), 1e-300)
    apex = np.abs(fn) <= 1e-12 * scale[:, None]
    S4 = np.empty((F, 2 * Vmax, 4))
    S4[:, :Vmax, :3] = S
    S4[:, :Vmax, 3] = mu_rot * fn
    S4[:, Vmax:, :3] = S
    S4[:, Vmax:, 3] = -mu_rot * fn
    s4mask = np.concatenate([vmask, vmask & ~apex], axis=1)
    S4 = np.where(s4mask[..., None], S4, S4[:, :1, :])  # padding = first (valid) row

    # facets of S4 (as quality._finger_facets)
    rows = np.arange(F)[:, None]
    t0, t1, t2 = S[rows, TRI[..., 0]], S[rows, TRI[..., 1]], S[rows, TRI[..., 2]]  # (F, Tmax, 3)
    c = cross3(t1 - t0, t2 - t0)
    area = 0.5 * np.sqrt(_dot(c, c))
    tsum = t0 + t1 + t2
    g = tsum / 3.0
    p0 = np.where(vmask[..., None], S, 0.0).sum(axis=1) / nV[:, None]  # (F, 3) = s3.mean(axis=0)
    q0 = p0[:, None, :]
    tv = np.abs(_dot(cross3(t1 - q0, t2 - q0), t0 - q0)) / 6
    tc = (tsum + q0) / 4
    int_nf = np.where(tmask, tv * tc[..., 0], 0.0).sum(axis=1)
    vol4 = 2.0 * mu_rot * int_nf
    side_w = np.where(tmask, 2.0 * mu_rot * area * np.maximum(g[..., 0], 0.0), 0.0)
    tors_eta, q = torsion_facets(mu_rot)
    E = Tmax + 2
    eta = np.zeros((F, E, 4))
    eta[:, :Tmax, :3] = A3
    eta[:, Tmax:] = tors_eta
    vol3c = np.empty((F, E))
    vol3c[:, :Tmax] = side_w
    vol3c[:, Tmax:] = (vol3 * q)[:, None]
    emask = np.concatenate([tmask, np.ones((F, 2), dtype=bool)], axis=1)
    return dict(S=S, S3T=np.ascontiguousarray(np.swapaxes(S, 1, 2)), nV=nV, TRI=TRI, A3=A3, tmask=tmask,
                t=(t0, t1, t2), g=g, S4=S4, vol4=vol4, eta=eta, vol3c=vol3c, emask=emask)


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot product over the last axis."""
    return np.einsum("...i,...i->...", u, v)


def _support_s4(phi: np.ndarray, S3T: np.ndarray, mu_rot: float) -> np.ndarray:
    """h_S4(phi) = max over S4 vertices of phi . (f, m), for functionals phi (B, N, 4).

    The S4 vertices over an S3 vertex v are (v, +-mu_rot n.v) with n.v >= 0, so the maximum over
    the pair is ``(phi_f + mu_rot |phi_m| n) . v``: a max over the S3 vertices only (S3T: (B, 3, V),
    padded by repeating a vertex).
    """
    f = phi[..., :3].copy()
    f[..., 0] += mu_rot * np.abs(phi[..., 3])
    return np.max(f @ S3T, axis=-1)


# --------------------------------------------------------------------------------------------
# per finger role

def _shadows(S: np.ndarray, TRI: np.ndarray, tmask: np.ndarray, A3: np.ndarray, Lx3: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Area, first moment and outward edge normals of the shadows pi A = Lx3 S3 (no 2-D hull).

    S3 is given by its closed boundary triangulation (U, T, 3) of the vertices S (U, V, 3). Every
    line along the projection's kernel k through the shadow crosses the boundary twice, so
    ``area = 1/2 sum |projected triangle area|`` and likewise the moment. The shadow's edges are
    the projections of the silhouette: the S3 edges between a triangle facing +k and one that does
    not (a vertical facet lies over the shadow boundary, so either side of it is fine). Collinear
    pieces of one shadow edge give repeated normals (harmless candidates). Units whose
    triangulation is not a closed 2-manifold (never seen) fall back to Qhull.

    Returns area (U,), moment (U, 2), edge normals (U, n, 2), their mask (U, n), and the projected
    triangle areas (U, T).
    """
    U, T = TRI.shape[:2]
    V = S.shape[1]
    rows = np.arange(U)[:, None]
    X = S @ Lx3.T  # (U, V, 2)
    x0, x1, x2 = (X[rows, TRI[..., c]] for c in range(3))
    tax = np.where(tmask, 0.5 * np.abs((x1[..., 0] - x0[..., 0]) * (x2[..., 1] - x0[..., 1])
                                       - (x2[..., 0] - x0[..., 0]) * (x1[..., 1] - x0[..., 1])), 0.0)
    area = 0.5 * tax.sum(axis=1)
    moment = 0.5 * np.sum(tax[..., None] * (x0 + x1 + x2), axis=1) / 3.0
    kdir = cross3(Lx3[0], Lx3[1])
    front = (A3 @ kdir) > 0.0  # (U, T)
    # the 3 T directed edges; twins found by sorting undirected keys (padding: unique large keys)
    va = TRI[..., [0, 1, 2]].reshape(U, 3 * T)
    vb = TRI[..., [1, 2, 0]].reshape(U, 3 * T)
    emask = np.repeat(tmask, 3, axis=1)
    key = np.where(emask, np.minimum(va, vb) * V + np.maximum(va, vb), V * V + np.arange(3 * T))
    order = np.argsort(key, axis=1, kind="stable")
    ks = np.take_along_axis(key, order, axis=1)
    tri_of = order // 3
    m = 2 * (np.sum(tmask, axis=1) * 3 // 2)  # directed edges of real triangles
    pos = np.arange(0, 3 * T - 1, 2)[None, :]
    live = pos < m[:, None]
    closed = np.all(np.where(live, ks[:, 0::2][:, :pos.shape[1]] == ks[:, 1::2][:, :pos.shape[1]], True), axis=1)
    ta, tb = tri_of[:, 0::2][:, :pos.shape[1]], tri_of[:, 1::2][:, :pos.shape[1]]
    sil = live & (front[rows, ta] != front[rows, tb])
    e0 = order[:, 0::2][:, :pos.shape[1]]
    pa, pb = X[rows, va[rows, e0]], X[rows, vb[rows, e0]]
    d = pb - pa
    ln = np.sqrt(_dot(d, d))
    with np.errstate(invalid="ignore", divide="ignore"):
        nrm = np.stack([d[..., 1], -d[..., 0]], axis=-1) / ln[..., None]
        cen = moment / area[:, None]
    out = _dot(nrm, cen[:, None, :] - pa) > 0
    nrm = np.where(out[..., None], -nrm, nrm)
    ok = sil & (ln > 0)
    nrm = np.where(ok[..., None], nrm, 0.0)
    if not closed.all():  # fall back to Qhull's 2-D hull for these units
        for u in np.flatnonzero(~closed):
            nv = int(TRI[u][tmask[u]].max()) + 1
            hx = ConvexHull(X[u, :nv])
            eq = hx.equations[:, :2]
            nrm[u], ok[u] = 0.0, False
            if len(eq) > nrm.shape[1]:
                grow = len(eq) - nrm.shape[1]
                nrm = np.concatenate([nrm, np.zeros((U, grow, 2))], axis=1)
                ok = np.concatenate([ok, np.zeros((U, grow), dtype=bool)], axis=1)
            nrm[u, :len(eq)], ok[u, :len(eq)] = eq, True
    # compact: the used edges first (in edge order), trimmed to the widest unit
    cnt = ok.sum(axis=1)
    width = max(int(cnt.max()), 1)
    sel = np.argsort(~ok, axis=1, kind="stable")[:, :width]
    return (area, moment, np.take_along_axis(nrm, sel[..., None], axis=1),
            np.take_along_axis(ok, sel, axis=1), tax)


def _axes_batch(beta: np.ndarray, emask: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Direction classes on padded rows: labels (-1 = none), signs, axes (U, Amax, 2), counts.

    Padded twin of :func:`handgrasp.quality._axes` (the same :data:`~handgrasp._fastpath.AXIS_TOL`).
    """
    U, E = beta.shape[:2]
    nb = np.linalg.norm(beta, axis=-1)
    nbmax = np.where(emask, nb, 0.0).max(axis=1)
    ok = emask & (nb > V_PART_RTOL * np.maximum(nbmax, SCALE_FLOOR)[:, None])
    ang = np.where(ok, np.mod(np.arctan2(beta[..., 1], beta[..., 0]), np.pi), np.inf)
    order = np.argsort(ang, axis=1, kind="stable")
    sa = np.take_along_axis(ang, order, axis=1)
    nok = ok.sum(axis=1)
    rows = np.arange(U)
    with np.errstate(invalid="ignore"):
        step = np.diff(sa, axis=1) > AXIS_TOL
    cl = np.zeros((U, E), dtype=int)
    np.cumsum(step, axis=1, out=cl[:, 1:])
    last = np.maximum(nok - 1, 0)
    wrap = (nok > 1) & (sa[:, 0] + np.pi - sa[rows, last] <= AXIS_TOL)
    cl = np.where(wrap[:, None] & (cl == cl[rows, last][:, None]), 0, cl)
    labs = np.empty_like(cl)
    np.put_along_axis(labs, order, cl, axis=1)
    lab = np.where(ok, labs, -1)
    A = np.where(nok > 0, lab.max(axis=1) + 1, 0)
    Amax = max(int(A.max()), 1)
    hit = lab[:, :, None] == np.arange(Amax)[None, None, :]
    first = np.where(hit, np.arange(E)[None, :, None], E).min(axis=1)  # (U, Amax)
    amask = np.arange(Amax)[None, :] < A[:, None]
    first = np.where(amask, first, 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        axes = np.where(amask[..., None], beta[rows[:, None], first] / nb[rows[:, None], first][..., None],
                        0.0)
    ax_of = axes[rows[:, None], np.maximum(lab, 0)]
    sign = np.where(ok, np.sign(np.einsum("uej,uej->ue", beta, ax_of)), 1.0)
    sign[sign == 0] = 1.0
    return lab, sign, axes, amask, nb


def _role_stage(fd: dict[str, Any], fidx: np.ndarray, g: dict[str, Any], mu_rot: float) -> dict[str, np.ndarray]:
    """Role-dependent data of the fingers ``fidx`` in the role with constants ``g`` (= cst[role]).

    Padded twin of :func:`handgrasp.quality._finger_block` (the role-dependent part).
    """
    S4 = fd["S4"][fidx]
    eta, emask = fd["eta"][fidx], fd["emask"][fidx]
    S3T = fd["S3T"][fidx]
    # x-projection pi A (the torsion coordinate is invisible in x: the S3 vertices suffice)
    Lx3 = g["Lx"][:, :3]
    area, moment, edges, pmask, tax = _shadows(fd["S"][fidx], fd["TRI"][fidx], fd["tmask"][fidx],
                                               fd["A3"][fidx], Lx3)
    beta = eta @ g["Y"]
    lab, sign, axes, amask, nb = _axes_batch(beta, emask)
    fcls = direction_class(lab, sign)
    W = S4 @ g["GT"]  # (U, 2 Vmax, 6) wrench vertices
    a = eta @ g["PbT"]
    return dict(S3T=S3T, WT=np.ascontiguousarray(np.swapaxes(W, 1, 2)), wscale=np.max(np.abs(W), axis=(1, 2)),
                vol4=fd["vol4"][fidx] / g["detM"],
                area=area, moment=moment, edges=edges, pmask=pmask, emask=emask, nb=nb, fcls=fcls,
                w=fd["vol3c"][fidx] * nb / g["detM"], axes=axes, amask=amask, a=a, a2=_dot(a, a),
                h=_support_s4(eta, S3T, mu_rot), A3=fd["A3"][fidx], tax=tax, g=fd["g"][fidx],
                tmask=fd["tmask"][fidx])


# --------------------------------------------------------------------------------------------
# per pair

def _envelopes(nus: np.ndarray, gj: dict[str, Any], uj: dict[str, np.ndarray], mu_rot: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Envelope data of B(nu) for every pair and axis at once.

    Vectorised twin of :func:`handgrasp.quality._projections_from_s3`.

    nus (P, A, 2): the V-directions (axes of the other finger); uj: role data of finger j gathered
    per pair. Returns H (P, A, 2) (upper envelope integral for +nu, and H(-nu)), nodes xi
    (P, A, 2, T, 2) and their mask (P, A, 2, T); index 0 of axis 2 is +nu, 1 is -nu.
    """
    Lx3 = gj["Lx"][:, :3]
    lc = nus @ gj["Ly"]  # (P, A, 4)
    hscale = np.sqrt(_dot(lc[..., :3], lc[..., :3])) + mu_rot * np.abs(lc[..., 3])
    heights, flat, Minv = projection_maps(lc, Lx3, mu_rot, hscale)  # heights (P, A, 2, 3)
    e = uj["A3"][:, None, None] @ Minv  # (P, A, 2, T, 3): outward normals of the mapped triangles
    tmask = uj["tmask"][:, None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        e3 = e[..., 2] / np.sqrt(_dot(e, e))
        up = (e3[:, :, 0] > ENVELOPE_TOL) & tmask
        lo = (e3[:, :, 1] < -ENVELOPE_TOL) & tmask
        xi = e[..., :2] / e[..., 2:3]
    xi[:, :, 1] = -xi[:, :, 1]
    mh = heights @ np.swapaxes(uj["g"], 1, 2)[:, None]  # (P, A, 2, T) mean heights
    lam = heights @ gj["Lx3_pinv"]  # (P, A, 2, 2)
    tax = uj["tax"][:, None, :]
    mom = uj["moment"][:, None, :]
    H_up = np.where(flat[..., 0], _dot(lam[:, :, 0], mom), np.sum(np.where(up, tax * mh[:, :, 0], 0.0), axis=-1))
    H_lo = np.where(flat[..., 1], -_dot(lam[:, :, 1], mom), -np.sum(np.where(lo, tax * mh[:, :, 1], 0.0), axis=-1))
    # flat envelope: the plane z = lambda . x, one node (-lambda for the upper, +lambda for the lower)
    lam_node = np.stack([-lam[:, :, 0], lam[:, :, 1]], axis=2)  # (P, A, 2, 2)
    xi[:, :, :, 0] = np.where(flat[..., None], lam_node, xi[:, :, :, 0])
    T = e.shape[3]
    first = np.arange(T) == 0
    nmask = np.where(flat[..., None], first, np.stack([up, lo], axis=2))
    xi = np.where(nmask[..., None], xi, 0.0)  # no NaN / inf from the unused nodes downstream
    return np.stack([H_up, H_lo], axis=-1), xi, nmask


def _gather(u: dict[str, np.ndarray], idx: np.ndarray) -> dict[str, np.ndarray]:
    return {k: v[idx] for k, v in u.items()}


def _pair_stage(units: dict[int, dict[str, np.ndarray]], pidx: dict[int, np.ndarray], cst: dict[str | int, Any]
                ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray | None]]:
    """r_ball, volume and weakest direction (None = origin not interior) of every pair.

    Vectorised twin of the pair part of :func:`handgrasp.quality.fast_metrics`.
    """
    mu_rot = cst["mu_rot"]
    d = {r: _gather(units[r], pidx[r]) for r in (1, 2)}
    P = len(pidx[1])
    rows = np.arange(P)
    env: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for i, j in ((1, 2), (2, 1)):  # B_j(nu) for the axes nu of finger i
        env[j] = _envelopes(d[i]["axes"], cst[j], d[j], mu_rot)

    # volume: vol4(A1) area(piA2) + vol4(A2) area(piA1) + sum over classes of finger 2 of w H_1
    d2 = d[2]
    C2 = 2 * d2["axes"].shape[1]
    cls = np.where(d2["fcls"] >= 0, d2["fcls"], C2)
    onehot = cls[:, :, None] == np.arange(C2)[None, None, :]  # (P, E, C2)
    wsum = np.einsum("pe,pec->pc", np.where(d2["emask"], d2["w"], 0.0), onehot.astype(float))
    has = onehot.any(axis=1)
    H1 = env[1][0].reshape(P, -1)  # (P, A2 * 2): class 2 ax + sk
    mixed = np.sum(np.where(has, wsum * H1, 0.0), axis=1)
    volume = gws_volume(cst["detT"], d[1]["vol4"], d[1]["area"], d[2]["vol4"], d[2]["area"], mixed)

    # candidates, in the order of quality.fast_metrics: (b) and (a) edges, then (c) and (d)
    blocks: list[np.ndarray]
    bmasks: list[np.ndarray]
    blocks, bmasks = [], []
    for j in (1, 2):
        blocks.append(d[j]["edges"] @ cst[j]["LxPbT"])
        bmasks.append(d[j]["pmask"])
    for i, j in ((1, 2), (2, 1)):
        di, dj, gj = d[i], d[j], cst[j]
        _, xi, nmask = env[j]
        A = di["axes"].shape[1]
        nus = np.stack([di["axes"], -di["axes"]], axis=2)  # (P, A, 2, 2)
        T = xi.shape[3]
        psi = (xi.reshape(-1, 2) @ gj["Lx"]).reshape(P, A, 2, T, 4) + (nus @ gj["Ly"])[:, :, :, None, :]
        b_j = (psi.reshape(-1, 4) @ gj["PbT"]).reshape(P, A, 2, T, 6)
        h_j = _support_s4(psi.reshape(P, -1, 4), dj["S3T"], mu_rot).reshape(P, A, 2, T)
        b2 = _dot(b_j, b_j)
        fcls, emask = di["fcls"], di["emask"]
        for c in range(2 * A):
            ax, sk = divmod(c, 2)
            inc = (fcls == c) & emask
            nc = inc.sum(axis=1)
            Fc = int(nc.max())
            if Fc == 0:
                continue
            nm = nmask[:, ax, sk]  # (P, T)
            # facets of class c in facet order, padded
            pos = np.cumsum(inc, axis=1) - 1
            kidx = np.zeros((P, Fc), dtype=int)
            r_, c_ = np.nonzero(inc)
            kidx[r_, pos[r_, c_]] = c_
            kmask = np.arange(Fc)[None, :] < nc[:, None]
            ak = di["a"][rows[:, None], kidx]  # (P, Fc, 6)
            sk_ = di["nb"][rows[:, None], kidx][..., None]
            bj = b_j[:, ax, sk]  # (P, T, 6)
            ab = ak @ np.swapaxes(bj, 1, 2)  # (P, Fc, T)
            n2 = di["a2"][rows[:, None], kidx][..., None] + 2 * sk_ * ab + sk_ ** 2 * b2[:, ax, sk][:, None, :]
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = (di["h"][rows[:, None], kidx][..., None] + sk_ * h_j[:, ax, sk][:, None, :]) / np.sqrt(n2)
            valid = kmask[:, :, None] & nm[:, None, :]
            key = np.where(valid, np.where(np.isnan(ratio), np.finfo(float).max, ratio), np.inf)
            key = key.reshape(P, Fc * T)
            for _ in range(BEST_PER_CLASS):  # the best screened pairs, in (ratio, position) order
                pick = np.argmin(key, axis=1)
                take = key[rows, pick] < np.inf
                key[rows, pick] = np.inf
                kk, jj = np.divmod(pick, T)
                blocks.append((ak[rows, kk] + sk_[rows, kk] * bj[rows, jj])[:, None, :])
                bmasks.append(take[:, None])
    U = np.concatenate(blocks, axis=1)  # (P, C, 6)
    cmask = np.concatenate(bmasks, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        U = U / np.sqrt(_dot(U, U))[..., None]
    U = np.where(cmask[..., None], U, 0.0)
    # h_GWS(u) from the wrench vertices, with the arithmetic of quality.fast_metrics (U @ W^T), so
    # that exact ties between symmetric facets are broken the same way
    h = np.max(U @ d[1]["WT"], axis=2) + np.max(U @ d[2]["WT"], axis=2)
    h = np.where(cmask, h, np.inf)
    k = np.argmin(h, axis=1)
    rb = h[rows, k]
    scale = d[1]["wscale"] + d[2]["wscale"]
    wd = [None if rb[p] <= INTERIOR_RTOL * scale[p] else U[p, k[p]].copy() for p in range(P)]
    return rb, volume, wd
