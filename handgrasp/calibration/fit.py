"""``handgrasp calibrate``: the robot posture and contacts that best fit the paper's pre-optimisation numbers.

The fit minimises the objective fixed in ``data/calibration_targets.csv``
(:func:`handgrasp.calibration.targets.objective`) over the free inputs its provenance record lists
(:func:`handgrasp.calibration.targets.spec`: seven posture angles inside the Shadow joint limits and
each fingertip's contact position and tilt), everything else held at the scenario's values. Only the
calibration targets are read; the held-out claims never enter.

The optimiser is a differential evolution (DE/rand/1/bin) of its own, so that its random stream, its
checkpoints and its arithmetic are the package's:

* generation 0 is the scenario's own inputs (member 0) and a Latin hypercube over the ranges;
* each later generation proposes one trial per member, ``x_r1 + F (x_r2 - x_r3)`` crossed with the
  member (rate :data:`CR`), a component beyond its range put halfway between the member and the
  bound; a trial replaces its member when its objective is not larger;
* every trial of a generation is one job of :func:`handgrasp.executor.map_ordered` (worker processes
  or a Dask cluster); the generation is checkpointed atomically with the random stream's state, so an
  interrupted fit resumes to the same bits, and a finished fit is cached by its key (parameters, data,
  code) like a study stage;
* every candidate is scored on the same random designs (:func:`handgrasp.calibration.evaluate.draw_sample`),
  so differences between candidates are not sampling noise.

**Identifiability** (:func:`profiles`): every evaluated candidate is kept. The profile of an input is
the lowest objective found in each of :data:`PROFILE_BINS` equal bins of its range (a lower envelope
of the evaluated points, not a re-optimisation per bin); the *near-best* set is every candidate within
``calibration_near_J`` of the best, and an input is called *pinned* when the near-best set spans less
than :data:`PINNED_SHARE` of its range.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import cache, config, human
from ..errors import ParameterError, PostureError
from ..executor import default_workers, map_ordered
from ..params import Int, check_value
from ..paths import PARAMS_DIR, RESULTS_DIR
from ..provenance import canonical_json, record
from ..settings import GraspModel
from ..storage import atomic_write_text, ensure_writable_dir, read_json, write_json, write_table
from ..study.runner import StudyLock
from .evaluate import Sample, calibration_numbers, draw_sample
from .targets import calibration_set, objective, residuals, spec

__all__ = ["run_fit", "load_fit", "load_record", "calibrated_scenario", "departures", "spread_variants", "profiles",
           "calibration_dir", "write_scenario", "F", "CR", "PROFILE_BINS", "INPUT_DIGITS", "PINNED_SHARE",
           "RESULT_FILE", "HISTORY_FILE"]

#: DE differential weight and crossover rate: the common choice for a handful of correlated inputs
#: (F in 0.5-0.8, CR near 0.9 when the inputs interact, as posture angles do through the Jacobian).
F, CR = 0.6, 0.9
#: Bins of each input's range in its profile.
PROFILE_BINS = 10
#: An input whose near-best candidates span less than this share of its range is called pinned.
PINNED_SHARE = 0.25
#: Decimals of the fitted inputs (deg, fraction of the link) in the result and the scenario file.
INPUT_DIGITS = 4
RESULT_FILE = "fit.json"
HISTORY_FILE = "history.csv"
_KEYS = ("calibration_seed", "calibration_population", "calibration_generations", "calibration_near_J",
         "calibration_spread_points")


def calibration_dir(scenario: Any = "paper", out: Path | str | None = None) -> Path:
    """The fit's folder: ``out``, else ``results/<scenario name>/calibration``."""
    return Path(out) if out is not None else RESULTS_DIR / config.load(scenario).name / "calibration"


def _params(cfg: Mapping[str, Any]) -> dict[str, Any]:
    # everything the calibration numbers depend on, and the optimiser's own settings
    return {k: cfg[k] for k in config.MODEL_KEYS + _KEYS}


def _inputs(cfg: Mapping[str, Any]) -> dict[str, Any]:
    return cache.inputs("calibration", _params(cfg), cfg["calibration_seed"], {}, cache.code_sources(_run),
                        cache.data_hashes())


def _job(job: tuple[dict[str, Any], dict[str, float], Sample, float]) -> dict[str, Any]:
    """One candidate: its objective and residuals, or the reason it cannot be scored."""
    cfg, x, sample, human_gq = job
    try:
        values = calibration_numbers({**cfg, **x}, sample, human_gq)
    except PostureError as exc:  # a singular posture inside the limits: not a candidate
        return {"J": None, "reason": str(exc)}
    return {"J": objective(values), "residuals": residuals(values), "reason": ""}


def _latin(rng: np.random.Generator, n: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    u = (np.argsort(rng.random((n, len(lo))), axis=0) + rng.random((n, len(lo)))) / n
    return lo + u * (hi - lo)


def _trials(rng: np.random.Generator, pop: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    n, d = pop.shape
    out = np.empty_like(pop)
    for i in range(n):
        r1, r2, r3 = rng.choice([k for k in range(n) if k != i], 3, replace=False)
        mutant = pop[r1] + F * (pop[r2] - pop[r3])
        cross = np.asarray(rng.random(d) < CR, dtype=bool)
        cross[rng.integers(d)] = True
        t = np.where(cross, mutant, pop[i])
        t = np.where(t < lo, (lo + pop[i]) / 2, t)
        t = np.where(t > hi, (hi + pop[i]) / 2, t)
        out[i] = t
    return out


def _score(scored: Sequence[Mapping[str, Any]]) -> np.ndarray:
    return np.array([math.inf if s["J"] is None else float(s["J"]) for s in scored])


def _run(cfg: Mapping[str, Any], names: Sequence[str], lo: np.ndarray, hi: np.ndarray, sample: Sample,
         human_gq: float, ckpt: cache.Checkpoints, workers: int, scheduler: str | None,
         say: Callable[[str], None]) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """The generations (resumed from the last checkpoint): final population, objectives, every candidate."""
    P, G = cfg["calibration_population"], cfg["calibration_generations"]
    base = {k: cfg[k] for k in config.MODEL_KEYS}
    state = ckpt.load("state")
    if state is None:
        rng = np.random.default_rng(np.random.SeedSequence(cfg["calibration_seed"]))
        x0 = np.clip([float(cfg[k]) for k in names], lo, hi)
        pop = np.vstack([x0, _latin(rng, P - 1, lo, hi)])
        gen, J, history = -1, np.full(P, math.inf), []
    else:
        rng = np.random.default_rng()
        rng.bit_generator.state = state["rng"]
        gen, pop, history = state["generation"], np.array(state["population"], float), list(state["history"])
        J = np.array([math.inf if j is None else j for j in state["J"]])
        say(f"calibration: resuming after generation {gen} of {G}")
    t0, done = time.perf_counter(), len(history)
    while gen < G:
        gen += 1
        cand = pop if gen == 0 else _trials(rng, pop, lo, hi)
        jobs = [(base, dict(zip(names, map(float, c))), sample, human_gq) for c in cand]
        scored = map_ordered(_job, jobs, workers=workers, scheduler=scheduler, desc=f"generation {gen}")
        Jc = _score(scored)
        for m, (c, s) in enumerate(zip(cand, scored)):
            history.append({"generation": gen, "member": m, **dict(zip(names, map(float, c))), **s})
        better = Jc <= J
        pop[better], J[better] = cand[better], Jc[better]
        rate = (time.perf_counter() - t0) / (len(history) - done)
        say(f"calibration: generation {gen}/{G}: best J {J.min():.5g} ({int(better.sum())} of {P} improved; "
            f"about {rate * P * (G - gen) / max(1, workers):.0f} s left)")
        ckpt.save("state", {"generation": gen, "population": pop.tolist(),
                            "J": [None if not math.isfinite(j) else float(j) for j in J],
                            "rng": rng.bit_generator.state, "history": history})
    return pop, J, history


def _spread(near: Sequence[Mapping[str, Any]], free: Mapping[str, tuple[float, float]], k: int) -> list[dict]:
    """``k`` near-best candidates far apart: the best, then each time the one farthest from those chosen.

    Distances in each input's range as unit (farthest-point sampling); ties go to the earlier candidate.
    """
    names = list(free)
    scale = np.array([hi - lo for lo, hi in free.values()])
    X = np.array([[float(h[n]) for n in names] for h in near]) / scale
    chosen = [int(np.argmin([float(h["J"]) for h in near]))]
    while len(chosen) < min(k, len(near)):
        d = np.min(np.linalg.norm(X[:, None, :] - X[None, chosen, :], axis=2), axis=1)
        chosen.append(int(np.argmax(d)))
    return [{"inputs": {n: round(float(near[i][n]), INPUT_DIGITS) for n in names}, "J": float(near[i]["J"])}
            for i in chosen]


def profiles(history: Sequence[Mapping[str, Any]], free: Mapping[str, tuple[float, float]],
             near_J: float, spread_points: int = 0) -> dict[str, Any]:
    """Identifiability from every evaluated candidate: profile, near-best span and verdict per input.

    Parameters
    ----------
    history : sequence of mapping
        The candidates (``J`` None when not scorable) with their inputs by name.
    free : mapping
        ``{input: (low, high)}``.
    near_J : float
        Candidates with ``J <= J_best + near_J`` fit as well as the best.
    spread_points : int
        How many near-best candidates, far apart, to list for predicting the held-out claims at each
        (the spread of the predictions the targets' freedom allows).

    Returns
    -------
    dict
        ``best_J``, ``near_J``, ``n_near``, ``near_best`` (``spread_points`` of ``{"inputs", "J"}``,
        the best first) and per input ``{"profile": [[bin centre, lowest J or None], ...], "near_low",
        "near_high", "span_share", "pinned"}``.
    """
    ok = [h for h in history if h["J"] is not None]
    if not ok:
        raise ParameterError("no candidate of the calibration could be scored")
    best = min(float(h["J"]) for h in ok)
    near = [h for h in ok if float(h["J"]) <= best + near_J]
    out: dict[str, Any] = {"best_J": best, "near_J": float(near_J), "n_near": len(near), "n_scored": len(ok),
                           "near_best": _spread(near, free, spread_points) if spread_points else [], "inputs": {}}
    for name, (lo, hi) in free.items():
        edges = np.linspace(lo, hi, PROFILE_BINS + 1)
        prof = []
        for a, b in zip(edges, edges[1:]):
            inside = [float(h["J"]) for h in ok if a <= h[name] <= b]
            prof.append([float((a + b) / 2), min(inside) if inside else None])
        xs = [float(h[name]) for h in near]
        share = (max(xs) - min(xs)) / (hi - lo)
        out["inputs"][name] = {"profile": prof, "near_low": min(xs), "near_high": max(xs),
                               "span_share": float(share), "pinned": bool(share < PINNED_SHARE)}
    return out


def run_fit(scenario: Any = "paper", out: Path | str | None = None, workers: int | None = None,
            scheduler: str | None = None, force: bool = False, log: Callable[[str], None] | None = print,
            wait: bool = False) -> dict[str, Any]:
    """Run (or read from its cache, or resume) the calibration of a scenario's robot inputs.

    Parameters
    ----------
    scenario : str, path, mapping or Scenario
        The scenario whose robot inputs are fitted (its other values stay fixed).
    out : path, optional
        The fit's folder (default ``results/<scenario>/calibration``).
    workers : int, optional
        Worker processes (default: all cores); results do not depend on it.
    scheduler : str, optional
        ``"local"`` or the address of an existing Dask scheduler, instead of a process pool.
    force : bool
        Recompute even if cached.
    log : callable or None
        Receives one line per generation.
    wait : bool
        Wait for another fit using the folder instead of raising :class:`StudyBusyError`.

    Returns
    -------
    dict
        ``fit.json``: the best inputs, their objective, residuals and calibration numbers, the free
        ranges, the evaluations made and the identifiability profiles (:func:`profiles`).
    """
    cfg = config.load(scenario)
    workers = default_workers() if workers is None else check_value("workers", workers, Int(1, 1024))
    sp = spec()
    names = list(sp.free)
    lo = np.array([sp.free[k][0] for k in names])
    hi = np.array([sp.free[k][1] for k in names])
    root = ensure_writable_dir(calibration_dir(cfg, out))
    say = log or (lambda s: None)
    inp = _inputs(cfg)
    key = cache.stage_key(inp)
    with StudyLock(root, wait=wait):
        fresh, why = cache.status(root, inp)
        if fresh and not force:
            say(f"calibration: {why}")
            return read_json(root / RESULT_FILE)[0]
        say(f"calibration: {'computing' if why == 'no results yet' else 'recomputing: ' + why}; "
            f"{cfg['calibration_population']} candidates x {cfg['calibration_generations'] + 1} generations, "
            f"{len(names)} free inputs, {workers} worker(s)")
        ckpt = cache.Checkpoints(root, key, log=say)
        sample = draw_sample(cfg, workers=workers)
        human_gq = float(human.human_hand_numbers(GraspModel.of(cfg))["grasp_quality"])
        t0 = time.perf_counter()
        pop, J, history = _run(cfg, names, lo, hi, sample, human_gq, ckpt, workers, scheduler, say)
        b = int(np.argmin(J))
        # the inputs as the scenario file writes them (4 decimals: 1e-4 deg, far below any reading error)
        x = {k: round(float(v), INPUT_DIGITS) for k, v in zip(names, pop[b])}
        values = calibration_numbers({**cfg, **x}, sample, human_gq)
        start = {k: float(cfg[k]) for k in names}
        obj = {"scenario": cfg.name, "key": key[:16], "inputs": x, "start": start,
               "J": objective(values), "J_start": history[0]["J"], "residuals": residuals(values),
               "numbers": {t.key: values[t.key] for t in calibration_set()}, "human_gq": human_gq,
               "free": {k: list(v) for k, v in sp.free.items()}, "n_evaluations": len(history),
               "n_designs": len(sample), "F": F, "CR": CR,
               **{k: cfg[k] for k in _KEYS}, "identifiability": profiles(history, sp.free, cfg["calibration_near_J"],
                                                      cfg["calibration_spread_points"])}
        prov = record(_params(cfg), cfg["calibration_seed"], stage="calibration", key=key)
        columns = ["generation", "member", *names, "J", "reason"]  # fixed: a resumed history comes back from JSON
        write_table(root / HISTORY_FILE, pd.DataFrame([{k: h[k] for k in columns} for h in history], columns=columns),
                    prov)
        write_json(root / RESULT_FILE, obj, prov)
        cache.write_manifest(root, inp, [RESULT_FILE, HISTORY_FILE])
        ckpt.clear()
        say(f"calibration: done in {time.perf_counter() - t0:.1f} s, J {obj['J_start']:.4g} → {obj['J']:.4g} "
            f"({len(history)} candidates, key {key[:8]}…)")
    return obj


def load_record(name: str = "calibrated") -> dict[str, Any]:
    """The record of a written calibrated scenario (``params/<name>.fit.json``, :func:`write_scenario`)."""
    path = PARAMS_DIR / f"{name}.fit.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ParameterError(f"no calibrated scenario record {path} ({exc}): run `handgrasp calibrate "
                             f"--write-scenario params/{name}.yaml`") from None


def calibrated_scenario(scenario: Any = "paper", record: Mapping[str, Any] | None = None) -> config.Scenario:
    """``scenario`` with the fitted inputs of ``record`` (default :func:`load_record`): the calibrated reading.

    For the scenario the fit was made for, its values are those of ``params/calibrated.yaml``; for
    another, the fitted robot inputs on top of its own values (a reading the fit did not target).
    """
    rec = load_record() if record is None else record
    return config.load(scenario).replace(**rec["inputs"])


def departures(scenario: Any, record: Mapping[str, Any] | None = None) -> list[str]:
    """The model parameters (outside the fitted inputs) in which ``scenario`` differs from the fit's scenario."""
    rec = load_record() if record is None else record
    mine, theirs = config.load(scenario), config.load(rec["scenario"])
    return [k for k in config.MODEL_KEYS if k not in rec["inputs"] and mine[k] != theirs[k]]


def spread_variants(record: Mapping[str, Any] | None = None) -> dict[str, dict[str, float]]:
    """The near-best candidates of a fit as study variants ``{label: inputs}`` (:func:`handgrasp.study.run_variants`).

    Their studies give the spread of the held-out predictions that the calibration targets leave open.
    """
    rec = load_record() if record is None else record
    return {f"near-best {k + 1} (J = {p['J']:.4f})": dict(p["inputs"])
            for k, p in enumerate(rec["identifiability"]["near_best"])}


def load_fit(scenario: Any = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """``fit.json`` of a finished fit (never runs one)."""
    return read_json(calibration_dir(scenario, out) / RESULT_FILE)[0]


def write_scenario(fit: Mapping[str, Any], path: Path | str | None = None, name: str = "calibrated") -> Path:
    """The calibrated scenario file: ``base:`` the fitted scenario, the fitted inputs, and the fit's record.

    The record (objective, its start value, key, evaluations, commit) is the file's header and its
    companion ``<name>.fit.json`` (the whole ``fit.json``: residuals, profiles), so the book and the
    tests can check the file against it.
    """
    path = Path(path) if path is not None else PARAMS_DIR / f"{name}.yaml"
    lines = ["# The robot posture and contacts fitted by `handgrasp calibrate` to the paper's pre-optimisation",
             "# numbers (data/calibration_targets.csv: the calibration set only; the held-out claims never enter).",
             "# A calibrated reading, not evidence: the default scenario stays the one read from IJRR Fig. 2.",
             f"# Objective J = {fit['J']:.6g} (at the start, the {fit['scenario']} scenario's inputs: "
             f"{fit['J_start']:.6g});",
             f"# {fit['n_evaluations']} candidates of a differential evolution (seed {fit['calibration_seed']}), "
             f"fit key {fit['key']}.",
             f"# The fit's whole record: {path.stem}.fit.json.",
             f"name: {name}", f"base: {fit['scenario']}"]
    lines += [f"{k}: {v!r}" for k, v in fit["inputs"].items()]
    text = "\n".join(lines) + "\n"
    check = path.with_name(f".{path.stem}.check.yaml")  # validated as it will be read, before it replaces anything
    try:
        check.write_text(text)
        config.load(check)
    finally:
        check.unlink(missing_ok=True)
    atomic_write_text(path, text)
    atomic_write_text(path.with_name(f"{path.stem}.fit.json"),
                      json.dumps(json.loads(canonical_json(fit)), indent=1, sort_keys=True) + "\n")
    return path
