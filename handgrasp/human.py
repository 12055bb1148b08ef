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
  zonotope; thumb = the 3-D zonotope of all 10 muscles (book § methods-ffs, proven by the
  MIVs 2.89 / 5.37 N);
* **joint diameters** (IJRR Table 1) = largest positive minus smallest negative moment arm at a joint,
  from Valero-Cuevas et al. 1998 (VC98, index) and 2003 (VC03, thumb, opposition pinch);
* the human **grasp quality** of the 6 cm ball pinch (IJRR Fig. 9: 24.0 N).

Every data file is read through :func:`handgrasp.datafiles.load_table` (columns, rows, numbers,
ranges, provenance record); this module adds the checks that tie the data to the model (tension
sums, loader scale factors, dependent moment arms, thumb force magnitudes). Any mismatch raises
:class:`~handgrasp.errors.DataFileError` naming the file and the problem. This module is the human
model only: its sensitivity studies are in :mod:`handgrasp.assumptions`, the two-finger wrench tests
of Fig. 1e in :mod:`handgrasp.grasp`, its command line in :mod:`handgrasp.cli`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import config, datafiles, published
from .errors import DataFileError
from .forceset import ForceSet
from .quality import GraspQuality, grasp_quality
from .settings import GraspModel

__all__ = [
    "INDEX_MUSCLES",
    "THUMB_MUSCLES",
    "INDEX_SCALE",
    "THUMB_SCALE",
    "INDEX_SPECIMENS",
    "THUMB_SPECIMENS",
    "INDEX_JOINTS",
    "THUMB_JOINTS",
    "PAPER",  # noqa: F822 (module __getattr__ at the end: read on first use)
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
    "rounding_half_units",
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
#: Cadaveric specimens behind the published means (VC00: 11 forefingers; P04: 13 thumbs).
INDEX_SPECIMENS = 11
THUMB_SPECIMENS = 13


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

#: ||(PLM, ULN, PRX)|| must agree with the printed ||F|| to this (N): the components are rounded to
#: 0.1 N and the magnitudes averaged separately (largest printed difference: ADDt, 0.087 N).
THUMB_NORM_TOL = 0.1

# --------------------------------------------------------------------------------------------
# Reading and validating files.

def _load(name: str, data_dir: str | Path | None) -> tuple[pd.DataFrame, dict[str, Any]]:
    return datafiles.load_table(name, data_dir)


def _check_sum(path: Path, rec: Mapping[str, Any], tensions: np.ndarray, finger: str) -> None:
    """The file's maximal tensions add up to its provenance record's sum, and that to the IJRR's.

    The IJRR prints the sums in whole newtons (764 N; 478 N for P04's 477.9 N), and the paper's
    scenario uses them as the robot's tension sums (``tension_sum_<finger>`` of ``params/paper.yaml``,
    :data:`handgrasp.config.TENSION_SUM`): the record's sum must round to that value.
    """
    total = float(np.sum(tensions))
    declared = rec.get("tension_sum_N")
    printed = float(config.TENSION_SUM[finger])
    if not isinstance(declared, (int, float)) or round(float(declared)) != round(printed):
        raise DataFileError(f"{path.name}: provenance tension_sum_N is {declared!r}; expected the IJRR's "
                            f"{printed:g} N (tension_sum_{finger} of params/paper.yaml) to the newton")
    if not math.isclose(total, float(declared), rel_tol=1e-9):
        raise DataFileError(f"{path.name}: maximal tensions sum to {total:.6g} N; the provenance record "
                            f"says {declared} N")


def _check_scale(path: Path, rec: Mapping[str, Any], expected: float) -> None:
    factor = (rec.get("loader_scaling") or {}).get("factor")
    if not isinstance(factor, (int, float)) or float(factor) != expected:
        raise DataFileError(f"{path.name}: provenance loader_scaling.factor is {factor!r}; the loader "
                            f"applies {expected}")


def _index_table(data_dir: str | Path | None = None) -> pd.DataFrame:
    df, rec = _load("human_index_basis.csv", data_dir)
    path = datafiles.data_dir(data_dir) / "human_index_basis.csv"
    if tuple(df["alias"]) != INDEX_ALIASES:
        raise DataFileError(f"{path.name}: aliases are {list(df['alias'])}; expected {list(INDEX_ALIASES)}")
    _check_sum(path, rec, df["F_max_N"].to_numpy(), "index")
    _check_scale(path, rec, INDEX_SCALE)
    return df


def _thumb_table(data_dir: str | Path | None = None) -> pd.DataFrame:
    df, rec = _load("human_thumb_basis.csv", data_dir)
    path = datafiles.data_dir(data_dir) / "human_thumb_basis.csv"
    _check_sum(path, rec, THUMB_SCALE * df["F_max_test_N"].to_numpy(), "thumb")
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

def index_basis(data_dir: str | Path | None = None) -> np.ndarray:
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


def index_basis_sd(data_dir: str | Path | None = None) -> np.ndarray:
    """Published SDs of the index basis vectors, at 25 % of maximal tension (unscaled).

    Returns
    -------
    (4, 7) array
        SDs of fx, fy, fz (N) and tau_y (N m) across the 11 specimens, as printed in VC00 Fig. 3.
    """
    df = _index_table(data_dir)
    return df[["fx_sd_N", "fy_sd_N", "fz_sd_N", "tau_y_sd_Nm"]].to_numpy().T


def thumb_basis(data_dir: str | Path | None = None) -> np.ndarray:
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


def thumb_norms(data_dir: str | Path | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Printed thumb-tip force magnitudes ||F|| and their SDs at F_MAX (N), each (10,)."""
    df = _thumb_table(data_dir)
    return df["norm_N"].to_numpy(), df["norm_sd_N"].to_numpy()


def index_muscles(data_dir: str | Path | None = None) -> list[str]:
    """Index muscle names in column order (VC00 names, as labelled in IJRR Fig. 1a)."""
    return list(_index_table(data_dir)["muscle"])


def index_aliases(data_dir: str | Path | None = None) -> list[str]:
    """Full names of the index muscles (FDP, FDS, EIP, EDC, LUM, FDI, FPI), column order."""
    return list(_index_table(data_dir)["alias"])


def thumb_muscles(data_dir: str | Path | None = None) -> list[str]:
    """Thumb muscle names in column order (P04 names)."""
    return list(_thumb_table(data_dir)["muscle"])


def index_max_tensions(data_dir: str | Path | None = None) -> np.ndarray:
    """(7,) maximal muscle forces of the index (N), VC00 Table 1; they sum to 764 N."""
    return _index_table(data_dir)["F_max_N"].to_numpy()


def thumb_max_tensions(data_dir: str | Path | None = None) -> np.ndarray:
    """(10,) maximal muscle forces of the thumb (N) = 3 x P04 F_MAX; they sum to 477.9 N."""
    return THUMB_SCALE * _thumb_table(data_dir)["F_max_test_N"].to_numpy()


# --------------------------------------------------------------------------------------------
# Moment arms and joint diameters.

def _check_rows(df: pd.DataFrame, path: Path, expected: Sequence[tuple[str, Sequence[str]]]) -> None:
    want = [(j, m) for j, muscles in expected for m in muscles]
    got = list(zip(df["joint"], df["muscle"]))
    if got != want:
        first = next((i for i, (g, w) in enumerate(zip(got, want)) if g != w), min(len(got), len(want)))
        raise DataFileError(f"{path.name}: (joint, muscle) rows differ from the expected list at row "
                            f"{first + 2}: got {got[first] if first < len(got) else 'end of file'}, "
                            f"expected {want[first] if first < len(want) else 'end of file'} "
                            f"({len(got)} rows, expected {len(want)})")


def index_moment_arms(data_dir: str | Path | None = None) -> pd.DataFrame:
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
    df, rec = _load("human_index_moment_arms.csv", data_dir)
    path = datafiles.data_dir(data_dir) / "human_index_moment_arms.csv"
    _check_scale(path, rec, 1.0)
    _check_rows(df, path, INDEX_MOMENT_ROWS)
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


def thumb_moment_arms(data_dir: str | Path | None = None) -> pd.DataFrame:
    """Thumb moment arms, opposition pinch (VC03 Table 1 means).

    Returns
    -------
    DataFrame
        One row per (joint, muscle): ``joint`` (CMC_abad, CMC_flex, MP_abad, MP_flex, IP),
        ``muscle``, ``moment_arm_mm`` (signed, mm; positive = abduction at the ab-ad joints,
        flexion elsewhere), ``note``.
    """
    df, rec = _load("human_thumb_moment_arms.csv", data_dir)
    path = datafiles.data_dir(data_dir) / "human_thumb_moment_arms.csv"
    _check_scale(path, rec, 1.0)
    _check_rows(df, path, THUMB_MOMENT_ROWS)
    return df.reset_index(drop=True)


def _extreme(group: pd.DataFrame, pick: Callable[[pd.Series], Any]) -> tuple[float, str]:
    value = float(pick(group["moment_arm_mm"]))
    names = group.loc[group["moment_arm_mm"] == value, "muscle"]
    return value, "/".join(names)  # ties (EIP = EDC at the MCP) are reported together


def joint_diameters(data_dir: str | Path | None = None) -> pd.DataFrame:
    r"""Joint diameters implied by the human moment arms (IJRR section 2.2, Table 1).

    Diameter = largest positive moment arm - smallest (most negative) moment arm at the joint
    (book § methods-moment-arms).

    Notes
    -----
    With the signed moment arms :math:`r_{ij}` (mm) of the elements j crossing joint i,

    .. math::

        D_i = \max_j r_{ij} - \min_j r_{ij}, \qquad \text{defined when }
        \max_j r_{ij} > 0 > \min_j r_{ij}.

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


def paper_table1(data_dir: str | Path | None = None) -> pd.DataFrame:
    """IJRR Table 1 as printed: ``finger``, ``joint``, ``label``, ``diameter_mm``, ``decimals``."""
    df, rec = _load("paper_table1.csv", data_dir)
    path = datafiles.data_dir(data_dir) / "paper_table1.csv"
    _check_scale(path, rec, 1.0)
    want = [("index", j) for j in INDEX_JOINTS] + [("thumb", j) for j in THUMB_JOINTS]
    got = list(zip(df["finger"], df["joint"]))
    if got != want:
        raise DataFileError(f"{path.name}: (finger, joint) rows are {got}; expected {want}")
    return df


def table1_diameters(data_dir: str | Path | None = None) -> dict[str, np.ndarray]:
    """The paper's printed joint diameters (IJRR Table 1), used as the robot's joint diameters.

    Returns
    -------
    dict
        ``{"index": (4,) array, "thumb": (5,) array}`` in mm, rows in the order of
        :data:`INDEX_JOINTS` / :data:`THUMB_JOINTS`.
    """
    df = paper_table1(data_dir)
    return {f: df.loc[df["finger"] == f, "diameter_mm"].to_numpy() for f in ("index", "thumb")}


def table1_comparison(data_dir: str | Path | None = None) -> pd.DataFrame:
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

def index_forceset(data_dir: str | Path | None = None) -> ForceSet:
    r"""Human index FFS: the tau_y = 0 slice ``{A a : t a = 0, a in [0,1]^7}`` (forces in N).

    ``A`` = the force rows of :func:`index_basis`, ``t`` = its torque row (N m).

    Returns
    -------
    handgrasp.ForceSet

    Notes
    -----
    With the 4 x 7 basis :math:`B = \begin{pmatrix} A \\ t \end{pmatrix}` (rows
    :math:`f_x, f_y, f_z, \tau_y`),

    .. math::

        \mathrm{FFS}_{\mathrm{index}}
        = \{ f : (f, 0) \in B\,[0, 1]^7 \}
        = \{ A a : t \cdot a = 0,\ a \in [0, 1]^7 \},

    the zero-fingertip-torque (:math:`\tau_y = 0`) slice of the 4-D zonotope (book § methods-ffs).
    """
    B = index_basis(data_dir)
    return ForceSet.from_basis(B[:3], B[3:4])


def thumb_forceset(data_dir: str | Path | None = None) -> ForceSet:
    r"""Human thumb FFS: the zonotope ``{B a : a in [0,1]^10}`` of :func:`thumb_basis` (N).

    Returns
    -------
    handgrasp.ForceSet

    Notes
    -----
    .. math::

        \mathrm{FFS}_{\mathrm{thumb}} = \{ B a : a \in [0, 1]^{10} \}
        = \sum_{j=1}^{10} [0, b_j] \subset \mathbb{R}^3.
    """
    return ForceSet.from_basis(thumb_basis(data_dir))


def human_grasp_quality(grasp_model: GraspModel | None = None, *, data_dir: str | Path | None = None,
                        method: str = "fast") -> GraspQuality:
    """The grasp quality of the human pinch (``handgrasp.grasp_quality`` on the two human FFS).

    Parameters
    ----------
    grasp_model : GraspModel or None
        The grasp model (``None``: the paper scenario's).
    data_dir : path-like, optional
    method : {"fast", "reference"}
        As in :func:`handgrasp.grasp_quality`.

    Returns
    -------
    handgrasp.GraspQuality
    """
    return grasp_quality(index_forceset(data_dir), thumb_forceset(data_dir), grasp_model, method=method)


def human_hand_numbers(grasp_model: GraspModel | None = None, *, data_dir: str | Path | None = None,
                       method: str = "fast") -> dict[str, Any]:
    r"""Headline numbers of the human hand.

    Parameters
    ----------
    grasp_model : GraspModel or None
        The grasp model (``None``: the paper scenario's).
    data_dir : path-like, optional
    method : {"fast", "reference"}
        As in :func:`handgrasp.grasp_quality`.

    Returns
    -------
    dict
        ``index_miv``, ``thumb_miv`` (N), ``ball_radius`` (radius of the largest GWS ball, N),
        ``characteristic_length`` (N), ``grasp_quality`` (N), ``weakest_direction`` (list of 6
        floats, unit wrench direction, scaled object frame) -- plain Python types.

    Notes
    -----
    For the human force sets (:func:`index_forceset`, :func:`thumb_forceset`),

    .. math::

        \mathrm{MIV}_i = \min_k b_{i,k}, \qquad
        \mathrm{GWS} = W_{\mathrm{index}} \oplus W_{\mathrm{thumb}}, \qquad
        r_{\mathrm{ball}} = \min_k \beta_k, \qquad
        \mathrm{CL} = \Big( \frac{6 V}{\pi^3} \Big)^{1/6}, \qquad
        \mathrm{GQ} = r_{\mathrm{ball}} + \mathrm{CL},

    with the FFS offsets :math:`b_{i,k}`, the GWS facet offsets :math:`\beta_k` (unit normals) and
    :math:`V = \operatorname{vol}_6(\mathrm{GWS})` (:func:`handgrasp.grasp_quality`).
    """
    ifs, tfs = index_forceset(data_dir), thumb_forceset(data_dir)
    q = grasp_quality(ifs, tfs, grasp_model, method=method)
    wd = q.weakest_direction
    return {
        "index_miv": float(ifs.miv),
        "thumb_miv": float(tfs.miv),
        "ball_radius": float(q.ball_radius),
        "characteristic_length": float(q.characteristic_length),
        "grasp_quality": float(q.value),
        "weakest_direction": None if wd is None else [float(x) for x in np.asarray(wd).ravel()],
    }


def _half_unit(text: str) -> float:
    """Half a unit of the last printed digit of a number written as ``text`` (e.g. '0.88' -> 0.005)."""
    t = text.strip().lstrip("+-")
    decimals = len(t.split(".")[1]) if "." in t else 0
    return 0.5 * 10.0 ** (-decimals)


def rounding_half_units(data_dir: str | Path | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Half a unit of the last printed digit of every published basis-vector mean.

    The unrounded means lie within these bounds of the printed ones (assuming correct rounding).

    Returns
    -------
    index : (4, 7) array
        For fx, fy, fz (N) and tau_y (N m) at 25 % of maximal tension (unscaled, as printed).
    thumb : (3, 10) array
        For PLM, ULN, PRX (N) at F_MAX (unscaled, as printed).
    """
    d = datafiles.data_dir(data_dir)
    _index_table(data_dir), _thumb_table(data_dir)  # validate first
    it = pd.read_csv(d / "human_index_basis.csv", dtype=str, keep_default_na=False)
    tt = pd.read_csv(d / "human_thumb_basis.csv", dtype=str, keep_default_na=False)
    hi = np.array([[_half_unit(x) for x in it[c]] for c in ("fx_N", "fy_N", "fz_N", "tau_y_Nm")])
    ht = np.array([[_half_unit(x) for x in tt[c]] for c in ("plm_N", "uln_N", "prx_N")])
    return hi, ht


# --------------------------------------------------------------------------------------------
# The paper's human numbers, by the names the notebooks use.

@functools.cache
def _paper() -> dict[str, float]:
    """The paper's human numbers, each read from its one home (nothing typed here).

    The grasp quality (IJRR Fig. 9: 24.0 N) is the claim ``human_gq`` of ``data/paper_claims.csv``
    (:func:`handgrasp.published.paper_value`); the MIVs (IJRR section 2.2: 2.89 / 5.37 N) and the
    tension sums (764 / 478 N) are the values the paper's scenario takes from the IJRR for the robot's
    MIV floors and tension sums (``params/paper.yaml``: :data:`handgrasp.config.MIV_FLOOR`,
    :data:`handgrasp.config.TENSION_SUM`).
    """
    gq = published.paper_value("human_gq")
    assert isinstance(gq, float)  # a single published value, not a range
    return {"index_miv": float(config.MIV_FLOOR["index"]), "thumb_miv": float(config.MIV_FLOOR["thumb"]),
            "grasp_quality": gq, "index_tension_sum": float(config.TENSION_SUM["index"]),
            "thumb_tension_sum": float(config.TENSION_SUM["thumb"])}


def __getattr__(name: str) -> Any:
    # PAPER is read on first use (not at import: reading data/ must not be a side effect of importing
    # the human model); ``human.PAPER["grasp_quality"]`` and ``from handgrasp.human import PAPER`` work.
    if name == "PAPER":
        return _paper()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
