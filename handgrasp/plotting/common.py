"""Shared plotting helpers: provenance stamps, display in notebooks, key-number prints."""

from __future__ import annotations

import io
import json
import math
from typing import Any, Mapping

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Image, Markdown, display
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from scipy.spatial import ConvexHull

from .. import config
from ..provenance import footer, record

__all__ = ["stamp_figure", "figure_png", "show_figure", "key_numbers", "format_number", "equal_3d", "polytope"]


def stamp_figure(fig: "matplotlib.figure.Figure", rec: Mapping[str, Any]) -> None:
    """Write the provenance footer in small grey type at the bottom of ``fig``."""
    fig.text(0.995, 0.003, footer(rec), ha="right", va="bottom", fontsize=6, color="0.45")


def figure_png(fig: "matplotlib.figure.Figure", rec: Mapping[str, Any], dpi: int = 110) -> bytes:
    """PNG bytes of ``fig`` with the provenance record in its metadata (tEXt ``Description``).

    The PNG is byte-stable for equal inputs: matplotlib writes no timestamp in PNG files.
    """
    buf = io.BytesIO()
    fig.savefig(
        buf,
        format="png",
        dpi=dpi,
        bbox_inches="tight",
        metadata={"Software": f"handgrasp {rec.get('version')}", "Description": json.dumps(dict(rec), sort_keys=True)},
    )
    return buf.getvalue()


def show_figure(
    fig: "matplotlib.figure.Figure",
    *,
    notebook: str,
    params: Mapping[str, Any],
    seed: int | None = None,
    caption: str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """Stamp, display and close ``fig`` in a notebook; return its provenance record.

    The figure is shown as a PNG whose metadata carries the record, followed by a
    small Markdown line with the caption and the same stamp, so a reader of the
    book sees which notebook, parameters and seed made it.
    """
    if isinstance(params, config.Scenario):  # hash only what this page uses
        params = params.subset(config.NOTEBOOKS.get(notebook, tuple(params)))
    rec = record(params, seed=seed, notebook=notebook, **extra)
    stamp_figure(fig, rec)
    png = figure_png(fig, rec)
    plt.close(fig)
    display(Image(data=png))
    text = f"<small>{caption + ' — ' if caption else ''}<code>{footer(rec)}</code></small>"
    display(Markdown(text))
    return rec


def format_number(value: Any) -> str:
    """Fixed formatting for pinned numbers: 6 significant digits, plain Python types."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return str(value)
    if isinstance(value, int):
        return str(value)
    v = float(value)
    if math.isnan(v):
        return "nan"
    return f"{v:.6g}"


def key_numbers(numbers: Mapping[str, Any]) -> None:
    """Print one ``name  value`` line per headline number (the cell nbval pins)."""
    width = max((len(k) for k in numbers), default=0)
    for name, value in numbers.items():
        print(f"{name:<{width}}  {format_number(value)}")


# ------------------------------------------------------------------ 3-D helpers

def equal_3d(ax, points, pad=0.08):
    """Equal scaling on all three axes around ``points`` (P, 3)."""
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = P.min(axis=0), P.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2 * (1 + pad)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))


def polytope(ax, vertices, color, alpha=0.18, offset=(0.0, 0.0, 0.0), edge_alpha=0.5):
    """Draw the convex hull of ``vertices`` (V, 3) as translucent triangles."""
    V = np.asarray(vertices, dtype=float) + np.asarray(offset, dtype=float)
    hull = ConvexHull(V)
    faces = Poly3DCollection(V[hull.simplices], facecolor=color, alpha=alpha,
                             edgecolor=matplotlib.colors.to_rgba(color, edge_alpha), linewidth=0.25)
    ax.add_collection3d(faces)
    return V
