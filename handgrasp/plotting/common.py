"""Shared plotting helpers: provenance stamps, display in notebooks, key-number prints."""

from __future__ import annotations

import ast
import io
import json
import math
import os
import re
import sys
import types
from typing import Any, Mapping, Sequence

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from scipy.spatial import ConvexHull

from .. import config
from ..paths import BOOK_DIR, NOTEBOOKS_DIR
from ..provenance import footer, record

__all__ = ["stamp_figure", "figure_png", "show_figure", "provenance_line", "notebook_link", "alt_text",
           "cell_library_calls", "key_numbers", "format_number", "equal_3d", "polytope", "legible_legends",
           "LEGEND_PT_PER_IN"]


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


def _dotted(obj: Any) -> str:
    """``module.qualname`` of a function (or the string itself), for the provenance line."""
    if isinstance(obj, str):
        return obj
    mod, name = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if not mod or not name:
        raise TypeError(f"computed_by/drawn_by: {obj!r} is neither a function nor a dotted name")
    # the public name: the shortest package that re-exports it (handgrasp.study.load_stage, not .runner)
    parts = mod.split(".")
    for k in range(1, len(parts)):
        pkg = sys.modules.get(".".join(parts[:k]))
        if pkg is not None and "." not in name and getattr(pkg, name, None) is obj:
            return f"{pkg.__name__}.{name}"
    return f"{mod}.{name}"


def notebook_link(notebook: str) -> str:
    """MyST ``{download}`` role to ``notebooks/<notebook>.ipynb``, relative to its executed copy in book/figures/."""
    target = os.path.relpath(NOTEBOOKS_DIR / f"{notebook}.ipynb", BOOK_DIR / "figures").replace(os.sep, "/")
    return f"{{download}}`notebooks/{notebook}.ipynb <{target}>`"


#: Helpers that display or validate, never compute: not named in a figure's provenance line.
_NOT_NAMED = ("handgrasp.plotting.show_figure", "handgrasp.plotting.common.", "handgrasp.plotting.key_numbers",
              "handgrasp.plotting.interactive.show_interactive", "handgrasp.config.notebook", "handgrasp.book.")


def _dotted_call(node: ast.AST) -> list[str] | None:
    parts: list[str] = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    parts.append(node.id)
    return parts[::-1]


def _library_calls(source: str | None = None, namespace: Mapping[str, Any] | None = None) -> dict[str, str]:
    """``{canonical name: name as written}`` of the ``handgrasp`` functions a cell calls (see below)."""
    if source is None or namespace is None:
        try:
            from IPython import get_ipython

            ip = get_ipython()
            namespace = ip.user_ns if namespace is None else namespace
            source = namespace["_ih"][-1] if source is None else source
        except (AttributeError, ImportError, KeyError, IndexError, TypeError):
            return {}
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return {}
    out: dict[str, str] = {}
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        chain = _dotted_call(node.func)
        if not chain or chain[0] not in namespace:
            continue
        obj = namespace[chain[0]]
        base = getattr(obj, "__name__", None) if isinstance(obj, types.ModuleType) else None
        if base is None:
            mod = getattr(obj, "__module__", "") or ""
            base = f"{mod}.{getattr(obj, '__qualname__', chain[0])}" if callable(obj) else None
        for attr in chain[1:]:
            obj = getattr(obj, attr, None)
        if base is None or obj is None or not callable(obj) or not base.startswith("handgrasp"):
            continue
        name = ".".join([base, *chain[1:]])
        if name.startswith(_NOT_NAMED):
            continue
        try:
            canonical = _dotted(obj)
        except TypeError:
            canonical = name
        out.setdefault(canonical, name)
    return out


def cell_library_calls(source: str | None = None, namespace: Mapping[str, Any] | None = None) -> list[str]:
    """The ``handgrasp`` functions a notebook cell calls, as written (``handgrasp.human.index_basis``).

    Parameters
    ----------
    source, namespace : optional
        Cell source and the names it sees; default: the cell IPython is running now (``_ih[-1]``)
        and the user namespace. Outside IPython, ``[]``.

    Returns
    -------
    list of str
        Computing functions first, then plotting functions, each sorted; a function called under
        two names (``study.load_stage`` and ``study.runner.load_stage``) once.
    """
    names = list(_library_calls(source, namespace).values())
    return sorted(set(names), key=lambda n: (n.startswith("handgrasp.plotting."), n))


def provenance_line(rec: Mapping[str, Any], *, notebook: str, caption: str | None = None,
                    computed_by: Sequence[Any] = (), drawn_by: Any = None) -> str:
    """The Markdown shown under a figure: caption, stamp, the notebook (a download) and the library functions.

    The line is rendered by MyST (``nb_render_markdown_format: myst`` in ``book/_config.yml``), so the
    notebook link is a Sphinx download: the source notebook is copied into the built book. Besides
    the functions given, the ``handgrasp`` functions the current cell calls are named
    (:func:`cell_library_calls`): plotting functions as "drawn with", the others as "computed by".
    """
    found = _library_calls()  # canonical name -> name as written in the cell
    given = [_dotted(f) for f in computed_by]
    named = [found.get(c, c) for c in given]
    named += [n for c, n in sorted(found.items(), key=lambda kv: kv[1])
              if not n.startswith("handgrasp.plotting.") and c not in given and n not in named]
    drawers = [found.get(_dotted(drawn_by), _dotted(drawn_by))] if drawn_by is not None else []
    drawers += [n for _, n in sorted(found.items(), key=lambda kv: kv[1])
                if n.startswith("handgrasp.plotting.") and n not in drawers]
    parts = [f"drawn by {notebook_link(notebook)}"]
    if drawers:
        parts[0] += " with " + ", ".join(f"`{n}`" for n in drawers)
    if named:
        parts.append("computed by " + ", ".join(f"`{n}`" for n in named))
    head = f"{caption} — " if caption else ""
    return (f'<small class="hg-provenance">{head}<code>{footer(rec)}</code><br/>'
            f"{'; '.join(parts)}.</small>")


def alt_text(caption: str | None, alt: str | None, notebook: str) -> str:
    """A figure's alt text: ``alt`` if given, else its caption without Markdown; never a file name."""
    text = alt or caption or ""
    text = re.sub(r"[`*_]", "", text)
    text = re.sub(r"\s+", " ", text).strip()
    if len(text.split()) < 4:
        raise ValueError(f"notebook {notebook}: a figure needs a descriptive caption or alt text, got {text!r}")
    return text


def show_figure(
    fig: "matplotlib.figure.Figure",
    *,
    notebook: str,
    params: Mapping[str, Any],
    seed: int | None = None,
    caption: str | None = None,
    alt: str | None = None,
    computed_by: Sequence[Any] = (),
    drawn_by: Any = None,
    glue_as: str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """Stamp, display and close ``fig`` in a notebook; return its provenance record.

    The figure is shown as a PNG whose metadata carries the record (and, in the output's
    metadata, its alt text), followed by a small line with the caption, the same stamp, a link
    to the notebook that drew it and the library functions that computed and drew it, so a
    reader of the book can go from the figure to the code.

    Parameters
    ----------
    fig : matplotlib Figure
    notebook : str
        The notebook's name (``notebooks/<notebook>.ipynb``).
    params : mapping or Scenario
        The validated parameters (hashed into the stamp).
    seed : int, optional
        Root seed of the figure's random streams.
    caption : str, optional
        Caption printed under the figure.
    alt : str, optional
        Alt text of the image (default: the caption); must describe the figure (four words at least).
    computed_by : sequence of functions or dotted names
        The library functions whose results the figure shows.
    drawn_by : function or dotted name, optional
        The plotting function that drew it.
    glue_as : str, optional
        Also glue the same stamped PNG under this key (``myst_nb.glue``, not displayed), so another
        page of the book can show it.
    **extra
        Further provenance fields (``stage=...``, ``stage_key=...``).
    """
    if isinstance(params, config.Scenario):  # hash only what this page uses
        params = params.subset(config.NOTEBOOKS.get(notebook, tuple(params)))
    rec = record(params, seed=seed, notebook=notebook, **extra)
    description = alt_text(caption, alt, notebook)
    legible_legends(fig)
    stamp_figure(fig, rec)
    png = figure_png(fig, rec)
    # the smallest legend type and the figure's width: the browser check computes from them how large
    # the legend reads once the figure is shrunk to a phone's width
    sizes = [t.get_fontsize() for leg in [*fig.legends, *(a.get_legend() for a in fig.axes)] if leg is not None
             for t in leg.get_texts()]
    meta = {"alt": description, "width_in": round(float(fig.get_figwidth()), 3)}
    if sizes:
        meta["legend_pt"] = float(min(sizes))
    plt.close(fig)
    # IPython only here: the figure functions themselves (``handgrasp evaluate --figures``) run
    # without the book's tools
    from IPython.display import Image, Markdown, display

    display(Image(data=png, metadata=meta))
    if glue_as:
        from myst_nb import glue

        glue(glue_as, Image(data=png, metadata=meta), display=False)
    display(Markdown(provenance_line(rec, notebook=notebook, caption=caption, computed_by=computed_by,
                                     drawn_by=drawn_by)))
    return rec


#: Legend type per inch of figure width: a figure shrunk to a phone's 353 px column shows its legend
#: at ``pt_per_in * 353 / 72`` px, so 1.25 keeps it at about 6 px (and 13 px in a 784 px laptop column).
LEGEND_PT_PER_IN = 1.25


def legible_legends(fig: "matplotlib.figure.Figure", pt_per_in: float = LEGEND_PT_PER_IN) -> float:
    """Raise every legend's type to at least ``pt_per_in`` × the figure's width (in); return that size."""
    least = pt_per_in * float(fig.get_figwidth())
    for leg in [*fig.legends, *(a.get_legend() for a in fig.axes)]:
        if leg is None:
            continue
        for t in leg.get_texts():
            if t.get_fontsize() < least:
                t.set_fontsize(least)
        if leg.get_title().get_text() and leg.get_title().get_fontsize() < least:
            leg.get_title().set_fontsize(least)
    return least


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
