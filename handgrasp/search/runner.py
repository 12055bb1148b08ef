"""Running the design search: plan, cache, checkpoints, Dask tasks, ``search.json``.

:func:`run_search` splits each optimiser's budget into its restarts (one task each), runs the tasks
on the executor (:func:`handgrasp.executor.map_ordered`: here for one worker, a Dask
``LocalCluster`` of worker processes for more, or an existing Dask cluster given by its address),
checkpoints every finished task in this process (workers need no shared disk), and writes
``DIR/search.json`` atomically with a checksummed provenance sidecar and a manifest. Like a study
stage the search is cached: its key is made of the parameters it depends on
(:data:`SEARCH_PARAMS`), its seed, the code it runs and the data files, and a rerun with the same key
reads the cached file; an interrupted search resumes from its finished tasks. ``DIR`` defaults to
``results/<scenario>/search/`` and is locked while a search runs in it.

Results do not depend on the number of workers or on the scheduler: every task draws from its own
seeds, and results are assembled in task order.
"""

from __future__ import annotations

import importlib
import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import cache, config, crossover
from .. import design as hand_design
from ..errors import ParameterError, ResultsFileError, SearchError
from ..executor import SchedulerLostError, check_scheduler, check_worker_timeout, default_workers, map_ordered
from ..mcmc import Evaluation
from ..paths import RESULTS_DIR
from ..provenance import record
from ..settings import GraspModel, hand_geometry
from ..storage import atomic_write_bytes, ensure_writable_dir, read_json, write_json, write_result
from ..study.runner import StudyLock
from . import evaluate
from .optimisers import OPTIMISER_CODE, OPTIMISERS, greedy_chain_share, local_plan, rank_key, run_task
from .space import DesignSpace, hand_from_record, routing_features, shared_features

__all__ = ["SEARCH_KEYS", "SEARCH_PARAMS", "plan", "run_search", "load_search", "search_dir", "search_timings",
           "search_provenance", "RESULT_FILE", "DESIGNS_DIR"]

RESULT_FILE = "search.json"
#: Folder (inside the search's) of the best designs as design files, ``best_01.yaml`` …
DESIGNS_DIR = "designs"
#: The search's own parameters (group ``search`` of :data:`handgrasp.config.SPEC`).
SEARCH_KEYS = tuple(k for k, p in config.SPEC.items() if p.group == "search")
#: Everything the search's results depend on: the grasp model, the robot fingers and constraints, the
#: study settings its greedy baseline runs with, and its own parameters.
SEARCH_PARAMS = (config.GRASP_KEYS + config.ROBOT_KEYS
                 + ("seed", "n_per_class", "n_top", "n_designs", "unique_structures", "require_floors",
                    "sigma_centres", "sigma_tensions", "nonnegativity", "max_rounds", "min_relative_gain",
                    "finger_order")
                 + SEARCH_KEYS)
#: Data files that only describe the papers' numbers (they feed the study's summary, not the search).
_DESCRIPTIVE_DATA = ("paper_claims", "paper_fig6", "paper_fig9_tensions", "paper_routings",
                     "jmd2014_fig3_base_matrices")


#: Wall time of one evaluation, relative, per optimiser (COBYLA's own work roughly doubles it), for the
#: order in which tasks are handed to the workers; no effect on results.
_COST = {"greedy": 1.0, "local": 2.0}


def _params(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters of the search (JSON-ready), ``terminations`` resolved to its template table.

    The table, not only the preset's name, enters the key, as for the study's stages: the source of
    :mod:`handgrasp.config` is not hashed (:data:`handgrasp.cache.NOT_CODE`).
    """
    out = {k: config.canonical(cfg[k]) for k in SEARCH_PARAMS}
    table = config.PAPER.replace(terminations=cfg["terminations"]).terminations()
    out["terminations"] = {"preset": config.canonical(cfg["terminations"]),
                           "table": {f: {c: list(t) for c, t in tab.items()} for f, tab in table.items()}}
    return out


def _scenario(scenario: Any, budget: int | None) -> config.Scenario:
    scen = config.load(scenario)
    if budget is not None:
        scen = scen.replace(search_budget=budget)
    if scen["search_t_end"] > scen["search_t_start"]:
        raise SearchError(f"search_t_end = {scen['search_t_end']} N exceeds search_t_start = "
                          f"{scen['search_t_start']} N; allowed: a falling temperature (t_end ≤ t_start)")
    return scen


def _split(total: int, parts: int) -> list[int]:
    base, extra = divmod(int(total), int(parts))
    return [base + (r < extra) for r in range(int(parts))]


def plan(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The search's tasks: one per restart of each optimiser, with its share of the budget.

    Every optimiser gets ``search_budget`` evaluations, split as equally as possible over its restarts
    (``search_greedy_restarts`` for ``greedy``, ``search_restarts`` for ``local``).

    Raises
    ------
    SearchError
        A restart's share too small for its optimiser (the message names the parameters), checked
        before any work.
    """
    restarts = {"greedy": cfg["search_greedy_restarts"], "local": cfg["search_restarts"]}
    jobs = []
    for opt in OPTIMISERS:
        if restarts[opt] > cfg["search_budget"]:
            raise SearchError(f"search_budget = {cfg['search_budget']} cannot be split into {restarts[opt]} {opt} "
                              f"restarts; allowed: search_budget ≥ the number of restarts")
        for r, b in enumerate(_split(cfg["search_budget"], restarts[opt])):
            if opt == "greedy":
                greedy_chain_share(cfg, b)
            else:
                local_plan(cfg, b)
            jobs.append({"cfg": dict(cfg), "optimiser": opt, "restart": r, "budget": b, "name": f"{opt}_{r:03d}"})
    return jobs


def search_dir(scenario: Any = "paper", out: Path | str | None = None, budget: int | None = None) -> Path:
    """The search's folder: ``out``, else ``results/<scenario name>/search``."""
    return Path(out) if out is not None else RESULTS_DIR / _scenario(scenario, budget).name / "search"


def _sources() -> dict[str, str]:
    """``{file: source hash}`` of the code the search runs: the optimisers' modules whole, and the assembly.

    The design files of the best designs are a rendering of ``search.json``'s records
    (:func:`_design_file`), written outside the key: editing :mod:`handgrasp.design` does not rerun
    the search.
    """
    out = dict(cache.code_sources(_assemble))
    for name in sorted(cache.module_closure(run_task.__module__) - set(getattr(cache, "NOT_CODE", ()))):
        path = Path(importlib.import_module(name).__file__ or "").resolve()
        out[path.relative_to(cache.PACKAGE_DIR).as_posix()] = cache.source_hash(path.read_text(encoding="utf-8"))
    return dict(sorted(out.items()))


def _inputs(cfg: Mapping[str, Any]) -> dict[str, Any]:
    data = {k: h for k, h in cache.data_hashes().items() if not k.startswith(_DESCRIPTIVE_DATA)}
    return cache.inputs("search", _params(cfg), cfg["search_seed"], {}, _sources(), data)


def _combined_curve(results: Sequence[Mapping[str, Any]]) -> dict[str, list]:
    """The optimiser's curve with its restarts run side by side: total evaluations, best GQ so far."""
    points = len(results[0]["curve"])
    evals, best = [], []
    for k in range(points):
        evals.append(sum(int(round((k + 1) * r["budget"] / points)) for r in results))
        vals = [r["curve"][k] for r in results if r["curve"][k] is not None]
        best.append(max(vals) if vals else None)
    return {"evaluations": evals, "best_gq": best}


def _reach(curve: Mapping[str, list], target: float) -> int | None:
    """Evaluations after which a curve first reaches ``target`` (to :data:`RANK_DIGITS` digits), or None."""
    for e, g in zip(curve["evaluations"], curve["best_gq"]):
        if g is not None and rank_key(g) >= rank_key(target):
            return int(e)
    return None


def _assemble(cfg: Mapping[str, Any], jobs: Sequence[Mapping[str, Any]], results: Sequence[Mapping[str, Any]]
              ) -> dict[str, Any]:
    """``search.json`` from the finished tasks (in task order)."""
    space = DesignSpace.from_config(cfg)
    per: dict[str, list[Mapping[str, Any]]] = {opt: [] for opt in OPTIMISERS}
    for job, res in zip(jobs, results):
        if res["name"] != job["name"] or res["used"] != job["budget"]:
            raise ResultsFileError(f"search task {job['name']}: result of {res['name']} with {res['used']} of "
                                   f"{job['budget']} evaluations (a checkpoint of another search?)")
        per[job["optimiser"]].append(res)
    candidates = []
    for res in results:
        for rec in res["designs"]:
            if rec["feasible"]:
                candidates.append((-rank_key(rec["gq"]), len(candidates), res, rec))
    candidates.sort(key=lambda c: c[:2])
    best, seen = [], set()
    for _, _, res, rec in candidates:
        key = tuple(crossover.canonical_signs(rec[f]["signs"]) for f in config.FINGERS)
        if key in seen:
            continue
        seen.add(key)
        # every design reported lies in the paper's design space and meets the floors
        space.check_hand(hand_from_record(rec), Evaluation(rec["gq"], rec["miv_index"], rec["miv_thumb"]))
        best.append({**rec, "optimiser": res["optimiser"], "restart": res["restart"],
                     "features": routing_features(rec)})
        if len(best) == cfg["search_top"]:
            break
    # the best design of every restart: independent runs, unlike the neighbours one annealing leaves
    restart_best = []
    for res in results:
        feas = sorted((d for d in res["designs"] if d["feasible"]), key=lambda d: -rank_key(d["gq"]))
        if feas:
            restart_best.append({**feas[0], "optimiser": res["optimiser"], "restart": res["restart"],
                                 "features": routing_features(feas[0])})
    local_best = [r for r in restart_best if r["optimiser"] == "local"]
    optimisers: dict[str, Any] = {}
    for opt, rs in per.items():
        curve = _combined_curve(rs)
        top = [d for r in rs for d in r["designs"] if d["feasible"]]
        top.sort(key=lambda d: -rank_key(d["gq"]))
        optimisers[opt] = {
            "budget": sum(r["budget"] for r in rs), "used": sum(r["used"] for r in rs),
            "best_gq": top[0]["gq"] if top else None,
            "best": ({**top[0], "features": routing_features(top[0])} if top else None),
            "restarts": [{"restart": r["restart"], "budget": r["budget"], "used": r["used"],
                          "best_gq": max((d["gq"] for d in r["designs"] if d["feasible"]), default=None),
                          "stats": r["stats"], "curve": r["curve"]} for r in rs],
            "curve": curve}
    g, s = optimisers["greedy"]["best_gq"], optimisers["local"]["best_gq"]
    comparison: dict[str, Any] = {"greedy_best_gq": g, "local_best_gq": s}
    if g is not None and s is not None:
        reach = _reach(optimisers["local"]["curve"], g)
        comparison.update(gain_N=s - g, gain_pct=100.0 * (s / g - 1.0), local_evaluations_to_greedy_best=reach,
                          local_share_of_budget_to_greedy_best=None if reach is None else reach / cfg["search_budget"],
                          greedy_best_at_half_budget=_at(optimisers["greedy"]["curve"], 0.5),
                          local_best_at_half_budget=_at(optimisers["local"]["curve"], 0.5))
    return {
        "params": _params(cfg),
        "kernel": evaluate.KERNEL,
        "budget": {"unit": "grasp-quality evaluations", "per_optimiser": int(cfg["search_budget"]),
                   "used": {opt: optimisers[opt]["used"] for opt in OPTIMISERS},
                   "restarts": {opt: [r["budget"] for r in per[opt]] for opt in OPTIMISERS}},
        "seeds": {"greedy": {"root_seeds": [int(cfg["seed"]) + r["restart"] for r in per["greedy"]],
                             "streams": "the study's: SeedSequence(root seed, spawn_key=...) as in handgrasp.study"},
                  "local": {"search_seed": int(cfg["search_seed"]),
                            "spawn_keys": [[OPTIMISER_CODE["local"], r["restart"]] for r in per["local"]]}},
        "optimisers": optimisers,
        "comparison": comparison,
        "best": best,
        "shared_features": shared_features(best),
        "restart_best": restart_best,
        "shared_features_local_restarts": shared_features(local_best),
    }


def _design_file(cfg: Mapping[str, Any], rec: Mapping[str, Any], rank: int) -> hand_design.Design:
    """A best design as a design file (:mod:`handgrasp.design`; ``handgrasp evaluate`` scores it)."""
    hand = hand_from_record(rec)
    geometry = hand_geometry(cfg)
    return hand_design.from_finger_designs(
        hand["index"], hand["thumb"], name=f"search best {rank}",
        description=f"design search ({rec['optimiser']}, restart {rec['restart']}): GQ {rec['gq']:.6g} N, MIVs "
                    f"{rec['miv_index']:.6g} N and {rec['miv_thumb']:.6g} N",
        grasp=GraspModel.of(cfg), **geometry)


def _at(curve: Mapping[str, list], fraction: float) -> float | None:
    """A curve's best GQ after ``fraction`` of its evaluations."""
    k = max(0, math.ceil(fraction * len(curve["best_gq"])) - 1)
    return curve["best_gq"][k]


def run_search(scenario: Any = "paper", out: Path | str | None = None, workers: int | None = None,
               scheduler: str | None = None, budget: int | None = None, progress: bool | None = None,
               force: bool = False, log: Callable[[str], None] | None = print, wait: bool = False,
               worker_timeout: float | None = None) -> Path:
    """Run (or read from its cache, or resume) the design search; return its folder.

    Parameters
    ----------
    scenario : str, path, mapping or Scenario
        ``"paper"`` (default), ``"quick"``, ``"test"``, a parameter file, a mapping or a Scenario.
    out : path, optional
        The search's folder (default ``results/<scenario>/search/``).
    workers : int, optional
        Worker processes (default: all cores): 1 runs the tasks in this process, more start a Dask
        ``LocalCluster`` of that many single-threaded worker processes. Results do not depend on it.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``), whose workers then run the tasks
        (``workers`` is ignored), or ``"local"`` (the default for ``workers > 1``). Results do not
        depend on it.
    budget : int, optional
        Overrides ``search_budget`` (grasp-quality evaluations per optimiser).
    progress : bool, optional
        Progress bar of the tasks (default: only when stderr is a terminal).
    force : bool
        Recompute even if cached.
    log : callable or None
        Receives one line per event.
    wait : bool
        Wait for another search using the folder instead of raising :class:`StudyBusyError`.
    worker_timeout : float, optional
        With ``scheduler`` an address: seconds the cluster may have no worker (before the tasks, or
        when every worker has left) before the search stops with :class:`SchedulerError`; meanwhile
        ``waiting for workers at ADDRESS: 0 connected`` is logged every few seconds (default
        :data:`handgrasp.executor.DEFAULT_WORKER_TIMEOUT`, 60 s).

    Returns
    -------
    Path
        The folder holding ``search.json``.

    Raises
    ------
    ParameterError, SearchError, SchedulerError
        Bad scenario, budget, worker count, scheduler or parameter combination (before any work).
    StudyBusyError
        Another search is using the folder.
    SchedulerLostError
        The scheduler of an existing cluster went away mid-way (the finished tasks stay checkpointed;
        rerunning resumes).
    """
    cfg = _scenario(scenario, budget)
    check_scheduler(scheduler)
    if worker_timeout is not None:
        worker_timeout = check_worker_timeout(worker_timeout)
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers or workers < 1):
        raise ParameterError(f"workers={workers!r} is not allowed: expected an integer ≥ 1")
    workers = default_workers() if workers is None else int(workers)
    jobs = plan(cfg)
    root = search_dir(cfg, out)
    say = log or (lambda s: None)
    progress = sys.stderr.isatty() if progress is None else bool(progress)
    ensure_writable_dir(root)
    inp = _inputs(cfg)
    key = cache.stage_key(inp)
    with StudyLock(root, wait=wait):
        fresh, why = cache.status(root, inp)
        if fresh and not force:
            try:
                read_json(root / RESULT_FILE)
            except ResultsFileError as exc:
                fresh, why = False, f"results file corrupted: {exc}"
            else:
                say(f"search: {why}")
                return root
        why = "forced (--force)" if fresh else why
        ckpt = cache.Checkpoints(root, key, log=say)
        done = {j["name"]: ckpt.load(j["name"]) for j in jobs}
        todo = [j for j in jobs if done[j["name"]] is None]
        resumed = len(todo) < len(jobs)
        if scheduler == "local" and workers <= 1:
            scheduler = None  # a local cluster of one worker is this process
        if scheduler == "local":
            where = f"a local Dask cluster of {workers} worker processes"
        elif scheduler:
            where = f"the Dask cluster at {scheduler}"
        elif workers > 1:
            where = f"a local Dask cluster of {workers} worker processes"
        else:
            where = "this process"
        say(f"search: {'computing' if why == 'no results yet' else 'recomputing: ' + why}"
            f"{f' (resuming: {len(jobs) - len(todo)} of {len(jobs)} tasks done)' if resumed else ''}; "
            f"{len(todo)} task(s) of {cfg['search_budget']} evaluations per optimiser on {where}")
        for tmp in root.glob(".*.tmp"):
            tmp.unlink(missing_ok=True)
        # longest tasks first, so that the workers finish together (results are read back by name)
        todo.sort(key=lambda j: -j["budget"] * _COST[j["optimiser"]])
        t0 = time.perf_counter()
        try:
            map_ordered(run_task, todo, workers=workers, progress=progress, desc="search",
                        scheduler=scheduler or ("local" if workers > 1 else None),
                        on_result=lambda i, res: ckpt.save(todo[i]["name"], res), worker_timeout=worker_timeout,
                        log=log)
        except SchedulerLostError as exc:
            raise SchedulerLostError(f"search: {exc} (checkpoints in {root})") from None
        seconds = time.perf_counter() - t0
        # always continue from the checkpoints' JSON, so fresh and resumed runs take the same path
        results = [ckpt.require(j["name"]) for j in jobs]
        obj = _assemble(cfg, jobs, results)
        prov = record(_params(cfg), cfg["search_seed"], stage="search", key=key)
        files = [RESULT_FILE]
        for old in (root / DESIGNS_DIR).glob("*.yaml") if (root / DESIGNS_DIR).is_dir() else ():
            old.unlink()  # the designs of an earlier search with other parameters
        for k, rec in enumerate(obj["best"], start=1):
            name = f"{DESIGNS_DIR}/best_{k:02d}.yaml"
            d = _design_file(cfg, rec, k)
            rec["design_file"] = name
            text = hand_design.dump_design(d, header=f"{d.description}\nwritten by `handgrasp search` (its "
                                           "search.json has the same design as a record)")
            write_result(root / name, text.encode(), prov)
            files.append(name)
        write_json(root / RESULT_FILE, obj, prov)
        cache.write_manifest(root, inp, files)
        ckpt.clear()
        evals = sum(j["budget"] for j in todo)
        timing = {"seconds": round(seconds, 3), "workers": None if scheduler not in (None, "local") else workers,
                  "scheduler": scheduler or ("local" if workers > 1 else None),
                  "tasks_run": len(todo), "evaluations_run": evals, "resumed": resumed, "key": key[:16],
                  "evaluations_per_second": round(evals / seconds, 2) if seconds > 0 else None}
        atomic_write_bytes(root / "timings.json", (json.dumps(timing, indent=1, sort_keys=True) + "\n").encode())
        say(f"search: done in {seconds:.1f} s ({evals} evaluations, key {key[:8]}…)")
    return root


def load_search(scenario: Any = "paper", out: Path | str | None = None, **run_kwargs: Any) -> dict[str, Any]:
    """``search.json`` of a scenario, running the search first if it is not cached (see :func:`run_search`)."""
    run_kwargs.setdefault("log", None)
    root = run_search(scenario, out=out, **run_kwargs)
    return read_json(root / RESULT_FILE)[0]


def search_timings(scenario: Any = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """Wall time, workers and evaluation rate of the last computation of the search (``timings.json``)."""
    try:
        return json.loads((search_dir(scenario, out) / "timings.json").read_text())
    except (OSError, ValueError):
        return {}


def search_provenance(scenario: Any = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """Provenance of ``search.json`` (params hash, seed, key), for figure stamps."""
    root = search_dir(scenario, out)
    man, meta = read_json(root / cache.MANIFEST)
    return {"stage": "search", "stage_key": man["key"][:16], "results_params_hash": meta["provenance"]["params_hash"],
            "seed": man["inputs"]["seed"]}
