"""Running independent jobs (designs, chains, restarts) in worker processes, safely.

:func:`map_ordered` is the one place where the package fans work out. Results come back in job
order, whatever the number of workers or the order in which jobs finish, so a result never depends
on scheduling. Worker processes are tied to the process that started them:

* **Ctrl-C** (SIGINT) is handled by the parent only: workers ignore it, the parent stops, kills its
  workers and raises ``KeyboardInterrupt`` (the CLIs print one line and exit 130);
* **SIGTERM** to the parent is turned into :class:`Terminated` by :func:`terminate_on_sigterm`
  (installed by the command-line entry points), with the same clean-up;
* **kill -9** of the parent: the kernel kills the workers too (Linux ``PR_SET_PDEATHSIG``; elsewhere
  a watchdog thread in each worker exits when its parent is gone), so no orphan keeps computing;
* an exception in one job stops the others and is re-raised in the parent.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from typing import Any, Callable, Sequence

from tqdm import tqdm

__all__ = ["Terminated", "map_ordered", "terminate_on_sigterm", "default_workers"]

_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """The process received SIGTERM (handled like Ctrl-C: stop, clean up, say how to resume)."""


def _raise_terminated(signum, frame):  # noqa: ARG001 (signal handler signature)
    raise Terminated("terminated by SIGTERM")


def terminate_on_sigterm() -> None:
    """Make SIGTERM raise :class:`Terminated` in the main thread (for command-line entry points)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_terminated)


def default_workers() -> int:
    """Worker processes used when none is given: every core of the machine."""
    return max(1, os.cpu_count() or 1)


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)
        time.sleep(0.5)


def _init_worker(parent_pid: int) -> None:
    """Worker start-up: ignore Ctrl-C (the parent's to handle) and die with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    except (OSError, AttributeError):
        threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    if os.getppid() != parent_pid:  # the parent died before the death signal was armed
        os._exit(1)


def _kill_workers(ex: ProcessPoolExecutor) -> None:
    procs = list(getattr(ex, "_processes", {}).values()) or multiprocessing.active_children()
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError):
            pass
    for p in procs:
        p.join(timeout=10)


def map_ordered(fn: Callable[[Any], Any], jobs: Sequence[Any], *, workers: int = 1,
                progress: bool = False, desc: str = "") -> list[Any]:
    """``[fn(job) for job in jobs]``, in worker processes when ``workers > 1``.

    Parameters
    ----------
    fn : callable
        A picklable, module-level function of one job.
    jobs : sequence
        Picklable job descriptions; results are returned in this order.
    workers : int
        Processes (1 = run here, in this process).
    progress : bool
        tqdm bar on stderr.
    desc : str
        Label of the bar.

    Returns
    -------
    list
        One result per job, in job order.
    """
    jobs = list(jobs)
    bar = tqdm(total=len(jobs), desc=desc, disable=not progress, leave=False, file=sys.stderr)
    try:
        if workers <= 1 or len(jobs) <= 1:
            out = []
            for j in jobs:
                out.append(fn(j))
                bar.update()
            return out
        ex = ProcessPoolExecutor(max_workers=min(int(workers), len(jobs)), initializer=_init_worker,
                                 initargs=(os.getpid(),))
        try:
            futures = [ex.submit(fn, j) for j in jobs]
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=1.0, return_when=FIRST_EXCEPTION)
                bar.update(len(done))
                for f in done:
                    if f.exception() is not None:
                        raise f.exception()
            out = [f.result() for f in futures]
        except BaseException:
            _kill_workers(ex)
            raise
        ex.shutdown(wait=True)
        return out
    finally:
        bar.close()
