"""Interactive 3-D views of feasible force sets (plotly), for the book, offline.

Drawing only: the vertices come in as arguments. :func:`force_sets_3d` builds a plotly figure with
one 3-D scene per hand (index and thumb force sets as translucent hulls, all scenes to one scale);
:func:`show_interactive` displays it in a notebook as an HTML fragment **without** plotly.js: the
book's extension (``book/_ext/handgrasp_book.py``) loads the single copy of plotly.js served from
the book's own ``_static/plotly/`` on every page that has such a view (marked by the class
``hg-plotly``). Nothing comes from a CDN, so the view works without network. The static PNG
figure of the same sets stays on the page for print.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

from .. import config
from ..provenance import record
from .common import alt_text, provenance_line
from .human import INDEX_COLOR, THUMB_COLOR

__all__ = ["force_sets_3d", "show_interactive", "PLOTLY_CLASS"]

#: Class of the element wrapping every interactive view (the extension looks for it).
PLOTLY_CLASS = "hg-plotly"
_COLORS = {"index": INDEX_COLOR, "thumb": THUMB_COLOR}
_HEX = {"tab:blue": "#1f77b4", "tab:orange": "#ff7f0e"}


def _mesh(vertices: np.ndarray, name: str, color: str, scene: str, legend: bool):
    import plotly.graph_objects as go

    V = np.asarray(vertices, dtype=float)
    hull = ConvexHull(V)
    i, j, k = hull.simplices.T
    return go.Mesh3d(x=V[:, 0], y=V[:, 1], z=V[:, 2], i=i, j=j, k=k, color=_HEX.get(color, color), opacity=0.35,
                     flatshading=True, name=name, legendgroup=name, showlegend=legend, scene=scene,
                     hovertemplate=f"{name}<br>palmar %{{x:.1f}} N<br>ulnar %{{y:.1f}} N<br>"
                                   f"proximal %{{z:.1f}} N<extra></extra>")


def force_sets_3d(sets: Sequence[Mapping[str, np.ndarray]], titles: Sequence[str], *, height: int = 520):
    """Plotly figure: each hand's index and thumb FFS (N, digit frames) in its own rotatable scene.

    Parameters
    ----------
    sets : sequence of mappings ``{"index": (V, 3), "thumb": (V', 3)}``
        FFS vertices (N) in each digit's frame (x palmar, y ulnar, z proximal).
    titles : sequence of str
        One title per hand (e.g. ``"Human (GQ 23.0 N)"``).
    height : int
        Figure height in pixels.

    Returns
    -------
    plotly.graph_objects.Figure
        All scenes share one axis range, so the sizes of the sets compare directly; rotating one
        scene leaves the others as they are.
    """
    import plotly.graph_objects as go

    n = len(sets)
    allv = np.vstack([np.asarray(s[f], float) for s in sets for f in ("index", "thumb")])
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2 * 1.05
    fig = go.Figure()
    width = 1.0 / n
    layout: dict[str, Any] = {}
    for j, (s, title) in enumerate(zip(sets, titles)):
        scene = "scene" if j == 0 else f"scene{j + 1}"
        for f in ("index", "thumb"):
            fig.add_trace(_mesh(s[f], f"{f} FFS", _COLORS[f], scene, legend=(j == 0)))
        axes = {ax: dict(range=[c - half, c + half], title=dict(text=label, font=dict(size=11)))
                for ax, c, label in zip(("xaxis", "yaxis", "zaxis"), centre,
                                        ("palmar x (N)", "ulnar y (N)", "proximal z (N)"))}
        layout[scene] = dict(domain=dict(x=[j * width, (j + 1) * width], y=[0, 0.9]), aspectmode="cube",
                             camera=dict(eye=dict(x=1.9, y=-1.9, z=1.15)), **axes)
        # one short line per part ("Result #1 (ours)" / "GQ 26.8 N"): side by side on a 400 px phone
        # each scene is about 190 px wide, and one long line ran into its neighbour's title
        fig.add_annotation(text="<br>".join(p.strip() for p in title.split(":")), x=(j + 0.5) * width, y=1.0,
                           xref="paper", yref="paper", xanchor="center", yanchor="bottom", showarrow=False,
                           font=dict(size=12))
    fig.update_layout(height=height, margin=dict(l=10, r=10, t=52, b=10), legend=dict(orientation="h", x=0.5,
                      xanchor="center", y=0.02), paper_bgcolor="white", **layout)
    return fig


def show_interactive(fig: Any, *, notebook: str, params: Mapping[str, Any], seed: int | None = None,
                     caption: str | None = None, alt: str | None = None, computed_by: Sequence[Any] = (),
                     drawn_by: Any = None, index: int = 1, **extra: Any) -> dict[str, Any]:
    """Display a plotly figure in the book (no plotly.js inlined; see the module docstring).

    Parameters are those of :func:`handgrasp.plotting.show_figure`; ``index`` numbers the views of
    one notebook, so the element ids are stable from build to build.
    """
    from IPython.display import HTML, Markdown, display

    if isinstance(params, config.Scenario):
        params = params.subset(config.NOTEBOOKS.get(notebook, tuple(params)))
    rec = record(params, seed=seed, notebook=notebook, **extra)
    description = alt_text(caption, alt, notebook)
    div_id = re.sub(r"[^A-Za-z0-9_-]", "-", f"hg-plotly-{notebook}-{index}")
    body = fig.to_html(include_plotlyjs=False, full_html=False, div_id=div_id, default_height=f"{fig.layout.height}px",
                       config={"displaylogo": False, "responsive": True, "modeBarButtonsToRemove": ["sendDataToCloud"]})
    label = description.replace('"', "&quot;")
    display(HTML(f'<div class="{PLOTLY_CLASS}" role="figure" aria-label="{label}">{body}'
                 '<noscript>This interactive view needs JavaScript; the static figure above shows the same '
                 'sets.</noscript></div>'))
    display(Markdown(provenance_line(rec, notebook=notebook, caption=caption, computed_by=computed_by,
                                     drawn_by=drawn_by)))
    return rec
