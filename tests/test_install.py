"""The package as a library: a built wheel, installed into a fresh virtual environment, works anywhere.

The wheel is built from a copy of the sources (so the build leaves nothing in the checkout) without
network access (``pip wheel --no-deps --no-build-isolation``: setuptools is in the lock). The fresh
environment gets this environment's third-party packages through a ``.pth`` line, which puts their
folder on ``sys.path`` without running its ``.pth`` files, so the editable install's finder never
runs there and the wheel's copy of handgrasp is the one imported (checked). Every library command
then runs from a temporary folder outside the checkout; only ``build``, ``archive`` and ``pin`` need
the checkout and say so in one line. Also: one version string, and a valid CITATION.cff.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import handgrasp
from handgrasp import cli, design, human, paths
from handgrasp.paths import ROOT
from handgrasp.yamlio import load_yaml

#: What a build reads: the package (with its links in _resources/) and the folders they point to.
SOURCES = ("pyproject.toml", "README.md", "handgrasp", "data", "params", "designs")
#: Book tools that a plain ``pip install handgrasp`` (no ``paper`` extra) does not bring.
BOOK_TOOLS = ("papermill", "nbformat", "nbclient", "IPython", "ipykernel", "plotly", "jupyter_book", "myst_nb")


def _run(cmd, cwd, env, timeout=300):
    return subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _ok(proc) -> str:
    assert proc.returncode == 0, f"{proc.args}: exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


@pytest.fixture(scope="module")
def wheel_env(tmp_path_factory):
    """``(python, bin, env, workdir, wheel)`` of a fresh venv holding only the built wheel of handgrasp."""
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(path, src / name)
    pip = Path(sys.executable).with_name("pip")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "HANDGRASP_", "VIRTUAL_ENV"))}
    _ok(_run([pip, "wheel", "--no-deps", "--no-build-isolation", "--no-index", "-q", "-w", tmp / "dist", src], tmp,
             env))
    (wheel,) = (tmp / "dist").glob("handgrasp-*.whl")
    venv = tmp / "venv"
    _ok(_run([sys.executable, "-m", "venv", "--without-pip", venv], tmp, env))
    python = venv / "bin" / "python"
    _ok(_run([pip, "--python", python, "install", "--no-deps", "--no-index", "-q", wheel], tmp, env))
    site = Path(_ok(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp, env)).strip())
    # this environment's third-party packages, after the wheel's own site-packages on sys.path
    (site / "zz_project_packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    work = tmp / "elsewhere"
    work.mkdir()
    env = {**env, "HANDGRASP_RESULTS": str(tmp / "results"), "MPLBACKEND": "Agg"}
    return python, venv / "bin", env, work, wheel


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_the_wheel_carries_every_data_parameter_and_design_file(wheel_env):
    *_, wheel = wheel_env
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder in ("data", "params", "designs"):
        files = sorted(p.name for p in (ROOT / folder).iterdir() if p.is_file())
        missing = [f for f in files if f"handgrasp/_resources/{folder}/{f}" not in names]
        assert files and not missing, f"{folder}/ files not in the wheel (pyproject package-data): {missing}"
    assert f"handgrasp-{handgrasp.__version__}.dist-info/METADATA" in names


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_the_installed_wheel_runs_every_library_command_outside_the_checkout(wheel_env, tmp_path):
    python, bin_, env, work, _ = wheel_env
    hg = bin_ / "handgrasp"
    where = _ok(_run([python, "-c", "import handgrasp, handgrasp.paths as p; print(handgrasp.__file__); "
                      "print(handgrasp.__version__); print(p.DATA_DIR); print(p.CHECKOUT)"], work, env)).split()
    assert Path(where[0]).is_relative_to(python.parent.parent), f"not the wheel's copy: {where[0]}"
    assert where[1] == handgrasp.__version__
    assert Path(where[2]).is_relative_to(python.parent.parent) and where[3] == "None", where

    # the same numbers as this checkout's library: the same code reading the same shipped data
    numbers = json.loads(_ok(_run([hg, "human", "--json"], work, env)))
    assert numbers["grasp_quality"] == human.human_hand_numbers()["grasp_quality"]
    res = json.loads(_ok(_run([hg, "evaluate", "designs/intuitive_2n.yaml", "--json"], work, env)))
    assert not (work / "designs").exists()  # found among the package data, not in the current folder
    assert res["grasp_quality"] == design.evaluate(design.load_design(ROOT / "designs" / "intuitive_2n.yaml"))[
        "grasp_quality"]
    assert "min_relative_gain" in _ok(_run([hg, "params"], work, env))

    study_out = _ok(_run([hg, "study", "--config", "test", "--no-progress"], work, env))
    results = Path(env["HANDGRASP_RESULTS"]) / "test"
    assert f"results in {results}" in study_out and (results / "summary" / "summary.json").is_file()
    search_out = _ok(_run([hg, "search", "--config", "test", "--workers", "1", "--budget", "120", "--no-progress",
                           "--out", tmp_path / "search"], work, env))
    assert "local " in search_out and (tmp_path / "search" / "search.json").is_file()
    assert not list(work.iterdir())  # nothing written into the current folder

    for command in (["build"], ["archive"], ["pin", "--all"]):
        proc = _run([hg, *command], work, env)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
        assert lines[0].startswith(f"error: handgrasp {command[0]} needs a source checkout of handgrasp"), lines


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_the_library_commands_need_none_of_the_book_tools(wheel_env):
    python, _, env, work, _ = wheel_env
    code = (f"import sys\nfor m in {BOOK_TOOLS!r}: sys.modules[m] = None  # as if not installed\n"
            "from handgrasp.cli import main\nsys.exit(main(sys.argv[1:]))")
    out = _ok(_run([python, "-c", code, "evaluate", "designs/human.yaml"], work, env))
    assert "grasp quality" in out
    figures = work.parent / "figures-without-book-tools"
    _ok(_run([python, "-c", code, "evaluate", "designs/intuitive_2n.yaml", "--figures", figures], work, env))
    assert list(figures.glob("*.png")), "evaluate --figures wrote no figure"
    _ok(_run([python, "-c", code, "study", "-p", "mu", "0.5", "--stages", "human", "--config", "test",
              "--no-progress"], work, env))


# ---------------------------------------------------------------------------------------------- fast checks

def test_commands_that_need_the_checkout_say_so_in_one_line(monkeypatch, capsys):
    monkeypatch.setattr(paths, "CHECKOUT", None)  # as in an installed package
    for command in (["build"], ["archive"], ["pin", "--all"]):
        assert cli.main(command) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: handgrasp {command[0]} needs a source checkout"), err


def test_an_installed_package_does_not_take_the_commit_of_a_repository_around_it(monkeypatch):
    from handgrasp import provenance

    state = provenance.git_state.__wrapped__  # not the cached answer
    assert state()["commit"] != "unknown"  # this checkout's own commit
    monkeypatch.setattr(provenance, "CHECKOUT", None)  # as in a wheel inside some checkout's .venv
    assert state() == {"commit": "unknown", "dirty": None}


def test_the_package_data_is_the_repository_folders():
    # in a checkout handgrasp/_resources holds links to the one copy of each folder, never a second copy
    for name, folder in (("data", paths.DATA_DIR), ("params", paths.PARAMS_DIR), ("designs", paths.DESIGNS_DIR)):
        link = ROOT / "handgrasp" / "_resources" / name
        assert link.is_symlink() and folder == (ROOT / name).resolve() == link.resolve()
    assert paths.CHECKOUT == ROOT


def test_one_version_string():
    from handgrasp import version

    pyproject = (ROOT / "pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in pyproject and 'attr = "handgrasp.version.__version__"' in pyproject
    assert "\nversion =" not in pyproject.split("[tool.setuptools.dynamic]")[0]  # not typed a second time
    changelog = (ROOT / "CHANGELOG.md").read_text()
    released = [line.split()[1] for line in changelog.splitlines() if line.startswith("## ") and line[3:4].isdigit()]
    assert released and handgrasp.__version__ == version.__version__ == released[0], released


def test_citation_file_is_valid_cff_with_the_package_version():
    cff, _ = load_yaml((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert str(cff["version"]) == handgrasp.__version__
    assert cff["license"] == "BSD-3-Clause" and cff["authors"] == [{"name": "handgrasp maintainers"}]
    for key in ("message", "title"):
        assert isinstance(cff[key], str) and cff[key]
    paper = cff["preferred-citation"]
    assert paper["type"] == "article" and paper["doi"] == "10.1177/0278364913504247"
    assert [a["family-names"] for a in paper["authors"]] == ["Inouye", "Valero-Cuevas"]
    assert (paper["volume"], paper["issue"], paper["start"], paper["end"]) == (33, 5, 694, 705)
    assert paper["journal"] == "The International Journal of Robotics Research"
    assert paper in cff["references"]
