"""The calibration set's numbers at given robot inputs, on one fixed sample of random designs.

The paper's pre-optimisation numbers (the Monte Carlo boxes, the best random design, the "73 %", the
two fixed 2N designs) are computed here exactly as the study computes them
(:func:`handgrasp.summary.monte_carlo_numbers`, :func:`handgrasp.summary.intuitive_numbers`), for any
posture and contact geometry. The random designs are drawn once: a draw depends on the templates, the
seed and the admissibility test, never on the posture or the contacts, so every evaluation of the fit
scores the same designs (common random numbers) and a fitted scenario's own study draws them again.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pandas as pd

from .. import human, montecarlo, robot, structure, summary
from ..batch import grasp_quality_batch
from ..settings import GraspModel, hand_geometry

__all__ = ["Sample", "draw_sample", "calibration_numbers", "CHUNK"]

#: Designs scored per batch call, within one class: the Monte Carlo's own chunks
#: (:func:`handgrasp.montecarlo.run_monte_carlo`), so a fitted scenario's study scores each design in
#: the same batch composition.
CHUNK = 50


@dataclass(frozen=True)
class Sample:
    """The random designs of a scenario's Monte Carlo: class and sign matrices (rows as strings)."""

    classes: tuple[str, ...]
    index_signs: tuple[str, ...]
    thumb_signs: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.classes)


def draw_sample(cfg: Mapping[str, Any], workers: int = 1) -> Sample:
    """The study's random designs for the scenario ``cfg`` (its seed, ``n_per_class``, templates).

    Parameters
    ----------
    cfg : mapping
        A scenario's values (:class:`handgrasp.config.Scenario`).
    workers : int
        Processes of the draw (the designs do not depend on it).
    """
    # the draws alone (no force sets, no scores): they need no geometry
    r = montecarlo.draw_routings(n_per_class=cfg["n_per_class"], seed=cfg["seed"], workers=workers, progress=False,
                                 terminations=cfg["terminations"], null_test=cfg["null_test"])
    return Sample(tuple(r["class"]), tuple(r["index_signs"]), tuple(r["thumb_signs"]))


def _designs(cfg: Mapping[str, Any], finger: str, signs: Sequence[str]) -> list[robot.FingerDesign]:
    out = []
    for text in signs:
        S = structure.signs_from_string(text)
        robot.note_admissible(S)  # drawn admissible by the Monte Carlo's own test
        out.append(robot.FingerDesign.equal_tensions(finger, S, total=cfg[f"tension_sum_{finger}"]))
    return out


def calibration_numbers(cfg: Mapping[str, Any], sample: Sample, human_gq: float | None = None) -> dict[str, float]:
    """The pre-optimisation numbers of the scenario ``cfg`` on ``sample``, keyed as the study keys them.

    Parameters
    ----------
    cfg : mapping
        A scenario's values: its grasp model, posture and contacts enter.
    sample : Sample
        The random designs (:func:`draw_sample`).
    human_gq : float, optional
        The human hand's grasp quality (N); computed from ``cfg``'s grasp model when not given (it
        does not depend on the robot inputs).

    Returns
    -------
    dict
        Every number of :func:`handgrasp.summary.monte_carlo_numbers` and
        :func:`handgrasp.summary.intuitive_numbers`, and ``human_gq``.

    Raises
    ------
    PostureError
        A posture outside the joint limits or singular.
    """
    grasp = GraspModel.of(cfg)
    if human_gq is None:
        human_gq = float(human.human_hand_numbers(grasp)["grasp_quality"])
    geometry = hand_geometry(cfg)
    gq: list[float] = []
    floors: list[bool] = []
    n = len(sample)
    starts = [i for i in range(n) if i == 0 or sample.classes[i] != sample.classes[i - 1]] + [n]
    for lo, hi in zip(starts, starts[1:]):
        for a in range(lo, hi, CHUNK):
            b = min(a + CHUNK, hi)
            sets = [robot.finger_forcesets(_designs(cfg, f, signs[a:b]), posture=geometry[f"{f}_posture"],
                                           contact=geometry[f"{f}_contact"])
                    for f, signs in (("index", sample.index_signs), ("thumb", sample.thumb_signs))]
            gq.extend(float(q.value) for q in grasp_quality_batch(list(zip(*sets)), grasp))
            floors.extend(bool(a.miv >= cfg["miv_floor_index"] and b.miv >= cfg["miv_floor_thumb"])
                          for a, b in zip(*sets))
    mc = pd.DataFrame({"class": sample.classes, "gq": gq, "floors_met": floors})
    out = summary.monte_carlo_numbers(mc, human_gq=human_gq)
    out.update(summary.intuitive_numbers(cfg))
    out["human_gq"] = float(human_gq)
    return out
