"""The calibration of the robot's unpublished inputs: its targets and objective, fixed before any fit.

The study's robot model has two inputs the paper does not publish: the grasp posture of both fingers
and the fingertip contact geometry (where the contact sits on the distal link, how far its normal is
turned toward the tip). A fit may identify them from the paper's **pre-optimisation** numbers only
and must then predict the optimisation results out of sample. What it may use, and how a mismatch is
scored, is fixed here and in ``data/calibration_targets.csv`` before any fit runs:

* :func:`targets` — every published number with its set: ``calibration`` (the Fig. 6 quartiles of
  the four random design classes, the intuitive and naive 2N designs, the best random design, the
  "73 % weaker on average"), ``held_out`` (every optimisation-stage claim, and the Fig. 7a crossover
  design) or ``neither`` (claims no robot input enters: the human hand, routing counts);
* :func:`residuals` — per calibration target ``r = ln(ours / paper)`` (a grasp quality, N) or
  ``r = ln((100 - ours) / (100 - paper))`` (the percentage shortfall from the human hand: its
  complement is the mean random design as a percentage of the human hand, a positive ratio of
  forces);
* :func:`objective` — ``J = sum r_i^2`` over the calibration targets, equal weights;
* :func:`spec` — the free inputs with their allowed ranges and the fixed inputs, as the file's
  provenance record states them.

The reasons (scale free, symmetric in over- and undershoot, equal weights because the paper gives no
uncertainty but the digitising error; why the percentage enters through its complement; why each
range) are in ``data/calibration_targets.provenance.json``.

Only the calibration targets' keys are ever read from the values given: a held-out or neither value
cannot change the objective (and no calibration key is the key of another row:
:func:`handgrasp.published.calibration_targets`). A calibration value that is missing, not a finite
number, or outside the domain of its logarithm raises :class:`~handgrasp.errors.CalibrationError`;
nothing is skipped. Nothing here runs a fit.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import pandas as pd

from .. import config, datafiles, published
from ..errors import CalibrationError, DataFileError, ParameterError

__all__ = ["Target", "Spec", "FORMULA", "RESIDUALS", "targets", "calibration_set", "spec", "residuals",
           "objective"]

#: The objective, in the words of the provenance record (the file must state exactly this one).
FORMULA = "J = sum over the calibration rows of r_i^2"
#: The residual of each ``enters`` value of a calibration row.
RESIDUALS = ("log_ratio", "log_complement_ratio")
#: Fixed inputs that are not scenario parameters: the model's constants and the study's protocol.
_FIXED_GROUPS = {"link_lengths": (), "joint_diameters": (), "study": config.STUDY_KEYS}


@dataclass(frozen=True)
class Target:
    """One calibration target.

    Attributes
    ----------
    id : str
        Row of ``data/calibration_targets.csv``.
    key : str
        The key of the study's value (:func:`handgrasp.summary.numbers`).
    paper : float
        The published value (N, or % for ``log_complement_ratio``).
    enters : {"log_ratio", "log_complement_ratio"}
    unit : str
    quantity : str
    """

    id: str
    key: str
    paper: float
    enters: str
    unit: str
    quantity: str


@dataclass(frozen=True)
class Spec:
    """The fixed parts of the calibration besides its targets.

    Attributes
    ----------
    objective : dict
        The provenance record's ``objective`` entry (formula, residuals, weights and the reasons).
    free : dict
        Free input -> ``(low, high)`` (deg, or a fraction of the distal link).
    fixed : tuple of str
        The fixed inputs: scenario parameters, ``link_lengths``, ``joint_diameters`` and ``study``
        (every parameter of :data:`handgrasp.config.STUDY_KEYS`).
    """

    objective: dict[str, Any]
    free: dict[str, tuple[float, float]]
    fixed: tuple[str, ...]


def targets(data_dir: str | Path | None = None) -> pd.DataFrame:
    """Every row of ``data/calibration_targets.csv``, validated (:func:`handgrasp.published.calibration_targets`)."""
    return published.calibration_targets(data_dir)


@lru_cache(maxsize=8)
def _calibration(directory: str | None) -> tuple[Target, ...]:
    df = published.calibration_targets(directory)
    return tuple(Target(str(r["id"]), str(r["key"]), float(r["paper_value"]), str(r["enters"]), str(r["unit"]),
                        str(r["quantity"]))
                 for _, r in df[df["set"] == "calibration"].iterrows())


def calibration_set(data_dir: str | Path | None = None) -> tuple[Target, ...]:
    """The calibration set only, in file order (the targets :func:`objective` reads)."""
    return _calibration(None if data_dir is None else str(data_dir))


def _range(name: str, entry: Any) -> tuple[float, float]:
    where = f"calibration_targets.provenance.json: free input {name!r}"
    try:
        low, high = float(entry["low"]), float(entry["high"])
    except (KeyError, TypeError, ValueError):
        raise DataFileError(f"{where} needs numbers 'low' and 'high'") from None
    if not low < high:
        raise DataFileError(f"{where}: low {low:g} must be below high {high:g}")
    try:
        for value in (low, high):
            config.check(name, value)
    except ParameterError as exc:
        raise DataFileError(f"{where}: its range [{low:g}, {high:g}] leaves what the model accepts: {exc}") from None
    return low, high


def spec(data_dir: str | Path | None = None) -> Spec:
    """The objective, free inputs and fixed inputs of the provenance record, checked.

    Checked: the objective is the one :func:`objective` computes (:data:`FORMULA`, the residuals
    :data:`RESIDUALS`, equal weights) and states its reasons; every free input is a posture angle
    (:data:`handgrasp.config.POSTURE_KEYS`) or a per-finger contact parameter, with a range the
    model accepts (the Shadow joint limits; the scenario's contact rules); free and fixed inputs are
    disjoint and together cover every grasp, human and robot parameter of the scenario, the link
    lengths, the joint diameters and the study.

    Raises
    ------
    DataFileError
        Naming the entry of ``data/calibration_targets.provenance.json`` that breaks a rule.
    """
    rec = datafiles.read_provenance(datafiles.data_dir(data_dir) / "calibration_targets.csv")
    where = "calibration_targets.provenance.json"
    obj = rec.get("objective")
    if not isinstance(obj, dict) or obj.get("formula") != FORMULA or obj.get("weights") != "equal" \
            or sorted(obj.get("residuals") or ()) != sorted(RESIDUALS):
        raise DataFileError(f"{where}: 'objective' must state formula {FORMULA!r}, weights 'equal' and the residuals "
                            f"{', '.join(RESIDUALS)} (the objective handgrasp.calibration computes)")
    for part in ("reason", "percentage"):
        if not isinstance(obj.get(part), str) or not obj[part].strip():
            raise DataFileError(f"{where}: 'objective' needs its {part!r} in words")
    entries = rec.get("free_inputs")
    fixed_entries = rec.get("fixed_inputs")
    if not isinstance(entries, list) or not isinstance(fixed_entries, list):
        raise DataFileError(f"{where}: needs lists 'free_inputs' and 'fixed_inputs'")
    posture = {k for f in config.FINGERS for k in config.POSTURE_KEYS[f]}
    free: dict[str, tuple[float, float]] = {}
    for e in entries:
        name = e.get("name") if isinstance(e, dict) else None
        if name not in posture | set(config.CONTACT_KEYS) or name in free or not str(e.get("reason", "")).strip():
            raise DataFileError(f"{where}: free input {name!r} is not a posture angle or a per-finger contact "
                                "parameter, is listed twice, or has no reason")
        free[name] = _range(name, e)
    fixed: list[str] = []
    for e in fixed_entries:
        name = e.get("name") if isinstance(e, dict) else None
        if (name not in config.SPEC and name not in _FIXED_GROUPS) or name in fixed or name in free \
                or not str(e.get("reason", "")).strip():
            raise DataFileError(f"{where}: fixed input {name!r} is unknown, listed twice, also free, or has no reason")
        fixed.append(name)
    covered = set(free) | set(fixed) | {k for n in fixed for k in _FIXED_GROUPS.get(n, ())}
    model = {k for k, p in config.SPEC.items() if p.group in ("grasp", "human", "robot")}
    missing = sorted((model | set(_FIXED_GROUPS) | set(config.STUDY_KEYS)) - covered)
    if missing:
        raise DataFileError(f"{where}: inputs neither free nor fixed: {', '.join(missing)}")
    return Spec(objective=dict(obj), free=free, fixed=tuple(fixed))


def _residual(t: Target, values: Mapping[str, Any]) -> float:
    where = f"calibration target {t.id!r} (key {t.key!r})"
    if t.key not in values:
        raise CalibrationError(f"{where}: no value given; the objective needs the value of every calibration "
                               "target (handgrasp.calibration.calibration_set), none is skipped")
    x = values[t.key]
    if isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(float(x)):
        raise CalibrationError(f"{where}: value {x!r} is not a finite number")
    ours = float(x)
    if t.enters == "log_ratio":
        if not ours > 0:
            raise CalibrationError(f"{where}: value {ours:g} {t.unit} must be > 0 (it enters as ln(ours / paper))")
        return math.log(ours / t.paper)
    if not ours < 100:
        raise CalibrationError(f"{where}: value {ours:g} % must be < 100 (it enters as ln((100 - ours) / "
                               "(100 - paper)))")
    return math.log((100.0 - ours) / (100.0 - t.paper))


def residuals(values: Mapping[str, Any], data_dir: str | Path | None = None) -> dict[str, float]:
    """The residual of every calibration target, ``{target id: r}`` in file order.

    Parameters
    ----------
    values : mapping
        The study's numbers by key (:func:`handgrasp.summary.numbers`); only the calibration targets'
        keys are read, every other entry is ignored.
    data_dir : path, optional
        Folder of ``calibration_targets.csv`` and its sources (default ``data/``).

    Returns
    -------
    dict
        ``ln(ours / paper)`` (N) or ``ln((100 - ours) / (100 - paper))`` (%) per target.

    Raises
    ------
    CalibrationError
        A calibration value missing, not a finite number, ``<= 0`` N or ``>= 100`` %.
    """
    return {t.id: _residual(t, values) for t in calibration_set(data_dir)}


def objective(values: Mapping[str, Any], data_dir: str | Path | None = None) -> float:
    """The calibration objective: ``J = sum r_i^2`` over the calibration targets, equal weights.

    ``J = 0`` when every calibration value equals the paper's; a factor of ``e`` off one grasp quality
    (and nothing else) gives ``J = 1``. Held-out and neither values are never read.

    Parameters
    ----------
    values : mapping
        The study's numbers by key (:func:`handgrasp.summary.numbers`).
    data_dir : path, optional
        Folder of ``calibration_targets.csv`` (default ``data/``).

    Returns
    -------
    float

    Raises
    ------
    CalibrationError
        As :func:`residuals`.
    """
    return float(sum(r * r for r in residuals(values, data_dir).values()))
