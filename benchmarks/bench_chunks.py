"""How grasp_quality_batch cuts a batch into padded chunks: the cost model's figures, and old against new.

Usage::

    .venv/bin/python benchmarks/bench_chunks.py [--repeats 5] [--iterations 40]

Single process, one core, single-threaded BLAS. Two parts:

1. **The cost model** (:data:`handgrasp.batch._CHUNK_FIXED` and the per-pair terms). 400 Monte Carlo
   designs of the paper scenario (100 per class); their S3 are memoised by a first call, so each
   timed call is the padded kernel alone. For the 60 smallest, 60 middle and 60 largest pairs (by
   the larger S3 triangulation of the two fingers) it prints the CPU ms of one call of 10 and of 60
   pairs, hence the cost per chunk and per pair at that size, and the 60 smallest with the largest
   pair added (all padded to its size).
2. **Old against new chunker, alternated in one run.** One lockstep iteration of 10 and of 50 greedy
   chains (``bench_lockstep.py``: moved index fingers, their force sets, one batch call), with the
   chunker before the cost model (sorted by size, a new chunk when a pair is more than 1.5 times the
   chunk's first) and with :func:`handgrasp.batch._chunks`; medians of ``--repeats``, their ratio and
   the largest relative difference of the grasp qualities of one batch.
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
from bench_lockstep import iteration_seconds  # noqa: E402

from handgrasp import batch, config, robot, structure  # noqa: E402
from handgrasp import montecarlo as MC  # noqa: E402
from handgrasp.settings import GraspModel  # noqa: E402


def spread_chunks(ok_pairs, hulls, spread=1.5):
    """The chunker before the cost model: sorted by size, a new chunk past ``spread`` x the chunk's first."""
    if not ok_pairs:
        return []
    size = np.array([max(len(hulls[si][1]), len(hulls[st][1])) for _, si, st in ok_pairs])
    chunks, cur, first = [], [], None
    for n in np.argsort(size, kind="stable"):
        if cur and (len(cur) >= batch._CHUNK or size[n] > spread * first):
            chunks.append(cur)
            cur = []
        if not cur:
            first = size[n]
        cur.append(ok_pairs[n])
    chunks.append(cur)
    return chunks


def cpu_ms(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        ts.append(time.process_time() - t0)
    return 1e3 * statistics.median(ts)


def cost_model(repeats: int) -> None:
    gm = GraspModel.of(dict(config.load("paper")))
    model = MC._model({}, None)
    pairs = []
    for ci in range(len(structure.CLASSES)):
        drawn = MC._draw_designs(2, [(ci, k) for k in range(100)], model)
        sets = [robot.finger_forcesets([p[f] for _, p in drawn], posture=model[f"{name}_posture"],
                                       contact=model[f"{name}_contact"]) for f, name in enumerate(("index", "thumb"))]
        pairs += list(zip(*sets))
    batch.grasp_quality_batch(pairs, gm)  # memoises every S3: the timed calls are the padded kernel
    key = (gm.mu, gm.cone_sides, gm.cone)
    size = np.array([max(len(batch._s3_memo(a)[key][0][1]), len(batch._s3_memo(b)[key][0][1])) for a, b in pairs])
    order = np.argsort(size, kind="stable")
    print(f"# 1. the cost model: {len(pairs)} pairs, S3 triangles min/median/max "
          f"{size.min()}/{int(np.median(size))}/{size.max()}; CPU ms of one call (median of {repeats})")
    print(f"{'pairs':>24} {'10 pairs':>9} {'60 pairs':>9} {'ms/chunk':>9} {'ms/pair':>8}")
    half = len(pairs) // 2
    for name, sel in (("60 smallest", order[:60]), ("60 middle", order[half - 30:half + 30]),
                      ("60 largest", order[-60:])):
        t10 = cpu_ms(lambda s=sel: batch.grasp_quality_batch([pairs[i] for i in s[:10]], gm), repeats)
        t60 = cpu_ms(lambda s=sel: batch.grasp_quality_batch([pairs[i] for i in s], gm), repeats)
        per = (t60 - t10) / 50
        label = f"{name} ({size[sel].min()}-{size[sel].max()})"
        print(f"{label:>24} {t10:9.2f} {t60:9.2f} {t10 - 10 * per:9.2f} {per:8.3f}")
    sel = np.r_[order[:60], order[-1:]]
    padded = cpu_ms(lambda: batch.grasp_quality_batch([pairs[i] for i in sel], gm), repeats)
    print(f"{'60 smallest + largest':>24} {'':9} {padded:9.2f}   (all padded to {size[order[-1]]} triangles)")


def old_against_new(repeats: int, iterations: int) -> None:
    print(f"\n# 2. one lockstep iteration, old chunker (spread 1.5) and the cost model alternated; "
          f"CPU ms, medians of {repeats} x {iterations} iterations")
    new = batch._chunks
    res: dict[tuple[str, int], list[float]] = {}
    for _ in range(2):
        for name, fn in (("old", spread_chunks), ("new", new)):
            batch._chunks = fn
            for n in (10, 50):
                res.setdefault((name, n), []).append(statistics.median(iteration_seconds(n, iterations, repeats, 5)))
    batch._chunks = new
    print(f"{'chains':>6} {'old':>14} {'new':>14} {'new/old':>8}")
    for n in (10, 50):
        o, w = res[("old", n)], res[("new", n)]
        print(f"{n:>6} {' / '.join(f'{1e3 * v:.2f}' for v in o):>14} {' / '.join(f'{1e3 * v:.2f}' for v in w):>14} "
              f"{statistics.median(w) / statistics.median(o):8.3f}")
    # the same 200 Monte Carlo pairs through both chunkers
    model = MC._model({}, None)
    drawn = [d for ci in range(4) for d in MC._draw_designs(3, [(ci, k) for k in range(50)], model)]
    sets = [robot.finger_forcesets([p[f] for _, p in drawn], posture=model[f"{name}_posture"],
                                   contact=model[f"{name}_contact"]) for f, name in enumerate(("index", "thumb"))]
    pairs = list(zip(*sets))
    gq = {}
    for name, fn in (("old", spread_chunks), ("new", new)):
        batch._chunks = fn
        gq[name] = np.array([q.value for q in batch.grasp_quality_batch(pairs, model["grasp_model"])])
    batch._chunks = new
    rel = np.max(np.abs(gq["new"] - gq["old"]) / np.maximum(np.abs(gq["old"]), 1e-300))
    print(f"200 Monte Carlo pairs in one call: largest relative difference of GQ {rel:.2e}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--iterations", type=int, default=40)
    a = p.parse_args(argv)
    print(f"# load average {os.getloadavg()[0]:.2f} at start")
    cost_model(a.repeats)
    old_against_new(a.repeats, a.iterations)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
