"""Figures of the optimisation chapter: IJRR Figs. 4, 5, 6, 8 and 9.

Drawing only: every number comes in as an argument, read from the study's results
(:func:`handgrasp.study.load_stage`) or computed by the library (:mod:`handgrasp.mcmc`,
:mod:`handgrasp.structure`). Recolouring a figure never reruns the study.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG by show_figure

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .common import equal_3d, polytope  # noqa: E402
from .human import INDEX_COLOR, THUMB_COLOR  # noqa: E402

__all__ = [
    "joint_centre_figure",
    "tension_mcmc_figure",
    "grasp_quality_boxes_figure",
    "convergence_figure",
    "progress_figure",
    "routing_figure",
    "tensions_figure",
    "force_sets_figure",
]

CLASS_ORDER = ("N+1", "N+2", "N+3", "2N")

HUMAN_COLOR = "k"
INTUITIVE_COLOR = "tab:red"


# ------------------------------------------------------------------------------ Fig. 4

def joint_centre_figure(diameter_mm: float, centres: Sequence[float], arms_mm: Sequence[tuple[float, float]],
                        *, joint: str = "joint", n_flexors: int = 2, n_extensors: int = 1):
    """IJRR Fig. 4: a joint's centre of rotation moved inside the joint circle.

    Parameters
    ----------
    diameter_mm : float
        Joint diameter D (mm).
    centres : sequence of float
        Normalised centres u, one panel each (e.g. ``[0, 0.4]``: before and after).
    arms_mm : sequence of (float, float)
        ``(r+, r−)`` (mm) for each centre, from :func:`handgrasp.structure.moment_arms`
        (flexion side above, extension side below).
    joint : str
        Name for the title.
    n_flexors, n_extensors : int
        Tendons drawn on each side (all tendons of one side share one moment arm).
    """
    fig, axes = plt.subplots(1, len(centres), figsize=(4.2 * len(centres), 4.2), squeeze=False)
    R = diameter_mm / 2.0
    for ax, u, (rp, rm) in zip(axes[0], centres, arms_mm):
        t = np.linspace(0, 2 * np.pi, 200)
        ax.fill(R * np.cos(t), R * np.sin(t), color="0.92", zorder=0)
        ax.plot(R * np.cos(t), R * np.sin(t), color="0.4", lw=1)
        # the centre of rotation lies on the vertical diameter: r+ above it, r− below it
        c = (0.0, R - rp)
        ax.plot(*c, "o", color="k", ms=6, zorder=5)
        ax.plot([0, 0], [-R, R], color="0.6", lw=0.8, ls=":")
        for k in range(n_flexors):
            y = R + 0.05 * R * k
            ax.plot([-1.6 * R, 1.6 * R], [y, y], color="tab:blue", lw=2)
        for k in range(n_extensors):
            y = -R - 0.05 * R * k
            ax.plot([-1.6 * R, 1.6 * R], [y, y], color="tab:green", lw=2)
        ax.annotate("", xy=(0.35 * R, R), xytext=(0.35 * R, c[1]),
                    arrowprops=dict(arrowstyle="<->", color="tab:blue"))
        ax.text(0.42 * R, (R + c[1]) / 2, f"r+ = {rp:.2f} mm", color="tab:blue", va="center", fontsize=9)
        ax.annotate("", xy=(-0.35 * R, -R), xytext=(-0.35 * R, c[1]),
                    arrowprops=dict(arrowstyle="<->", color="tab:green"))
        ax.text(-0.42 * R, (-R + c[1]) / 2, f"r− = {rm:.2f} mm", color="tab:green", va="center", ha="right",
                fontsize=9)
        ax.text(1.62 * R, R, "flexion side", fontsize=8, va="bottom", ha="right", color="tab:blue")
        ax.text(1.62 * R, -R, "extension side", fontsize=8, va="top", ha="right", color="tab:green")
        ax.set_title(f"{joint}: u = {u:+.2f}  (r+ + r− = D = {rp + rm:.2f} mm)", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-1.7 * R, 1.7 * R)
        ax.set_ylim(-1.35 * R, 1.35 * R)
        ax.set_xlabel("mm")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 5

def tension_mcmc_figure(states: np.ndarray, steps: np.ndarray, accepted: np.ndarray, total: float,
                        optimum: float | None = None):
    """IJRR Fig. 5: the tension MCMC on two tendons.

    Parameters
    ----------
    states : (n_iter + 1, 2) array
        Accepted state after each iteration (N).
    steps : (n_iter, 3, 2) array
        Raw perturbed point, reflected point, projected point per iteration (N).
    accepted : (n_iter + 1,) bool array
    total : float
        Tension sum S (N): the square is [0, S]², the line F1 + F2 = S.
    optimum : float, optional
        F1 of the objective's maximum on the line, marked.
    """
    fig, ax = plt.subplots(figsize=(6.2, 6.2))
    S = total
    ax.add_patch(plt.Rectangle((0, 0), S, S, fill=False, ec="0.3", lw=1.2))
    ax.plot([0, S], [S, 0], color="0.5", lw=1, label="F1 + F2 = S")
    for k in range(len(steps)):
        cur = states[k]
        raw, refl, proj = steps[k]
        ok = bool(accepted[k + 1])
        col = "tab:green" if ok else "tab:red"
        ax.plot([cur[0], raw[0]], [cur[1], raw[1]], color=col, lw=0.8, alpha=0.8)
        if not np.allclose(raw, refl):
            ax.plot([raw[0], refl[0]], [raw[1], refl[1]], color="tab:purple", lw=1.0, ls="--")
            ax.plot(*raw, "x", color="tab:purple", ms=6)
        ax.plot([refl[0], proj[0]], [refl[1], proj[1]], color="0.55", lw=0.6, ls=":")
        ax.plot(*proj, "o", ms=4, color=col, mfc=col if ok else "white")
    ax.plot(states[:, 0], states[:, 1], "-", color="k", lw=1.8, alpha=0.6, label="accepted path")
    ax.plot(*states[0], "s", color="k", ms=7, label="start")
    if optimum is not None:
        ax.plot(optimum, S - optimum, "*", color="gold", mec="k", ms=14, label="objective's maximum")
    handles = [plt.Line2D([], [], color="tab:green", marker="o", label="accepted proposal"),
               plt.Line2D([], [], color="tab:red", marker="o", mfc="white", label="rejected proposal"),
               plt.Line2D([], [], color="tab:purple", ls="--", marker="x", label="reflection into [0, S]²"),
               plt.Line2D([], [], color="0.55", ls=":", label="projection onto the sum line")]
    h0, _ = ax.get_legend_handles_labels()
    ax.legend(handles=h0 + handles, fontsize=8, loc="upper right")
    ax.set_xlim(-0.25 * S, 1.1 * S)
    ax.set_ylim(-0.25 * S, 1.1 * S)
    ax.set_aspect("equal")
    ax.set_xlabel("F1: flexor maximal tension (N)")
    ax.set_ylabel("F2: extensor maximal tension (N)")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 6

def grasp_quality_boxes_figure(mc: pd.DataFrame, step1: Sequence[float], step2: Sequence[float], *,
                               human_gq: float, intuitive_gq: float, paper_human_gq: float | None = 24.0,
                               paper_boxes: Mapping[str, Mapping[str, float]] | None = None):
    """IJRR Fig. 6: grasp quality of the random designs per class, then the two optimisation steps.

    Parameters
    ----------
    mc : DataFrame
        Monte Carlo designs with ``class`` and ``gq`` (N).
    step1, step2 : sequence of float
        GQ (N) of the optimised designs after step 1 and step 2 (in series).
    human_gq, intuitive_gq : float
        Our human and intuitive-2N grasp qualities (N), drawn as lines.
    paper_human_gq : float, optional
        The paper's human value, drawn as a faint line for comparison.
    paper_boxes : mapping, optional
        Digitised paper boxes ``{label: {"median": …, "q1": …, "q3": …}}`` drawn as grey ticks.
    """
    labels = [c for c in CLASS_ORDER if (mc["class"] == c).any()]
    data = [mc.loc[mc["class"] == c, "gq"].to_numpy(float) for c in labels]
    labels += ["step 1\n(centres)", "step 2\n(tensions)"]
    data += [np.asarray(step1, float), np.asarray(step2, float)]
    fig, ax = plt.subplots(figsize=(8.4, 4.8))
    bp = ax.boxplot(data, whis=(0, 100), widths=0.55, patch_artist=True)
    for k, box in enumerate(bp["boxes"]):
        box.set_facecolor("0.85" if k < len(data) - 2 else "tab:cyan")
    for k, d in enumerate(data):
        if len(d) <= 20:
            ax.plot(np.full(len(d), k + 1) + np.linspace(-0.12, 0.12, len(d)), d, ".", color="0.25", ms=4)
    ax.axhline(human_gq, color=HUMAN_COLOR, ls="--", lw=1.2, label=f"human (ours) {human_gq:.1f} N")
    if paper_human_gq is not None:
        ax.axhline(paper_human_gq, color=HUMAN_COLOR, ls=":", lw=0.8, alpha=0.6,
                   label=f"human (paper) {paper_human_gq:.1f} N")
    ax.axhline(intuitive_gq, color=INTUITIVE_COLOR, lw=1.2, label=f"intuitive 2N (ours) {intuitive_gq:.1f} N")
    if paper_boxes:
        for k, lab in enumerate(labels):
            key = lab.split("\n")[0]
            if key in paper_boxes:
                b = paper_boxes[key]
                for q in ("q1", "median", "q3"):
                    if q in b:
                        ax.plot([k + 1.32, k + 1.42], [b[q], b[q]], color="tab:purple", lw=2 if q == "median" else 1)
        ax.plot([], [], color="tab:purple", label="paper (digitised) Q1/median/Q3")
    ax.axvline(len(CLASS_ORDER) + 0.5, color="0.6", lw=0.8)
    ax.set_xticks(range(1, len(labels) + 1), labels)
    ax.set_ylabel("grasp quality (N)")
    ax.text(0.25 * len(CLASS_ORDER) + 0.1, ax.get_ylim()[1] * 0.97, "random designs (Monte Carlo)", fontsize=8,
            va="top")
    ax.text(len(CLASS_ORDER) + 0.6, ax.get_ylim()[1] * 0.97, "optimised, in series", fontsize=8, va="top")
    ax.legend(fontsize=8, loc="center left")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 8

def convergence_figure(chains: pd.DataFrame, dims: tuple[int, int] = (0, 1), *,
                       joint_names: Sequence[str] | None = None):
    """IJRR Fig. 8: (a) the optimisation paths in two joint-centre dimensions, (b) best GQ vs iteration.

    Parameters
    ----------
    chains : DataFrame
        Step-1 convergence traces (``run``, ``start``, ``iteration``, ``gq``, ``state_k``).
    dims : (int, int)
        Which two joint centres to draw in (a).
    joint_names : sequence of str, optional
    """
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.8))
    runs = sorted(chains["run"].unique())
    cmap = plt.get_cmap("tab20")
    names = joint_names or [f"joint {k + 1}" for k in range(10)]
    for n, r in enumerate(runs):
        df = chains[chains["run"] == r].sort_values("iteration")
        centre = (df["start"] == "centre").all()
        col = "k" if centre else cmap(n % 20)
        x, y = df[f"state_{dims[0]}"].to_numpy(), df[f"state_{dims[1]}"].to_numpy()
        a.plot(x, y, "-", color=col, lw=1.6 if centre else 1.0)
        a.plot(x[0], y[0], "o", color=col, mfc="white", ms=6)
        a.plot(x[-1], y[-1], "o", color=col, ms=5)
        b.plot(df["iteration"], df["gq"], color=col, lw=1.6 if centre else 1.0,
               label="centre start" if centre else None)
    a.add_patch(plt.Rectangle((-1, -1), 2, 2, fill=False, ec="0.4"))
    a.set_xlim(-1.05, 1.05)
    a.set_ylim(-1.05, 1.05)
    a.set_aspect("equal")
    a.set_xlabel(f"centre of rotation, {names[dims[0]]} (normalised)")
    a.set_ylabel(f"centre of rotation, {names[dims[1]]} (normalised)")
    a.set_title("(a) optimisation paths (open: start, filled: end)", fontsize=9)
    b.set_xlabel("iteration")
    b.set_ylabel("best grasp quality (N)")
    b.set_title("(b) progress of the best found result", fontsize=9)
    b.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def progress_figure(chains: pd.DataFrame, *, title: str = "step 2: maximal tensions, one chain per seed"):
    """Best GQ vs iteration of several chains (``run``, ``iteration``, ``gq``)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for n, r in enumerate(sorted(chains["run"].unique())):
        df = chains[chains["run"] == r].sort_values("iteration")
        ax.plot(df["iteration"], df["gq"], lw=1.0, color=plt.get_cmap("tab10")(n % 10))
    ax.set_xlabel("iteration")
    ax.set_ylabel("best grasp quality (N)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 9

def routing_figure(designs: Sequence[Mapping[str, np.ndarray]], titles: Sequence[str],
                   joint_names: Mapping[str, Sequence[str]]):
    """IJRR Fig. 9 (top): tendon routings of index and thumb, one column per design.

    Parameters
    ----------
    designs : sequence of mappings
        Each ``{"index": signs (N, m), "thumb": signs (N', m'), "index_centres": (N,), "thumb_centres": (N',)}``.
    titles : sequence of str
    joint_names : mapping
        ``{"index": [...], "thumb": [...]}`` row labels.

    Notes
    -----
    Each tendon is a vertical line; a joint it crosses on the positive (flexion/abduction) side
    is a filled marker above the joint's line, on the negative side an open marker below it.
    Marker distance from the joint line is the moment arm's share of the joint diameter.
    """
    fig, axes = plt.subplots(2, len(designs), figsize=(4.6 * len(designs), 6.4), squeeze=False)
    for j, (d, title) in enumerate(zip(designs, titles)):
        for i, finger in enumerate(("index", "thumb")):
            ax = axes[i, j]
            S = np.asarray(d[finger])
            u = np.asarray(d.get(f"{finger}_centres", np.zeros(S.shape[0])))
            n, m = S.shape
            color = INDEX_COLOR if finger == "index" else THUMB_COLOR
            for r in range(n):
                y = n - 1 - r
                ax.axhline(y, color="0.75", lw=0.8)
                for c in range(m):
                    if S[r, c] == 0:
                        continue
                    off = 0.3 * (1 + u[r]) / 2 if S[r, c] > 0 else -0.3 * (1 - u[r]) / 2
                    ax.plot([c, c], [y, y + off], color=color, lw=1.5)
                    ax.plot(c, y + off, "o", color=color, mfc=color if S[r, c] > 0 else "white", ms=6)
            for c in range(m):
                last = max(r for r in range(n) if S[r, c] != 0)
                ax.plot([c, c], [n - 1 - last, n - 0.5], color=color, lw=0.6, alpha=0.5)
            ax.set_yticks(range(n), list(joint_names[finger])[::-1], fontsize=8)
            ax.set_xticks(range(m), [str(c + 1) for c in range(m)], fontsize=8)
            ax.set_xlim(-0.6, m - 0.4)
            ax.set_ylim(-0.6, n - 0.3)
            ax.set_xlabel("tendon", fontsize=8)
            ax.set_title(f"{title}: {finger} ({m} tendons)", fontsize=9)
    fig.tight_layout()
    return fig


def tensions_figure(tensions: Sequence[Mapping[str, np.ndarray]], titles: Sequence[str],
                    muscle_names: Mapping[str, Sequence[str]] | None = None):
    """IJRR Fig. 9 (middle): maximal tension distributions (N), one column per design.

    Parameters
    ----------
    tensions : sequence of mappings ``{"index": (m,), "thumb": (m',)}`` (N)
    titles : sequence of str
    muscle_names : mapping, optional
        Tick labels for columns whose title contains "human".
    """
    fig, axes = plt.subplots(2, len(tensions), figsize=(4.2 * len(tensions), 5.6), squeeze=False)
    ymax = max(float(np.max(t[f])) for t in tensions for f in ("index", "thumb")) * 1.1
    for j, (t, title) in enumerate(zip(tensions, titles)):
        for i, finger in enumerate(("index", "thumb")):
            ax = axes[i, j]
            F = np.asarray(t[finger], float)
            ax.bar(range(len(F)), F, color=INDEX_COLOR if finger == "index" else THUMB_COLOR)
            if muscle_names and "human" in title.lower():
                ax.set_xticks(range(len(F)), muscle_names[finger], rotation=60, fontsize=7)
            else:
                ax.set_xticks(range(len(F)), [str(k + 1) for k in range(len(F))], fontsize=8)
            ax.set_ylim(0, ymax)
            ax.set_title(f"{title}: {finger}, Σ = {F.sum():.0f} N", fontsize=9)
            if j == 0:
                ax.set_ylabel("maximal tension (N)")
    fig.tight_layout()
    return fig


def force_sets_figure(sets: Sequence[Mapping[str, np.ndarray]], titles: Sequence[str],
                      gqs: Sequence[float] | None = None):
    """IJRR Fig. 9 (bottom): index and thumb feasible force sets, all to one scale.

    Parameters
    ----------
    sets : sequence of mappings ``{"index": (V, 3), "thumb": (V', 3)}``
        FFS vertices (N) in each digit's frame (x palmar, y ulnar, z proximal).
    titles : sequence of str
    gqs : sequence of float, optional
        Grasp quality (N) printed under each title.
    """
    fig = plt.figure(figsize=(4.4 * len(sets), 4.6))
    allv = np.vstack([np.asarray(s[f]) for s in sets for f in ("index", "thumb")])
    for j, (s, title) in enumerate(zip(sets, titles)):
        ax = fig.add_subplot(1, len(sets), j + 1, projection="3d")
        for f, col in (("index", INDEX_COLOR), ("thumb", THUMB_COLOR)):
            polytope(ax, np.asarray(s[f]), col, alpha=0.22)
        equal_3d(ax, allv)
        ax.set_xlabel("palmar (N)", fontsize=7)
        ax.set_ylabel("ulnar (N)", fontsize=7)
        ax.set_zlabel("proximal (N)", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.view_init(elev=18, azim=-55)
        sub = f"\nGrasp quality {gqs[j]:.1f} N" if gqs is not None else ""
        ax.set_title(f"{title}{sub}", fontsize=9)
    fig.legend(handles=[plt.Line2D([], [], color=INDEX_COLOR, lw=6, alpha=0.5, label="index FFS"),
                        plt.Line2D([], [], color=THUMB_COLOR, lw=6, alpha=0.5, label="thumb FFS")],
               loc="upper center", ncol=2, fontsize=8)
    fig.tight_layout()
    return fig
