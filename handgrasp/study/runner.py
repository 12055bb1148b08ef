"""Running the study: cache status, one study per folder, stages in order, atomic outputs.

:func:`run_study` takes a scenario (``"paper"``, ``"quick"``, a parameter file, a mapping or a
:class:`handgrasp.config.Scenario`), checks every stage's cache, recomputes what is stale (from its
checkpoints when interrupted), checks each stage's outputs against its parameters
(:func:`handgrasp.study.schema.check_outputs`) and writes them atomically with a manifest. Results
live in ``results/<scenario name>/<stage>/`` (``HANDGRASP_RESULTS`` or ``out=`` move the root).

One study per folder: the results folder is locked (``<folder>/.lock``, an ``flock``) while a study
runs in it; a second study on the same folder refuses at once with ``another study (pid N) is using
DIR`` (:class:`StudyBusyError`), or waits for it with ``wait=True``.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .. import cache, config
from ..errors import ParameterError, ResultsFileError, StudyBusyError
from ..executor import Started, check_scheduler, default_workers, map_ordered, start_ordered
from ..paths import RESULTS_DIR
from ..provenance import record
from ..storage import atomic_write_bytes, ensure_writable_dir, read_json, read_table, write_json, write_table
from . import chains
from .schema import OUTPUTS, STAGES, UPSTREAM, check_outputs, stage_params
from .stages import LOCKSTEP_STAGES, RUNNERS, SEED_STAGES, Lockstep, StageContext

__all__ = ["run_study", "load_stage", "stage_dir", "timings", "stage_provenance", "results_root", "scenario_of",
           "read_outputs", "band_scenario", "StudyLock"]


def scenario_of(source: Any) -> config.Scenario:
    """The validated scenario of a study argument (name, path, mapping or Scenario)."""
    scen = config.load(source)
    if scen["n_designs"] > scen["n_top"] ** 2:
        raise ParameterError(f"n_designs={scen['n_designs']} exceeds the n_top² = {scen['n_top'] ** 2} crossed designs")
    if scen["convergence_design"] >= scen["n_designs"]:
        raise ParameterError(f"convergence_design={scen['convergence_design']} must be < n_designs={scen['n_designs']}")
    return scen


def results_root(source: Any = "paper", out: Path | str | None = None) -> Path:
    """The results folder of a scenario: ``out``, else ``results/<scenario name>``."""
    return Path(out) if out is not None else RESULTS_DIR / scenario_of(source).name


def stage_dir(stage: str, source: Any = "paper", out: Path | str | None = None) -> Path:
    """The folder of one stage's results."""
    return results_root(source, out) / stage


class StudyLock:
    """Exclusive lock of a results folder while a study runs in it (``<folder>/.lock``).

    Parameters
    ----------
    root : Path
        The results folder (created if needed).
    wait : bool
        Block until the other study has finished instead of refusing.
    """

    def __init__(self, root: Path, wait: bool = False):
        self.root = Path(root)
        self.wait = wait
        self.fd: int | None = None

    def __enter__(self) -> StudyLock:
        path = self.root / ".lock"
        self.fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            try:
                pid = os.read(self.fd, 32).decode().strip() or "unknown"
            finally:
                os.close(self.fd)
                self.fd = None
            raise StudyBusyError(f"another study (pid {pid}) is using {self.root}; wait for it to finish, "
                                 "or use another --out folder") from None
        os.ftruncate(self.fd, 0)
        os.write(self.fd, str(os.getpid()).encode())
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.fd is not None:
            os.ftruncate(self.fd, 0)
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


def _write_outputs(sdir: Path, stage: str, outputs: Mapping[str, Any], prov: Mapping[str, Any]) -> list[str]:
    files = []
    for name, fname in OUTPUTS[stage].items():
        obj = outputs[name]
        if fname.endswith(".csv"):
            write_table(sdir / fname, obj, prov)
        else:
            write_json(sdir / fname, obj, prov)
        files.append(fname)
    return files


def read_outputs(sdir: Path, stage: str, cfg: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A stage's outputs: DataFrames for ``.csv``, objects for ``.json``.

    Checked for shape when ``cfg`` is given (:func:`handgrasp.study.schema.check_outputs`).
    """
    out = {}
    for name, fname in OUTPUTS[stage].items():
        out[name] = read_table(sdir / fname)[0] if fname.endswith(".csv") else read_json(sdir / fname)[0]
    if cfg is not None:
        check_outputs(stage, out, cfg)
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


#: Data files only the summary (and the band's summaries) read: the papers' claims and digitised
#: figures (not Table 1, which the robot fingers use).
_SUMMARY_ONLY_DATA = ("paper_claims", "paper_fig6", "paper_fig9_tensions", "paper_routings",
                      "jmd2014_fig3_base_matrices")


def _stage_sources(stage: str) -> dict[str, str]:
    if stage != "bands":
        return cache.code_sources(RUNNERS[stage])
    # the band reruns the study's own stages: their code is its code
    out: dict[str, str] = {}
    for s in ("bands", *SEED_STAGES):
        out.update(cache.code_sources(RUNNERS[s]))
    out.update(cache.code_sources(_band_job))
    return dict(sorted(out.items()))


#: Data files no stage reads (a reading of a figure for the book and the presets built from it).
_NO_STAGE_DATA = ("fig2_posture",)


def _stage_inputs(stage: str, cfg: Mapping[str, Any], keys: Mapping[str, str], data: Mapping[str, str],
                  lockstep: Sequence[int] | None = None) -> dict:
    # what the papers print (claims, digitised figures) only feeds the summary: editing it must not
    # rerun the MCMC
    sdata = {k: h for k, h in data.items() if not k.startswith(_NO_STAGE_DATA)
             and (stage in ("summary", "bands") or not k.startswith(_SUMMARY_ONLY_DATA))}
    params = stage_params(cfg, stage)
    if lockstep is not None and stage in LOCKSTEP_STAGES:
        # the chains of a band's lockstep group share their batches: the group fixes their last bits
        params["lockstep_seeds"] = [int(t) for t in lockstep]
    return cache.inputs(stage, params, cfg["seed"], {u: keys[u] for u in UPSTREAM[stage]}, _stage_sources(stage),
                        sdata)


def _lockstep_of(stage: str, inp: Mapping[str, Any], cfg: Mapping[str, Any], group: Mapping[str, Any] | None,
                 log: Callable[[str], None]) -> Lockstep | None:
    """The lockstep group of a band seed's chain stage: its seeds, their upstream outputs, its checkpoints.

    The group's key is the stage's inputs with every seed's upstream keys (read from the seeds'
    folders, whose upstream stages the band ran first): the same for every seed of the group.
    """
    if group is None or stage not in LOCKSTEP_STAGES:
        return None
    roots = {int(t): Path(r) for t, r in group["roots"].items()}

    def upstream_keys(seed: int) -> dict[str, str]:
        return {u: read_json(roots[seed] / u / cache.MANIFEST)[0]["key"] for u in UPSTREAM[stage]}

    key = cache.stage_key({**inp, "seed": None, "upstream": {str(t): upstream_keys(t) for t in group["seeds"]}})
    return Lockstep([int(t) for t in group["seeds"]],
                    lambda seed: {u: read_outputs(roots[seed] / u, u, cfg) for u in UPSTREAM[stage]},
                    cache.Checkpoints(Path(group["dir"]) / stage, key, log=log))


def band_scenario(cfg: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """The scenario of one seed of the band: the same study with root seed ``seed``.

    It runs neither a band of its own nor the human SD draws (they do not depend on the root seed).
    """
    return {**cfg, "seed": int(seed), "band_seeds": 1, "human_sd_draws": 0}


#: Seeds of the band advanced as one lockstep group (their chains share each iteration's batch). Fixed,
#: never derived from the number of workers, so that no bit of the band depends on it; 5 fills two
#: workers with the paper's 9 band seeds (groups of 4 and 5).
BAND_LOCKSTEP = 5


def _band_job(job: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One job of the band: a seed's stages before its chains, or a lockstep group of seeds up to their summaries.

    ``job["seeds"]`` with one seed and ``job["group_dir"]`` None: that seed's Monte Carlo, crossover
    and human stages (a job of its own, so that the band's cores share this, the larger part of a
    seed's work, seed by seed). Otherwise a lockstep group, stage by stage, so that its chains advance
    together: every seed's stages before the chains (cached, or waited for while a seed's own job
    computes them), then each chain stage for the whole group (:class:`Lockstep`: the first seed
    computes all the group's chains in ``job["group_dir"]``, the others read theirs back), then every
    seed's summary. A group interrupted anywhere is completed from the same key material, so its
    results are those of an uninterrupted run.
    """
    seeds = [int(s) for s in job["seeds"]]
    roots = {s: Path(job["outs"][str(s)]) for s in seeds}
    group = {"seeds": seeds, "roots": roots, "dir": job["group_dir"]}

    def run(seed: int, stages: list[str]) -> Path:
        # wait: a seed's own job may still hold its folder
        return run_study(band_scenario(job["cfg"], seed), out=roots[seed], workers=1, progress=False, stages=stages,
                         log=None, wait=True, lockstep=None if job["group_dir"] is None else group)

    if job["group_dir"] is None:
        run(seeds[0], list(_BEFORE_CHAINS))
        return []

    for s in seeds:
        run(s, list(_BEFORE_CHAINS))
    for stage in LOCKSTEP_STAGES:
        for s in seeds:
            run(s, [stage])
    out = []
    for s in seeds:
        summ = read_outputs(run(s, ["summary"]) / "summary", "summary")["summary"]
        out.append({"seed": s, "numbers": summ["numbers"]})
    # every seed's chain stages are written: the group's checkpoints are not needed any more
    shutil.rmtree(job["group_dir"], ignore_errors=True)
    return out


#: The order stages run in: :data:`STAGES` with the bands stage, which only collects the band's seed
#: studies (started beside the others, :func:`_band_beside`), after every stage that does not need it,
#: so that the diagnostics too run while the seeds do.
RUN_ORDER = tuple(s for s in STAGES if s not in ("bands", "summary", "diagnostics")) + ("diagnostics", "bands",
                                                                                         "summary")


def _results_tree(root: Path) -> Path | None:
    """The results tree whose stages a study in ``root`` may copy: the results folder if ``root`` is in it."""
    tree = RESULTS_DIR.resolve()
    try:
        Path(root).resolve().relative_to(tree)
    except ValueError:
        return None
    return tree


def _copy_of(tree: Path, key: str, inp: Mapping[str, Any], sdir: Path, stage: str, cfg: Mapping[str, Any]
             ) -> tuple[dict[str, Any], Path] | None:
    """The stage's outputs copied from another folder of ``tree`` that holds its key, and that folder.

    None when no other folder holds it.

    The copy is checked as a cached stage is (manifest, checksums, shapes); one that fails is not used.
    """
    src = cache.indexed_stage(tree, key, inp)
    if src is None or src.resolve() == Path(sdir).resolve():
        return None
    cache.copy_stage(src, sdir)
    if not cache.status(sdir, inp)[0]:
        return None
    try:
        return read_outputs(sdir, stage, cfg), src
    except ResultsFileError:
        return None


#: A band seed's stages before its chains (its own job; they do not depend on the lockstep group).
_BEFORE_CHAINS = tuple(s for s in SEED_STAGES if s not in LOCKSTEP_STAGES and s != "summary")


def _band_jobs(root: Path, cfg: Mapping[str, Any], seeds: Sequence[int]) -> list[dict[str, Any]]:
    """The band's jobs for :func:`_band_job`: each seed's stages before its chains, then the lockstep groups.

    The groups hold :data:`BAND_LOCKSTEP` seeds at most; a pool takes the jobs in this order, so the
    seeds' Monte Carlo stages are shared out one by one before the groups start.
    """
    folder = root / "bands" / "seeds"
    alone = [{"cfg": dict(cfg), "seeds": [int(s)], "outs": {str(s): str(folder / f"seed{s}")}, "group_dir": None}
             for s in seeds]
    return alone + [{"cfg": dict(cfg), "seeds": [int(s) for s in g],
                     "outs": {str(s): str(folder / f"seed{s}") for s in g},
                     "group_dir": str(folder / f"lockstep{g[0]}+{len(g)}")}
                    for g in chains.lockstep_groups(list(seeds), size=BAND_LOCKSTEP)]


def _band_seeds(cfg: Mapping[str, Any]) -> list[int]:
    return [cfg["seed"] + k for k in range(1, cfg["band_seeds"])]


def _seed_runner(root: Path, cfg: Mapping[str, Any], workers: int, progress: bool, scheduler: str | None,
                 started: Started | None = None) -> Callable[[list[int]], list[dict[str, Any]]]:
    """``run_seeds`` of the bands stage: one study per seed, the lockstep groups of seeds in parallel (one worker each).

    ``started``: the band's jobs already running (:func:`_band_beside`), whose results are taken.
    """
    def run_seeds(seeds: list[int]) -> list[dict[str, Any]]:
        jobs = _band_jobs(root, cfg, seeds)
        if started is not None and started.jobs == jobs:
            with tqdm(total=len(jobs), desc="bands", disable=not progress, leave=False, file=sys.stderr) as bar:
                groups = started.results(bar=bar)
        else:
            groups = map_ordered(_band_job, jobs, workers=workers, progress=progress, desc="bands",
                                 scheduler=scheduler)
        return [r for g in groups for r in g]
    return run_seeds


@contextmanager
def _band_beside(root: Path, cfg: Mapping[str, Any], wanted: set[str], forced: set[str], data: Mapping[str, str],
                 workers: int, scheduler: str | None, say: Callable[[str], None]) -> Iterator[Started | None]:
    """Start the band's seed studies at once, beside the root seed's stages, when the band is to be computed.

    The seeds' studies need nothing of the root seed's (the bands stage has no upstream), so they
    run in a pool of their own while the root's stages use theirs, and the cores are not left idle
    while a stage has fewer jobs than workers. Only on a local process pool with ``workers > 1``
    (otherwise, and when the band is cached, the bands stage runs its seeds itself, in its turn).
    The seeds' jobs are stopped if the study ends before their results are taken.
    """
    seeds = _band_seeds(cfg)
    started = None
    if "bands" in wanted and seeds and scheduler is None and workers > 1:
        fresh, _ = cache.status(root / "bands", _stage_inputs("bands", cfg, {}, data))
        if not fresh or "bands" in forced:
            say(f"bands: {len(seeds)} seed studies started beside the other stages")
            started = start_ordered(_band_job, _band_jobs(root, cfg, seeds), workers=workers)
    try:
        yield started
    finally:
        if started is not None:
            started.cancel()


def run_study(scenario: Any = "paper", out: Path | str | None = None, workers: int | None = None,
              progress: bool | None = None, stages: Sequence[str] | None = None, force: bool | Sequence[str] = False,
              log: Callable[[str], None] | None = print, wait: bool = False, scheduler: str | None = None,
              lockstep: Mapping[str, Any] | None = None) -> Path:
    """Run the (cached, resumable) study and return its results folder.

    Parameters
    ----------
    scenario : str, path, mapping or Scenario
        ``"paper"`` (default), ``"quick"``, ``"test"``, a parameter file, a mapping of parameter
        values (completed from the paper's scenario) or a :class:`handgrasp.config.Scenario`.
    out : path, optional
        Results folder (default ``results/<scenario name>/``).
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
    wait : bool
        If another study is using the folder, wait for it instead of raising :class:`StudyBusyError`.
    scheduler : str, optional
        Run the independent jobs on Dask: ``"local"`` (a local cluster of ``workers`` processes) or
        the address of a scheduler whose workers see the results folder. Results do not depend on it.
    lockstep : mapping, optional
        The band's lockstep group this seed study belongs to (:func:`_band_job`): ``{"seeds": [...],
        "roots": {seed: folder}, "dir": the group's checkpoint folder}``. Its seeds enter the keys of
        the chain stages, whose chains are computed with the whole group's.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        A bad scenario, stage name or worker count (before any work).
    StudyBusyError
        Another study is using the results folder.
    OSError
        The results folder cannot be created or written (checked before any work).
    """
    cfg = dict(scenario_of(scenario))
    root = results_root(scenario, out)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ParameterError(f"workers={workers} is not allowed: expected an integer ≥ 1")
    progress = sys.stderr.isatty() if progress is None else bool(progress)
    scheduler = check_scheduler(scheduler)
    say = log or (lambda s: None)
    wanted = _closure(stages if stages is not None else STAGES)
    forced = set(STAGES) if force is True else set(force or ())
    ensure_writable_dir(root)
    tree = _results_tree(root)
    data = cache.data_hashes()
    with StudyLock(root, wait=wait), _band_beside(root, cfg, wanted, forced, data, workers, scheduler, say) as band:
        keys: dict[str, str] = {}
        results: dict[str, Any] = {}
        tpath = root / "timings.json"
        try:
            timing = json.loads(tpath.read_text())
        except (OSError, ValueError):
            timing = {}

        def note_time(stage: str, seconds: float, **flags: bool) -> None:
            timing[stage] = {"seconds": round(seconds, 3), "workers": workers, "key": keys[stage][:16], **flags}
            atomic_write_bytes(tpath, (json.dumps(timing, indent=1, sort_keys=True) + "\n").encode())

        for stage in RUN_ORDER:
            if stage not in wanted:
                continue
            inp = _stage_inputs(stage, cfg, keys, data, None if lockstep is None else lockstep["seeds"])
            key = keys[stage] = cache.stage_key(inp)
            sdir = root / stage
            fresh, why = cache.status(sdir, inp)
            if fresh and stage not in forced:
                try:
                    results[stage] = read_outputs(sdir, stage, cfg)
                except ResultsFileError as exc:
                    fresh, why = False, f"results file of the wrong shape: {exc}"
                else:
                    say(f"{stage}: {why}")
                    if tree is not None and not (tree / cache.KEY_INDEX / key).exists():
                        cache.index_stage(tree, key, sdir)
                    left = cache.Checkpoints(sdir, key)
                    if left.root.exists():  # a kill between the stage's manifest and their removal
                        left.clear()
                    continue
            why = "forced (--force)" if fresh else why
            if stage not in forced and stage != "bands" and tree is not None:
                t0 = time.perf_counter()
                copied = _copy_of(tree, key, inp, sdir, stage, cfg)
                if copied is not None:
                    results[stage], src = copied
                    cache.Checkpoints(sdir, key).clear()  # an interrupted computation's, now not needed
                    note_time(stage, time.perf_counter() - t0, resumed=False, beside_other_stages=False, copied=True)
                    say(f"{stage}: copied from {src.relative_to(tree)} (the same key {key[:8]}…)")
                    continue
            ckpt = cache.Checkpoints(sdir, key, log=say)
            resumed = ckpt.dir.exists() and any(ckpt.dir.iterdir())
            last = timing.get(stage, {}).get("seconds") if isinstance(timing.get(stage), dict) else None
            say(f"{stage}: {'computing' if why == 'no results yet' else 'recomputing: ' + why}"
                f"{' (resuming from checkpoints)' if resumed else ''}"
                f"{f' (last time {last:.0f} s)' if isinstance(last, (int, float)) else ''}")
            # a kill during an atomic write can leave its temporary file behind: never part of the results
            for tmp in sdir.glob(".*.tmp") if sdir.is_dir() else ():
                tmp.unlink(missing_ok=True)
            up = {u: results[u] if u in results else read_outputs(root / u, u, cfg) for u in UPSTREAM[stage]}
            t0 = time.perf_counter()
            outputs = RUNNERS[stage](StageContext(cfg, up, ckpt, workers, progress, say,
                                                  run_seeds=_seed_runner(root, cfg, workers, progress, scheduler, band),
                                                  scheduler=scheduler,
                                                  lockstep=_lockstep_of(stage, inp, cfg, lockstep, say)))
            # the band beside the other stages: its time since its seeds started (shared with those stages)
            start = band.started_at if stage == "bands" and band is not None else t0
            seconds = time.perf_counter() - start
            check_outputs(stage, outputs, cfg)
            prov = record(stage_params(cfg, stage), cfg["seed"], stage=stage, key=key)
            files = _write_outputs(sdir, stage, outputs, prov)
            cache.write_manifest(sdir, inp, files)
            if tree is not None:
                cache.index_stage(tree, key, sdir)
            ckpt.clear()
            results[stage] = read_outputs(sdir, stage, cfg)
            note_time(stage, seconds, resumed=resumed, beside_other_stages=start != t0, copied=False)
            say(f"{stage}: done in {seconds:.1f} s (key {key[:8]}…)")
    return root


def _computing_lines(line: str) -> None:
    """The study's lines of work done, on stderr; a cached stage says nothing (a reader of cached results is silent)."""
    if ": cached (key" not in line:
        print(line, file=sys.stderr, flush=True)


def load_stage(stage: str, scenario: Any = "paper", out: Path | str | None = None, **run_kwargs: Any) -> Any:
    """A stage's results, running it (and its upstream stages) first if not cached.

    ``run_kwargs`` go to :func:`run_study`; by default the lines of the stages it computes go to
    stderr as they happen (``montecarlo: computing``, ``montecarlo: done in 5.2 s``; a notebook rerun
    with new parameters shows them under its cell), and cached stages say nothing.

    Returns
    -------
    DataFrame for ``"montecarlo"`` (one row per design); otherwise a dict of the stage's
    outputs (DataFrames for ``.csv`` files, plain objects for ``.json`` files).
    """
    if stage not in STAGES:
        raise ParameterError(f"stage {stage!r} is not allowed: expected one of {', '.join(STAGES)}")
    # a reader (a notebook rerun with new parameters) shows what it computes, as it goes, on stderr
    run_kwargs.setdefault("log", _computing_lines)
    # a reader (a notebook, while others run beside it) waits for a study another process is running
    run_kwargs.setdefault("wait", True)
    root = run_study(scenario, out=out, stages=[stage], **run_kwargs)
    res = read_outputs(root / stage, stage, dict(scenario_of(scenario)))
    return res["designs"] if stage == "montecarlo" else res


def timings(scenario: Any = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """Per-stage wall times of the last computation of each stage (``timings.json``)."""
    try:
        return json.loads((results_root(scenario, out) / "timings.json").read_text())
    except (OSError, ValueError):
        return {}


def stage_provenance(stage: str, scenario: Any = "paper", out: Path | str | None = None) -> dict[str, Any]:
    """Provenance of a stage's results (params hash, seed, key), for figure stamps."""
    man, meta = read_json(stage_dir(stage, scenario, out) / cache.MANIFEST)
    return {"stage": stage, "stage_key": man["key"][:16], "results_params_hash": meta["provenance"]["params_hash"],
            "seed": man["inputs"]["seed"]}
