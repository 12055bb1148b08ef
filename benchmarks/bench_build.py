"""Where a build's time goes: CPU and wall seconds per study stage, per notebook and per test group.

Usage::

    .venv/bin/python benchmarks/bench_build.py [--config paper|quick] [--jobs N] [--no-tests] [--out FILE]

Runs, each as a child process of its own (so the CPU seconds are the child's, kernels and worker
processes included):

1. the study from scratch (``handgrasp study``) into a fresh temporary results folder
   (``HANDGRASP_RESULTS``; the cached results in ``results/`` are untouched), with the wall time of
   each stage from its ``timings.json``;
2. ``handgrasp build`` on those results (the prerequisites of the notebooks, every notebook
   ``--jobs`` at a time, the HTML), with its own per-notebook wall times;
3. every notebook once more on its own (papermill, results cached): what one page costs a reader
   who reruns it;
4. the test suite one file at a time (``pytest -n 0 FILE``: one process, so the CPU seconds are the
   file's own), then once whole as the README runs it (``pytest``: every core), unless ``--no-tests``.

It prints one table per part and writes them as JSON (``--out``, default
``artifacts/bench_build.json``). Run it on an otherwise idle machine: the figures are wall and CPU
seconds of this run, not a model of them. The build writes ``book/figures/`` and
``book/_build/`` of this checkout, as ``handgrasp build`` does.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(cmd: list[str], env: dict[str, str], cwd: Path = ROOT) -> dict[str, float]:
    """Run ``cmd``; its wall and CPU seconds (the CPU of every process it waited for)."""
    c0, w0 = _children_cpu(), time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rec = {"wall": round(time.perf_counter() - w0, 2), "cpu": round(_children_cpu() - c0, 2),
           "status": proc.returncode}
    if proc.returncode != 0:
        print(f"  ! {' '.join(cmd)} exited {proc.returncode}:\n{proc.stdout[-3000:]}", file=sys.stderr)
    return rec


def row(label: str, rec: dict[str, float]) -> None:
    print(f"  {label:<40} wall {rec['wall']:8.1f} s   cpu {rec['cpu']:8.1f} s"
          + ("" if rec.get("status", 0) == 0 else f"   FAILED ({rec['status']})"))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="paper", choices=("paper", "quick"))
    p.add_argument("--jobs", type=int, default=None, help="notebooks at a time in the build (default: all cores)")
    p.add_argument("--no-tests", action="store_true", help="skip part 4 (the test files)")
    p.add_argument("--out", default=str(ROOT / "artifacts" / "bench_build.json"))
    args = p.parse_args(argv)
    results = Path(tempfile.mkdtemp(prefix="bench_build_"))
    env = {**os.environ, "HANDGRASP_RESULTS": str(results)}
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    report: dict[str, object] = {"config": args.config, "cpus": os.cpu_count(), "results": str(results)}
    print(f"bench_build: config {args.config}, {os.cpu_count()} cores, results in {results}")

    print("1. the study from scratch")
    rec = timed([str(BIN / "handgrasp"), "study", "--config", args.config, "--no-progress"], env)
    row("study (all stages)", rec)
    stages = json.loads((results / args.config / "timings.json").read_text())
    for s, t in stages.items():
        print(f"    {s:<38} wall {t['seconds']:8.1f} s")
    report["study"] = {**rec, "stages": {s: t["seconds"] for s, t in stages.items()}}

    print("2. handgrasp build on those results")
    cmd = [str(BIN / "handgrasp"), "build"] + (["--quick"] if args.config == "quick" else [])
    cmd += [] if args.jobs is None else ["--jobs", str(args.jobs)]
    rec = timed(cmd, env)
    row("build (prerequisites, notebooks, HTML)", rec)
    times = json.loads((ROOT / "book" / "figures" / "build_times.json").read_text())
    for label, sec in times.get("study", {}).get("prerequisites", {}).items():
        print(f"    {label:<38} wall {sec:8.1f} s")
    for name, t in times.get("notebooks", {}).items():
        print(f"    notebook {name:<29} wall {t['seconds']:8.1f} s")
    report["build"] = {**rec, "prerequisites": times.get("study", {}).get("prerequisites", {}),
                       "notebooks": {n: t["seconds"] for n, t in times.get("notebooks", {}).items()},
                       "html": times.get("book_seconds")}

    print("3. each notebook alone (results cached)")
    scratch = Path(tempfile.mkdtemp(prefix="bench_build_nb_"))
    per: dict[str, dict[str, float]] = {}
    for name in times.get("notebooks", {}):
        rec = timed([str(BIN / "papermill"), f"notebooks/{name}.ipynb", str(scratch / f"{name}.ipynb"),
                     "-p", "scenario", args.config, "--no-progress-bar"], env)
        row(name, rec)
        per[name] = rec
    report["notebooks_alone"] = per

    if not args.no_tests:
        print("4. the tests, one file at a time")
        tests: dict[str, dict[str, float]] = {}
        for f in sorted((ROOT / "tests").glob("test_*.py")) + [ROOT / "notebooks"]:
            rec = timed([str(BIN / "pytest"), "-q", "-n", "0", "-p", "no:randomly", str(f.relative_to(ROOT))], env)
            row(f.relative_to(ROOT).as_posix(), rec)
            tests[f.relative_to(ROOT).as_posix()] = rec
        report["tests"] = tests
        tot = {k: round(sum(r[k] for r in tests.values()), 1) for k in ("wall", "cpu")}
        print(f"  {'all test files':<40} wall {tot['wall']:8.1f} s   cpu {tot['cpu']:8.1f} s")
        whole = timed([str(BIN / "pytest"), "-q", "-p", "no:randomly"], env)
        row("the whole suite (pytest, every core)", whole)
        report["tests_whole"] = whole
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    print(f"written {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
