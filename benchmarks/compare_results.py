"""Compare two study results folders: the same files, the same discrete outcomes, equal numbers.

Usage::

    .venv/bin/python benchmarks/compare_results.py DIR_A DIR_B [--rtol 1e-9] [--bytes] [--added STAGE ...]

For every results data file (CSV tables, JSON objects and YAML design files; provenance sidecars, manifests and
``timings.json`` are left out because they name commits, keys and wall times) it reports whether
the two copies are byte-identical, and otherwise compares them cell by cell: text, integer and
boolean cells (sign matrices, classes, accepted steps, flags, rankings) must be identical, floats
equal to ``--rtol`` relative (absolute for values below 1e-300). Exit status 0 when everything
agrees (``--bytes``: only when every file is byte-identical), 1 otherwise; the last line is a
one-line verdict. ``--added STAGE`` allows the files of a stage that only B's code has (for example
``--added routings`` against results from before that stage existed): they are counted, not compared.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

SKIP = ("timings.json", "manifest.json", ".lock", "benchmark.json")


def data_files(root: Path) -> list[str]:
    out = []
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if not p.is_file() or p.name.endswith(".meta.json") or p.name in SKIP or "/.checkpoints/" in f"/{rel}":
            continue
        out.append(rel)
    return out


def _num_equal(a: float, b: float, rtol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if a == b:
        return True
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


def compare_json(a: Any, b: Any, rtol: float, path: str, problems: list[str], stats: dict) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            problems.append(f"{path}: keys differ: {sorted(set(a) ^ set(b))}")
        for k in sorted(set(a) & set(b)):
            compare_json(a[k], b[k], rtol, f"{path}.{k}", problems, stats)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            problems.append(f"{path}: lengths {len(a)} != {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(x, y, rtol, f"{path}[{i}]", problems, stats)
    elif isinstance(a, float) or isinstance(b, float):
        numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (a, b))
        if not numeric:
            problems.append(f"{path}: {a!r} != {b!r}")
            return
        stats["numbers"] += 1
        if a != b:
            stats["max_rel"] = max(stats["max_rel"], abs(a - b) / max(abs(a), abs(b), 1e-300))
        if not _num_equal(float(a), float(b), rtol):
            problems.append(f"{path}: {a!r} != {b!r} (beyond rtol {rtol:g})")
    else:
        stats["discrete"] += 1
        if a != b:
            problems.append(f"{path}: {a!r} != {b!r} (a discrete value)")


def compare_csv(da: bytes, db: bytes, rtol: float, path: str, problems: list[str], stats: dict) -> None:
    A, B = pd.read_csv(io.BytesIO(da)), pd.read_csv(io.BytesIO(db))
    if list(A.columns) != list(B.columns) or A.shape != B.shape:
        problems.append(f"{path}: shape/columns differ {A.shape} {list(A.columns)[:5]} vs {B.shape}")
        return
    for col in A.columns:
        a, b = A[col], B[col]
        if pd.api.types.is_float_dtype(a) and pd.api.types.is_float_dtype(b):
            for i, (x, y) in enumerate(zip(a, b)):
                stats["numbers"] += 1
                if x != y and not (math.isnan(x) and math.isnan(y)):
                    stats["max_rel"] = max(stats["max_rel"], abs(x - y) / max(abs(x), abs(y), 1e-300))
                if not _num_equal(float(x), float(y), rtol):
                    problems.append(f"{path}: row {i}, column {col}: {x!r} != {y!r}")
        else:
            stats["discrete"] += len(a)
            diff = [(i, x, y) for i, (x, y) in enumerate(zip(a, b)) if not (x == y or (pd.isna(x) and pd.isna(y)))]
            for i, x, y in diff[:5]:
                problems.append(f"{path}: row {i}, column {col}: {x!r} != {y!r} (a discrete value)")


def compare(dir_a: Path, dir_b: Path, rtol: float = 1e-9, added: tuple[str, ...] = ()) -> dict[str, Any]:
    """Compare two results folders; returns a report dict (see the module docstring)."""
    fa, fb = data_files(dir_a), data_files(dir_b)
    new = [f for f in fb if f not in fa and set(f.split("/")[:-1]) & set(added)]
    fb = [f for f in fb if f not in new]
    problems: list[str] = []
    if fa != fb:
        problems.append(f"file lists differ: only in A {sorted(set(fa) - set(fb))}, "
                        f"only in B {sorted(set(fb) - set(fa))}")
    stats = {"files": 0, "identical_files": 0, "numbers": 0, "discrete": 0, "max_rel": 0.0, "added": len(new)}
    for rel in sorted(set(fa) & set(fb)):
        da, db = (dir_a / rel).read_bytes(), (dir_b / rel).read_bytes()
        stats["files"] += 1
        if da == db:
            stats["identical_files"] += 1
            continue
        if rel.endswith(".json"):
            compare_json(json.loads(da), json.loads(db), rtol, rel, problems, stats)
        elif rel.endswith((".yaml", ".yml")):  # design files written by the search
            compare_json(yaml.safe_load(da), yaml.safe_load(db), rtol, rel, problems, stats)
        elif rel.endswith(".csv"):
            compare_csv(da, db, rtol, rel, problems, stats)
        else:
            problems.append(f"{rel}: differs (not a table or JSON)")
    return {"problems": problems, **stats}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    p.add_argument("--rtol", type=float, default=1e-9)
    p.add_argument("--bytes", action="store_true", help="require byte-identical files")
    p.add_argument("--added", nargs="*", default=[], help="stages only B's code has: their files are not compared")
    args = p.parse_args(argv)
    rep = compare(args.a, args.b, args.rtol, tuple(args.added))
    for line in rep["problems"][:50]:
        print("  " + line)
    if len(rep["problems"]) > 50:
        print(f"  ... and {len(rep['problems']) - 50} more")
    ok = not rep["problems"] and (not args.bytes or rep["identical_files"] == rep["files"])
    print(f"{'AGREE' if ok else 'DIFFER'}: {rep['identical_files']}/{rep['files']} files byte-identical; "
          f"{rep['discrete']} discrete cells compared, {rep['numbers']} numbers compared, max relative difference "
          f"{rep['max_rel']:.3g} (rtol {args.rtol:g}); {len(rep['problems'])} problem(s)"
          + (f"; {rep['added']} file(s) of added stages {args.added} not compared" if args.added else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
