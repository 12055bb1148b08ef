"""Figures of the robotic-finger chapters (IJRR Figs. 2, 3, 6 left, 7). Drawing only: no model code."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from scipy.spatial import ConvexHull

__all__ = ["plot_posture", "plot_procedure", "plot_gq_boxes", "plot_routing", "plot_routings", "paper_legend_handles"]

_FINGER_COLOURS = {"index": "tab:blue", "thumb": "tab:orange"}


def plot_posture(placements, ball_radius=None, joint_names=None, turn_deg=None):
    """The fingers around the ball (IJRR Fig. 2): a perspective view and two flat projections.

    Parameters
    ----------
    placements : dict finger -> (P, 3) array
        Base -> tip polylines in the object frame (m), e.g. from
        :func:`handgrasp.kinematics.grasp_placement`.
    ball_radius : float, optional
        m; ``None`` = the paper scenario's ``ball_radius``.
    turn_deg : dict finger -> float, optional
        Draw that finger's chain turned by this angle (deg) about the grasp axis Z through its
        contact. Drawing only: a turn about the grasp axis leaves both grasp metrics unchanged
        (book, Methods: invariances of the antipodal pinch), and it keeps two chains that lie in
        one plane from being drawn through each other.

    Returns
    -------
    matplotlib.figure.Figure
        Left: perspective. Middle: side view, the X-Z (flexion) plane, drawn flat so its ticks are
        readable; the chain farther from the viewer (larger Y) is drawn dashed behind the other.
        Right: front view (Y-Z plane), which separates the chains that cross in the side view.
    """
    if ball_radius is None:
        from ..config import PAPER

        ball_radius = float(PAPER["ball_radius"])
    fig = plt.figure(figsize=(12, 4.4))
    r = ball_radius * 1e3
    pts = {f: np.asarray(P, dtype=float) * 1e3 for f, P in placements.items()}
    for f, deg in (turn_deg or {}).items():
        a = np.deg2rad(float(deg))
        rot = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
        tip = pts[f][-1]
        pts[f] = (pts[f] - tip) @ rot.T + tip
    allp = np.vstack(list(pts.values()) + [np.array([[r, r, r], [-r, -r, -r]])])
    lo, hi = allp.min(axis=0) - 8.0, allp.max(axis=0) + 8.0

    ax = fig.add_subplot(1, 3, 1, projection="3d")
    u, v = np.mgrid[0:2 * np.pi:40j, 0:np.pi:20j]
    ax.plot_wireframe(r * np.cos(u) * np.sin(v), r * np.sin(u) * np.sin(v), r * np.cos(v), color="0.8",
                      linewidth=0.4)
    for finger, P in pts.items():
        c = _FINGER_COLOURS.get(finger, "k")
        ax.plot(P[:, 0], P[:, 1], P[:, 2], "-o", color=c, lw=3, ms=5, label=finger)
        ax.plot(*P[-1], "*", color="k", ms=10)
    half = float((hi - lo).max()) / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), (lo + hi) / 2):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("X (mm)", fontsize=8, labelpad=-2)
    ax.set_ylabel("Y (mm)", fontsize=8, labelpad=-2)
    ax.set_zlabel("Z (mm)", fontsize=8, labelpad=-2)
    ax.tick_params(labelsize=7, pad=0)
    ax.view_init(elev=18, azim=-62)
    ax.set_title("perspective", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)

    depth = {f: float(np.mean(P[:, 1])) for f, P in pts.items()}
    turned = {f: f", drawn turned {deg:g}° about Z" for f, deg in (turn_deg or {}).items()}
    far = max(depth, key=depth.get) if max(depth.values()) - min(depth.values()) > 1.0 else None
    for k, (a, b, title) in enumerate(((0, 2, "side view (seen from -Y): X-Z, the flexion plane"),
                                       (1, 2, "front view: Y-Z plane"))):
        ax = fig.add_subplot(1, 3, 2 + k)
        ax.add_patch(plt.Circle((0, 0), r, facecolor="0.93", edgecolor="0.55", lw=1))
        for finger, P in sorted(pts.items(), key=lambda kv: kv[0] != far):
            c = _FINGER_COLOURS.get(finger, "k")
            behind = k == 0 and finger == far
            ax.plot(P[:, a], P[:, b], "--o" if behind else "-o", color=c, lw=2.2 if behind else 3, ms=5,
                    mfc="white" if behind else c, zorder=2 if behind else 3,
                    label=f"{finger}{' (behind: larger Y)' if behind else ''}{turned.get(finger, '')}")
            ax.plot(P[-1, a], P[-1, b], "*", color="k", ms=10, zorder=4)
            ax.annotate("base", (P[0, a], P[0, b]), xytext=(4, 4), textcoords="offset points", fontsize=7,
                        color=c)
        ax.set_xlim(lo[a], hi[a])
        ax.set_ylim(lo[b], hi[b])
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'XYZ'[a]} (mm)", fontsize=8)
        ax.set_ylabel(f"{'XYZ'[b]} (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, color="0.9", lw=0.6)
        ax.set_title(title, fontsize=9)
        if k == 0:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=7.5, frameon=False)
    fig.tight_layout()
    return fig


def _matrix_panel(ax, M, title, colour="0.2", fontsize=10):
    M = np.asarray(M)
    n, m = M.shape
    ax.imshow(np.where(M == 0, 0.5, (M + 1) / 2.0) if np.issubdtype(M.dtype, np.integer) else M,
              cmap="coolwarm_r", vmin=0, vmax=1, alpha=0.35)
    for i in range(n):
        for j in range(m):
            ax.text(j, i, {1: "+1", -1: "−1", 0: "0", 2: "#"}.get(int(M[i, j]), str(M[i, j])),
                    ha="center", va="center", fontsize=fontsize)
    ax.set_xticks(range(m), [str(j + 1) for j in range(m)], fontsize=7)
    ax.set_yticks(range(n), [f"j{i + 1}" for i in range(n)], fontsize=7)
    ax.tick_params(length=0, pad=1)
    ax.set_title(title, fontsize=9.5, color=colour)


def plot_procedure(template, trace, forceset=None, *, max_rejected=4, finger="index"):
    """The IJRR Fig. 3 procedure on a real draw sequence, as a readable grid.

    Parameters
    ----------
    template : (N, m) 0/1 array
    trace : list of dict
        :func:`handgrasp.montecarlo.admissibility_trace` output (last entry admissible).
    forceset : ForceSet or None
        FFS of the accepted matrix; drawn with its MIV ball if given.

    Returns
    -------
    matplotlib.figure.Figure
        Matrices in rows of three (template, rejected draws, the admissible draw; columns are
        tendons, rows joints), the force set in a panel of its own on the right.
    """
    rejected = [t for t in trace if not t["admissible"]]
    shown = rejected[:max_rejected]
    panels = 2 + len(shown)
    ncols = 3
    nrows = int(np.ceil(panels / ncols))
    width = 3.3 * ncols + (4.2 if forceset is not None else 0.0)
    fig = plt.figure(figsize=(width, 2.9 * nrows + 0.4))
    grid = fig.add_gridspec(nrows, ncols + (2 if forceset is not None else 0))
    cells = [(i // ncols, i % ncols) for i in range(panels)]

    def _ax(k):
        r, c = cells[k]
        return fig.add_subplot(grid[r, c])

    _matrix_panel(_ax(0), np.where(np.asarray(template) == 1, 2, 0), "template (# = ±1 at random)")
    for k, t in enumerate(shown):
        why = ", ".join(t["failed"]).replace("positive_null_vector", "no x > 0 with Rx = 0").replace(
            "row_signs", "row signs")
        _matrix_panel(_ax(1 + k), t["signs"], f"draw {t['draw']}: rejected\n({why})", colour="tab:red")
    acc = trace[-1]
    extra = f"\n(+{len(rejected) - len(shown)} more rejected draws)" if len(rejected) > len(shown) else ""
    _matrix_panel(_ax(1 + len(shown)), acc["signs"], f"draw {acc['draw']}: admissible{extra}", colour="tab:green")
    if forceset is not None:
        ax = fig.add_subplot(grid[:, ncols:], projection="3d")
        V = np.asarray(forceset.vertices)
        hull = ConvexHull(V)
        ax.add_collection3d(Poly3DCollection(V[hull.simplices], alpha=0.25, facecolor="tab:green",
                                             edgecolor="0.4", linewidth=0.2))
        rad = forceset.miv
        u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
        ax.plot_wireframe(rad * np.cos(u) * np.sin(v), rad * np.sin(u) * np.sin(v), rad * np.cos(v),
                          color="k", linewidth=0.4)
        lim = np.abs(V).max()
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("palmar (N)", fontsize=8)
        ax.set_ylabel("lateral (N)", fontsize=8)
        ax.set_zlabel("proximal (N)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_title(f"{finger} FFS of the admissible draw\nMIV ball (black) radius {rad:.2f} N", fontsize=9.5)
    fig.tight_layout()
    return fig


def paper_box(ax, x, row, width, color="tab:purple"):
    """Draw one digitised paper box at ``x``: Q1-Q3 box, median, whiskers, whatever the row has."""
    q1, med, q3 = (float(row.get(k, np.nan)) for k in ("q1_N", "median_N", "q3_N"))
    lo, hi = float(row.get("whisker_low_N", np.nan)), float(row.get("whisker_high_N", np.nan))
    drawn = set()
    if np.isfinite(q1) and np.isfinite(q3):
        ax.add_patch(plt.Rectangle((x - width / 2, q1), width, q3 - q1, facecolor="none", edgecolor=color,
                                   lw=1.4, hatch="////", zorder=3))
        drawn.add("box")
    if np.isfinite(med):
        ax.plot([x - width / 2, x + width / 2], [med, med], color=color, lw=2.2, zorder=4)
        drawn.add("median")
    for a, b in ((lo, q1), (q3, hi)):
        if np.isfinite(a) and np.isfinite(b):
            ax.plot([x, x], [a, b], color=color, lw=1.0, zorder=3)
            drawn.add("whiskers")
    for w in (lo, hi):
        if np.isfinite(w):
            ax.plot([x - width / 4, x + width / 4], [w, w], color=color, lw=1.0, zorder=3)
    return drawn


def paper_legend_handles(drawn, color="tab:purple"):
    """Legend proxies that describe exactly the parts of the paper boxes that were drawn."""
    from matplotlib.lines import Line2D

    parts = [p for p in ("box", "median", "whiskers") if p in drawn]
    words = {"box": "Q1–Q3 box", "median": "median", "whiskers": "whiskers (range)"}
    label = "paper, digitised Fig. 6: " + ", ".join(words[p] for p in parts)
    if "box" in drawn:
        return [Patch(facecolor="none", edgecolor=color, hatch="////", label=label)]
    return [Line2D([], [], color=color, lw=2, label=label)]


def plot_gq_boxes(gq_by_class, *, human_gq=None, intuitive_gq=None, paper=None, paper_human_gq=None,
                  paper_intuitive_gq=None, seed_medians=None):
    """Box plots of hand grasp quality per design class, ours beside the paper's (IJRR Fig. 6, left part).

    Parameters
    ----------
    gq_by_class : dict class -> (n,) array (N)
    human_gq, intuitive_gq : float or None
        Our reference lines (N).
    paper : pandas.DataFrame or None
        The paper's digitised boxes (:func:`handgrasp.published.fig6`), drawn hatched beside ours.
    paper_human_gq, paper_intuitive_gq : float or None
        The paper's human GQ and intuitive-2N line (N), drawn dotted.
    seed_medians : dict class -> sequence of float, optional
        The median of the same class in the study rerun with each other root seed (the seed band),
        drawn as small dots on our box.

    Returns
    -------
    matplotlib.figure.Figure
        The legend sits below the axes, so it covers no line.
    """
    classes = list(gq_by_class)
    fig, ax = plt.subplots(figsize=(8.4, 5.4))
    pos = np.arange(len(classes)) * 1.0
    ax.boxplot([np.asarray(gq_by_class[c]) for c in classes], positions=pos - 0.2, widths=0.32,
               whis=(0, 100), patch_artist=True, boxprops=dict(facecolor="tab:blue", alpha=0.5),
               medianprops=dict(color="k", lw=1.6), showfliers=False)
    handles = [Patch(facecolor="tab:blue", alpha=0.5, edgecolor="k",
                     label="this reproduction: Q1–Q3 box, median, whiskers = min–max")]
    drawn: set = set()
    if paper is not None:
        for p, c in zip(pos, classes):
            row = paper[paper["class"] == c]
            if not row.empty:
                drawn |= paper_box(ax, p + 0.2, row.iloc[0].to_dict(), 0.32)
        if drawn:
            handles += paper_legend_handles(drawn)
    if seed_medians:
        from matplotlib.lines import Line2D

        for p, c in zip(pos, classes):
            vals = np.asarray(seed_medians.get(c, []), float)
            if len(vals):
                ax.plot(np.full(len(vals), p - 0.2), vals, "o", ms=3.5, mfc="white", mec="k", mew=0.8, zorder=5)
        n = max((len(v) for v in seed_medians.values()), default=0)
        handles.append(Line2D([], [], ls="", marker="o", ms=4, mfc="white", mec="k",
                              label=f"our median with each of {n} other root seeds"))
    from matplotlib.lines import Line2D

    if human_gq is not None:
        ax.axhline(human_gq, ls="--", color="k", lw=1.2)
        handles.append(Line2D([], [], ls="--", color="k", label=f"human hand, ours ({human_gq:.1f} N)"))
    if paper_human_gq is not None:
        ax.axhline(paper_human_gq, ls=":", color="k", lw=1.2)
        handles.append(Line2D([], [], ls=":", color="k", label=f"human hand, paper ({paper_human_gq:.1f} N)"))
    if intuitive_gq is not None:
        ax.axhline(intuitive_gq, color="tab:red", lw=1.5)
        handles.append(Line2D([], [], color="tab:red", label=f"intuitive 2N design, ours ({intuitive_gq:.2f} N)"))
    if paper_intuitive_gq is not None:
        ax.axhline(paper_intuitive_gq, color="tab:red", lw=1.2, ls=":")
        handles.append(Line2D([], [], color="tab:red", ls=":",
                              label=f"intuitive 2N design, paper ({paper_intuitive_gq:.2f} N)"))
    ax.set_xticks(pos, classes)
    ax.set_xlabel("design class (tendons per finger)")
    ax.set_ylabel("grasp quality (N)")
    top = max([float(np.max(v)) for v in gq_by_class.values()] + [human_gq or 0, paper_human_gq or 0])
    if paper is not None and "whisker_high_N" in paper:
        top = max(top, float(np.nanmax(paper["whisker_high_N"].to_numpy(float))))
    ax.set_ylim(0, top * 1.08)
    ax.legend(handles=handles, fontsize=12, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2,
              frameon=False)
    fig.tight_layout()
    return fig


def plot_routing(ax, signs, joint_kinds, joint_names, title=""):
    """Draw one finger's tendon routing: which side of each joint each tendon crosses.

    Joints are pulleys (circles; ab-ad joints drawn as squares) along the finger; the flexion /
    abduction side (+1) is drawn below the joint axis (palmar), the extension / adduction side (-1)
    above. Each tendon runs from the left (proximal, actuator side) to the last joint it crosses.
    """
    S = np.asarray(signs)
    n, m = S.shape
    xs = np.arange(n) * 1.0
    for i in range(n):
        if joint_kinds[i] == "ab":
            ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
                (xs[i] - 0.28, -0.28), 0.56, 0.56, fill=False, lw=1.5, ec="0.3"))
        else:
            ax.add_patch(__import__("matplotlib.patches", fromlist=["Circle"]).Circle(
                (xs[i], 0), 0.28, fill=False, lw=1.5, ec="0.3"))
        ax.text(xs[i], 0.95, joint_names[i], ha="center", fontsize=7)
    ax.plot([xs[0] - 0.7, xs[-1] + 0.6], [0, 0], color="0.85", lw=6, zorder=0)
    cmap = __import__("matplotlib").colormaps["tab10"]
    for j in range(m):
        crossed = np.flatnonzero(S[:, j])
        last = crossed.max()
        off = 0.06 * (j - (m - 1) / 2)
        ys = [-(0.3 + 0.045 * j) if S[i, j] > 0 else (0.3 + 0.045 * j) for i in range(last + 1)]
        px = [xs[0] - 0.7] + [xs[i] + off for i in range(last + 1)] + [xs[last] + 0.35]
        py = [ys[0]] + ys + [0.0]
        ax.plot(px, py, "-", color=cmap(j % 10), lw=1.4)
        ax.plot(px[-1], py[-1], "o", color=cmap(j % 10), ms=3)
    ax.text(xs[0] - 0.75, -0.75, "flexion / abduction side (+1)", fontsize=6, color="0.4")
    ax.text(xs[0] - 0.75, 0.62, "extension / adduction side (−1)", fontsize=6, color="0.4")
    ax.set_xlim(xs[0] - 0.9, xs[-1] + 0.7)
    ax.set_ylim(-0.9, 1.15)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=9)


def plot_routings(items, joint_kinds, joint_names, ncols=1):
    """Several routings: ``items`` = list of (signs, title), in a grid of ``ncols`` columns."""
    nrows = int(np.ceil(len(items) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 2.4 * nrows), squeeze=False)
    flat = axes.ravel()
    for ax, (signs, title) in zip(flat, items):
        plot_routing(ax, signs, joint_kinds, joint_names, title)
    for ax in flat[len(items):]:
        ax.axis("off")
    fig.tight_layout()
    return fig
