"""Benchmark: fast exact grasp quality versus the 6-D Qhull reference, side by side.

Run ``python benchmarks/bench_quality.py`` (``--quick`` for a short run). Prints median times per
evaluation on the same inputs for both paths, their ratio, the human hand, and the growth of the
fast path with tendon count and cone sides (K = 4..64).

Robot-like designs: each finger gets a random pseudo-triangular +-1 structure pattern R (N x m),
moment arms 5-15 mm, random maximal tensions F0 (sum ~764 N index / ~478 N thumb) and a random
well-conditioned flexed-posture Jacobian J_v (3 x N, singular values ~20-110 mm); then
A = (J_v^T)^+ R F0 and C = N_l^T R F0 (fast-metrics section 2; method.md section 2.1). Only
designs whose force set contains the origin in its interior are kept.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from handgrasp.forceset import ForceSet  # noqa: E402
from handgrasp.quality import grasp_quality  # noqa: E402


def random_finger(rng, N, m, total_tension):
    """A = (J_v^T)^+ R F0 and C = N_l^T R F0 of a random admissible robot-like finger."""
    while True:
        R = np.zeros((N, m))
        for i in range(N):  # pseudo-triangular: row i acts on tendons i..m-1 with random signs
            R[i, i:] = rng.choice([-1.0, 1.0], size=m - i)
        R *= rng.uniform(5e-3, 15e-3, size=R.shape)  # moment arms, m
        F0 = rng.dirichlet(np.ones(m)) * total_tension
        U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        V, _ = np.linalg.qr(rng.normal(size=(N, N)))
        S = np.zeros((3, N))
        S[[0, 1, 2], [0, 1, 2]] = rng.uniform([0.07, 0.04, 0.018], [0.11, 0.07, 0.025])
        Jv = U @ S @ V.T  # 3 x N, m per rad
        JT = Jv.T
        Nl = np.linalg.svd(JT)[0][:, 3:]  # left null space of J_v^T, N x (N-3)
        A = np.linalg.pinv(JT) @ R @ np.diag(F0)
        C = Nl.T @ R @ np.diag(F0)
        fs = ForceSet.from_basis(A, C)
        if fs.miv > 0.1:
            return fs


#: "wall" (time.perf_counter) or "cpu" (time.process_time; robust to other jobs on the cores)
CLOCK = {"wall": time.perf_counter, "cpu": time.process_time}
_clock = time.perf_counter


def median_time(fn, reps):
    ts = []
    for _ in range(reps):
        t = _clock()
        fn()
        ts.append(_clock() - t)
    return statistics.median(ts)


def human():
    try:
        from handgrasp import human as h
        Bi, Bt = np.asarray(h.index_basis(), float), np.asarray(h.thumb_basis(), float)
    except (ImportError, AttributeError):
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from test_forceset import human_bases
        Bi, Bt = human_bases()
    return ForceSet.from_basis(Bi[:3], Bi[3:]), ForceSet.from_basis(Bt)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer designs, no human reference")
    ap.add_argument("--designs", type=int, default=None, help="random designs per size")
    ap.add_argument("--seed", type=int, default=2013)
    ap.add_argument("--no-reference", action="store_true", help="fast path only")
    ap.add_argument("--clock", choices=sorted(CLOCK), default="wall",
                    help="cpu = process time, less sensitive to a busy machine")
    args = ap.parse_args(argv)
    global _clock
    _clock = CLOCK[args.clock]
    print(f"# clock: {args.clock}")
    rng = np.random.default_rng(args.seed)
    nd = args.designs or (3 if args.quick else 8)
    reps = 5 if args.quick else 15
    warnings.simplefilter("ignore", RuntimeWarning)  # reference fallbacks are reported in the table

    print(f"# fast vs reference, K = 8 inscribed, {nd} designs per row; median over designs of "
          "each design's median time")
    print(f"{'index m':>7} {'thumb m':>7} {'fast ms':>8} {'ref ms':>9} {'ratio':>7} "
          f"{'max rel GQ diff':>15} {'fallbacks':>9}")
    all_fast, all_ref = [], []
    for mi, mt in [(5, 6), (6, 7), (7, 8), (8, 10)]:
        tf, tr, diffs, fb = [], [], [], 0
        for _ in range(nd):
            i, t = random_finger(rng, 4, mi, 764.0), random_finger(rng, 5, mt, 478.0)
            q = grasp_quality(i, t)
            tf.append(median_time(lambda: grasp_quality(i, t), reps))
            if not args.no_reference:
                t0 = _clock()
                r = grasp_quality(i, t, method="reference")
                tr.append(_clock() - t0)
                diffs.append(abs(q.value - r.value) / r.value)
                fb += r.qhull_options != "Qx Qt"
        f_ms = 1e3 * statistics.median(tf)
        all_fast += tf
        if tr:
            all_ref += tr
            r_ms = 1e3 * statistics.median(tr)
            print(f"{mi:>7} {mt:>7} {f_ms:>8.2f} {r_ms:>9.0f} {r_ms / f_ms:>6.0f}x "
                  f"{max(diffs):>15.1e} {fb:>9}")
        else:
            print(f"{mi:>7} {mt:>7} {f_ms:>8.2f} {'-':>9} {'-':>7} {'-':>15} {'-':>9}")
    if all_ref:
        print(f"overall median: fast {1e3 * statistics.median(all_fast):.2f} ms, reference "
              f"{1e3 * statistics.median(all_ref):.0f} ms, ratio "
              f"{statistics.median(all_ref) / statistics.median(all_fast):.0f}x")

    hi, ht = human()
    qh = grasp_quality(hi, ht)
    th = median_time(lambda: grasp_quality(hi, ht), 3 * reps)
    line = (f"\n# human hand: r_ball {qh.ball_radius:.4f} N, CL {qh.characteristic_length:.4f} N, "
            f"GQ {qh.value:.4f} N; fast {1e3 * th:.2f} ms")
    if not (args.quick or args.no_reference):
        t0 = _clock()
        rh = grasp_quality(hi, ht, method="reference")
        dt = _clock() - t0
        line += (f", reference {dt:.1f} s ({rh.qhull_options}), ratio {dt / th:.0f}x, "
                 f"rel GQ diff {abs(rh.value - qh.value) / rh.value:.1e}")
    print(line)

    print("\n# fast path growth with cone sides K (one 7/8-tendon design; median ms)")
    i, t = random_finger(rng, 4, 7, 764.0), random_finger(rng, 5, 8, 478.0)
    print(f"{'K':>4} {'inscribed ms':>13} {'circumscribed ms':>17} {'GQ ins':>8} {'GQ circ':>8}")
    for K in (4, 8, 16, 32, 64):
        a = median_time(lambda: grasp_quality(i, t, cone_sides=K), reps)
        b = median_time(lambda: grasp_quality(i, t, cone_sides=K, cone="circumscribed"), reps)
        print(f"{K:>4} {1e3 * a:>13.2f} {1e3 * b:>17.2f} "
              f"{grasp_quality(i, t, cone_sides=K).value:>8.3f} "
              f"{grasp_quality(i, t, cone_sides=K, cone='circumscribed').value:>8.3f}")

    print("\n# fast path growth with tendon count (K = 8; median over designs, ms)")
    print(f"{'index m':>7} {'thumb m':>7} {'fast ms':>8}")
    for mi, mt in [(5, 6), (6, 8), (8, 10), (10, 12)]:
        ts = []
        for _ in range(nd):
            i, t = random_finger(rng, 4, mi, 764.0), random_finger(rng, 5, mt, 478.0)
            ts.append(median_time(lambda: grasp_quality(i, t), reps))
        print(f"{mi:>7} {mt:>7} {1e3 * statistics.median(ts):>8.2f}")


if __name__ == "__main__":
    main()
