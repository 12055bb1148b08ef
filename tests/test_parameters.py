"""One validation path for every parameter: files, -p, papermill -p/-f, the API.

A bad value or a misspelt name fails in the notebook's validation cell (before any compute) with a
ParameterError naming the parameter and what is allowed; a bad parameter file fails
`handgrasp build -f` before any work, naming the file, the key and the allowed range.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import papermill as pm
import pytest
from papermill.exceptions import PapermillExecutionError

from handgrasp import cli, config
from handgrasp.errors import ParameterError
from handgrasp.paths import NOTEBOOKS_DIR, PARAMS_DIR, ROOT
from handgrasp.yamlio import load_yaml


def _run(notebook: str, tmp_path: Path, **kw):
    return pm.execute_notebook(str(NOTEBOOKS_DIR / f"{notebook}.ipynb"), str(tmp_path / "out.ipynb"),
                               kernel_name="python3", cwd=str(ROOT), progress_bar=False, **kw)


CASES = [
    pytest.param("environment", {"timing_digits": 7}, ["'timing_digits'", "7", "an integer in [0, 3]"],
                 id="out-of-range"),
    pytest.param("environment", {"timing_digits": "abc"}, ["'timing_digits'", "'abc'", "(str)", "an integer in [0, 3]"],
                 id="wrong-type"),
    pytest.param("fig1_human_hand", {"cone_sides": 2}, ["'cone_sides'", "= 2", "an integer in [3, 512]"],
                 id="fig1-cone_sides"),
    pytest.param("fig1_human_hand", {"mu_typo": 0.5}, ["unknown parameter 'mu_typo'", "this notebook's parameters",
                                                       "mu, torsion_ratio"], id="misspelt"),
    pytest.param("fig1_human_hand", {"scenario": "nonexistent"}, ["nonexistent", "does not exist"],
                 id="unknown-scenario"),
]


@pytest.mark.slow
@pytest.mark.parametrize("notebook, params, needles", CASES)
def test_bad_parameter_fails_early_naming_it(tmp_path: Path, notebook, params, needles):
    with pytest.raises(PapermillExecutionError) as info:
        _run(notebook, tmp_path, parameters=params)
    err = info.value
    assert err.ename == "ParameterError", f"expected ParameterError, got {err.ename}: {err.evalue}"
    for needle in needles:
        assert needle in err.evalue, f"{needle!r} not in the error message {err.evalue!r}"
    # parameters cell (1), papermill's injected cell (2), validation cell (3): nothing heavier ran
    assert err.exec_count <= 3, f"the error came from cell In [{err.exec_count}], not from the validation cell"


@pytest.mark.slow
def test_papermill_parameter_file_is_validated(tmp_path: Path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: paper\ncone_sides: 2\n")
    with pytest.raises(PapermillExecutionError) as info:
        _run("fig1_human_hand", tmp_path, parameters={"scenario": str(bad)})
    assert "'cone_sides'" in info.value.evalue and "bad.yaml" in info.value.evalue


def test_every_file_key_is_a_parameter_and_every_value_valid():
    for path in sorted(PARAMS_DIR.glob("*.yaml")):
        scen = config.load(path)
        assert set(scen) == set(config.SPEC)
        raw, _ = load_yaml(path.read_text())
        assert set(raw) <= set(config.SPEC) | set(config.FILE_KEYS), path


def test_paper_file_sets_every_parameter_once():
    raw, _ = load_yaml((PARAMS_DIR / "paper.yaml").read_text())  # the strict reader refuses a key given twice
    assert set(raw) - set(config.FILE_KEYS) == set(config.SPEC)


# ---------------------------------------------------------------------------------- the strict YAML reader

def test_numbers_are_read_as_yaml_1_2_numbers(tmp_path: Path):
    # YAML 1.1 (PyYAML's default) reads 5e-1, 1e-9 and 3e-2 as strings: these are the values as typed
    f = tmp_path / "mine.yaml"
    f.write_text("base: paper\nmu: 5e-1\nmin_relative_gain: 1e-9\nball_radius: 3e-2\ntorsion_ratio: +7\n"
                 "n_per_class: +010\n")
    scen = config.load(f)
    assert (scen["mu"], scen["min_relative_gain"], scen["ball_radius"]) == (0.5, 1e-9, 0.03)
    assert scen["torsion_ratio"] == 7.0 and scen["n_per_class"] == 10  # decimal, not YAML 1.1's octal 8
    f.write_text("mu: .5\n")
    assert config.load(f)["mu"] == 0.5 and config.load(f).name == "mine"


def test_a_key_given_twice_is_an_error_naming_the_key_and_the_lines(tmp_path: Path):
    f = tmp_path / "mine.yaml"
    f.write_text("# two values of mu\nmu: 0.5\ncone_sides: 8\nmu: 3\n")
    with pytest.raises(ParameterError, match=r"mine\.yaml.*line 4: key 'mu' is given twice \(first on line 2\)"):
        config.load(f)


@pytest.mark.parametrize("text, needles", [
    pytest.param('mu: "0.5"\n', ["line 1", "'mu' = \"0.5\" (text)", "a real number in [0.0, 5.0]", "remove the quotes"],
                 id="quoted-number"),
    pytest.param("cone: inscribed\ncone_sides: 8.5\n", ["line 2", "'cone_sides' = 8.5 (a real number)",
                                                         "an integer in [3, 512]"], id="real-for-integer"),
    pytest.param("mu: yes\n", ["line 1", "'mu' = yes (text)", "a real number"], id="yaml-1.1-boolean-is-text"),
    pytest.param("mu: 2024-01-01\n", ["'mu' = 2024-01-01 (text)"], id="no-dates"),
    pytest.param("mu: [0.5, 0.6]\n", ["'mu' = [0.5, 0.6] (a list)"], id="list"),
])
def test_a_wrong_value_is_reported_as_written(tmp_path: Path, text, needles):
    f = tmp_path / "mine.yaml"
    f.write_text(text)
    with pytest.raises(ParameterError) as info:
        config.load(f)
    msg = str(info.value)
    assert msg.startswith(str(f)), msg
    for needle in needles:
        assert needle in msg, f"{needle!r} not in {msg!r}"


def test_a_bad_file_names_the_file_the_key_and_the_range(tmp_path: Path):
    f = tmp_path / "mine.yaml"
    f.write_text("mu: 7\n")
    with pytest.raises(ParameterError, match=r"mine\.yaml.*'mu' = 7.*\[0\.0, 5\.0\]"):
        config.load(f)
    f.write_text("cone_side: 8\n")
    with pytest.raises(ParameterError, match=r"mine\.yaml: unknown parameter 'cone_side' \(did you mean cone_sides"):
        config.load(f)
    f.write_text("base: mine\n")
    with pytest.raises(ParameterError, match="loops back"):
        config.load(f)
    f.write_text("- 1\n- 2\n")
    with pytest.raises(ParameterError, match="mapping"):
        config.load(f)


def test_overrides_and_files_agree(tmp_path: Path):
    f = tmp_path / "mine.yaml"
    f.write_text("base: quick\nmu: 0.6\n")
    a = config.load(f)
    b = config.load("quick", mu=0.6)
    assert dict(a) == dict(b) and a["n_per_class"] == config.load("quick")["n_per_class"]
    assert config.load("paper").name == "paper" and config.load("paper", mu=0.6).name.startswith("paper-")
    assert config.load("paper", mu=0.5).name == "paper"  # an override equal to the file changes nothing
    # a page's own parameter keeps the name, hence the scenario's cached study (results folder)
    page = config.load("paper", load_maintained=12.0)
    assert page.name == "paper" and "load_maintained=12.0" in page.source


def test_the_api_uses_the_same_rules():
    from handgrasp import friction, human
    from handgrasp.settings import GraspModel

    with pytest.raises(ParameterError, match=r"'cone_sides' = 5000 .*\[3, 512\]"):
        friction.friction_pyramid(GraspModel.of(mu=0.5, cone_sides=5000))
    with pytest.raises(ParameterError, match=r"'mu'"):
        human.human_hand_numbers(GraspModel.of(mu=-1.0))
    for bad in (1 + 0j, "0.5", True, float("nan")):
        with pytest.raises(ParameterError):
            config.check("mu", bad)


def test_notebook_validation_sees_injected_names():
    ns = {"scenario": "paper", "load_maintained": 12.0}
    assert config.notebook("fig1_human_hand", ns)["load_maintained"] == 12.0
    with pytest.raises(ParameterError, match="unknown parameter 'load_maintaned'.*did you mean load_maintained"):
        config.notebook("fig1_human_hand", {"scenario": "paper", "load_maintaned": 12.0})


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "handgrasp", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=300)


def test_build_refuses_a_bad_file_before_any_work(tmp_path: Path, capsys):
    f = tmp_path / "mine.yaml"
    f.write_text("base: paper\nn_per_class: 0\n")
    proc = _cli("build", "-f", str(f), "--no-html")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("error: ") and "'n_per_class' = 0" in proc.stderr and "mine.yaml" in proc.stderr
    assert "running" not in proc.stdout and "study" not in proc.stdout  # nothing ran
    # the -p check in this process (the command is cli.main): a second Python start-up tests nothing more
    assert cli.main(["build", "-p", "mu_typo", "0.5", "--no-html"]) == 2
    out = capsys.readouterr()
    assert "unknown parameter 'mu_typo'" in out.err and "study" not in out.out, out
