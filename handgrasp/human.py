"""The human hand: cadaveric basis vectors, moment arms, joint diameters and the human grasp quality.

Paper nouns (Inouye & Valero-Cuevas, IJRR 2013, section 2.1 and Table 1):

* **basis vectors** of each digit: the fingertip output produced by each muscle at maximal tension,
  measured on cadaveric hands. Index finger: Valero-Cuevas et al. 2000 (VC00) Fig. 3, 4-D vectors
  {fx, fy, fz, tau_y} at 25 % of maximal tension, so the loader scales them by 4. Thumb: Pearlman et
  al. 2004 (P04) Table 1, opposition pinch, 3-D vectors at F_MAX = 1/3 of maximal tension, so the
  loader scales them by 3;
* each digit's own frame: x = palmar (the inward contact normal in the pinch), y = ulnar,
  z = proximal;
* **feasible force sets** (FFS): index = the zero-fingertip-torque (tau_y = 0) slice of the 4-D
  zonotope; thumb = the 3-D zonotope of all 10 muscles (``method.md`` section 2.2, proven by the
  MIVs 2.89 / 5.37 N);
* **joint diameters** (IJRR Table 1) = largest positive minus smallest negative moment arm at a joint,
  from Valero-Cuevas et al. 1998 (VC98, index) and 2003 (VC03, thumb, opposition pinch);
* the human **grasp quality** of the 6 cm ball pinch (IJRR Fig. 9: 24.0 N).

Every data file in ``data/`` is validated on load against the expectations written in this module
(columns, muscles in order, finite numbers, tension sums) and against its ``<stem>.provenance.json``
record (file name, tension sum, loader scale factor); any mismatch raises
:class:`~handgrasp.errors.DataFileError` naming the file and the problem.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .errors import DataFileError, ParameterError
from .params import Choice, Int, Real, validate
from .paths import DATA_DIR

__all__ = [
    "INDEX_MUSCLES",
    "THUMB_MUSCLES",
    "INDEX_SCALE",
    "THUMB_SCALE",
    "INDEX_TENSION_SUM",
    "THUMB_TENSION_SUM",
    "INDEX_JOINTS",
    "THUMB_JOINTS",
    "PAPER",
    "GRASP_SPEC",
    "FIG1_SPEC",
    "TABLE1_SPEC",
    "SENSITIVITY_SPEC",
    "SENSITIVITY_CONE_SIDES",
    "index_basis",
    "thumb_basis",
    "index_basis_sd",
    "index_muscles",
    "thumb_muscles",
    "index_aliases",
    "index_max_tensions",
    "thumb_max_tensions",
    "thumb_norms",
    "index_moment_arms",
    "thumb_moment_arms",
    "joint_diameters",
    "paper_table1",
    "table1_diameters",
    "table1_comparison",
    "index_forceset",
    "thumb_forceset",
    "human_grasp_quality",
    "human_hand_numbers",
    "torsion_readings",
    "contact_sets",
    "fofs_sum",
    "resists_wrench",
    "external_wrench_test",
    "sensitivity_table",
    "torsion_sensitivity",
    "rounding_half_units",
    "rounding_study",
    "cli",
]

# --------------------------------------------------------------------------------------------
# Expectations the data files are checked against (the provenance records say the same).

#: VC00 muscle names, in file order (IJRR Fig. 1a labels).
INDEX_MUSCLES = ("FP", "FS", "EI", "EC", "LUM", "DI", "PI")
#: Full names used by ASB11 for the same muscles.
INDEX_ALIASES = ("FDP", "FDS", "EIP", "EDC", "LUM", "FDI", "FPI")
#: P04 muscle names, in file order (all 10, FPB included; tendon transfers excluded).
THUMB_MUSCLES = ("AbPB", "AbPL", "ADDo", "ADDt", "DIO", "EPB", "EPL", "FPB", "FPL", "OPP")
#: VC00 Fig. 3 gives vectors at 25 % of maximal tension.
INDEX_SCALE = 4.0
#: P04 Table 1 gives vectors at F_MAX = 1/3 of maximal tension.
THUMB_SCALE = 3.0
#: Sum of maximal tensions (N): IJRR section 2.2 (764 N; 478 N, i.e. 477.9 N from P04).
INDEX_TENSION_SUM = 764.0
THUMB_TENSION_SUM = 477.9

INDEX_BASIS_COLUMNS = ("muscle", "alias", "F_max_N", "fx_N", "fx_sd_N", "fy_N", "fy_sd_N",
                       "fz_N", "fz_sd_N", "tau_y_Nm", "tau_y_sd_Nm")
THUMB_BASIS_COLUMNS = ("muscle", "F_max_test_N", "plm_N", "uln_N", "prx_N", "norm_N", "norm_sd_N")
INDEX_MOMENT_COLUMNS = ("joint", "muscle", "moment_arm_mm", "derived_from", "factor", "note")
THUMB_MOMENT_COLUMNS = ("joint", "muscle", "moment_arm_mm", "note")
TABLE1_COLUMNS = ("finger", "joint", "label", "diameter_mm", "decimals")

#: Joints in IJRR Table 1 order (rows of the robot's structure matrices).
INDEX_JOINTS = ("MCP_abad", "MCP_flex", "PIP", "DIP")
THUMB_JOINTS = ("CMC_abad", "CMC_flex", "MP_abad", "MP_flex", "IP")

#: (joint, element) rows expected in the moment-arm files, in file order.
INDEX_MOMENT_ROWS = (
    ("MCP_abad", ("FDP", "FDS", "EIP", "EDC", "LUM", "DI", "PI")),
    ("MCP_flex", ("FDP", "FDS", "EIP", "EDC", "LUM", "DI", "PI")),
    ("PIP", ("FDP", "FDS", "DI", "proximal_slip")),
    ("DIP", ("FDP", "FDS", "DI", "terminal_slip")),
)
THUMB_MOMENT_ROWS = (
    ("CMC_abad", ("FPB", "ADD", "APB", "OPP", "FPL", "EPB", "EPL", "APL")),
    ("CMC_flex", ("FPB", "ADD", "APB", "OPP", "FPL", "EPB", "EPL", "APL")),
    ("MP_abad", ("FPB", "ADD", "APB", "FPL", "EPB", "EPL")),
    ("MP_flex", ("FPB", "ADD", "APB", "FPL", "EPB", "EPL")),
    ("IP", ("FPL", "EPL")),
)

#: The paper's published human numbers (IJRR section 2.2, Fig. 9).
PAPER = {"index_miv": 2.89, "thumb_miv": 5.37, "grasp_quality": 24.0,
         "index_tension_sum": 764.0, "thumb_tension_sum": 478.0}

#: ||(PLM, ULN, PRX)|| must agree with the printed ||F|| to this (N): the components are rounded to
#: 0.1 N and the magnitudes averaged separately (largest printed difference: ADDt, 0.087 N).
THUMB_NORM_TOL = 0.1

# --------------------------------------------------------------------------------------------
# Parameter specifications (notebooks and CLI validate against these).

#: Grasp settings of the human pinch (IJRR section 2.1): friction, cone linearisation, ball.
GRASP_SPEC = {
    "mu": Real(0.0, 5.0, open_low=True),
    "torsion_ratio": Real(0.0, None, open_low=True),
    "cone_sides": Int(3, 512),
    "cone": Choice("inscribed", "circumscribed"),
    "ball_radius": Real(0.001, 1.0),
}
#: ``table1_joint_diameters`` notebook.
TABLE1_SPEC = {"thumb_posture": Choice("opposition")}
#: ``fig1_human_hand`` notebook: the paper's grasp settings plus the two Fig. 1e test loads (N).
FIG1_SPEC = {**GRASP_SPEC, "load_maintained": Real(0.0, None, open_low=True),
             "load_failed": Real(0.0, None, open_low=True)}
#: ``human_sensitivity`` notebook: the paper's grasp settings, the largest cone side count, and the
#: size and seed of the rounding study.
SENSITIVITY_SPEC = {**GRASP_SPEC, "max_cone_sides": Int(4, 512), "rounding_draws": Int(0, 100000),
                    "seed": Int(0, None)}
#: Cone side counts of the sensitivity study (those above ``max_cone_sides`` are skipped).
SENSITIVITY_CONE_SIDES = (4, 6, 8, 12, 16, 32, 64)


# --------------------------------------------------------------------------------------------
# Reading and validating files.

def _dir(data_dir) -> Path:
    return DATA_DIR if data_dir is None else Path(data_dir)


def _provenance(path: Path) -> dict[str, Any]:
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


def _read_csv(path: Path, columns: Sequence[str]) -> pd.DataFrame:
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except FileNotFoundError:
        raise DataFileError(f"data file {path} is missing") from None
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise DataFileError(f"data file {path} is not a readable CSV: {exc}") from None
    got = tuple(str(c).strip() for c in df.columns)
    if got != tuple(columns):
        raise DataFileError(f"{path.name}: columns are {list(got)}; expected exactly {list(columns)}")
    df.columns = list(columns)
    return df.apply(lambda s: s.str.strip())


def _numeric(df: pd.DataFrame, path: Path, columns: Sequence[str], *, allow_empty=()) -> pd.DataFrame:
    """Convert ``columns`` to float; empty cells only where ``allow_empty`` (they become NaN there)."""
    out = df.copy()
    for col in columns:
        vals = []
        for i, text in enumerate(df[col]):
            if text == "" and col in allow_empty:
                vals.append(math.nan)
                continue
            try:
                v = float(text)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise DataFileError(f"{path.name}: row {i + 2}, column {col!r} is {text!r}; "
                                    "expected a finite number")
            vals.append(v)
        out[col] = np.array(vals, dtype=float)
    return out


def _check_muscles(df: pd.DataFrame, path: Path, expected: Sequence[str]) -> None:
    got = tuple(df["muscle"])
    if got != tuple(expected):
        raise DataFileError(f"{path.name}: muscles are {list(got)}; expected exactly {list(expected)} "
                            "in this order")


def _check_sum(path: Path, rec: Mapping[str, Any], tensions: np.ndarray, expected: float) -> None:
    total = float(np.sum(tensions))
    declared = rec.get("tension_sum_N")
    if not isinstance(declared, (int, float)) or not math.isclose(float(declared), expected, rel_tol=1e-12):
        raise DataFileError(f"{path.name}: provenance tension_sum_N is {declared!r}; expected {expected} N")
    if not math.isclose(total, expected, rel_tol=1e-9):
        raise DataFileError(f"{path.name}: maximal tensions sum to {total:.6g} N; the provenance record "
                            f"and the IJRR say {expected} N")


def _check_scale(path: Path, rec: Mapping[str, Any], expected: float) -> None:
    factor = (rec.get("loader_scaling") or {}).get("factor")
    if not isinstance(factor, (int, float)) or float(factor) != expected:
        raise DataFileError(f"{path.name}: provenance loader_scaling.factor is {factor!r}; the loader "
                            f"applies {expected}")


def _check_nonnegative(df: pd.DataFrame, path: Path, columns: Sequence[str]) -> None:
    for col in columns:
        bad = np.flatnonzero(df[col].to_numpy() < 0)
        if bad.size:
            raise DataFileError(f"{path.name}: row {bad[0] + 2}, column {col!r} is {df[col].iloc[bad[0]]}; "
                                "expected a value >= 0 (a tension or an SD)")


def _index_table(data_dir=None) -> pd.DataFrame:
    path = _dir(data_dir) / "human_index_basis.csv"
    rec = _provenance(path)
    df = _read_csv(path, INDEX_BASIS_COLUMNS)
    _check_muscles(df, path, INDEX_MUSCLES)
    if tuple(df["alias"]) != INDEX_ALIASES:
        raise DataFileError(f"{path.name}: aliases are {list(df['alias'])}; expected {list(INDEX_ALIASES)}")
    df = _numeric(df, path, INDEX_BASIS_COLUMNS[2:])
    _check_nonnegative(df, path, ["F_max_N", "fx_sd_N", "fy_sd_N", "fz_sd_N", "tau_y_sd_Nm"])
    _check_sum(path, rec, df["F_max_N"].to_numpy(), INDEX_TENSION_SUM)
    _check_scale(path, rec, INDEX_SCALE)
    return df


def _thumb_table(data_dir=None) -> pd.DataFrame:
    path = _dir(data_dir) / "human_thumb_basis.csv"
    rec = _provenance(path)
    df = _read_csv(path, THUMB_BASIS_COLUMNS)
    _check_muscles(df, path, THUMB_MUSCLES)
    df = _numeric(df, path, THUMB_BASIS_COLUMNS[1:])
    _check_nonnegative(df, path, ["F_max_test_N", "norm_N", "norm_sd_N"])
    _check_sum(path, rec, THUMB_SCALE * df["F_max_test_N"].to_numpy(), THUMB_TENSION_SUM)
    _check_scale(path, rec, THUMB_SCALE)
    comp = np.linalg.norm(df[["plm_N", "uln_N", "prx_N"]].to_numpy(), axis=1)
    diff = np.abs(comp - df["norm_N"].to_numpy())
    if np.any(diff > THUMB_NORM_TOL):
        i = int(np.argmax(diff))
        raise DataFileError(f"{path.name}: muscle {df['muscle'].iloc[i]}: |(PLM, ULN, PRX)| = {comp[i]:.3f} N "
                            f"but ||F|| = {df['norm_N'].iloc[i]} N; they must agree to {THUMB_NORM_TOL} N "
                            "(a transcription error?)")
    return df


# --------------------------------------------------------------------------------------------
# Basis vectors and tensions.

def index_basis(data_dir=None) -> np.ndarray:
    """Index-finger basis vectors at maximal tension (VC00 Fig. 3 means x 4).

    Parameters
    ----------
    data_dir : path-like, optional
        Folder holding ``human_index_basis.csv`` and its provenance record (default ``data/``).

    Returns
    -------
    (4, 7) array
        Rows fx, fy, fz (N) and tau_y (N m) in the index fingertip frame (x palmar, y ulnar,
        z proximal); columns the muscles of :func:`index_muscles`.

    Raises
    ------
    DataFileError
        If the file or its provenance record is missing or malformed.
    """
    df = _index_table(data_dir)
    return INDEX_SCALE * df[["fx_N", "fy_N", "fz_N", "tau_y_Nm"]].to_numpy().T


def index_basis_sd(data_dir=None) -> np.ndarray:
    """Published SDs of the index basis vectors, at 25 % of maximal tension (unscaled).

    Returns
    -------
    (4, 7) array
        SDs of fx, fy, fz (N) and tau_y (N m) across the 11 specimens, as printed in VC00 Fig. 3.
    """
    df = _index_table(data_dir)
    return df[["fx_sd_N", "fy_sd_N", "fz_sd_N", "tau_y_sd_Nm"]].to_numpy().T


def thumb_basis(data_dir=None) -> np.ndarray:
    """Thumb basis vectors at maximal tension (P04 Table 1 opposition-pinch components x 3).

    Parameters
    ----------
    data_dir : path-like, optional
        Folder holding ``human_thumb_basis.csv`` and its provenance record (default ``data/``).

    Returns
    -------
    (3, 10) array
        Rows palmar, ulnar, proximal force (N) in the thumb-tip frame; columns the muscles of
        :func:`thumb_muscles`.
    """
    df = _thumb_table(data_dir)
    return THUMB_SCALE * df[["plm_N", "uln_N", "prx_N"]].to_numpy().T


def thumb_norms(data_dir=None) -> tuple[np.ndarray, np.ndarray]:
    """Printed thumb-tip force magnitudes ||F|| and their SDs at F_MAX (N), each (10,)."""
    df = _thumb_table(data_dir)
    return df["norm_N"].to_numpy(), df["norm_sd_N"].to_numpy()


def index_muscles(data_dir=None) -> list[str]:
    """Index muscle names in column order (VC00 names, as labelled in IJRR Fig. 1a)."""
    return list(_index_table(data_dir)["muscle"])


def index_aliases(data_dir=None) -> list[str]:
    """Full names of the index muscles (FDP, FDS, EIP, EDC, LUM, FDI, FPI), column order."""
    return list(_index_table(data_dir)["alias"])


def thumb_muscles(data_dir=None) -> list[str]:
    """Thumb muscle names in column order (P04 names)."""
    return list(_thumb_table(data_dir)["muscle"])


def index_max_tensions(data_dir=None) -> np.ndarray:
    """(7,) maximal muscle forces of the index (N), VC00 Table 1; they sum to 764 N."""
    return _index_table(data_dir)["F_max_N"].to_numpy()


def thumb_max_tensions(data_dir=None) -> np.ndarray:
    """(10,) maximal muscle forces of the thumb (N) = 3 x P04 F_MAX; they sum to 477.9 N."""
    return THUMB_SCALE * _thumb_table(data_dir)["F_max_test_N"].to_numpy()


# --------------------------------------------------------------------------------------------
# Moment arms and joint diameters.

def _check_rows(df: pd.DataFrame, path: Path, expected) -> None:
    want = [(j, m) for j, muscles in expected for m in muscles]
    got = list(zip(df["joint"], df["muscle"]))
    if got != want:
        first = next((i for i, (g, w) in enumerate(zip(got, want)) if g != w), min(len(got), len(want)))
        raise DataFileError(f"{path.name}: (joint, muscle) rows differ from the expected list at row "
                            f"{first + 2}: got {got[first] if first < len(got) else 'end of file'}, "
                            f"expected {want[first] if first < len(want) else 'end of file'} "
                            f"({len(got)} rows, expected {len(want)})")


def index_moment_arms(data_dir=None) -> pd.DataFrame:
    """Index-finger nominal moment arms (VC98 Table 1, with the Table 2 dependent values).

    Parameters
    ----------
    data_dir : path-like, optional

    Returns
    -------
    DataFrame
        One row per (joint, element): ``joint`` (MCP_abad, MCP_flex, PIP, DIP), ``muscle``,
        ``moment_arm_mm`` (signed, mm; positive = adduction at MCP_abad, flexion elsewhere),
        ``derived_from`` and ``factor`` (dependent values: value = factor x that element's value at
        the same joint; empty/NaN otherwise) and ``note``.

    Raises
    ------
    DataFileError
        Missing/malformed file, unexpected rows, or a dependent value that breaks its rule.
    """
    path = _dir(data_dir) / "human_index_moment_arms.csv"
    rec = _provenance(path)
    _check_scale(path, rec, 1.0)
    df = _read_csv(path, INDEX_MOMENT_COLUMNS)
    _check_rows(df, path, INDEX_MOMENT_ROWS)
    df = _numeric(df, path, ["moment_arm_mm", "factor"], allow_empty=("factor",))
    for i, row in df.iterrows():
        ref, fac = row["derived_from"], row["factor"]
        if (ref == "") != math.isnan(fac):
            raise DataFileError(f"{path.name}: row {i + 2}: 'derived_from' and 'factor' must be both "
                                "empty or both given")
        if ref == "":
            continue
        match = df[(df["joint"] == row["joint"]) & (df["muscle"] == ref)]
        if len(match) != 1:
            raise DataFileError(f"{path.name}: row {i + 2}: derived_from {ref!r} is not an element at "
                                f"joint {row['joint']}")
        want = fac * float(match["moment_arm_mm"].iloc[0])
        if not math.isclose(row["moment_arm_mm"], want, rel_tol=1e-9, abs_tol=1e-12):
            raise DataFileError(f"{path.name}: row {i + 2}: {row['muscle']} at {row['joint']} is "
                                f"{row['moment_arm_mm']} mm but its rule says {fac} x {ref} = {want:.6g} mm")
    return df.reset_index(drop=True)


def thumb_moment_arms(data_dir=None) -> pd.DataFrame:
    """Thumb moment arms, opposition pinch (VC03 Table 1 means).

    Returns
    -------
    DataFrame
        One row per (joint, muscle): ``joint`` (CMC_abad, CMC_flex, MP_abad, MP_flex, IP),
        ``muscle``, ``moment_arm_mm`` (signed, mm; positive = abduction at the ab-ad joints,
        flexion elsewhere), ``note``.
    """
    path = _dir(data_dir) / "human_thumb_moment_arms.csv"
    rec = _provenance(path)
    _check_scale(path, rec, 1.0)
    df = _read_csv(path, THUMB_MOMENT_COLUMNS)
    _check_rows(df, path, THUMB_MOMENT_ROWS)
    return _numeric(df, path, ["moment_arm_mm"]).reset_index(drop=True)


def _extreme(group: pd.DataFrame, pick) -> tuple[float, str]:
    value = float(pick(group["moment_arm_mm"]))
    names = group.loc[group["moment_arm_mm"] == value, "muscle"]
    return value, "/".join(names)  # ties (EIP = EDC at the MCP) are reported together


def joint_diameters(data_dir=None) -> pd.DataFrame:
    """Joint diameters implied by the human moment arms (IJRR section 2.2, Table 1).

    Diameter = largest positive moment arm - smallest (most negative) moment arm at the joint
    (``method.md`` section 4.2).

    Returns
    -------
    DataFrame
        Rows in IJRR Table 1 order (index MCP_abad, MCP_flex, PIP, DIP; thumb CMC_abad, CMC_flex,
        MP_abad, MP_flex, IP); columns ``finger``, ``joint``, ``max_arm_mm``, ``max_muscle``,
        ``min_arm_mm``, ``min_muscle``, ``diameter_mm`` (mm).

    Raises
    ------
    DataFileError
        If a joint lacks a positive or a negative moment arm (no diameter is defined).
    """
    rows = []
    for finger, df, joints in (("index", index_moment_arms(data_dir), INDEX_JOINTS),
                               ("thumb", thumb_moment_arms(data_dir), THUMB_JOINTS)):
        for joint in joints:
            g = df[df["joint"] == joint]
            hi, hi_m = _extreme(g, np.max)
            lo, lo_m = _extreme(g, np.min)
            if not (hi > 0 > lo):
                raise DataFileError(f"{finger} moment arms at {joint}: need a positive and a negative "
                                    f"moment arm to define a diameter, got max {hi} and min {lo} mm")
            rows.append({"finger": finger, "joint": joint, "max_arm_mm": hi, "max_muscle": hi_m,
                         "min_arm_mm": lo, "min_muscle": lo_m, "diameter_mm": hi - lo})
    return pd.DataFrame(rows)


def paper_table1(data_dir=None) -> pd.DataFrame:
    """IJRR Table 1 as printed: ``finger``, ``joint``, ``label``, ``diameter_mm``, ``decimals``."""
    path = _dir(data_dir) / "paper_table1.csv"
    rec = _provenance(path)
    _check_scale(path, rec, 1.0)
    df = _read_csv(path, TABLE1_COLUMNS)
    want = [("index", j) for j in INDEX_JOINTS] + [("thumb", j) for j in THUMB_JOINTS]
    got = list(zip(df["finger"], df["joint"]))
    if got != want:
        raise DataFileError(f"{path.name}: (finger, joint) rows are {got}; expected {want}")
    df = _numeric(df, path, ["diameter_mm", "decimals"])
    if np.any(df["diameter_mm"] <= 0) or np.any(df["decimals"] != np.round(df["decimals"])) \
            or np.any(df["decimals"] < 0):
        raise DataFileError(f"{path.name}: diameters must be > 0 mm and 'decimals' a whole number >= 0")
    df["decimals"] = df["decimals"].astype(int)
    return df


def table1_diameters(data_dir=None) -> dict[str, np.ndarray]:
    """The paper's printed joint diameters (IJRR Table 1), used as the robot's joint diameters.

    Returns
    -------
    dict
        ``{"index": (4,) array, "thumb": (5,) array}`` in mm, rows in the order of
        :data:`INDEX_JOINTS` / :data:`THUMB_JOINTS`.
    """
    df = paper_table1(data_dir)
    return {f: df.loc[df["finger"] == f, "diameter_mm"].to_numpy() for f in ("index", "thumb")}


def table1_comparison(data_dir=None) -> pd.DataFrame:
    """Computed joint diameters beside IJRR Table 1.

    Returns
    -------
    DataFrame
        :func:`joint_diameters` plus ``label``, ``paper_mm``, ``decimals``, ``rounded_mm`` (the
        computed value at the printed precision, rounded half-up as printed) and ``matches``
        (``rounded_mm`` equals the printed value).
    """
    comp = joint_diameters(data_dir)
    paper = paper_table1(data_dir)
    out = comp.merge(paper[["finger", "joint", "label", "diameter_mm", "decimals"]]
                     .rename(columns={"diameter_mm": "paper_mm"}), on=["finger", "joint"], validate="1:1")
    # Half-up rounding on the decimal value (10.85 -> 10.9, 15.45 -> 15.5), as the paper printed.
    scale = 10.0 ** out["decimals"].to_numpy()
    out["rounded_mm"] = np.floor(np.round(out["diameter_mm"].to_numpy() * scale, 9) + 0.5) / scale
    out["matches"] = np.isclose(out["rounded_mm"], out["paper_mm"], rtol=0.0, atol=1e-9)
    return out[["finger", "joint", "label", "max_muscle", "max_arm_mm", "min_muscle", "min_arm_mm",
                "diameter_mm", "rounded_mm", "paper_mm", "decimals", "matches"]]


# --------------------------------------------------------------------------------------------
# Force sets and the grasp.

def index_forceset(data_dir=None):
    """Human index FFS: the tau_y = 0 slice ``{A a : t a = 0, a in [0,1]^7}`` (forces in N).

    ``A`` = the force rows of :func:`index_basis`, ``t`` = its torque row (N m).

    Returns
    -------
    handgrasp.ForceSet
    """
    from .forceset import ForceSet

    B = index_basis(data_dir)
    return ForceSet.from_basis(B[:3], B[3:4])


def thumb_forceset(data_dir=None):
    """Human thumb FFS: the zonotope ``{B a : a in [0,1]^10}`` of :func:`thumb_basis` (N).

    Returns
    -------
    handgrasp.ForceSet
    """
    from .forceset import ForceSet

    return ForceSet.from_basis(thumb_basis(data_dir))


def human_grasp_quality(*, data_dir=None, **grasp_kwargs):
    """The grasp quality of the human pinch (``handgrasp.grasp_quality`` on the two human FFS).

    Parameters
    ----------
    data_dir : path-like, optional
    **grasp_kwargs
        Passed to :func:`handgrasp.grasp_quality` (``mu``, ``torsion_ratio``, ``cone_sides``,
        ``cone``, ``ball_radius``, ``method``).

    Returns
    -------
    handgrasp.GraspQuality
    """
    from .quality import grasp_quality

    return grasp_quality(index_forceset(data_dir), thumb_forceset(data_dir), **grasp_kwargs)


def human_hand_numbers(*, data_dir=None, **grasp_kwargs) -> dict[str, Any]:
    """Headline numbers of the human hand.

    Parameters
    ----------
    data_dir : path-like, optional
    **grasp_kwargs
        Grasp settings (see :func:`human_grasp_quality`); defaults are the paper's (mu 0.5, ratio 7,
        8-sided inscribed pyramid, 3 cm ball radius).

    Returns
    -------
    dict
        ``index_miv``, ``thumb_miv`` (N), ``ball_radius`` (radius of the largest GWS ball, N),
        ``characteristic_length`` (N), ``grasp_quality`` (N), ``weakest_direction`` (list of 6
        floats, unit wrench direction, scaled object frame) -- plain Python types.
    """
    from .quality import grasp_quality

    ifs, tfs = index_forceset(data_dir), thumb_forceset(data_dir)
    q = grasp_quality(ifs, tfs, **grasp_kwargs)
    wd = q.weakest_direction
    return {
        "index_miv": float(ifs.miv),
        "thumb_miv": float(tfs.miv),
        "ball_radius": float(q.ball_radius),
        "characteristic_length": float(q.characteristic_length),
        "grasp_quality": float(q.value),
        "weakest_direction": None if wd is None else [float(x) for x in np.asarray(wd).ravel()],
    }


def torsion_readings(mu=0.5, ratio=7.0, ball_radius=0.03) -> pd.DataFrame:
    """Readings of the paper's "ratio of linear to rotational friction = 7" as ``torsion_ratio``.

    ``grasp_quality`` bounds the scaled torsion by ``lambda |tau_n| <= (mu / torsion_ratio) f_n``
    with ``lambda = 1 / ball_radius``. A physical torsional coefficient gamma (a length, ``|tau_n| <=
    gamma f_n``) is therefore the setting ``torsion_ratio = mu * ball_radius / gamma``
    (``method.md`` section 2.6).

    Parameters
    ----------
    mu : float
        Coulomb coefficient.
    ratio : float
        The paper's ratio (7).
    ball_radius : float
        r (m), the torque scale length.

    Returns
    -------
    DataFrame
        Columns ``reading``, ``gamma_mm`` (physical torsional coefficient, mm), ``scaled``
        (``lambda gamma``, dimensionless) and ``torsion_ratio`` (the equivalent argument of
        ``grasp_quality``).
    """
    r_mm = 1000.0 * ball_radius
    gammas = {
        "mu/7 in the scaled wrench space (default)": r_mm * mu / ratio,
        "gamma = (mu/7) mm": mu / ratio,
        "gamma = (mu/7) cm": 10.0 * mu / ratio,
        "gamma = 2.5 mm x mu (T-RO)": 2.5 * mu,
    }
    rows = [{"reading": k, "gamma_mm": g, "scaled": g / r_mm, "torsion_ratio": mu * r_mm / g}
            for k, g in gammas.items()]
    return pd.DataFrame(rows)


def sensitivity_table(*, mu=0.5, torsion_ratio=7.0, ball_radius=0.03,
                      cone_sides=SENSITIVITY_CONE_SIDES, data_dir=None) -> pd.DataFrame:
    """Human GQ, r_ball and CL versus the friction-pyramid linearisation.

    Parameters
    ----------
    mu, torsion_ratio, ball_radius : float
        Fixed grasp settings.
    cone_sides : sequence of int
        Pyramid side counts K.

    Returns
    -------
    DataFrame
        One row per (K, kind): ``cone_sides``, ``cone``, ``ball_radius_N``, ``characteristic_length_N``,
        ``grasp_quality_N``.
    """
    from .quality import grasp_quality

    ifs, tfs = index_forceset(data_dir), thumb_forceset(data_dir)
    rows = []
    for K in cone_sides:
        for kind in ("inscribed", "circumscribed"):
            q = grasp_quality(ifs, tfs, mu=mu, torsion_ratio=torsion_ratio, cone_sides=int(K),
                              cone=kind, ball_radius=ball_radius)
            rows.append({"cone_sides": int(K), "cone": kind, "ball_radius_N": float(q.ball_radius),
                         "characteristic_length_N": float(q.characteristic_length),
                         "grasp_quality_N": float(q.value)})
    return pd.DataFrame(rows)


def torsion_sensitivity(*, mu=0.5, cone_sides=8, cone="inscribed", ball_radius=0.03,
                        ratio=7.0, data_dir=None) -> pd.DataFrame:
    """Human r_ball, CL and GQ for each reading of the torsion ratio (:func:`torsion_readings`).

    Returns
    -------
    DataFrame
        :func:`torsion_readings` plus ``ball_radius_N``, ``characteristic_length_N``,
        ``grasp_quality_N``.
    """
    from .quality import grasp_quality

    ifs, tfs = index_forceset(data_dir), thumb_forceset(data_dir)
    df = torsion_readings(mu=mu, ratio=ratio, ball_radius=ball_radius)
    res = [grasp_quality(ifs, tfs, mu=mu, torsion_ratio=float(t), cone_sides=cone_sides, cone=cone,
                         ball_radius=ball_radius) for t in df["torsion_ratio"]]
    df["ball_radius_N"] = [float(q.ball_radius) for q in res]
    df["characteristic_length_N"] = [float(q.characteristic_length) for q in res]
    df["grasp_quality_N"] = [float(q.value) for q in res]
    return df


def _half_unit(text: str) -> float:
    """Half a unit of the last printed digit of a number written as ``text`` (e.g. '0.88' -> 0.005)."""
    t = text.strip().lstrip("+-")
    decimals = len(t.split(".")[1]) if "." in t else 0
    return 0.5 * 10.0 ** (-decimals)


def rounding_half_units(data_dir=None) -> tuple[np.ndarray, np.ndarray]:
    """Half a unit of the last printed digit of every published basis-vector mean.

    The unrounded means lie within these bounds of the printed ones (assuming correct rounding).

    Returns
    -------
    index : (4, 7) array
        For fx, fy, fz (N) and tau_y (N m) at 25 % of maximal tension (unscaled, as printed).
    thumb : (3, 10) array
        For PLM, ULN, PRX (N) at F_MAX (unscaled, as printed).
    """
    d = _dir(data_dir)
    _index_table(data_dir), _thumb_table(data_dir)  # validate first
    it = pd.read_csv(d / "human_index_basis.csv", dtype=str, keep_default_na=False)
    tt = pd.read_csv(d / "human_thumb_basis.csv", dtype=str, keep_default_na=False)
    hi = np.array([[_half_unit(x) for x in it[c]] for c in ("fx_N", "fy_N", "fz_N", "tau_y_Nm")])
    ht = np.array([[_half_unit(x) for x in tt[c]] for c in ("plm_N", "uln_N", "prx_N")])
    return hi, ht


def rounding_study(n_draws=200, seed=0, *, data_dir=None, **grasp_kwargs) -> pd.DataFrame:
    """How much the published 2-significant-figure rounding can move the human numbers.

    Each draw adds to every printed mean an independent uniform error within half a unit of its
    last printed digit (:func:`rounding_half_units`), applies the published scaling (x4, x3) and
    recomputes MIVs and GQ. This is the spread to expect between the printed means and the
    authors' presumably unrounded specimen means.

    Parameters
    ----------
    n_draws : int
        Number of perturbed data sets.
    seed : int
        Seed of ``numpy.random.default_rng``.
    **grasp_kwargs
        Grasp settings (paper defaults).

    Returns
    -------
    DataFrame
        One row per draw: ``index_miv``, ``thumb_miv``, ``ball_radius_N``,
        ``characteristic_length_N``, ``grasp_quality_N``.
    """
    from .forceset import ForceSet
    from .quality import grasp_quality

    if isinstance(n_draws, bool) or not isinstance(n_draws, (int, np.integer)) or n_draws < 0:
        raise ParameterError(f"n_draws must be an integer >= 0, got {n_draws!r}")
    rng = np.random.default_rng(seed)
    Bi, Bt = index_basis(data_dir) / INDEX_SCALE, thumb_basis(data_dir) / THUMB_SCALE
    hi, ht = rounding_half_units(data_dir)
    rows = []
    for _ in range(int(n_draws)):
        Pi = INDEX_SCALE * (Bi + rng.uniform(-1, 1, Bi.shape) * hi)
        Pt = THUMB_SCALE * (Bt + rng.uniform(-1, 1, Bt.shape) * ht)
        ifs, tfs = ForceSet.from_basis(Pi[:3], Pi[3:4]), ForceSet.from_basis(Pt)
        q = grasp_quality(ifs, tfs, **grasp_kwargs)
        rows.append({"index_miv": float(ifs.miv), "thumb_miv": float(tfs.miv),
                     "ball_radius_N": float(q.ball_radius),
                     "characteristic_length_N": float(q.characteristic_length),
                     "grasp_quality_N": float(q.value)})
    return pd.DataFrame(rows, columns=["index_miv", "thumb_miv", "ball_radius_N",
                                       "characteristic_length_N", "grasp_quality_N"])


# --------------------------------------------------------------------------------------------
# Grasp geometry for Figure 1c-e. General two-finger computations, kept here until they are
# folded into handgrasp.grasp / handgrasp.quality.

def _settings(mu=0.5, torsion_ratio=7.0, cone_sides=8, cone="inscribed", ball_radius=0.03):
    return validate({"mu": mu, "torsion_ratio": torsion_ratio, "cone_sides": cone_sides,
                     "cone": cone, "ball_radius": ball_radius}, GRASP_SPEC)


def contact_sets(*, data_dir=None, **grasp_kwargs) -> dict[str, dict[str, np.ndarray]]:
    """Per-finger contact sets of the human pinch, in the object frame.

    Object frame: ball centre at the origin, index contact at (0, 0, +r), thumb at (0, 0, -r);
    index x (palmar) -> -Z, thumb x -> +Z, both z (proximal) -> +X, y -> +Y.

    Parameters
    ----------
    data_dir : path-like, optional
    **grasp_kwargs
        ``mu``, ``torsion_ratio``, ``cone_sides``, ``cone``, ``ball_radius`` (object radius, m).

    Returns
    -------
    dict
        ``{"index": {...}, "thumb": {...}}``, each with ``ffs`` (V, 3) FFS vertices and ``fofs``
        (V', 3) vertices of FFS ∩ friction pyramid, both as object-frame forces (N);
        ``wrenches`` (V'', 6) vertices of the finger's object wrench set (forces N, torques
        scaled by 1/r, N); ``position`` (3,) contact point (m); ``normal`` (3,) inward normal.
    """
    from .friction import friction_pyramid
    from .grasp import grasp_map, pinch_contacts
    from .quality import finger_contact_vertices

    P = _settings(**grasp_kwargs)
    pyramid = friction_pyramid(P["mu"], P["cone_sides"], P["cone"])
    mu_rot = P["mu"] / P["torsion_ratio"]
    out = {}
    for fs, contact in zip((index_forceset(data_dir), thumb_forceset(data_dir)),
                           pinch_contacts(P["ball_radius"])):
        s3, s4 = finger_contact_vertices(fs, pyramid, mu_rot)
        Q = contact.rotation
        out[contact.name] = {"ffs": fs.vertices @ Q.T, "fofs": s3 @ Q.T,
                             "wrenches": s4 @ grasp_map(contact, P["ball_radius"]).T,
                             "position": np.array(contact.position), "normal": np.array(contact.normal)}
    return out


def fofs_sum(sets: Mapping[str, Mapping[str, np.ndarray]]) -> np.ndarray:
    """Vertices of the Minkowski sum of the two FOFS: the force part of the GWS (IJRR Fig. 1d).

    Parameters
    ----------
    sets : dict
        As returned by :func:`contact_sets`.

    Returns
    -------
    (V, 3) array
        Object-frame forces (N): the extreme points of all pairwise vertex sums.
    """
    from scipy.spatial import ConvexHull

    a, b = sets["index"]["fofs"], sets["thumb"]["fofs"]
    pts = (a[:, None, :] + b[None, :, :]).reshape(-1, 3)
    return pts[ConvexHull(pts).vertices]


def _wrench_lp(U, V, rhs_dir=None, rhs=None, cost=None):
    """Solve ``U^T l + V^T m (+ t d) = rhs`` over convex weights l, m.

    Maximises t if ``rhs_dir`` is given, else minimises ``cost . (l, m)`` (zero cost: feasibility).
    """
    from scipy.optimize import linprog

    n1, n2 = len(U), len(V)
    extra = int(rhs_dir is not None)
    cols = [U.T, V.T]
    c = np.zeros(n1 + n2) if cost is None else np.asarray(cost, dtype=float)
    if rhs_dir is not None:
        cols.append(np.asarray(rhs_dir, float)[:, None])
        c = np.append(c, -1.0)  # maximise t
    A_eq = np.vstack([np.hstack(cols),
                      np.hstack([np.ones(n1), np.zeros(n2 + extra)]),
                      np.hstack([np.zeros(n1), np.ones(n2), np.zeros(extra)])])
    b_eq = np.concatenate([np.zeros(6) if rhs is None else rhs, [1.0, 1.0]])
    res = linprog(c, A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    return res, n1, n2


def resists_wrench(external, *, sets=None, data_dir=None, **grasp_kwargs) -> dict[str, Any]:
    """Can the human pinch hold the ball against an external wrench? (IJRR Fig. 1e).

    The grasp is maintained iff ``-external`` lies in the GWS = W_index ⊕ W_thumb, i.e. iff convex
    weights over each finger's wrench-set vertices exist whose two wrenches sum to ``-external``.
    That is decided exactly by one linear program (HiGHS). Among the finger wrenches that balance
    the load it returns those with the least total normal force (the lightest squeeze), so the
    answer is unique in its objective and physically meaningful for a figure.

    Parameters
    ----------
    external : (6,) array_like
        External wrench on the ball, object frame: force (N) and torque / r (N).
    sets : dict, optional
        Precomputed :func:`contact_sets` (else computed with ``grasp_kwargs``).

    Returns
    -------
    dict
        ``maintained`` (bool); ``external`` (6,); ``index_wrench``, ``thumb_wrench`` (6,) the
        finger wrenches of the lightest squeeze that holds the load (zeros when not maintained).
    """
    w = np.asarray(external, dtype=float).reshape(-1)
    if w.shape != (6,) or not np.all(np.isfinite(w)):
        raise ParameterError(f"external wrench must be 6 finite numbers (force N, torque/r N), got {external!r}")
    sets = contact_sets(data_dir=data_dir, **grasp_kwargs) if sets is None else sets
    U, V = sets["index"]["wrenches"], sets["thumb"]["wrenches"]
    # normal force of each vertex: its force along the contact's inward normal
    cost = np.concatenate([U[:, :3] @ sets["index"]["normal"], V[:, :3] @ sets["thumb"]["normal"]])
    res, n1, _ = _wrench_lp(U, V, rhs=-w, cost=cost)
    ok = res.status == 0
    lam = res.x if ok else np.zeros(len(U) + len(V))
    return {"maintained": bool(ok), "external": w,
            "index_wrench": lam[:n1] @ U, "thumb_wrench": lam[n1:] @ V}


def external_wrench_test(direction, *, sets=None, data_dir=None, **grasp_kwargs) -> dict[str, Any]:
    """Largest external load along ``direction`` that the pinch resists.

    Solves ``max t`` such that ``-t d`` is in the GWS (an exact LP over the finger wrench vertices).

    Parameters
    ----------
    direction : (6,) array_like
        External wrench direction d (object frame; normalised here).

    Returns
    -------
    dict
        ``max_load`` t* (N, along the unit d), ``direction`` (6,) unit d, ``index_wrench`` and
        ``thumb_wrench`` (6,) the finger wrenches at t*.
    """
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (6,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise ParameterError(f"direction must be 6 finite numbers, not all zero, got {direction!r}")
    d = d / np.linalg.norm(d)
    sets = contact_sets(data_dir=data_dir, **grasp_kwargs) if sets is None else sets
    U, V = sets["index"]["wrenches"], sets["thumb"]["wrenches"]
    res, n1, n2 = _wrench_lp(U, V, rhs_dir=d)
    if res.status != 0:
        raise RuntimeError(f"wrench LP failed unexpectedly: {res.message}")
    return {"max_load": float(res.x[-1]), "direction": d,
            "index_wrench": res.x[:n1] @ U, "thumb_wrench": res.x[n1:n1 + n2] @ V}


# --------------------------------------------------------------------------------------------
# Command line: handgrasp human.

def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="handgrasp human",
        description="Grasp quality of the human index-thumb pinch of a 6 cm ball (IJRR Fig. 1, 9), "
                    "from the cadaveric basis vectors.")
    p.add_argument("--json", action="store_true", help="print the numbers as one JSON object")
    p.add_argument("--mu", type=float, default=0.5, help="Coulomb friction coefficient (paper: 0.5)")
    p.add_argument("--cone-sides", type=int, default=8, help="sides of the friction pyramid (paper: 8)")
    p.add_argument("--cone", default="inscribed", help="inscribed (paper) or circumscribed pyramid")
    p.add_argument("--torsion-ratio", type=float, default=7.0,
                   help="linear / torsional friction ratio, in the scaled wrench space (paper: 7)")
    p.add_argument("--method", default="fast", help="fast (exact, ms) or reference (6-D Qhull oracle, slow)")
    return p


def cli(argv: Sequence[str] | None = None) -> int:
    """``handgrasp human [--json] [--mu M] [--cone-sides K] [--cone C] [--torsion-ratio T] [--method X]``.

    Returns
    -------
    int
        0 on success, 2 on bad arguments or data (message on stderr).
    """
    parser = _parser()
    try:
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    except SystemExit as exc:  # argparse already printed the usage / help
        return int(exc.code or 0)
    try:
        params = validate({"mu": args.mu, "torsion_ratio": args.torsion_ratio,
                           "cone_sides": args.cone_sides, "cone": args.cone, "ball_radius": 0.03},
                          GRASP_SPEC)
        method = validate({"method": args.method}, {"method": Choice("fast", "reference")})["method"]
        numbers = human_hand_numbers(method=method, **params)
    except (ParameterError, DataFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        out = {**numbers, "params": {**params, "method": method},
               "paper": {k: PAPER[k] for k in ("index_miv", "thumb_miv", "grasp_quality")}}
        print(json.dumps(out, indent=1, allow_nan=False))
        return 0
    print(f"human hand, {params['cone_sides']}-sided {params['cone']} pyramid, mu {params['mu']}, "
          f"torsion ratio {params['torsion_ratio']}, ball radius {params['ball_radius']} m, {method}")
    rows = [("index MIV", "index_miv"), ("thumb MIV", "thumb_miv"), ("largest-ball radius", "ball_radius"),
            ("characteristic length", "characteristic_length"), ("grasp quality", "grasp_quality")]
    for label, key in rows:
        paper = f"   (paper {PAPER[key]:.2f} N)" if key in PAPER else ""
        print(f"  {label:<22} {numbers[key]:8.3f} N{paper}")
    return 0

