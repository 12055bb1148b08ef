"""The study's fixed results schema: stages, their files, their parameters and their shapes.

Every stage writes the files of :data:`OUTPUTS` into ``<results>/<stage>/``. Before a stage's
manifest is written, :func:`check_outputs` compares what it computed with what its parameters
require (row counts, classes present, one record per design, chains of the right length); a
mismatch is a :class:`~handgrasp.errors.ResultsFileError`, never a cached result. The same check
runs when a cached stage is read back, so a table of the wrong shape is recomputed like a
corrupted one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pandas as pd

from .. import config
from ..errors import ResultsFileError

__all__ = ["STAGES", "UPSTREAM", "OUTPUTS", "STREAMS", "FINGER_CODE", "STAGE_PARAMS", "stage_params",
           "check_outputs"]

STAGES = ("routings", "montecarlo", "crossover", "step1", "step2", "convergence", "human", "bands", "summary",
          "diagnostics")
UPSTREAM = {
    "routings": (),
    "montecarlo": ("routings",),
    "crossover": ("montecarlo",),
    "step1": ("crossover",),
    "step2": ("step1",),
    "convergence": ("crossover", "step1"),
    "human": (),
    "bands": (),
    "summary": ("montecarlo", "crossover", "step1", "step2", "convergence", "human", "bands"),
    "diagnostics": ("crossover", "step1", "step2"),
}
#: First element of each random stream's spawn key.
STREAMS = {"montecarlo": 1, "step1": 2, "step2": 3, "convergence_step1": 4, "convergence_step2": 5,
           "convergence_starts": 6}
FINGER_CODE = {"index": 0, "thumb": 1}

#: Files of each stage: name -> file.
OUTPUTS = {
    "routings": {"routings": "routings.csv"},
    "montecarlo": {"designs": "designs.csv"},
    "crossover": {"top_index": "top_index.csv", "top_thumb": "top_thumb.csv", "crossed": "crossed.csv",
                  "selected": "selected.csv"},
    "step1": {"chains": "chains.csv", "designs": "designs.json"},
    "step2": {"chains": "chains.csv", "designs": "designs.json"},
    "convergence": {"step1_chains": "step1_chains.csv", "step2_chains": "step2_chains.csv", "stats": "stats.json"},
    "human": {"human": "human.json", "draws": "human_draws.csv"},
    "bands": {"bands": "bands.json"},
    "summary": {"summary": "summary.json", "table": "reproduction_table.csv"},
    "diagnostics": {"diagnostics": "diagnostics.json", "chains": "chains.csv"},
}

_GRASP = config.GRASP_KEYS
_FLOORS = ("miv_floor_index", "miv_floor_thumb")
_SUMS = ("tension_sum_index", "tension_sum_thumb")
_POSTURE = config.POSTURE_KEYS["index"] + config.POSTURE_KEYS["thumb"] + config.CONTACT_KEYS
#: Parameters each stage's results depend on (its cache key uses only these).
STAGE_PARAMS = {
    # the draws need no geometry: studies that differ in posture, contacts, tensions or the grasp model
    # (contact variants, the calibrated reading, a -p mu rerun) share them
    "routings": ("n_per_class", "null_test", "terminations"),
    "montecarlo": ("n_per_class", "null_test", "terminations") + _GRASP + _FLOORS + _SUMS + _POSTURE,
    "crossover": ("n_top", "n_designs", "unique_structures", "require_floors") + _GRASP + _FLOORS + _SUMS + _POSTURE,
    "step1": ("n_iter_centres", "sigma_centres", "finger_order", "min_relative_gain") + _GRASP + _FLOORS + _POSTURE,
    "step2": ("n_iter_tensions", "sigma_tensions", "nonnegativity", "max_rounds", "finger_order",
              "min_relative_gain") + _GRASP + _FLOORS + _POSTURE,
    "convergence": ("convergence_design", "n_random_starts", "n_tension_seeds", "n_iter_centres",
                    "n_iter_tensions", "sigma_centres", "sigma_tensions", "nonnegativity", "max_rounds",
                    "gain_iteration", "max_redraws", "min_relative_gain") + _GRASP + _FLOORS + _POSTURE,
    "human": ("human_sd_draws", "human_sd_seed") + _GRASP,
    # the band is the same study with other root seeds: every parameter of the study counts
    "bands": ("band_seeds",) + tuple(config.MODEL_KEYS),
    "summary": ("gain_iteration",) + _GRASP + _SUMS + _POSTURE,
    "diagnostics": ("n_iter_tensions", "sigma_tensions", "nonnegativity", "max_rounds", "finger_order",
                    "min_relative_gain", "diagnostic_iterations", "diagnostic_sigma_tensions") + _GRASP + _FLOORS
                   + _POSTURE,
}


def stage_params(cfg: Mapping[str, Any], stage: str) -> dict[str, Any]:
    """The parameters of ``stage`` (JSON-ready) taken from a scenario.

    ``terminations`` is given resolved (the template table, not the preset's name), so a change of
    a preset's table changes the key although the source of :mod:`handgrasp.config` is not hashed.
    """
    out = {k: config.canonical(cfg[k]) for k in STAGE_PARAMS[stage]}
    if "terminations" in out:
        table = config.PAPER.replace(terminations=cfg["terminations"]).terminations()
        out["terminations"] = {"preset": config.canonical(cfg["terminations"]),
                               "table": {f: {c: list(t) for c, t in tab.items()} for f, tab in table.items()}}
    return out


def _rows(stage: str, name: str, df: Any, want: int) -> None:
    if not isinstance(df, pd.DataFrame):
        raise ResultsFileError(f"{stage}/{OUTPUTS[stage][name]}: expected a table, got {type(df).__name__}")
    if len(df) != want:
        raise ResultsFileError(f"{stage}/{OUTPUTS[stage][name]}: {len(df)} rows; its parameters require {want} "
                               "(another study writing the same folder, or a truncated file?)")


def _columns(stage: str, name: str, df: pd.DataFrame, cols: tuple[str, ...]) -> None:
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ResultsFileError(f"{stage}/{OUTPUTS[stage][name]}: missing column(s) {missing}")


def _records(stage: str, name: str, obj: Any, want: int) -> None:
    if not isinstance(obj, list) or len(obj) != want or not all(isinstance(r, Mapping) for r in obj):
        got = len(obj) if isinstance(obj, list) else type(obj).__name__
        raise ResultsFileError(f"{stage}/{OUTPUTS[stage][name]}: {got} design records; its parameters require {want}")
    for r in obj:
        for key in ("design", "index", "thumb", "gq", "miv_index", "miv_thumb"):
            if key not in r:
                raise ResultsFileError(f"{stage}/{OUTPUTS[stage][name]}: a design record lacks {key!r}")


def check_outputs(stage: str, outputs: Mapping[str, Any], cfg: Mapping[str, Any]) -> None:
    """Raise :class:`ResultsFileError` unless ``outputs`` have the shape ``cfg`` requires.

    Parameters
    ----------
    stage : str
    outputs : mapping
        File name (key of :data:`OUTPUTS`) -> DataFrame or JSON object.
    cfg : mapping
        The scenario the stage was run with.
    """
    missing = sorted(set(OUTPUTS[stage]) - set(outputs))
    if missing:
        raise ResultsFileError(f"{stage}: missing output(s) {missing}")
    n_classes = len(config.CLASSES)
    if stage == "routings":
        df = outputs["routings"]
        _rows(stage, "routings", df, n_classes * cfg["n_per_class"])
        _columns(stage, "routings", df, ("class", "design", "index_signs", "thumb_signs", "index_draws", "thumb_draws"))
    elif stage == "montecarlo":
        df = outputs["designs"]
        _rows(stage, "designs", df, n_classes * cfg["n_per_class"])
        _columns(stage, "designs", df, ("class", "design", "index_signs", "thumb_signs", "index_miv", "thumb_miv",
                                        "floors_met", "gq"))
        counts = df["class"].value_counts().to_dict()
        for cls in config.CLASSES:
            if counts.get(cls, 0) != cfg["n_per_class"]:
                raise ResultsFileError(f"montecarlo/designs.csv: class {cls} has {counts.get(cls, 0)} designs; "
                                       f"expected {cfg['n_per_class']}")
    elif stage == "crossover":
        for name in ("top_index", "top_thumb"):
            _rows(stage, name, outputs[name], cfg["n_top"])
        _rows(stage, "crossed", outputs["crossed"], cfg["n_top"] ** 2)
        _rows(stage, "selected", outputs["selected"], cfg["n_designs"])
        _columns(stage, "selected", outputs["selected"], ("design", "index_signs", "thumb_signs", "gq"))
    elif stage in ("step1", "step2"):
        n_iter = cfg["n_iter_centres"] if stage == "step1" else cfg["n_iter_tensions"]
        _records(stage, "designs", outputs["designs"], cfg["n_designs"])
        _rows(stage, "chains", outputs["chains"], cfg["n_designs"] * 2 * (n_iter + 1))
    elif stage == "convergence":
        _rows(stage, "step1_chains", outputs["step1_chains"],
              (cfg["n_random_starts"] + 1) * (cfg["n_iter_centres"] + 1))
        _rows(stage, "step2_chains", outputs["step2_chains"], cfg["n_tension_seeds"] * (cfg["n_iter_tensions"] + 1))
        if not isinstance(outputs["stats"], Mapping) or not {"step1", "step2"} <= set(outputs["stats"]):
            raise ResultsFileError("convergence/stats.json: expected the step1 and step2 statistics")
    elif stage == "human":
        _rows(stage, "draws", outputs["draws"], 2 * cfg["human_sd_draws"])
        if not isinstance(outputs["human"], Mapping) or "grasp_quality" not in outputs["human"]:
            raise ResultsFileError("human/human.json: expected the human hand's numbers")
    elif stage == "bands":
        seeds = outputs["bands"].get("seeds") if isinstance(outputs["bands"], Mapping) else None
        if not isinstance(seeds, list) or len(seeds) != cfg["band_seeds"] - 1:
            raise ResultsFileError(f"bands/bands.json: expected {cfg['band_seeds'] - 1} extra seeds")
    elif stage == "summary":
        summ = outputs["summary"]
        if not isinstance(summ, Mapping) or "numbers" not in summ or "verdict" not in summ:
            raise ResultsFileError("summary/summary.json: expected 'numbers' and 'verdict'")
        _rows(stage, "table", outputs["table"], summ["verdict"]["claims_total"])
    elif stage == "diagnostics":
        n = cfg["n_designs"] * 2
        want = n * (cfg["diagnostic_iterations"] + 1) + n * (cfg["n_iter_tensions"] + 1)
        _rows(stage, "chains", outputs["chains"], want)
