"""Figure of the assumptions chapter: how far each quantified gap moves its quantity.

Drawing only: the numbers come from :func:`handgrasp.assumptions.effect_ranges`.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG by show_figure; no display needed

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..book.prose import span as value_span  # noqa: E402

__all__ = ["effect_ranges_figure"]


def effect_ranges_figure(ranges):
    """Horizontal bars: the range of each quantity over a gap's alternatives, relative to the default.

    Parameters
    ----------
    ranges : DataFrame
        :func:`handgrasp.assumptions.effect_ranges` (columns ``gap``, ``quantity``, ``default_N``,
        ``low_N``, ``high_N``, ``low_pct``, ``high_pct``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(ranges)
    fig, ax = plt.subplots(figsize=(9, 0.42 * n + 1.2))
    y = np.arange(n)
    lo, hi = ranges["low_pct"].to_numpy(float), ranges["high_pct"].to_numpy(float)
    width = np.maximum(hi - lo, 0.15)  # a zero effect stays visible as a thin bar
    ax.barh(y, width, left=np.where(hi - lo < 0.15, lo - 0.075, lo), color="0.6", height=0.6)
    ax.axvline(0.0, color="k", lw=0.8)
    span = max(1.0, float(np.nanmax(np.abs(np.r_[lo, hi]))))
    for i, r in enumerate(ranges.itertuples(index=False)):
        ax.text(max(r.high_pct, 0.0) + 0.02 * span, i,
                f"{value_span(r.low_N, r.high_N, '.2f', 'N', same='')} (default {r.default_N:.2f} N)", va="center",
                fontsize=7)
    ax.set_yticks(y)
    ax.set_yticklabels([f"{g}: {q}" for g, q in zip(ranges["gap"], ranges["quantity"])], fontsize=7.5)
    ax.invert_yaxis()
    ax.set_xlim(min(-1.0, float(np.nanmin(lo))) - 0.05 * span, max(1.0, float(np.nanmax(hi))) + 0.55 * span)
    ax.set_xlabel("change relative to the package default (%)", fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
    ax.set_title("range of each quantity over the alternatives of a gap", fontsize=9)
    fig.tight_layout()
    return fig
