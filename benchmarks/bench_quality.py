"""Benchmark: fast exact grasp quality versus the 6-D Qhull reference, side by side.

Run ``python benchmarks/bench_quality.py`` (``--quick`` for a short run, ``--no-reference`` for the
fast path only). Every timing is taken with both clocks at once: CPU time of this process
(``time.process_time``, robust to other jobs on the machine) and wall time (``time.perf_counter``).
For each design the fast path is repeated ``reps`` times; the tables give the median over designs
of each design's **median** and of each design's **minimum** (the best estimate of the undisturbed
cost). The reference runs once per design on the same inputs in the same run, so the ratio
reference/fast is measured side by side. The load average (1 min) is printed at the start and the
end: on a shared machine, compare numbers only between runs with similar load.

Robot-like designs: each finger gets a random pseudo-triangular +-1 structure pattern R (N x m),
moment arms 5-15 mm, random maximal tensions F0 (sum ~764 N index / ~478 N thumb) and a random
well-conditioned flexed-posture Jacobian J_v (3 x N, singular values ~20-110 mm); then
A = (J_v^T)^+ R F0 and C = N_l^T R F0 (book § methods-ffs, § fast-hpsm). Only
designs whose force set contains the origin in its interior are kept.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from handgrasp.forceset import ForceSet  # noqa: E402
from handgrasp.quality import grasp_quality  # noqa: E402
from handgrasp.settings import GraspModel  # noqa: E402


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


def timings(fn, reps):
    """(cpu, wall) arrays of ``reps`` timed calls (s), and the last call's result."""
    cpu, wall = np.empty(reps), np.empty(reps)
    for k in range(reps):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        cpu[k], wall[k] = time.process_time() - c0, time.perf_counter() - w0
    return cpu, wall, out


class Stats:
    """Per-design timings: medians over designs of per-design medians and minima (ms)."""

    def __init__(self):
        self.med = {"cpu": [], "wall": []}
        self.min = {"cpu": [], "wall": []}

    def add(self, cpu, wall):
        """Record one design's repeated timings (s)."""
        for k, v in (("cpu", cpu), ("wall", wall)):
            self.med[k].append(float(np.median(v)))
            self.min[k].append(float(np.min(v)))

    def __len__(self):
        return len(self.med["cpu"])

    def ms(self, what, clock):
        """Median over designs of their median (``what="med"``) or minimum time, in ms."""
        vals = (self.med if what == "med" else self.min)[clock]
        return 1e3 * statistics.median(vals) if vals else float("nan")


def load():
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average n/a"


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
    ap.add_argument("--quick", action="store_true", help="fewer designs and repetitions, no human reference")
    ap.add_argument("--designs", type=int, default=None, help="random designs per size")
    ap.add_argument("--reps", type=int, default=None, help="fast-path repetitions per design")
    ap.add_argument("--seed", type=int, default=2013)
    ap.add_argument("--no-reference", action="store_true", help="fast path only")
    ap.add_argument("--clock", choices=("cpu", "wall"), default=None,
                    help="ignored (both clocks are always reported); kept for old command lines")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    nd = args.designs or (3 if args.quick else 8)
    reps = args.reps or (5 if args.quick else 15)
    warnings.simplefilter("ignore", RuntimeWarning)  # reference fallbacks are reported in the table
    print(f"# start: {load()} ({os.cpu_count()} CPUs, Python {platform.python_version()}, "
          f"numpy {np.__version__})")
    print(f"# {nd} designs per row, {reps} fast repetitions per design; ms = median over designs of "
          "each design's median (med) or minimum (min); reference: 1 run per design")

    print("\n# fast vs reference, K = 8 inscribed, same inputs, same run")
    hdr = (f"{'idx m':>5} {'th m':>4} | {'fast cpu med':>12} {'cpu min':>7} {'wall med':>8} {'wall min':>8}")
    if not args.no_reference:
        hdr += (f" | {'ref cpu':>8} {'ref wall':>8} | {'ratio cpu':>9} {'ratio wall':>10} | "
                f"{'max rel GQ diff':>15} {'fallbacks':>9}")
    print(hdr)
    fast_all, ratios = Stats(), {"cpu": [], "wall": []}
    ref_all = {"cpu": [], "wall": []}
    for mi, mt in [(5, 6), (6, 7), (7, 8), (8, 10)]:
        st, ref, diffs, fb = Stats(), {"cpu": [], "wall": []}, [], 0
        for _ in range(nd):
            i, t = random_finger(rng, 4, mi, 764.0), random_finger(rng, 5, mt, 478.0)
            q = grasp_quality(i, t)  # warm-up (and the per-geometry cache)
            cpu, wall, _ = timings(lambda i=i, t=t: grasp_quality(i, t), reps)
            st.add(cpu, wall)
            fast_all.add(cpu, wall)
            if not args.no_reference:
                rc, rw, r = timings(lambda i=i, t=t: grasp_quality(i, t, method="reference"), 1)
                ref["cpu"].append(rc[0])
                ref["wall"].append(rw[0])
                ratios["cpu"].append(rc[0] / np.median(cpu))
                ratios["wall"].append(rw[0] / np.median(wall))
                diffs.append(abs(q.value - r.value) / r.value)
                fb += r.qhull_options != "Qx Qt"
        line = (f"{mi:>5} {mt:>4} | {st.ms('med', 'cpu'):>12.2f} {st.ms('min', 'cpu'):>7.2f} "
                f"{st.ms('med', 'wall'):>8.2f} {st.ms('min', 'wall'):>8.2f}")
        if not args.no_reference:
            for k in ref:
                ref_all[k] += ref[k]
            rcpu, rwall = statistics.median(ref["cpu"]), statistics.median(ref["wall"])
            line += (f" | {1e3 * rcpu:>8.0f} {1e3 * rwall:>8.0f}"
                     f" | {statistics.median(ratios['cpu'][-nd:]):>8.0f}x"
                     f" {statistics.median(ratios['wall'][-nd:]):>9.0f}x"
                     f" | {max(diffs):>15.1e} {fb:>9}")
        print(line)
    print(f"all {len(fast_all)} designs: fast cpu median {fast_all.ms('med', 'cpu'):.2f} ms "
          f"(per-design minima {fast_all.ms('min', 'cpu'):.2f} ms), wall median "
          f"{fast_all.ms('med', 'wall'):.2f} ms (minima {fast_all.ms('min', 'wall'):.2f} ms)")
    if ref_all["cpu"]:
        print(f"reference: cpu median {1e3 * statistics.median(ref_all['cpu']):.0f} ms, wall median "
              f"{1e3 * statistics.median(ref_all['wall']):.0f} ms; ratio reference/fast per design "
              f"(median over designs): cpu {statistics.median(ratios['cpu']):.0f}x, wall "
              f"{statistics.median(ratios['wall']):.0f}x; smallest ratio: cpu "
              f"{min(ratios['cpu']):.0f}x, wall {min(ratios['wall']):.0f}x")

    hi, ht = human()
    qh = grasp_quality(hi, ht)
    hc, hw, _ = timings(lambda: grasp_quality(hi, ht), 3 * reps)
    line = (f"\n# human hand: r_ball {qh.ball_radius:.6f} N, CL {qh.characteristic_length:.6f} N, "
            f"GQ {qh.value:.6f} N; fast cpu median {1e3 * np.median(hc):.2f} ms (min "
            f"{1e3 * hc.min():.2f}), wall median {1e3 * np.median(hw):.2f} ms (min {1e3 * hw.min():.2f})")
    if not (args.quick or args.no_reference):
        rc, rw, rh = timings(lambda: grasp_quality(hi, ht, method="reference"), 1)
        line += (f"\n#   reference cpu {rc[0]:.1f} s, wall {rw[0]:.1f} s ({rh.qhull_options}), ratio cpu "
                 f"{rc[0] / np.median(hc):.0f}x, rel GQ diff {abs(rh.value - qh.value) / rh.value:.1e}")
    print(line)

    print("\n# fast path growth with cone sides K (one 7/8-tendon design; ms over reps: cpu med / cpu min / wall med)")
    i, t = random_finger(rng, 4, 7, 764.0), random_finger(rng, 5, 8, 478.0)
    print(f"{'K':>4} {'inscribed':>22} {'circumscribed':>22} {'GQ ins':>8} {'GQ circ':>8}")
    for K in (4, 8, 16, 32, 64):
        cells = []
        models = {cone: GraspModel.of(cone_sides=K, cone=cone) for cone in ("inscribed", "circumscribed")}
        for model in models.values():
            grasp_quality(i, t, model)
            c, w, _ = timings(lambda model=model: grasp_quality(i, t, model), 2 * reps)
            cells.append(f"{1e3 * np.median(c):6.2f} /{1e3 * c.min():6.2f} /{1e3 * np.median(w):6.2f}")
        print(f"{K:>4} {cells[0]:>22} {cells[1]:>22} "
              f"{grasp_quality(i, t, models['inscribed']).value:>8.3f} "
              f"{grasp_quality(i, t, models['circumscribed']).value:>8.3f}")

    print("\n# fast path growth with tendon count (K = 8; median over designs, ms)")
    print(f"{'idx m':>5} {'th m':>4} {'cpu med':>8} {'cpu min':>8} {'wall med':>8} {'wall min':>8}")
    for mi, mt in [(5, 6), (6, 8), (8, 10), (10, 12)]:
        st = Stats()
        for _ in range(nd):
            i, t = random_finger(rng, 4, mi, 764.0), random_finger(rng, 5, mt, 478.0)
            grasp_quality(i, t)
            st.add(*timings(lambda i=i, t=t: grasp_quality(i, t), reps)[:2])
        print(f"{mi:>5} {mt:>4} {st.ms('med', 'cpu'):>8.2f} {st.ms('min', 'cpu'):>8.2f} "
              f"{st.ms('med', 'wall'):>8.2f} {st.ms('min', 'wall'):>8.2f}")
    print(f"\n# end: {load()}")



if __name__ == "__main__":
    main()
