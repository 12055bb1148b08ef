"""Figures of the design-search chapter: GQ versus evaluations per optimiser, the best routings.

Drawing only: every number comes in as an argument, read from ``search.json``
(:func:`handgrasp.search.load_search`) and the study's summary. Recolouring never reruns the search.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG by show_figure

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["OPTIMISER_STYLE", "curves_figure", "routings_figure"]

#: Colour and label of each optimiser.
OPTIMISER_STYLE = {"greedy": ("tab:grey", "greedy (the paper's protocol)"),
                   "local": ("tab:blue", "local search (local solves, halving, routing annealing)")}


def _steps(x: Sequence[float], y: Sequence[float | None]) -> tuple[np.ndarray, np.ndarray]:
    pts = [(a, b) for a, b in zip(x, y) if b is not None]
    if not pts:
        return np.zeros(0), np.zeros(0)
    a, b = zip(*pts)
    return np.asarray(a, float), np.asarray(b, float)


def curves_figure(optimisers: Mapping[str, Mapping[str, Any]], references: Mapping[str, float]
                  ) -> matplotlib.figure.Figure:
    """Best feasible GQ (N) versus grasp-quality evaluations, per optimiser.

    Parameters
    ----------
    optimisers : mapping
        ``search.json["optimisers"]``: per optimiser its combined ``curve`` (restarts side by side,
        total evaluations) and its ``restarts`` (each with its own ``curve`` and ``budget``).
    references : mapping
        Horizontal lines ``{label: GQ (N)}``, e.g. the study's step-2 best, the paper's 34.8 N, the
        human hand.

    Returns
    -------
    matplotlib.figure.Figure
        Left: the optimisers' curves (total evaluations of all restarts); right: every restart's own
        curve (evaluations within the restart).
    """
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.4), gridspec_kw={"width_ratios": [1.25, 1]})
    for name, info in optimisers.items():
        color, label = OPTIMISER_STYLE.get(name, ("k", name))
        x, y = _steps(info["curve"]["evaluations"], info["curve"]["best_gq"])
        ax.step(x, y, where="post", color=color, lw=2, label=label)
        for r in info["restarts"]:
            pts = len(r["curve"])
            xr = [round((k + 1) * r["budget"] / pts) for k in range(pts)]
            xs, ys = _steps(xr, r["curve"])
            bx.step(xs, ys, where="post", color=color, lw=1, alpha=0.8)
        bx.plot([], [], color=color, label=name)
    styles = ["--", ":", "-."]
    for i, (label, value) in enumerate(references.items()):
        for a in (ax, bx):
            a.axhline(value, color="k", lw=0.9, ls=styles[i % len(styles)], label=label if a is ax else None)
    ax.set_xlabel("grasp-quality evaluations (all restarts of the optimiser)")
    bx.set_xlabel("evaluations within one restart")
    for a in (ax, bx):
        a.set_ylabel("best feasible GQ so far (N)")
        a.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    bx.legend(fontsize=8, loc="lower right")
    ax.set_title("The optimisers at equal budget", fontsize=10)
    bx.set_title("Each restart", fontsize=10)
    fig.tight_layout()
    return fig


def routings_figure(records: Sequence[Mapping[str, Any]], titles: Sequence[str],
                    joint_names: Mapping[str, Sequence[str]]) -> matplotlib.figure.Figure:
    """Routings and tensions of hand designs: one column per design, index above thumb.

    Each tendon is a column: a filled red marker on a joint's row = the tendon passes on its
    flexion/abduction side (+), an open blue marker = extension/adduction side (−), nothing = it
    does not cross the joint; the marker's area is proportional to the tendon's maximal tension.

    Parameters
    ----------
    records : sequence of mapping
        Hand records (``search.json["best"]`` entries): per finger ``signs`` (rows ``/``-separated,
        ``+ - 0``) and ``tensions`` (N).
    titles : sequence of str
    joint_names : mapping
        ``{finger: names of the joints, proximal to distal}``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(records)
    fig, axes = plt.subplots(2, n, figsize=(2.9 * n + 0.8, 5.6), squeeze=False)
    for j, (rec, title) in enumerate(zip(records, titles)):
        for i, finger in enumerate(("index", "thumb")):
            ax = axes[i, j]
            rows = rec[finger]["signs"].split("/")
            F = np.asarray(rec[finger]["tensions"], float)
            scale = 260.0 / max(float(F.max()), 1e-12)
            for r, row in enumerate(rows):
                ax.axhline(r, color="0.85", lw=0.8, zorder=0)
                for c, ch in enumerate(row):
                    if ch == "+":
                        ax.scatter(c, r, s=20 + scale * F[c], color="tab:red", zorder=2)
                    elif ch == "-":
                        ax.scatter(c, r, s=20 + scale * F[c], facecolors="none", edgecolors="tab:blue", zorder=2)
            ax.set_xlim(-0.7, len(rows[0]) - 0.3)
            ax.set_ylim(len(rows) - 0.5, -0.5)
            ax.set_xticks(range(len(rows[0])))
            ax.set_xticklabels([f"{v:.0f}" for v in F], fontsize=7, rotation=90)
            ax.set_yticks(range(len(rows)))
            ax.set_yticklabels(joint_names[finger] if j == 0 else [], fontsize=7)
            if i == 0:
                ax.set_title(title, fontsize=9)
            ax.set_xlabel(f"{finger}: maximal tension of each tendon (N)", fontsize=7)
    fig.tight_layout()
    return fig
