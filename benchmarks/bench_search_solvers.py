"""Solution quality of the local search's solvers at equal budget: the BLAS-free direct search against COBYLA.

Usage::

    .venv/bin/python benchmarks/bench_search_solvers.py [--config quick] [--seeds 1-8] [--restarts N]
                                                        [--solvers direct,cobyla] [--json FILE]

Runs the local search's restarts (``handgrasp.search.optimisers.run_task``, optimiser ``local``: screening,
successive halving of the local solves, routing annealing) with each solver (``search_solver``), for every
search seed in ``--seeds`` (``search_seed``; the scenario's own seed is not special) and every restart
``0 .. N-1`` (default: the scenario's ``search_restarts``), each with the restart's budget of the scenario
(``search_budget / search_restarts`` evaluations; ``--budget`` overrides it). The two solvers run the same
tasks one after the other, so a change of load on a shared machine hits them alike, and the screening of a
task is the same for both (it comes before the first solve). The greedy baseline does not use the solver
and is not run.

Prints, per solver, the median, quartiles and range of the final best feasible GQ over all (seed,
restart) tasks and its mean, the wins of each solver on the same task, the median per seed, and the
CPU time. With ``--json`` it also writes every task's result (atomically).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from handgrasp import config
from handgrasp.search import optimisers


def seeds_of(text: str) -> list[int]:
    """``"1-8"`` or ``"1,3,5"`` -> the seeds."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        a, sep, b = part.partition("-")
        try:
            out.extend(range(int(a), int(b) + 1) if sep else [int(a)])
        except ValueError:
            raise SystemExit(f"error: --seeds {text!r} is not allowed: expected seeds like 1-8 or 1,3,5") from None
    if not out:
        raise SystemExit(f"error: --seeds {text!r} is not allowed: expected at least one seed")
    return out


def quartiles(values: list[float]) -> tuple[float, float]:
    if len(values) < 2:
        return values[0], values[0]
    q = statistics.quantiles(values, n=4, method="inclusive")
    return q[0], q[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="quick", help="scenario (default quick)")
    ap.add_argument("--seeds", default="1-8", help="search seeds, e.g. 1-8 or 1,3,5 (default 1-8)")
    ap.add_argument("--restarts", type=int, default=None, help="restarts per seed (default: the scenario's)")
    ap.add_argument("--budget", type=int, default=None, help="evaluations per restart (default: the scenario's share)")
    ap.add_argument("--solvers", default="direct,cobyla", help="comma-separated values of search_solver")
    ap.add_argument("--json", default=None, help="write every task's result to this file")
    a = ap.parse_args()
    scen = config.load(a.config)
    solvers = [s.strip() for s in a.solvers.split(",") if s.strip()]
    for s in solvers:
        if s not in optimisers.SOLVERS:
            raise SystemExit(f"error: --solvers {s!r} is not allowed: expected some of {', '.join(optimisers.SOLVERS)}")
    seeds = seeds_of(a.seeds)
    restarts = scen["search_restarts"] if a.restarts is None else a.restarts
    if restarts < 1:
        raise SystemExit(f"error: --restarts {restarts} is not allowed: expected an integer ≥ 1")
    budget = a.budget if a.budget is not None else scen["search_budget"] // scen["search_restarts"]
    optimisers.local_plan(scen, budget)  # a named error before any work if the budget cannot be split
    print(f"# scenario {scen.name}: local search, {budget} evaluations per restart, seeds {seeds}, restarts "
          f"0..{restarts - 1}, solvers {solvers}; load average {os.getloadavg()[0]:.2f} ({os.cpu_count()} CPUs)",
          flush=True)
    rows = []
    for seed in seeds:
        for r in range(restarts):
            for solver in solvers:
                cfg = dict(scen.replace(search_seed=seed, search_solver=solver))
                t0 = time.process_time()
                out = optimisers.run_task({"cfg": cfg, "optimiser": "local", "restart": r, "budget": budget,
                                           "name": f"local_{r:03d}"})
                cpu = time.process_time() - t0
                best = max((d["gq"] for d in out["designs"] if d["feasible"]), default=None)
                rows.append({"seed": seed, "restart": r, "solver": solver, "best_gq": best, "used": out["used"],
                             "cpu_s": cpu})
                print(f"  seed {seed} restart {r} {solver:>6s}: best GQ "
                      f"{'none feasible' if best is None else f'{best:8.4f} N'} ({out['used']} evaluations, "
                      f"{cpu:.1f} s CPU)", flush=True)
    print(f"\n# final best feasible GQ (N) over {len(seeds) * restarts} tasks (seed × restart)")
    print(f"{'solver':>7s} {'median':>8s} {'quartiles':>17s} {'range':>17s} {'mean':>8s} {'CPU s':>7s}")
    for solver in solvers:
        v = [row["best_gq"] if row["best_gq"] is not None else 0.0 for row in rows if row["solver"] == solver]
        q1, q3 = quartiles(v)
        cpu = sum(row["cpu_s"] for row in rows if row["solver"] == solver)
        print(f"{solver:>7s} {statistics.median(v):8.3f} [{q1:6.3f}, {q3:6.3f}] [{min(v):6.3f}, {max(v):6.3f}] "
              f"{statistics.mean(v):8.3f} {cpu:7.0f}")
    if len(solvers) == 2:
        s0, s1 = solvers
        by = {(row["seed"], row["restart"], row["solver"]): row["best_gq"] or 0.0 for row in rows}
        pairs = [(by[(s, r, s0)], by[(s, r, s1)]) for s in seeds for r in range(restarts)]
        wins = sum(x > y for x, y in pairs)
        losses = sum(x < y for x, y in pairs)
        print(f"\n# same task: {s0} better in {wins}, {s1} better in {losses}, equal in {len(pairs) - wins - losses}")
        print("# median per seed (over its restarts): " + "; ".join(
            f"seed {s}: " + ", ".join(f"{sv} {statistics.median(by[(s, r, sv)] for r in range(restarts)):.2f}"
                                      for sv in solvers) for s in seeds))
    if a.json:
        path = Path(a.json)
        with tempfile.NamedTemporaryFile("w", dir=path.parent or ".", delete=False, suffix=".tmp") as fh:
            json.dump({"scenario": scen.name, "budget_per_restart": budget, "tasks": rows}, fh, indent=1)
        os.replace(fh.name, path)
        print(f"# tasks written to {path}")


if __name__ == "__main__":
    sys.exit(main())
