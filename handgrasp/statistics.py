"""Summaries of samples and of chain traces: central intervals, convergence, what proposals met.

:func:`interval` summarises a sample (seed bands, SD draws, chain ends); :func:`convergence_stats`
and :func:`step_statistics` read the traces of greedy chains (:meth:`handgrasp.mcmc.Chain.to_frame`)
for the convergence figure (IJRR Fig. 8) and the chains' diagnostics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
import pandas as pd

from . import config
from .errors import ParameterError

__all__ = ["interval", "convergence_stats", "step_statistics"]


def interval(values: pd.Series | npt.ArrayLike, level: float = 0.95) -> dict[str, float | None]:
    """Central ``level`` interval, median and SD of a sample (all ``None`` when it is empty)."""
    v = np.asarray(values, float)
    if not v.size:
        return {"lo": None, "hi": None, "median": None, "sd": None, "n": 0.0}
    a = 100 * (1 - level) / 2
    return {"lo": float(np.percentile(v, a)), "hi": float(np.percentile(v, 100 - a)),
            "median": float(np.median(v)), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0, "n": float(v.size)}


def _gain_fraction(trace: pd.DataFrame, iteration: int) -> float:
    gq = trace.sort_values("iteration")["gq"].to_numpy(float)
    gain = gq[-1] - gq[0]
    if gain <= 0:
        return float("nan")
    return float((gq[min(iteration, len(gq) - 1)] - gq[0]) / gain)


def convergence_stats(step1_chains: pd.DataFrame, step2_chains: pd.DataFrame, *,
                      gain_iteration: int = config.PAPER["gain_iteration"]) -> dict[str, Any]:
    """Figure-8 statistics of the convergence chains (IJRR §3.2).

    The final-GQ range, the share of the gain reached by ``gain_iteration``, and where the chains end.

    Parameters
    ----------
    step1_chains, step2_chains : DataFrame
        Traces with a ``run`` column (one chain per run; run 0 of step 1 is the centre start).
    gain_iteration : int
        The paper's 50.
    """
    out: dict[str, Any] = {"gain_iteration": int(gain_iteration)}
    for tag, df in (("step1", step1_chains), ("step2", step2_chains)):
        runs = sorted(df["run"].unique())
        finals = np.array([df[df["run"] == r].sort_values("iteration")["gq"].iloc[-1] for r in runs], float)
        starts = np.array([df[df["run"] == r].sort_values("iteration")["gq"].iloc[0] for r in runs], float)
        fracs = np.array([_gain_fraction(df[df["run"] == r], gain_iteration) for r in runs], float)
        ok = np.isfinite(fracs)
        out[tag] = {
            "runs": [int(r) for r in runs],
            "start_gq": [float(x) for x in starts],
            "final_gq": [float(x) for x in finals],
            "final_min": float(finals.min()), "final_max": float(finals.max()), "final_mean": float(finals.mean()),
            "range_pct_of_mean": float(100 * (finals.max() - finals.min()) / finals.mean()),
            "gain_fraction": [None if not math.isfinite(f) else float(f) for f in fracs],
            "gain_fraction_mean": float(fracs[ok].mean()) if ok.any() else None,
            "gain_fraction_first_run": None if not ok[0] else float(fracs[0]),
        }
        # where the chains end: the paper's "converged to roughly the same point" is about this
        scols = sorted((c for c in df.columns if c.startswith("state_")), key=lambda c: int(c.split("_")[1]))
        ends = np.array([df[df["run"] == r].sort_values("iteration")[scols].iloc[-1].to_numpy(float) for r in runs])
        out[tag]["final_state"] = [[float(x) for x in e] for e in ends]
        out[tag]["final_state_range"] = [float(x) for x in ends.max(axis=0) - ends.min(axis=0)]
        mivs = np.array([df[df["run"] == r].sort_values("iteration")["miv_index"].iloc[-1] for r in runs], float)
        out[tag]["final_miv_index_min"], out[tag]["final_miv_index_max"] = float(mivs.min()), float(mivs.max())
    return out


def step_statistics(chains: pd.DataFrame, *, floors: tuple[float, float], min_gain: float | None = None,
                    by: tuple[str, ...] = ("design", "finger")) -> dict[str, Any]:
    r"""What the proposals of greedy chains met: acceptance, floor-only rejections, plateaus.

    Every iteration ``k >= 1`` of every chain is one proposal, classified against the state it
    was proposed from (the chain's GQ at ``k - 1``):

    ``invalid``
        the proposal could not be made valid (step 2: a tension stayed negative) and was not
        evaluated;
    ``accepted``
        :func:`handgrasp.mcmc.accepts` said yes;
    ``floor_only``
        its GQ was high enough to be accepted, but an MIV floor failed: rejected *only* by a floor;
    ``no_gain``
        valid, its GQ not higher than the current one by more than ``min_gain`` (relative).

    Parameters
    ----------
    chains : DataFrame
        Traces of :meth:`handgrasp.mcmc.Chain.to_frame` (columns ``iteration``, ``accepted``, ``valid``,
        ``gq``, ``gq_proposal``, ``miv_index_proposal``, ``miv_thumb_proposal``), one chain per
        value of ``by``.
    floors : (float, float)
        The MIV floors (N) the chains were run with.
    min_gain : float or None
        The chains' ``min_relative_gain``; ``None`` = the scenario's.
    by : tuple of str
        Columns that identify one chain.

    Returns
    -------
    dict
        ``proposals`` and the share (0..1) of each class over all chains (``accepted_rate``,
        ``floor_only_rate``, ``no_gain_rate``, ``invalid_rate``), the same per finger when
        ``finger`` is in ``by`` (``per_finger``), and ``last_accepted``: the median, min and max
        over chains of the last iteration at which a proposal was accepted (0: never).

    Raises
    ------
    ParameterError
        A column is missing or a chain's accepted flags disagree with its GQ trace.
    """
    if min_gain is None:
        min_gain = float(config.PAPER["min_relative_gain"])
    need = {"iteration", "accepted", "valid", "gq", "gq_proposal", "miv_index_proposal", "miv_thumb_proposal", *by}
    missing = sorted(need - set(chains.columns))
    if missing:
        raise ParameterError(f"chain table lacks column(s) {missing}; expected the columns of Chain.to_frame")
    counts: dict[str, dict[str, int]] = {}
    last: list[int] = []
    for key, g in chains.groupby(list(by), sort=True):
        g = g.sort_values("iteration")
        prev = g["gq"].to_numpy(float)[:-1]
        rows = g.iloc[1:]
        acc = rows["accepted"].to_numpy(bool)
        valid = rows["valid"].to_numpy(bool)
        cand = rows["gq_proposal"].to_numpy(float)
        gain = valid & (cand > prev + min_gain * np.abs(prev))
        floors_ok = ((rows["miv_index_proposal"].to_numpy(float) >= floors[0])
                     & (rows["miv_thumb_proposal"].to_numpy(float) >= floors[1]))
        if np.any(acc != (gain & floors_ok)):
            raise ParameterError(f"chain {key}: its accepted flags disagree with its GQ trace and the floors "
                                 f"{floors}; were they run with other floors or min_gain?")
        finger = str(g["finger"].iloc[0]) if "finger" in by else "all"
        c = counts.setdefault(finger, {"proposals": 0, "accepted": 0, "floor_only": 0, "no_gain": 0, "invalid": 0})
        c["proposals"] += len(rows)
        c["accepted"] += int(acc.sum())
        c["floor_only"] += int((gain & ~floors_ok).sum())
        c["no_gain"] += int((valid & ~gain).sum())
        c["invalid"] += int((~valid).sum())
        its = rows["iteration"].to_numpy(int)[acc]
        last.append(int(its.max()) if its.size else 0)

    def rates(c: Mapping[str, int]) -> dict[str, Any]:
        n = max(c["proposals"], 1)
        return {"proposals": int(c["proposals"]), **{f"{k}_rate": c[k] / n
                                                     for k in ("accepted", "floor_only", "no_gain", "invalid")}}

    total = {k: sum(c[k] for c in counts.values()) for k in ("proposals", "accepted", "floor_only", "no_gain",
                                                             "invalid")}
    out = rates(total)
    if "finger" in by:
        out["per_finger"] = {f: rates(c) for f, c in sorted(counts.items())}
    out["chains"] = len(last)
    out["last_accepted"] = ({"median": float(np.median(last)), "min": int(min(last)), "max": int(max(last))}
                            if last else None)
    return out
