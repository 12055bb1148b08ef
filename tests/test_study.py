"""The staged study: caching with reasons, corruption detection, interrupt/resume, worker independence.

Runs the tiny ``test`` configuration (a few seconds per full study) into temporary folders.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from handgrasp import cache, faults, study
from handgrasp.errors import ParameterError

TEST = dict(study.CONFIGS["test"])
# long enough that a kill lands inside step 1, with mid-chain checkpoints
SLOW = {**TEST, "n_iter_centres": 24, "checkpoint_every": 4}


def files(root: Path) -> dict[str, bytes]:
    """Every results data file, byte for byte, plus the checksum recorded in its sidecar.

    Left out: ``timings.json`` (wall times) and the provenance/manifest records, which name the
    git commit and the library source hashes: other engineers may commit while the test runs.
    """
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if not p.is_file() or p.name == "timings.json" or p.name.startswith("manifest.json"):
            continue
        if p.name.endswith(".meta.json"):
            meta = json.loads(p.read_text())
            out[rel] = (meta["sha256"], meta["bytes"])
        else:
            out[rel] = p.read_bytes()
    return out


def run(cfg, out, workers=1):
    lines = []
    study.run_study(cfg, out=out, workers=workers, progress=False, log=lines.append)
    return lines


@pytest.fixture(scope="module", autouse=True)
def frozen_sources():
    """Other engineers edit the package while tests run: pin the source hashes for this module."""
    snap = cache.source_hashes()
    mp = pytest.MonkeyPatch()
    mp.setattr(cache, "source_hashes", lambda *a, **k: dict(snap))
    yield snap
    mp.undo()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    lines = run(TEST, out, workers=1)
    return out, lines


def test_configs_validate():
    for name in study.CONFIGS:
        study.get_config(name)
    with pytest.raises(ParameterError, match="config"):
        study.get_config("huge")
    with pytest.raises(ParameterError, match="sigma_tensions"):
        study.get_config({**TEST, "sigma_tensions": -1.0})
    paper = study.get_config("paper")
    assert (paper["n_per_class"], paper["n_top"], paper["n_designs"], paper["n_iter_centres"],
            paper["n_iter_tensions"], paper["n_random_starts"]) == (1000, 10, 10, 150, 150, 10)


def test_first_run_computes_then_everything_is_cached(reference, tmp_path):
    out, lines = reference
    assert [l.split(":")[0] for l in lines if "computing" in l] == list(study.STAGES)
    again = run(TEST, out)
    assert all("cached (key" in l for l in again), again
    for s in study.STAGES:
        assert (out / s / "manifest.json").exists() and not (out / s / ".checkpoints").exists()
    summary = study._read_outputs(out / "summary", "summary")["summary"]
    assert summary["claims_total"] == len(summary["table"]) > 20
    mc = study.load_stage("montecarlo", TEST, out=out)
    assert isinstance(mc, pd.DataFrame) and len(mc) == 4 * TEST["n_per_class"]


def test_changed_parameter_recomputes_only_downstream_with_reason(reference, tmp_path):
    out = tmp_path / "r"
    import shutil
    shutil.copytree(reference[0], out)
    lines = run({**TEST, "sigma_tensions": 0.03}, out)
    by = {l.split(":")[0]: l for l in lines if "done in" not in l}
    for s in ("montecarlo", "crossover", "step1"):
        assert "cached" in by[s]
    assert "recomputing: parameters changed (sigma_tensions 0.02 → 0.03)" in by["step2"]
    assert "recomputing" in by["convergence"] and "recomputing" in by["summary"]
    assert "upstream changed (convergence, step2)" in by["summary"]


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


def test_plotting_changes_do_not_invalidate():
    assert not any(k.startswith("plotting/") for k in cache.source_hashes())
    assert "mcmc.py" in cache.source_hashes() and "study.py" in cache.source_hashes()


def test_corrupted_results_are_detected_and_recomputed(reference, tmp_path):
    out = tmp_path / "c"
    import shutil
    shutil.copytree(reference[0], out)
    chains = out / "step1" / "chains.csv"
    chains.write_bytes(chains.read_bytes()[:-40])  # truncated
    with pytest.raises(study.HandgraspError):
        study._read_outputs(out / "step1", "step1")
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


def test_worker_count_does_not_change_results(reference, tmp_path):
    run(TEST, tmp_path / "w2", workers=2)
    assert files(tmp_path / "w2") == files(reference[0])


CHILD = (
    "import sys, json; from handgrasp import cache, study; "
    "snap = json.loads(sys.argv[4]); cache.source_hashes = lambda *a, **k: dict(snap); "
    "study.run_study(json.loads(sys.argv[1]), out=sys.argv[2], workers=int(sys.argv[3]), progress=False)"
)


def _child(cfg, out, workers, env=None):
    snap = json.dumps(cache.source_hashes())  # the frozen snapshot (see frozen_sources)
    return subprocess.Popen([sys.executable, "-c", CHILD, json.dumps(cfg), str(out), str(workers), snap],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            env={**os.environ, **(env or {})})


@pytest.mark.parametrize("sig,workers,where,name", [
    ("SIGKILL", 1, "step1", "*.partial"),      # mid-chain: resumes from the saved RNG state
    ("SIGINT", 2, "convergence", "*.partial"),  # Ctrl-C with worker processes
    ("SIGKILL", 2, "montecarlo", "class0"),     # between Monte Carlo classes
])
def test_interrupted_study_resumes_bit_identically(tmp_path, sig, workers, where, name):
    """The study is stopped right after a known checkpoint (handgrasp.faults), not "after a while"."""
    cfg = {**SLOW, "n_per_class": 16} if where == "montecarlo" else SLOW
    ref = tmp_path / "ref"
    run(cfg, ref, workers=1)
    out = tmp_path / "int"
    proc = _child(cfg, out, workers, env={faults.SIGNAL_ENV: f"{sig}@{where}/{name}"})
    _, err = proc.communicate(timeout=600)
    assert proc.returncode != 0, err.decode()[-2000:]
    assert any((out / where / ".checkpoints").rglob("*"))  # stopped inside the stage, checkpoints kept
    assert not (out / where / "manifest.json").exists()
    lines = run(cfg, out, workers=workers)
    by = {l.split(":")[0]: l for l in lines if "done in" not in l}
    if where != "montecarlo":
        assert "cached" in by["montecarlo"]
    assert "(resuming from checkpoints)" in by[where]
    assert files(out) == files(ref)
