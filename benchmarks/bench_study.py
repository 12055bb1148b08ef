"""Wall time of the whole design study on this machine, per stage, and where the band's time goes.

Usage::

    .venv/bin/python benchmarks/bench_study.py [--config paper|quick|test] [--workers N] [--out DIR]

Runs ``handgrasp.study.run_study`` from scratch into a scratch folder (default: a fresh temporary
folder, so the cached results in ``results/`` are untouched) and prints the per-stage wall times,
the total, and for the ``bands`` stage the summed per-stage times of its seeds' studies (each seed
runs in one worker process; the seeds run side by side). Target at paper scale: the study with its
seed band ≤ 6 minutes with 2 workers. Single-threaded BLAS is faster for the engine's tiny matrix
products on a shared machine; the numbers are quoted with ``OPENBLAS_NUM_THREADS=1`` unless the
variable is already set.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

if "OPENBLAS_NUM_THREADS" not in os.environ:  # before numpy is imported
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.execv(sys.executable, [sys.executable, *sys.argv])

from handgrasp import study  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="paper", choices=("paper", "quick", "test"))
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", default=None, help="results folder (default: a new temporary folder)")
    args = p.parse_args(argv)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix=f"bench_study_{args.config}_"))
    t0 = time.perf_counter()
    study.run_study(args.config, out=out, workers=args.workers, force=True, progress=False, log=None)
    total = time.perf_counter() - t0
    t = study.timings(out=out)
    print(f"config {args.config}, workers {args.workers or os.cpu_count()}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, results in {out}")
    for s in study.STAGES:
        print(f"  {s:<12} {t[s]['seconds']:8.1f} s")
    print(f"  {'total':<12} {total:8.1f} s  (target at paper scale: <= 360 s)")
    seeds = sorted((out / "bands" / "seeds").glob("seed*"))
    per: dict[str, float] = {}
    for d in seeds:
        for s, rec in study.timings(out=d).items():
            per[s] = per.get(s, 0.0) + rec["seconds"]
    if seeds:
        print(f"  bands: {len(seeds)} seeds, summed over their studies (one worker each):")
        for s, sec in sorted(per.items(), key=lambda kv: -kv[1]):
            print(f"    {s:<12} {sec:8.1f} s")
    (out / "benchmark.json").write_text(json.dumps({
        "config": args.config, "workers": args.workers, "total_seconds": round(total, 2),
        "stages": {s: t[s]["seconds"] for s in study.STAGES},
        "band_stages_summed": {s: round(v, 2) for s, v in per.items()}}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
