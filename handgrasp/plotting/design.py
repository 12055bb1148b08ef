"""Figures of a hand-design file (``handgrasp evaluate --figures``, the "Evaluate your own design" page).

Drawing only: every array comes in from :func:`handgrasp.design.plot_inputs`. The force sets and the
tension bars reuse the Fig. 9 helpers of :mod:`handgrasp.plotting.optimisation`; the routing figure
draws the signed moment arms to scale, so it serves designs given by ``signs`` and by
``moment_arms_mm`` alike.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG files or by show_figure

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..storage import atomic_write_bytes  # noqa: E402
from .common import figure_png, stamp_figure  # noqa: E402
from .human import INDEX_COLOR, THUMB_COLOR  # noqa: E402
from .optimisation import force_sets_figure, tensions_figure  # noqa: E402

__all__ = ["routing_figure", "design_figures", "save_figures"]


def routing_figure(arms_mm: Mapping[str, np.ndarray], joint_names: Mapping[str, Sequence[str]], title: str):
    """Tendon routings of both fingers with their signed moment arms (mm), to scale.

    Parameters
    ----------
    arms_mm : mapping
        ``{"index": (N, m), "thumb": (N', m')}`` signed moment arms (mm): positive = flexion /
        abduction side, 0 = joint not crossed.
    joint_names : mapping
        ``{"index": [...], "thumb": [...]}`` row labels, proximal first.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    Each tendon is a column; a joint it crosses is a stem from the joint's line, up and filled on the
    positive side, down and open on the negative side, of length proportional to the arm (one scale
    for the whole figure; the number is the arm in mm). A faint line runs from the tendon's last
    joint to the top (the actuator side).
    """
    fingers = ("index", "thumb")
    scale = 0.42 / max(float(np.max(np.abs(arms_mm[f]))) for f in fingers)
    width = max(np.shape(arms_mm[f])[1] for f in fingers)
    fig, axes = plt.subplots(2, 1, figsize=(max(5.0, 0.75 * width + 1.8), 7.2))
    for ax, finger in zip(axes, fingers):
        R = np.asarray(arms_mm[finger], dtype=float)
        n, m = R.shape
        color = INDEX_COLOR if finger == "index" else THUMB_COLOR
        for r in range(n):
            y = n - 1 - r
            ax.axhline(y, color="0.8", lw=0.8, zorder=0)
            for c in range(m):
                if R[r, c] == 0:
                    continue
                tip = y + scale * R[r, c]
                ax.plot([c, c], [y, tip], color=color, lw=1.6)
                ax.plot(c, tip, "o", color=color, mfc=color if R[r, c] > 0 else "white", ms=5)
                ax.text(c + 0.08, tip, f"{R[r, c]:.3g}", fontsize=6, va="center", color="0.3")
        for c in range(m):
            crossed = np.flatnonzero(R[:, c])
            if crossed.size:
                ax.plot([c, c], [n - 1 - crossed.max(), n - 0.45], color=color, lw=0.6, alpha=0.4, zorder=0)
        ax.set_yticks(range(n), list(joint_names[finger])[::-1], fontsize=8)
        ax.set_xticks(range(m), [str(c + 1) for c in range(m)], fontsize=8)
        ax.set_xlim(-0.6, m - 0.2)
        ax.set_ylim(-0.6, n - 0.35)
        ax.set_xlabel("tendon", fontsize=8)
        ax.set_title(f"{title}: {finger}, {m} tendons (moment arms in mm; filled: flexion / abduction side)",
                     fontsize=9)
    fig.tight_layout()
    return fig


def design_figures(inputs: Mapping[str, Any]) -> dict[str, tuple[Any, str]]:
    """Every figure of a design: force sets, routings (robot), maximal tensions.

    Parameters
    ----------
    inputs : mapping
        :func:`handgrasp.design.plot_inputs` of the design.

    Returns
    -------
    dict of str -> (Figure, caption)
        ``"force_sets"``, ``"routings"`` (robot designs only) and ``"tensions"``, in that order.
    """
    name = str(inputs["name"])
    out: dict[str, tuple[Any, str]] = {}
    fig = force_sets_figure([{"index": inputs["index_vertices"], "thumb": inputs["thumb_vertices"]}], [name],
                            gqs=[inputs["grasp_quality"]])
    for legend in fig.legends:  # one panel: lift the shared legend above its title (saved with a tight bbox)
        legend.set_bbox_to_anchor((0.5, 1.06))
    out["force_sets"] = (fig, f"{name}: feasible force sets (N) of the index finger (blue) and the thumb "
                              "(orange), each in its own contact frame (x palmar, y ulnar, z proximal).")
    if inputs.get("index_arms_mm") is not None:
        fig = routing_figure({"index": inputs["index_arms_mm"], "thumb": inputs["thumb_arms_mm"]},
                             inputs["joint_names"], name)
        out["routings"] = (fig, f"{name}: tendon routings (rows: joints, proximal at the top; columns: tendons), "
                                "stems to scale with the signed moment arms (mm).")
    human = inputs.get("muscle_names") is not None
    fig = tensions_figure([{"index": inputs["index_tensions_N"], "thumb": inputs["thumb_tensions_N"]}],
                          # tensions_figure labels the bars with muscle names in panels titled "human"
                          [name if not human or "human" in name.lower() else f"human: {name}"],
                          muscle_names=inputs.get("muscle_names"))
    out["tensions"] = (fig, f"{name}: maximal tendon tensions (N)"
                            + (", the muscles' physiological maxima." if human else ", tendons numbered as in the "
                               "routing."))
    return out


def save_figures(figures: Mapping[str, tuple[Any, str]], out_dir: str | Path, stem: str,
                 rec: Mapping[str, Any]) -> list[Path]:
    """Write each figure as ``out_dir/<stem>_<name>.png`` (atomic; provenance in the PNG metadata).

    Parameters
    ----------
    figures : mapping
        As returned by :func:`design_figures`; each figure is closed after writing.
    out_dir : path-like
        Created if missing.
    stem : str
        File-name prefix (the design file's stem).
    rec : mapping
        Provenance record (:func:`handgrasp.provenance.record`), stamped under each figure.

    Returns
    -------
    list of Path
        The files written, in the order of ``figures``.
    """
    paths = []
    for name, (fig, _caption) in figures.items():
        stamp_figure(fig, rec)
        path = Path(out_dir) / f"{stem}_{name}.png"
        atomic_write_bytes(path, figure_png(fig, rec))
        plt.close(fig)
        paths.append(path)
    return paths
