"""The model's settings objects: the grasp model and a fingertip's contact geometry, validated once.

A scenario (:mod:`handgrasp.config`) is a flat mapping of named values. The layers of the library
take two small frozen value objects built from it, instead of loose keyword arguments:

:class:`GraspModel`
    ``mu``, ``torsion_ratio``, ``cone_sides``, ``cone``, ``ball_radius``: friction, torsional
    friction, the linearised friction pyramid and the object (IJRR §2.1; book § methods-gws).
:class:`ContactGeometry`
    ``finger``, ``contact_position``, ``contact_tilt_deg``: where a robot fingertip touches the
    ball and how its contact normal is turned (book § methods-contact).

Each field has the name of its scenario parameter (a contact's ``contact_position`` is the
scenario's ``index_contact_position`` or ``thumb_contact_position``), and keeps it down to the
innermost function. An object is validated once, when it is made, by the scenario's own rules
(:data:`handgrasp.config.SPEC`), so a function that receives one trusts it. In a library signature
``None`` stands for the paper scenario's object (:data:`handgrasp.config.PAPER`).

Examples
--------
>>> GraspModel.of(mu=0.8).mu
0.8
>>> GraspModel.of(config.load("paper", cone_sides=16)).cone_sides
16
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from . import config
from .errors import ParameterError
from .params import validate

__all__ = ["GraspModel", "ContactGeometry", "hand_geometry", "resolve_model", "resolve_contact"]


@dataclass(frozen=True)
class GraspModel:
    """The grasp model of the two-finger pinch, shared by every pair a function scores.

    Parameters
    ----------
    mu : float
        Coulomb friction coefficient of both fingertips (0 is allowed and degenerate).
    torsion_ratio : float
        Ratio of linear to rotational friction, ``mu_rot = mu / torsion_ratio`` in the
        lambda-scaled wrench space (``inf``: no torsion, degenerate).
    cone_sides : int
        Facets K of the linearised friction pyramid.
    cone : {"inscribed", "circumscribed"}
        The pyramid inside or around the Coulomb cone.
    ball_radius : float
        Object (ball) radius r, m; also the torque scale length (lambda = 1 / r).

    Raises
    ------
    ParameterError
        A value outside its rule in :data:`handgrasp.config.SPEC` (the message names it).
    """

    mu: float
    torsion_ratio: float
    cone_sides: int
    cone: str
    ball_radius: float

    def __post_init__(self) -> None:
        checked = validate(self.as_dict(), {k: config.SPEC[k].rule for k in config.GRASP_KEYS})
        for key, value in checked.items():
            object.__setattr__(self, key, value)

    @classmethod
    def of(cls, values: Mapping[str, Any] | None = None, **changes: Any) -> GraspModel:
        """The grasp model of a scenario's values (``None``: the paper scenario), with ``changes``.

        Keys of ``values`` that are not grasp settings are ignored (a whole scenario may be passed);
        ``changes`` must be grasp settings.
        """
        for key in changes:
            if key not in config.GRASP_KEYS:
                raise ParameterError(f"unknown grasp setting {key!r}; allowed: {', '.join(config.GRASP_KEYS)}")
        base = config.PAPER if values is None else values
        return cls(**{k: changes[k] if k in changes else base[k] for k in config.GRASP_KEYS})

    def replace(self, **changes: Any) -> GraspModel:
        """A copy with some settings changed (validated again)."""
        return GraspModel.of(self.as_dict(), **changes)

    def as_dict(self) -> dict[str, Any]:
        """``{name: value}`` in the order of :data:`handgrasp.config.GRASP_KEYS` (for records)."""
        return {k: getattr(self, k) for k in config.GRASP_KEYS}


@dataclass(frozen=True)
class ContactGeometry:
    """Where one robot fingertip touches the ball.

    Parameters
    ----------
    finger : {"index", "thumb"}
    contact_position : float
        Contact point along the distal link, as a fraction of its length from the last joint, in
        (0, 1] (1 = the end of the link).
    contact_tilt_deg : float
        Contact normal turned toward the fingertip about the distal lateral axis, deg, in [-60, 60].

    Raises
    ------
    ParameterError
        An unknown finger, or a value outside its range or not a finite number.
    """

    finger: str
    contact_position: float
    contact_tilt_deg: float

    def __post_init__(self) -> None:
        if self.finger not in config.FINGERS:
            raise ParameterError(f"finger must be one of {config.FINGERS}, got {self.finger!r}")
        try:
            if isinstance(self.contact_position, bool) or isinstance(self.contact_tilt_deg, bool):
                raise TypeError("a boolean is not a number here")
            s, t = float(self.contact_position), float(self.contact_tilt_deg)
        except (TypeError, ValueError):
            raise ParameterError(f"contact_position and contact_tilt_deg must be numbers, got "
                                 f"{self.contact_position!r}, {self.contact_tilt_deg!r}") from None
        if not (math.isfinite(s) and 0.0 < s <= 1.0):
            raise ParameterError(f"contact_position={self.contact_position!r} is not allowed: expected a fraction "
                                 "of the distal link in (0, 1] (1 = its end)")
        if not (math.isfinite(t) and -60.0 <= t <= 60.0):
            raise ParameterError(f"contact_tilt_deg={self.contact_tilt_deg!r} is not allowed: expected an angle in "
                                 "[-60, 60] deg")
        object.__setattr__(self, "contact_position", s)
        object.__setattr__(self, "contact_tilt_deg", t)

    @classmethod
    def of(cls, finger: str, values: Mapping[str, Any] | None = None, **changes: Any) -> ContactGeometry:
        """One finger's contact geometry from a scenario's values (``None``: the paper scenario).

        ``values`` holds ``<finger>_contact_position`` and ``<finger>_contact_tilt_deg`` (a whole
        scenario may be passed); ``changes`` are ``contact_position`` / ``contact_tilt_deg``.
        """
        if finger not in config.FINGERS:
            raise ParameterError(f"finger must be one of {config.FINGERS}, got {finger!r}")
        _check_contact_changes(changes)
        base = config.PAPER if values is None else values
        position, tilt = config.FINGER_CONTACT_KEYS[finger]
        return cls(finger, changes.get("contact_position", base[position]),
                   changes.get("contact_tilt_deg", base[tilt]))

    def replace(self, **changes: Any) -> ContactGeometry:
        """A copy with ``contact_position`` and/or ``contact_tilt_deg`` changed (validated again; same finger)."""
        _check_contact_changes(changes)
        return dataclasses.replace(self, **changes)


def _check_contact_changes(changes: Mapping[str, Any]) -> None:
    for key in changes:
        if key not in ("contact_position", "contact_tilt_deg"):
            raise ParameterError(f"unknown contact setting {key!r}; allowed: contact_position, contact_tilt_deg")


def hand_geometry(values: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The robot hand's grasp geometry of a scenario's values (``None``: the paper scenario).

    ``{"index_posture": (deg, ...), "thumb_posture": (...), "index_contact": ContactGeometry,
    "thumb_contact": ContactGeometry}``: the keywords of :func:`handgrasp.robot.hand_quality` (and of
    :func:`handgrasp.montecarlo.run_monte_carlo`) that place the two fingers on the ball.
    """
    base = config.PAPER if values is None else values
    out: dict[str, Any] = {f"{f}_posture": tuple(float(base[k]) for k in config.POSTURE_KEYS[f])
                           for f in config.FINGERS}
    out.update({f"{f}_contact": ContactGeometry.of(f, base) for f in config.FINGERS})
    return out


def resolve_model(model: GraspModel | None) -> GraspModel:
    """``model``, or the paper scenario's grasp model for ``None``; anything else is an error."""
    if model is None:
        return _PAPER_MODEL
    if not isinstance(model, GraspModel):
        raise ParameterError(f"grasp_model must be a handgrasp.GraspModel or None, got {type(model).__name__} "
                             "(build one with GraspModel.of(scenario, **changes))")
    return model


def resolve_contact(finger: str, contact: ContactGeometry | None) -> ContactGeometry:
    """``contact`` (which must be ``finger``'s), or the paper scenario's contact of ``finger`` for ``None``."""
    if finger not in config.FINGERS:
        raise ParameterError(f"finger must be one of {config.FINGERS}, got {finger!r}")
    if contact is None:
        return _PAPER_CONTACT[finger]
    if not isinstance(contact, ContactGeometry):
        raise ParameterError(f"contact must be a handgrasp.ContactGeometry or None, got {type(contact).__name__} "
                             "(build one with ContactGeometry.of(finger, scenario, **changes))")
    if contact.finger != finger:
        raise ParameterError(f"the contact geometry is the {contact.finger}'s, not the {finger}'s")
    return contact


_PAPER_MODEL = GraspModel.of()
_PAPER_CONTACT = {f: ContactGeometry.of(f) for f in config.FINGERS}
