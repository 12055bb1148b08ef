"""``handgrasp build``: the cached study, every notebook, the HTML book, in one command."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import config, study
from ..errors import HandgraspError
from ..executor import default_workers
from . import facts as hfacts
from .html import build_html
from .pinning import FIGURES_DIR, pin_all
from .runner import ENVIRONMENT_NOTEBOOK, BuildError, notebook_order, run_notebooks, toc_notebooks, write_json_atomic

__all__ = ["build", "prerequisites", "scenario_parameter"]


def scenario_parameter(source: str | Path) -> str:
    """How a notebook is told the scenario: a named scenario as its name, a file as its absolute path."""
    p = Path(source)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return str(p.resolve())
    return str(source)


def prerequisites(scen: config.Scenario, names: Sequence[str], workers: int | None
                  ) -> dict[str, Callable[[], Any]]:
    """The computations behind the notebooks ``names`` beyond the study itself, by label (each cached).

    ``what_remains`` reads the study under the other template reading and the contact variants
    (which ``assumptions`` shares); ``search`` reads the design search; ``calibration`` the study at
    the fitted inputs (``params/calibrated.fit.json``) and at its near-best candidates.
    """
    from .. import search

    out: dict[str, Callable[[], Any]] = {}
    if "what_remains" in names:
        other = scen.replace(terminations=scen["other_reading"])
        out["study, other template reading"] = lambda: study.run_study(other, workers=workers, log=None,
                                                                         progress=False)
    if "what_remains" in names or "assumptions" in names:
        out["study, contact variants"] = lambda: study.run_variants(scen, study.CONTACT_VARIANTS, workers=workers)
    if "search" in names:
        out["design search"] = lambda: search.load_search(scen)
    if "calibration" in names:
        from ..calibration import fit

        calibrated = fit.calibrated_scenario(scen)
        out["study, calibrated reading"] = lambda: study.run_study(calibrated, workers=workers, log=None,
                                                                     progress=False)
        out["study, calibration spread"] = lambda: study.run_variants(scen, fit.spread_variants(), workers=workers)
    return out


def build(
    *,
    scenario: str | Path = "paper",
    overrides: Mapping[str, Any] | None = None,
    only: Sequence[str] | None = None,
    workers: int | None = None,
    jobs: int | None = None,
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
        Worker processes for the study and the results the notebooks read (default: all cores).
    jobs : int, optional
        Notebooks executed at the same time (default: all cores); the executed notebooks are the
        same for any number.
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
    jobs = default_workers() if jobs is None else int(jobs)
    if jobs < 1:
        raise BuildError(f"--jobs {jobs} is not allowed: expected an integer ≥ 1")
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
    # every other result a notebook reads, computed here once (each cached): a notebook then only
    # reads results, so notebooks can run side by side and none starts a computation of its own
    pre: dict[str, float] = {}
    for label, compute in prerequisites(scen, names, workers).items():
        t1 = time.perf_counter()
        try:
            compute()
        except HandgraspError:
            raise
        except (OSError, RuntimeError) as exc:
            raise BuildError(f"{label} ({scen.name}) failed: {type(exc).__name__}: {exc}") from exc
        pre[label] = round(time.perf_counter() - t1, 2)
        log(f"  {label:<44} {pre[label]:7.1f} s")
    study_info["prerequisites"] = pre
    parameters = {"scenario": scenario_parameter(scenario), **overrides}
    info = run_notebooks(names, parameters=parameters, replace_all=not only, jobs=jobs,
                         extra_info={"scenario": scen.name, "scenario_source": str(scenario),
                                     "overrides": overrides, "study": study_info, "workers": workers,
                                     "jobs": jobs}, log=log)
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
