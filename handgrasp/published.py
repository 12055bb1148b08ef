"""What the paper and its follow-up print: claims, figure statistics, routings and tension bars.

Every table is read through :func:`handgrasp.datafiles.load_table` (its provenance record says how
each value was read and what is uncertain):

* ``paper_claims.csv`` — the headline claims of IJRR 2013 (and the JMD 2014 counts) with their
  published values and the tolerance each is judged by (:mod:`handgrasp.summary`);
* ``paper_fig6.csv`` — the digitised box statistics of IJRR Fig. 6;
* ``paper_routings.csv`` — the tendon routings drawn in IJRR Fig. 7a/7b and Fig. 9 (both results,
  index and thumb): each tendon's last crossed joint and its side at every joint it crosses;
* ``paper_fig9_tensions.csv`` — the maximal-tension bars of Fig. 9;
* ``jmd2014_fig3_base_matrices.csv`` — the 3-DOF base matrices of JMD 2014 Fig. 3 and its naive 2N.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from . import config, datafiles
from .errors import DataFileError

__all__ = ["fig6", "claims", "paper_value", "routings", "routing_signs", "routing_designs", "design_terminations",
           "fig9_tensions", "jmd_templates", "jmd_naive_2n", "DESIGN_CLASSES"]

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
