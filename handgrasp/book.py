"""The book pipeline: pin reference outputs, run notebooks with papermill, build the Jupyter Book.

Three jobs, one module, because they share the notebook conventions:

* :func:`pin` copies the outputs of the cells tagged ``nbval-check-output`` from a
  papermill-executed notebook into its committed source notebook and clears every
  other output, so ``pytest --nbval-lax`` compares exactly the pinned key numbers
  and the committed notebooks carry no churning output.
* :func:`run_notebooks` executes every notebook into a staging folder and only
  then replaces ``book/figures/``, so a failed run never leaves a half-updated book.
* :func:`build` chains the cached study, the notebooks and ``jupyter-book build``.

Command line: ``python -m handgrasp.book pin SRC EXECUTED`` and
``python -m handgrasp.book pin --all`` (the ``handgrasp`` console script routes
``handgrasp pin`` and ``handgrasp build`` here).
"""

from __future__ import annotations

import argparse
import ast
import datetime as _dt
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from .params import Bool, Int
from .paths import BOOK_DIR, NOTEBOOKS_DIR, ROOT

__all__ = [
    "PIN_TAG",
    "INJECTED_TAG",
    "PARAMETERS_TAG",
    "FIGURES_DIR",
    "cell_tags",
    "HTML_DIR",
    "BUILD_TIMES_ENV",
    "BuildError",
    "pin",
    "pin_all",
    "parse_value",
    "notebook_parameters",
    "quick_parameters",
    "toc_notebooks",
    "notebook_order",
    "run_notebooks",
    "build_html",
    "build",
    "ENVIRONMENT_SPEC",
    "read_lock",
    "package_table",
    "lock_check",
    "platform_info",
    "read_build_times",
    "build_times_table",
    "build_times_figure",
    "main",
]

#: Tag of the key-numbers cell whose outputs are committed and compared by nbval.
PIN_TAG = "nbval-check-output"
#: Tag papermill gives the cell it inserts after the ``parameters`` cell.
INJECTED_TAG = "injected-parameters"
#: Tag of the first code cell, holding the paper's values.
PARAMETERS_TAG = "parameters"
#: Executed notebooks shown by the book (generated, git-ignored).
FIGURES_DIR = BOOK_DIR / "figures"
#: Where ``jupyter-book build`` writes the HTML (``index.html`` is the entry page).
HTML_DIR = BOOK_DIR / "_build" / "html"
#: Environment variable through which the build tells the ``environment`` notebook
#: where this build's timings are (they are still in the staging folder when it runs).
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


def cell_tags(cell: Any) -> list[str]:
    """Tags of one notebook cell (``[]`` when it has none)."""
    return list(cell.get("metadata", {}).get("tags", []) or [])


def _read(path: Path):
    import nbformat

    try:
        return nbformat.read(str(path), as_version=4)
    except FileNotFoundError:
        raise FileNotFoundError(f"notebook {path} does not exist") from None
    except Exception as exc:  # nbformat raises several unrelated types for unreadable files
        raise ValueError(f"notebook {path} is not a readable .ipynb file: {exc}") from None


def _write_atomic(nb: Any, path: Path) -> None:
    """Write ``nb`` to ``path`` via a temporary file in the same folder, so a crash never truncates it."""
    import nbformat

    text = nbformat.writes(nb)
    if not text.endswith("\n"):
        text += "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def pin(src: str | os.PathLike, executed: str | os.PathLike) -> int:
    """Copy the pinned cells' outputs from a papermill run into the source notebook.

    Parameters
    ----------
    src : path
        Committed source notebook (``notebooks/<name>.ipynb``); rewritten in place.
    executed : path
        The same notebook executed by papermill (with or without ``-p`` overrides:
        papermill's ``injected-parameters`` cell is skipped when matching cells).

    Returns
    -------
    int
        Number of cells pinned (cells tagged ``nbval-check-output``).

    Raises
    ------
    ValueError
        If the two notebooks do not have the same cells (count or source differ:
        the executed copy is stale), if the source has no ``nbval-check-output``
        cell, or if a pinned cell in the executed copy has an error output or no
        execution count (it did not run).

    Notes
    -----
    Every other cell of ``src`` gets ``outputs = []`` and ``execution_count = None``;
    cell sources and metadata of ``src`` are kept as they are.
    """
    src, executed = Path(src), Path(executed)
    nb_src = _read(src)
    nb_run = _read(executed)
    run_cells = [c for c in nb_run.cells if INJECTED_TAG not in cell_tags(c)]
    if len(run_cells) != len(nb_src.cells):
        raise ValueError(
            f"cannot pin {src}: it has {len(nb_src.cells)} cells but {executed} has {len(run_cells)} "
            f"(not counting papermill's injected-parameters cell); re-run papermill on the current notebook"
        )
    n_pinned = 0
    for i, (cs, cr) in enumerate(zip(nb_src.cells, run_cells), start=1):
        if cs.cell_type != cr.cell_type or cs.source != cr.source:
            raise ValueError(
                f"cannot pin {src}: cell {i} differs from cell {i} of {executed} "
                f"(source or type changed); re-run papermill on the current notebook"
            )
        if cs.cell_type != "code":
            continue
        if PIN_TAG in cell_tags(cs):
            errors = [o for o in cr.get("outputs", []) if o.get("output_type") == "error"]
            if errors:
                raise ValueError(
                    f"cannot pin {src}: pinned cell {i} failed in {executed} "
                    f"({errors[0].get('ename')}: {errors[0].get('evalue')})"
                )
            if cr.get("execution_count") is None:
                raise ValueError(
                    f"cannot pin {src}: pinned cell {i} has no execution_count in {executed} (it was not executed)"
                )
            cs.outputs = cr.get("outputs", [])
            cs.execution_count = cr.execution_count
            n_pinned += 1
        else:
            cs.outputs = []
            cs.execution_count = None
    if n_pinned == 0:
        raise ValueError(f"cannot pin {src}: no code cell is tagged {PIN_TAG!r} (the key-numbers cell)")
    _write_atomic(nb_src, src)
    return n_pinned


def pin_all(figures_dir: str | os.PathLike = FIGURES_DIR, notebooks_dir: str | os.PathLike = NOTEBOOKS_DIR) -> list[str]:
    """Re-pin every ``notebooks/<name>.ipynb`` from ``book/figures/<name>.ipynb``.

    Use after a paper-scale ``handgrasp build`` (the book then shows exactly what is
    pinned).  Refuses when the last build was not at paper scale, because pinning
    quick-mode or overridden numbers would silently change the regression reference.

    Returns
    -------
    list of str
        Names of the notebooks pinned.
    """
    figures_dir, notebooks_dir = Path(figures_dir), Path(notebooks_dir)
    times_file = figures_dir / "build_times.json"
    if not times_file.exists():
        raise FileNotFoundError(f"{times_file} does not exist: run `handgrasp build` (paper scale) first")
    info = json.loads(times_file.read_text())
    if info.get("quick") or any(nb.get("parameters") for nb in info.get("notebooks", {}).values()):
        raise ValueError(
            f"the last build ({times_file}) used --quick or -p overrides; pin only a paper-scale build "
            f"(`handgrasp build` without options)"
        )
    pinned = []
    for src in sorted(notebooks_dir.glob("*.ipynb")):
        executed = figures_dir / src.name
        if not executed.exists():
            raise FileNotFoundError(f"{executed} does not exist: run `handgrasp build` first")
        pin(src, executed)
        pinned.append(src.stem)
    return pinned


# --------------------------------------------------------------------------- parameters


def parse_value(text: str) -> Any:
    """Parse a ``-p NAME VALUE`` value as papermill's command line does.

    ``True``/``False`` → bool, ``None`` → None, then int, then float, else the string itself.
    """
    if text == "True":
        return True
    if text == "False":
        return False
    if text == "None":
        return None
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _parameters_cell(nb: Any) -> Any | None:
    for cell in nb.cells:
        if cell.cell_type == "code" and PARAMETERS_TAG in cell_tags(cell):
            return cell
    return None


def notebook_parameters(path: str | os.PathLike) -> dict[str, Any]:
    """Names and default values assigned in a notebook's ``parameters`` cell.

    Values that are not Python literals are reported as their source text.
    """
    nb = _read(Path(path))
    cell = _parameters_cell(nb)
    if cell is None:
        return {}
    out: dict[str, Any] = {}
    for node in ast.parse(cell.source).body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
        for t in targets:
            if isinstance(t, ast.Name) and getattr(node, "value", None) is not None:
                try:
                    out[t.id] = ast.literal_eval(node.value)
                except ValueError:
                    out[t.id] = ast.get_source_segment(cell.source, node.value)
    return out


def quick_parameters(path: str | os.PathLike) -> dict[str, Any]:
    """The notebook's quick-mode overrides, ``metadata["handgrasp"]["quick"]`` (``{}`` if none)."""
    nb = _read(Path(path))
    quick = nb.metadata.get("handgrasp", {}).get("quick", {}) or {}
    if not isinstance(quick, Mapping):
        raise ValueError(f"{path}: metadata.handgrasp.quick must be a mapping of parameter → value, got {quick!r}")
    return dict(quick)


# --------------------------------------------------------------------------- order


def toc_notebooks(toc: str | os.PathLike = BOOK_DIR / "_toc.yml") -> list[str]:
    """Names of the notebooks listed in ``_toc.yml`` (entries ``figures/<name>``), in book order."""
    import yaml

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


# --------------------------------------------------------------------------- running


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value, default=str))


def _write_json_atomic(obj: Any, path: Path) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(obj, fh, indent=1, sort_keys=True)
        fh.write("\n")
    os.replace(tmp, path)


def _execute(name: str, params: Mapping[str, Any], out_dir: Path, notebooks_dir: Path) -> float:
    """Run one notebook with papermill into ``out_dir``; return wall seconds or raise BuildError."""
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    src = notebooks_dir / f"{name}.ipynb"
    t0 = time.perf_counter()
    try:
        pm.execute_notebook(
            str(src),
            str(out_dir / f"{name}.ipynb"),
            parameters=dict(params),
            kernel_name="python3",
            cwd=str(ROOT),
            progress_bar=False,
            log_output=False,
        )
    except PapermillExecutionError as exc:
        evalue = str(exc.evalue).strip().splitlines()
        raise BuildError(
            f"notebook {name} failed in cell In [{exc.exec_count}] (cell {exc.cell_index + 1} of the executed copy): "
            f"{exc.ename}: {' '.join(evalue)[:2000]}"
        ) from None
    except Exception as exc:  # kernel died, bad notebook, ... : name the notebook and stop
        raise BuildError(f"notebook {name} could not be executed: {type(exc).__name__}: {exc}") from None
    return time.perf_counter() - t0


def plan_parameters(
    names: Sequence[str],
    *,
    quick: bool = False,
    overrides: Mapping[str, Any] | None = None,
    notebooks_dir: str | os.PathLike = NOTEBOOKS_DIR,
) -> dict[str, dict[str, Any]]:
    """The papermill parameters of each notebook: quick-mode dict (if ``quick``), then ``-p`` overrides.

    An override applies to every notebook whose ``parameters`` cell assigns that name.

    Raises
    ------
    BuildError
        If a notebook does not exist, or an override names a parameter no selected notebook has.
    """
    notebooks_dir = Path(notebooks_dir)
    overrides = dict(overrides or {})
    plan: dict[str, dict[str, Any]] = {}
    used: set[str] = set()
    for name in names:
        src = notebooks_dir / f"{name}.ipynb"
        if not src.exists():
            known = ", ".join(sorted(p.stem for p in notebooks_dir.glob("*.ipynb")))
            raise BuildError(f"no notebook named {name!r} in {notebooks_dir} (known: {known})")
        defaults = notebook_parameters(src)
        params = quick_parameters(src) if quick else {}
        for key, value in overrides.items():
            if key in defaults:
                params[key] = value
                used.add(key)
        plan[name] = params
    unused = sorted(set(overrides) - used)
    if unused:
        raise BuildError(
            f"-p {unused[0]}: no selected notebook has a parameter named {unused[0]!r} "
            f"(selected: {', '.join(names)})"
        )
    return plan


def run_notebooks(
    names: Sequence[str],
    *,
    quick: bool = False,
    overrides: Mapping[str, Any] | None = None,
    notebooks_dir: str | os.PathLike = NOTEBOOKS_DIR,
    figures_dir: str | os.PathLike = FIGURES_DIR,
    replace_all: bool = True,
    extra_info: Mapping[str, Any] | None = None,
    log=print,
) -> dict[str, Any]:
    """Execute notebooks into a staging folder; only if all succeed, move them into ``figures_dir``.

    Parameters
    ----------
    names : sequence of str
        Notebook names (``notebooks/<name>.ipynb``) in execution order; ``environment``
        should be last, because it reports this run's timings.
    quick : bool
        Pass each notebook's ``metadata.handgrasp.quick`` dict as papermill parameters.
    overrides : mapping, optional
        ``-p`` overrides.  Each applies to every notebook whose ``parameters`` cell
        assigns that name (the others are left alone); a name no selected notebook
        has is an error (it is almost certainly a typo).
    replace_all : bool
        ``True``: the staged folder replaces ``figures_dir`` as a whole (a full build).
        ``False`` (``--only``): only the executed notebooks are replaced; the others
        and their entries in ``build_times.json`` stay.
    extra_info : mapping, optional
        Extra fields for ``build_times.json`` (e.g. the study step's timing).

    Returns
    -------
    dict
        The content written to ``figures_dir/build_times.json``.

    Raises
    ------
    BuildError
        Naming the notebook and the failing cell.  ``figures_dir`` is then untouched.
    """
    notebooks_dir, figures_dir = Path(notebooks_dir), Path(figures_dir)
    overrides = dict(overrides or {})
    plan = plan_parameters(names, quick=quick, overrides=overrides, notebooks_dir=notebooks_dir)

    figures_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".figures-staging-", dir=figures_dir.parent))
    previous: dict[str, Any] = {}
    if not replace_all and (figures_dir / "build_times.json").exists():
        try:
            previous = json.loads((figures_dir / "build_times.json").read_text())
        except ValueError:
            previous = {}
    info: dict[str, Any] = {
        "config": "quick" if quick else "paper",
        "quick": bool(quick),
        "overrides": _jsonable(overrides),
        "started": _now(),
        "notebooks": dict(previous.get("notebooks", {})) if not replace_all else {},
    }
    info.update(_jsonable(dict(extra_info or {})))
    times_path = staging / "build_times.json"
    old_env = os.environ.get(BUILD_TIMES_ENV)
    os.environ[BUILD_TIMES_ENV] = str(times_path)
    try:
        for name in names:
            _write_json_atomic(info, times_path)  # so `environment` sees every notebook before it
            params = plan[name]
            shown = " ".join(f"-p {k} {v!r}" for k, v in params.items())
            log(f"  running {name} {shown}".rstrip())
            seconds = _execute(name, params, staging, notebooks_dir)
            info["notebooks"][name] = {"seconds": round(seconds, 2), "parameters": _jsonable(params), "finished": _now()}
            log(f"  {name:<32} {seconds:7.1f} s")
        info["finished"] = _now()
        _write_json_atomic(info, times_path)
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


def _jupyter_book() -> str:
    exe = Path(sys.executable).parent / "jupyter-book"
    if exe.exists():
        return str(exe)
    found = shutil.which("jupyter-book")
    if not found:
        raise BuildError("jupyter-book is not installed in this environment (run the README's setup command)")
    return found


def build_html(book_dir: str | os.PathLike = BOOK_DIR, *, full: bool = True, log=print) -> float:
    """``jupyter-book build book --builder html -W -n --keep-going``; return wall seconds.

    On failure the built site is marked as failed (its ``index.html`` is removed and
    ``BUILD_FAILED.txt`` written), so a stale or half-built book never looks complete.
    """
    book_dir = Path(book_dir)
    html = book_dir / "_build" / "html"
    cmd = [_jupyter_book(), "build", str(book_dir), "--builder", "html", "-W", "-n", "--keep-going"]
    if full:
        cmd.append("--all")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    marker = html / "BUILD_FAILED.txt"
    if proc.returncode != 0:
        lines = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr).strip().splitlines()
        problems = [ln for ln in lines if "WARNING" in ln or "ERROR" in ln or "Error" in ln]
        html.mkdir(parents=True, exist_ok=True)
        (html / "index.html").unlink(missing_ok=True)
        marker.write_text(
            f"The last book build failed ({_now()}); this folder is NOT a complete book.\n"
            f"Command: {' '.join(cmd)}\n\n" + "\n".join(lines[-200:]) + "\n"
        )
        detail = "\n".join(problems[-20:] or lines[-30:])
        raise BuildError(
            f"jupyter-book build failed (rc={proc.returncode}); book/_build/html is marked failed "
            f"(index.html removed, see {marker})\n{detail}",
            figures_updated=True,
        )
    marker.unlink(missing_ok=True)
    log(f"  book built in {seconds:.1f} s → {html / 'index.html'}")
    return seconds


def _run_study(quick: bool, workers: int | None, log=print) -> dict[str, Any]:
    """Run ``handgrasp.study.run_study`` (it caches its results, so an unchanged study is not rerun)."""
    from . import study

    config = "quick" if quick else "paper"
    t0 = time.perf_counter()
    try:
        study.run_study(config=config, workers=workers)
    except Exception as exc:
        raise BuildError(f"study ({config}) failed: {type(exc).__name__}: {exc}") from exc
    seconds = time.perf_counter() - t0
    log(f"  study ({config}, cached results reused when present) {seconds:7.1f} s")
    return {"ran": True, "config": config, "workers": workers, "seconds": round(seconds, 2)}


def build(
    *,
    quick: bool = False,
    only: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
    workers: int | None = None,
    html: bool = True,
    pin_after: bool = False,
    log=print,
) -> dict[str, Any]:
    """The whole pipeline: cached study → every notebook (papermill) → the HTML book.

    Parameters
    ----------
    quick : bool
        Study in its ``quick`` configuration and notebooks with their quick-mode overrides.
    only : sequence of str, optional
        Run only these notebooks (plus ``environment``, which documents the run); the
        other notebooks' previous outputs in ``book/figures/`` are kept.
    overrides : mapping, optional
        ``-p`` values; see :func:`run_notebooks`.
    workers : int, optional
        Worker processes for the study (notebooks run one after another).
    html : bool
        Build the HTML book after the notebooks.
    pin_after : bool
        Re-pin every source notebook from ``book/figures/`` afterwards (paper scale, full build only).

    Returns
    -------
    dict
        The build record (also in ``book/figures/build_times.json``).
    """
    t_all = time.perf_counter()
    if pin_after and (quick or only or overrides):
        raise BuildError("--pin needs a full paper-scale build (no --quick, --only or -p)")
    order = notebook_order()
    if only:
        unknown = [n for n in only if n not in order]
        if unknown:
            raise BuildError(f"--only {unknown[0]}: no notebook notebooks/{unknown[0]}.ipynb (known: {', '.join(order)})")
        names = [n for n in order if n in set(only)]
        if ENVIRONMENT_NOTEBOOK in order and ENVIRONMENT_NOTEBOOK not in names:
            names.append(ENVIRONMENT_NOTEBOOK)
    else:
        names = order
    log(f"handgrasp build: {'quick' if quick else 'paper'} scale, {len(names)} notebook(s)")
    plan_parameters(names, quick=quick, overrides=overrides)  # bad -p / --only fail before the study runs
    in_toc = set(toc_notebooks())
    for name in names:
        if name not in in_toc:
            log(f"  note: {name} is not in book/_toc.yml; it is executed but not shown in the book")
    study_info = _run_study(quick, workers, log=log)
    info = run_notebooks(
        names,
        quick=quick,
        overrides=overrides,
        replace_all=not only,
        extra_info={"study": study_info, "workers": workers},
        log=log,
    )
    if html:
        missing = [n for n in toc_notebooks() if not (FIGURES_DIR / f"{n}.ipynb").exists()]
        if missing:
            raise BuildError(
                f"book not built: book/figures/ has no output for {', '.join(missing)}; "
                f"run `handgrasp build` without --only",
                figures_updated=True,
            )
        info["book_seconds"] = round(build_html(full=not only, log=log), 2)
        _write_json_atomic(info, FIGURES_DIR / "build_times.json")
    if pin_after:
        for name in pin_all():
            log(f"  pinned notebooks/{name}.ipynb")
    log(f"handgrasp build: done in {time.perf_counter() - t_all:.1f} s")
    return info


# --------------------------------------------------------------------------- environment page

#: Parameters of the ``environment`` notebook.
ENVIRONMENT_SPEC = {
    "timing_digits": Int(0, 3),  # decimals of the build-time table
    "show_all_locked": Bool(),  # list every locked package, not only those imported in the kernel
}


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def read_lock(path: str | os.PathLike = ROOT / "environment.lock") -> dict[str, str]:
    """``{normalised package name: version}`` of the ``name==version`` lines of a hashed lock."""
    out: dict[str, str] = {}
    for line in Path(path).read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(\[[^\]]*\])?==([^\s;\\]+)", line)
        if m:
            out[_norm(m.group(1))] = m.group(3)
    return out


def _installed() -> dict[str, str]:
    from importlib import metadata

    return {_norm(d.metadata["Name"]): d.version for d in metadata.distributions() if d.metadata["Name"]}


def _imported() -> set[str]:
    from importlib import metadata

    top = {m.split(".")[0] for m in list(sys.modules)}
    dists = metadata.packages_distributions()
    return {_norm(d) for t in top for d in dists.get(t, [])}


def package_table(show_all: bool = False, lock: str | os.PathLike = ROOT / "environment.lock"):
    """Table (pandas DataFrame) of locked packages: locked version, installed version, imported now.

    Parameters
    ----------
    show_all : bool
        ``False``: only the packages imported in this Python process (the ones the
        notebooks actually used); ``True``: every package of the lock.
    """
    import pandas as pd

    locked, installed, imported = read_lock(lock), _installed(), _imported()
    rows = []
    for name in sorted(locked):
        if not show_all and name not in imported:
            continue
        have = installed.get(name)
        rows.append(
            {
                "package": name,
                "locked": locked[name],
                "installed": have or "missing",
                "matches lock": have == locked[name],
                "imported": name in imported,
            }
        )
    return pd.DataFrame(rows).set_index("package")


def lock_check(lock: str | os.PathLike = ROOT / "environment.lock") -> dict[str, int]:
    """Counts for the pinned key numbers: locked packages, how many are missing or at another version."""
    locked, installed = read_lock(lock), _installed()
    missing = sum(1 for n in locked if n not in installed)
    mismatched = sum(1 for n, v in locked.items() if n in installed and installed[n] != v)
    return {"locked_packages": len(locked), "locked_missing": missing, "locked_mismatched": mismatched}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def platform_info() -> dict[str, Any]:
    """Python, operating system, CPU and git state of the process that ran the notebooks."""
    from . import __version__
    from .provenance import git_state

    git = git_state()
    return {
        "handgrasp": __version__,
        "git commit": git["commit"],
        "uncommitted changes (dirty)": git["dirty"],
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "python executable": sys.executable,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": _cpu_model(),
        "logical cpus": os.cpu_count(),
    }


def read_build_times(path: str | os.PathLike | None = None) -> dict[str, Any]:
    """The current build's record: ``$HANDGRASP_BUILD_TIMES`` during a build, else ``book/figures/build_times.json``.

    Returns ``{}`` when no build has run yet (e.g. the notebook run by hand or by nbval).
    """
    p = Path(path or os.environ.get(BUILD_TIMES_ENV) or FIGURES_DIR / "build_times.json")
    if not p.exists():
        return {}
    return json.loads(p.read_text())


def build_times_table(info: Mapping[str, Any], digits: int = 1):
    """Per-notebook wall time and parameters of a build record (pandas DataFrame)."""
    import pandas as pd

    rows = []
    study = info.get("study") or {}
    if study.get("ran"):
        rows.append({"step": f"study ({study.get('config')})", "seconds": round(float(study["seconds"]), digits), "parameters": ""})
    for name, nb in info.get("notebooks", {}).items():
        params = nb.get("parameters") or {}
        rows.append(
            {
                "step": name,
                "seconds": round(float(nb["seconds"]), digits),
                "parameters": ", ".join(f"{k}={v!r}" for k, v in params.items()) or "paper defaults",
            }
        )
    if not rows:
        note = "(no earlier step in this build)" if info else "(no build record: run `handgrasp build`)"
        return pd.DataFrame({"step": [note], "seconds": [None], "parameters": [""]}).set_index("step")
    return pd.DataFrame(rows).set_index("step")


def build_times_figure(info: Mapping[str, Any]):
    """Horizontal bar chart of the wall seconds per build step (matplotlib Figure).

    Steps without a record give an empty chart with a note, never an error, so the
    environment page can be run by hand before any build.
    """
    import matplotlib.pyplot as plt

    table = build_times_table(info)
    steps = [s for s, v in zip(table.index, table["seconds"]) if v is not None]
    secs = [float(v) for v in table["seconds"] if v is not None]
    fig, ax = plt.subplots(figsize=(6.4, 0.45 * max(len(steps), 2) + 1.2))
    if steps:
        ax.barh(steps[::-1], secs[::-1], color="#4c72b0")
        for y, v in enumerate(secs[::-1]):
            ax.text(v, y, f" {v:.1f} s", va="center", fontsize=8)
        ax.set_xlim(0, max(secs) * 1.25 if max(secs) > 0 else 1)
    else:
        note = "no earlier step in this build" if info else "no build record yet: run `handgrasp build`"
        ax.text(0.5, 0.5, note, ha="center", va="center", transform=ax.transAxes)
        ax.set_yticks([])
    ax.set_xlabel("wall time (s)")
    ax.set_title(f"handgrasp build ({info.get('config', 'no build')}): time per step", fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- command line


class _ParamAction(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        name, value = values
        items = list(getattr(namespace, self.dest) or [])  # never mutate the shared default
        items.append((name, parse_value(value)))
        setattr(namespace, self.dest, items)


def _cmd_build(args: argparse.Namespace) -> int:
    overrides = dict(args.param)
    try:
        build(
            quick=args.quick,
            only=args.only or None,
            overrides=overrides,
            workers=args.workers,
            html=not args.no_html,
            pin_after=args.pin,
        )
    except BuildError as exc:
        print(f"handgrasp build FAILED: {exc}", file=sys.stderr)
        if exc.figures_updated:
            print("book/figures/ holds this run's executed notebooks; fix the book and rerun.", file=sys.stderr)
        else:
            print("book/figures/ and book/_build/html were left as they were.", file=sys.stderr)
        return 1
    return 0


def add_build_parser(sub: Any) -> None:
    """Register the ``build`` subcommand on an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "build",
        help="run the study, every notebook (papermill) and build the book",
        description="Run the cached study, execute every notebooks/*.ipynb with papermill (paper-scale "
        "defaults) into a staging folder, move them into book/figures/ only if all succeed, then build "
        "the HTML book (book/_build/html/index.html) with warnings as errors.",
    )
    p.add_argument("--quick", action="store_true", help="small study and each notebook's metadata.handgrasp.quick overrides")
    p.add_argument("--only", nargs="+", metavar="NAME", default=[], help="run only these notebooks (and environment)")
    p.add_argument(
        "-p", "--parameter", dest="param", nargs=2, metavar=("NAME", "VALUE"), action=_ParamAction, default=[],
        help="override a parameter in every selected notebook that has it (value parsed like papermill: "
        "True/False/None, int, float, else string); repeatable",
    )
    p.add_argument("--workers", type=int, default=None, help="worker processes for the study (default: its own)")
    p.add_argument("--no-html", action="store_true", help="run the notebooks but do not build the book")
    p.add_argument("--pin", action="store_true", help="afterwards re-pin every notebook's key numbers (full paper-scale build only)")
    p.set_defaults(func=_cmd_build)



def _cmd_pin(args: argparse.Namespace) -> int:
    if args.all:
        if args.src or args.executed:
            raise SystemExit("pin: give either --all or SRC EXECUTED, not both")
        for name in pin_all():
            print(f"pinned notebooks/{name}.ipynb from book/figures/{name}.ipynb")
        return 0
    if not (args.src and args.executed):
        raise SystemExit("pin: give SRC EXECUTED (source notebook, papermill output) or --all")
    n = pin(args.src, args.executed)
    overrides = _read(Path(args.executed)).metadata.get("papermill", {}).get("parameters") or {}
    if overrides:
        print(
            f"warning: {args.executed} was run with parameter overrides {overrides}; the pinned numbers "
            f"will not match the notebook's defaults and nbval will fail",
            file=sys.stderr,
        )
    print(f"pinned {n} cell(s) of {args.src} from {args.executed}; all other outputs cleared")
    return 0


def add_pin_parser(sub: Any) -> None:
    """Register the ``pin`` subcommand on an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "pin",
        help="copy the nbval-check-output cells' outputs from an executed notebook into its source",
        description="Copy outputs + execution_count of the cells tagged nbval-check-output from a "
        "papermill-executed notebook into the source notebook; clear every other cell's outputs.",
    )
    p.add_argument("src", nargs="?", help="source notebook, e.g. notebooks/fig1_human_hand.ipynb (rewritten)")
    p.add_argument("executed", nargs="?", help="papermill output of that notebook")
    p.add_argument("--all", action="store_true", help="re-pin every notebook from book/figures/ (after a paper-scale build)")
    p.set_defaults(func=_cmd_pin)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m handgrasp.book pin ...``."""
    parser = argparse.ArgumentParser(prog="python -m handgrasp.book")
    sub = parser.add_subparsers(dest="command", required=True)
    add_pin_parser(sub)
    add_build_parser(sub)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
