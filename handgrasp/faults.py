"""Deterministic fault injection at checkpoints, for the tests of interruption and concurrency.

A study interrupted "after a while" makes a flaky test: on a fast machine the study finishes before
the signal arrives. Instead, the tests set an environment variable that makes the study itself stop
at a *known point*, right after a named checkpoint has been written:

``HANDGRASP_FAULT_SIGNAL="SIGKILL@step1/*.partial"``
    after the first checkpoint of stage ``step1`` whose name matches ``*.partial`` is saved, send
    ``SIGKILL`` to this process's whole process group (the study and its worker processes). Any
    signal name works (``SIGINT`` = Ctrl-C, ``SIGTERM``).
``HANDGRASP_FAULT_PAUSE="step1/*.partial@/tmp/x"``
    after that checkpoint, create ``/tmp/x.paused`` and wait until ``/tmp/x`` exists (the test
    creates it when it is done with whatever had to happen while the study was paused).

A stage of one of the band's seed studies, which run beside the study's own stages, is named
``band/<stage>`` (``SIGINT@band/step1/*.partial``); ``step1`` is the study's own stage only.

Unset (the normal case), :func:`after_checkpoint` returns at once. Only the first match per process
triggers.
"""

from __future__ import annotations

import fnmatch
import os
import signal
import time
from pathlib import Path

__all__ = ["SIGNAL_ENV", "PAUSE_ENV", "after_checkpoint"]

SIGNAL_ENV = "HANDGRASP_FAULT_SIGNAL"
PAUSE_ENV = "HANDGRASP_FAULT_PAUSE"

_fired: set[str] = set()


#: Longest a paused study waits for its release file (s).
PAUSE_LIMIT_S = 900.0


def _matches(spec: str, stage: str, name: str) -> bool:
    where_stage, _, pattern = spec.rpartition("/") if "/" in spec else (spec, "", "")
    return where_stage == stage and fnmatch.fnmatchcase(name, pattern or "*")


def after_checkpoint(stage: str, name: str) -> None:
    """Called by :class:`handgrasp.cache.Checkpoints` after checkpoint ``name`` of ``stage`` is saved."""
    sig_spec = os.environ.get(SIGNAL_ENV)
    if sig_spec and SIGNAL_ENV not in _fired:
        sig_name, _, where = sig_spec.partition("@")
        if _matches(where, stage, name):
            _fired.add(SIGNAL_ENV)
            os.killpg(os.getpgrp(), getattr(signal, sig_name))
    pause_spec = os.environ.get(PAUSE_ENV)
    if pause_spec and PAUSE_ENV not in _fired:
        where, _, release = pause_spec.partition("@")
        if _matches(where, stage, name):
            _fired.add(PAUSE_ENV)
            Path(release + ".paused").write_text(str(os.getpid()))
            # a test that dies without releasing must not leave this process waiting forever
            deadline = time.monotonic() + PAUSE_LIMIT_S
            while not Path(release).exists():
                if time.monotonic() > deadline:
                    raise SystemExit(f"{PAUSE_ENV}: not released within {PAUSE_LIMIT_S:g} s; giving up")
                time.sleep(0.01)
