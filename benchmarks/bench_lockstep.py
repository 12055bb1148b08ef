"""Benchmark: one lockstep iteration of greedy chains, scored in one batch call, for several numbers of chains.

Run ``python benchmarks/bench_lockstep.py [--chains 5,10,20,40,80] [--repeats 5] [--iterations 100]``.
Single process, one core.

What a chain stage does per iteration (:class:`handgrasp.study.chains._Objective`): every chain moves
its index finger's joint centres (a step-1 proposal), the moved fingers' force sets are built in one
:func:`handgrasp.robot.finger_forcesets` call, and the pairs with each chain's own, held thumb are
scored in one :func:`handgrasp.grasp_quality_batch` call. The designs are Monte Carlo designs of the
paper scenario (the four classes), each chain its own hand. For every number of chains the table
gives the median over ``--repeats`` of the CPU time per iteration and per pair (ms).

A study's chains are grouped by :func:`handgrasp.study.chains.lockstep_groups` (10 designs × 2
fingers in steps 1 and 2: one group of 10 chains per finger), so a chain stage pays the 10-chain
figure; the band's seeds are separate studies, each with its own groups. The larger groups show
what merging chains across studies would save; the grouping fixes which pairs share a batch, and
with it the last bits of their grasp quality (padded arithmetic), so it is a choice of the
results, not of speed alone.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_evaluation import designs  # noqa: E402

from handgrasp import config, robot  # noqa: E402
from handgrasp.batch import grasp_quality_batch  # noqa: E402
from handgrasp.settings import GraspModel, hand_geometry  # noqa: E402


def iteration_seconds(n: int, iterations: int, repeats: int, seed: int) -> list[float]:
    """CPU seconds per iteration of ``n`` lockstep chains, one value per repeat."""
    cfg = dict(config.load("paper"))
    post, gm = hand_geometry(cfg), GraspModel.of(cfg)
    rng = np.random.default_rng(seed)
    hands = designs(cfg, n, rng, seed + 1)
    thumbs = robot.finger_forcesets([t for _, t in hands], posture=post["thumb_posture"], contact=post["thumb_contact"])

    def one() -> None:
        moved = [i.replace(centres=np.clip(i.centres + rng.normal(0.0, 0.05, len(i.centres)), -1.0, 1.0))
                 for i, _ in hands]
        index = robot.finger_forcesets(moved, posture=post["index_posture"], contact=post["index_contact"])
        grasp_quality_batch(list(zip(index, thumbs)), gm)

    for _ in range(10):  # warm-up: imports, caches of the pinch constants
        one()
    out = []
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(iterations):
            one()
        out.append((time.process_time() - t0) / iterations)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--chains", default="5,10,20,40,80", help="comma-separated numbers of chains")
    p.add_argument("--iterations", type=int, default=100)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--seed", type=int, default=5)
    a = p.parse_args(argv)
    print(f"# load average {os.getloadavg()[0]:.2f} at start; medians of {a.repeats} × {a.iterations} iterations")
    print(f"{'chains':>6} {'ms / iteration':>15} {'ms / pair':>10}")
    for n in (int(v) for v in a.chains.split(",")):
        med = statistics.median(iteration_seconds(n, a.iterations, a.repeats, a.seed))
        print(f"{n:>6} {1e3 * med:>15.2f} {1e3 * med / n:>10.3f}")
    print(f"# load average {os.getloadavg()[0]:.2f} at end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
