"""One grasp-quality evaluation *including* building both finger force sets: one at a time against batched.

Usage::

    .venv/bin/python benchmarks/bench_evaluation.py [--designs 100,200] [--repeats 5] [--seed 11]

Draws random admissible designs of the paper's scenario (its Monte Carlo streams, all four classes),
moves every joint centre by N(0, 0.1²) (as a chain's proposals do) and times, side by side in one run,

* **one at a time**: ``robot.finger_forceset`` for both fingers and one ``grasp_quality`` call per
  design (the study's path before lockstep chains);
* **batched**: ``robot.finger_forcesets`` for each finger and one ``grasp_quality_batch`` call for all
  designs (the lockstep path),

and prints the median over ``--repeats`` of the CPU milliseconds per design (fresh designs each
repeat, so no per-finger work is reused), their ratio, and the largest relative difference of the
grasp qualities. Single-threaded BLAS (``OPENBLAS_NUM_THREADS=1``) unless the variable is set.
"""

from __future__ import annotations

import argparse
import os
import sys

if "OPENBLAS_NUM_THREADS" not in os.environ:  # before numpy is imported
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.execv(sys.executable, [sys.executable, *sys.argv])

import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from handgrasp import config, montecarlo, robot  # noqa: E402
from handgrasp.batch import grasp_quality_batch  # noqa: E402
from handgrasp.quality import grasp_quality  # noqa: E402
from handgrasp.settings import GraspModel, hand_geometry  # noqa: E402
from handgrasp.study import chains  # noqa: E402


def designs(cfg, n: int, rng: np.random.Generator, seed: int):
    model = {**hand_geometry(cfg), "null_test": cfg["null_test"],
             "terminations": cfg["terminations"], "tension_sum_index": cfg["tension_sum_index"],
             "tension_sum_thumb": cfg["tension_sum_thumb"], "miv_floor_index": cfg["miv_floor_index"],
             "miv_floor_thumb": cfg["miv_floor_thumb"]}
    d = montecarlo.run_monte_carlo(n_per_class=-(-n // 4), seed=seed, workers=1, progress=False,
                                  grasp_model=GraspModel.of(cfg), **model)[:n]
    out = []
    for f in ("index", "thumb"):
        base = [chains.equal_design(f, s, cfg[f"tension_sum_{f}"]) for s in d[f"{f}_signs"]]
        out.append([b.replace(centres=np.clip(rng.normal(0.0, 0.1, len(b.centres)), -1.0, 1.0)) for b in base])
    return list(zip(*out))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--designs", default="100,200")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--seed", type=int, default=11)
    args = p.parse_args(argv)
    cfg = dict(config.load("paper"))
    post, grasp_model = hand_geometry(cfg), GraspModel.of(cfg)
    rng = np.random.default_rng(args.seed)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, repeats {args.repeats} (median)")
    for n in (int(x) for x in args.designs.split(",")):
        one, many, diff = [], [], 0.0
        for r in range(args.repeats):
            hands = designs(cfg, n, rng, args.seed + 1000 * r)
            t0 = time.process_time()
            ref = []
            for i, t in hands:
                fi = robot.finger_forceset(i, posture=post["index_posture"], contact=post["index_contact"])
                ft = robot.finger_forceset(t, posture=post["thumb_posture"], contact=post["thumb_contact"])
                ref.append(grasp_quality(fi, ft, grasp_model).value)
            t1 = time.process_time()
            fis = robot.finger_forcesets([i for i, _ in hands], posture=post["index_posture"],
                                         contact=post["index_contact"])
            fts = robot.finger_forcesets([t for _, t in hands], posture=post["thumb_posture"],
                                         contact=post["thumb_contact"])
            got = [q.value for q in grasp_quality_batch(list(zip(fis, fts)), grasp_model)]
            t2 = time.process_time()
            one.append(1e3 * (t1 - t0) / n)
            many.append(1e3 * (t2 - t1) / n)
            diff = max(diff, max(abs(a - b) / max(abs(a), 1e-300) for a, b in zip(ref, got)))
        a, b = statistics.median(one), statistics.median(many)
        print(f"  {n:4d} designs: one at a time {a:6.3f} ms/design, batched {b:6.3f} ms/design "
              f"({a / b:4.1f}x); GQ agree to {diff:.1e} relative")
    return 0


if __name__ == "__main__":
    sys.exit(main())
