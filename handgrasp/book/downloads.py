"""Download links on the book's pages: the results a page shows, the data it uses, its notebook.

A notebook page calls :func:`show_downloads` in a cell; it displays a Markdown list of MyST
``{download}`` roles whose targets are the real files (results of the study, ``data/*.csv`` with
their provenance records); the book's extension ends every notebook page with the notebook itself.
Sphinx copies each target into the built book (``_build/html/_downloads/``), so every link works
offline and from an archive, and a missing file fails the build (``-W``). The link text is the file
name, never the building machine's path.

The Markdown is rendered by MyST because ``book/_config.yml`` sets
``nb_render_markdown_format: myst``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..paths import BOOK_DIR, DATA_DIR, NOTEBOOKS_DIR

__all__ = ["RESULT_FILES", "result_file", "data_file", "download_role", "downloads_markdown", "show_downloads",
           "DOWNLOADS_TITLE"]

FIGURES_DIR = BOOK_DIR / "figures"
#: Heading of every download block (the HTML tests look for it).
DOWNLOADS_TITLE = "Downloads"

#: What each results file holds, by ``stage/name`` (:data:`handgrasp.study.OUTPUTS`).
RESULT_FILES: dict[str, str] = {
    "montecarlo/designs": "the Monte Carlo designs, one row per random hand: class, sign matrices, MIVs, grasp quality",
    "crossover/top_index": "the index fingers of highest MIV chosen for the crossover",
    "crossover/top_thumb": "the thumbs of highest MIV chosen for the crossover",
    "crossover/crossed": "every crossed hand with its grasp quality",
    "crossover/selected": "the hands the crossover passes to the optimisation",
    "step1/designs": "the optimised designs after step 1 (joint centres)",
    "step1/chains": "every step-1 chain, iteration by iteration",
    "step2/designs": "the optimised designs after step 2 (maximal tensions): routings, centres, tensions, GQ",
    "step2/chains": "every step-2 chain, iteration by iteration",
    "convergence/step1_chains": "the convergence runs of step 1 (eleven starts)",
    "convergence/step2_chains": "the convergence runs of step 2 (one chain per seed)",
    "convergence/stats": "convergence statistics",
    "human/human": "the human hand's numbers, with the SD interval of the cadaveric means",
    "human/draws": "the human hand recomputed for each draw of the cadaveric means within their SDs",
    "bands/bands": "the headline numbers of the same study with the other root seeds (the seed band)",
    "summary/summary": "every number of the study and the verdict of each claim (summary.json)",
    "summary/table": "the reproduction table, one row per claim (flat CSV)",
    "diagnostics/diagnostics": "step-2 diagnostics",
}


def _rel(path: Path, start: Path = FIGURES_DIR) -> str:
    return os.path.relpath(Path(path).resolve(), Path(start).resolve()).replace(os.sep, "/")


def download_role(path: str | os.PathLike, text: str | None = None, start: Path = FIGURES_DIR) -> str:
    """The MyST role linking ``path`` as a download, from a page in ``start`` (default ``book/figures``)."""
    p = Path(path)
    return f"{{download}}`{text or p.name} <{_rel(p, start)}>`"


def _size(path: Path) -> str:
    n = path.stat().st_size
    return f"{n / 1e6:.1f} MB" if n >= 1e6 else f"{max(n / 1e3, 0.1):.1f} kB"


def result_file(key: str, scenario: Any = "paper") -> Path:
    """The file of ``stage/name`` (e.g. ``"montecarlo/designs"``) in the scenario's results folder."""
    from .. import study  # deferred: the study package is heavy and not needed for data-only pages

    stage, _, name = key.partition("/")
    if stage not in study.OUTPUTS or name not in study.OUTPUTS[stage]:
        known = ", ".join(f"{s}/{n}" for s, files in study.OUTPUTS.items() for n in files)
        raise KeyError(f"no results file {key!r}; known: {known}")
    return study.stage_dir(stage, scenario) / study.OUTPUTS[stage][name]


def data_file(name: str, data_dir: str | os.PathLike = DATA_DIR) -> tuple[Path, Path, str]:
    """``(csv, provenance record, one-line description)`` of ``data/<name>``."""
    csv = Path(data_dir) / name
    prov = csv.with_name(csv.stem + ".provenance.json")
    if not csv.is_file() or not prov.is_file():
        raise FileNotFoundError(f"data file {csv.name} or its provenance record {prov.name} is missing")
    rec = json.loads(prov.read_text())
    what = rec.get("what") or rec.get("title") or ""
    src = rec.get("source")
    if isinstance(src, Mapping):
        src = src.get("citation") or src.get("key")
    if isinstance(src, str) and src:
        what = f"{what} Source: {src}" if what else f"Source: {src}"
    return csv, prov, " ".join(str(what).split())


def downloads_markdown(*, notebook: str | None = None, results: Sequence[str] = (), data: Sequence[str] = (),
                       scenario: Any = "paper", start: Path = FIGURES_DIR) -> str:
    """The Markdown block of download links (see :func:`show_downloads`)."""
    lines = [f"**{DOWNLOADS_TITLE}** (copied into this book; each results file has its provenance record "
             "with the commit, parameters hash, seed and SHA-256):", ""]
    for key in results:
        path = result_file(key, scenario)
        meta = path.with_name(path.name + ".meta.json")
        prov = f"; provenance {download_role(meta, start=start)}" if meta.exists() else ""
        text = f"{key.partition('/')[0]}/{path.name}"
        lines.append(f"* {download_role(path, text, start=start)} ({_size(path)}): {RESULT_FILES.get(key, key)}{prov}")
    for name in data:
        csv, prov, what = data_file(name)
        lines.append(f"* {download_role(csv, start=start)} (input data, {_size(csv)}), provenance "
                     f"{download_role(prov, start=start)}: {what}")
    if notebook:
        src = NOTEBOOKS_DIR / f"{notebook}.ipynb"
        if not src.is_file():
            raise FileNotFoundError(f"notebook {src.name} does not exist")
        lines.append(f"* the notebook: {download_role(src, f'notebooks/{notebook}.ipynb', start)} "
                     f"(`handgrasp build --only {notebook}` reruns it)")
    return "\n".join(lines) + "\n"


def show_downloads(params: Any = "paper", *, notebook: str | None = None, results: Sequence[str] = (),
                   data: Sequence[str] = ()) -> None:
    """Display the download links of a notebook page (results files, data files, the notebook).

    Parameters
    ----------
    params : Scenario or str
        The notebook's scenario (``P``): which results folder the files come from.
    notebook : str, optional
        Also link ``notebooks/<name>.ipynb`` (the book's extension already ends every notebook page
        with its notebook, so pages leave this out).
    results : sequence of str
        Results files as ``"stage/name"`` keys of :data:`RESULT_FILES`.
    data : sequence of str
        Input data files, ``data/<name>`` (each with its ``.provenance.json``).
    """
    from IPython.display import Markdown, display

    display(Markdown(downloads_markdown(notebook=notebook, results=results, data=data, scenario=params)))
