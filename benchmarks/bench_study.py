"""Wall time of the whole design study on this machine, per stage.

Usage::

    .venv/bin/python benchmarks/bench_study.py [--config paper|quick] [--workers N] [--out DIR]

Runs ``handgrasp.study.run_study`` with ``force=True`` into a scratch folder (default: a fresh
temporary folder, so the cached results in ``results/`` are untouched) and prints the per-stage
wall times and the total. Target at paper scale: ≤ 5 minutes on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from handgrasp import study


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="paper", choices=sorted(study.CONFIGS))
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", default=None, help="results folder (default: a new temporary folder)")
    args = p.parse_args(argv)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix=f"bench_study_{args.config}_"))
    t0 = time.perf_counter()
    study.run_study(args.config, out=out, workers=args.workers, force=True, progress=False)
    total = time.perf_counter() - t0
    t = study.timings(out=out)
    print(f"\nconfig {args.config}, workers {args.workers or os.cpu_count()}, results in {out}")
    for s in study.STAGES:
        print(f"  {s:<12} {t[s]['seconds']:8.1f} s")
    print(f"  {'total':<12} {total:8.1f} s  (target at paper scale: <= 300 s)")
    (out / "benchmark.json").write_text(json.dumps({"config": args.config, "workers": args.workers,
                                                    "total_seconds": round(total, 2),
                                                    "stages": {s: t[s]["seconds"] for s in study.STAGES}},
                                                   indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
