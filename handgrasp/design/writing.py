"""Writing a design: from the study's finger designs, to a plain mapping, to YAML text.

Everything written reads back (:func:`~handgrasp.design.reading.parse_design`) to an equal design.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from .. import config, robot
from ..errors import DesignFileError
from ..settings import ContactGeometry, GraspModel, resolve_contact, resolve_model
from ..yamlio import dump_yaml
from .format import Design
from .reading import parse_design

__all__ = ["from_finger_designs", "to_mapping", "dump_design"]


def from_finger_designs(index: robot.FingerDesign, thumb: robot.FingerDesign, *, name: str = "design",
                        description: str = "", grasp: GraspModel | None = None,
                        index_posture: npt.ArrayLike | None = None, thumb_posture: npt.ArrayLike | None = None,
                        index_contact: ContactGeometry | None = None, thumb_contact: ContactGeometry | None = None
                        ) -> Design:
    """A :class:`Design` of two :class:`handgrasp.robot.FingerDesign` (Shadow links, Table 1 diameters).

    Parameters
    ----------
    index, thumb : robot.FingerDesign
    name, description : str
    grasp : GraspModel, optional
        The grasp model; default the paper scenario's.
    index_posture, thumb_posture : (N,) array_like, optional
        Joint angles (deg); default the paper scenario's.
    index_contact, thumb_contact : ContactGeometry, optional
        Each finger's contact geometry; default the paper scenario's. With the postures, the keys of
        :func:`handgrasp.settings.hand_geometry`.

    Returns
    -------
    Design
        Validated like a file (:func:`parse_design`).
    """
    contacts = {"index": resolve_contact("index", index_contact), "thumb": resolve_contact("thumb", thumb_contact)}
    fingers = {}
    for f, d, posture in (("index", index, index_posture), ("thumb", thumb, thumb_posture)):
        if not isinstance(d, robot.FingerDesign) or d.finger != f:
            raise DesignFileError(f"{f} must be a FingerDesign of the {f}, got {d!r}")
        fingers[f] = {
            "posture_deg": [float(a) for a in (config.posture(f) if posture is None else np.ravel(posture))],
            "signs": [" ".join({1: "+", -1: "-", 0: "0"}[int(v)] for v in row) for row in d.signs],
            "centres": [float(u) for u in d.centres], "tensions_N": [float(t) for t in d.tensions],
            "contact_position": contacts[f].contact_position, "contact_tilt_deg": contacts[f].contact_tilt_deg}
    raw: dict[str, Any] = {"kind": "robot", "name": name, "grasp": resolve_model(grasp).as_dict(), **fingers}
    if description:
        raw["description"] = description
    return parse_design(raw, source=f"<design {name}>")


def to_mapping(design: Design) -> dict[str, Any]:
    """The design as a plain mapping (every field explicit); :func:`parse_design` reads it back.

    Returns
    -------
    dict
        JSON/YAML-ready (lists of floats, sign rows as strings).
    """
    out: dict[str, Any] = {"kind": design.kind, "name": design.name}
    if design.description:
        out["description"] = design.description
    out["grasp"] = design.grasp.as_dict()
    if design.kind == "robot":
        for f in config.FINGERS:
            s = design.finger(f)
            sec: dict[str, Any] = {"links_m": s.links_m.tolist(), "posture_deg": s.posture_deg.tolist()}
            if s.signs is not None:
                assert s.joint_diameters_mm is not None and s.centres is not None
                sec["joint_diameters_mm"] = s.joint_diameters_mm.tolist()
                sec["signs"] = [" ".join({1: "+", -1: "-", 0: "0"}[int(v)] for v in row) for row in s.signs]
                sec["centres"] = s.centres.tolist()
            else:
                sec["moment_arms_mm"] = s.moment_arms_mm.tolist()
            sec.update(tensions_N=s.tensions_N.tolist(), contact_position=s.contact.contact_position,
                       contact_tilt_deg=s.contact.contact_tilt_deg)
            out[f] = sec
    return out


def dump_design(design: Design, header: str | None = None) -> str:
    """YAML text of a design (:func:`to_mapping`), optionally after a ``#`` comment header.

    Returns
    -------
    str
        Loads back with :func:`load_design` to an equal design (floats are written exactly).
    """
    body = dump_yaml(to_mapping(design))
    lead = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines()) if header else ""
    return lead + body
