"""Every file in ``data/`` goes through one validating loader.

A data file ``X.csv`` is a small table transcribed from a published paper, with a provenance record
``X.provenance.json`` next to it (source, figure or table, how it was read, units, what is
uncertain). :data:`SCHEMAS` declares what each file must look like: its exact columns, the kind of
each column (text, number, integer, flag), which cells may be empty, value ranges, and the rows it
must have (an exact count, or exact values of a key column in order). :func:`load_table` checks all
of that and the provenance record, and raises :class:`~handgrasp.errors.DataFileError` naming the
file, the row (its line number in the file) and the column of the first problem: a truncated file,
a non-numeric cell or a value out of range never loads silently. Checks that relate several
columns to the model (tension sums, dependent moment arms) are made by the module that uses the
file (:mod:`handgrasp.human`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from .errors import DataFileError
from .paths import DATA_DIR

__all__ = ["Column", "Schema", "SCHEMAS", "load_table", "read_provenance", "data_dir"]


@dataclass(frozen=True)
class Column:
    """One column of a data file.

    Attributes
    ----------
    name : str
    kind : {"text", "number", "integer", "flag"}
        ``number`` cells must parse as finite floats; ``integer`` as whole numbers; ``flag`` as
        ``true``/``false``/``1``/``0``.
    empty : bool
        Empty cells allowed (they load as NaN, or ``""`` for text).
    low, high : float or None
        Inclusive bounds of numeric cells.
    choices : tuple or None
        Allowed values of a text column.
    """

    name: str
    kind: str = "number"
    empty: bool = False
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Schema:
    """What one data file must look like.

    Attributes
    ----------
    file : str
        File name in ``data/``.
    columns : tuple of Column
        Exactly these columns, in this order.
    rows : int or None
        Exact number of data rows (None: at least one).
    key : str or None
        Column whose values must be exactly ``keys`` (in order), or unique when ``keys`` is None.
    keys : tuple or None
    provenance : dict
        Entries the provenance record must have with exactly these values.
    """

    file: str
    columns: tuple[Column, ...]
    rows: int | None = None
    key: str | None = None
    keys: tuple[str, ...] | None = None
    provenance: dict[str, Any] = field(default_factory=dict)


def _num(name: str, empty: bool = False, low: float | None = None, high: float | None = None) -> Column:
    return Column(name, "number", empty, low, high)


def _text(name: str, empty: bool = False, choices: tuple[str, ...] | None = None) -> Column:
    return Column(name, "text", empty, choices=choices)


_INDEX_MUSCLES = ("FP", "FS", "EI", "EC", "LUM", "DI", "PI")
_THUMB_MUSCLES = ("AbPB", "AbPL", "ADDo", "ADDt", "DIO", "EPB", "EPL", "FPB", "FPL", "OPP")
_SD = 0.0  # standard deviations and tensions are >= 0

SCHEMAS: dict[str, Schema] = {s.file: s for s in (
    Schema("human_index_basis.csv",
           (_text("muscle"), _text("alias"), _num("F_max_N", low=_SD), _num("fx_N"), _num("fx_sd_N", low=_SD),
            _num("fy_N"), _num("fy_sd_N", low=_SD), _num("fz_N"), _num("fz_sd_N", low=_SD), _num("tau_y_Nm"),
            _num("tau_y_sd_Nm", low=_SD)),
           rows=7, key="muscle", keys=_INDEX_MUSCLES),
    Schema("human_thumb_basis.csv",
           (_text("muscle"), _num("F_max_test_N", low=_SD), _num("plm_N"), _num("uln_N"), _num("prx_N"),
            _num("norm_N", low=_SD), _num("norm_sd_N", low=_SD)),
           rows=10, key="muscle", keys=_THUMB_MUSCLES),
    Schema("human_index_moment_arms.csv",
           (_text("joint", choices=("MCP_abad", "MCP_flex", "PIP", "DIP")), _text("muscle"),
            _num("moment_arm_mm", low=-100, high=100), _text("derived_from", empty=True), _num("factor", empty=True),
            _text("note", empty=True)), rows=22),
    Schema("human_thumb_moment_arms.csv",
           (_text("joint", choices=("CMC_abad", "CMC_flex", "MP_abad", "MP_flex", "IP")), _text("muscle"),
            _num("moment_arm_mm", low=-100, high=100), _text("note", empty=True)), rows=30),
    Schema("paper_table1.csv",
           (_text("finger", choices=("index", "thumb")), _text("joint"), _text("label"),
            _num("diameter_mm", low=0.001, high=200), Column("decimals", "integer", low=0, high=6)), rows=9),
    Schema("paper_fig6.csv",
           (_text("target"), _text("quantity"), _text("class", empty=True), _num("whisker_low_N", True, 0),
            _num("q1_N", True, 0), _num("median_N", True, 0), _num("q3_N", True, 0), _num("whisker_high_N", True, 0),
            _num("value_N", True, 0), _text("type", choices=("V", "D", "V/D")), _text("note", empty=True)),
           rows=11, key="target",
           keys=("T11", "T12", "T13", "T14", "T9", "T10", "T7", "T15", "T16", "T21a", "T21b")),
    Schema("paper_routings.csv",
           (_text("figure", choices=("IJRR Fig. 7a", "IJRR Fig. 7b", "IJRR Fig. 9")),
            _text("design", choices=("fig9_result1", "fig9_result2", "fig7a", "fig7b")),
            _text("finger", choices=("index", "thumb")), Column("tendon", "integer", low=1, high=12),
            Column("last_joint", "integer", low=1, high=5),
            *(_text(f"j{i}", empty=i == 5, choices=("+", "-", "0", "?")) for i in range(1, 6)),
            _text("confidence", choices=("high", "medium", "low")), _text("note", empty=True)), rows=42),
    Schema("paper_fig9_tensions.csv",
           (_text("design", choices=("fig9_result1", "fig9_result2", "human")),
            _text("finger", choices=("index", "thumb")), Column("tendon", "integer", low=1, high=12),
            _text("label", empty=True), _num("tension_N", low=0, high=1000), _num("nominal_N", low=0, high=1000),
            _text("note", empty=True)), rows=47),
    Schema("jmd2014_fig3_base_matrices.csv",
           (_text("matrix", choices=("N+1", "N+2", "2N", "naive_2N")), _text("source"),
            Column("joint", "integer", low=1, high=3),
            *(_text(f"tendon{i}", empty=True, choices=("#", "0", "1", "-1")) for i in range(1, 7)),
            _text("termination_vector"), _text("note", empty=True)), rows=12),
    Schema("paper_claims.csv",
           (_text("id"), _text("target"), _text("quantity"), _text("unit", choices=("N", "%", "count", "ratio")),
            _num("paper_value", True), _num("paper_low", True), _num("paper_high", True), _text("tolerance"),
            _text("kind", choices=("V", "D", "V/D", "Q")), _text("where"), _text("key", True), _text("key_low", True),
            _text("key_high", True), _text("claim"), _text("rule")), rows=30, key="id"),
    # IJRR Fig. 2 read as points (pixels of its 400-dpi render, 1287 x 1056) and the posture and
    # contact geometry derived from them; maps_to names the scenario parameter a row is the reading of
    Schema("fig2_posture.csv",
           (_text("item"), _text("kind", choices=("point", "length", "angle", "fraction", "not_shown")),
            _text("finger", choices=("index", "thumb", "ball")), _num("x_px", True, 0, 1287),
            _num("y_px", True, 0, 1056), _num("value", True, -180, 1287), _text("unit", True, ("px", "deg")),
            _num("pick_sd", True, _SD), _num("low", True, -180, 180), _num("high", True, -180, 180),
            _text("maps_to", True, ("index_ab", "index_mcp", "index_pip", "index_dip", "thumb_cmc_ab",
                                    "thumb_cmc_flex", "thumb_mp_ab", "thumb_mp_flex", "thumb_ip",
                                    "index_contact_position", "index_contact_tilt_deg",
                                    "thumb_contact_position", "thumb_contact_tilt_deg")),
            _text("note")),
           rows=24, key="item",
           keys=("p_ball_centre", "ball_radius", "p_index_base", "p_index_mcp", "p_index_pip", "p_index_dip",
                 "p_index_contact", "p_thumb_base", "p_thumb_mp", "p_thumb_ip", "p_thumb_contact",
                 "index_ab", "index_mcp", "index_pip", "index_dip",
                 "thumb_cmc_ab", "thumb_cmc_flex", "thumb_mp_ab", "thumb_mp_flex", "thumb_ip",
                 "index_contact_position", "thumb_contact_position", "index_contact_tilt_deg",
                 "thumb_contact_tilt_deg"),
           provenance={"read_by": "handgrasp maintainers"}),
    # the calibration targets of the robot posture and contact geometry, fixed before any fit: each
    # published number (a copy of paper_claims.csv or paper_fig6.csv) with its set; the objective is in
    # the provenance record (handgrasp.calibration)
    Schema("calibration_targets.csv",
           (_text("id"), _text("set", choices=("calibration", "held_out", "neither")),
            _text("source", choices=("paper_claims.csv", "paper_fig6.csv")), _text("claim"),
            _text("statistic", True, ("q1_N", "median_N", "q3_N", "value_N")), _text("quantity"),
            _text("unit", choices=("N", "%", "count", "ratio")), _num("paper_value", True),
            _num("paper_low", True), _num("paper_high", True), _text("key", True), _text("key_low", True),
            _text("key_high", True), _text("enters", choices=("log_ratio", "log_complement_ratio", "none")),
            _text("reason")),
           rows=39, key="id", provenance={"read_by": "handgrasp maintainers"}),
)}


def data_dir(directory: str | Path | None = None) -> Path:
    """``data/`` of the checkout, or the folder given."""
    return DATA_DIR if directory is None else Path(directory)


def read_provenance(path: Path) -> dict[str, Any]:
    """The provenance record ``<stem>.provenance.json`` of a data file, checked to describe it."""
    ppath = path.with_name(path.stem + ".provenance.json")
    try:
        rec = json.loads(ppath.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataFileError(f"{path.name}: provenance record {ppath} is missing; every data file "
                            "needs its <stem>.provenance.json next to it") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataFileError(f"{path.name}: provenance record {ppath} is unreadable: {exc}") from None
    if not isinstance(rec, dict) or rec.get("file") != path.name:
        raise DataFileError(f"{path.name}: provenance record {ppath.name} does not describe this file "
                            f"(its 'file' is {rec.get('file') if isinstance(rec, dict) else None!r})")
    return rec


def _cell(path: Path, line: int, col: Column, text: str) -> Any:
    where = f"{path.name}: row {line}, column {col.name!r}"
    if text == "":
        if not col.empty:
            raise DataFileError(f"{where} is empty; expected {col.kind}")
        return "" if col.kind == "text" else math.nan
    if col.kind == "text":
        if col.choices is not None and text not in col.choices:
            raise DataFileError(f"{where} is {text!r}; expected one of {', '.join(col.choices)}")
        return text
    if col.kind == "flag":
        low = text.lower()
        if low not in ("true", "false", "1", "0"):
            raise DataFileError(f"{where} is {text!r}; expected true or false")
        return low in ("true", "1")
    try:
        value = float(text)
    except ValueError:
        raise DataFileError(f"{where} is {text!r}; expected a number") from None
    if not math.isfinite(value):
        raise DataFileError(f"{where} is {text!r}; expected a finite number")
    if col.kind == "integer":
        if not value.is_integer():
            raise DataFileError(f"{where} is {text!r}; expected a whole number")
        value = int(value)
    if (col.low is not None and value < col.low) or (col.high is not None and value > col.high):
        if col.high is None:
            allowed = f"a value >= {col.low:g}"
        elif col.low is None:
            allowed = f"a value <= {col.high:g}"
        else:
            allowed = f"a value in [{col.low:g}, {col.high:g}]"
        raise DataFileError(f"{where} is {text!r}; expected {allowed}")
    return value


def load_table(name: str | Schema, directory: str | Path | None = None) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read and validate one data file.

    Parameters
    ----------
    name : str or Schema
        File name in :data:`SCHEMAS` (or a schema, for files of a user's own folder).
    directory : path, optional
        Folder holding the file and its provenance record (default ``data/``).

    Returns
    -------
    table : DataFrame
        Columns as declared, numbers as float (NaN where empty), integers as int, text stripped.
    provenance : dict

    Raises
    ------
    DataFileError
        Missing/unreadable file or provenance record; wrong columns; wrong rows; an empty,
        non-numeric, non-finite or out-of-range cell (naming file, row and column).
    """
    schema = name if isinstance(name, Schema) else SCHEMAS.get(name)
    if schema is None:
        raise DataFileError(f"no schema for data file {name!r}; known: {', '.join(SCHEMAS)}")
    path = data_dir(directory) / schema.file
    rec = read_provenance(path)
    for key, want in schema.provenance.items():
        if rec.get(key) != want:
            raise DataFileError(f"{path.name}: provenance {key!r} is {rec.get(key)!r}; expected {want!r}")
    try:
        raw = pd.read_csv(path, dtype=str, keep_default_na=False)
    except FileNotFoundError:
        raise DataFileError(f"data file {path} is missing") from None
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise DataFileError(f"data file {path} is not a readable CSV: {exc}") from None
    got = tuple(str(c).strip() for c in raw.columns)
    want_cols = tuple(c.name for c in schema.columns)
    if got != want_cols:
        raise DataFileError(f"{path.name}: columns are {list(got)}; expected exactly {list(want_cols)}")
    n = len(raw)
    if n == 0 or (schema.rows is not None and n != schema.rows):
        expect = schema.rows if schema.rows is not None else "at least 1"
        raise DataFileError(f"{path.name}: {n} data rows; expected {expect} (a truncated or padded file?)")
    data: dict[str, list[Any]] = {c.name: [] for c in schema.columns}
    for i, row in enumerate(raw.itertuples(index=False, name=None)):
        for col, text in zip(schema.columns, row):
            data[col.name].append(_cell(path, i + 2, col, str(text).strip()))
    table = pd.DataFrame(data)
    if schema.key is not None:
        keys = list(table[schema.key])
        if schema.keys is not None and tuple(keys) != tuple(schema.keys):
            first = next((i for i, (a, b) in enumerate(zip(keys, schema.keys)) if a != b), 0)
            raise DataFileError(f"{path.name}: row {first + 2}, column {schema.key!r} is {keys[first]!r}; "
                                f"expected {schema.keys[first]!r} (rows must be exactly "
                                f"{', '.join(schema.keys)} in this order)")
        dup = sorted({k for k in keys if keys.count(k) > 1})
        if dup:
            raise DataFileError(f"{path.name}: column {schema.key!r} repeats {', '.join(map(str, dup))}")
    return table, rec
