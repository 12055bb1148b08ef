"""Shared fixtures of the handgrasp tests."""

from __future__ import annotations

import json
import os
import signal
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# pytest rewrites every test module's asserts when it imports it, and keeps the result as bytecode
# only where bytecode may be written. A machine that sets PYTHONDONTWRITEBYTECODE (as the README's setup
# anticipates for the package itself) would make every run, and every xdist worker, rewrite them all
# again (about a second per worker): write them (tests/__pycache__/, ignored by git).
sys.dont_write_bytecode = False

# Property tests: reproducible in CI (the same examples on every run, so a green CI cannot turn red
# by luck and a red one can be rerun); exploratory (random) on a developer's machine.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

from teststatus import RunStatus  # noqa: E402

from handgrasp.paths import BOOK_DIR, NOTEBOOKS_DIR, ROOT  # noqa: E402 (after the hypothesis profile)

# The interrupt tests send SIGINT (Ctrl-C) to child processes. A job a shell starts in the background
# (`pytest &`, nohup, some CI runners) starts with SIGINT *ignored*, and an ignored signal stays ignored
# across fork and exec, so every child would ignore Ctrl-C and those tests would fail for a reason that
# is not the code's. A handled signal is reset to its default in an exec'd child: handle it here.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

HTML_DIR = BOOK_DIR / "_build" / "html"


def source_notebooks() -> list[Path]:
    """Every committed source notebook, ``notebooks/*.ipynb``."""
    return sorted(NOTEBOOKS_DIR.glob("*.ipynb"))


def load_notebook(path: Path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def built_book() -> Path:
    """``book/_build/html`` of a complete build; FAIL (never skip) when there is none."""
    index = HTML_DIR / "index.html"
    failed = HTML_DIR / "BUILD_FAILED.txt"
    if failed.exists():
        pytest.fail(f"the last book build failed ({failed}); fix it and run `handgrasp build` first")
    if not index.exists():
        pytest.fail(f"{index} does not exist: run handgrasp build first (.venv/bin/handgrasp build)")
    return HTML_DIR


def pytest_configure(config):
    """The tests badge's recorder, in the process that sees every report (not in an xdist worker)."""
    if not hasattr(config, "workerinput"):
        config.pluginmanager.register(RunStatus(HTML_DIR, config), "handgrasp-test-status")
