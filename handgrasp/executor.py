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

**Dask distributed** (``scheduler="local"`` or an address such as ``"tcp://host:8786"``): the same
contract on a Dask cluster, a :class:`distributed.LocalCluster` of ``workers`` worker processes with one
thread each (scipy's Qhull holds a global lock, so threads would not scale) or an existing cluster.
Every job is its own task with a unique key (``pure=False``), so Dask's caching of equal calls never
merges two jobs; results are put back in job order whatever order they finish in. A worker that dies
(killed, out of memory) has its task rerun on another worker by the scheduler (up to
``distributed.scheduler.allowed-failures`` times, then :class:`~handgrasp.errors.SchedulerError`); an
exception inside a job is retried ``retries`` times and then re-raised. Ctrl-C or SIGTERM cancels the
tasks and closes the client (and the local cluster, whose worker processes also exit when the parent
process dies).

An existing cluster is watched, never waited on silently: while no worker is connected (before the
work, or after every worker left mid-way) the log says ``waiting for workers at ADDRESS: 0
connected`` every :data:`WAIT_REPORT_SECONDS`, and after ``worker_timeout`` seconds
(:data:`DEFAULT_WORKER_TIMEOUT`, ``--worker-timeout`` of the commands) the run stops with a
:class:`SchedulerError`; the worker count is logged when the work starts. A scheduler that goes away
mid-way ends in one :class:`SchedulerLostError` line (what was lost, how many jobs had finished, that
their checkpoints are kept and that rerunning the same command resumes).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import math
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
import uuid
from collections.abc import Iterator
from concurrent.futures import FIRST_EXCEPTION, CancelledError, ProcessPoolExecutor, wait
from contextlib import contextmanager
from typing import Any, Callable, Sequence

from tqdm import tqdm

from .errors import SchedulerError

__all__ = ["Terminated", "map_ordered", "terminate_on_sigterm", "default_workers", "check_scheduler",
           "SCHEDULER_SCHEMES", "CONNECT_TIMEOUT", "DEFAULT_WORKER_TIMEOUT", "WAIT_REPORT_SECONDS",
           "check_worker_timeout", "worker_timeout", "SchedulerLostError", "start_ordered", "Started"]

#: Seconds an existing Dask cluster may have no worker (before or during the work) before the run
#: stops with a named error; ``--worker-timeout`` of ``handgrasp search`` / ``study`` changes it.
DEFAULT_WORKER_TIMEOUT = 60.0
#: Seconds a run tries to reach a Dask scheduler (``--scheduler ADDRESS``) before it stops with a
#: named error.
CONNECT_TIMEOUT = 10.0
#: Seconds between two "waiting for workers" lines.
WAIT_REPORT_SECONDS = 5.0
# the timeout map_ordered uses when its caller gives none (the study's stages do not pass one)
_worker_timeout = [DEFAULT_WORKER_TIMEOUT]

_PR_SET_PDEATHSIG = 1


class SchedulerLostError(SchedulerError):
    """The scheduler of an existing Dask cluster went away mid-way (finished jobs stay checkpointed)."""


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
    live = getattr(ex, "_processes", {})
    if live is None:  # shut down already (killed once): nothing of its own is left, and others' are not its
        return
    procs = list(live.values()) or multiprocessing.active_children()
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.kill()
        except (OSError, ValueError):
            pass
    for p in procs:
        p.join(timeout=10)


#: URL schemes of a Dask scheduler address (``--scheduler tcp://host:8786``).
SCHEDULER_SCHEMES = ("tcp", "tls", "inproc", "ws", "wss", "ucx")


def check_scheduler(scheduler: str | None) -> str | None:
    """``None`` (process pool), ``"local"`` (a Dask LocalCluster) or a scheduler address, validated.

    Raises
    ------
    SchedulerError
        Anything else, naming what is allowed.
    """
    if scheduler is None or scheduler == "local":
        return scheduler
    if isinstance(scheduler, str) and re.fullmatch(rf"({'|'.join(SCHEDULER_SCHEMES)})://[^\s/]+(:\d+)?/?", scheduler):
        return scheduler
    raise SchedulerError(f"scheduler {scheduler!r} is not allowed: expected 'local' or a Dask scheduler address "
                         f"like tcp://host:8786 (schemes: {', '.join(SCHEDULER_SCHEMES)})")


def check_worker_timeout(seconds: Any) -> float:
    """``seconds`` as a worker timeout: a real number > 0 (one-line :class:`SchedulerError` otherwise)."""
    try:
        value = float(seconds)
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(seconds, bool) or not (0 < value < math.inf):
        raise SchedulerError(f"worker timeout {seconds!r} is not allowed: expected a number of seconds > 0")
    return value


@contextmanager
def worker_timeout(seconds: float | None) -> Iterator[None]:
    """Within the block, :func:`map_ordered` waits at most ``seconds`` for Dask workers (None: unchanged).

    For callers that cannot pass ``worker_timeout`` down to :func:`map_ordered` (``handgrasp study``
    reaches it through its stages).
    """
    if seconds is None:
        yield
        return
    old = _worker_timeout[0]
    _worker_timeout[0] = check_worker_timeout(seconds)
    try:
        yield
    finally:
        _worker_timeout[0] = old


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def map_ordered(fn: Callable[[Any], Any], jobs: Sequence[Any], *, workers: int = 1,
                progress: bool = False, desc: str = "", scheduler: str | None = None,
                on_result: Callable[[int, Any], None] | None = None, retries: int = 1,
                worker_timeout: float | None = None, log: Callable[[str], None] | None = None) -> list[Any]:
    """``[fn(job) for job in jobs]``, in worker processes when ``workers > 1`` or on a Dask cluster.

    Parameters
    ----------
    fn : callable
        A picklable, module-level function of one job.
    jobs : sequence
        Picklable job descriptions; results are returned in this order.
    workers : int
        Processes (1 = run here, in this process); with ``scheduler="local"`` the worker processes
        of the local Dask cluster.
    progress : bool
        tqdm bar on stderr.
    desc : str
        Label of the bar.
    scheduler : None, "local" or str
        ``None``: a process pool of ``workers`` (the default, as before); ``"local"``: a Dask
        ``LocalCluster`` of ``workers`` processes with one thread each (``workers <= 1``: run here);
        an address (``tcp://host:8786``): the Dask cluster behind it (``workers`` is ignored).
    on_result : callable, optional
        ``on_result(i, result)`` in this process as soon as job ``i`` has finished (any order), e.g.
        to checkpoint it.
    retries : int
        Dask only: reruns of a job that raised before its exception is re-raised (a worker that died
        is always replaced by the scheduler).
    worker_timeout : float, optional
        Existing Dask cluster only: seconds it may have no worker before :class:`SchedulerError`
        (default :data:`DEFAULT_WORKER_TIMEOUT`, or the value of a :func:`worker_timeout` block).
    log : callable, optional
        Existing Dask cluster only: receives the waiting and worker-count lines (default: stderr).

    Returns
    -------
    list
        One result per job, in job order.

    Raises
    ------
    SchedulerError
        A bad ``scheduler``, an unreachable scheduler, no worker within ``worker_timeout``, or a task
        whose workers kept dying.
    SchedulerLostError
        The scheduler of an existing cluster went away mid-way.
    """
    scheduler = check_scheduler(scheduler)
    timeout = _worker_timeout[0] if worker_timeout is None else check_worker_timeout(worker_timeout)
    jobs = list(jobs)
    bar = tqdm(total=len(jobs), desc=desc, disable=not progress, leave=False, file=sys.stderr)
    try:
        if scheduler is not None and not (scheduler == "local" and (workers <= 1 or len(jobs) <= 1)):
            return _map_dask(fn, jobs, workers, scheduler, bar, on_result, retries, desc, timeout, log or _stderr)
        if workers <= 1 or len(jobs) <= 1:
            out = []
            for i, j in enumerate(jobs):
                out.append(fn(j))
                if on_result is not None:
                    on_result(i, out[-1])
                bar.update()
            return out
        return start_ordered(fn, jobs, workers=workers).results(bar=bar, on_result=on_result)
    finally:
        bar.close()


class Started:
    """Jobs running in a process pool of their own, started by :func:`start_ordered`.

    The jobs run while the caller does other work; :meth:`results` waits for them and returns their
    results in job order, :meth:`cancel` stops them (their workers are killed). ``started_at``: the
    :func:`time.perf_counter` reading when they were started.
    """

    def __init__(self, fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int) -> None:
        self.jobs = list(jobs)
        self.started_at = time.perf_counter()
        self._ex = ProcessPoolExecutor(max_workers=max(1, min(int(workers), len(self.jobs))),
                                       initializer=_init_worker, initargs=(os.getpid(),))
        try:
            self._futures = [self._ex.submit(fn, j) for j in self.jobs]
        except BaseException:
            _kill_workers(self._ex)
            raise
        self._out: list[Any] | None = None

    def results(self, bar: Any = None, on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
        """Wait for every job; their results in job order (the first job that raised re-raises here).

        ``bar``: a tqdm bar advanced per finished job; ``on_result(i, result)`` as each job finishes.
        """
        if self._out is not None:
            return self._out
        index = {f: i for i, f in enumerate(self._futures)}
        pending = set(self._futures)
        try:
            while pending:
                done, pending = wait(pending, timeout=1.0, return_when=FIRST_EXCEPTION)
                if bar is not None:
                    bar.update(len(done))
                for f in done:
                    if f.exception() is not None:
                        raise f.exception()
                if on_result is not None:
                    for f in sorted(done, key=index.__getitem__):
                        on_result(index[f], f.result())
            out = [f.result() for f in self._futures]
        except BaseException:
            _kill_workers(self._ex)
            raise
        self._ex.shutdown(wait=True)
        self._out = out
        return out

    def cancel(self) -> None:
        """Stop the jobs that have not finished (nothing happens once :meth:`results` has returned)."""
        if self._out is None:
            _kill_workers(self._ex)


def start_ordered(fn: Callable[[Any], Any], jobs: Sequence[Any], *, workers: int = 1) -> Started:
    """Start ``[fn(job) for job in jobs]`` in a pool of ``workers`` processes and return at once.

    The process-pool path of :func:`map_ordered`, for work that should run beside the caller's own:
    ``start_ordered(fn, jobs, workers=w).results()`` is ``map_ordered(fn, jobs, workers=w)``.
    """
    return Started(fn, jobs, workers)


class _WorkerWatch:
    """Counts the workers of an existing cluster; says so while there are none, gives up after a timeout."""

    def __init__(self, client: Any, address: str, timeout: float, log: Callable[[str], None]) -> None:
        self.client, self.address, self.timeout, self.log = client, address, timeout, log
        self.since: float | None = None  # when the cluster was last seen without workers
        self.next_report = 0.0

    def count(self) -> int:
        return len(self.client.nthreads())

    def check(self, done: int | None = None, total: int = 0) -> int:
        """The number of workers now; while there are none, logs every few seconds and, after the timeout, raises.

        ``done`` is None before the work (then :class:`SchedulerError`: no worker came), else the jobs
        finished so far (then :class:`SchedulerLostError`: the cluster lost every worker mid-way).
        """
        n = self.count()
        now = time.monotonic()
        if n:
            self.since = None
            return n
        if self.since is None:
            self.since, self.next_report = now, now
        if now - self.since >= self.timeout:
            if done is None:
                raise SchedulerError(f"no worker connected to the Dask scheduler at {self.address} within "
                                     f"{self.timeout:g} s; start workers with `dask worker {self.address}`, or wait "
                                     "longer with --worker-timeout SECONDS")
            raise SchedulerLostError(f"lost every worker of the Dask cluster at {self.address} (none for "
                                     f"{self.timeout:g} s) after {done} of {total} job(s); the finished jobs' "
                                     f"checkpoints are kept: start workers (`dask worker {self.address}`) and rerun "
                                     "the same command to resume")
        if now >= self.next_report:
            self.log(f"waiting for workers at {self.address}: 0 connected")
            self.next_report = now + WAIT_REPORT_SECONDS
        return 0


def _nothing() -> None:
    pass


def _quiet_distributed() -> Callable[[], None]:
    """Silence distributed's own logging (its reconnect attempts log tracebacks); returns the undo.

    Each of distributed's loggers has its own level (from dask's config), so each is raised; loggers
    made later inherit the parent's.
    """
    names = ["distributed"] + [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    levels = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)

    def undo() -> None:
        for n, level in levels.items():
            logging.getLogger(n).setLevel(level)

    return undo


def _map_dask(fn: Callable[[Any], Any], jobs: list[Any], workers: int, scheduler: str, bar: Any,
              on_result: Callable[[int, Any], None] | None, retries: int, desc: str, worker_timeout: float,
              log: Callable[[str], None]) -> list[Any]:
    """:func:`map_ordered` on a Dask cluster (``scheduler`` = ``"local"`` or an address)."""
    from distributed import Client, LocalCluster
    from distributed import wait as dask_wait
    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker

    cluster = None
    watch = None
    restore_logging: Callable[[], None] = _nothing
    if scheduler == "local":
        cluster = LocalCluster(n_workers=min(int(workers), len(jobs)), threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR,
                               # its HTTP routes on a free port: no clash (and warning) with another cluster
                               scheduler_kwargs={"dashboard_address": ":0"})
        client = Client(cluster)
    else:
        restore_logging = _quiet_distributed()
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            restore_logging()
            raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler}: {exc}; start one (`dask "
                                 "scheduler` and `dask worker ADDRESS`) or leave out --scheduler") from None
        watch = _WorkerWatch(client, scheduler, worker_timeout, log)
    futures: list[Any] = []
    done = 0
    try:
        if watch is not None:
            n = watch.check()
            while not n:
                time.sleep(0.5)
                n = watch.check()
            log(f"{desc or 'jobs'}: {n} worker(s) connected at {scheduler}; {len(jobs)} job(s)")
        # unique keys: equal jobs (two restarts with the same description) must never share a result
        token = uuid.uuid4().hex[:12]
        name = re.sub(r"[^A-Za-z0-9_]+", "_", desc or getattr(fn, "__name__", "job"))
        futures = [client.submit(fn, j, key=f"handgrasp-{name}-{token}-{i:06d}", pure=False, retries=retries)
                   for i, j in enumerate(jobs)]
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[Any] = [None] * len(jobs)
        pending = set(futures)
        while pending:
            try:
                finished = dask_wait(pending, timeout=1.0, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                finished = set()
                if watch is not None:
                    watch.check(done, len(jobs))  # every worker gone: say so, give up after the timeout
            for fut in sorted(finished, key=lambda f: index[f.key]):
                pending.discard(fut)
                i = index[fut.key]
                try:
                    out[i] = fut.result()
                except KilledWorker as exc:
                    raise SchedulerError(f"job {i} ({desc or fn.__name__}) was lost with its worker too many "
                                         f"times (distributed.scheduler.allowed-failures): {exc}") from None
                if on_result is not None:
                    on_result(i, out[i])
                done += 1
                bar.update()
        return out
    except (CancelledError, CommClosedError) as exc:
        if watch is None:
            raise  # a local cluster is this process's own: nothing to reconnect to
        for f in futures:
            f.cancel()
        raise SchedulerLostError(f"lost the connection to the Dask scheduler at {scheduler} after {done} of "
                                 f"{len(jobs)} job(s) ({type(exc).__name__}); the finished jobs' checkpoints are "
                                 "kept: rerun the same command (with a scheduler and workers running) to resume"
                                 ) from None
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        try:
            client.close(timeout=10)
        finally:
            if cluster is not None:
                cluster.close(timeout=10)
            restore_logging()
