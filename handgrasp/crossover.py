"""Crossover of the best Monte Carlo fingers (IJRR §2.3.2, first paragraph).

"We took the 10 index finger structure matrices and the 10 thumb structure matrices with the
highest MIVs (regardless of the number of tendons) and crossed them over with each other,
creating 100 additional combinations … the 10 hand designs with the highest grasp qualities
were chosen for optimization."

Three pure steps on tidy tables:

1. :func:`top_structures` — the ``k`` structure matrices of one finger with the highest MIV
   across every Monte Carlo design (all tendon classes pooled);
2. :func:`cross` — every index × thumb pair of those, evaluated by an injected
   ``evaluate(index_signs, thumb_signs) -> Evaluation`` (so tests need no hand model);
3. :func:`select` — the ``k`` pairs with the highest grasp quality.

Ties (equal to :data:`RANK_DIGITS` significant digits) are broken by table order (stable sorts),
so the selection is deterministic and does not depend on round-off.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
import pandas as pd

from . import config
from .errors import ParameterError
from .mcmc import Evaluation

__all__ = ["canonical_signs", "top_structures", "cross", "select"]


def canonical_signs(signs: str) -> str:
    """The sign string with its columns in sorted order.

    Equal for matrices that differ only in the numbering of their tendons (the same structure
    matrix, hence the same finger).
    """
    rows = signs.split("/")
    cols = sorted(zip(*rows))
    return "/".join("".join(c[i] for c in cols) for i in range(len(rows)))


def _need(df: pd.DataFrame, cols: Sequence[str], what: str) -> None:
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ParameterError(f"{what} needs column(s) {missing}; the table has {list(df.columns)}")


#: Significant digits that count when ranking by MIV or GQ. Values equal to this precision are
#: ties, broken by table order: many top matrices share an MIV exactly (e.g. the palmar force cap
#: of the distal joint), and ranking on the last bits would let round-off choose the designs.
RANK_DIGITS = 9


def _rank_key(values: npt.ArrayLike) -> np.ndarray:
    """``values`` rounded to :data:`RANK_DIGITS` significant digits (the sort key)."""
    v = np.asarray(values, dtype=float)
    return np.array([float(f"{x:.{RANK_DIGITS}g}") for x in v])


def top_structures(
    designs: pd.DataFrame,
    finger: str,
    k: int = 10,
    *,
    unique: bool = True,
    signs_column: str | None = None,
    miv_column: str | None = None,
) -> pd.DataFrame:
    """The ``k`` structure matrices of ``finger`` with the highest MIV.

    Parameters
    ----------
    designs : DataFrame
        One row per Monte Carlo hand design, with the finger's sign matrix as a string
        (column ``signs_column``, default ``"<finger>_signs"``) and its MIV in N (column
        ``miv_column``, default ``"<finger>_miv"``); an optional ``"class"`` column is kept.
    finger : {"index", "thumb"}
    k : int
        How many matrices (paper: 10).
    unique : bool
        Count a matrix drawn more than once (in several hand designs), or drawn again with its
        tendons in another order (:func:`canonical_signs`), once. Its MIV is the same each time
        (centred joints, equal tensions), so without this a duplicate could take two of the
        ``k`` places. Default True.

    Returns
    -------
    DataFrame, ``k`` rows, best first
        Columns ``rank`` (0 = highest MIV), ``signs``, ``miv``, ``class`` (if present),
        ``source_row`` (row label in ``designs``).
    """
    if finger not in ("index", "thumb"):
        raise ParameterError(f"finger={finger!r} is not allowed: expected 'index' or 'thumb'")
    if int(k) != k or k < 1:
        raise ParameterError(f"k={k!r} is not allowed: expected an integer ≥ 1")
    sc = signs_column or f"{finger}_signs"
    mc = miv_column or f"{finger}_miv"
    _need(designs, [sc, mc], "top_structures")
    df = pd.DataFrame({"signs": designs[sc].astype(str), "miv": designs[mc].astype(float)})
    if "class" in designs.columns:
        df["class"] = designs["class"].to_numpy()
    df["source_row"] = designs.index.to_numpy()
    if unique:
        df = df[~df["signs"].map(canonical_signs).duplicated(keep="first")]
    if len(df) < k:
        raise ParameterError(f"top_structures needs at least k={k} distinct {finger} matrices, got {len(df)}")
    df = df.assign(_key=_rank_key(df["miv"]))
    df = df.sort_values("_key", ascending=False, kind="mergesort").head(int(k))
    df = df.drop(columns="_key").reset_index(drop=True)
    df.insert(0, "rank", np.arange(len(df)))
    return df


def cross(
    index_top: pd.DataFrame,
    thumb_top: pd.DataFrame,
    evaluate: Callable[[str, str], Evaluation],
    *,
    floors: tuple[float, float] = (config.MIV_FLOOR["index"], config.MIV_FLOOR["thumb"]),
) -> pd.DataFrame:
    """Every index × thumb combination of the chosen matrices, with its grasp quality.

    Parameters
    ----------
    index_top, thumb_top : DataFrame
        Outputs of :func:`top_structures` (columns ``rank``, ``signs``, ``miv``).
    evaluate : callable
        ``evaluate(index_signs, thumb_signs) -> Evaluation`` for the hand with centred joints
        and equal tensions.
    floors : (float, float)
        MIV floors (index, thumb) in N, recorded as ``floors_met``.

    Returns
    -------
    DataFrame, ``len(index_top) · len(thumb_top)`` rows
        ``index_rank, thumb_rank, index_signs, thumb_signs, gq, miv_index, miv_thumb, floors_met``,
        index-major order.
    """
    _need(index_top, ["rank", "signs"], "cross (index_top)")
    _need(thumb_top, ["rank", "signs"], "cross (thumb_top)")
    rows = []
    for _, i in index_top.iterrows():
        for _, t in thumb_top.iterrows():
            ev = evaluate(i["signs"], t["signs"])
            rows.append({
                "index_rank": int(i["rank"]),
                "thumb_rank": int(t["rank"]),
                "index_signs": i["signs"],
                "thumb_signs": t["signs"],
                "gq": float(ev.value),
                "miv_index": float(ev.miv_index),
                "miv_thumb": float(ev.miv_thumb),
                "floors_met": bool(ev.miv_index >= floors[0] and ev.miv_thumb >= floors[1]),
            })
    return pd.DataFrame(rows)


def select(crossed: pd.DataFrame, k: int = 10, *, require_floors: bool = True) -> pd.DataFrame:
    """The ``k`` crossed hand designs with the highest grasp quality.

    Parameters
    ----------
    crossed : DataFrame
        Output of :func:`cross`.
    k : int
        How many designs go on to the optimisation (paper: 10).
    require_floors : bool
        Rank designs meeting both MIV floors ahead of those that do not (default True). The
        greedy chains only accept floor-meeting states, so a start below a floor could stall;
        with top-MIV matrices this almost never changes the selection. False = rank by GQ only.

    Returns
    -------
    DataFrame, ``k`` rows, best first, with a ``design`` column 0 … k−1.
    """
    if int(k) != k or k < 1 or k > len(crossed):
        raise ParameterError(f"k={k!r} is not allowed: expected an integer in [1, {len(crossed)}]")
    _need(crossed, ["gq", "floors_met"], "select")
    df = crossed.assign(_key=_rank_key(crossed["gq"]))
    df = df.sort_values("_key", ascending=False, kind="mergesort").drop(columns="_key")
    if require_floors:
        df = df.sort_values("floors_met", ascending=False, kind="mergesort")
    df = df.head(int(k)).reset_index(drop=True)
    df.insert(0, "design", np.arange(len(df)))
    return df
