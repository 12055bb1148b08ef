"""Scoring a design: its two finger force sets, the grasp quality, the MIVs against the human floors.

GQ = r_ball + CL of the pinch (IJRR §2.2, :func:`handgrasp.grasp_quality`), the fingers' MIVs
compared with the human MIV floors of ``params/paper.yaml``, and the weakest wrench direction in
words.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from .. import config, human, robot
from ..errors import DesignFileError
from ..forceset import ForceSet
from ..quality import GraspQuality, grasp_quality
from .format import Design, FingerSpec

__all__ = ["WRENCH_LABELS", "forcesets", "evaluate", "describe_direction"]

#: Components of a 6-D wrench in the object frame: forces (N) and torques scaled by 1 / ball radius
#: (N); z is the grasp axis (index contact at +z, thumb at -z; :mod:`handgrasp.grasp`).
WRENCH_LABELS = ("fx", "fy", "fz", "tx", "ty", "tz")
_WRENCH_WORDS = {"fx": "force along x", "fy": "force along y", "fz": "force along the grasp axis z",
                 "tx": "torque about x", "ty": "torque about y", "tz": "torsion about the grasp axis z"}


def _robot_forceset(spec: FingerSpec) -> ForceSet:
    d = spec.robot_design()
    if d is not None:  # the library's own path, so equal designs give bit-identical numbers
        return robot.finger_forceset(d, diameters_mm=spec.joint_diameters_mm, posture=spec.posture_deg,
                                     contact=spec.contact, links=spec.links_m)
    # moment arms given directly: robot.finger_forceset's construction with R read from the file
    return robot.arms_forceset(spec.finger, spec.moment_arms_mm / 1000.0, spec.tensions_N, posture=spec.posture_deg,
                               contact=spec.contact, links=spec.links_m)


def forcesets(design: Design) -> tuple[ForceSet, ForceSet]:
    """The index and thumb feasible force sets (N, each in its contact frame) of a design.

    Returns
    -------
    (ForceSet, ForceSet)
        Robot: ``{(J_v^T)^+ R F0 a : N_l^T R F0 a = 0, 0 <= a <= 1}`` per finger
        (:func:`handgrasp.robot.finger_forceset`). Human: :func:`handgrasp.human.index_forceset`,
        :func:`handgrasp.human.thumb_forceset`.
    """
    if design.kind == "human":
        return human.index_forceset(), human.thumb_forceset()
    return _robot_forceset(design.finger("index")), _robot_forceset(design.finger("thumb"))


def describe_direction(direction: npt.ArrayLike | None) -> str:
    """Words for a unit 6-D wrench direction: its largest component(s).

    Parameters
    ----------
    direction : (6,) array_like or None
        Unit wrench in the object frame, components :data:`WRENCH_LABELS`.

    Returns
    -------
    str
        e.g. ``"mostly -tz (torsion about the grasp axis z)"``; ``"none (degenerate)"`` for None.
    """
    if direction is None:
        return "none (degenerate grasp)"
    u = np.asarray(direction, dtype=float).reshape(-1)
    order = np.argsort(-np.abs(u))
    parts: list[str] = []
    for k in order:
        if abs(u[k]) < 0.3 and parts:  # name only the components that carry a real share of the direction
            break
        label = WRENCH_LABELS[k]
        parts.append(f"{'+' if u[k] >= 0 else '-'}{label} ({_WRENCH_WORDS[label]}, {u[k]:+.3f})")
    return ("mostly " if abs(u[order[0]]) >= 0.9 else "") + ", ".join(parts)


def _quality(design: Design) -> tuple[GraspQuality, ForceSet, ForceSet]:
    fi, ft = forcesets(design)
    return grasp_quality(fi, ft, design.grasp), fi, ft


def evaluate(design: Design) -> dict[str, Any]:
    r"""Score a design: grasp quality, its two parts, the MIVs and the human MIV floors.

    Parameters
    ----------
    design : Design

    Returns
    -------
    dict
        Plain Python types (JSON-ready): ``name``, ``kind``, ``source``; ``grasp_quality``,
        ``ball_radius`` (r_ball), ``characteristic_length`` (N) and ``volume`` (N^6) of the grasp wrench
        set; ``index_miv``, ``thumb_miv`` (N); ``miv_floor_index``, ``miv_floor_thumb`` (N, the human MIVs
        of ``params/paper.yaml``), ``index_floor_met``, ``thumb_floor_met``, ``floors_met`` (bool);
        ``weakest_direction`` (6 floats: the unit outward normal of the GWS facet nearest the origin,
        object frame, components ``weakest_direction_labels``; None if degenerate) and its
        ``weakest_direction_summary``; ``degenerate`` (None or the reason GQ is 0); ``grasp`` (the
        settings used); ``fingers`` (robot: per finger ``n_tendons``, ``tension_sum_N``, ``structure``).

    Notes
    -----
    .. math::

        \mathrm{GQ} = r_{\mathrm{ball}} + \mathrm{CL}, \qquad
        \mathrm{CL} = (6 V / \pi^3)^{1/6}

    (:func:`handgrasp.grasp_quality`); the weakest direction is the :math:`u` attaining
    :math:`r_{\mathrm{ball}} = \min_u h_{\mathrm{GWS}}(u)` over unit :math:`u`.
    """
    if not isinstance(design, Design):
        raise DesignFileError(f"design must be a handgrasp.design.Design (from load_design), got "
                              f"{type(design).__name__}")
    q, fi, ft = _quality(design)
    floor_i, floor_t = config.floors_of(config.PAPER)
    wd = None if q.weakest_direction is None else [float(x) for x in np.asarray(q.weakest_direction).ravel()]
    out: dict[str, Any] = {
        "name": design.name, "kind": design.kind, "source": design.source,
        "grasp_quality": float(q.value), "ball_radius": float(q.ball_radius),
        "characteristic_length": float(q.characteristic_length), "volume": float(q.volume),
        "index_miv": float(fi.miv), "thumb_miv": float(ft.miv),
        "miv_floor_index": floor_i, "miv_floor_thumb": floor_t,
        "index_floor_met": bool(fi.miv >= floor_i), "thumb_floor_met": bool(ft.miv >= floor_t),
        "weakest_direction": wd, "weakest_direction_labels": list(WRENCH_LABELS),
        "weakest_direction_summary": describe_direction(wd),
        "degenerate": q.degenerate, "grasp": design.grasp.as_dict(),
    }
    out["floors_met"] = out["index_floor_met"] and out["thumb_floor_met"]
    if design.kind == "robot":
        out["fingers"] = {f: {"n_tendons": design.finger(f).n_tendons,
                              "tension_sum_N": float(design.finger(f).tensions_N.sum()),
                              "structure": design.finger(f).structure_source} for f in config.FINGERS}
    return out
