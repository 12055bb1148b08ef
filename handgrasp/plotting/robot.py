"""Figures of the robotic-finger chapters (IJRR Figs. 2, 3, 6 left, 7). Drawing only: no model code."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from scipy.spatial import ConvexHull

__all__ = ["plot_posture", "plot_procedure", "plot_gq_boxes", "plot_routing", "plot_routings"]

_FINGER_COLOURS = {"index": "tab:blue", "thumb": "tab:orange"}


def plot_posture(placements, ball_radius=0.03, joint_names=None):
    """3-D line drawing of the fingers around the ball (IJRR Fig. 2).

    Parameters
    ----------
    placements : dict finger -> (P, 3) array
        Base -> tip polylines in the object frame (m), e.g. from
        :func:`handgrasp.kinematics.grasp_placement`.
    ball_radius : float
        m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = plt.figure(figsize=(9, 4.2))
    views = [(20, -60, "perspective"), (0, -90, "side view (flexion plane)")]
    u, v = np.mgrid[0:2 * np.pi:40j, 0:np.pi:20j]
    for k, (elev, azim, title) in enumerate(views):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        r = ball_radius * 1e3
        ax.plot_wireframe(r * np.cos(u) * np.sin(v), r * np.sin(u) * np.sin(v), r * np.cos(v),
                          color="0.8", linewidth=0.4)
        for finger, P in placements.items():
            P = np.asarray(P) * 1e3
            c = _FINGER_COLOURS.get(finger, "k")
            ax.plot(P[:, 0], P[:, 1], P[:, 2], "-o", color=c, lw=3, ms=5, label=finger)
            ax.plot(*P[-1], "*", color="k", ms=10)
        ax.set_xlabel("X (mm)")
        ax.set_ylabel("Y (mm)")
        ax.set_zlabel("Z (mm)")
        lim = max(80.0, np.abs(np.vstack(list(placements.values()))).max() * 1e3)
        ax.set_xlim(-lim / 2, lim)
        ax.set_ylim(-lim * 0.75, lim * 0.75)
        ax.set_zlim(-lim * 0.75, lim * 0.75)
        try:
            ax.set_box_aspect((1.5, 1.5, 1.5))
        except AttributeError:  # pragma: no cover
            pass
        ax.view_init(elev=elev, azim=azim)
        ax.set_title(title, fontsize=9)
        if k == 0:
            ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def _matrix_panel(ax, M, title, colour="0.2"):
    M = np.asarray(M)
    n, m = M.shape
    ax.imshow(np.where(M == 0, 0.5, (M + 1) / 2.0) if np.issubdtype(M.dtype, np.integer) else M,
              cmap="coolwarm_r", vmin=0, vmax=1, alpha=0.35)
    for i in range(n):
        for j in range(m):
            ax.text(j, i, {1: "+1", -1: "−1", 0: "0", 2: "#"}.get(int(M[i, j]), str(M[i, j])),
                    ha="center", va="center", fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=8, color=colour)


def plot_procedure(template, trace, forceset=None, *, max_rejected=4, finger="index"):
    """The IJRR Fig. 3 procedure on a real draw sequence.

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
    """
    rejected = [t for t in trace if not t["admissible"]]
    shown = rejected[:max_rejected]
    ncol = 2 + len(shown) + (1 if forceset is not None else 0)
    fig = plt.figure(figsize=(2.3 * ncol, 3.0))
    ax = fig.add_subplot(1, ncol, 1)
    _matrix_panel(ax, np.where(np.asarray(template) == 1, 2, 0), "template\n(# = ±1 at random)")
    for k, t in enumerate(shown):
        ax = fig.add_subplot(1, ncol, 2 + k)
        why = ", ".join(t["failed"]).replace("positive_null_vector", "no x>0, Rx=0").replace("row_signs", "row signs")
        _matrix_panel(ax, t["signs"], f"draw {t['draw']}: rejected\n({why})", colour="tab:red")
    acc = trace[-1]
    ax = fig.add_subplot(1, ncol, 2 + len(shown))
    extra = f" (+{len(rejected) - len(shown)} more rejected)" if len(rejected) > len(shown) else ""
    _matrix_panel(ax, acc["signs"], f"draw {acc['draw']}: admissible{extra}", colour="tab:green")
    if forceset is not None:
        ax = fig.add_subplot(1, ncol, ncol, projection="3d")
        V = np.asarray(forceset.vertices)
        hull = ConvexHull(V)
        ax.add_collection3d(Poly3DCollection(V[hull.simplices], alpha=0.25, facecolor="tab:green",
                                             edgecolor="0.4", linewidth=0.2))
        r = forceset.miv
        u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
        ax.plot_wireframe(r * np.cos(u) * np.sin(v), r * np.sin(u) * np.sin(v), r * np.cos(v),
                          color="k", linewidth=0.3)
        lim = np.abs(V).max()
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
        ax.set_xlabel("palmar (N)", fontsize=7)
        ax.set_ylabel("lateral (N)", fontsize=7)
        ax.set_zlabel("proximal (N)", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_title(f"{finger} FFS, MIV = {r:.2f} N", fontsize=8)
    fig.tight_layout()
    return fig


def plot_gq_boxes(gq_by_class, *, human_gq=None, intuitive_gq=None, paper=None):
    """Box plots of hand grasp quality per design class (IJRR Fig. 6, left part).

    Parameters
    ----------
    gq_by_class : dict class -> (n,) array (N)
    human_gq, intuitive_gq : float or None
        Horizontal reference lines (N).
    paper : pandas.DataFrame or None
        The paper's digitised boxes (``data/paper_fig6.csv``); drawn as grey boxes beside ours.

    Returns
    -------
    matplotlib.figure.Figure
    """
    classes = list(gq_by_class)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    pos = np.arange(len(classes)) * 1.0
    ax.boxplot([np.asarray(gq_by_class[c]) for c in classes], positions=pos - 0.18, widths=0.3,
               whis=(0, 100), patch_artist=True, boxprops=dict(facecolor="tab:blue", alpha=0.5),
               medianprops=dict(color="k"))
    if paper is not None:
        for p, c in zip(pos, classes):
            row = paper[paper["class"] == c]
            if row.empty:
                continue
            r = row.iloc[0]
            stats = [{"whislo": r["whisker_low_N"], "q1": r["q1_N"], "med": r["median_N"], "q3": r["q3_N"],
                      "whishi": r["whisker_high_N"], "label": c}]
            ax.bxp(stats, positions=[p + 0.18], widths=0.3, showfliers=False, patch_artist=True,
                   boxprops=dict(facecolor="0.75"), medianprops=dict(color="k"))
    if human_gq is not None:
        ax.axhline(human_gq, ls="--", color="k", lw=1.2, label=f"human hand ({human_gq:.1f} N)")
    if intuitive_gq is not None:
        ax.axhline(intuitive_gq, color="tab:red", lw=1.5, label=f"intuitive 2N design ({intuitive_gq:.2f} N)")
    ax.set_xticks(pos, classes)
    ax.set_xlabel("design class (tendons)")
    ax.set_ylabel("grasp quality (N)")
    ax.set_ylim(0, None)
    handles, labels = ax.get_legend_handles_labels()

    handles += [Patch(facecolor="tab:blue", alpha=0.5), Patch(facecolor="0.75")]
    labels += ["this reproduction (whiskers = min-max)", "paper Fig. 6 (digitised)"]
    ax.legend(handles, labels, fontsize=8, loc="upper right")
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


def plot_routings(items, joint_kinds, joint_names):
    """Several routings stacked: ``items`` = list of (signs, title)."""
    fig, axes = plt.subplots(len(items), 1, figsize=(6.5, 2.4 * len(items)))
    for ax, (signs, title) in zip(np.atleast_1d(axes), items):
        plot_routing(ax, signs, joint_kinds, joint_names, title)
    fig.tight_layout()
    return fig
