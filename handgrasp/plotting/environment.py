"""The environment page's figure: wall time per step of the last build."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import matplotlib.pyplot as plt

from ..book.environment import build_times_table

__all__ = ["build_times_figure"]


def build_times_figure(info: Mapping[str, Any]) -> plt.Figure:
    """Horizontal bar chart of the wall seconds per build step (matplotlib Figure).

    Steps without a record give an empty chart with a note, never an error, so the
    environment page can be run by hand before any build.
    """
    table = build_times_table(info)
    steps = [s for s, v in zip(table.index, table["seconds"]) if v is not None]
    secs = [float(v) for v in table["seconds"] if v is not None]
    fig, ax = plt.subplots(figsize=(6.4, 0.45 * max(len(steps), 2) + 1.2))
    if steps:
        ax.barh(steps[::-1], secs[::-1], color="#4c72b0")
        for y, v in enumerate(secs[::-1]):
            ax.text(v, y, f" {v:.1f} s", va="center", fontsize=8)
        ax.set_xlim(0, max(secs) * 1.25 if max(secs) > 0 else 1)
    else:
        note = "no earlier step in this build" if info else "no build record yet: run `handgrasp build`"
        ax.text(0.5, 0.5, note, ha="center", va="center", transform=ax.transAxes)
        ax.set_yticks([])
    ax.set_xlabel("wall time (s)")
    ax.set_title(f"handgrasp build ({info.get('scenario', 'no build')}): time per step", fontsize=10)
    fig.tight_layout()
    return fig


