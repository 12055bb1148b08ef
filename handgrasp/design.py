"""Hand-design files: a robot hand (or the human hand) described in YAML, validated and scored.

Paper nouns (IJRR sections 2.1-2.3): a **design** of the index-thumb pinch is, per finger, its
kinematics (link lengths, grasp posture), its **structure matrix** (tendon routing: which side of
which joint each tendon crosses) with the **joint diameters** and normalised **centres of rotation**
u that turn it into moment arms, its **maximal tendon tensions** F0 and its contact geometry; plus the
grasp settings (friction, torsion, friction pyramid, ball radius). It is scored by the paper's
**grasp quality** GQ = r_ball + CL and the fingers' **MIV**s, compared with the human **MIV floors**.

File format (YAML; every field is checked, unknown keys are errors)::

    kind: robot              # robot (default) or human
    name: my hand            # optional label (default: the file's stem)
    description: ...         # optional free text
    grasp:                   # optional; every key defaults to params/paper.yaml
      mu: 0.5                #   Coulomb friction, [0, 5]
      torsion_ratio: 7.0     #   linear / rotational friction, (0, 1e12] or .inf
      cone_sides: 8          #   facets of the friction pyramid, 3..512
      cone: inscribed        #   inscribed | circumscribed
      ball_radius: 0.03      #   m, (0.001, 1]
    index:                   # robot only; 4 joints: MCP ab-ad, MCP flex, PIP, DIP
      links_m: [0.0, 0.045, 0.025, 0.026]  # m, link after each joint (0: next axis at the same point)
      posture_deg: [0, 45, 45, 10]         # deg, inside the Shadow joint limits
      joint_diameters_mm: [10.9, 21.0, 9.25, 5.14]  # mm (IJRR Table 1 by default)
      signs:                               # one row per joint, proximal -> distal, one column per tendon
        - "+ - 0 0 0 0 0 0"                #   + flexion/abduction side, - extension/adduction, 0 not crossed
        - ...
      centres: [0, 0, 0, 0]                # u in [-1, 1] per joint (0 = centred)
      tensions_N: [95.5, ...]              # N, one per tendon, > 0
      contact_position: 1.0                # fraction of the distal link, (0, 1]
      contact_tilt_deg: 0.0                # deg, [-60, 60]
    thumb:                   # 5 joints: CMC ab-ad, CMC flex, MP ab-ad, MP flex, IP
      ...

Instead of ``signs`` (+ ``joint_diameters_mm`` + ``centres``) a finger may give ``moment_arms_mm``
directly: one row per joint of signed moment arms (mm; positive = flexion/abduction side, 0 = not
crossed). ``signs`` also accepts the compact study form ``"++---/0+-+-/..."`` (rows joined by ``/``)
or rows as lists of -1/0/+1. ``kind: human`` takes only ``name``, ``description`` and ``grasp``: the
hand is the cadaveric basis vectors of :mod:`handgrasp.human` (VC00 index, P04 thumb). Omitted
finger fields default to the paper's scenario (``params/paper.yaml``: posture, contact geometry), the
Shadow link lengths (:data:`handgrasp.kinematics.LINK_AFTER_JOINT`), IJRR Table 1 diameters and
centred joints; ``tensions_N`` and the structure (``signs`` or ``moment_arms_mm``) are required.

Every error is a :class:`~handgrasp.errors.DesignFileError` whose message names the file, the field
(for example ``index.tensions_N[3]``), the value and what is allowed. The routing must be admissible
(Lee & Tsai 1991, :func:`handgrasp.structure.is_admissible`) at the given joint centres.
"""

from __future__ import annotations

import difflib
import math
import numbers
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from . import config, human, kinematics, robot, structure
from .errors import DesignFileError, HandgraspError
from .forceset import ForceSet
from .params import Choice, Real, Rule, Str
from .paths import DESIGNS_DIR
from .quality import GraspQuality, grasp_quality
from .yamlio import Span, Spans, YAMLInputError, dump_yaml, kind_of, load_yaml

__all__ = [
    "KINDS",
    "TOP_KEYS",
    "FINGER_KEYS",
    "WRENCH_LABELS",
    "FingerSpec",
    "Design",
    "load_design",
    "parse_design",
    "from_finger_designs",
    "to_mapping",
    "dump_design",
    "forcesets",
    "evaluate",
    "describe_direction",
    "plot_inputs",
    "design_tables",
]

#: Design kinds: a tendon-driven robot hand, or the human hand of the cadaveric data.
KINDS = ("robot", "human")
#: Top-level keys allowed per kind.
TOP_KEYS = {"robot": ("kind", "name", "description", "grasp", "index", "thumb"),
            "human": ("kind", "name", "description", "grasp")}
#: Keys of a finger section. ``signs`` and ``moment_arms_mm`` exclude each other.
FINGER_KEYS = ("links_m", "posture_deg", "joint_diameters_mm", "signs", "moment_arms_mm", "centres",
               "tensions_N", "contact_position", "contact_tilt_deg")
#: Components of a 6-D wrench in the object frame: forces (N) and torques scaled by 1 / ball radius
#: (N); z is the grasp axis (index contact at +z, thumb at -z; :mod:`handgrasp.grasp`).
WRENCH_LABELS = ("fx", "fy", "fz", "tx", "ty", "tz")
_WRENCH_WORDS = {"fx": "force along x", "fy": "force along y", "fz": "force along the grasp axis z",
                 "tx": "torque about x", "ty": "torque about y", "tz": "torsion about the grasp axis z"}

# Ranges of the finger fields. The bounds are generous physical limits whose job is to catch unit
# slips (a link in mm instead of m, a diameter in m instead of mm), not to judge a design.
_LINK = Real(0.0, 0.5)                       # m
_DIAMETER = Real(0.0, 100.0, open_low=True)  # mm
_ARM = Real(-100.0, 100.0)                   # mm
_CENTRE = Real(-1.0, 1.0)
_TENSION = Real(0.0, 1e5, open_low=True)     # N (the scenario's tension-sum rule allows up to 1e5 N)
_MAX_TENDONS = 32


# --------------------------------------------------------------------------------------------
# the validated design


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
    contact_position : float
        Contact point along the distal link, fraction of its length (1 = its end).
    contact_tilt_deg : float
        Contact normal turned toward the tip (deg).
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
    contact_position: float
    contact_tilt_deg: float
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
    grasp : dict
        Grasp settings ``mu, torsion_ratio, cone_sides, cone, ball_radius`` (keywords of
        :func:`handgrasp.grasp_quality`).
    index, thumb : FingerSpec or None
        The fingers of a robot design; None for the human hand.
    source : str
        Where it came from (the file path, or ``"<mapping>"``).
    """

    kind: str
    name: str
    description: str
    grasp: dict[str, Any]
    index: FingerSpec | None
    thumb: FingerSpec | None
    source: str

    def finger(self, finger: str) -> FingerSpec:
        """The :class:`FingerSpec` of ``finger`` (robot designs only)."""
        spec = self.index if finger == "index" else self.thumb if finger == "thumb" else None
        if spec is None:
            raise DesignFileError(f"{self.source}: a {self.kind} design has no {finger!r} finger section")
        return spec


# --------------------------------------------------------------------------------------------
# reading and checking


class _Reader:
    """Validation helpers that prefix every message with the file and the field."""

    def __init__(self, source: str, spans: Spans | None = None) -> None:
        self.source = source
        self.spans = spans if spans is not None else Spans()

    def span(self, field: str) -> Span | None:
        """Where the file wrote ``field`` (``index.tensions_N[3] (tendon 4)``), or None (a default, a mapping)."""
        bare = re.sub(r" \([^)]*\)", "", field)
        path = tuple(int(i) if i else k for k, i in re.findall(r"([^.\[\]]+)|\[(\d+)\]", bare))
        return self.spans.at(path) if field else None

    def fail(self, field: str, problem: str) -> DesignFileError:
        span = self.span(field)
        where = f"{self.source}, line {span.line}" if span is not None else self.source
        return DesignFileError(f"{where}: {field}: {problem}" if field else f"{where}: {problem}")

    def shown(self, value: Any, field: str) -> str:
        """A value in a message: as the file wrote it (with how YAML read it), else its Python form."""
        span = self.span(field)
        if span is None:
            return _shown(value)
        text = span.text if len(span.text) <= 80 else span.text[:77] + "..."
        return f"{text} ({kind_of(value)})"

    def keys(self, section: Mapping[Any, Any], field: str, allowed: Sequence[str]) -> None:
        for key in section:
            if not isinstance(key, str) or key not in allowed:
                close = difflib.get_close_matches(str(key), list(allowed), n=2)
                hint = f" (did you mean {' or '.join(close)}?)" if close else ""
                where = f"{field}.{key}" if field else str(key)
                raise self.fail(where, f"unknown key{hint}; allowed keys{' in ' + field if field else ''}: "
                                f"{', '.join(allowed)}")

    def mapping(self, value: Any, field: str) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(field, f"expected a mapping of key: value, got {self.shown(value, field)}")
        return value

    def scalar(self, value: Any, field: str, rule: Rule, unit: str = "") -> Any:
        try:
            return rule.check(value)
        except (TypeError, ValueError):
            hint = ""
            span = self.span(field)
            if isinstance(value, str) and _parses_as_float(value) and span is not None and span.text[:1] in "'\"":
                hint = " (quoted, so YAML reads it as text: remove the quotes)"
            unit_text = f" {unit}" if unit else ""
            raise self.fail(field, f"{self.shown(value, field)} is not allowed: expected {rule.describe()}"
                            f"{unit_text}{hint}") from None

    def sequence(self, value: Any, field: str, n: int, what: str) -> list[Any]:
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
            raise self.fail(field, f"expected a list of {n} {what}, got {self.shown(value, field)}")
        if len(value) != n:
            raise self.fail(field, f"expected {n} {what}, got {len(value)}")
        return list(value)

    def vector(self, value: Any, field: str, n: int, rule: Rule, unit: str, labels: Sequence[str],
               what: str) -> np.ndarray:
        items = self.sequence(value, field, n, what)
        return np.array([self.scalar(v, f"{field}[{i}] ({labels[i]})", rule, unit) for i, v in enumerate(items)],
                        dtype=float)


def _shown(value: Any) -> str:
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({type(value).__name__})"


def _parses_as_float(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _resolve(path: str | Path) -> Path:
    """A design file: as given (relative to the current folder), else among the package's files.

    ``designs/x.yaml`` not found from the current folder is looked up next to the shipped examples'
    folder (the repository root in a checkout, the package data in an install), so the examples are
    found from anywhere and ``design = "designs/x.yaml"`` works from a notebook run in ``notebooks/``.
    """
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    alt = DESIGNS_DIR.parent / p  # the repository root, or handgrasp/_resources in an install
    return alt if alt.exists() else p


def load_design(path: str | Path) -> Design:
    """Read and validate a design file.

    Parameters
    ----------
    path : str or Path
        A YAML design file (the format of this module's docstring). A relative path is taken from
        the current folder, else from the folder holding ``designs/`` (``designs/human.yaml`` is a
        shipped example wherever the package is installed).

    Returns
    -------
    Design

    Raises
    ------
    DesignFileError
        The file is missing or not YAML, or a field is missing, unknown, of the wrong shape, out of
        range, or the routing is not admissible (the message names the file and the field).
    """
    p = _resolve(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DesignFileError(f"design file {path} does not exist (examples: "
                              f"{', '.join(sorted(q.name for q in DESIGNS_DIR.glob('*.yaml')))} in "
                              f"{DESIGNS_DIR})") from None
    except IsADirectoryError:
        raise DesignFileError(f"design file {path} is a folder, expected a YAML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DesignFileError(f"design file {path} is not readable: {exc}") from None
    try:
        raw, spans = load_yaml(text)  # the strict reader: YAML 1.2 numbers, no duplicate keys, no objects
    except YAMLInputError as exc:
        raise DesignFileError(f"{path}: not valid YAML: {exc}") from None
    return parse_design(raw, source=str(path), default_name=p.stem, spans=spans)


def parse_design(raw: Any, *, source: str = "<mapping>", default_name: str = "design",
                 spans: Spans | None = None) -> Design:
    """Validate a design given as a mapping (the content of a design file).

    Parameters
    ----------
    raw : mapping
        As read from YAML: ``kind``, ``name``, ``description``, ``grasp`` and (robot) ``index``,
        ``thumb``.
    source : str
        Named in error messages (the file path).
    default_name : str
        The design's name when the mapping has none.
    spans : Spans, optional
        Lines and source text of the file's values (:func:`handgrasp.yamlio.load_yaml`), so that
        messages quote what the file says.

    Returns
    -------
    Design

    Raises
    ------
    DesignFileError
        Naming the field and what is allowed.
    """
    rd = _Reader(source, spans)
    if raw is None:
        raise rd.fail("", "the design file is empty; it needs at least 'index' and 'thumb' sections "
                      "(or 'kind: human')")
    top = rd.mapping(raw, "")
    kind = rd.scalar(top.get("kind", "robot"), "kind", Choice(*KINDS))
    if kind == "human" and ("index" in top or "thumb" in top):
        raise rd.fail("index" if "index" in top else "thumb", "not allowed with kind: human (the human hand is "
                      "the cadaveric basis vectors of handgrasp.human); finger sections need kind: robot; allowed "
                      f"keys with kind: human: {', '.join(TOP_KEYS['human'])}")
    rd.keys(top, "", TOP_KEYS[kind])
    name = rd.scalar(top.get("name", default_name), "name", Str())
    description = rd.scalar(top["description"], "description", Str()) if "description" in top else ""
    grasp = _grasp(rd, top.get("grasp", {}))
    fingers: dict[str, FingerSpec | None] = {"index": None, "thumb": None}
    if kind == "robot":
        for finger in config.FINGERS:
            if finger not in top:
                raise rd.fail(finger, f"missing: a robot design needs a '{finger}' section with at least "
                              "'signs' (or 'moment_arms_mm') and 'tensions_N'")
            fingers[finger] = _finger(rd, finger, top[finger])
    return Design(kind, name, description, grasp, fingers["index"], fingers["thumb"], source)


def _grasp(rd: _Reader, value: Any) -> dict[str, Any]:
    section = rd.mapping({} if value is None else value, "grasp")
    rd.keys(section, "grasp", config.GRASP_KEYS)
    out = dict(config.PAPER.grasp)
    for key, v in section.items():
        out[key] = rd.scalar(v, f"grasp.{key}", config.SPEC[key].rule, config.SPEC[key].unit)
    return out


def _sign_cell(c: Any) -> int | None:
    """-1/0/+1 of one entry of a sign row (``+``, ``-``, ``0``, ``+1``, ``-1`` or an int), else None."""
    if isinstance(c, bool):
        return None
    if isinstance(c, str):
        return {"+": 1, "-": -1, "0": 0, "+1": 1, "-1": -1}.get(c)
    if isinstance(c, numbers.Integral) and int(c) in (-1, 0, 1):
        return int(c)
    return None


def _sign_tokens(row: str) -> list[str]:
    """Entries of a sign row written as text: ``"+ - 0"``, ``"+-0"``, ``"+1, -1, 0"``."""
    out: list[str] = []
    for token in row.replace(",", " ").split():
        out.extend([token] if token in ("+1", "-1") else list(token))
    return out


def _signs(rd: _Reader, value: Any, field: str, n: int, names: Sequence[str]) -> np.ndarray:
    if isinstance(value, str):  # the compact study form "++-/0+-"
        if "/" not in value:
            raise rd.fail(field, f"expected {n} rows (a list of strings like '+ - 0 ...', one per joint "
                          f"{', '.join(names)}), or one string of rows joined by '/', got {rd.shown(value, field)}")
        value = value.split("/")
    rows = rd.sequence(value, field, n, f"rows (one per joint: {', '.join(names)})")
    out = []
    for i, row in enumerate(rows):
        where = f"{field}[{i}] ({names[i]})"
        if isinstance(row, str):
            cells: list[Any] = _sign_tokens(row)
        elif isinstance(row, Sequence):
            cells = list(row)
        else:
            raise rd.fail(where, f"expected a string like '+ - 0 +' or a list of -1/0/+1, got {rd.shown(row, where)}")
        vals = [_sign_cell(c) for c in cells]
        bad = next((c for c, v in zip(cells, vals) if v is None), None)
        if bad is not None or not cells:
            # a nested list usually means an unquoted row starting with "-" (YAML read it as a list)
            hint = (" (quote rows that start with '-', e.g. \"- + 0\", or YAML reads them as lists)"
                    if isinstance(bad, list) else "")
            raise rd.fail(where, f"entry {_shown(bad)} is not allowed: each entry is + (flexion/abduction side), "
                          f"- (extension/adduction side) or 0 (joint not crossed), or -1/0/+1{hint}")
        out.append(vals)
    lengths = {len(r) for r in out}
    if len(lengths) != 1:
        raise rd.fail(field, f"rows have different numbers of tendons {[len(r) for r in out]}; every row "
                      "needs one entry per tendon")
    return np.array(out, dtype=np.int64)


def _arms(rd: _Reader, value: Any, field: str, n: int, names: Sequence[str]) -> np.ndarray:
    rows = rd.sequence(value, field, n, f"rows (one per joint: {', '.join(names)})")
    out = []
    for i, row in enumerate(rows):
        where = f"{field}[{i}] ({names[i]})"
        if isinstance(row, (str, bytes, Mapping)) or not isinstance(row, Sequence):
            raise rd.fail(where, "expected a list of signed moment arms (mm), one per tendon, got "
                          f"{rd.shown(row, where)}")
        out.append([rd.scalar(v, f"{where}[{j}]", _ARM, "mm") for j, v in enumerate(row)])
    lengths = {len(r) for r in out}
    if len(lengths) != 1:
        raise rd.fail(field, f"rows have different numbers of tendons {[len(r) for r in out]}; every row "
                      "needs one entry per tendon")
    return np.array(out, dtype=float)


def _admissible_or_fail(rd: _Reader, R: np.ndarray, field: str, what: str) -> None:
    if structure.is_admissible(R):
        return
    failed = [c for c in structure.admissibility_conditions(R) if not c.holds]
    detail = "; ".join(f"{c.name}: {c.detail}" for c in failed) or "borderline positive-spanning test"
    raise rd.fail(field, f"the routing{what} is not admissible (Lee & Tsai 1991: rank N, a + and a - in every "
                  f"row, a strictly positive null vector): {detail}")


def _finger(rd: _Reader, finger: str, value: Any) -> FingerSpec:
    section = rd.mapping(value, finger)
    rd.keys(section, finger, FINGER_KEYS)
    n = config.N_JOINTS[finger]
    names = kinematics.JOINT_NAMES[finger]
    f = finger
    links = rd.vector(section.get("links_m", list(kinematics.LINK_AFTER_JOINT[f])), f"{f}.links_m", n, _LINK, "m",
                      names, "link lengths (m), one after each joint")
    if not links[-1] > 0:
        raise rd.fail(f"{f}.links_m[{n - 1}] ({names[-1]})", "the distal link must be longer than 0 m (the "
                      "contact lies on it)")
    posture_rules = [Real(lo, hi) for lo, hi in config.JOINT_LIMITS[f]]
    raw_posture = rd.sequence(section.get("posture_deg", list(config.posture(f))), f"{f}.posture_deg", n,
                              "joint angles (deg)")
    posture = np.array([rd.scalar(v, f"{f}.posture_deg[{i}] ({names[i]})", posture_rules[i], "deg (Shadow "
                                  "joint limits)") for i, v in enumerate(raw_posture)], dtype=float)
    contact_position = rd.scalar(section.get("contact_position", config.PAPER["contact_position"]),
                                 f"{f}.contact_position", config.SPEC["contact_position"].rule,
                                 "(fraction of the distal link)")
    contact_tilt = rd.scalar(section.get("contact_tilt_deg", config.PAPER["contact_tilt_deg"]),
                             f"{f}.contact_tilt_deg", config.SPEC["contact_tilt_deg"].rule, "deg")

    has_signs, has_arms = "signs" in section, "moment_arms_mm" in section
    if has_signs == has_arms:
        raise rd.fail(f, "give exactly one of 'signs' (with optional 'joint_diameters_mm' and 'centres') or "
                      f"'moment_arms_mm', got {'both' if has_signs else 'neither'}")
    signs = centres = diameters = None
    if has_signs:
        signs = _signs(rd, section["signs"], f"{f}.signs", n, names)
        m = signs.shape[1]
        diameters = rd.vector(section.get("joint_diameters_mm", list(robot.joint_diameters(f))),
                              f"{f}.joint_diameters_mm", n, _DIAMETER, "mm", names, "joint diameters (mm)")
        centres = rd.vector(section.get("centres", [0.0] * n), f"{f}.centres", n, _CENTRE, "", names,
                            "joint centres u in [-1, 1]")
    else:
        for key in ("joint_diameters_mm", "centres"):
            if key in section:
                raise rd.fail(f"{f}.{key}", "only allowed with 'signs' (they turn signs into moment arms); with "
                              "'moment_arms_mm' the arms are given directly")
        arms = _arms(rd, section["moment_arms_mm"], f"{f}.moment_arms_mm", n, names)
        m = arms.shape[1]
    structure_field = f"{f}.signs" if has_signs else f"{f}.moment_arms_mm"
    if not n + 1 <= m <= _MAX_TENDONS:
        raise rd.fail(structure_field, f"{m} tendons (columns) is not allowed: expected {n + 1} to "
                      f"{_MAX_TENDONS} (N joints need at least N + 1 tendons, Lee & Tsai 1991)")
    if "tensions_N" not in section:
        raise rd.fail(f"{f}.tensions_N", f"missing: the maximal tension of each of the {m} tendons (N), e.g. "
                      f"{robot.TENSION_SUM[f] / m:g} each for the paper's sum {robot.TENSION_SUM[f]:g} N")
    tensions = rd.vector(section["tensions_N"], f"{f}.tensions_N", m, _TENSION, "N",
                         [f"tendon {j + 1}" for j in range(m)], f"maximal tensions (N), one per tendon (the "
                         f"{m} columns of {structure_field})")
    if has_signs:
        assert signs is not None and diameters is not None and centres is not None
        _admissible_or_fail(rd, signs.astype(float), f"{f}.signs", f" {structure.signs_to_string(signs)}")
        # moment_arm_matrix is in m; the file and FingerSpec keep mm
        arms = 1000.0 * robot.moment_arm_matrix(signs, diameters, centres)
        if not np.all(centres == 0.0):
            _admissible_or_fail(rd, arms, f"{f}.centres", " with these joint centres (a side's moment arm "
                                "shrinks to 0 as |u| -> 1)")
    else:
        _admissible_or_fail(rd, arms, f"{f}.moment_arms_mm", "")
    try:
        robot.finger_jacobian(f, posture, contact_position=contact_position, contact_tilt_deg=contact_tilt,
                              links=links)
    except HandgraspError as exc:  # singular or nearly singular posture for this geometry
        raise rd.fail(f"{f}.posture_deg", f"{exc} (posture, links_m and contact geometry together)") from None
    for a in (links, posture, arms, tensions, signs, centres, diameters):
        if a is not None:
            a.setflags(write=False)
    return FingerSpec(finger=f, links_m=links, posture_deg=posture, moment_arms_mm=arms, tensions_N=tensions,
                      contact_position=float(contact_position), contact_tilt_deg=float(contact_tilt),
                      signs=signs, centres=centres, joint_diameters_mm=diameters)


# --------------------------------------------------------------------------------------------
# writing


def from_finger_designs(index: robot.FingerDesign, thumb: robot.FingerDesign, *, name: str = "design",
                        description: str = "", grasp: Mapping[str, Any] | None = None,
                        index_posture: npt.ArrayLike | None = None, thumb_posture: npt.ArrayLike | None = None,
                        contact_position: float | None = None, contact_tilt_deg: float | None = None) -> Design:
    """A :class:`Design` of two :class:`handgrasp.robot.FingerDesign` (Shadow links, Table 1 diameters).

    Parameters
    ----------
    index, thumb : robot.FingerDesign
    name, description : str
    grasp : mapping, optional
        Grasp settings; the paper's for the rest.
    index_posture, thumb_posture : (N,) array_like, optional
        Joint angles (deg); default the paper scenario's.
    contact_position, contact_tilt_deg : float, optional
        Both fingers' contact geometry; default the paper scenario's.

    Returns
    -------
    Design
        Validated like a file (:func:`parse_design`).
    """
    fingers = {}
    for f, d, posture in (("index", index, index_posture), ("thumb", thumb, thumb_posture)):
        if not isinstance(d, robot.FingerDesign) or d.finger != f:
            raise DesignFileError(f"{f} must be a FingerDesign of the {f}, got {d!r}")
        fingers[f] = {
            "posture_deg": [float(a) for a in (config.posture(f) if posture is None else np.ravel(posture))],
            "signs": [" ".join({1: "+", -1: "-", 0: "0"}[int(v)] for v in row) for row in d.signs],
            "centres": [float(u) for u in d.centres], "tensions_N": [float(t) for t in d.tensions]}
        if contact_position is not None:
            fingers[f]["contact_position"] = float(contact_position)
        if contact_tilt_deg is not None:
            fingers[f]["contact_tilt_deg"] = float(contact_tilt_deg)
    raw: dict[str, Any] = {"kind": "robot", "name": name, "grasp": dict(grasp or {}), **fingers}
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
    out["grasp"] = dict(design.grasp)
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
            sec.update(tensions_N=s.tensions_N.tolist(), contact_position=s.contact_position,
                       contact_tilt_deg=s.contact_tilt_deg)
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


# --------------------------------------------------------------------------------------------
# scoring


def _robot_forceset(spec: FingerSpec) -> ForceSet:
    d = spec.robot_design()
    if d is not None:  # the library's own path, so equal designs give bit-identical numbers
        return robot.finger_forceset(d, diameters_mm=spec.joint_diameters_mm, posture=spec.posture_deg,
                                     contact_position=spec.contact_position,
                                     contact_tilt_deg=spec.contact_tilt_deg, links=spec.links_m)
    # moment arms given directly: the same construction as robot.finger_forceset with R read from the file
    _, P, Nl = robot.finger_jacobian(spec.finger, spec.posture_deg, contact_position=spec.contact_position,
                                     contact_tilt_deg=spec.contact_tilt_deg, links=spec.links_m)
    RF = (spec.moment_arms_mm / 1000.0) * spec.tensions_N[None, :]  # (N, m), N m per unit activation
    return ForceSet.from_basis(P @ RF, Nl.T @ RF)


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
    return grasp_quality(fi, ft, **design.grasp), fi, ft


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
        "degenerate": q.degenerate, "grasp": dict(design.grasp),
    }
    out["floors_met"] = out["index_floor_met"] and out["thumb_floor_met"]
    if design.kind == "robot":
        out["fingers"] = {f: {"n_tendons": design.finger(f).n_tendons,
                              "tension_sum_N": float(design.finger(f).tensions_N.sum()),
                              "structure": design.finger(f).structure_source} for f in config.FINGERS}
    return out


# --------------------------------------------------------------------------------------------
# inputs of the figures and tables (plotting only draws: handgrasp.plotting.design)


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
