"""Benchmark: grasp_quality_batch versus one grasp_quality call per pair versus the 6-D reference.

Run ``python benchmarks/bench_batch.py`` (``--quick`` for a short run, ``--n`` distinct pairs,
``--stages`` for a per-stage breakdown of the batch path). Single process, one core.

Workloads, all evaluated side by side in ONE run on the SAME ForceSet objects:

* ``distinct``: n random robot designs of :mod:`benchmarks.bench_quality` (its generator; index
  5-8 tendons, thumb 6-10), no finger shared between pairs: the headline number;
* ``mc-classes``: n Monte Carlo designs of the four classes N+1, N+2, N+3, 2N (equal tensions, the
  study's generator), no finger shared;
* ``grid 10x10``: 10 index x 10 thumb fingers, every pair (a crossover-like grid: each finger in 10
  pairs, its per-finger work is done once per batch call);
* ``fixed index``: one index finger with n distinct thumbs (an MCMC-like batch);
* ``human``: the human index and thumb (one pair).

For each workload the batch call and the per-pair loop are timed ``reps`` times, alternating, with
both clocks (``time.process_time`` CPU time of this process and ``time.perf_counter`` wall time);
the table gives the **median** over repetitions per evaluation (ms) and the ratio per-pair / batch
of those medians. The reference (``method="reference"``, 6-D Qhull) runs once on a small subset of
each workload (0.1-0.2 s per robot pair; about 25 s for the human pair, skipped by ``--quick``). The
largest relative differences batch vs per-pair (value, r_ball, CL, volume) and batch vs reference
(value) are printed. The load average is printed at the start and the end: the machine may be
shared, so compare numbers only between runs with similar load.
"""

from __future__ import annotations

import os

# One core: single-threaded BLAS (before numpy is imported). OpenBLAS threads only slow the tiny
# matrix products down, badly so on a machine shared with other work. An explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_quality import random_finger  # noqa: E402

import handgrasp  # noqa: E402
from handgrasp import batch as B  # noqa: E402
from handgrasp import human, robot, structure  # noqa: E402
from handgrasp import montecarlo as MC  # noqa: E402
from handgrasp.quality import grasp_quality  # noqa: E402

SIZES = [(5, 6), (6, 7), (7, 8), (8, 10)]


def load():
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average n/a"


def clocked(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c0, time.perf_counter() - w0, out


def distinct_pairs(rng, n):
    """N pairs of fresh random robot fingers (bench_quality's generator), sizes cycling."""
    out = []
    for k in range(n):
        mi, mt = SIZES[k % len(SIZES)]
        out.append((random_finger(rng, 4, mi, 764.0), random_finger(rng, 5, mt, 478.0)))
    return out


def class_pairs(n, seed=2013):
    """N Monte Carlo designs, classes N+1, N+2, N+3, 2N in turn (equal tensions, centred joints)."""
    out = []
    for k in range(n):
        ci = k % len(structure.CLASSES)
        fs = []
        for finger, ss in zip(("index", "thumb"), MC.design_streams(seed, ci, k // len(structure.CLASSES))):
            T = structure.class_template(finger, structure.CLASSES[ci])
            signs, _ = MC.draw_admissible(T, np.random.default_rng(ss))
            fs.append(robot.finger_forceset(robot.FingerDesign.equal_tensions(finger, signs)))
        out.append(tuple(fs))
    return out


def max_rel(a, b, fields=("value", "ball_radius", "characteristic_length", "volume")):
    worst = 0.0
    for x, y in zip(a, b):
        assert x.degenerate == y.degenerate, (x.degenerate, y.degenerate)
        for f in fields:
            u, v = getattr(x, f), getattr(y, f)
            worst = max(worst, abs(u - v) / abs(u) if u else abs(v))
    return worst


def bench(name, pairs, reps, n_ref, rows):
    """Time batch vs per-pair (alternating, reps times) and the reference on n_ref pairs."""
    n = len(pairs)
    B.grasp_quality_batch(pairs[:2])  # warm-up (per-settings cache, imports)
    t = {"batch": ([], []), "loop": ([], [])}
    for _ in range(reps):
        c, w, got = clocked(lambda: B.grasp_quality_batch(pairs))
        t["batch"][0].append(c)
        t["batch"][1].append(w)
        c, w, ref = clocked(lambda: [grasp_quality(a, b) for a, b in pairs])
        t["loop"][0].append(c)
        t["loop"][1].append(w)
    med = {k: (1e3 * statistics.median(v[0]) / n, 1e3 * statistics.median(v[1]) / n) for k, v in t.items()}
    diff = max_rel(ref, got)
    refc = refw = float("nan")
    dref = float("nan")
    if n_ref:
        sub = list(range(0, n, max(1, n // n_ref)))[:n_ref]
        rc, rw, rres = clocked(lambda: [grasp_quality(*pairs[k], method="reference") for k in sub])
        refc, refw = 1e3 * rc / len(sub), 1e3 * rw / len(sub)
        dref = max_rel(rres, [got[k] for k in sub], fields=("value",))
    rows.append((name, n, med, refc, refw, diff, dref, n_ref))


def print_rows(rows):
    print(f"{'workload':<13} {'pairs':>5} | {'batch cpu':>9} {'wall':>7} | {'per-pair cpu':>12} {'wall':>7} | "
          f"{'ratio cpu':>9} {'wall':>6} | {'ref cpu':>8} {'ref/batch':>9} {'(n)':>4} | "
          f"{'max rel vs per-pair':>19} {'vs ref':>8}")
    for name, n, med, refc, _refw, diff, dref, n_ref in rows:
        (bc, bw), (lc, lw) = med["batch"], med["loop"]
        ref = f"{refc:8.1f} {refc / bc:8.0f}x {n_ref:>4}" if n_ref else f"{'-':>8} {'-':>9} {'-':>4}"
        print(f"{name:<13} {n:>5} | {bc:9.3f} {bw:7.3f} | {lc:12.3f} {lw:7.3f} | {lc / bc:8.2f}x {lw / bw:5.2f}x | "
              f"{ref} | {diff:19.1e} {dref:8.1e}")


def _cpu_timer(cur):
    """``wrap(k, f)``: ``f`` that adds its CPU seconds to ``cur[k]`` (stage breakdowns)."""
    def wrap(k, f):
        def g(*a, **kw):
            c0 = time.process_time()
            try:
                return f(*a, **kw)
            finally:
                cur[k] = cur.get(k, 0.0) + time.process_time() - c0
        return g
    return wrap


def stage_breakdown(pairs, reps):
    """CPU time of the batch path's stages (wrapped internals), ms per evaluation (median of reps)."""
    names = {"s3batch.contact_sets": "S3 = FFS ∩ pyramid, vectorised", "contact_hull": "S3 by Qhull (fallback)",
             "_full_rank": "rank test", "_chunks": "chunking",
             "_finger_stage": "finger stage (S4, facets)", "_shadows": "  of which shadows pi A (no hull)",
             "_role_stage": "role stage (hulls, axes, lifts)", "_envelopes": "  of which envelopes B(nu)",
             "_pair_stage": "pair stage (volume, candidates)"}
    acc = {k: [] for k in names}
    def owner(k):
        return (B.s3batch, k.split(".")[1]) if "." in k else (B, k)

    orig = {k: getattr(*owner(k)) for k in names}
    cur = {}
    wrap = _cpu_timer(cur)

    totals = []
    try:
        for k, f in orig.items():
            setattr(*owner(k), wrap(k, f))
        for _ in range(reps):
            cur.clear()
            c, _, _ = clocked(lambda: B.grasp_quality_batch(pairs))
            totals.append(c)
            for k in names:
                acc[k].append(cur.get(k, 0.0))
    finally:
        for k, f in orig.items():
            setattr(*owner(k), f)
    n = len(pairs)
    print(f"\n# batch path per stage on {n} distinct pairs (CPU ms per evaluation, median of {reps})")
    for k, label in names.items():
        print(f"  {label:<34} {1e3 * statistics.median(acc[k]) / n:7.3f}")
    print(f"  {'total (incl. validation, results)':<34} {1e3 * statistics.median(totals) / n:7.3f}")


def stage_breakdown_per_pair(pairs, reps):
    """CPU time of grasp_quality's stages (its sub-functions wrapped), ms per evaluation."""
    from handgrasp import quality as Qm
    names = {"contact_hull": "S3 = FFS ∩ pyramid (Qhull: HSI + 3-D hull)",
             "_finger_facets": "S4 facets, tetrahedra", "_axes": "direction classes",
             "_projections_from_s3": "envelopes B(nu)", "ConvexHull": "2-D hull of pi A (Qhull)"}
    orig = {k: getattr(Qm, k) for k in names}
    cur = {}
    wrap = _cpu_timer(cur)

    acc = {k: [] for k in names}
    totals = []
    try:
        for k, f in orig.items():
            setattr(Qm, k, wrap(k, f))
        for _ in range(reps):
            cur.clear()
            c, _, _ = clocked(lambda: [grasp_quality(a, b) for a, b in pairs])
            totals.append(c)
            for k in names:
                acc[k].append(cur.get(k, 0.0))
    finally:
        for k, f in orig.items():
            setattr(Qm, k, f)
    n = len(pairs)
    print(f"\n# one grasp_quality call per pair, per stage on {n} distinct pairs (CPU ms per evaluation, "
          f"median of {reps})")
    rest = statistics.median(totals)
    for k, label in names.items():
        v = statistics.median(acc[k])
        rest -= v
        print(f"  {label:<42} {1e3 * v / n:7.3f}")
    print(f"  {'rest (rank test, candidates, numpy glue)':<42} {1e3 * rest / n:7.3f}")
    print(f"  {'total':<42} {1e3 * statistics.median(totals) / n:7.3f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer pairs and repetitions, no human reference")
    ap.add_argument("--n", type=int, default=None,
                    help="distinct pairs per random workload (default 400; quick 100)")
    ap.add_argument("--reps", type=int, default=None, help="timed repetitions per workload (default 7; quick 3)")
    ap.add_argument("--seed", type=int, default=2013)
    ap.add_argument("--stages", action="store_true", help="also print the batch path's per-stage breakdown")
    args = ap.parse_args(argv)
    n = args.n or (100 if args.quick else 400)
    reps = args.reps or (3 if args.quick else 7)
    n_ref = 2 if args.quick else 5
    warnings.simplefilter("ignore", RuntimeWarning)  # reference fallbacks
    print(f"# start: {load()} ({os.cpu_count()} CPUs, this process single-threaded, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}; Python "
          f"{platform.python_version()}, numpy {np.__version__}; handgrasp from "
          f"{Path(handgrasp.__file__).parent})")
    print(f"# K = 8 inscribed, mu = 0.5, torsion ratio 7; ms per evaluation = median over {reps} "
          "alternating repetitions; ratio = per-pair / batch")
    rng = np.random.default_rng(args.seed)
    c0 = time.process_time()
    dist = distinct_pairs(rng, n)
    mcp = class_pairs(n, args.seed)
    print(f"# inputs: {n} + {n} distinct designs built in {time.process_time() - c0:.1f} s CPU (not timed below)")
    idx, th = [p[0] for p in dist[:10]], [p[1] for p in dist[10:20]]
    grid = [(a, b) for a in idx for b in th]
    fixed = [(dist[0][0], p[1]) for p in dist[1:]]
    hum = [(human.index_forceset(), human.thumb_forceset())]
    rows = []
    bench("distinct", dist, reps, n_ref, rows)
    bench("mc-classes", mcp, reps, n_ref, rows)
    bench("grid 10x10", grid, reps, n_ref, rows)
    bench("fixed index", fixed, reps, 0, rows)
    bench("human", hum, 5 * reps, 0 if args.quick else 1, rows)
    print()
    print_rows(rows)
    if args.stages:
        stage_breakdown_per_pair(dist, reps)
        stage_breakdown(dist, reps)
    print(f"\n# end: {load()}")


if __name__ == "__main__":
    main()
