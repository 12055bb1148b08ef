"""``handgrasp build``: the cached study, every notebook, the HTML book, in one command."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import config, study
from ..errors import HandgraspError
from . import facts as hfacts
from .html import build_html
from .pinning import FIGURES_DIR, pin_all
from .runner import ENVIRONMENT_NOTEBOOK, BuildError, notebook_order, run_notebooks, toc_notebooks, write_json_atomic

__all__ = ["build", "scenario_parameter"]


def scenario_parameter(source: str | Path) -> str:
    """How a notebook is told the scenario: a named scenario as its name, a file as its absolute path."""
    p = Path(source)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return str(p.resolve())
    return str(source)


def build(
    *,
    scenario: str | Path = "paper",
    overrides: Mapping[str, Any] | None = None,
    only: Sequence[str] | None = None,
    workers: int | None = None,
    html: bool = True,
    pin_after: bool = False,
    archive: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """The whole pipeline: cached study → every notebook (papermill) → the HTML book.

    Parameters
    ----------
    scenario : str or Path
        ``paper`` (default), ``quick``, or a parameter file (``-f my.yaml``).
    overrides : mapping, optional
        ``-p`` values, applied on top of the scenario everywhere (study and notebooks).
    only : sequence of str, optional
        Run only these notebooks (plus ``environment``, which documents the run); the other
        notebooks' previous outputs in ``book/figures/`` are kept.
    workers : int, optional
        Worker processes for the study (notebooks run one after another).
    html : bool
        Build the HTML book after the notebooks.
    pin_after : bool
        Re-pin every source notebook from ``book/figures/`` afterwards (paper scale, full build only).
    archive : bool
        Afterwards write the dated archive of the book, its results and data
        (:func:`handgrasp.book.archive.archive`; needs ``html``).

    Returns
    -------
    dict
        The build record (also in ``book/figures/build_times.json``).

    Raises
    ------
    ParameterError
        A bad parameter file, name or value (before any work).
    BuildError
        A failing step, naming it.
    """
    t_all = time.perf_counter()
    overrides = dict(overrides or {})
    scen = config.load(scenario, **overrides)  # a bad file or -p fails here, before any work
    if pin_after and (scen.name != "paper" or only or overrides):
        raise BuildError("--pin needs a full paper-scale build (no --quick, -f, --only or -p)")
    if archive and not html:
        raise BuildError("--archive needs the HTML book (drop --no-html)")
    order = notebook_order()
    if only:
        unknown = [n for n in only if n not in order]
        if unknown:
            raise BuildError(f"--only {unknown[0]}: no notebook notebooks/{unknown[0]}.ipynb "
                             f"(known: {', '.join(order)})")
        names = [n for n in order if n in set(only)]
        if ENVIRONMENT_NOTEBOOK in order and ENVIRONMENT_NOTEBOOK not in names:
            names.append(ENVIRONMENT_NOTEBOOK)
    else:
        names = order
    log(f"handgrasp build: scenario {scen.name} ({scen.source}), {len(names)} notebook(s)")
    in_toc = set(toc_notebooks())
    for name in names:
        if name not in in_toc:
            log(f"  note: {name} is not in book/_toc.yml; it is executed but not shown in the book")
    t0 = time.perf_counter()
    try:
        study.run_study(scen, workers=workers)
    except HandgraspError:
        raise
    except (OSError, RuntimeError) as exc:
        raise BuildError(f"study ({scen.name}) failed: {type(exc).__name__}: {exc}") from exc
    study_info = {"ran": True, "scenario": scen.name, "workers": workers,
                  "seconds": round(time.perf_counter() - t0, 2)}
    log(f"  study ({scen.name}, cached results reused when present) {study_info['seconds']:7.1f} s")
    parameters = {"scenario": scenario_parameter(scenario), **overrides}
    info = run_notebooks(names, parameters=parameters, replace_all=not only,
                         extra_info={"scenario": scen.name, "scenario_source": str(scenario),
                                     "overrides": overrides, "study": study_info, "workers": workers}, log=log)
    try:  # the verdict box and badges of the book are read from this file, never typed
        hfacts.write_facts(hfacts.collect(scen, overrides=overrides))
    except (OSError, KeyError, ValueError, HandgraspError) as exc:
        raise BuildError(f"could not read the study's summary for the book's verdict box: "
                         f"{type(exc).__name__}: {exc}", figures_updated=True) from exc
    if html:
        missing = [n for n in toc_notebooks() if not (FIGURES_DIR / f"{n}.ipynb").exists()]
        if missing:
            raise BuildError(f"book not built: book/figures/ has no output for {', '.join(missing)}; "
                             "run `handgrasp build` without --only", figures_updated=True)
        info["book_seconds"] = round(build_html(full=not only, log=log), 2)
        write_json_atomic(info, FIGURES_DIR / "build_times.json")
    if pin_after:
        for name in pin_all():
            log(f"  pinned notebooks/{name}.ipynb")
    if archive:
        from .archive import archive as write_archive

        info["archive"] = str(write_archive(log=log))
    log(f"handgrasp build: done in {time.perf_counter() - t_all:.1f} s")
    return info
