"""Executing the notebooks with papermill, all-or-nothing, in the book's order.

Every notebook runs into a staging folder; only when all succeed do they replace ``book/figures/``,
so a failed run never leaves a half-updated book. Each notebook receives the scenario (a name such
as ``paper`` or the path of a parameter file) and the ``-p`` overrides; it validates them itself in
its second cell (:func:`handgrasp.config.notebook`).
"""

from __future__ import annotations

import datetime as _dt
import json
import multiprocessing
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import yaml

from ..params import parse_value  # re-exported: the book tools parse -p values the same way
from ..paths import BOOK_DIR, NOTEBOOKS_DIR, ROOT
from ..storage import atomic_write_text
from .pinning import FIGURES_DIR

__all__ = ["BuildError", "BUILD_TIMES_ENV", "ENVIRONMENT_NOTEBOOK", "parse_value", "toc_notebooks",
           "notebook_order", "run_notebooks", "previous_times", "now", "write_json_atomic"]

#: Environment variable through which the build tells the ``environment`` notebook where this
#: build's timings are (they are still in the staging folder when it runs).
BUILD_TIMES_ENV = "HANDGRASP_BUILD_TIMES"
#: The notebook that documents the environment and the build; always executed last.
ENVIRONMENT_NOTEBOOK = "environment"


class BuildError(RuntimeError):
    """A step of ``handgrasp build`` failed; the message names the step (and notebook and cell).

    ``figures_updated`` says whether ``book/figures/`` already holds this run's notebooks
    (True only when the HTML build itself failed).
    """

    def __init__(self, message: str, figures_updated: bool = False):
        super().__init__(message)
        self.figures_updated = figures_updated


def now() -> str:
    """UTC time, ISO 8601, to the second."""
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def write_json_atomic(obj: Any, path: Path) -> None:
    """``obj`` as indented JSON, written atomically."""
    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=True, default=str) + "\n")


def toc_notebooks(toc: str | os.PathLike = BOOK_DIR / "_toc.yml") -> list[str]:
    """Names of the notebooks listed in ``_toc.yml`` (entries ``figures/<name>``), in book order."""
    data = yaml.safe_load(Path(toc).read_text())
    names: list[str] = []

    def walk(node: Any) -> None:
        if isinstance(node, Mapping):
            f = node.get("file")
            if isinstance(f, str) and f.startswith("figures/"):
                names.append(Path(f).stem)
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(data)
    return names


def notebook_order(notebooks_dir: str | os.PathLike = NOTEBOOKS_DIR) -> list[str]:
    """Every ``notebooks/*.ipynb`` in ``_toc.yml`` order, those not in the toc after them, ``environment`` last.

    Raises
    ------
    BuildError
        If ``_toc.yml`` lists a notebook that does not exist in ``notebooks/``.
    """
    existing = {p.stem for p in Path(notebooks_dir).glob("*.ipynb")}
    toc = toc_notebooks()
    missing = [n for n in toc if n not in existing]
    if missing:
        raise BuildError(
            f"_toc.yml lists figures/{missing[0]} but notebooks/{missing[0]}.ipynb does not exist "
            f"(missing: {', '.join(missing)}); add the notebook or remove its line from book/_toc.yml"
        )
    order = [n for n in toc if n != ENVIRONMENT_NOTEBOOK]
    order += sorted(existing - set(toc) - {ENVIRONMENT_NOTEBOOK})
    if ENVIRONMENT_NOTEBOOK in existing:
        order.append(ENVIRONMENT_NOTEBOOK)
    return order


#: How often a notebook is started when its kernel dies before it replies. A kernel is given free
#: TCP ports that were found by binding and releasing them, so two kernels started at the same moment
#: (the build's notebooks side by side, the tests' workers) can be given the same port, and one of them
#: dies at start-up (jupyter_client: "Kernel died before replying to kernel_info"). No cell has run
#: then, so starting the notebook again is safe; any other failure is reported at once.
KERNEL_START_TRIES = 3


def _kernel_died_starting(exc: BaseException) -> bool:
    return isinstance(exc, RuntimeError) and "before replying to kernel_info" in str(exc)


def _execute(name: str, params: Mapping[str, Any], out_dir: Path, notebooks_dir: Path) -> float:
    """Run one notebook with papermill into ``out_dir``; return wall seconds or raise BuildError."""
    # imported here: a book page's kernel imports this package's facts and downloads, not papermill
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    src = notebooks_dir / f"{name}.ipynb"
    t0 = time.perf_counter()
    try:
        for attempt in range(1, KERNEL_START_TRIES + 1):
            try:
                pm.execute_notebook(str(src), str(out_dir / f"{name}.ipynb"), parameters=dict(params),
                                    kernel_name="python3", cwd=str(ROOT), progress_bar=False, log_output=False)
                break
            except RuntimeError as exc:
                if not _kernel_died_starting(exc) or attempt == KERNEL_START_TRIES:
                    raise
    except PapermillExecutionError as exc:
        evalue = str(exc.evalue).strip().splitlines()
        raise BuildError(
            f"notebook {name} failed in cell In [{exc.exec_count}] (cell {exc.cell_index + 1} of the executed copy): "
            f"{exc.ename}: {' '.join(evalue)[:2000]}"
        ) from None
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # kernel died, bad notebook, ... : name the notebook and stop
        tries = f" (its kernel started {KERNEL_START_TRIES} times)" if _kernel_died_starting(exc) else ""
        raise BuildError(f"notebook {name} could not be executed{tries}: {type(exc).__name__}: {exc}") from None
    return time.perf_counter() - t0


def previous_times(figures_dir: str | os.PathLike = FIGURES_DIR) -> dict[str, float]:
    """Seconds per notebook of the last build (``build_times.json``), ``{}`` if there is none."""
    try:
        rec = json.loads((Path(figures_dir) / "build_times.json").read_text())
        return {k: float(v["seconds"]) for k, v in rec.get("notebooks", {}).items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


class _Estimate:
    """Time left of a notebook run, from the last build's per-notebook times (unknown ones: their median)."""

    def __init__(self, names: Sequence[str], previous: Mapping[str, float], jobs: int):
        known = sorted(previous[n] for n in names if n in previous)
        typical = known[len(known) // 2] if known else None
        self.todo = {n: previous.get(n, typical) for n in names}
        self.jobs = max(1, int(jobs))

    def left(self, finished: str) -> str:
        self.todo.pop(finished, None)
        if not self.todo:
            return ""
        if any(v is None for v in self.todo.values()):
            return f"  ({len(self.todo)} left)"
        return f"  ({len(self.todo)} left, about {sum(self.todo.values()) / self.jobs:.0f} s by the last build)"


def _execute_job(args: tuple[str, Mapping[str, Any], Path, Path]) -> tuple[str, float]:
    return args[0], _execute(*args)


def _execute_all(names: Sequence[str], parameters: Mapping[str, Any], out_dir: Path, notebooks_dir: Path,
                 jobs: int) -> Iterator[tuple[str, float]]:
    """``(name, seconds)`` of each notebook as it finishes, ``jobs`` at a time; the first failure stops all."""
    if jobs <= 1 or len(names) <= 1:
        for name in names:
            yield name, _execute(name, parameters, out_dir, notebooks_dir)
        return
    ctx = multiprocessing.get_context("fork")  # the parent's environment (BUILD_TIMES_ENV) and imports
    with ProcessPoolExecutor(max_workers=min(jobs, len(names)), mp_context=ctx) as pool:
        futures = [pool.submit(_execute_job, (n, dict(parameters), out_dir, notebooks_dir)) for n in names]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def run_notebooks(
    names: Sequence[str],
    *,
    parameters: Mapping[str, Any],
    notebooks_dir: str | os.PathLike = NOTEBOOKS_DIR,
    figures_dir: str | os.PathLike = FIGURES_DIR,
    replace_all: bool = True,
    extra_info: Mapping[str, Any] | None = None,
    jobs: int = 1,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Execute notebooks into a staging folder; only if all succeed, move them into ``figures_dir``.

    Parameters
    ----------
    names : sequence of str
        Notebook names (``notebooks/<name>.ipynb``) in execution order; ``environment`` should be
        last, because it reports this run's timings.
    parameters : mapping
        Papermill parameters given to every notebook: ``scenario`` (name or parameter-file path)
        and the ``-p`` overrides (already validated by :func:`handgrasp.config.load`).
    replace_all : bool
        ``True``: the staged folder replaces ``figures_dir`` as a whole (a full build).
        ``False`` (``--only``): only the executed notebooks are replaced; the others and their
        entries in ``build_times.json`` stay.
    extra_info : mapping, optional
        Extra fields for ``build_times.json`` (scenario, the study step's timing).
    jobs : int
        Notebooks executed at the same time (each on its own kernel); ``environment`` always runs
        alone, last. The executed notebooks do not depend on it.

    Returns
    -------
    dict
        The content written to ``figures_dir/build_times.json``.

    Raises
    ------
    BuildError
        Naming the notebook and the failing cell. ``figures_dir`` is then untouched.
    """
    notebooks_dir, figures_dir = Path(notebooks_dir), Path(figures_dir)
    for name in names:
        if not (notebooks_dir / f"{name}.ipynb").exists():
            known = ", ".join(sorted(p.stem for p in notebooks_dir.glob("*.ipynb")))
            raise BuildError(f"no notebook named {name!r} in {notebooks_dir} (known: {known})")
    figures_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".figures-staging-", dir=figures_dir.parent))
    previous: dict[str, Any] = {}
    if not replace_all and (figures_dir / "build_times.json").exists():
        try:
            previous = json.loads((figures_dir / "build_times.json").read_text())
        except ValueError:
            previous = {}
    info: dict[str, Any] = {"started": now(),
                            "notebooks": dict(previous.get("notebooks", {})) if not replace_all else {}}
    info.update(json.loads(json.dumps(dict(extra_info or {}), default=str)))
    times_path = staging / "build_times.json"
    old_env = os.environ.get(BUILD_TIMES_ENV)
    os.environ[BUILD_TIMES_ENV] = str(times_path)
    shown = " ".join(f"-p {k} {v!r}" for k, v in parameters.items())
    log(f"  notebooks: {len(names)}, {jobs} at a time{(', parameters ' + shown) if shown else ''}")
    eta = _Estimate(names, previous_times(figures_dir), jobs)

    def done(name: str, seconds: float) -> None:
        info["notebooks"][name] = {"seconds": round(seconds, 2), "parameters": dict(parameters), "finished": now()}
        log(f"  [{len(info['notebooks']) - len(kept):>2}/{len(names)}] {name:<28} {seconds:7.1f} s{eta.left(name)}")

    kept = set(info["notebooks"])
    try:
        # every notebook but the last (``environment``, which reports this run's timings) runs on its
        # own kernel, ``jobs`` at a time: a notebook only reads results, so the order does not matter
        alone = [n for n in names if n == ENVIRONMENT_NOTEBOOK]
        first, last = [n for n in names if n != ENVIRONMENT_NOTEBOOK], alone
        for name, seconds in _execute_all(first, parameters, staging, notebooks_dir, jobs):
            done(name, seconds)
        for name in last:
            write_json_atomic(info, times_path)  # so `environment` sees every notebook before it
            done(name, _execute(name, parameters, staging, notebooks_dir))
        info["finished"] = now()
        write_json_atomic(info, times_path)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        if old_env is None:
            os.environ.pop(BUILD_TIMES_ENV, None)
        else:
            os.environ[BUILD_TIMES_ENV] = old_env

    # All notebooks succeeded: now, and only now, touch figures_dir.
    if replace_all:
        old = figures_dir.with_name(f".figures-old-{os.getpid()}")
        if figures_dir.exists():
            os.replace(figures_dir, old)
        os.replace(staging, figures_dir)
        shutil.rmtree(old, ignore_errors=True)
    else:
        figures_dir.mkdir(exist_ok=True)
        for item in staging.iterdir():
            os.replace(item, figures_dir / item.name)
        shutil.rmtree(staging, ignore_errors=True)
    return info
