"""The design file's vocabulary: the validated types, the allowed keys and the fields' ranges.

What a valid design *is* (:class:`Design`, :class:`FingerSpec`) and the rules a file is held to
(keys per kind, physical ranges of the finger fields); the file format itself is described in
:mod:`handgrasp.design`. Reading (:mod:`~handgrasp.design.reading`), writing, scoring and the
figure inputs all build on these types, so this module imports none of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import robot
from ..errors import DesignFileError
from ..params import Real
from ..settings import ContactGeometry, GraspModel

__all__ = ["KINDS", "TOP_KEYS", "FINGER_KEYS", "FingerSpec", "Design"]

#: Design kinds: a tendon-driven robot hand, or the human hand of the cadaveric data.
KINDS = ("robot", "human")
#: Top-level keys allowed per kind.
TOP_KEYS = {"robot": ("kind", "name", "description", "grasp", "index", "thumb"),
            "human": ("kind", "name", "description", "grasp")}
#: Keys of a finger section. ``signs`` and ``moment_arms_mm`` exclude each other.
FINGER_KEYS = ("links_m", "posture_deg", "joint_diameters_mm", "signs", "moment_arms_mm", "centres",
               "tensions_N", "contact_position", "contact_tilt_deg")

# Ranges of the finger fields. The bounds are generous physical limits whose job is to catch unit
# slips (a link in mm instead of m, a diameter in m instead of mm), not to judge a design.
_LINK = Real(0.0, 0.5)                       # m
_DIAMETER = Real(0.0, 100.0, open_low=True)  # mm
_ARM = Real(-100.0, 100.0)                   # mm
_CENTRE = Real(-1.0, 1.0)
_TENSION = Real(0.0, 1e5, open_low=True)     # N (the scenario's tension-sum rule allows up to 1e5 N)
_MAX_TENDONS = 32


@dataclass(frozen=True, eq=False)
class FingerSpec:
    """One validated finger of a robot design (arrays are read-only).

    Attributes
    ----------
    finger : {"index", "thumb"}
    links_m : (N,) array
        Link length after each joint (m).
    posture_deg : (N,) array
        Joint angles (deg), proximal -> distal.
    moment_arms_mm : (N, m) array
        Signed moment arms (mm), from ``signs`` / diameters / centres or given directly.
    tensions_N : (m,) array
        Maximal tendon tensions F0 (N).
    contact : ContactGeometry
        Where the fingertip touches the ball: ``contact_position`` along the distal link (fraction
        of its length, 1 = its end) and ``contact_tilt_deg`` (normal turned toward the tip, deg).
    signs : (N, m) int array or None
        Structure (sign) matrix as given; None when ``moment_arms_mm`` was given.
    centres : (N,) array or None
        Normalised centres of rotation u; None with ``moment_arms_mm``.
    joint_diameters_mm : (N,) array or None
        Joint diameters (mm); None with ``moment_arms_mm``.
    """

    finger: str
    links_m: np.ndarray
    posture_deg: np.ndarray
    moment_arms_mm: np.ndarray
    tensions_N: np.ndarray
    contact: ContactGeometry
    signs: np.ndarray | None = None
    centres: np.ndarray | None = None
    joint_diameters_mm: np.ndarray | None = None

    @property
    def n_tendons(self) -> int:
        """int: number of tendons m."""
        return int(self.tensions_N.shape[0])

    @property
    def structure_source(self) -> str:
        """``"signs"`` or ``"moment_arms_mm"``: how the structure was given."""
        return "signs" if self.signs is not None else "moment_arms_mm"

    def robot_design(self) -> robot.FingerDesign | None:
        """The :class:`handgrasp.robot.FingerDesign` (signs, centres, tensions), or None with moment arms."""
        if self.signs is None:
            return None
        assert self.centres is not None  # validated together with signs (read_design)
        return robot.FingerDesign(self.finger, self.signs, self.centres, self.tensions_N)


@dataclass(frozen=True, eq=False)
class Design:
    """A validated hand design (from :func:`load_design` or :func:`parse_design`).

    Attributes
    ----------
    kind : {"robot", "human"}
    name : str
    description : str
    grasp : GraspModel
        The grasp model (``mu, torsion_ratio, cone_sides, cone, ball_radius``) the design is scored
        with (:func:`handgrasp.grasp_quality`).
    index, thumb : FingerSpec or None
        The fingers of a robot design; None for the human hand.
    source : str
        Where it came from (the file path, or ``"<mapping>"``).
    """

    kind: str
    name: str
    description: str
    grasp: GraspModel
    index: FingerSpec | None
    thumb: FingerSpec | None
    source: str

    def finger(self, finger: str) -> FingerSpec:
        """The :class:`FingerSpec` of ``finger`` (robot designs only)."""
        spec = self.index if finger == "index" else self.thumb if finger == "thumb" else None
        if spec is None:
            raise DesignFileError(f"{self.source}: a {self.kind} design has no {finger!r} finger section")
        return spec
