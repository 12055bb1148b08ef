"""Jobs started in a pool of their own (``executor.start_ordered``): results in order, errors, stopping.

And the code hashes of a decorated function (a stage may call one): its own source, not its decorator's.
"""

import inspect
import os
import time
from pathlib import Path

import pytest

from handgrasp import cache, executor


def square(x):
    return x * x


def fail_on_three(x):
    if x == 3:
        raise ValueError("three is not allowed")
    return x


def test_started_jobs_give_map_ordereds_results_in_job_order():
    jobs = list(range(7))
    started = executor.start_ordered(square, jobs, workers=2)
    assert started.results() == executor.map_ordered(square, jobs, workers=2) == [x * x for x in jobs]
    assert started.results() == [x * x for x in jobs]  # asked again: the same list, nothing rerun


def test_a_job_that_raises_raises_when_the_results_are_taken():
    started = executor.start_ordered(fail_on_three, [1, 2, 3, 4], workers=2)
    with pytest.raises(ValueError, match="three is not allowed"):
        started.results()


def test_cancel_after_a_failed_results_leaves_the_jobs_error_and_other_workers_alone():
    """The study cancels its band when a stage fails: that must not mask the stage's error, nor kill other pools."""
    other = executor.start_ordered(time.sleep, [300], workers=1)
    deadline = time.monotonic() + 30
    while len(other._ex._processes) < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    (pid,) = list(other._ex._processes)
    started = executor.start_ordered(fail_on_three, [1, 2, 3, 4], workers=2)
    with pytest.raises(ValueError, match="three is not allowed"):
        started.results()
    started.cancel()  # its pool is already shut down: nothing to kill, no error of its own
    assert _alive(pid), "cancelling one pool killed another pool's worker"
    other.cancel()


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_cancel_stops_the_jobs_workers():
    started = executor.start_ordered(time.sleep, [300, 300], workers=2)
    deadline = time.monotonic() + 30
    while len(started._ex._processes) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    pids = list(started._ex._processes)
    assert len(pids) == 2 and all(_alive(p) for p in pids)
    t0 = time.monotonic()
    started.cancel()
    while any(_alive(p) for p in pids) and time.monotonic() - t0 < 30:
        time.sleep(0.05)
    assert not any(_alive(p) for p in pids), "cancel() left a worker running"
    assert time.monotonic() - t0 < 30  # not after the 300 s the jobs would take
    assert os.getpid() not in pids


def test_a_decorated_function_is_hashed_by_its_own_source():
    """The runner's band helper is a ``@contextmanager``: its key entry is its own source, not contextlib's."""
    from handgrasp.study import runner
    keys = cache.code_sources(runner._band_job)
    assert "study/runner.py:_band_beside" in keys
    assert keys["study/runner.py:_band_beside"] == cache.source_hash(
        inspect.getsource(runner._band_beside.__wrapped__))
