"""Reading a design file: strict YAML, then every field checked with a message naming the field.

:func:`load_design` reads a file, :func:`parse_design` validates a mapping (the file's content);
every error is a :class:`~handgrasp.errors.DesignFileError` naming the file, the line, the field
(``index.tensions_N[3] (tendon 4)``), the value as the file wrote it and what is allowed.
"""

from __future__ import annotations

import difflib
import math
import numbers
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import config, kinematics, robot, structure
from ..errors import DesignFileError, HandgraspError
from ..params import Choice, Real, Rule, Str
from ..paths import DESIGNS_DIR
from ..settings import ContactGeometry, GraspModel
from ..yamlio import Span, Spans, YAMLInputError, kind_of, load_yaml
from .format import (
    _ARM,
    _CENTRE,
    _DIAMETER,
    _LINK,
    _MAX_TENDONS,
    _TENSION,
    FINGER_KEYS,
    KINDS,
    TOP_KEYS,
    Design,
    FingerSpec,
)

__all__ = ["load_design", "parse_design"]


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


def _grasp(rd: _Reader, value: Any) -> GraspModel:
    section = rd.mapping({} if value is None else value, "grasp")
    rd.keys(section, "grasp", config.GRASP_KEYS)
    # each value checked here, so that the message names the file's field and what was written
    given = {key: rd.scalar(v, f"grasp.{key}", config.SPEC[key].rule, config.SPEC[key].unit)
             for key, v in section.items()}
    return GraspModel.of(None, **given)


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
    contact_position = rd.scalar(section.get("contact_position", config.PAPER[f"{f}_contact_position"]),
                                 f"{f}.contact_position", config.SPEC[f"{f}_contact_position"].rule,
                                 "(fraction of the distal link)")
    contact_tilt = rd.scalar(section.get("contact_tilt_deg", config.PAPER[f"{f}_contact_tilt_deg"]),
                             f"{f}.contact_tilt_deg", config.SPEC[f"{f}_contact_tilt_deg"].rule, "deg")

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
    contact = ContactGeometry(f, contact_position, contact_tilt)
    try:
        robot.finger_jacobian(f, posture, contact=contact, links=links)
    except HandgraspError as exc:  # singular or nearly singular posture for this geometry
        raise rd.fail(f"{f}.posture_deg", f"{exc} (posture, links_m and contact geometry together)") from None
    for a in (links, posture, arms, tensions, signs, centres, diameters):
        if a is not None:
            a.setflags(write=False)
    return FingerSpec(finger=f, links_m=links, posture_deg=posture, moment_arms_mm=arms, tensions_N=tensions,
                      contact=contact, signs=signs, centres=centres, joint_diameters_mm=diameters)
