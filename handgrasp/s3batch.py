"""S3 = FFS ∩ friction pyramid for many fingers at once, without Qhull (used by :mod:`handgrasp.batch`).

:func:`handgrasp.grasp.contact_hull` computes S3 by one 3-D halfspace intersection and one 3-D hull
per finger (two Qhull calls, ~0.1-0.2 ms each, mostly fixed overhead). Here the same polytope, with
a boundary triangulation and outward unit normals, is built for a batch of fingers with padded
numpy arrays, from the structure of S3:

* S3 is star-shaped from the apex (the origin, interior to the FFS since MIV > 0). In the gnomonic
  plane ``f_x = 1`` the pyramid is the polygon P_K with corners ``w_k`` (the edge generators,
  ``generators[:, 0] == 1``), and a direction ``d = (1, y, z)`` meets the FFS boundary at
  ``d / phi(d)`` with ``phi(d) = max_r c_r . d``, ``c_r = normal_r / offset_r`` (offsets > 0).
* phi is convex and piecewise affine; its linearity regions (where row r attains the max) subdivide
  P_K and are the cap facets of S3 (in the FFS plane of row r); edge k of P_K carries the lateral
  facet k (pyramid plane k, through the apex).
* The corners of the subdivision are found by enumeration and verification: the corners of P_K,
  the points of the edges of P_K where two rows are equal, and the points inside P_K where three
  rows are equal, each kept iff its defining rows attain phi there (phi evaluated over all
  candidate rows, so the test is exact up to a 1e-12 relative tolerance). Rows that cannot attain
  phi anywhere on P_K are dropped first (an exact bound), and rows equal to 12 digits are merged.
* A row's cap facet is the polygon of the corners where it attains phi (sorted by angle, fan
  triangulated); a lateral facet is the fan (apex, corners on edge k sorted along the edge).
  Corners equal to 10 relative digits are one vertex.

The result is certified per finger: every cap polygon must be non-degenerate, the triangulated
surface closed (the area-weighted outward normals sum to zero, to 1e-9 of the area) and every vertex
inside every row of the FFS, not only the candidate rows (to 1e-9 relative). Fingers that
fail, or that have more than ``_MAX_ROWS`` candidate rows (the enumeration grows as rows^3), are
returned as None, and :mod:`handgrasp.batch` uses :func:`grasp.contact_hull` for them, as it does
for the rank test's failures (so that degenerate reasons and Qhull errors are exactly those of
:func:`handgrasp.grasp_quality`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeAlias

import numpy as np

from ._fastpath import cross3
from .forceset import ForceSet
from .friction import FrictionPyramid

__all__ = ["contact_sets"]

#: S3 of one finger as :func:`handgrasp.grasp.contact_hull` returns it: vertices (V, 3), boundary
#: triangles (T, 3), their unit outward normals (T, 3) and vol_3.
S3Hull: TypeAlias = tuple[np.ndarray, np.ndarray, np.ndarray, float]

#: Relative tolerance of "a row attains phi" (vertex verification and facet incidence).
_ATTAIN_RTOL = 1e-12
#: Vertices equal to this many relative digits are one vertex.
_MERGE_DIGITS = 10
#: Fingers with more candidate rows than this are left to Qhull.
_MAX_ROWS = 16
_CLOSURE_RTOL = 1e-9
#: Fingers enumerated together: at most this many, candidate-row counts in the same bucket
#: (the enumeration is padded to the bucket's largest count; few buckets = few numpy calls).
_GROUP = 1024
_BUCKETS = (4, 8, _MAX_ROWS)


def contact_sets(fingers: Sequence[ForceSet], pyramid: FrictionPyramid) -> list[S3Hull | None]:
    """S3 of every finger: list of ``(vertices, triangles, normals, volume)`` or None (not certified).

    Parameters
    ----------
    fingers : list of ForceSet
        Force sets with MIV > 0 (all offsets > 0).
    pyramid : FrictionPyramid
        The friction pyramid (K sides).

    Returns
    -------
    list
        Per finger the tuple of :func:`grasp.contact_hull` (vertices (V, 3), triangles (T, 3),
        their unit outward normals (T, 3), vol_3) or None.
    """
    out: list[S3Hull | None] = [None] * len(fingers)
    if not fingers:
        return out
    gen = np.asarray(pyramid.generators, dtype=float)
    C, R = _candidate_rows(fingers, gen)
    for grp in _groups(np.flatnonzero(R > 0), R[R > 0]):
        Rg = int(R[grp].max())
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):  # extreme scales: None
            res = _enumerate(C[grp, :Rg], R[grp], pyramid)
        for f, r in zip(grp, res):
            out[f] = r if r is None or _inside(r[0], fingers[f]) else None
    return out


#: A vertex of S3 may exceed a row of the FFS by this much (relative), no more.
_INSIDE_RTOL = 1e-9


def _inside(vertices: np.ndarray, fs: ForceSet) -> bool:
    """Every vertex satisfies every FFS row (not only the candidate rows the enumeration used)."""
    c = fs.normals / fs.offsets[:, None]
    return bool(np.all(vertices @ c.T <= 1.0 + _INSIDE_RTOL))


def _samples(gen: np.ndarray) -> np.ndarray:
    """Directions (1, y, z) spread over P_K: corners, edge midpoints, centre and rings."""
    cen = np.array([[1.0, 0.0, 0.0]])
    mids = 0.5 * (gen + np.roll(gen, -1, axis=0))
    return np.vstack([gen, mids, cen] + [t * gen + (1 - t) * cen for t in (0.25, 0.5, 0.75)]
                     + [t * mids + (1 - t) * cen for t in (0.5, 0.8)])


def _groups(idx: np.ndarray, size: np.ndarray) -> list[np.ndarray]:
    """Fingers in buckets of candidate-row counts (``_BUCKETS``), at most ``_GROUP`` per group."""
    out: list[np.ndarray] = []
    lo = 0
    for hi in _BUCKETS:
        sel = idx[(size > lo) & (size <= hi)]
        out += [sel[i:i + _GROUP] for i in range(0, len(sel), _GROUP)]
        lo = hi
    return out


def _candidate_rows(fingers: Sequence[ForceSet], gen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``c = normal / offset`` that can attain phi = max_r c_r . d somewhere on P_K.

    ``phi(d) >= c_s . d >= min_k c_s . w_k =: LB_s`` on P_K, and ``c_r . d <= max_k c_r . w_k``, so a
    row whose largest corner value is below ``max_s LB_s`` (or <= 0: phi > 0) is never the max
    (exact). Rows equal to 12 digits are kept once, and rows below one of the rows that attain
    phi at some sample direction at every corner (hence everywhere on P_K) are dropped, never a whole
    group of rows equal up to round-off (an exact comparison with a tie-break by row order). Fingers
    with more than ``_MAX_ROWS`` candidates get none (left to Qhull). Returns C (F, R', 3), padded
    with zeros, and R' (0 = left out).
    """
    F = len(fingers)
    R = np.array([len(fs.offsets) for fs in fingers])
    fid = np.repeat(np.arange(F), R)
    start = np.concatenate([[0], np.cumsum(R)[:-1]])
    c = np.concatenate([fs.normals for fs in fingers]) / np.concatenate([fs.offsets for fs in fingers])[:, None]
    V = gen @ c.T  # (K, sum R) corner values
    vmax = np.max(V, axis=0)
    lb = np.maximum.reduceat(np.min(V, axis=0), start)
    keep = (vmax > 0) & (vmax >= lb[fid] - 1e-12 * np.abs(lb[fid]))
    heavy = np.bincount(fid[keep], minlength=F) > 8 * _MAX_ROWS  # certainly left to Qhull
    keep &= ~heavy[fid]
    # duplicates: sort the kept rows of every finger by their rounded coordinates
    ac = np.abs(c)
    scale = np.maximum.reduceat(np.maximum(np.maximum(ac[:, 0], ac[:, 1]), ac[:, 2]), start)
    ki = np.flatnonzero(keep)
    key = np.round(c[ki] / scale[fid[ki], None], 12)
    order = np.lexsort((key[:, 2], key[:, 1], key[:, 0], fid[ki]))
    ks, fo = key[order], fid[ki][order]
    same = np.zeros(len(order), dtype=bool)
    same[1:] = (fo[1:] == fo[:-1]) & np.all(ks[1:] == ks[:-1], axis=1)
    keep[ki[order[same]]] = False
    # rows below a single "leader" (a row attaining phi at a sample direction) at every corner of
    # P_K are below it on P_K (affine): never needed
    ki = np.flatnonzero(keep)
    if not ki.size:  # every finger left to Qhull (or without a row that can attain phi)
        return np.zeros((F, 1, 3)), np.zeros(F, dtype=int)
    fk = fid[ki]
    vals = c[ki] @ _samples(gen).T  # (nk, S)
    seg = np.flatnonzero(np.r_[True, fk[1:] != fk[:-1]])
    segmax = np.maximum.reduceat(vals, seg, axis=0)
    segid = np.cumsum(np.r_[False, fk[1:] != fk[:-1]])
    lead = np.any(vals >= segmax[segid], axis=1)
    li = np.flatnonzero(lead)
    nl = np.bincount(segid[li], minlength=len(seg))
    lpos = np.arange(len(li)) - np.concatenate([[0], np.cumsum(nl)[:-1]])[segid[li]]
    VL = np.full((len(seg), max(int(nl.max()), 1), len(gen)), -np.inf)
    Vk = V[:, ki].T  # (nk, K)
    VL[segid[li], lpos] = Vk[li]
    LI = np.full(VL.shape[:2], -1)
    LI[segid[li], lpos] = li
    # Dropping is the one step here that can lose a facet, so it must never drop every member of a
    # group of rows equal up to round-off (the 12-digit merge above can split such a group at a
    # rounding boundary, and within the tolerance each member "dominates" the others): of rows
    # equal to the tolerance at every corner only the later ones are dropped. The vertices are
    # checked against every row of the finger afterwards (contact_sets), so a wrong drop can only
    # send a finger to Qhull, never change its S3.
    me = np.arange(len(ki))[:, None]
    tol = (1e-12 * np.abs(Vk))[:, None, :]
    ge = np.all(VL[segid] >= Vk[:, None, :] - tol, axis=2)
    le = np.all(VL[segid] <= Vk[:, None, :] + tol, axis=2)
    dom = ge & (LI[segid] != me) & (~le | (LI[segid] < me))
    keep[ki[np.any(dom, axis=1)]] = False
    Rn = np.bincount(fid[keep], minlength=F)
    Rn[Rn > _MAX_ROWS] = 0
    ok = keep & (Rn[fid] > 0)
    Rmax = max(int(Rn.max()), 1)
    C = np.zeros((F, Rmax, 3))
    pos = np.cumsum(ok) - 1 - (np.cumsum(ok) - ok)[start][fid]  # rank within its finger
    C[fid[ok], pos[ok]] = c[ok]
    return C, Rn


def _enumerate(C: np.ndarray, R: np.ndarray, pyramid: FrictionPyramid) -> list[S3Hull | None]:
    """S3 of a group of fingers with (at most) R' = C.shape[1] candidate rows each."""
    F, Rg = C.shape[:2]
    gen = np.asarray(pyramid.generators, dtype=float)
    pyr_n = np.asarray(pyramid.normals, dtype=float)
    K = len(gen)
    rmask = np.arange(Rg)[None, :] < R[:, None]
    # ---- candidate corners as directions (1, y, z), with the planes that define them
    pa, pb = np.triu_indices(Rg, 1)
    dC = C[:, pa] - C[:, pb]  # (F, npair, 3): row a = row b on the line dC . d = 0
    # (ii) on edge k: d = w_k + t (w_k+1 - w_k)
    g0, g1 = gen, np.roll(gen, -1, axis=0)
    num = dC @ g0.T  # (F, npair, K)
    den = num - dC @ g1.T
    with np.errstate(invalid="ignore", divide="ignore"):
        t = num / den
        e_ok = (t > 0) & (t < 1) & rmask[:, pb][..., None]
    # (iii) inside: rows a < b < c equal
    ta, tb, tc = np.array([(a, b, c) for a in range(Rg) for b in range(a + 1, Rg)
                           for c in range(b + 1, Rg)], dtype=int).reshape(-1, 3).T
    A1, A2 = C[:, ta] - C[:, tb], C[:, ta] - C[:, tc]  # (F, ntri, 3)
    det = A1[..., 1] * A2[..., 2] - A1[..., 2] * A2[..., 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        y = (-A1[..., 0] * A2[..., 2] + A2[..., 0] * A1[..., 2]) / det
        z = (-A2[..., 0] * A1[..., 1] + A1[..., 0] * A2[..., 1]) / det
    solved = np.isfinite(y) & np.isfinite(z) & rmask[:, tc]
    i_d = np.stack([np.ones_like(y), np.where(solved, y, 0.0), np.where(solved, z, 0.0)], axis=-1)
    inside = np.all(i_d @ pyr_n.T <= 1e-12 * np.sqrt(np.sum(i_d * i_d, axis=-1))[..., None], axis=-1)
    i_ok = inside & solved
    # all candidates, flat: corners of P_K, edge points, inner points (only the geometrically
    # possible ones are verified)
    kk = np.arange(K)
    ef, ep, ek = np.nonzero(e_ok)
    jf, jt = np.nonzero(i_ok)
    cf = np.concatenate([np.repeat(np.arange(F), K), ef, jf])
    e_d = g0[ek] + t[ef, ep, ek][:, None] * (g1 - g0)[ek]
    cd = np.concatenate([np.tile(gen, (F, 1)), e_d, i_d[jf, jt]])
    none = np.full(F * K, -1)
    cdef = np.stack([np.concatenate([none, pa[ep], ta[jt]]), np.concatenate([none, pb[ep], tb[jt]]),
                     np.concatenate([none, np.full(len(ef), -1), tc[jt]])], axis=1)
    edge1 = np.concatenate([np.tile(kk, F), ek, np.full(len(jf), -1)])
    edge2 = np.concatenate([np.tile((kk - 1) % K, F), np.full(len(ef) + len(jf), -1)])
    # ---- verification: the defining rows attain phi (max over all candidate rows)
    V = np.einsum("nj,nrj->nr", cd, C[cf])
    V = np.where(rmask[cf], V, -np.inf)
    phi = V.max(axis=1)
    att = V >= (phi - _ATTAIN_RTOL * np.abs(phi))[:, None]  # (n, Rg) rows attaining phi
    dv = np.where(cdef >= 0, np.take_along_axis(att, np.maximum(cdef, 0), axis=1), True)
    ok = np.all(dv, axis=1) & (phi > 0)
    # ---- merge equal corners (rounded gnomonic coordinates), finger by finger
    scale = np.max(np.abs(gen[:, 1:]))
    ci = np.flatnonzero(ok)
    fi = cf[ci]
    key = np.round(cd[ci, 1:] / scale * 10.0 ** _MERGE_DIGITS)
    order = np.lexsort((ci, key[:, 1], key[:, 0], fi))
    fo, ko = fi[order], key[order]
    new = np.ones(len(order), dtype=bool)
    new[1:] = (fo[1:] != fo[:-1]) | np.any(ko[1:] != ko[:-1], axis=1)
    rep = order[new]  # one candidate per vertex
    vf, vc = fi[rep], ci[rep]
    nV = np.bincount(vf, minlength=F)
    vstart = np.concatenate([[0], np.cumsum(nV)[:-1]])
    vloc = np.arange(len(vf)) - vstart[vf]  # vertex number within its finger (the apex is 0)
    Vmax = max(int(nV.max()), 1)
    vd = np.zeros((F, Vmax, 3))
    vd[vf, vloc] = cd[vc]
    vmask = np.zeros((F, Vmax), dtype=bool)
    vmask[vf, vloc] = True
    vatt = np.zeros((F, Vmax, Rg), dtype=bool)
    vatt[vf, vloc] = att[vc]
    vphi = np.ones((F, Vmax))
    vphi[vf, vloc] = phi[vc]
    # lateral edges of every vertex: any merged candidate's edges (a vertex on P_K's boundary)
    ve = np.zeros((F, Vmax, K), dtype=bool)
    run_of = np.cumsum(new) - 1
    mf, mc = fi[order], ci[order]
    mv = vloc[run_of]
    for edge in (edge1, edge2):
        e = edge[mc]
        sel = e >= 0
        ve[mf[sel], mv[sel], e[sel]] = True
    # ---- cap facets: the vertices where a row attains phi, in angular order, fan triangulated
    inc = vatt & vmask[..., None]  # (F, Vmax, Rg)
    ninc = inc.sum(axis=1)  # (F, Rg)
    yz = vd[..., 1:]
    cen = np.einsum("fvr,fvj->frj", inc.astype(float), yz) / np.maximum(ninc, 1)[..., None]
    ang = np.arctan2(yz[:, None, :, 1] - cen[..., 1:2], yz[:, None, :, 0] - cen[..., 0:1])  # (F, Rg, Vmax)
    ang = np.where(np.swapaxes(inc, 1, 2), ang, np.inf)
    ordv = np.argsort(ang, axis=2, kind="stable")  # (F, Rg, Vmax): incident vertices first
    m = np.arange(1, Vmax - 1)[None, None, :]
    fan_ok = (m + 1 < ninc[..., None]) & rmask[..., None]
    fan = np.stack([np.broadcast_to(ordv[..., :1], fan_ok.shape), ordv[..., 1:-1], ordv[..., 2:]], axis=-1)
    unit = C / np.maximum(np.sqrt(np.sum(C * C, axis=-1)), 1e-300)[..., None]
    tri_fs = [np.broadcast_to(np.arange(F)[:, None, None], fan_ok.shape)[fan_ok]]
    tris = [fan[fan_ok] + 1]  # vertex numbers + 1: vertex 0 is the apex
    a3s = [np.broadcast_to(unit[:, :, None, :], fan_ok.shape + (3,))[fan_ok]]
    # ---- lateral facets: (apex, consecutive vertices along edge k)
    tpos = np.einsum("fvj,kj->fvk", vd, g1 - g0)  # position along the edge (monotone in t)
    tpos = np.where(ve, tpos, np.inf)  # (F, Vmax, K)
    ordl = np.argsort(np.swapaxes(tpos, 1, 2), axis=2, kind="stable")  # (F, K, Vmax)
    nl = ve.sum(axis=1)  # (F, K)
    m = np.arange(Vmax - 1)[None, None, :]
    lat_ok = m + 1 < nl[..., None]
    lat = np.stack([np.zeros(lat_ok.shape, dtype=int), ordl[..., :-1] + 1, ordl[..., 1:] + 1], axis=-1)
    tri_fs.append(np.broadcast_to(np.arange(F)[:, None, None], lat_ok.shape)[lat_ok])
    tris.append(lat[lat_ok])
    a3s.append(np.broadcast_to(pyr_n[None, :, None, :], lat_ok.shape + (3,))[lat_ok])
    tri_f, tri, a3 = np.concatenate(tri_fs), np.concatenate(tris), np.concatenate(a3s)
    # ---- vertices in force space: the apex, then d / phi(d)
    P = np.zeros((F, Vmax + 1, 3))
    P[:, 1:] = vd / vphi[..., None]
    order = np.argsort(tri_f, kind="stable")
    tri_f, tri, a3 = tri_f[order], tri[order], a3[order]
    vt = P[tri_f[:, None], tri]
    t0, t1, t2 = vt[:, 0], vt[:, 1], vt[:, 2]
    cr = cross3(t1 - t0, t2 - t0)
    area = 0.5 * np.sqrt(np.sum(cr * cr, axis=1))
    tot = np.bincount(tri_f, weights=area, minlength=F)
    closure = np.stack([np.bincount(tri_f, weights=area * a3[:, c], minlength=F) for c in range(3)], axis=1)
    good = np.sqrt(np.sum(closure * closure, axis=1)) <= _CLOSURE_RTOL * tot
    good &= tot > 0
    vol = np.bincount(tri_f, weights=np.abs(np.einsum("ij,ij->i", cross3(t1, t2), t0)), minlength=F) / 6.0
    nT = np.bincount(tri_f, minlength=F)
    ts = np.concatenate([[0], np.cumsum(nT)[:-1]])
    res: list[S3Hull | None] = []
    for f in range(F):
        if not good[f]:
            res.append(None)
            continue
        res.append((P[f, :nV[f] + 1].copy(), tri[ts[f]:ts[f] + nT[f]], a3[ts[f]:ts[f] + nT[f]],
                    float(vol[f])))
    return res
