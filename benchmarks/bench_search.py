"""Throughput of the design search: grasp-quality evaluations per second with 1 and 2 workers.

Usage::

    .venv/bin/python benchmarks/bench_search.py [--config quick] [--workers 1,2] [--repeats 3] [--budget N]

Runs the same search (``handgrasp.search.run_search``, recomputed into temporary folders) for every
worker count, alternating the counts ``--repeats`` times so that a change of load on a shared machine
hits them alike, and prints side by side, per worker count, the median and the range of

* the wall time of the whole call (for more than one worker it includes starting the local Dask cluster
  and importing the package in its worker processes),
* evaluations per second over that wall time (every optimiser's budget, all restarts),
* evaluations per second of the task phase alone (``timings.json``: from submitting the tasks to the
  last result),

the speed-up of the task phase over the first worker count, and a check that every run wrote the
identical ``search.json``. The load average at start and end says whether the cores were free.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from handgrasp import config
from handgrasp.search import plan, run_search, search_timings


def load() -> str:
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average n/a"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="quick", help="scenario (default quick: a search of a few tens of seconds)")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=int, default=None, help="evaluations per optimiser (default: the scenario's)")
    a = ap.parse_args()
    workers = [int(w) for w in a.workers.split(",") if w.strip()]
    scen = config.load(a.config)
    if a.budget is not None:
        scen = scen.replace(search_budget=a.budget)
    evals = sum(j["budget"] for j in plan(scen))
    print(f"# start: {load()} ({os.cpu_count()} CPUs); scenario {scen.name}: {len(plan(scen))} tasks, "
          f"{evals} evaluations per search")
    wall: dict[int, list[float]] = {w: [] for w in workers}
    phase: dict[int, list[float]] = {w: [] for w in workers}
    outputs: set[bytes] = set()
    with tempfile.TemporaryDirectory(prefix="bench-search-") as tmp:
        for rep in range(a.repeats):
            for w in workers:
                out = Path(tmp) / f"w{w}-r{rep}" / "search"
                t0 = time.perf_counter()
                run_search(scen, out=out, workers=w, progress=False, log=None, force=True)
                wall[w].append(time.perf_counter() - t0)
                phase[w].append(float(search_timings(scen, out)["seconds"]))
                outputs.add((out / "search.json").read_bytes())
                print(f"  run {rep + 1}/{a.repeats}, {w} worker(s): {wall[w][-1]:7.1f} s", flush=True)
    print(f"\n# {a.repeats} runs per worker count, median [min, max]")
    print(f"{'workers':>7s} {'wall s':>24s} {'evaluations/s (wall)':>28s} {'evaluations/s (tasks)':>28s} "
          f"{'speed-up (tasks)':>17s}")
    base = statistics.median(evals / p for p in phase[workers[0]])
    for w in workers:
        rate_w = [evals / t for t in wall[w]]
        rate_p = [evals / t for t in phase[w]]
        med_p = statistics.median(rate_p)
        print(f"{w:7d} {statistics.median(wall[w]):9.1f} [{min(wall[w]):5.1f}, {max(wall[w]):5.1f}] "
              f"{statistics.median(rate_w):13.1f} [{min(rate_w):5.1f}, {max(rate_w):5.1f}] "
              f"{med_p:13.1f} [{min(rate_p):5.1f}, {max(rate_p):5.1f}] {med_p / base:17.2f}")
    print(f"\nidentical search.json in every run: {len(outputs) == 1}")
    print(f"# end: {load()}")


if __name__ == "__main__":  # Dask's worker processes start by importing this file: no work at import
    main()
