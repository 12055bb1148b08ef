"""The whole study under other modelling choices: every headline number per variant.

A *variant* is a scenario with a few parameters changed (a contact point further back on the
distal link, another template preset, …). :func:`run_variants` runs each as its own cached study
(``<results>/<scenario>-variants/<variant>/``) up to its summary, without a seed band or human SD
draws (they do not depend on the changed parameters, or would multiply the cost), and returns the
numbers side by side, the base scenario's own study first.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from .. import config
from ..errors import ParameterError
from ..executor import default_workers, map_ordered
from .runner import read_outputs, results_root, run_study, scenario_of

__all__ = ["variant_scenario", "run_variants", "CONTACT_VARIANTS", "CADAVER_VARIANT"]

def _both(**changes: float) -> dict[str, float]:
    """A contact change applied to both fingers: ``contact_position=0.75`` sets ``index_`` and ``thumb_``."""
    return {f"{f}_{k}": v for k, v in changes.items() for f in config.FINGERS}


def _preset_changes(name: str) -> dict[str, float]:
    """The robot posture and contact parameters in which the preset ``name`` departs from the default."""
    preset = config.load(name)
    keys = [k for f in config.FINGERS for k in config.POSTURE_KEYS[f]] + list(config.CONTACT_KEYS)
    return {k: preset[k] for k in keys if preset[k] != config.PAPER[k]}


#: The posture and contact variants of the posture sensitivity (gap G1), around the default (the Fig. 2
#: reading): release 0.2.0's reading (the cadaver posture, contacts at the tips, ``params/cadaver.yaml``),
#: both contacts moved to the end and back to three quarters of the distal link, and both normals
#: perpendicular to it.
#: The label of release 0.2.0's reading among :data:`CONTACT_VARIANTS`.
CADAVER_VARIANT = "cadaver posture, contacts at the tips (0.2.0)"
CONTACT_VARIANTS: dict[str, dict[str, float]] = {
    CADAVER_VARIANT: _preset_changes("cadaver"),
    "contacts at the end of the distal link": _both(contact_position=1.0),
    "contact at 3/4 of the distal link": _both(contact_position=0.75),
    "normals perpendicular to the distal link": _both(contact_tilt_deg=0.0),
}


def variant_scenario(base: Any, changes: Mapping[str, Any]) -> config.Scenario:
    """``base`` with ``changes`` applied, without a band or SD draws (validated)."""
    scen = scenario_of(base)
    unknown = sorted(set(changes) - set(config.MODEL_KEYS))
    if unknown:
        raise ParameterError(f"variant changes {unknown} are not study parameters; allowed: "
                             f"{', '.join(config.MODEL_KEYS)}")
    return scenario_of(scen.replace(**{**dict(changes), "band_seeds": 1, "human_sd_draws": 0}))


def run_variants(base: Any, variants: Mapping[str, Mapping[str, Any]], *, out: Path | str | None = None,
                 base_out: Path | str | None = None, workers: int | None = None, log: Any = None) -> pd.DataFrame:
    """Headline numbers of ``base`` and of each variant, one row each (base first).

    Parameters
    ----------
    base : scenario
        A scenario name, file, mapping or :class:`handgrasp.config.Scenario`.
    variants : mapping
        ``{label: {parameter: value}}``.
    out : path, optional
        Root of the variants' results (default ``<base results>-variants``).
    base_out : path, optional
        Results folder of the base study (default its usual one, ``results/<name>``).
    workers : int, optional
        Worker processes (default: every core): the base study's, then the number of variants run
        side by side, one worker each (1: one after another, in this process). Results do not
        depend on it.
    log : callable, optional
        Receives the studies' lines (only the base study's when the variants run side by side).

    Returns
    -------
    DataFrame
        Index ``variant`` (``"default"`` first, then the labels), columns ``changes`` (text) and
        every number of :func:`handgrasp.summary.numbers`.
    """
    base_root = results_root(base, base_out)
    root = Path(out) if out is not None else base_root.with_name(base_root.name + "-variants")
    for changes in variants.values():
        variant_scenario(base, changes)  # every variant checked before any work
    # the base study first, as it is (its band on every worker); then the variants side by side,
    # one worker each: a study alone leaves cores idle in its stages of few chains
    run_study(scenario_of(base), out=base_root, workers=workers, progress=False, stages=["summary"], log=log,
              wait=True)
    base_numbers = _numbers(scenario_of(base), base_root)
    moved = {label: changes for label, changes in variants.items() if changes}
    jobs = [{"scenario": variant_scenario(base, changes), "out": str(root / _slug(label))}
            for label, changes in moved.items()]
    if workers is not None and int(workers) <= 1:
        numbers = [_variant_numbers({**j, "log": log}) for j in jobs]
    else:
        numbers = map_ordered(_variant_numbers, jobs, workers=default_workers() if workers is None else int(workers))
    found = dict(zip(moved, numbers))
    rows = [{"variant": "default", "changes": "–", **base_numbers}]
    for label, changes in variants.items():
        rows.append({"variant": label, "changes": ", ".join(f"{k} = {v}" for k, v in changes.items()) or "–",
                     **found.get(label, base_numbers)})
    return pd.DataFrame(rows).set_index("variant")


def _numbers(scen: config.Scenario, folder: Path) -> dict[str, Any]:
    return read_outputs(folder / "summary", "summary", dict(scen))["summary"]["numbers"]


def _variant_numbers(job: Mapping[str, Any]) -> dict[str, Any]:
    """One variant's study (cached) up to its summary, on one worker; its headline numbers."""
    folder = Path(job["out"])
    run_study(job["scenario"], out=folder, workers=1, progress=False, stages=["summary"], log=job.get("log"),
              wait=True)
    return _numbers(job["scenario"], folder)


def _slug(label: str) -> str:
    keep = "".join(c if c.isalnum() else "-" for c in label.lower())
    return "-".join(p for p in keep.split("-") if p)
