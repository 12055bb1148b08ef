"""The staged study: caching with reasons, corruption and shape checks, interrupt/resume at known
points, one study per folder, operating-system errors, signals, worker independence.

Runs the tiny ``test`` scenario (``params/test.yaml``, a few seconds per full study) into
temporary folders.
"""

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from handgrasp import cache, config, faults, study
from handgrasp.errors import HandgraspError, ParameterError, ResultsFileError, StudyBusyError
from handgrasp.paths import ROOT
from handgrasp.storage import read_table
from handgrasp.study import chains
from handgrasp.study.stages import RUNNERS

TEST = config.load("test")
# long enough that a stop lands inside step 1, with mid-chain checkpoints
SLOW = TEST.replace(n_iter_centres=24, checkpoint_every=4)

pytestmark = pytest.mark.slow


def files(root: Path) -> dict[str, bytes]:
    """Every results data file, byte for byte, plus the checksum recorded in its sidecar.

    Left out: ``timings.json`` (wall times) and the provenance/manifest records, which name the
    git commit and the library source hashes: other engineers may commit while the test runs.
    """
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if not p.is_file() or p.name in ("timings.json", ".lock") or p.name.startswith("manifest.json"):
            continue
        if p.name.endswith(".meta.json"):
            meta = json.loads(p.read_text())
            out[rel] = (meta["sha256"], meta["bytes"])
        else:
            out[rel] = p.read_bytes()
    return out


def run(cfg, out, workers=1, **kw):
    lines = []
    study.run_study(cfg, out=out, workers=workers, progress=False, log=lines.append, **kw)
    return lines


@pytest.fixture(scope="module", autouse=True)
def frozen_sources():
    """Other engineers edit the package while tests run: pin each stage's code hashes for this module."""
    from handgrasp.study import runner
    snap = {f: cache.code_sources(f) for f in (*RUNNERS.values(), runner._band_job)}
    mp = pytest.MonkeyPatch()
    mp.setattr(cache, "code_sources", lambda fn: dict(snap[fn]))
    yield {**{s: snap[f] for s, f in RUNNERS.items()}, "_band_job": snap[runner._band_job]}
    mp.undo()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    lines = run(TEST, out, workers=1)
    return out, lines


def test_scenarios_validate():
    for name in ("paper", "quick", "test"):
        study.scenario_of(name)
    with pytest.raises(ParameterError, match="huge"):
        study.scenario_of("huge")
    with pytest.raises(ParameterError, match="sigma_tensions"):
        study.scenario_of(TEST.replace(sigma_tensions=0.9))
    with pytest.raises(ParameterError, match="n_designs"):
        study.scenario_of(TEST.replace(n_designs=10))
    paper = study.scenario_of("paper")
    assert (paper["n_per_class"], paper["n_top"], paper["n_designs"], paper["n_iter_centres"],
            paper["n_iter_tensions"], paper["n_random_starts"]) == (1000, 10, 10, 150, 150, 10)


def test_first_run_computes_then_everything_is_cached(reference):
    out, lines = reference
    assert [l.split(":")[0] for l in lines if "computing" in l] == list(study.runner.RUN_ORDER)
    again = run(TEST, out)
    assert all("cached (key" in l for l in again), again
    for s in study.STAGES:
        assert (out / s / "manifest.json").exists() and not (out / s / ".checkpoints").exists()
    outs = study.read_outputs(out / "summary", "summary")
    verdict = outs["summary"]["verdict"]
    assert verdict["claims_total"] == len(outs["table"]) == len(verdict["claims"]) > 20
    assert verdict["seeds"] == TEST["band_seeds"] == len(outs["summary"]["band_seeds"])
    mc = study.load_stage("montecarlo", TEST, out=out)
    assert isinstance(mc, pd.DataFrame) and len(mc) == 4 * TEST["n_per_class"]


def test_results_files_have_normal_permissions(reference):
    mode = stat.S_IMODE((reference[0] / "montecarlo" / "designs.csv").stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask


def test_changed_parameter_recomputes_only_downstream_with_reason(reference, tmp_path):
    out = tmp_path / "r"
    shutil.copytree(reference[0], out)
    lines = run(TEST.replace(sigma_tensions=0.03), out)
    by = {l.split(":")[0]: l for l in lines if "done in" not in l}
    for s in ("montecarlo", "crossover", "step1"):
        assert "cached" in by[s]
    assert "recomputing: parameters changed (sigma_tensions 0.02 → 0.03)" in by["step2"]
    assert "recomputing" in by["convergence"] and "recomputing" in by["summary"]
    assert "upstream changed (bands, convergence, step2)" in by["summary"]
    assert "recomputing: parameters changed (sigma_tensions 0.02 → 0.03)" in by["bands"]


def test_changing_the_templates_changes_the_key_and_the_results(reference, tmp_path):
    out = tmp_path / "spread"
    shutil.copytree(reference[0], out)
    lines = run(TEST.replace(terminations="spread"), out, stages=["montecarlo"])
    assert "recomputing: parameters changed (terminations" in lines[0], lines
    new = study.read_outputs(out / "montecarlo", "montecarlo")["designs"]
    old = study.read_outputs(reference[0] / "montecarlo", "montecarlo")["designs"]
    assert (new["class"] == old["class"]).all()
    # N+2 and N+3 have other templates under 'spread': other sign patterns; N+1 and 2N are shared
    for cls, same in (("N+1", True), ("N+2", False), ("N+3", False), ("2N", True)):
        a, b = new[new["class"] == cls], old[old["class"] == cls]
        assert (a["thumb_signs"].tolist() == b["thumb_signs"].tolist()) == same, cls
    k1 = cache.stage_key(study.runner._stage_inputs("routings", dict(TEST), {}, {}))
    k2 = cache.stage_key(study.runner._stage_inputs("routings", dict(TEST.replace(terminations="spread")), {}, {}))
    assert k1 != k2


def test_source_and_data_change_reasons(reference):
    out = reference[0] / "step1"
    man = cache.read_json(out / "manifest.json")[0]
    inp = dict(man["inputs"])
    assert cache.status(out, inp)[0]
    src = dict(inp["sources"])
    src["mcmc.py"] = "0" * 64
    fresh, why = cache.status(out, {**inp, "sources": src})
    assert not fresh and why == "library source changed (mcmc.py)"
    fresh, why = cache.status(out, {**inp, "data": {**inp["data"], "new.csv": "1"}})
    assert not fresh and why == "data changed (new.csv)"
    fresh, why = cache.status(out, {**inp, "seed": 1})
    assert not fresh and why.startswith("seed changed")


def test_corrupted_results_are_detected_and_recomputed(reference, tmp_path):
    out = tmp_path / "c"
    shutil.copytree(reference[0], out)
    chains = out / "step1" / "chains.csv"
    chains.write_bytes(chains.read_bytes()[:-40])  # truncated
    with pytest.raises(HandgraspError):
        study.read_outputs(out / "step1", "step1")
    lines = run(TEST, out)
    by = {l.split(":")[0]: l for l in lines if "done in" not in l}
    assert "recomputing: results file corrupted" in by["step1"] and "truncated or corrupted" in by["step1"]
    assert "cached" in by["step2"]  # same key upstream: the repaired step 1 is bit-identical
    assert files(out) == files(reference[0])
    # a corrupted manifest is reported the same way
    (out / "crossover" / "manifest.json").write_text("{}")
    by = {l.split(":")[0]: l for l in run(TEST, out) if "done in" not in l}
    assert "results file corrupted" in by["crossover"]
    assert files(out) == files(reference[0])


def test_a_table_of_the_wrong_shape_is_recomputed(reference, tmp_path):
    """A checksum-valid table with a class missing (what a concurrent writer once produced)."""
    out = tmp_path / "s"
    shutil.copytree(reference[0], out)
    from handgrasp.storage import read_table, write_table

    path = out / "montecarlo" / "designs.csv"
    df, meta = read_table(path)
    write_table(path, df[df["class"] != "N+2"], meta["provenance"])  # valid checksum, wrong shape
    with pytest.raises(ResultsFileError, match="rows; its parameters require"):
        study.read_outputs(out / "montecarlo", "montecarlo", dict(TEST))
    by = {l.split(":")[0]: l for l in run(TEST, out) if "done in" not in l}
    assert "wrong shape" in by["montecarlo"]
    assert files(out) == files(reference[0])


def test_stage_outputs_are_checked_before_the_manifest(reference):
    outs = study.read_outputs(reference[0] / "crossover", "crossover")
    study.check_outputs("crossover", outs, dict(TEST))
    with pytest.raises(ResultsFileError, match="selected.csv"):
        study.check_outputs("crossover", {**outs, "selected": outs["selected"].iloc[:1]}, dict(TEST))
    mc = study.read_outputs(reference[0] / "montecarlo", "montecarlo")
    dup = mc["designs"].copy()
    dup.loc[dup["class"] == "N+1", "class"] = "N+3"
    with pytest.raises(ResultsFileError, match="class N\\+1 has 0 designs"):
        study.check_outputs("montecarlo", {"designs": dup}, dict(TEST))


def test_a_checkpoint_that_vanishes_is_an_error(tmp_path):
    ck = cache.Checkpoints(tmp_path / "step1", "k" * 64)
    ck.save("a", {"x": 1})
    assert ck.require("a") == {"x": 1}
    ck.discard("a")
    with pytest.raises(ResultsFileError, match="vanished"):
        ck.require("a")
    with pytest.raises(ResultsFileError, match="vanished"):
        ck.require_table("class0")


def test_worker_count_does_not_change_results(reference, tmp_path):
    run(TEST, tmp_path / "w2", workers=2)
    assert files(tmp_path / "w2") == files(reference[0])


def test_a_stage_is_copied_not_recomputed_from_another_folder_of_the_tree(reference, tmp_path, monkeypatch):
    """Same key elsewhere in the results tree: copied byte for byte; corrupt or forced: computed."""
    from handgrasp.study import runner
    tree = tmp_path / "results"
    monkeypatch.setattr(runner, "RESULTS_DIR", tree)
    run(TEST, tree / "a")
    assert files(tree / "a") == files(reference[0])  # indexing its stages changes no result
    longer = TEST.replace(n_iter_tensions=TEST["n_iter_tensions"] + 2)  # step 2 onwards differs
    lines = run(longer, tree / "b")
    copied = sorted(line.split(":")[0] for line in lines if "copied from" in line)
    assert copied == ["crossover", "human", "montecarlo", "routings", "step1"], lines
    assert "montecarlo: copied from a/montecarlo (the same key" in " ".join(lines)
    for s in copied:
        assert files(tree / "b" / s) == files(tree / "a" / s)
    alone = tmp_path / "alone"  # outside the tree: every stage computed
    assert not any("copied" in line for line in run(longer, alone))
    assert files(tree / "b") == files(alone)
    # a source whose file no longer matches its checksum is not copied
    (tree / "a" / "human" / "human.json").write_text("{}")
    lines = run(longer, tree / "c")
    assert any(line.startswith("human: computing") for line in lines), lines
    assert files(tree / "c" / "human") == files(alone / "human")
    # a forced stage is computed
    lines = run(longer, tree / "d", force=["montecarlo"])
    assert "montecarlo: computing" in lines and "crossover: copied" in " ".join(lines), lines
    # another grasp model: the draws need no geometry and are shared, the Monte Carlo's scores are not
    lines = run(TEST.replace(mu=0.6), tree / "e", stages=["montecarlo"])
    assert lines[0].startswith("routings: copied from") and "montecarlo: computing" in lines, lines
    assert files(tree / "e" / "routings") == files(tree / "a" / "routings")


def test_stages_run_after_what_they_need():
    from handgrasp.study.runner import RUN_ORDER
    assert sorted(RUN_ORDER) == sorted(study.STAGES)
    for n, stage in enumerate(RUN_ORDER):
        assert set(study.UPSTREAM[stage]) <= set(RUN_ORDER[:n]), stage
    # the band is collected after the diagnostics, which do not need it, so they run beside its seeds
    assert RUN_ORDER.index("diagnostics") < RUN_ORDER.index("bands")


def test_the_band_runs_beside_the_root_seeds_stages(reference, tmp_path):
    """With workers > 1 the band's seed studies start first, beside the root's stages: the same files."""
    lines = run(TEST, tmp_path / "beside", workers=2)
    started = [n for n, line in enumerate(lines) if "started beside the other stages" in line]
    first = next(n for n, line in enumerate(lines) if line.startswith("montecarlo: "))
    assert started and started[0] < first, lines
    assert files(tmp_path / "beside") == files(reference[0])
    # one worker: the band in its turn, as before
    assert not any("started beside" in line for line in reference[1])


#: Three band seeds: one lockstep group (the band's groups hold up to runner.BAND_LOCKSTEP seeds).
BANDED = TEST.replace(band_seeds=4)


def _same_numbers(a: Path, b: Path, rtol: float = 1e-12) -> int:
    """Two results folders hold the same data files with identical text, integer and boolean values
    (signs, designs, accepted steps, flags) and floats equal to ``rtol``; returns the files compared."""
    def data(root: Path) -> list[str]:
        return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()
                      and p.suffix in (".csv", ".json") and not p.name.endswith(".meta.json")
                      and p.name not in ("timings.json", "manifest.json"))

    names = data(a)
    assert names == data(b)

    def same(x, y, where):
        if isinstance(x, float) or isinstance(y, float):
            assert isinstance(x, (int, float)) and isinstance(y, (int, float)), where
            assert x == y or abs(x - y) <= rtol * max(abs(x), abs(y)), (where, x, y)
        elif isinstance(x, dict):
            assert isinstance(y, dict) and x.keys() == y.keys(), where
            for k in x:
                same(x[k], y[k], f"{where}.{k}")
        elif isinstance(x, list):
            assert isinstance(y, list) and len(x) == len(y), where
            for n, (u, v) in enumerate(zip(x, y)):
                same(u, v, f"{where}[{n}]")
        else:
            assert x == y, (where, x, y)

    for name in names:
        if name.endswith(".csv"):
            x, y = read_table(a / name)[0], read_table(b / name)[0]
            assert list(x.columns) == list(y.columns) and len(x) == len(y), name
            for c in x.columns:
                if pd.api.types.is_float_dtype(x[c]):
                    np.testing.assert_allclose(y[c].to_numpy(float), x[c].to_numpy(float), rtol=rtol, atol=0,
                                               err_msg=f"{name}:{c}")
                else:
                    assert x[c].tolist() == y[c].tolist(), f"{name}:{c}"
        else:
            same(json.loads((a / name).read_text()), json.loads((b / name).read_text()), name)
    return len(names)


@pytest.fixture(scope="module")
def banded(tmp_path_factory):
    out = tmp_path_factory.mktemp("banded")
    run(BANDED, out, workers=2)
    return out


def test_the_bands_lockstep_group_gives_each_seeds_own_study(banded, tmp_path):
    """The band's seeds advance as one lockstep group, yet each seed's study is the same seed's study run
    alone (the independent path): identical discrete outcomes, numbers equal to 1e-12. Its chain stages
    have keys of their own (the group fixes their last bits), its Monte Carlo and crossover do not."""
    from handgrasp.study.runner import band_scenario
    seeds = [BANDED["seed"] + k for k in range(1, BANDED["band_seeds"])]
    assert sorted(p.name for p in (banded / "bands" / "seeds").iterdir()) == [f"seed{s}" for s in seeds]
    for s in seeds:
        mine, alone = banded / "bands" / "seeds" / f"seed{s}", tmp_path / f"alone{s}"
        run(band_scenario(BANDED, s), alone, stages=["summary"])
        assert _same_numbers(mine, alone) >= 12
        key = {stage: (json.loads((mine / stage / "manifest.json").read_text())["key"],
                       json.loads((alone / stage / "manifest.json").read_text())["key"]) for stage in study.STAGES
               if (alone / stage).exists()}
        assert {stage for stage, (k, k1) in key.items() if k != k1} == {"step1", "step2", "convergence", "summary"}


def test_a_half_written_lockstep_group_is_completed_with_the_same_bits(banded, tmp_path):
    """One seed's chain stages lost (a kill between two seeds' writes, or a deleted folder): the band
    forms the whole group again, so that seed's chains share the batches they shared the first time."""
    part = tmp_path / "part"
    shutil.copytree(banded, part)
    seed = BANDED["seed"] + 2
    for stage in ("step2", "convergence", "summary"):
        shutil.rmtree(part / "bands" / "seeds" / f"seed{seed}" / stage)
    (part / "bands" / "manifest.json").unlink()  # the band's collected numbers are computed again
    lines = run(BANDED, part, workers=1)
    assert any(line.startswith("bands: computing") for line in lines), lines
    assert files(part) == files(banded)


def test_a_failing_stage_stops_the_band_beside_it(tmp_path, monkeypatch):
    from handgrasp.study import runner
    here, crossover = os.getpid(), runner.RUNNERS["crossover"]

    def boom(ctx):
        if os.getpid() == here:  # the root seed's crossover only, not the band's (forked) seeds
            raise RuntimeError("crossover failed")
        time.sleep(120)  # a band seed that would keep its worker busy
        return crossover(ctx)

    monkeypatch.setitem(runner.RUNNERS, "crossover", boom)
    frozen = cache.code_sources
    monkeypatch.setattr(cache, "code_sources", lambda fn: frozen(crossover if fn is boom else fn))
    with pytest.raises(RuntimeError, match="crossover failed"):
        run(TEST, tmp_path / "fail", workers=2)
    wait_for(lambda: not _descendants(here), "the band's workers to stop", timeout=30)


def test_stage_keys_follow_the_code_each_stage_runs(frozen_sources):
    """Editing the CLI, plotting or the book never reruns a stage; editing mcmc.py reruns the chains only."""
    for stage, srcs in frozen_sources.items():
        assert not any(k.startswith(("cli.py", "plotting/", "book/", "config.py")) for k in srcs), stage
        # the page studies never rerun the chains (the human SD draws live there, hence human/bands)
        if stage not in ("human", "bands", "_band_job"):
            assert "assumptions.py" not in srcs, stage
    assert "mcmc.py" not in frozen_sources["montecarlo"] and "mcmc.py" in frozen_sources["step1"]
    assert "montecarlo.py" in frozen_sources["montecarlo"] and "montecarlo.py" not in frozen_sources["step2"]
    assert "summary.py" in frozen_sources["summary"] and "summary.py" not in frozen_sources["step1"]
    text = (ROOT / "handgrasp" / "mcmc.py").read_text()
    assert cache.source_hash(text) == cache.source_hash(text.replace('"""Greedy', '"""Edited docs. Greedy', 1)
                                                         + "\n# a comment\n")
    # a code change is a change (a new statement; the docstring and comment edits above are not)
    assert cache.source_hash(text) != cache.source_hash(text + "\nMIN_GAIN_FLOOR = 2e-9\n")


# ----------------------------------------------------------------------------------------------
# processes: stops at known points, concurrent studies, OS errors, signals

CHILD = (
    "import sys, json; from handgrasp import cache, config, study; from handgrasp.study.stages import RUNNERS; "
    "from handgrasp.study import runner; snap = json.loads(sys.argv[4]); "
    "by = {**{f: snap[s] for s, f in RUNNERS.items()}, runner._band_job: snap['_band_job']}; "
    "cache.code_sources = lambda fn: dict(by[fn]); "
    "study.run_study(config.load(json.loads(sys.argv[1])), out=sys.argv[2], workers=int(sys.argv[3]), progress=False)"
)


def wait_for(predicate, what: str, timeout: float = 300.0) -> None:
    """Wait for an event (a file the study writes at a known point); the timeout only guards a hang."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what}")
        time.sleep(0.01)


def _child(cfg, out, workers, frozen, env=None):
    snap = json.dumps(frozen)
    return subprocess.Popen([sys.executable, "-c", CHILD, json.dumps(dict(cfg)), str(out), str(workers), snap],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            env={**os.environ, **(env or {})})


@pytest.mark.parametrize("sig,workers,where,name", [
    ("SIGKILL", 1, "step1", "*.partial"),      # mid-chain: resumes from the saved RNG state
    ("SIGINT", 2, "convergence", "*.partial"),  # Ctrl-C with worker processes
    ("SIGKILL", 2, "montecarlo", "class0"),     # between Monte Carlo classes
    ("SIGINT", 2, "band/step1", "*.partial"),   # Ctrl-C inside a band seed's study, beside the root's stages
])
def test_interrupted_study_resumes_bit_identically(tmp_path, frozen_sources, sig, workers, where, name):
    """The study is stopped right after a known checkpoint (handgrasp.faults), not "after a while"."""
    cfg = SLOW.replace(n_per_class=16) if where == "montecarlo" else SLOW
    ref = tmp_path / "ref"
    run(cfg, ref, workers=1)
    out = tmp_path / "int"
    proc = _child(cfg, out, workers, frozen_sources, env={faults.SIGNAL_ENV: f"{sig}@{where}/{name}"})
    _, err = proc.communicate(timeout=600)
    assert proc.returncode != 0, err.decode()[-2000:]
    band = where.startswith("band/")
    stage_dirs = list(out.glob(f"bands/seeds/*/{where[5:]}")) if band else [out / where]
    # stopped inside the stage, checkpoints kept
    assert any(any((d / ".checkpoints").rglob("*")) and not (d / "manifest.json").exists() for d in stage_dirs)
    lines = run(cfg, out, workers=workers)
    by = {l.split(":")[0]: l for l in lines if "done in" not in l}
    if where != "montecarlo" and not band:
        assert "cached" in by["montecarlo"]
    if not band:  # (a band seed's study resumes in its own folder, without a log line here)
        assert "(resuming from checkpoints)" in by[where]
    assert files(out) == files(ref)


def test_checkpoints_left_by_a_kill_after_the_manifest_are_removed(reference, tmp_path):
    """A kill between a stage's manifest and the removal of its checkpoints: the cached stage is read, the rest removed."""
    out = tmp_path / "left"
    shutil.copytree(reference[0], out)
    for stage in ("routings", "step1"):
        left = out / stage / ".checkpoints" / "0123456789abcdef"
        left.mkdir(parents=True)
        (left / "class0.csv").write_text("class,design\n")
    lines = run(TEST, out)
    assert all(": cached (key" in line for line in lines), lines
    assert files(out) == files(reference[0])


def test_two_studies_on_one_folder(tmp_path, frozen_sources, reference):
    """The second study refuses cleanly while the first runs; the first's results equal a single run."""
    out = tmp_path / "shared"
    release = tmp_path / "release"
    first = _child(TEST, out, 1, frozen_sources, env={faults.PAUSE_ENV: f"step1/*@{release}"})
    try:
        wait_for(lambda: Path(f"{release}.paused").exists() or first.poll() is not None, "the pause in step 1")
        assert Path(f"{release}.paused").exists(), first.stderr.read().decode()[-2000:]
        with pytest.raises(StudyBusyError, match=rf"another study \(pid {first.pid}\) is using {out}"):
            run(TEST, out)
        proc = subprocess.run([sys.executable, "-m", "handgrasp", "study", "--config", "test", "--out", str(out),
                               "--no-progress"], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
            f"error: another study (pid {first.pid}) is using {out}; wait for it to finish, or use another --out folder"]
    finally:
        release.write_text("go")
        _, err = first.communicate(timeout=600)
    assert first.returncode == 0, err.decode()[-2000:]
    assert files(out) == files(reference[0])
    run(TEST, out)  # the lock was released


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "handgrasp", *args], capture_output=True, text=True, timeout=300,
                          **kw)


def test_out_naming_a_file_is_one_line(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    proc = _cli("study", "--config", "test", "--out", str(f), "--no-progress")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"error: not a folder (it is an existing file): {f}"]


def test_read_only_folder_is_one_line(tmp_path):
    """A folder nobody may write to. Root ignores permission bits, so as root the folder is one of
    sysfs (``/sys``), which the kernel keeps read-only for every user."""
    if os.geteuid() == 0:
        ro = Path("/sys")
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
    proc = _cli("study", "--config", "test", "--out", str(ro / "handgrasp-x"), "--no-progress")
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert str(ro / "handgrasp-x") in lines[0]


def test_unwritable_folder_is_one_line(tmp_path):
    """Also as root: a folder on a read-only bind is simulated by a path below a regular file."""
    f = tmp_path / "afile"
    f.write_text("x")
    proc = _cli("study", "--config", "test", "--out", str(f / "sub"), "--no-progress")
    assert proc.returncode == 2 and proc.stderr.startswith("error: ") and len(proc.stderr.strip().splitlines()) == 1


def test_the_cli_runs_the_named_scenario(tmp_path):
    """``--config test`` is the test scenario (its sizes), not the paper's."""
    proc = _cli("study", "--config", "test", "--out", str(tmp_path / "t"), "--no-progress", "--workers", "1",
                "--stages", "montecarlo")
    assert proc.returncode == 0, proc.stderr
    designs, _ = read_table(tmp_path / "t" / "montecarlo" / "designs.csv")
    assert len(designs) == len(config.CLASSES) * config.load("test")["n_per_class"]
    both = _cli("study", "--config", "test", "-f", "params/quick.yaml", "--out", str(tmp_path / "u"))
    assert both.returncode == 2 and "not both" in both.stderr


def test_a_full_disk_during_the_study_is_one_line(tmp_path):
    """A file-size limit makes writes fail with EFBIG mid-study, like a full disk does with ENOSPC."""
    import resource

    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    proc = _cli("study", "--config", "test", "--out", str(tmp_path / "full"), "--no-progress", "--workers", "1",
                preexec_fn=limit)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: File too large"), proc.stderr


def test_output_into_a_closed_pipe_is_quiet():
    p = subprocess.Popen([sys.executable, "-m", "handgrasp", "params"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.close()  # like `| head -0`
    err = p.stderr.read().decode()
    p.wait(timeout=120)
    assert p.returncode == 141 and err == "", err


def test_output_onto_a_full_device_is_one_line():
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "handgrasp", "human"], stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == ["error: No space left on device"], proc.stderr


def _descendants(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


@pytest.mark.parametrize("sig", ["SIGKILL", "SIGTERM"])
def test_killing_the_study_leaves_no_worker_running(tmp_path, frozen_sources, sig):
    out = tmp_path / "k"
    release = tmp_path / "release"
    # more designs than one lockstep group holds, so that step 1 runs its groups in two worker processes
    wide = SLOW.replace(n_top=5, n_designs=chains.LOCKSTEP + 1)
    proc = _child(wide, out, 2, frozen_sources, env={faults.PAUSE_ENV: f"step1/*.partial@{release}"})
    wait_for(lambda: Path(f"{release}.paused").exists() or proc.poll() is not None, "the pause in step 1")
    assert Path(f"{release}.paused").exists(), proc.stderr.read().decode()[-2000:]
    workers = _descendants(proc.pid)
    assert workers, "the study should run worker processes"
    os.kill(proc.pid, getattr(signal, sig))  # the main process only, as `kill` does
    _, err = proc.communicate(timeout=120)

    def alive():
        out = []
        for w in workers:
            try:
                state = Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if state != "Z":
                out.append(w)
        return out

    release.write_text("go")  # a surviving worker would now go on computing
    wait_for(lambda: not alive(), f"the workers {workers} to die after the {sig} of their parent", timeout=60)
    assert proc.returncode != 0


def test_sigterm_of_the_cli_prints_one_line(tmp_path, frozen_sources):
    release = tmp_path / "release"
    env = {**os.environ, faults.PAUSE_ENV: f"step1/*@{release}"}
    proc = subprocess.Popen([sys.executable, "-m", "handgrasp", "study", "--config", "test", "--out",
                             str(tmp_path / "t"), "--no-progress", "--workers", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, text=True)
    wait_for(lambda: Path(f"{release}.paused").exists() or proc.poll() is not None, "the pause in step 1")
    assert Path(f"{release}.paused").exists(), proc.stderr.read() if proc.poll() is not None else ""
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1] == "terminated (SIGTERM): rerun the same command to resume from the last checkpoints"
    assert "Traceback" not in err


def test_ctrl_c_during_the_build_prints_one_line(tmp_path):
    """Ctrl-C while ``handgrasp build`` runs its study: exit 130 and one line, as ``handgrasp study`` does.

    The interrupt arrives at a known point (after the first Monte Carlo checkpoint), sent to the
    build's own process group, so it reaches the build as a terminal's Ctrl-C would.
    """
    env = {**os.environ, "HANDGRASP_RESULTS": str(tmp_path / "results"),
           faults.SIGNAL_ENV: "SIGINT@montecarlo/class0"}
    proc = subprocess.run([sys.executable, "-m", "handgrasp", "build", "--quick", "--only", "fig2_posture",
                           "--no-html", "--workers", "1"], capture_output=True, text=True, env=env, timeout=600,
                          start_new_session=True)
    assert proc.returncode == 130, proc.stderr[-2000:]
    assert proc.stderr.strip().splitlines()[-1] == "interrupted: rerun the same command to resume from the last checkpoints"
    assert "Traceback" not in proc.stderr
    assert any((tmp_path / "results" / "quick" / "montecarlo" / ".checkpoints").rglob("*"))


def test_variants_are_whole_studies_beside_the_base(reference, tmp_path):
    base = tmp_path / "base"
    shutil.copytree(reference[0], base)
    res = study.run_variants(TEST, {"contact back": {"index_contact_position": 0.6}}, base_out=base,
                             out=tmp_path / "variants", workers=1)
    assert list(res.index) == ["default", "contact back"]
    assert res.loc["contact back", "changes"] == "index_contact_position = 0.6"
    base_numbers = study.read_outputs(base / "summary", "summary")["summary"]["numbers"]
    assert res.loc["default"].drop("changes").to_dict() == base_numbers  # the base study itself, cached
    assert res.loc["contact back", "human_gq"] == base_numbers["human_gq"]  # no robot contact in the human hand
    assert res.loc["contact back", "step2_max"] != base_numbers["step2_max"]
    with pytest.raises(ParameterError, match="not study parameters"):
        study.run_variants(TEST, {"x": {"load_maintained": 3.0}}, base_out=base, out=tmp_path / "v2")


def test_variants_side_by_side_equal_one_after_another(reference, tmp_path):
    base = tmp_path / "base"
    shutil.copytree(reference[0], base)
    variants = {"contact back": {"index_contact_position": 0.6}, "thumb back": {"thumb_contact_position": 0.6},
                "unchanged": {}}
    serial = study.run_variants(TEST, variants, base_out=base, out=tmp_path / "one", workers=1)
    side = study.run_variants(TEST, variants, base_out=base, out=tmp_path / "two", workers=2)
    pd.testing.assert_frame_equal(side, serial)
    assert files(tmp_path / "two") == files(tmp_path / "one")
    assert serial.loc["unchanged"].drop("changes").equals(serial.loc["default"].drop("changes"))
    assert serial.loc["thumb back", "step2_max"] != serial.loc["contact back", "step2_max"]


def test_a_local_dask_cluster_gives_the_same_files(reference, tmp_path):
    """The study's jobs on Dask (scheduler="local", 2 worker processes) equal the process pool's."""
    out = tmp_path / "dask"
    run(TEST, out, workers=2, scheduler="local")
    assert files(out) == files(reference[0])


def test_a_reader_sees_the_stages_it_computes_not_the_cached_ones(reference, tmp_path, capfd):
    out = tmp_path / "reader"
    study.load_stage("crossover", TEST, out=out, workers=1)
    err = capfd.readouterr().err.splitlines()
    assert "montecarlo: computing" in err and any(line.startswith("crossover: done in") for line in err), err
    study.load_stage("crossover", TEST, out=out, workers=1)
    assert capfd.readouterr().err == ""  # everything cached: silent
