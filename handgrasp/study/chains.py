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
from collections.abc import Callable, Mapping
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import cache, config, robot, structure
from ..errors import HandgraspError
from ..mcmc import Chain, Evaluation, centre_sigma, propose_centres, propose_tensions, run_chain, tension_sigma
from ..quality import grasp_quality
from .schema import FINGER_CODE, STREAMS

__all__ = ["grasp", "floors", "postures", "finger_design", "finger_record", "equal_design", "hand_from_selected",
           "crossover_evaluate", "optimise_job", "convergence_job"]


grasp = config.grasp_of
floors = config.floors_of
postures = config.postures_of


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
    q, mi, mt = robot.hand_quality(index, thumb, **postures(cfg), **grasp(cfg))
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


def _objective(hand: dict, finger: str, field: str, cfg: Mapping[str, Any]) -> Callable[[np.ndarray], Evaluation]:
    """GQ of ``hand`` with ``finger``'s ``field`` ("centres" or "tensions") set to the chain state.

    The other finger does not move during the chain: its force set is built once, so the grasp
    quality reuses its per-finger work (the same bits as :func:`handgrasp.robot.hand_quality`).
    """
    post, settings = postures(cfg), grasp(cfg)
    contact = {k: post[k] for k in config.CONTACT_KEYS}
    other = "thumb" if finger == "index" else "index"
    other_fs = robot.finger_forceset(finger_design(hand, other), posture=post[f"{other}_posture"], **contact)
    moving = finger_design(hand, finger)

    def objective(x):
        fs = robot.finger_forceset(moving.replace(**{field: x}), posture=post[f"{finger}_posture"], **contact)
        fi, ft = (fs, other_fs) if finger == "index" else (other_fs, fs)
        q = grasp_quality(fi, ft, **settings)
        return Evaluation(float(q.value), float(fi.miv), float(ft.miv))

    return objective


def _proposal(field: str, hand: dict, finger: str, cfg: Mapping[str, Any]):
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


def _checkpointed_chain(ckpt: cache.Checkpoints, name: str, x0, objective, propose, n_iter, rng, floors_,
                        every: int, min_gain: float) -> Chain:
    """Run (or resume, or reload) one chain; the finished chain is saved atomically as ``name``."""
    done = ckpt.load(name)
    if done is None:
        partial_state = ckpt.load(name + ".partial")
        chain = run_chain(x0, objective, propose, n_iter, rng, floors=floors_, resume=partial_state,
                          checkpoint=lambda s: ckpt.save(name + ".partial", s), checkpoint_every=every,
                          min_gain=min_gain)
        ckpt.save(name, _chain_to_json(chain))
        ckpt.discard(name + ".partial")
        done = ckpt.require(name)
    # always continue from the JSON round trip, so fresh and resumed runs take the same path
    return _chain_from_json(done)


def optimise_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """Optimise one hand design, finger after finger (step 1: centres; step 2: tensions)."""
    cfg, hand, field = job["cfg"], json.loads(json.dumps(job["hand"])), job["field"]
    ckpt = cache.Checkpoints(Path(job["stage_dir"]), job["key"])
    n_iter = cfg["n_iter_centres"] if field == "centres" else cfg["n_iter_tensions"]
    frames = []
    prefix = job.get("prefix", "")
    for finger in cfg["finger_order"].split(","):
        # the stream is the stage's own, or (diagnostics) the one of the chains being extended or varied
        rng = _rng(cfg["seed"], STREAMS[job.get("stream", job["stage"])], job["design"], FINGER_CODE[finger])
        x0 = np.asarray(hand[finger][field], float)
        chain = _checkpointed_chain(ckpt, f"{prefix}design{job['design']:03d}_{finger}", x0,
                                    _objective(hand, finger, field, cfg), _proposal(field, hand, finger, cfg),
                                    n_iter, rng, floors(cfg), cfg["checkpoint_every"], cfg["min_relative_gain"])
        hand[finger][field] = [float(v) for v in chain.final_state]
        frames.append(chain.to_frame(design=job["design"], finger=finger))
        hand["gq"], hand["miv_index"], hand["miv_thumb"] = chain.final
    return {"design": job["design"], "hand": hand, "chains": frames}


def convergence_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """One convergence chain of the index finger (step 1 from a start, or step 2 with a seed)."""
    cfg, hand, field = job["cfg"], json.loads(json.dumps(job["hand"])), job["field"]
    ckpt = cache.Checkpoints(Path(job["stage_dir"]), job["key"])
    objective = _objective(hand, "index", field, cfg)
    n = job["run"]
    if field == "centres":
        n_iter = cfg["n_iter_centres"]
        if n == 0:  # the centre start
            x0 = np.zeros(len(hand["index"]["centres"]))
        else:  # uniform in the hypercube, redrawn while an MIV floor fails (IJRR §3.2)
            srng = _rng(cfg["seed"], STREAMS["convergence_starts"], n)
            for _ in range(cfg["max_redraws"]):
                x0 = srng.uniform(-1.0, 1.0, size=len(hand["index"]["centres"]))
                ev = objective(x0)
                if ev.miv_index >= cfg["miv_floor_index"] and ev.miv_thumb >= cfg["miv_floor_thumb"]:
                    break
            else:
                raise HandgraspError(f"convergence start {n}: no start meeting the MIV floors in "
                                     f"{cfg['max_redraws']} draws (raise max_redraws)")
        stream = STREAMS["convergence_step1"]
    else:
        n_iter = cfg["n_iter_tensions"]
        x0 = np.asarray(hand["index"]["tensions"], float)
        stream = STREAMS["convergence_step2"]
    rng = _rng(cfg["seed"], stream, n)
    chain = _checkpointed_chain(ckpt, f"{field}_run{n:03d}", x0, objective, _proposal(field, hand, "index", cfg),
                                n_iter, rng, floors(cfg), cfg["checkpoint_every"], cfg["min_relative_gain"])
    return {"field": field, "run": n, "chain": chain.to_frame(step=1 if field == "centres" else 2, run=n,
                                                              start="centre" if (field == "centres" and n == 0)
                                                              else ("random" if field == "centres" else "seed"))}
