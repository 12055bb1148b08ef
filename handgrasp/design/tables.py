"""Inputs of the design figures and tables: arrays and data frames, computed here, drawn elsewhere.

:mod:`handgrasp.plotting.design` only draws what :func:`plot_inputs` returns; the book's design
page shows :func:`design_tables`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from .. import config, human, kinematics
from .format import Design
from .scoring import _quality

__all__ = ["plot_inputs", "design_tables"]


def plot_inputs(design: Design) -> dict[str, Any]:
    """Arrays the design figures draw (:func:`handgrasp.plotting.design.design_figures`).

    Returns
    -------
    dict
        ``name``; ``index_vertices`` (V, 3), ``thumb_vertices`` (V', 3): force-set vertices (N, contact
        frames); ``grasp_quality`` (N); ``index_arms_mm`` (N, m) / ``thumb_arms_mm`` (robot; None for
        the human hand); ``index_tensions_N`` (m,) / ``thumb_tensions_N`` (robot: the design's; human:
        the muscles' maximal tensions); ``muscle_names`` (human: ``{finger: names}``, robot: None);
        ``joint_names`` ``{finger: names}``.
    """
    q, fi, ft = _quality(design)
    out: dict[str, Any] = {"name": design.name, "index_vertices": fi.vertices, "thumb_vertices": ft.vertices,
                           "grasp_quality": float(q.value), "joint_names": dict(kinematics.JOINT_NAMES)}
    if design.kind == "robot":
        for f in config.FINGERS:
            out[f"{f}_arms_mm"] = np.array(design.finger(f).moment_arms_mm)
            out[f"{f}_tensions_N"] = np.array(design.finger(f).tensions_N)
        out["muscle_names"] = None
    else:
        out.update(index_arms_mm=None, thumb_arms_mm=None, index_tensions_N=human.index_max_tensions(),
                   thumb_tensions_N=human.thumb_max_tensions(),
                   muscle_names={"index": human.index_muscles(), "thumb": human.thumb_muscles()})
    return out


def design_tables(design: Design) -> dict[str, pd.DataFrame]:
    """Tables of a robot design for a book page: per finger its joints and its tendons.

    Returns
    -------
    dict of str -> DataFrame
        ``"<finger> joints"``: one row per joint (posture deg, link after it m, diameter mm, centre u);
        ``"<finger> tendons"``: moment arms (mm) per joint and tendon, plus the tendon's maximal tension
        (N). Empty for the human hand (its basis vectors are on the human-hand pages).
    """
    if design.kind != "robot":
        return {}
    out: dict[str, pd.DataFrame] = {}
    for f in config.FINGERS:
        s = design.finger(f)
        names = list(kinematics.JOINT_NAMES[f])
        joints = pd.DataFrame({"posture (deg)": s.posture_deg, "link after (m)": s.links_m}, index=names)
        if s.joint_diameters_mm is not None and s.centres is not None:
            joints["diameter (mm)"] = s.joint_diameters_mm
            joints["centre u"] = s.centres
        joints.index.name = "joint"
        cols = [f"tendon {j + 1}" for j in range(s.n_tendons)]
        tendons = pd.DataFrame(np.round(s.moment_arms_mm, 4), index=[f"{n} arm (mm)" for n in names], columns=cols)
        tendons.loc["max tension (N)"] = s.tensions_N
        out[f"{f} joints"] = joints
        out[f"{f} tendons"] = tendons
    return out
