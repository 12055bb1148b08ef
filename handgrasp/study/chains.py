"""The greedy chains of the study as checkpointed jobs (each runs in a worker process).

A *hand record* is the JSON form of one design: ``{"index": {"signs", "centres", "tensions"},
"thumb": {...}}`` (plus its grasp quality and MIVs). A job optimises one record, finger after
finger, or runs one convergence chain; it resumes from the checkpoints of an interrupted run with
the generator's saved state, so the finished chain is bit-identical to an uninterrupted one
({ref}`methods-mcmc` of the book).

Randomness: the chain of design ``d``, finger ``f`` in stage ``s`` draws from
``SeedSequence(seed, spawn_key=(STREAMS[s], d, f))``, so results do not depend on the number of
worker processes or the order in which jobs finish.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from .. import cache, config, robot, structure
from ..batch import grasp_quality_batch
from ..errors import HandgraspError
from ..forceset import ForceSet
from ..mcmc import (
    Chain,
    ChainSpec,
    Evaluation,
    centre_sigma,
    propose_centres,
    propose_tensions,
    run_chains,
    tension_sigma,
)
from ..settings import GraspModel, hand_geometry
from .schema import FINGER_CODE, STREAMS

__all__ = ["grasp", "floors", "geometry", "finger_design", "finger_record", "equal_design", "hand_from_selected",
           "crossover_evaluate", "optimise_job", "convergence_job", "lockstep_groups", "LOCKSTEP"]


grasp = GraspModel.of
floors = config.floors_of
geometry = hand_geometry

#: Chains advanced together in one lockstep group: each iteration's proposals of a group are scored
#: in one batch call. Fixed, never derived from the number of workers: which chains share a batch
#: must not depend on how many processes run the groups, so that no bit of a result does.
LOCKSTEP = 16


def finger_design(rec: Mapping[str, Any], finger: str) -> robot.FingerDesign:
    """The :class:`handgrasp.robot.FingerDesign` of one finger of a hand record."""
    r = rec[finger]
    return robot.FingerDesign(finger, structure.signs_from_string(r["signs"]), np.asarray(r["centres"], float),
                              np.asarray(r["tensions"], float))


def finger_record(design: robot.FingerDesign) -> dict[str, Any]:
    """The JSON record of one finger design."""
    return {"signs": structure.signs_to_string(design.signs), "centres": [float(x) for x in design.centres],
            "tensions": [float(x) for x in design.tensions]}


def equal_design(finger: str, signs: str, total: float) -> robot.FingerDesign:
    """A finger with centred joints and equal maximal tensions ``total / m``."""
    return robot.FingerDesign.equal_tensions(finger, structure.signs_from_string(signs), total=total)


def _evaluate(cfg: Mapping[str, Any], index: robot.FingerDesign, thumb: robot.FingerDesign) -> Evaluation:
    q, mi, mt = robot.hand_quality(index, thumb, **geometry(cfg), grasp_model=grasp(cfg))
    return Evaluation(float(q.value), float(mi), float(mt))


def crossover_evaluate(cfg: Mapping[str, Any], index_signs: str, thumb_signs: str) -> Evaluation:
    """GQ and MIVs of the crossed hand (centred joints, equal tensions)."""
    return _evaluate(cfg, equal_design("index", index_signs, cfg["tension_sum_index"]),
                     equal_design("thumb", thumb_signs, cfg["tension_sum_thumb"]))


def hand_from_selected(selected: pd.DataFrame, cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The hand records of the crossover's selected designs (centred joints, equal tensions)."""
    hands = []
    for _, r in selected.iterrows():
        i = equal_design("index", r["index_signs"], cfg["tension_sum_index"])
        t = equal_design("thumb", r["thumb_signs"], cfg["tension_sum_thumb"])
        hands.append({"design": int(r["design"]), "index": finger_record(i), "thumb": finger_record(t),
                      "gq": float(r["gq"]), "miv_index": float(r["miv_index"]), "miv_thumb": float(r["miv_thumb"])})
    return hands


class _Objective:
    """GQ of several chains' hands, each with its moving finger's ``field`` set to the chain state.

    Member ``c`` is ``(hand, finger, field)``: the other finger of ``hand`` does not move during the
    chain, so its force set is built once; the proposals of one call are scored by one call of
    :func:`handgrasp.batch.grasp_quality_batch`.
    """

    def __init__(self, members: Sequence[tuple[Mapping[str, Any], str, str]], cfg: Mapping[str, Any]):
        post = geometry(cfg)
        self._settings = grasp(cfg)
        self._contact = {f: post[f"{f}_contact"] for f in ("index", "thumb")}
        self._posture = {f: post[f"{f}_posture"] for f in ("index", "thumb")}
        self._members = []
        for hand, finger, field in members:
            other = "thumb" if finger == "index" else "index"
            other_fs = robot.finger_forceset(finger_design(hand, other), posture=self._posture[other],
                                              contact=self._contact[other])
            self._members.append((finger, field, finger_design(hand, finger), other_fs))

    def __call__(self, states: Sequence[tuple[int, np.ndarray]]) -> list[Evaluation]:
        moved: dict[str, list[tuple[int, robot.FingerDesign]]] = {"index": [], "thumb": []}
        for k, (c, x) in enumerate(states):
            finger, field, moving, _ = self._members[c]
            moved[finger].append((k, moving.replace(**{field: x})))
        built: dict[int, ForceSet] = {}
        for finger, items in moved.items():
            sets = robot.finger_forcesets([d for _, d in items], posture=self._posture[finger],
                                          contact=self._contact[finger])
            built.update((k, fs) for (k, _), fs in zip(items, sets))
        pairs = []
        for k, (c, _) in enumerate(states):
            finger, _, _, other_fs = self._members[c]
            pairs.append((built[k], other_fs) if finger == "index" else (other_fs, built[k]))
        qs = grasp_quality_batch(pairs, self._settings)
        return [Evaluation(float(q.value), float(fi.miv), float(ft.miv)) for q, (fi, ft) in zip(qs, pairs)]


def _proposal(field: str, hand: dict, finger: str, cfg: Mapping[str, Any]) -> Callable[..., Any]:
    if field == "centres":
        return partial(propose_centres, sigma=centre_sigma(cfg["sigma_centres"]))
    total = float(np.sum(hand[finger]["tensions"]))
    return partial(propose_tensions, total=total, sigma=tension_sigma(total, cfg["sigma_tensions"]),
                   nonnegativity=cfg["nonnegativity"], max_rounds=cfg["max_rounds"])


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(int(k) for k in key)))


def _chain_to_json(chain: Chain) -> dict[str, list]:
    df = chain.to_frame()
    return {c: [None if (isinstance(v, float) and v != v) else v for v in df[c].tolist()] for c in df.columns}


def _chain_from_json(obj: Mapping[str, list]) -> Chain:
    return Chain.from_frame(pd.DataFrame({k: pd.array(v, dtype=object) for k, v in obj.items()}))


def _checkpointed_chains(ckpt: cache.Checkpoints, names: Sequence[str], x0s: Callable[[], Sequence[Any]],
                         objective: Callable[[], _Objective], proposes: Sequence[Callable], n_iters: Sequence[int],
                         rngs: Sequence[np.random.Generator], floors_: tuple[float, float], every: int,
                         min_gain: float, bar: str | None = None) -> list[Chain]:
    """Run (or resume, or reload) one lockstep group of chains; member ``i`` of ``objective()`` is ``names[i]``.

    The group is checkpointed and saved as one unit (``<first name>+<size>``, atomically), so an
    interrupted group resumes with every chain at the same iteration and scores the same batches as
    an uninterrupted run: the same bits. ``x0s()`` (the starts) and ``objective()`` are only called
    when the group is not saved yet: a band seed reading back its lockstep group's chains builds
    neither. ``bar``: the label of a progress bar on stderr (None: none).
    """
    group = f"{names[0]}+{len(names)}"
    if ckpt.load(group) is None:
        starts, score = x0s(), objective()
        saved = ckpt.load(group + ".partial")
        specs = [ChainSpec(starts[i], proposes[i], n_iters[i], rngs[i], None if saved is None else saved[names[i]])
                 for i in range(len(names))]
        total = max(int(n) for n in n_iters)
        with tqdm(total=total, desc=bar, unit="it", leave=False, disable=bar is None, file=sys.stderr) as pbar:
            done = run_chains(specs, score, floors=floors_, checkpoint_every=every, min_gain=min_gain,
                              checkpoint=lambda states: ckpt.save(group + ".partial", dict(zip(names, states))),
                              progress=lambda it: pbar.update(it - pbar.n))
        ckpt.save(group, {n: _chain_to_json(chain) for n, chain in zip(names, done)})
        ckpt.discard(group + ".partial")
    # always continue from the JSON round trip, so fresh and resumed runs take the same path
    finished = ckpt.require(group)
    return [_chain_from_json(finished[n]) for n in names]


def lockstep_groups(items: Sequence[Any], size: int | None = None) -> list[list[Any]]:
    """``items`` cut into the fewest consecutive groups of at most ``size`` (:data:`LOCKSTEP`), as equal as can be.

    A function of ``len(items)`` alone: e.g. 10 chains are one group, 20 are two of 10, 21 are 11 and 10.
    """
    size = LOCKSTEP if size is None else int(size)
    n = len(items)
    k = -(-n // size) if n else 0
    bounds = [round(i * n / k) for i in range(k + 1)] if k else [0]
    return [list(items[a:b]) for a, b in zip(bounds[:-1], bounds[1:])]


def optimise_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """Optimise a group of hand designs in lockstep, finger after finger (step 1: centres; step 2: tensions).

    ``job["hands"]`` is a list of ``{"design": d, "hand": record}``, each optionally with its own
    ``"cfg"`` (chain length and proposal width; the grasp model is the job's), ``"prefix"`` of its
    checkpoint names (the diagnostics' variants share one group) and root ``"seed"`` of its random
    streams (the band's seeds share one group; default the job's); the result's ``"hands"`` lists, in
    the same order, ``{"design", "hand", "chains"}`` with the optimised record and its chains.
    """
    cfg, field = job["cfg"], job["field"]
    members = [{"design": int(m["design"]), "hand": json.loads(json.dumps(m["hand"])), "cfg": m.get("cfg", cfg),
                "prefix": m.get("prefix", job.get("prefix", "")), "seed": int(m.get("seed", cfg["seed"]))}
               for m in job["hands"]]
    ckpt = cache.Checkpoints(Path(job["stage_dir"]), job["key"])
    length = "n_iter_centres" if field == "centres" else "n_iter_tensions"
    # the stream is the stage's own, or (diagnostics) the one of the chains being extended or varied
    stream = STREAMS[job.get("stream", job["stage"])]
    frames: list[list[pd.DataFrame]] = [[] for _ in members]
    for finger in cfg["finger_order"].split(","):
        chains_ = _checkpointed_chains(
            ckpt, [f"{m['prefix']}design{m['design']:03d}_{finger}" for m in members],
            partial(lambda f: [np.asarray(m["hand"][f][field], float) for m in members], finger),
            partial(lambda f: _Objective([(m["hand"], f, field) for m in members], cfg), finger),
            [_proposal(field, m["hand"], finger, m["cfg"]) for m in members], [m["cfg"][length] for m in members],
            [_rng(m["seed"], stream, m["design"], FINGER_CODE[finger]) for m in members],
            floors(cfg), cfg["checkpoint_every"], cfg["min_relative_gain"],
            bar=f"{job['stage']} {finger} ({len(members)} chains)" if job.get("progress") else None)
        for m, fr, chain in zip(members, frames, chains_):
            m["hand"][finger][field] = [float(v) for v in chain.final_state]
            fr.append(chain.to_frame(design=m["design"], finger=finger))
            m["hand"]["gq"], m["hand"]["miv_index"], m["hand"]["miv_thumb"] = chain.final
    return {"hands": [{"design": m["design"], "hand": m["hand"], "chains": fr} for m, fr in zip(members, frames)]}


def _convergence_start(cfg: Mapping[str, Any], hand: Mapping[str, Any], n: int, seed: int) -> np.ndarray:
    """Start ``n`` of the step-1 convergence runs of root seed ``seed`` (0: the centre; else uniform in the hypercube).

    A uniform start is redrawn while an MIV floor fails (IJRR §3.2).
    """
    size = len(hand["index"]["centres"])
    if n == 0:
        return np.zeros(size)
    objective = _Objective([(hand, "index", "centres")], cfg)
    srng = _rng(seed, STREAMS["convergence_starts"], n)
    for _ in range(cfg["max_redraws"]):
        x0 = srng.uniform(-1.0, 1.0, size=size)
        ev = objective([(0, x0)])[0]
        if ev.miv_index >= cfg["miv_floor_index"] and ev.miv_thumb >= cfg["miv_floor_thumb"]:
            return x0
    raise HandgraspError(f"convergence start {n}: no start meeting the MIV floors in "
                         f"{cfg['max_redraws']} draws (raise max_redraws)")


def convergence_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """A group of convergence chains of the index finger in lockstep (step 1 from a start, step 2 with a seed).

    ``job["runs"]`` is a list of ``{"hand", "field", "run"}``, each optionally with the root ``"seed"``
    of its random streams and ``"prefix"`` of its checkpoint name (the band's seeds share one group);
    the result's ``"chains"`` lists one ``{"field", "run", "chain"}`` per run, in the same order.
    """
    cfg = job["cfg"]
    ckpt = cache.Checkpoints(Path(job["stage_dir"]), job["key"])
    runs = [{**r, "hand": json.loads(json.dumps(r["hand"]))} for r in job["runs"]]
    names, proposes, n_iters, rngs = [], [], [], []
    for r in runs:
        field, n, hand, seed = r["field"], r["run"], r["hand"], int(r.get("seed", cfg["seed"]))
        names.append(f"{r.get('prefix', '')}{field}_run{n:03d}")
        proposes.append(_proposal(field, hand, "index", cfg))
        n_iters.append(cfg["n_iter_centres"] if field == "centres" else cfg["n_iter_tensions"])
        rngs.append(_rng(seed, STREAMS["convergence_step1" if field == "centres" else "convergence_step2"], n))

    def x0s() -> list[np.ndarray]:
        # the random starts are drawn (and checked against the MIV floors) only for chains still to run
        return [_convergence_start(cfg, r["hand"], r["run"], int(r.get("seed", cfg["seed"])))
                if r["field"] == "centres" else np.asarray(r["hand"]["index"]["tensions"], float) for r in runs]

    done = _checkpointed_chains(ckpt, names, x0s,
                                lambda: _Objective([(r["hand"], "index", r["field"]) for r in runs], cfg),
                                proposes, n_iters, rngs, floors(cfg),
                                cfg["checkpoint_every"], cfg["min_relative_gain"],
                                bar=f"convergence ({len(names)} chains)" if job.get("progress") else None)
    out = []
    for r, chain in zip(runs, done):
        field, n = r["field"], r["run"]
        start = "centre" if (field == "centres" and n == 0) else ("random" if field == "centres" else "seed")
        out.append({"field": field, "run": n,
                    "chain": chain.to_frame(step=1 if field == "centres" else 2, run=n, start=start)})
    return {"chains": out}
