"""The verdict of a reading split by calibration set: held-out claims counted apart, targets never counted.

A calibrated reading was fitted to the calibration targets, so agreeing with them proves nothing: its
verdict on those claims is shown but never counted as reproduced. Only the held-out claims (the
optimisation stages, Figs. 7-9) test it out of sample. :func:`claims_by_set` tags each claim of a
study's verdict with its set in ``data/calibration_targets.csv``; :func:`set_counts` counts per set;
:func:`readings_table` puts several readings (default, calibrated, ...) side by side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from .targets import targets

__all__ = ["claims_by_set", "set_counts", "readings_table", "largest_residual", "within", "fit_sentence",
           "held_out_sentence", "prediction_spread", "SETS", "WITHIN"]

#: A residual within this (ln 1.1) is a target met to 10 %.
WITHIN = math.log(1.1)
#: The sets of ``data/calibration_targets.csv``, in the order the book shows them.
SETS = ("held_out", "calibration", "neither")


def _set_of_claims(data_dir: str | Path | None = None) -> dict[str, str]:
    t = targets(data_dir)
    return dict(zip(t["claim"], t["set"]))


def claims_by_set(summary: Mapping[str, Any], data_dir: str | Path | None = None) -> pd.DataFrame:
    """The claims of a study's verdict (``summary.json``), each with its ``set``.

    Returns
    -------
    DataFrame
        Index the claim id; columns ``set``, ``quantity``, ``unit``, ``paper`` (text: a value or a
        range), ``ours``, ``band_lo``, ``band_hi``, ``reproduced``, ``consistent``, ``direction``.
        A claim no calibration row names is ``neither``.
    """
    sets = _set_of_claims(data_dir)
    rows = []
    for c in summary["verdict"]["claims"]:
        paper = c["paper"]
        text = (f"{paper[0]:g}–{paper[1]:g}" if isinstance(paper, (list, tuple)) else
                "" if paper is None else f"{paper:g}")
        rows.append({"id": c["id"], "set": sets.get(c["id"], "neither"), "quantity": c["quantity"], "unit": c["unit"],
                     "paper": text, "ours": c["ours"],
                     "band_lo": c.get("band_lo"), "band_hi": c.get("band_hi"), "reproduced": c["reproduced"],
                     "consistent": c["consistent"], "direction": c["direction"]})
    return pd.DataFrame(rows).set_index("id")


def set_counts(summary: Mapping[str, Any], data_dir: str | Path | None = None) -> dict[str, dict[str, int]]:
    """Per set: claims with a tolerance, reproduced, consistent with seed variation, directions held.

    ``{set: {"n": ..., "reproduced": ..., "consistent": ..., "with_direction": ..., "direction_holds": ...}}``.
    A verdict of ``None`` (no tolerance, or no direction rule) is not counted.
    """
    df = claims_by_set(summary, data_dir)
    out = {}
    for s in SETS:
        d = df[df["set"] == s]
        tol = d["reproduced"].notna()
        dirs = d["direction"].notna()
        out[s] = {"n": int(tol.sum()), "reproduced": int((d.loc[tol, "reproduced"] == True).sum()),  # noqa: E712
                  "consistent": int((d.loc[tol, "consistent"] == True).sum()),  # noqa: E712
                  "with_direction": int(dirs.sum()),
                  "direction_holds": int((d.loc[dirs, "direction"] == True).sum())}  # noqa: E712
    return out


def _text(x: Any) -> str:
    if x is None:
        return ""
    if isinstance(x, (list, tuple)):
        return f"{x[0]:.4g}–{x[1]:.4g}"
    return f"{x:.4g}"


def _band(lo: Any, hi: Any) -> str:
    """A seed band as text; a ranged claim's band per end (low end, then high end)."""
    if lo is None or hi is None:
        return ""
    if isinstance(lo, (list, tuple)):
        return f"{lo[0]:.3g}–{hi[0]:.3g} / {lo[1]:.3g}–{hi[1]:.3g}"
    return f"{lo:.3g}–{hi:.3g}"


def readings_table(readings: Mapping[str, Mapping[str, Any]], sets: tuple[str, ...] = ("held_out", "calibration"),
                   data_dir: str | Path | None = None) -> pd.DataFrame:
    """Claims of ``sets`` with each reading's value, band and verdicts side by side.

    Parameters
    ----------
    readings : mapping
        ``{label: summary.json}``, e.g. ``{"default": ..., "calibrated": ...}``.

    Returns
    -------
    DataFrame
        Index the claim id; ``set``, ``quantity``, ``paper``, then per reading ``<label> ours``,
        ``<label> band`` (text ``lo–hi``) and ``<label> reproduced``.
    """
    frames = {label: claims_by_set(s, data_dir) for label, s in readings.items()}
    first = next(iter(frames.values()))
    out = first.loc[first["set"].isin(sets), ["set", "quantity", "unit", "paper"]].copy()
    for label, df in frames.items():
        d = df.loc[out.index]
        out[f"{label} ours"] = [_text(x) for x in d["ours"]]
        out[f"{label} band"] = [_band(lo, hi) for lo, hi in zip(d["band_lo"], d["band_hi"])]
        out[f"{label} reproduced"] = d["reproduced"]
    return out.sort_values("set", key=lambda s: s.map({k: i for i, k in enumerate(SETS)}), kind="stable")


def largest_residual(residuals: Mapping[str, float]) -> tuple[str, float]:
    """The target id with the largest ``|r|`` and its residual."""
    key = max(residuals, key=lambda k: abs(residuals[k]))
    return key, float(residuals[key])


def within(residuals: Mapping[str, float], limit: float = WITHIN) -> int:
    """How many targets have ``|r| <= limit`` (default: within 10 % of the paper's value)."""
    return sum(abs(r) <= limit for r in residuals.values())


def fit_sentence(record: Mapping[str, Any], J: Mapping[str, float], labels: Mapping[str, str] | None = None) -> str:
    """The fit's result in plain words, a failing fit first: how many targets stay off, on which side.

    ``labels`` names the targets (default their ids); only the largest residual is named, the rest
    are the residual figure's.
    """
    res = record["residuals"]
    met, n = within(res), len(res)
    others = "; ".join(f"{k} {v:.3f}" for k, v in J.items())
    if met == n:
        return (f"The best posture and contacts found fit all {n} calibration targets within 10 % "
                f"(J = {record['J']:.3f}; {others}).")
    high = sum(r > WITHIN for r in res.values())
    low = sum(r < -WITHIN for r in res.values())
    key, r = largest_residual(res)
    sides = " and ".join(p for p in (f"{high} stay above the paper's" if high else "",
                                     f"{low} below" if low else "") if p)
    pull = ", so no input moves them all toward the paper" if high and low else ""
    return (f"No posture and contacts fit the paper's pre-optimisation numbers: the best found brings the objective "
            f"to J = {record['J']:.3f} ({others}), with {met} of {n} calibration targets within 10 %. "
            f"{sides}{pull}; the largest miss is {(labels or {}).get(key, key)} at {100 * math.expm1(r):+.0f} %.")


def held_out_sentence(counts: Mapping[str, Mapping[str, Mapping[str, int]]], numbers: Mapping[str, Mapping[str, float]],
                      paper_step2: tuple[float, float]) -> str:
    """The out-of-sample result in one sentence: held-out claims reproduced and the step-2 range, per reading.

    ``counts`` and ``numbers`` are keyed by reading, the calibrated one last.
    """
    labels = list(counts)
    cal, rest = labels[-1], labels[:-1]
    h = counts[cal]["held_out"]
    v = numbers[cal]
    others = "; ".join(f"{k}: {counts[k]['held_out']['reproduced']}, {numbers[k]['step2_min']:.1f}–"
                       f"{numbers[k]['step2_max']:.1f} N" for k in rest)
    return (f"Out of sample, the {cal} reading reproduces {h['reproduced']} of the {h['n']} held-out claims that "
            f"have a tolerance, and its optimised designs reach {v['step2_min']:.1f}–{v['step2_max']:.1f} N "
            f"against the paper's {paper_step2[0]:g}–{paper_step2[1]:g} N ({others}).")


def _number(x: Any) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def prediction_spread(numbers: pd.DataFrame, data_dir: str | Path | None = None) -> pd.DataFrame:
    """The spread of each held-out prediction over several inputs that fit equally well.

    Parameters
    ----------
    numbers : DataFrame
        One row per input set (e.g. the near-best candidates' studies,
        :func:`handgrasp.study.run_variants`), columns the study's numbers.

    Returns
    -------
    DataFrame
        One row per held-out value with a study key and a published number (a claim stated only as
        a direction is left out): ``id``, ``quantity``, ``unit``, ``paper`` (N, %),
        ``key``, ``low``, ``high`` (over the rows) and ``paper_inside`` (the paper's value, or its
        range's end that this key holds, lies in ``[low, high]``).
    """
    rows = []
    t = targets(data_dir)
    for _, r in t[t["set"] == "held_out"].iterrows():
        ends = ((r["key"], r["paper_value"]), (r["key_low"], r["paper_low"]), (r["key_high"], r["paper_high"]))
        for key, paper in ends:
            if not isinstance(key, str) or not key or key not in numbers.columns or not _number(paper):
                continue  # a claim stated only as a direction has no value to bracket
            x = numbers[key].astype(float)
            lo, hi = float(x.min()), float(x.max())
            p = float(paper)
            rows.append({"id": r["id"], "quantity": r["quantity"], "unit": r["unit"], "key": key,
                         "paper": p, "low": lo, "high": hi, "paper_inside": bool(lo <= p <= hi)})
    return pd.DataFrame(rows)
