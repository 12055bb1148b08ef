"""Benchmark: the band's chains run seed by seed (as the band once did) against all seeds in one lockstep group.

Run ``python benchmarks/bench_band_merge.py [--seeds 5] [--stages step1,step2,convergence] [--repeats 2]``
after a paper build (it reads the band's cached stage inputs under ``results/paper/bands/seeds/``).
Single process, one core.

Every seed of the band is a study of its own. Alone, its chain stages score 10 chains per batch call
(steps 1 and 2: 10 designs, finger after finger) or 11 + 10 (the convergence runs, in
:data:`handgrasp.study.chains.LOCKSTEP` groups); the band now advances its seeds in groups of
:data:`handgrasp.study.runner.BAND_LOCKSTEP` (:class:`handgrasp.study.stages.Lockstep`), whose
chains share each batch. This benchmark runs the chains of the first ``--seeds`` seeds of the band
from their cached inputs, once as each seed's own groups and once as one group of all of them,
alternated, and prints the CPU seconds and their ratio. The chains' random streams are those of the
first seed with the designs renumbered (100 k + d for seed k): the same work, not the band's numbers,
which this does not write. Merging seeds fixes which pairs share a batch, and with it the last bits
of their grasp quality: a change of the results, not of speed alone.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import pandas as pd  # noqa: E402

from handgrasp import config  # noqa: E402
from handgrasp.paths import RESULTS_DIR  # noqa: E402
from handgrasp.study import chains  # noqa: E402
from handgrasp.study.runner import band_scenario  # noqa: E402


def seed_members(folder: Path, k: int, stage: str, cfg: dict[str, Any]) -> list[dict[str, Any]]:
    """The chain members of one seed's ``stage`` (hands for steps 1 and 2, runs for the convergence)."""
    sel = pd.read_csv(folder / "crossover" / "selected.csv")
    if stage == "step1":
        return [{"design": 100 * k + h["design"], "hand": {f: h[f] for f in ("index", "thumb")}}
                for h in chains.hand_from_selected(sel, cfg)]
    s1 = json.loads((folder / "step1" / "designs.json").read_text())
    if stage == "step2":
        return [{"design": 100 * k + h["design"], "hand": {f: h[f] for f in ("index", "thumb")}} for h in s1]
    d = cfg["convergence_design"]
    start, moved = chains.hand_from_selected(sel, cfg)[d], s1[d]
    runs = [{"hand": {f: start[f] for f in ("index", "thumb")}, "field": "centres", "run": 100 * k + n}
            for n in range(cfg["n_random_starts"] + 1)]
    return runs + [{"hand": {f: moved[f] for f in ("index", "thumb")}, "field": "tensions", "run": 100 * k + n}
                   for n in range(cfg["n_tension_seeds"])]


def run_group(stage: str, cfg: dict[str, Any], members: list[dict[str, Any]]) -> None:
    """One lockstep group of chains, checkpointed into a scratch folder."""
    job: dict[str, Any] = {"cfg": cfg, "stage_dir": tempfile.mkdtemp(prefix="bench_band_merge_"), "key": "bench"}
    if stage == "convergence":
        chains.convergence_job({**job, "runs": members})
    else:
        chains.optimise_job({**job, "hands": members, "stage": stage,
                             "field": "centres" if stage == "step1" else "tensions"})


def cpu_seconds(stage: str, cfg: dict[str, Any], per_seed: list[list[dict[str, Any]]], merged: bool) -> float:
    t0 = time.process_time()
    if merged:
        run_group(stage, cfg, [m for seed in per_seed for m in seed])
    else:  # as the study: each seed's members in its own lockstep groups
        for seed in per_seed:
            for group in chains.lockstep_groups(seed):
                run_group(stage, cfg, group)
    return time.process_time() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5, help="band seeds merged (default 5: one of two workers' share)")
    p.add_argument("--stages", default="step1,step2,convergence")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--results", default=str(RESULTS_DIR / "paper"), help="a paper study's results folder")
    a = p.parse_args(argv)
    folders = sorted((Path(a.results) / "bands" / "seeds").glob("seed*"))[:a.seeds]
    if len(folders) < a.seeds:
        p.error(f"{a.results}/bands/seeds holds {len(folders)} seed studies, not {a.seeds}: "
                "run `handgrasp build` first")
    cfg = band_scenario(dict(config.PAPER), int(folders[0].name.removeprefix("seed")))
    print(f"# {a.seeds} band seeds; CPU seconds, medians of {a.repeats}, separate and merged alternated; "
          f"load average {os.getloadavg()[0]:.2f} at start")
    print(f"{'stage':<12} {'chains':>6} {'separate':>9} {'merged':>9} {'ratio':>6}")
    for stage in a.stages.split(","):
        per_seed = [seed_members(f, k, stage, cfg) for k, f in enumerate(folders)]
        sep, mer = [], []
        for _ in range(a.repeats):
            sep.append(cpu_seconds(stage, cfg, per_seed, merged=False))
            mer.append(cpu_seconds(stage, cfg, per_seed, merged=True))
        s, m = statistics.median(sep), statistics.median(mer)
        print(f"{stage:<12} {sum(map(len, per_seed)):>6} {s:>9.2f} {m:>9.2f} {m / s:>6.2f}")
    print(f"# load average {os.getloadavg()[0]:.2f} at end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
