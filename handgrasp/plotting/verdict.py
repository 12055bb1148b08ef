"""The reproduction verdict drawn: our force numbers over the paper's, per claim, with seed bands."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import FixedFormatter, FixedLocator, NullLocator

__all__ = ["ratio_figure", "summary_figure"]

_COLOURS = ("#1f5fa6", "#d9782d", "#3a8f4b", "#8a4fa0")


def _points(claim: Mapping[str, Any]) -> list[tuple[str, float, float, float]]:
    """(label suffix, ours/paper, band low/paper, band high/paper) for each end of a claim."""
    paper, ours, lo, hi = claim["paper"], claim["ours"], claim["band_lo"], claim["band_hi"]
    if isinstance(paper, list):
        return [(f" ({end})", o / p, a / p, b / p)
                for end, p, o, a, b in zip(("low end", "high end"), paper, ours, lo, hi)]
    return [("", ours / paper, lo / paper, hi / paper)]


def ratio_figure(readings: Mapping[str, Mapping[str, Any]], *, tolerance: float = 0.10) -> Any:
    """Ours / paper for every force claim (N) of each reading, with the seed band and the tolerance.

    Parameters
    ----------
    readings : mapping
        ``{label: summary}`` (the ``summary`` objects of ``summary.json``), drawn in this order.
    tolerance : float
        The relative tolerance of the force claims (shaded around 1).

    Returns
    -------
    matplotlib Figure
    """
    labels = list(readings)
    first = [c for c in readings[labels[0]]["verdict"]["claims"] if c["unit"] == "N" and c["paper"] is not None]
    rows = [(c["id"], c["quantity"] + suffix) for c in first for suffix, *_ in _points(c)]
    fig, ax = plt.subplots(figsize=(8.6, 0.34 * len(rows) + 1.6))
    y = np.arange(len(rows))[::-1]
    ax.axvspan(1 - tolerance, 1 + tolerance, color="0.88", zorder=0,
               label=f"within ±{100 * tolerance:g} % of the paper")
    ax.axvline(1.0, color="0.45", lw=0.8, zorder=1)
    off = np.linspace(-0.18, 0.18, len(labels)) if len(labels) > 1 else np.zeros(1)
    for k, lab in enumerate(labels):
        by = {c["id"]: c for c in readings[lab]["verdict"]["claims"]}
        pts = [p for c in first for p in _points(by[c["id"]])]
        r = np.array([p[1] for p in pts])
        lo = np.array([p[2] for p in pts])
        hi = np.array([p[3] for p in pts])
        col = _COLOURS[k % len(_COLOURS)]
        ax.hlines(y + off[k], lo, hi, color=col, lw=2.2, alpha=0.55)
        ax.plot(r, y + off[k], "o", color=col, ms=5, label=f"{lab}: our seed (line: band over the seeds)")
    ax.set_yticks(y, [q for _, q in rows], fontsize=8)
    ax.set_xscale("log")
    lo_all, hi_all = min(0.25, ax.get_xlim()[0]), max(2.0, ax.get_xlim()[1])
    ax.set_xlim(lo_all, hi_all)
    ticks = [t for t in (0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0) if lo_all <= t <= hi_all]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(FixedFormatter([f"{t:g}" for t in ticks]))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel("ours / paper (log scale)")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=1, fontsize=8, frameon=False)
    ax.grid(axis="x", which="both", color="0.92", lw=0.6)
    fig.tight_layout()
    return fig


def _tolerance_ratio(claim: Mapping[str, Any], paper: float) -> tuple[float, float]:
    """The claim's tolerance around the paper's value, as ours / paper (rel: 1 ± t; abs: 1 ± t / paper)."""
    kind, _, val = str(claim["tolerance"]).partition(" ")
    if kind == "rel":
        t = float(val)
    elif kind == "abs" and paper:
        t = float(val) / abs(paper)
    else:
        t = 0.0
    return 1.0 - t, 1.0 + t


#: The ratio range drawn by :func:`summary_figure` (a claim beyond it sits at the edge, labelled).
XLIM = (0.2, 5.0)


def summary_figure(summary: Mapping[str, Any]) -> Any:
    """The verdict at a glance: ours ÷ paper for every numeric claim, with our seed band and its tolerance.

    One row per claim (a range: one row per end). The dot is our reported seed, the line our band
    over the root seeds, the grey bar the claim's tolerance; a filled green dot is *reproduced*, an
    orange ring *consistent with seed variation* only, a red cross neither.

    Parameters
    ----------
    summary : mapping
        The ``summary`` object of a study's ``summary.json``.

    Returns
    -------
    matplotlib Figure
    """
    claims = [c for c in summary["verdict"]["claims"] if c["reproduced"] is not None]
    rows = []
    for c in claims:
        for suffix, r, lo, hi in _points(c):
            paper = c["paper"][0 if "low" in suffix else 1] if isinstance(c["paper"], list) else c["paper"]
            rows.append((c, f"{c['quantity']}{suffix}", r, lo, hi, _tolerance_ratio(c, paper)))
    fig, ax = plt.subplots(figsize=(7.2, 0.26 * len(rows) + 1.7))
    y = np.arange(len(rows))[::-1]
    lo_x, hi_x = XLIM

    def clip(v):
        return float(np.clip(v, lo_x, hi_x)) if np.isfinite(v) and v > 0 else lo_x

    for yi, (c, _, r, lo, hi, (t0, t1)) in zip(y, rows):
        ax.barh(yi, clip(t1) - clip(t0), left=clip(t0), height=0.7, color="0.87", zorder=0)
        ax.hlines(yi, clip(lo), clip(hi), color="#1f5fa6", lw=2.4, alpha=0.6, zorder=2)
        x = clip(r)
        if x != r:  # off the scale: drawn at its edge, with its value
            ax.annotate(f"{r:.2g}", (x, yi), xytext=(-4 if x == hi_x else 4, 0), textcoords="offset points",
                        ha="right" if x == hi_x else "left", va="center", fontsize=7, color="0.3")
        if c["reproduced"]:
            ax.plot(x, yi, "o", color="#2e7d32", ms=6, zorder=3, clip_on=False)
        elif c["consistent"]:
            ax.plot(x, yi, "o", mfc="white", mec="#d9782d", mew=1.8, ms=6, zorder=3, clip_on=False)
        else:
            ax.plot(x, yi, "x", color="#c62828", mew=2.0, ms=6, zorder=3, clip_on=False)
    ax.axvline(1.0, color="0.35", lw=0.9, zorder=1)
    ax.set_yticks(y, [q for _, q, *_ in rows], fontsize=8)
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_xscale("log")
    ax.set_xlim(lo_x, hi_x)
    ticks = [0.25, 0.5, 1.0, 2.0, 4.0]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(FixedFormatter([f"{t:g}" for t in ticks]))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel("ours ÷ paper (log scale; 1 = the paper's value; off the scale: at the edge, with its value)",
                  fontsize=9)
    handles = [Line2D([], [], marker="o", ls="", color="#2e7d32", ms=7, label="reproduced (our reported seed)"),
               Line2D([], [], marker="o", ls="", mfc="white", mec="#d9782d", mew=1.8, ms=7,
                      label="consistent with seed variation only"),
               Line2D([], [], marker="x", ls="", color="#c62828", mew=2, ms=7, label="neither"),
               Line2D([], [], color="#1f5fa6", lw=2.4, alpha=0.6, label="our band over the root seeds"),
               Patch(color="0.87", label="the claim's tolerance")]
    # the legend spans the figure, not the axes: the long claim names take the left half of it
    fig.legend(handles=handles, loc="upper center", ncol=2, fontsize=9, frameon=False)
    ax.grid(axis="x", which="both", color="0.92", lw=0.6)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 1.0 - 1.0 / fig.get_figheight()))
    return fig
