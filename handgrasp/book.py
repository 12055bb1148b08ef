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
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any, Sequence

from .paths import BOOK_DIR, NOTEBOOKS_DIR

__all__ = [
    "PIN_TAG",
    "INJECTED_TAG",
    "PARAMETERS_TAG",
    "FIGURES_DIR",
    "cell_tags",
    "pin",
    "pin_all",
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
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
