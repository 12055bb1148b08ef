"""The design study of IJRR §2.3 as staged, cached, resumable computation.

Stages, in order (each reads only its upstream stages' results files):

``montecarlo``
    1000 random admissible (index, thumb) designs per tendon class, centred joints, equal
    tensions (:func:`handgrasp.montecarlo.run_monte_carlo`); checkpointed per class.
``crossover``
    The 10 index and 10 thumb structure matrices of highest MIV (all classes pooled) crossed
    into 100 hands; the 10 of highest grasp quality go on (:mod:`handgrasp.crossover`).
``step1``
    Greedy MCMC of the joint centres, 150 iterations per finger, index first then thumb with
    the optimised index (:mod:`handgrasp.mcmc`); checkpointed per chain (and mid-chain, with
    the generator's ``bit_generator.state``).
``step2``
    Greedy MCMC of the maximal-tension distribution from equal tensions, same scheme.
``convergence``
    Figure 8: one index finger from the centre and 10 random starts (step 1), and the step-2
    tension chain of the same finger with 10 seeds.
``summary``
    Every headline number of the reproduction table (:mod:`handgrasp.summary`).

Results live in ``results/<config>/<stage>/`` (``HANDGRASP_RESULTS`` or ``out=`` override the
root) as checksummed CSV/JSON files with provenance sidecars, plus a ``manifest.json`` per stage
holding its cache key (:mod:`handgrasp.cache`). Wall times go to ``timings.json`` (outside the
data files, so reruns are byte-identical).

Randomness: the chain of design ``d``, finger ``f`` in stage ``s`` draws from
``SeedSequence(seed, spawn_key=(STREAMS[s], d, f))``, so results do not depend on the number of
worker processes or the order in which jobs finish.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from functools import partial
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from . import cache, faults
from .errors import HandgraspError, ParameterError
from .executor import map_ordered
from .mcmc import Chain, Evaluation, centre_sigma, propose_centres, propose_tensions, run_chain, tension_sigma
from .params import Bool, Choice, Int, Real, Str, validate
from .paths import RESULTS_DIR
from .provenance import record
from .storage import atomic_write_bytes, read_json, read_table, write_json, write_table

__all__ = [
    "STAGES",
    "UPSTREAM",
    "CONFIGS",
    "CONFIG_SPEC",
    "STAGE_PARAMS",
    "get_config",
    "run_study",
    "load_stage",
    "stage_dir",
    "stage_provenance",
    "finger_design",
    "timings",
    "convergence_stats",
    "cli",
]

STAGES = ("montecarlo", "crossover", "step1", "step2", "convergence", "summary")
UPSTREAM = {
    "montecarlo": (),
    "crossover": ("montecarlo",),
    "step1": ("crossover",),
    "step2": ("step1",),
    "convergence": ("crossover", "step1"),
    "summary": ("montecarlo", "crossover", "step1", "step2", "convergence"),
}
#: First element of each random stream's spawn key.
STREAMS = {"montecarlo": 1, "step1": 2, "step2": 3, "convergence_step1": 4, "convergence_step2": 5,
           "convergence_starts": 6}
FINGER_CODE = {"index": 0, "thumb": 1}

#: Package files a stage does not depend on: editing them does not rerun it (the rest of the
#: package, minus :data:`handgrasp.cache.SOURCE_EXCLUDE`, is part of every stage's key).
STAGE_SOURCE_EXCLUDE = {
    "montecarlo": ("crossover.py", "mcmc.py", "summary.py"),
    "crossover": ("mcmc.py", "summary.py"),
    "step1": ("summary.py",),
    "step2": ("summary.py",),
    "convergence": ("summary.py",),
    "summary": (),
}

#: Files of each stage: name → file.
OUTPUTS = {
    "montecarlo": {"designs": "designs.csv"},
    "crossover": {"top_index": "top_index.csv", "top_thumb": "top_thumb.csv", "crossed": "crossed.csv",
                  "selected": "selected.csv"},
    "step1": {"chains": "chains.csv", "designs": "designs.json"},
    "step2": {"chains": "chains.csv", "designs": "designs.json"},
    "convergence": {"step1_chains": "step1_chains.csv", "step2_chains": "step2_chains.csv", "stats": "stats.json"},
    "summary": {"summary": "summary.json", "table": "reproduction_table.csv"},
}

_COMMON = {
    "seed": 20130923,
    # positive-null admissibility test of the random structure matrices (method.md G4)
    "null_test": "lp",
    # grasp model (IJRR §2.1; method.md §2): the engine's defaults
    "mu": 0.5, "torsion_ratio": 7.0, "cone_sides": 8, "cone": "inscribed", "ball_radius": 0.03,
    # MIV floors (N): the human index and thumb MIVs, IJRR §2.2
    "miv_floor_index": 2.89, "miv_floor_thumb": 5.37,
    # crossover
    "unique_structures": True, "require_floors": True,
    # MCMC (IJRR §2.3.2–2.3.3): σ = 2 % of the joint diameter / tension sum
    "sigma_centres": 0.02, "sigma_tensions": 0.02, "nonnegativity": "iterate", "max_rounds": 50,
    # greedy acceptance needs a GQ rise above this relative threshold, so exact plateaus of the
    # GQ landscape are not crossed by round-off (mcmc.accepts)
    "min_relative_gain": 1e-9,
    "finger_order": "index,thumb",
    # convergence study (IJRR §3.2, Fig. 8): design 0 = the best crossover design
    "convergence_design": 0, "gain_iteration": 50, "max_redraws": 10000,
    # resumability only (not part of any cache key)
    "checkpoint_every": 25,
}

#: The named study configurations. "paper" is the paper's scale; "quick" a few-minute smoke
#: run; "test" the tiny run of the test suite.
CONFIGS: dict[str, dict[str, Any]] = {
    "paper": {**_COMMON, "n_per_class": 1000, "n_top": 10, "n_designs": 10, "n_iter_centres": 150,
              "n_iter_tensions": 150, "n_random_starts": 10, "n_tension_seeds": 10},
    "quick": {**_COMMON, "n_per_class": 40, "n_top": 4, "n_designs": 3, "n_iter_centres": 20,
              "n_iter_tensions": 20, "n_random_starts": 3, "n_tension_seeds": 3, "gain_iteration": 7},
    "test": {**_COMMON, "n_per_class": 6, "n_top": 3, "n_designs": 2, "n_iter_centres": 6,
             "n_iter_tensions": 6, "n_random_starts": 2, "n_tension_seeds": 2, "gain_iteration": 2,
             "checkpoint_every": 2},
}

CONFIG_SPEC = {
    "seed": Int(0, 2**63 - 1),
    "null_test": Choice("lp", "linprog", "svd"),
    "mu": Real(0.0, None, open_low=True), "torsion_ratio": Real(0.0, None, open_low=True),
    "cone_sides": Int(3, 512), "cone": Choice("inscribed", "circumscribed"),
    "ball_radius": Real(0.0, None, open_low=True),
    "miv_floor_index": Real(0.0, None), "miv_floor_thumb": Real(0.0, None),
    "unique_structures": Bool(), "require_floors": Bool(),
    "sigma_centres": Real(0.0, 0.5, open_low=True), "sigma_tensions": Real(0.0, 0.5, open_low=True),
    "nonnegativity": Choice("iterate", "reject"), "max_rounds": Int(1, 10000),
    "min_relative_gain": Real(0.0, 1e-3),
    "finger_order": Choice("index,thumb", "thumb,index"),
    "convergence_design": Int(0, None), "gain_iteration": Int(0, None), "max_redraws": Int(1, 10**7),
    "checkpoint_every": Int(0, None),
    "n_per_class": Int(1, 100000), "n_top": Int(1, 1000), "n_designs": Int(1, 10**6),
    "n_iter_centres": Int(0, 100000), "n_iter_tensions": Int(0, 100000),
    "n_random_starts": Int(0, 1000), "n_tension_seeds": Int(1, 1000),
}

_GRASP = ("mu", "torsion_ratio", "cone_sides", "cone", "ball_radius")
_FLOORS = ("miv_floor_index", "miv_floor_thumb")
#: Parameters each stage's results depend on (its cache key uses only these).
STAGE_PARAMS = {
    "montecarlo": ("n_per_class", "null_test") + _GRASP,
    "crossover": ("n_top", "n_designs", "unique_structures", "require_floors") + _GRASP + _FLOORS,
    "step1": ("n_iter_centres", "sigma_centres", "finger_order", "min_relative_gain") + _GRASP + _FLOORS,
    "step2": ("n_iter_tensions", "sigma_tensions", "nonnegativity", "max_rounds", "finger_order",
              "min_relative_gain") + _GRASP + _FLOORS,
    "convergence": ("convergence_design", "n_random_starts", "n_tension_seeds", "n_iter_centres",
                    "n_iter_tensions", "sigma_centres", "sigma_tensions", "nonnegativity", "max_rounds",
                    "gain_iteration", "max_redraws", "min_relative_gain") + _GRASP + _FLOORS,
    "summary": ("gain_iteration",) + _GRASP,
}


def get_config(config: str | Mapping[str, Any] = "paper") -> dict[str, Any]:
    """The validated parameters of a named configuration (or of a full mapping, for experiments)."""
    if isinstance(config, str):
        if config not in CONFIGS:
            raise ParameterError(f"config={config!r} is not allowed: expected one of {', '.join(CONFIGS)}")
        cfg = dict(CONFIGS[config])
    else:
        cfg = dict(config)
    cfg = validate(cfg, CONFIG_SPEC)
    if cfg["n_designs"] > cfg["n_top"] ** 2:
        raise ParameterError(f"n_designs={cfg['n_designs']} exceeds the n_top² = {cfg['n_top'] ** 2} crossed designs")
    if cfg["convergence_design"] >= cfg["n_designs"]:
        raise ParameterError(f"convergence_design={cfg['convergence_design']} must be < n_designs={cfg['n_designs']}")
    return cfg


def _config_name(config) -> str:
    return config if isinstance(config, str) else str(dict(config).get("name", "custom"))


def stage_params(cfg: Mapping[str, Any], stage: str) -> dict[str, Any]:
    return {k: cfg[k] for k in STAGE_PARAMS[stage]}


def stage_dir(stage: str, config: str = "paper", out: Path | str | None = None) -> Path:
    root = Path(out) if out is not None else RESULTS_DIR / _config_name(config)
    return root / stage


# ------------------------------------------------------------------------------------------
# the hand model, as the chains and the crossover see it

def _grasp(cfg) -> dict[str, Any]:
    return {k: cfg[k] for k in _GRASP}


def _floors(cfg) -> tuple[float, float]:
    return (cfg["miv_floor_index"], cfg["miv_floor_thumb"])


def hand_evaluation(index_design, thumb_design, grasp: Mapping[str, Any]) -> Evaluation:
    """GQ and both MIVs (N) of a hand of two :class:`handgrasp.robot.FingerDesign`."""
    from .robot import hand_quality

    q, mi, mt = hand_quality(index_design, thumb_design, **grasp)
    return Evaluation(float(q.value), float(mi), float(mt))


def finger_design(rec: Mapping[str, Any], finger: str):
    """The :class:`handgrasp.robot.FingerDesign` of one finger of a stored hand design record."""
    return _finger_from_record(finger, rec[finger])


def _finger_from_record(finger: str, rec: Mapping[str, Any]):
    from .robot import FingerDesign
    from .structure import signs_from_string

    return FingerDesign(finger, signs_from_string(rec["signs"]), np.asarray(rec["centres"], float),
                        np.asarray(rec["tensions"], float))


def _finger_record(design) -> dict[str, Any]:
    from .structure import signs_to_string

    return {"signs": signs_to_string(design.signs), "centres": [float(x) for x in design.centres],
            "tensions": [float(x) for x in design.tensions]}


def _equal_design(finger: str, signs: str):
    from .robot import FingerDesign
    from .structure import signs_from_string

    return FingerDesign.equal_tensions(finger, signs_from_string(signs))


def _crossover_evaluate(grasp, index_signs, thumb_signs) -> Evaluation:
    return hand_evaluation(_equal_design("index", index_signs), _equal_design("thumb", thumb_signs), grasp)


def _objective(hand: dict, finger: str, field: str, grasp: Mapping[str, Any]) -> Callable[[np.ndarray], Evaluation]:
    """GQ of ``hand`` with ``finger``'s ``field`` ("centres" or "tensions") set to the chain state."""
    fixed = {f: _finger_from_record(f, hand[f]) for f in ("index", "thumb")}
    moving = fixed[finger]

    def objective(x):
        d = dict(fixed)
        d[finger] = moving.replace(**{field: x})
        return hand_evaluation(d["index"], d["thumb"], grasp)

    return objective


def _proposal(field: str, hand: dict, finger: str, cfg: Mapping[str, Any]):
    if field == "centres":
        return partial(propose_centres, sigma=centre_sigma(cfg["sigma_centres"]))
    total = float(np.sum(hand[finger]["tensions"]))
    return partial(propose_tensions, total=total, sigma=tension_sigma(total, cfg["sigma_tensions"]),
                   nonnegativity=cfg["nonnegativity"], max_rounds=cfg["max_rounds"])


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(int(k) for k in key)))


# ------------------------------------------------------------------------------------------
# one chain, checkpointed (runs in a worker process)

def _chain_to_json(chain: Chain) -> dict[str, list]:
    df = chain.to_frame()
    return {c: [None if (isinstance(v, float) and v != v) else v for v in df[c].tolist()] for c in df.columns}


def _chain_from_json(obj: Mapping[str, list]) -> Chain:
    return Chain.from_frame(pd.DataFrame({k: pd.array(v, dtype=object) for k, v in obj.items()}))


def _checkpointed_chain(ckpt: cache.Checkpoints, name: str, x0, objective, propose, n_iter, rng, floors,
                        every: int, min_gain: float) -> Chain:
    """Run (or resume, or reload) one chain; the finished chain is saved atomically as ``name``."""
    done = ckpt.load(name)
    if done is None:
        partial_state = ckpt.load(name + ".partial")
        chain = run_chain(x0, objective, propose, n_iter, rng, floors=floors, resume=partial_state,
                          checkpoint=lambda s: ckpt.save(name + ".partial", s), checkpoint_every=every,
                          min_gain=min_gain)
        ckpt.save(name, _chain_to_json(chain))
        ckpt.discard(name + ".partial")
        done = ckpt.load(name)
    # always continue from the JSON round trip, so fresh and resumed runs take the same path
    return _chain_from_json(done)


def _optimise_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """Optimise one hand design, finger after finger (step 1: centres; step 2: tensions)."""
    cfg, hand, field = job["cfg"], json.loads(json.dumps(job["hand"])), job["field"]
    ckpt = cache.Checkpoints(Path(job["stage_dir"]), job["key"])
    n_iter = cfg["n_iter_centres"] if field == "centres" else cfg["n_iter_tensions"]
    frames = []
    for finger in cfg["finger_order"].split(","):
        rng = _rng(cfg["seed"], STREAMS[job["stage"]], job["design"], FINGER_CODE[finger])
        x0 = np.asarray(hand[finger][field], float)
        chain = _checkpointed_chain(ckpt, f"design{job['design']:03d}_{finger}", x0,
                                    _objective(hand, finger, field, _grasp(cfg)), _proposal(field, hand, finger, cfg),
                                    n_iter, rng, _floors(cfg), cfg["checkpoint_every"], cfg["min_relative_gain"])
        hand[finger][field] = [float(v) for v in chain.final_state]
        frames.append(chain.to_frame(design=job["design"], finger=finger))
        hand["gq"], hand["miv_index"], hand["miv_thumb"] = chain.final
    return {"design": job["design"], "hand": hand, "chains": frames}


def _convergence_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """One convergence chain of the index finger (step 1 from a start, or step 2 with a seed)."""
    cfg, hand, field = job["cfg"], json.loads(json.dumps(job["hand"])), job["field"]
    ckpt = cache.Checkpoints(Path(job["stage_dir"]), job["key"])
    objective = _objective(hand, "index", field, _grasp(cfg))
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
                                n_iter, rng, _floors(cfg), cfg["checkpoint_every"], cfg["min_relative_gain"])
    return {"field": field, "run": n, "chain": chain.to_frame(step=1 if field == "centres" else 2, run=n,
                                                              start="centre" if (field == "centres" and n == 0)
                                                              else ("random" if field == "centres" else "seed"))}


def _map(fn, jobs: list, workers: int, progress: bool, desc: str) -> list:
    """Run ``fn`` over ``jobs`` (in worker processes if workers > 1); results in job order."""
    return map_ordered(fn, jobs, workers=workers, progress=progress, desc=desc)


# ------------------------------------------------------------------------------------------
# stages

def _stage_montecarlo(cfg, up, ckpt, workers, progress, log):
    from . import montecarlo
    from .structure import CLASSES

    frames = []
    for ci, cls in enumerate(CLASSES):
        name = f"class{ci}"
        if ckpt.load_table(name) is None:
            # run_monte_carlo streams design k of class c from SeedSequence(seed, spawn_key=(c, k)),
            # so one class at a time (the checkpoint unit) equals the same class of a full run
            df = montecarlo.run_monte_carlo(n_per_class=cfg["n_per_class"], classes=(cls,), seed=cfg["seed"],
                                            workers=workers, progress=progress, null_test=cfg["null_test"],
                                            **_grasp(cfg))
            ckpt.save_table(name, df)
        frames.append(ckpt.load_table(name))
    return {"designs": pd.concat(frames, ignore_index=True)}


def _stage_crossover(cfg, up, ckpt, workers, progress, log):
    from .crossover import cross, select, top_structures

    designs = up["montecarlo"]["designs"]
    ti = top_structures(designs, "index", cfg["n_top"], unique=cfg["unique_structures"],
                        signs_column=_mc_col(designs, "index", "signs"), miv_column=_mc_col(designs, "index", "miv"))
    tt = top_structures(designs, "thumb", cfg["n_top"], unique=cfg["unique_structures"],
                        signs_column=_mc_col(designs, "thumb", "signs"), miv_column=_mc_col(designs, "thumb", "miv"))
    crossed = cross(ti, tt, partial(_crossover_evaluate, _grasp(cfg)), floors=_floors(cfg))
    chosen = select(crossed, cfg["n_designs"], require_floors=cfg["require_floors"])
    return {"top_index": ti, "top_thumb": tt, "crossed": crossed, "selected": chosen}


def _mc_col(df: pd.DataFrame, finger: str, what: str) -> str:
    """Column of the Monte Carlo table holding a finger's sign string or MIV."""
    for c in (f"{finger}_{what}", f"{what}_{finger}"):
        if c in df.columns:
            return c
    raise ParameterError(f"Monte Carlo table has no {finger} {what} column; columns: {list(df.columns)}")


def _hands_from_selected(selected: pd.DataFrame) -> list[dict]:
    hands = []
    for _, r in selected.iterrows():
        i, t = _equal_design("index", r["index_signs"]), _equal_design("thumb", r["thumb_signs"])
        hands.append({"design": int(r["design"]), "index": _finger_record(i), "thumb": _finger_record(t),
                      "gq": float(r["gq"]), "miv_index": float(r["miv_index"]), "miv_thumb": float(r["miv_thumb"])})
    return hands


def _run_optimisation(stage, field, hands, cfg, ckpt, workers, progress):
    jobs = [{"cfg": cfg, "hand": {k: h[k] for k in ("index", "thumb")}, "field": field, "design": h["design"],
             "stage": stage, "stage_dir": str(ckpt.stage_dir), "key": ckpt.key} for h in hands]
    res = _map(_optimise_job, jobs, workers, progress, stage)
    chains = pd.concat([f for r in res for f in r["chains"]], ignore_index=True)
    out = []
    for h, r in zip(hands, res):
        out.append({"design": h["design"], "index": r["hand"]["index"], "thumb": r["hand"]["thumb"],
                    "start_gq": h["gq"], "gq": r["hand"]["gq"], "miv_index": r["hand"]["miv_index"],
                    "miv_thumb": r["hand"]["miv_thumb"]})
    return {"chains": chains, "designs": out}


def _stage_step1(cfg, up, ckpt, workers, progress, log):
    return _run_optimisation("step1", "centres", _hands_from_selected(up["crossover"]["selected"]), cfg, ckpt,
                             workers, progress)


def _stage_step2(cfg, up, ckpt, workers, progress, log):
    hands = [{**h, "gq": h["gq"]} for h in up["step1"]["designs"]]
    return _run_optimisation("step2", "tensions", hands, cfg, ckpt, workers, progress)


def _stage_convergence(cfg, up, ckpt, workers, progress, log):
    d = cfg["convergence_design"]
    # step 1: the crossover design as selected (both fingers centred, equal tensions)
    start_hand = _hands_from_selected(up["crossover"]["selected"])[d]
    # step 2: the same design after step 1 (optimised centres, equal tensions)
    s1 = up["step1"]["designs"][d]
    jobs = [{"cfg": cfg, "hand": {"index": start_hand["index"], "thumb": start_hand["thumb"]}, "field": "centres",
             "run": n} for n in range(cfg["n_random_starts"] + 1)]
    jobs += [{"cfg": cfg, "hand": {"index": s1["index"], "thumb": s1["thumb"]}, "field": "tensions", "run": n}
             for n in range(cfg["n_tension_seeds"])]
    for j in jobs:
        j.update(stage_dir=str(ckpt.stage_dir), key=ckpt.key)
    res = _map(_convergence_job, jobs, workers, progress, "convergence")
    c1 = pd.concat([r["chain"] for r in res if r["field"] == "centres"], ignore_index=True)
    c2 = pd.concat([r["chain"] for r in res if r["field"] == "tensions"], ignore_index=True)
    stats = convergence_stats(c1, c2, gain_iteration=cfg["gain_iteration"])
    stats["design"] = d
    return {"step1_chains": c1, "step2_chains": c2, "stats": stats}


def _stage_summary(cfg, up, ckpt, workers, progress, log):
    from . import summary

    return summary.build(up, cfg)


def _gain_fraction(trace: pd.DataFrame, iteration: int) -> float:
    gq = trace.sort_values("iteration")["gq"].to_numpy(float)
    gain = gq[-1] - gq[0]
    if gain <= 0:
        return float("nan")
    return float((gq[min(iteration, len(gq) - 1)] - gq[0]) / gain)


def convergence_stats(step1_chains: pd.DataFrame, step2_chains: pd.DataFrame, *, gain_iteration: int = 50) -> dict:
    """Figure-8 statistics of the convergence chains (see the module docstring).

    Parameters
    ----------
    step1_chains, step2_chains : DataFrame
        Traces with a ``run`` column (one chain per run; run 0 of step 1 is the centre start).
    gain_iteration : int
        The paper's 50.
    """
    out: dict[str, Any] = {"gain_iteration": int(gain_iteration)}
    for tag, df in (("step1", step1_chains), ("step2", step2_chains)):
        runs = sorted(df["run"].unique())
        finals = np.array([df[df["run"] == r].sort_values("iteration")["gq"].iloc[-1] for r in runs], float)
        starts = np.array([df[df["run"] == r].sort_values("iteration")["gq"].iloc[0] for r in runs], float)
        fracs = np.array([_gain_fraction(df[df["run"] == r], gain_iteration) for r in runs], float)
        ok = np.isfinite(fracs)
        out[tag] = {
            "runs": [int(r) for r in runs],
            "start_gq": [float(x) for x in starts],
            "final_gq": [float(x) for x in finals],
            "final_min": float(finals.min()), "final_max": float(finals.max()), "final_mean": float(finals.mean()),
            "range_pct_of_mean": float(100 * (finals.max() - finals.min()) / finals.mean()),
            "gain_fraction": [None if not math.isfinite(f) else float(f) for f in fracs],
            "gain_fraction_mean": float(fracs[ok].mean()) if ok.any() else None,
            "gain_fraction_first_run": None if not ok[0] else float(fracs[0]),
        }
        # where the chains end: the paper's "converged to roughly the same point" is about this
        scols = sorted((c for c in df.columns if c.startswith("state_")), key=lambda c: int(c.split("_")[1]))
        ends = np.array([df[df["run"] == r].sort_values("iteration")[scols].iloc[-1].to_numpy(float) for r in runs])
        out[tag]["final_state"] = [[float(x) for x in e] for e in ends]
        out[tag]["final_state_range"] = [float(x) for x in ends.max(axis=0) - ends.min(axis=0)]
        mivs = np.array([df[df["run"] == r].sort_values("iteration")["miv_index"].iloc[-1] for r in runs], float)
        out[tag]["final_miv_index_min"], out[tag]["final_miv_index_max"] = float(mivs.min()), float(mivs.max())
    return out


RUNNERS = {"montecarlo": _stage_montecarlo, "crossover": _stage_crossover, "step1": _stage_step1,
           "step2": _stage_step2, "convergence": _stage_convergence, "summary": _stage_summary}


# ------------------------------------------------------------------------------------------
# the runner

class _StageCheckpoints(cache.Checkpoints):
    def __init__(self, stage_dir, key, log=None):
        super().__init__(stage_dir, key, log)
        self.stage_dir = Path(stage_dir)

    def save_table(self, name, df):
        write_table(self.dir / f"{name}.csv", df, {"stage_key": self.key, "checkpoint": name})
        faults.after_checkpoint(self.stage, name)

    def load_table(self, name):
        p = self.dir / f"{name}.csv"
        if not p.exists():
            return None
        try:
            return read_table(p)[0]
        except HandgraspError as exc:
            if self.log:
                self.log(f"  checkpoint {name} ignored: {exc}")
            return None


def _write_outputs(sdir: Path, stage: str, outputs: Mapping[str, Any], prov: Mapping[str, Any]) -> list[str]:
    files = []
    for name, fname in OUTPUTS[stage].items():
        obj = outputs[name]
        if isinstance(obj, pd.DataFrame):
            write_table(sdir / fname, obj, prov)
        else:
            write_json(sdir / fname, obj, prov)
        files.append(fname)
    return files


def _read_outputs(sdir: Path, stage: str) -> dict[str, Any]:
    out = {}
    for name, fname in OUTPUTS[stage].items():
        out[name] = read_table(sdir / fname)[0] if fname.endswith(".csv") else read_json(sdir / fname)[0]
    return out


def _closure(stages: Iterable[str]) -> set[str]:
    need: set[str] = set()
    todo = list(stages)
    while todo:
        s = todo.pop()
        if s not in STAGES:
            raise ParameterError(f"stage {s!r} is not allowed: expected one of {', '.join(STAGES)}")
        if s not in need:
            need.add(s)
            todo.extend(UPSTREAM[s])
    return need


def _default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_study(config: str | Mapping[str, Any] = "paper", out: Path | str | None = None, workers: int | None = None,
              progress: bool | None = None, stages: Sequence[str] | None = None, force: bool | Sequence[str] = False,
              log: Callable[[str], None] | None = print) -> Path:
    """Run the (cached, resumable) study and return its results folder.

    Parameters
    ----------
    config : str or mapping
        A key of :data:`CONFIGS` ("paper", "quick", "test"), or a full parameter mapping
        (validated against :data:`CONFIG_SPEC`; its results folder is ``out`` or ``results/custom``).
    out : path, optional
        Results folder (default ``results/<config>/``).
    workers : int, optional
        Worker processes for independent designs and chains (default: all cores). Results do
        not depend on it.
    progress : bool, optional
        Progress bars (default: only when stderr is a terminal).
    stages : sequence of str, optional
        Run only these stages (and what they need); default all.
    force : bool or sequence of str
        Recompute every (or the named) stage even if cached.
    log : callable or None
        Receives one line per stage: ``"step1: cached (key 3f2a…)"``, ``"step2: recomputing:
        parameters changed (sigma_tensions 0.02 → 0.03)"``.

    Returns
    -------
    Path
    """
    cfg = get_config(config)
    root = Path(out) if out is not None else RESULTS_DIR / _config_name(config)
    workers = _default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ParameterError(f"workers={workers} is not allowed: expected an integer ≥ 1")
    progress = sys.stderr.isatty() if progress is None else bool(progress)
    say = log or (lambda s: None)
    wanted = _closure(stages if stages is not None else STAGES)
    forced = set(STAGES) if force is True else set(force or ())
    sources, data = cache.source_hashes(), cache.data_hashes()
    keys: dict[str, str] = {}
    results: dict[str, Any] = {}
    tpath = root / "timings.json"
    try:
        timings = json.loads(tpath.read_text())
    except (OSError, ValueError):
        timings = {}
    for stage in STAGES:
        if stage not in wanted:
            continue
        # the claims table only feeds the summary: editing it must not rerun the MCMC
        sdata = {k: h for k, h in data.items() if stage == "summary" or not k.startswith("paper_claims")}
        ssrc = {k: h for k, h in sources.items() if k not in STAGE_SOURCE_EXCLUDE[stage]}
        inp = cache.inputs(stage, stage_params(cfg, stage), cfg["seed"], {u: keys[u] for u in UPSTREAM[stage]},
                           ssrc, sdata)
        key = keys[stage] = cache.stage_key(inp)
        sdir = root / stage
        fresh, why = cache.status(sdir, inp)
        if fresh and stage not in forced:
            say(f"{stage}: {why}")
            continue
        why = "forced (--force)" if fresh else why
        ckpt = _StageCheckpoints(sdir, key, log=say)
        resumed = ckpt.dir.exists() and any(ckpt.dir.iterdir())
        say(f"{stage}: {'computing' if why == 'no results yet' else 'recomputing: ' + why}"
            f"{' (resuming from checkpoints)' if resumed else ''}")
        # a kill during an atomic write can leave its temporary file behind: never part of the results
        for tmp in sdir.glob(".*.tmp") if sdir.is_dir() else ():
            tmp.unlink(missing_ok=True)
        up = {u: results.get(u) or _read_outputs(root / u, u) for u in UPSTREAM[stage]}
        t0 = time.perf_counter()
        outputs = RUNNERS[stage](cfg, up, ckpt, workers, progress, say)
        seconds = time.perf_counter() - t0
        prov = record(stage_params(cfg, stage), cfg["seed"], stage=stage, key=key)
        files = _write_outputs(sdir, stage, outputs, prov)
        cache.write_manifest(sdir, inp, files)
        ckpt.clear()
        results[stage] = _read_outputs(sdir, stage)
        timings[stage] = {"seconds": round(seconds, 3), "workers": workers, "key": key[:16],
                          "resumed": resumed}
        atomic_write_bytes(tpath, (json.dumps(timings, indent=1, sort_keys=True) + "\n").encode())
        say(f"{stage}: done in {seconds:.1f} s (key {key[:8]}…)")
    return root


def load_stage(stage: str, config: str | Mapping[str, Any] = "paper", out: Path | str | None = None,
               **run_kwargs) -> Any:
    """A stage's results, running it (and its upstream stages) first if not cached.

    Returns
    -------
    DataFrame for ``"montecarlo"`` (one row per design); otherwise a dict of the stage's
    outputs (DataFrames for ``.csv`` files, plain objects for ``.json`` files).
    """
    if stage not in STAGES:
        raise ParameterError(f"stage {stage!r} is not allowed: expected one of {', '.join(STAGES)}")
    run_kwargs.setdefault("log", None)
    root = run_study(config, out=out, stages=[stage], **run_kwargs)
    res = _read_outputs(root / stage, stage)
    return res["designs"] if stage == "montecarlo" else res


def timings(config: str = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """Per-stage wall times of the last computation of each stage (``timings.json``)."""
    root = Path(out) if out is not None else RESULTS_DIR / config
    try:
        return json.loads((root / "timings.json").read_text())
    except (OSError, ValueError):
        return {}


def stage_provenance(stage: str, config: str = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """Provenance of a stage's results (params hash, seed, key), for figure stamps."""
    man, meta = read_json(stage_dir(stage, config, out) / cache.MANIFEST)
    return {"stage": stage, "stage_key": man["key"][:16], "results_params_hash": meta["provenance"]["params_hash"],
            "seed": man["inputs"]["seed"]}


# ------------------------------------------------------------------------------------------
# command line

def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="handgrasp study",
                                description="Run the cached, resumable design study (Monte Carlo → crossover → "
                                            "step 1 → step 2 → convergence → summary).")
    p.add_argument("--config", default="paper", choices=sorted(CONFIGS), help="study size (default: paper)")
    p.add_argument("--out", default=None, help="results folder (default: results/<config>/)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--force", action="store_true", help="recompute every stage even if cached")
    p.add_argument("--stages", default=None, help="comma-separated stages to run (with their upstream)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    return p


def cli(argv: Sequence[str] | None = None) -> int:
    """``handgrasp study [--config paper|quick] [--out DIR] [--workers N] [--force]``; returns the exit code."""
    args = _parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        root = run_study(args.config, out=args.out, workers=args.workers, force=args.force,
                         stages=None if args.stages is None else [s.strip() for s in args.stages.split(",")],
                         progress=False if args.no_progress else None)
    except KeyboardInterrupt:
        print("interrupted: rerun the same command to resume from the last checkpoints", file=sys.stderr)
        return 130
    except HandgraspError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"results in {root}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(cli())
