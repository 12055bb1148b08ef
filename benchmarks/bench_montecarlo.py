"""Wall time of the paper-scale Monte Carlo (4 classes x 1000 hand designs).

Usage::

    .venv/bin/python benchmarks/bench_montecarlo.py [--n-per-class 1000] [--workers 2]

Prints the wall time of the whole run, and per-design medians of admissible-matrix generation and of
evaluation (two finger force sets + grasp quality), timed serially on a sample of designs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from handgrasp import montecarlo as MC
from handgrasp import robot, structure


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-per-class", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sample", type=int, default=40, help="designs per class for the per-design medians")
    ap.add_argument("--seed", type=int, default=MC.MONTE_CARLO_DEFAULTS["seed"])
    a = ap.parse_args()

    gen, ev = {c: [] for c in structure.CLASSES}, {c: [] for c in structure.CLASSES}
    for ci, cls in enumerate(structure.CLASSES):
        for k in range(a.sample):
            t0 = time.perf_counter()
            d = {}
            for finger, ss in zip(("index", "thumb"), MC.design_streams(a.seed, ci, k)):
                T = structure.class_template(finger, cls)
                s, _ = MC.draw_admissible(T, np.random.default_rng(ss))
                d[finger] = robot.FingerDesign.equal_tensions(finger, s)
            t1 = time.perf_counter()
            robot.hand_quality(d["index"], d["thumb"])
            t2 = time.perf_counter()
            gen[cls].append(t1 - t0)
            ev[cls].append(t2 - t1)
    print(f"per-design medians over {a.sample} designs per class (serial, ms):")
    for cls in structure.CLASSES:
        print(f"  {cls:4s} generation {1e3 * np.median(gen[cls]):6.2f}   evaluation {1e3 * np.median(ev[cls]):6.2f}")

    t0 = time.perf_counter()
    df = MC.run_monte_carlo(n_per_class=a.n_per_class, seed=a.seed, workers=a.workers, progress=False)
    wall = time.perf_counter() - t0
    print(f"Monte Carlo {len(df)} designs, workers={a.workers}: wall time {wall:.1f} s "
          f"({1e3 * wall / len(df):.1f} ms per design)")


if __name__ == "__main__":
    main()
