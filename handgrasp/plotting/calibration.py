"""Figures of the calibration chapter: residuals per target, and the identifiability profiles.

Drawing only: every number comes in as an argument, read from the fit's record
(``params/calibrated.fit.json``, :func:`handgrasp.calibration.fit.write_scenario`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG by show_figure

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["residuals_figure", "profiles_figure", "short_label", "READING_STYLE"]

#: Colour of each reading.
READING_STYLE = {"cadaver": "tab:grey", "Fig. 2 (default)": "tab:blue", "calibrated": "tab:orange"}


#: Shorter words for the calibration targets' quantities on a crowded axis.
_SHORT = (("Monte Carlo ", "MC "), (" first quartile", " q1"), (" third quartile", " q3"),
          ("Intuitive 2N design grasp quality", "intuitive 2N"),
          ("Naive (ASB-2012) 2N design grasp quality", "naive 2N (ASB-12)"), ("Best random design", "best random"),
          ("Random designs weaker than human on average", "mean random vs human"))


def short_label(quantity: str) -> str:
    """A calibration target's quantity in a few words (``"Monte Carlo N+1 first quartile"`` -> ``"MC N+1 q1"``)."""
    for a, b in _SHORT:
        quantity = quantity.replace(a, b)
    return quantity


def residuals_figure(readings: Mapping[str, Mapping[str, float]], labels: Mapping[str, str]
                     ) -> matplotlib.figure.Figure:
    """Residual ``r`` of each calibration target, one bar per reading (0: the paper's value).

    Parameters
    ----------
    readings : mapping
        ``{reading: {target id: r}}``.
    labels : mapping
        ``{target id: short label}``, in display order.
    """
    ids = list(labels)
    fig, ax = plt.subplots(figsize=(9.0, 4.2))
    width = 0.8 / max(1, len(readings))
    for k, (name, res) in enumerate(readings.items()):
        J = sum(res[i] ** 2 for i in ids)
        ax.bar(np.arange(len(ids)) + (k - (len(readings) - 1) / 2) * width, [res[i] for i in ids], width,
               color=READING_STYLE.get(name, f"C{k}"), label=f"{name} (J = {J:.3f})")
    ax.axhline(0.0, color="k", lw=0.8)
    for r, text in ((math.log(1.1), "+10 %"), (math.log(1 / 1.1), "−10 %")):
        ax.axhline(r, color="k", lw=0.5, ls=":")
        ax.text(len(ids) - 0.4, r, text, fontsize=7, va="bottom", ha="right")
    ax.set_xticks(np.arange(len(ids)), [short_label(labels[i]) for i in ids], rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("residual r = ln(ours / paper)", fontsize=9)
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=len(readings), frameon=False)
    fig.tight_layout()
    return fig


def profiles_figure(identifiability: Mapping[str, Any], free: Mapping[str, Sequence[float]],
                    marks: Mapping[str, Mapping[str, float]], units: Mapping[str, str]) -> matplotlib.figure.Figure:
    """Lowest objective found across each free input's range, with the near-best span shaded.

    Parameters
    ----------
    identifiability : mapping
        The fit's ``identifiability`` record (:func:`handgrasp.calibration.fit.profiles`).
    free : mapping
        ``{input: (low, high)}``.
    marks : mapping
        ``{reading: {input: value}}``: vertical lines (the Fig. 2 reading, the fit, the cadaver posture).
    units : mapping
        ``{input: unit}``.
    """
    names = list(free)
    cols = 4
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(11.0, 2.3 * rows), sharey=True)
    flat = np.atleast_1d(axes).ravel()
    best, near = identifiability["best_J"], identifiability["near_J"]
    for ax, name in zip(flat, names):
        rec = identifiability["inputs"][name]
        pts = [(c, j) for c, j in rec["profile"] if j is not None]
        if pts:
            x, y = zip(*pts)
            ax.plot(x, y, "o-", color="k", ms=3, lw=1)
        ax.axvspan(rec["near_low"], rec["near_high"], color="tab:orange", alpha=0.15, lw=0)
        ax.axhline(best + near, color="tab:orange", lw=0.6, ls=":")
        for k, (reading, vals) in enumerate(marks.items()):
            if name in vals:
                ax.axvline(vals[name], color=READING_STYLE.get(reading, f"C{k}"), lw=1.2,
                           ls="--" if reading != "calibrated" else "-")
        lo, hi = free[name]
        ax.set_xlim(lo, hi)
        ax.set_title(f"{name}{' (pinned)' if rec['pinned'] else ''}", fontsize=8)
        ax.set_xlabel(units.get(name, ""), fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in flat[::cols]:
        ax.set_ylabel("lowest J", fontsize=8)
    handles = [plt.Line2D([], [], color=READING_STYLE.get(r, f"C{k}"), ls="--" if r != "calibrated" else "-",
                          label=r) for k, r in enumerate(marks)]
    handles.append(plt.Rectangle((0, 0), 1, 1, color="tab:orange", alpha=0.15, label="near-best span"))
    handles.append(plt.Line2D([], [], color="tab:orange", lw=0.6, ls=":", label="best J + near_J"))
    spare = flat[len(names):]
    for ax in spare:
        ax.axis("off")
    # the legend in the first empty panel (else below the panels), clear of the figure's stamp
    if len(spare):
        spare[0].legend(handles=handles, loc="center", fontsize=8, frameon=False)
    else:
        fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), fontsize=8, ncol=len(handles))
    fig.tight_layout()
    return fig
