"""The stages of the study (IJRR §2.3), each a function of one :class:`StageContext`.

``routings``
    The admissible sign matrices of 1000 random (index, thumb) designs per tendon class
    (:func:`handgrasp.montecarlo.draw_routings`); they need no geometry, so studies that differ only
    in postures, contacts, tensions or the grasp model share them. Checkpointed per class.
``montecarlo``
    Those designs with centred joints and equal tensions, their MIVs and grasp quality
    (:func:`handgrasp.montecarlo.run_monte_carlo`); checkpointed per class.
``crossover``
    The 10 index and 10 thumb structure matrices of highest MIV (all classes pooled) crossed
    into 100 hands; the 10 of highest grasp quality go on (:mod:`handgrasp.crossover`).
``step1``
    Greedy MCMC of the joint centres, 150 iterations per finger, index first then thumb with
    the optimised index (:mod:`handgrasp.mcmc`); checkpointed per chain and mid-chain.
``step2``
    Greedy MCMC of the maximal-tension distribution from equal tensions, same scheme.
``convergence``
    Figure 8: one index finger from the centre and 10 random starts (step 1), and the step-2
    tension chain of the same finger with 10 seeds.
``summary``
    Every headline number of the reproduction table (:mod:`handgrasp.summary`).

A stage reads only its upstream stages' outputs (``ctx.upstream``) and returns its own, as the
objects of :data:`handgrasp.study.schema.OUTPUTS`. The cache key of a stage follows the code its
function actually uses (:func:`handgrasp.cache.code_sources`), so editing plotting, the book or the
command line never reruns it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
import pandas as pd

from .. import assumptions, cache, config, crossover, human, montecarlo, statistics, summary
from ..executor import map_ordered
from ..settings import GraspModel, hand_geometry
from . import chains

__all__ = ["StageContext", "Lockstep", "RUNNERS", "SEED_STAGES", "LOCKSTEP_STAGES"]


@dataclass
class StageContext:
    """Everything a stage function may use.

    Attributes
    ----------
    cfg : dict
        The scenario's values (validated).
    upstream : dict
        ``{stage: outputs}`` of the upstream stages.
    ckpt : handgrasp.cache.Checkpoints
        This stage's checkpoints (scoped by its key).
    workers : int
        Worker processes for independent jobs.
    progress : bool
        Progress bars on stderr.
    log : callable
        One line per event.
    scheduler : str or None
        Where independent jobs run (:func:`handgrasp.executor.map_ordered`): ``None`` a process pool,
        ``"local"`` a local Dask cluster, or a Dask scheduler's address (its workers must see the
        results folder, where chains write their checkpoints).
    run_seeds : callable or None
        ``run_seeds(seeds) -> [numbers, ...]``: the whole study with other root seeds (given by the
        runner to the ``bands`` stage, which must not import the runner).
    lockstep : Lockstep or None
        The band's seed studies whose chains advance with this study's (None: its chains alone).
    """

    cfg: dict[str, Any]
    upstream: dict[str, Any]
    ckpt: cache.Checkpoints
    workers: int
    progress: bool
    log: Callable[[str], None]
    run_seeds: Callable[[list[int]], list[dict[str, Any]]] | None = None
    scheduler: str | None = None
    lockstep: Lockstep | None = None


@dataclass
class Lockstep:
    """Seed studies of the band whose chain stages run as one lockstep group.

    The same study with several root seeds scores the proposals of all their chains in the same
    batch calls (fewer, larger calls: the band's chains cost about two thirds). Which chains share a
    batch fixes the last bits of their grasp quality, so the group's seeds are part of the chain
    stages' keys (the runner's), and the group is always computed whole.

    Attributes
    ----------
    seeds : list of int
        The group's root seeds, in order (this study's among them).
    upstream : callable
        ``upstream(seed) -> {stage: outputs}``: the stage's upstream outputs of another seed of the group.
    ckpt : handgrasp.cache.Checkpoints
        The group's checkpoints (one folder for all its seeds, scoped by the group's key): the first
        seed to run the stage computes every seed's chains there, the others read them back.
    """

    seeds: list[int]
    upstream: Callable[[int], dict[str, Any]]
    ckpt: cache.Checkpoints


def _lockstep_chains(ctx: StageContext, job_fn: Callable[[Mapping[str, Any]], dict[str, Any]], job: Mapping[str, Any],
                     members_of: Callable[[dict[str, Any]], list[dict[str, Any]]], given: str, returned: str,
                     desc: str) -> list[Any]:
    """The study's own results of the chain jobs ``job_fn`` on the members ``members_of(upstream)``, in order.

    Alone, the study's members run in :func:`chains.lockstep_groups`. In a band's lockstep group
    (``ctx.lockstep``), the members of every seed of the group run as one group, each with its seed's
    random streams and checkpoint names, in the group's checkpoints; only this seed's results are kept.
    ``given`` / ``returned``: the key of the members in a job and of their results in its return value.
    """
    own = int(ctx.cfg["seed"])
    lk = ctx.lockstep
    if lk is None:
        tagged = [(own, m) for m in members_of(ctx.upstream)]
        ckpt = ctx.ckpt
    else:
        tagged = [(t, {**m, "seed": t, "prefix": f"seed{t}_"})
                  for t in lk.seeds for m in members_of(ctx.upstream if t == own else lk.upstream(t))]
        ckpt = lk.ckpt
    members = [m for _, m in tagged]
    groups = chains.lockstep_groups(members) if lk is None else [members]
    jobs = [{**job, "stage_dir": str(ckpt.stage_dir), "key": ckpt.key, "progress": ctx.progress, given: g}
            for g in groups]
    res = [x for r in map_ordered(job_fn, jobs, workers=ctx.workers, progress=ctx.progress, desc=desc,
                                  scheduler=ctx.scheduler) for x in r[returned]]
    return [x for (t, _), x in zip(tagged, res) if t == own]


def _by_class(ctx: StageContext, run: Callable[[str], pd.DataFrame]) -> pd.DataFrame:
    """``run(cls)`` for every class, checkpointed class by class, concatenated in class order.

    Design k of class c is streamed from ``SeedSequence(seed, spawn_key=(c, k))``, so one class at a
    time (the checkpoint unit) equals the same class of a full run.
    """
    frames = []
    for ci, cls in enumerate(config.CLASSES):
        name = f"class{ci}"
        if ctx.ckpt.load_table(name) is None:
            ctx.ckpt.save_table(name, run(cls))
        frames.append(ctx.ckpt.require_table(name))
    return pd.concat(frames, ignore_index=True)


def _routings(ctx: StageContext) -> dict[str, Any]:
    cfg = ctx.cfg
    return {"routings": _by_class(ctx, lambda cls: montecarlo.draw_routings(
        n_per_class=cfg["n_per_class"], classes=(cls,), seed=cfg["seed"], workers=ctx.workers,
        progress=ctx.progress, null_test=cfg["null_test"], terminations=cfg["terminations"]))}


def _montecarlo(ctx: StageContext) -> dict[str, Any]:
    cfg = ctx.cfg
    model = {"grasp_model": GraspModel.of(cfg), **hand_geometry(cfg), "null_test": cfg["null_test"],
             "terminations": cfg["terminations"], "tension_sum_index": cfg["tension_sum_index"],
             "tension_sum_thumb": cfg["tension_sum_thumb"], "miv_floor_index": cfg["miv_floor_index"],
             "miv_floor_thumb": cfg["miv_floor_thumb"]}
    routings = ctx.upstream["routings"]["routings"]  # draw_routings' table, read back against its checksums
    return {"designs": _by_class(ctx, lambda cls: montecarlo.run_monte_carlo(
        n_per_class=cfg["n_per_class"], classes=(cls,), seed=cfg["seed"], workers=ctx.workers,
        progress=ctx.progress, routings=routings, routings_checked=True, **model))}


def _crossover(ctx: StageContext) -> dict[str, Any]:
    cfg = ctx.cfg
    designs = ctx.upstream["montecarlo"]["designs"]
    ti = crossover.top_structures(designs, "index", cfg["n_top"], unique=cfg["unique_structures"])
    tt = crossover.top_structures(designs, "thumb", cfg["n_top"], unique=cfg["unique_structures"])
    crossed = crossover.cross(ti, tt, partial(chains.crossover_evaluate, cfg), floors=config.floors_of(cfg))
    chosen = crossover.select(crossed, cfg["n_designs"], require_floors=cfg["require_floors"])
    return {"top_index": ti, "top_thumb": tt, "crossed": crossed, "selected": chosen}


def _optimise(ctx: StageContext, stage: str, field: str,
              hands_of: Callable[[dict[str, Any]], Sequence[Mapping[str, Any]]]) -> dict[str, Any]:
    """The greedy chains of ``field`` on the hands ``hands_of(upstream)`` (of every seed of a lockstep group)."""
    res = _lockstep_chains(ctx, chains.optimise_job, {"cfg": ctx.cfg, "field": field, "stage": stage},
                           lambda up: [{"design": h["design"], "hand": {k: h[k] for k in ("index", "thumb")}}
                                       for h in hands_of(up)], "hands", "hands", stage)
    frames = pd.concat([f for r in res for f in r["chains"]], ignore_index=True)
    out = []
    for h, r in zip(hands_of(ctx.upstream), res):
        out.append({"design": h["design"], "index": r["hand"]["index"], "thumb": r["hand"]["thumb"],
                    "start_gq": h["gq"], "gq": r["hand"]["gq"], "miv_index": r["hand"]["miv_index"],
                    "miv_thumb": r["hand"]["miv_thumb"]})
    return {"chains": frames, "designs": out}


def _step1(ctx: StageContext) -> dict[str, Any]:
    return _optimise(ctx, "step1", "centres",
                     lambda up: chains.hand_from_selected(up["crossover"]["selected"], ctx.cfg))


def _step2(ctx: StageContext) -> dict[str, Any]:
    return _optimise(ctx, "step2", "tensions", lambda up: up["step1"]["designs"])


def _convergence_runs(cfg: Mapping[str, Any], up: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The convergence chains of one study: step 1 from the centre and random starts, step 2 with seeds."""
    d = cfg["convergence_design"]
    # step 1: the crossover design as selected (both fingers centred, equal tensions)
    start_hand = chains.hand_from_selected(up["crossover"]["selected"], cfg)[d]
    # step 2: the same design after step 1 (optimised centres, equal tensions)
    s1 = up["step1"]["designs"][d]
    runs = [{"hand": {"index": start_hand["index"], "thumb": start_hand["thumb"]}, "field": "centres", "run": n}
            for n in range(cfg["n_random_starts"] + 1)]
    return runs + [{"hand": {"index": s1["index"], "thumb": s1["thumb"]}, "field": "tensions", "run": n}
                   for n in range(cfg["n_tension_seeds"])]


def _convergence(ctx: StageContext) -> dict[str, Any]:
    cfg = ctx.cfg
    res = _lockstep_chains(ctx, chains.convergence_job, {"cfg": cfg}, partial(_convergence_runs, cfg), "runs",
                           "chains", "convergence")
    c1 = pd.concat([r["chain"] for r in res if r["field"] == "centres"], ignore_index=True)
    c2 = pd.concat([r["chain"] for r in res if r["field"] == "tensions"], ignore_index=True)
    stats = statistics.convergence_stats(c1, c2, gain_iteration=cfg["gain_iteration"])
    stats["design"] = cfg["convergence_design"]
    return {"step1_chains": c1, "step2_chains": c2, "stats": stats}


def _human(ctx: StageContext) -> dict[str, Any]:
    """The human hand's numbers and their spread over the published cadaveric SDs."""
    cfg = ctx.cfg
    grasp = GraspModel.of(cfg)
    rec = human.human_hand_numbers(grasp)
    rec["index_volume"] = float(human.index_forceset().volume)
    rec["thumb_volume"] = float(human.thumb_forceset().volume)
    frames = []
    for k, kind in enumerate(("specimen", "mean")):
        d = assumptions.sd_study(cfg["human_sd_draws"], np.random.SeedSequence(cfg["human_sd_seed"], spawn_key=(k,)),
                                 kind=kind, grasp_model=grasp)
        d.insert(0, "kind", kind)
        frames.append(d)
        q = d["grasp_quality_N"].to_numpy(float)
        ok = q > 0
        rec[f"sd_{kind}"] = {"n_draws": int(len(q)), "degenerate_fraction": float(1 - ok.mean()) if len(q) else None,
                             "gq": statistics.interval(q), "gq_nondegenerate": statistics.interval(q[ok]),
                             "index_miv": statistics.interval(d["index_miv"]),
                             "thumb_miv": statistics.interval(d["thumb_miv"])}
    return {"human": rec, "draws": pd.concat(frames, ignore_index=True)}


def _bands(ctx: StageContext) -> dict[str, Any]:
    """The study's numbers with the other root seeds ``seed + 1 .. seed + band_seeds - 1``."""
    seeds = [ctx.cfg["seed"] + k for k in range(1, ctx.cfg["band_seeds"])]
    if not seeds:
        return {"bands": {"seeds": []}}
    if ctx.run_seeds is None:
        raise RuntimeError("the bands stage needs the runner's run_seeds")
    return {"bands": {"seeds": ctx.run_seeds(seeds)}}


def _summary(ctx: StageContext) -> dict[str, Any]:
    return summary.build(ctx.upstream, ctx.cfg)


def _diagnostics(ctx: StageContext) -> dict[str, Any]:
    """Step 2 under the microscope: acceptance, floor-only rejections, longer chains, JMD's smaller steps."""
    cfg = ctx.cfg
    hands = list(ctx.upstream["step1"]["designs"])
    main = ctx.upstream["step2"]["chains"]
    variants = {"long": {**cfg, "n_iter_tensions": cfg["diagnostic_iterations"]},
                "small_steps": {**cfg, "sigma_tensions": cfg["diagnostic_sigma_tensions"]}}
    # both variants' chains in the same lockstep groups (each chain with its own length and width)
    members = [{"design": h["design"], "hand": {k: h[k] for k in ("index", "thumb")}, "cfg": vcfg,
                "prefix": f"{name}_"} for name, vcfg in variants.items() for h in hands]
    jobs = [{"cfg": cfg, "hands": g, "field": "tensions", "stage": "diagnostics", "stream": "step2",
             "stage_dir": str(ctx.ckpt.stage_dir), "key": ctx.ckpt.key} for g in chains.lockstep_groups(members)]
    res = [m for r in map_ordered(chains.optimise_job, jobs, workers=ctx.workers, progress=ctx.progress,
                                  desc="diagnostics", scheduler=ctx.scheduler) for m in r["hands"]]
    frames = []
    for member, r in zip(members, res):
        for f in r["chains"]:
            frames.append(f.assign(variant=member["prefix"].rstrip("_")))
    table = pd.concat(frames, ignore_index=True)
    floors, gain = config.floors_of(cfg), cfg["min_relative_gain"]
    last = cfg["finger_order"].split(",")[-1]

    def finals(df: pd.DataFrame) -> dict[int, float]:
        # the hand's GQ after its last finger's chain
        g = df[df["finger"] == last].sort_values("iteration")
        return {int(d): float(x["gq"].iloc[-1]) for d, x in g.groupby("design")}

    variant = {name: table[table["variant"] == name] for name in variants}
    ends = {"paper": finals(main), **{name: finals(v) for name, v in variant.items()}}
    per = [{"design": d, "gq_start": float(h["gq"]), **{f"gq_{name}": ends[name][d] for name in ends}}
           for d, h in ((int(h["design"]), h) for h in hands)]
    out = {"step2": {"paper": statistics.step_statistics(main, floors=floors, min_gain=gain),
                     **{name: statistics.step_statistics(v, floors=floors, min_gain=gain)
                        for name, v in variant.items()}},
           "designs": per,
           "gq": {name: statistics.interval([r[f"gq_{name}"] for r in per], 1.0) for name in ends},
           "iterations": {"paper": cfg["n_iter_tensions"], "long": cfg["diagnostic_iterations"],
                          "small_steps": cfg["n_iter_tensions"]},
           "sigma_tensions": {"paper": cfg["sigma_tensions"], "long": cfg["sigma_tensions"],
                              "small_steps": cfg["diagnostic_sigma_tensions"]}}
    return {"diagnostics": out, "chains": table}


#: Stage name -> its function.
RUNNERS: dict[str, Callable[[StageContext], dict[str, Any]]] = {
    "routings": _routings, "montecarlo": _montecarlo, "crossover": _crossover, "step1": _step1, "step2": _step2,
    "convergence": _convergence, "human": _human, "bands": _bands, "summary": _summary,
    "diagnostics": _diagnostics,
}
#: The stages a seed of the band runs (its own study up to the summary, without bands or diagnostics).
SEED_STAGES = ("routings", "montecarlo", "crossover", "step1", "step2", "convergence", "human", "summary")
#: The chain stages, which the band's seeds run as lockstep groups (:class:`Lockstep`).
LOCKSTEP_STAGES = ("step1", "step2", "convergence")
