"""Wall time of the paper-scale Monte Carlo (4 classes x 1000 hand designs), serial and in parallel.

Usage::

    .venv/bin/python benchmarks/bench_montecarlo.py [--n-per-class 1000] [--workers 1,2] [--sample 40]

Prints

* per-stage medians and minima per design (CPU time of this process and wall time), timed serially
  on a sample of designs of every class: drawing the admissible index + thumb sign matrices
  (rejection sampling), building the two finger force sets, and the grasp quality;
* the total wall time of ``run_monte_carlo(n_per_class=...)`` for every requested worker count
  (``workers=`` argument; 1 = in-process), the CPU time of the parent and of the worker processes
  (so "cores busy" = CPU / wall shows whether the cores were actually available), the speed-up over
  the first, and a check that every worker count gives the identical table;
* the load average (1/5/15 min) at the start and at the end: the machine may be shared, so
  compare runs only under similar load.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

from handgrasp import config, robot, structure
from handgrasp import montecarlo as MC
from handgrasp.quality import grasp_quality


def load():
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average n/a"


def clocks():
    return time.process_time(), time.perf_counter()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-per-class", type=int, default=1000)
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts, e.g. 1,2")
    ap.add_argument("--sample", type=int, default=40, help="designs per class for the per-stage medians")
    ap.add_argument("--seed", type=int, default=config.PAPER["seed"])  # run_monte_carlo's default
    a = ap.parse_args()
    workers = [int(w) for w in a.workers.split(",") if w.strip()]
    print(f"# start: {load()} ({os.cpu_count()} CPUs)")

    stages = ("generation", "force sets", "grasp quality")
    t = {c: {s: {"cpu": [], "wall": []} for s in stages} for c in structure.CLASSES}
    for ci, cls in enumerate(structure.CLASSES):
        for k in range(a.sample):
            c0, w0 = clocks()
            d = {}
            for finger, ss in zip(("index", "thumb"), MC.design_streams(a.seed, ci, k)):
                T = structure.class_template(finger, cls)
                s, _ = MC.draw_admissible(T, np.random.default_rng(ss))
                getattr(robot, "note_admissible", lambda s: None)(s)  # as run_monte_carlo does
                d[finger] = robot.FingerDesign.equal_tensions(finger, s)
            c1, w1 = clocks()
            fi, ft = robot.finger_forceset(d["index"]), robot.finger_forceset(d["thumb"])
            c2, w2 = clocks()
            grasp_quality(fi, ft)
            c3, w3 = clocks()
            for s, (ca, cb, wa, wb) in zip(stages, ((c0, c1, w0, w1), (c1, c2, w1, w2), (c2, c3, w2, w3))):
                t[cls][s]["cpu"].append(cb - ca)
                t[cls][s]["wall"].append(wb - wa)
    print(f"\n# per design, serial, {a.sample} designs per class: median / minimum, ms")
    print(f"{'class':5s} " + " ".join(f"{s + ' cpu':>22s} {s + ' wall':>22s}" for s in stages))
    for cls in structure.CLASSES:
        cells = []
        for s in stages:
            for clk in ("cpu", "wall"):
                v = 1e3 * np.asarray(t[cls][s][clk])
                cells.append(f"{np.median(v):13.2f} / {v.min():6.2f}")
        print(f"{cls:5s} " + " ".join(cells))
    allc = {s: 1e3 * np.concatenate([t[c][s]["cpu"] for c in structure.CLASSES]) for s in stages}
    tot = sum(allc.values())
    print("all   " + ", ".join(f"{s} {np.median(allc[s]):.2f} ms" for s in stages)
          + f"; whole design {np.median(tot):.2f} ms (cpu medians)")

    print(f"\n# run_monte_carlo(n_per_class={a.n_per_class}, seed={a.seed}): total wall time")
    first = None
    for w in workers:
        l0 = load()
        k0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        c0, w0 = clocks()
        df = MC.run_monte_carlo(n_per_class=a.n_per_class, seed=a.seed, workers=w, progress=False)
        c1, w1 = clocks()
        k1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        child = (k1.ru_utime + k1.ru_stime) - (k0.ru_utime + k0.ru_stime)
        wall = w1 - w0
        same = ""
        if first is None:
            first = (df, wall)
        else:
            same = (f", speed-up {first[1] / wall:.2f}x over workers={workers[0]}, "
                    f"table identical: {df.equals(first[0])}")
        print(f"workers={w}: {len(df)} designs, wall {wall:.1f} s ({1e3 * wall / len(df):.2f} ms per design), "
              f"cpu: parent {c1 - c0:.1f} s + workers {child:.1f} s = {(c1 - c0 + child) / wall:.2f} cores busy"
              f"{same}  [{l0} before]")
    print(f"\n# end: {load()}")


if __name__ == "__main__":
    main()
