"""Pinning the nbval reference outputs of the notebooks.

:func:`pin` copies the outputs of the cells tagged ``nbval-check-output`` from a papermill-executed
notebook into its committed source notebook and clears every other output, so
``pytest --nbval-lax`` compares exactly the pinned key numbers and the committed notebooks carry no
churning output.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from ..paths import BOOK_DIR, NOTEBOOKS_DIR
from ..storage import atomic_write_text

__all__ = ["PIN_TAG", "INJECTED_TAG", "PARAMETERS_TAG", "FIGURES_DIR", "cell_tags", "read_notebook",
           "write_notebook", "pin", "pin_all"]

#: Tag of the key-numbers cell whose outputs are committed and compared by nbval.
PIN_TAG = "nbval-check-output"
#: Tag papermill gives the cell it inserts after the ``parameters`` cell.
INJECTED_TAG = "injected-parameters"
#: Tag of the first code cell.
PARAMETERS_TAG = "parameters"
#: Executed notebooks shown by the book (generated, git-ignored).
FIGURES_DIR = BOOK_DIR / "figures"


def cell_tags(cell: Any) -> list[str]:
    """Tags of one notebook cell (``[]`` when it has none)."""
    return list(cell.get("metadata", {}).get("tags", []) or [])


def read_notebook(path: Path) -> Any:
    """A notebook file (nbformat v4); errors name the file."""
    import nbformat  # imported here, as papermill is: a book page's kernel does not read notebooks

    try:
        return nbformat.read(str(path), as_version=4)
    except FileNotFoundError:
        raise FileNotFoundError(f"notebook {path} does not exist") from None
    except Exception as exc:  # nbformat raises several unrelated types for unreadable files
        raise ValueError(f"notebook {path} is not a readable .ipynb file: {exc}") from None


def write_notebook(nb: Any, path: Path) -> None:
    """Write ``nb`` to ``path`` atomically (a crash never truncates it)."""
    import nbformat

    text = nbformat.writes(nb)
    if not text.endswith("\n"):
        text += "\n"
    atomic_write_text(path, text)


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
    nb_src = read_notebook(src)
    nb_run = read_notebook(executed)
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
    write_notebook(nb_src, src)
    return n_pinned


def pin_all(figures_dir: str | os.PathLike = FIGURES_DIR,
            notebooks_dir: str | os.PathLike = NOTEBOOKS_DIR) -> list[str]:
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
    if info.get("scenario") != "paper" or info.get("overrides"):
        raise ValueError(
            f"the last build ({times_file}) used scenario {info.get('scenario')!r} with overrides "
            f"{info.get('overrides') or {}}; pin only a paper-scale build (`handgrasp build` without options)"
        )
    pinned = []
    for src in sorted(notebooks_dir.glob("*.ipynb")):
        executed = figures_dir / src.name
        if not executed.exists():
            raise FileNotFoundError(f"{executed} does not exist: run `handgrasp build` first")
        pin(src, executed)
        pinned.append(src.stem)
    return pinned
