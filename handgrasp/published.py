"""What the paper and its follow-up print: claims, figure statistics, routings and tension bars.

Every table is read through :func:`handgrasp.datafiles.load_table` (its provenance record says how
each value was read and what is uncertain):

* ``paper_claims.csv`` — the headline claims of IJRR 2013 (and the JMD 2014 counts) with their
  published values and the tolerance each is judged by (:mod:`handgrasp.summary`);
* ``paper_fig6.csv`` — the digitised box statistics of IJRR Fig. 6;
* ``paper_routings.csv`` — the tendon routings drawn in IJRR Fig. 7a/7b and Fig. 9 (both results,
  index and thumb): each tendon's last crossed joint and its side at every joint it crosses;
* ``paper_fig9_tensions.csv`` — the maximal-tension bars of Fig. 9;
* ``jmd2014_fig3_base_matrices.csv`` — the 3-DOF base matrices of JMD 2014 Fig. 3 and its naive 2N;
* ``calibration_targets.csv`` — which of those numbers a calibration of the robot posture and contact
  geometry may use (``calibration``), which it must never read (``held_out``) and which no robot input
  enters (``neither``): copies of the claims and Fig. 6 values, checked against them
  (:func:`calibration_targets`; the objective is :mod:`handgrasp.calibration`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import config, datafiles
from .errors import DataFileError

__all__ = ["fig6", "claims", "paper_value", "routings", "routing_signs", "routing_designs", "design_terminations",
           "fig9_tensions", "jmd_templates", "jmd_naive_2n", "calibration_targets", "CALIBRATION_SETS",
           "DESIGN_CLASSES"]

#: Tendon class of each drawn design (Fig. 7a: "very good" N+3 index; Fig. 7b: a "very bad" N+1).
DESIGN_CLASSES = {("fig9_result1", "index"): "N+3", ("fig9_result1", "thumb"): "N+3",
                  ("fig9_result2", "index"): "N+3", ("fig9_result2", "thumb"): "N+3",
                  ("fig7a", "index"): "N+3", ("fig7b", "index"): "N+1"}


def fig6(data_dir: str | Path | None = None) -> pd.DataFrame:
    """The paper's digitised Fig. 6 statistics (``data/paper_fig6.csv``), N.

    Returns
    -------
    DataFrame
        ``target``, ``quantity``, ``class``, ``whisker_low_N``, ``q1_N``, ``median_N``, ``q3_N``,
        ``whisker_high_N``, ``value_N``, ``type``, ``note`` (NaN where not readable).

    Raises
    ------
    DataFileError
        A malformed file, or box statistics out of order.
    """
    df, _ = datafiles.load_table("paper_fig6.csv", data_dir)
    box = df[["whisker_low_N", "q1_N", "median_N", "q3_N", "whisker_high_N"]].to_numpy(float)
    for i, (row, vals) in enumerate(zip(df["target"], box)):
        v = vals[~np.isnan(vals)]
        if np.any(np.diff(v) < 0):
            raise DataFileError(f"paper_fig6.csv: row {i + 2} ({row}): box statistics must be non-decreasing, "
                                f"got {vals}")
    return df


def claims(data_dir: str | Path | None = None) -> pd.DataFrame:
    """The paper's headline claims (``data/paper_claims.csv``), structurally validated.

    Empty key cells are ``None``. Whether every claim has a rule is checked by
    :func:`handgrasp.summary.claims`.
    """
    df, _ = datafiles.load_table("paper_claims.csv", data_dir)
    for col in ("key", "key_low", "key_high"):
        df[col] = [None if v == "" else v for v in df[col]]
    for i, r in df.iterrows():
        single = not pd.isna(r["paper_value"]) and isinstance(r["key"], str)
        ranged = not pd.isna(r["paper_low"]) and isinstance(r["key_low"], str) and isinstance(r["key_high"], str)
        qualitative = (r["kind"] == "Q" and isinstance(r["key"], str) and pd.isna(r["paper_value"])
                       and pd.isna(r["paper_low"]) and pd.isna(r["paper_high"]))
        if single + ranged + qualitative != 1:
            raise DataFileError(f"paper_claims.csv: row {i + 2}: claim {r['id']!r} needs exactly one of "
                                "paper_value+key, paper_low/high+key_low/high, or (kind Q) a key alone")
    return df


def paper_value(claim_id: str, data_dir: str | Path | None = None) -> float | tuple[float, float]:
    """The published value of one claim of ``data/paper_claims.csv``: a float, or ``(low, high)``.

    The one reading of a claim's number for the package (the human grasp quality of
    :data:`handgrasp.human.PAPER` is claim ``human_gq``).

    Raises
    ------
    KeyError
        An unknown claim id (the message lists the known ones), or a qualitative claim (no number).
    """
    c = claims(data_dir).set_index("id")
    if claim_id not in c.index:
        raise KeyError(f"no claim {claim_id!r} in data/paper_claims.csv (known: {', '.join(c.index)})")
    r = c.loc[claim_id]
    if math.isfinite(float(r["paper_value"])):
        return float(r["paper_value"])
    if math.isfinite(float(r["paper_low"])):
        return float(r["paper_low"]), float(r["paper_high"])
    raise KeyError(f"claim {claim_id!r} has no published number (it is qualitative)")


def routings(data_dir: str | Path | None = None) -> pd.DataFrame:
    """The drawn routings (``data/paper_routings.csv``), one row per (design, finger, tendon).

    Checked: tendons numbered 1..m per design and finger; each tendon crosses exactly joints
    1..``last_joint`` (the pseudo-triangular form); the index has no fifth joint.
    """
    df, _ = datafiles.load_table("paper_routings.csv", data_dir)
    for (design, finger), g in df.groupby(["design", "finger"], sort=False):
        n = config.N_JOINTS[finger]
        if list(g["tendon"]) != list(range(1, len(g) + 1)):
            raise DataFileError(f"paper_routings.csv: {design} {finger}: tendons must be numbered 1..{len(g)} in "
                                f"order, got {list(g['tendon'])}")
        for i, r in g.iterrows():
            crossed = [r[f"j{j}"] not in ("0", "") for j in range(1, 6)]
            if r["last_joint"] > n or crossed != [j <= r["last_joint"] for j in range(1, 6)]:
                raise DataFileError(f"paper_routings.csv: row {i + 2}: {design} {finger} tendon {r['tendon']} "
                                    f"must cross exactly joints 1..{r['last_joint']} (of {n})")
    return df


def routing_designs(data_dir: str | Path | None = None) -> list[tuple[str, str]]:
    """The ``(design, finger)`` pairs drawn, in file order."""
    df = routings(data_dir)
    return list(dict.fromkeys(zip(df["design"], df["finger"])))


def routing_signs(design: str, finger: str, data_dir: str | Path | None = None) -> np.ndarray:
    """The sign matrix (N, m) of one drawn design: rows joints proximal to distal, columns tendons.

    Raises
    ------
    DataFileError
        The design is not in the file, or a side is unreadable (``?``).
    """
    df = routings(data_dir)
    g = df[(df["design"] == design) & (df["finger"] == finger)]
    if g.empty:
        raise DataFileError(f"paper_routings.csv has no {design} {finger}; drawn: {routing_designs(data_dir)}")
    n = config.N_JOINTS[finger]
    table = {"+": 1, "-": -1, "0": 0}
    cells = [[r[f"j{j}"] for _, r in g.iterrows()] for j in range(1, n + 1)]
    if any(c == "?" for row in cells for c in row):
        raise DataFileError(f"paper_routings.csv: {design} {finger} has unreadable sides ('?')")
    return np.array([[table[c] for c in row] for row in cells], dtype=int)


def design_terminations(data_dir: str | Path | None = None) -> dict[tuple[str, str], tuple[int, ...]]:
    """The termination vector (sorted last crossed joints) of every drawn design."""
    df = routings(data_dir)
    return {(d, f): tuple(sorted(int(t) for t in g["last_joint"]))
            for (d, f), g in df.groupby(["design", "finger"], sort=False)}


def fig9_tensions(data_dir: str | Path | None = None) -> pd.DataFrame:
    """Fig. 9's maximal-tension bars (``data/paper_fig9_tensions.csv``), N."""
    df, _ = datafiles.load_table("paper_fig9_tensions.csv", data_dir)
    return df


def _jmd(data_dir: str | Path | None) -> pd.DataFrame:
    df, _ = datafiles.load_table("jmd2014_fig3_base_matrices.csv", data_dir)
    return df


def jmd_templates(data_dir: str | Path | None = None) -> dict[str, np.ndarray]:
    """JMD 2014 Fig. 3: the 0/1 base template (3, m) of its N+1, N+2 and 2N classes."""
    df = _jmd(data_dir)
    out = {}
    for name in ("N+1", "N+2", "2N"):
        g = df[df["matrix"] == name].sort_values("joint")
        cols = [c for c in (f"tendon{i}" for i in range(1, 7)) if (g[c] != "").all()]
        out[name] = np.array([[1 if r[c] == "#" else 0 for c in cols] for _, r in g.iterrows()], dtype=int)
    return out


def jmd_naive_2n(data_dir: str | Path | None = None) -> np.ndarray:
    """JMD 2014 §2.3.1: the printed naive 2N sign matrix (3, 6)."""
    g = _jmd(data_dir)
    g = g[g["matrix"] == "naive_2N"].sort_values("joint")
    return np.array([[int(r[f"tendon{i}"]) for i in range(1, 7)] for _, r in g.iterrows()], dtype=int)


#: The sets of ``data/calibration_targets.csv``: used by a fit, never read by a fit, no robot input enters.
CALIBRATION_SETS = ("calibration", "held_out", "neither")
#: How a calibration row enters the objective, by its unit (:mod:`handgrasp.calibration`).
_ENTERS = {"N": "log_ratio", "%": "log_complement_ratio"}


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _key(v: object) -> str | None:
    """A key cell: its text, or None when empty (pandas may hold an empty cell as NaN)."""
    return v if isinstance(v, str) and v else None


def calibration_targets(data_dir: str | Path | None = None) -> pd.DataFrame:
    """The calibration targets (``data/calibration_targets.csv``), checked against their sources.

    Every row copies one published number: a claim of ``paper_claims.csv`` (its value, unit and keys)
    or one statistic of ``paper_fig6.csv``. Checked here: each copy equals its source; every claim of
    ``paper_claims.csv`` is listed exactly once (the three sets partition the claims); a calibration
    row has one positive published value (below 100 for a percentage), a key, and the residual of its
    unit (``log_ratio`` for N, ``log_complement_ratio`` for %), every other row ``none``; no key of a
    calibration row is a key of any other row (so no held-out number can be read as a calibration one).

    Returns
    -------
    DataFrame
        The file's columns, numbers as float (NaN where empty), text stripped (an empty key cell may
        load as ``""`` or NaN: test it with ``isinstance(key, str) and key``).

    Raises
    ------
    DataFileError
        A malformed file, a copy that differs from its source, a claim missing or listed twice, or a
        calibration row that cannot enter the objective (naming the row).
    """
    df, _ = datafiles.load_table("calibration_targets.csv", data_dir)
    src_claims = claims(data_dir).set_index("id")
    src_fig6 = fig6(data_dir).set_index("target")
    seen: dict[str, int] = {}
    for i, r in df.iterrows():
        where = f"calibration_targets.csv: row {i + 2} ({r['id']})"
        if r["source"] == "paper_claims.csv":
            if r["claim"] not in src_claims.index:
                raise DataFileError(f"{where}: claim {r['claim']!r} is not in paper_claims.csv")
            if r["id"] != r["claim"] or r["statistic"] != "":
                raise DataFileError(f"{where}: a claim's row is named after the claim ({r['claim']!r}) and has no "
                                    "statistic")
            c = src_claims.loc[r["claim"]]
            if r["unit"] != c["unit"]:
                raise DataFileError(f"{where}: unit is {r['unit']!r}; paper_claims.csv has {c['unit']!r}")
            for col in ("key", "key_low", "key_high"):
                if _key(r[col]) != _key(c[col]):
                    raise DataFileError(f"{where}: {col} is {r[col]!r}; paper_claims.csv has {c[col]!r}")
            for col in ("paper_value", "paper_low", "paper_high"):
                if not _same(float(r[col]), float(c[col])):
                    raise DataFileError(f"{where}: {col} is {r[col]:g}; paper_claims.csv has {c[col]:g}")
            seen[r["claim"]] = seen.get(r["claim"], 0) + 1
        else:
            stat = r["statistic"]
            if r["claim"] not in src_fig6.index or stat == "":
                raise DataFileError(f"{where}: paper_fig6.csv has no target {r['claim']!r}, or the row names no "
                                    "statistic")
            want = float(src_fig6.loc[r["claim"], stat])
            if r["unit"] != "N" or not math.isfinite(want) or not _same(float(r["paper_value"]), want):
                raise DataFileError(f"{where}: paper_value is {r['paper_value']:g} {r['unit']}; paper_fig6.csv has "
                                    f"{want:g} N ({r['claim']} {stat})")
            ranged = not (math.isnan(r["paper_low"]) and math.isnan(r["paper_high"]))
            if ranged or _key(r["key_low"]) or _key(r["key_high"]):
                raise DataFileError(f"{where}: a Fig. 6 statistic is a single value (no paper_low/high, key_low/high)")
        if r["set"] == "calibration":
            value = float(r["paper_value"])
            if r["enters"] != _ENTERS.get(r["unit"]) or not _key(r["key"]) or not value > 0 or (
                    r["unit"] == "%" and not value < 100):
                raise DataFileError(f"{where}: a calibration row needs one published value > 0 (< 100 for %), a "
                                    f"key and enters {_ENTERS.get(r['unit'], 'log_ratio')!r} (unit N or %), got "
                                    f"{value:g} {r['unit']}, key {r['key']!r}, enters {r['enters']!r}")
        elif r["enters"] != "none":
            raise DataFileError(f"{where}: only calibration rows enter the objective; a {r['set']} row has "
                                f"enters 'none', got {r['enters']!r}")
    missing = [c for c in src_claims.index if c not in seen]
    twice = sorted(c for c, n in seen.items() if n > 1)
    if missing or twice:
        raise DataFileError("calibration_targets.csv: every claim of paper_claims.csv must be listed exactly once "
                            f"(set calibration, held_out or neither); missing: {missing or 'none'}, listed twice: "
                            f"{twice or 'none'}")
    cal = df[df["set"] == "calibration"]
    cal_keys = [str(k) for k in cal["key"]]  # each a key: checked above
    other = {k for _, r in df[df["set"] != "calibration"].iterrows()
             for k in (_key(r[c]) for c in ("key", "key_low", "key_high")) if k is not None}
    shared = sorted({k for k in cal_keys if cal_keys.count(k) > 1} | (set(cal_keys) & other))
    if shared:
        raise DataFileError(f"calibration_targets.csv: keys {shared} are read by more than one row, or by a "
                            "calibration row and a held-out or neither row; each calibration key must be its own")
    return df
