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

Ties (values within a relative :data:`RANK_RTOL` of each other, :func:`tie_groups`) are broken by
table order (stable sorts), so the selection is deterministic and does not depend on round-off.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt
import pandas as pd

from . import config
from .errors import ParameterError
from .mcmc import Evaluation

__all__ = ["canonical_signs", "tie_groups", "RANK_RTOL", "top_structures", "cross", "select"]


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


#: Relative gap below which two MIVs or GQs are a tie when ranking. Many top matrices share an MIV
#: exactly (e.g. the palmar force cap of the distal joint), and ranking on the last bits would let
#: round-off (the CPU's BLAS kernel) choose the designs.
RANK_RTOL = 1e-9


def tie_groups(values: npt.ArrayLike, rtol: float = RANK_RTOL) -> np.ndarray:
    """Rank of each value's tie group, 0 for the highest.

    Sorted from high to low, a value joins the group of the one before it when it is lower by at
    most ``rtol`` times that value's magnitude. Unlike rounding to a number of digits, equal values
    perturbed by round-off never fall on two sides of a boundary; only values that genuinely differ
    by about ``rtol`` could, and those are not the ties of the model.

    Parameters
    ----------
    values : (n,) array_like
    rtol : float

    Returns
    -------
    (n,) int array
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or not np.all(np.isfinite(v)):
        raise ParameterError("tie_groups needs a 1-D array of finite values")
    order = np.argsort(-v, kind="mergesort")
    sv = v[order]
    new = np.ones(len(v), dtype=bool)
    new[1:] = (sv[:-1] - sv[1:]) > rtol * np.abs(sv[:-1])
    groups = np.empty(len(v), dtype=int)
    groups[order] = np.cumsum(new) - 1
    return groups


def top_structures(
    designs: pd.DataFrame,
    finger: str,
    k: int | None = None,
    *,
    unique: bool | None = None,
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
    k : int or None
        How many matrices; ``None`` = the scenario's ``n_top`` (paper: 10).
    unique : bool or None
        Count a matrix drawn more than once (in several hand designs), or drawn again with its
        tendons in another order (:func:`canonical_signs`), once. Its MIV is the same each time
        (centred joints, equal tensions), so without this a duplicate could take two of the
        ``k`` places. ``None`` = the scenario's ``unique_structures`` (paper: True).

    Returns
    -------
    DataFrame, ``k`` rows, best first
        Columns ``rank`` (0 = highest MIV), ``signs``, ``miv``, ``class`` (if present),
        ``source_row`` (row label in ``designs``).
    """
    if finger not in ("index", "thumb"):
        raise ParameterError(f"finger={finger!r} is not allowed: expected 'index' or 'thumb'")
    if k is None:
        k = int(config.PAPER["n_top"])
    if unique is None:
        unique = bool(config.PAPER["unique_structures"])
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
    df = df.assign(_key=tie_groups(df["miv"]))
    df = df.sort_values("_key", kind="mergesort").head(int(k))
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


def select(crossed: pd.DataFrame, k: int | None = None, *, require_floors: bool | None = None) -> pd.DataFrame:
    """The ``k`` crossed hand designs with the highest grasp quality.

    Parameters
    ----------
    crossed : DataFrame
        Output of :func:`cross`.
    k : int or None
        How many designs go on to the optimisation; ``None`` = the scenario's ``n_designs`` (paper: 10).
    require_floors : bool or None
        Rank designs meeting both MIV floors ahead of those that do not (``None`` = the scenario's
        ``require_floors``: True). The
        greedy chains only accept floor-meeting states, so a start below a floor could stall;
        with top-MIV matrices this almost never changes the selection. False = rank by GQ only.

    Returns
    -------
    DataFrame, ``k`` rows, best first, with a ``design`` column 0 … k−1.
    """
    if k is None:
        k = int(config.PAPER["n_designs"])
    if require_floors is None:
        require_floors = bool(config.PAPER["require_floors"])
    if int(k) != k or k < 1 or k > len(crossed):
        raise ParameterError(f"k={k!r} is not allowed: expected an integer in [1, {len(crossed)}]")
    _need(crossed, ["gq", "floors_met"], "select")
    df = crossed.assign(_key=tie_groups(crossed["gq"]))
    df = df.sort_values("_key", kind="mergesort").drop(columns="_key")
    if require_floors:
        df = df.sort_values("floors_met", ascending=False, kind="mergesort")
    df = df.head(int(k)).reset_index(drop=True)
    df.insert(0, "design", np.arange(len(df)))
    return df
