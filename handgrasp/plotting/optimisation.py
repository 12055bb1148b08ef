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
                        *, joint: str = "joint", n_flexors: int = 2, n_extensors: int = 1,
                        labels: Sequence[str] | None = None):
    """IJRR Fig. 4: a joint's centre of rotation moved inside the joint circle.

    Parameters
    ----------
    diameter_mm : float
        Joint diameter D (mm).
    centres : sequence of float
        Normalised centres u, one panel each (e.g. ``[0, u_proposal, u_large]``).
    arms_mm : sequence of (float, float)
        ``(r+, r−)`` (mm) for each centre, from :func:`handgrasp.structure.moment_arms`
        (flexion side above, extension side below).
    joint : str
        Name for the title.
    n_flexors, n_extensors : int
        Tendons drawn on each side (all tendons of one side share one moment arm).
    labels : sequence of str, optional
        One heading per panel (e.g. "centred", "one step-1 proposal").

    Notes
    -----
    Every panel after the first also marks the first panel's centre (open circle) and the shift.
    A shift too small to see at the joint's scale (below 4 % of the radius) gets a zoomed inset
    with a scale bar, so a single proposal of the step-1 chain is visibly different from the
    centred joint.
    """
    fig, axes = plt.subplots(1, len(centres), figsize=(4.4 * len(centres), 4.6), squeeze=False)
    R = diameter_mm / 2.0
    c0 = R - arms_mm[0][0]
    for k, (ax, u, (rp, rm)) in enumerate(zip(axes[0], centres, arms_mm)):
        t = np.linspace(0, 2 * np.pi, 200)
        ax.fill(R * np.cos(t), R * np.sin(t), color="0.92", zorder=0)
        ax.plot(R * np.cos(t), R * np.sin(t), color="0.4", lw=1)
        # the centre of rotation lies on the vertical diameter: r+ above it, r− below it
        c = (0.0, R - rp)
        ax.plot(*c, "o", color="k", ms=6, zorder=5)
        ax.plot([0, 0], [-R, R], color="0.6", lw=0.8, ls=":")
        for j in range(n_flexors):
            y = R + 0.05 * R * j
            ax.plot([-1.6 * R, 1.6 * R], [y, y], color="tab:blue", lw=2)
        for j in range(n_extensors):
            y = -R - 0.05 * R * j
            ax.plot([-1.6 * R, 1.6 * R], [y, y], color="tab:green", lw=2)
        ax.annotate("", xy=(0.35 * R, R), xytext=(0.35 * R, c[1]),
                    arrowprops=dict(arrowstyle="<->", color="tab:blue"))
        ax.text(0.42 * R, (R + c[1]) / 2, f"r+ = {rp:.2f} mm", color="tab:blue", va="center", fontsize=9)
        ax.annotate("", xy=(-0.35 * R, -R), xytext=(-0.35 * R, c[1]),
                    arrowprops=dict(arrowstyle="<->", color="tab:green"))
        ax.text(-0.42 * R, (-R + c[1]) / 2, f"r− = {rm:.2f} mm", color="tab:green", va="center", ha="right",
                fontsize=9)
        ax.text(1.62 * R, R + 0.1 * R + 0.05 * R * (n_flexors - 1), "flexion side", fontsize=8, va="bottom",
                ha="right", color="tab:blue")
        ax.text(1.62 * R, -R - 0.1 * R - 0.05 * R * (n_extensors - 1), "extension side", fontsize=8, va="top",
                ha="right", color="tab:green")
        shift = c[1] - c0
        if k > 0:
            ax.plot(0.0, c0, "o", mfc="white", mec="k", ms=6, zorder=4)
            if abs(shift) < 0.04 * R and shift != 0.0:
                ins = ax.inset_axes([0.60, 0.16, 0.36, 0.26])
                span = max(abs(shift) * 3.0, 1e-6)
                ins.plot([0, 0], [c0 - span, c0 + span], color="0.6", lw=0.8, ls=":")
                ins.plot(0.0, c0, "o", mfc="white", mec="k", ms=7)
                ins.plot(0.0, c[1], "o", color="k", ms=7)
                ins.annotate("", xy=(0.0, c[1]), xytext=(0.0, c0),
                             arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
                ins.set_xlim(-span, span)
                ins.set_ylim(c0 - span, c0 + span)
                ins.set_xticks([])
                ins.set_yticks([])
                ins.set_title(f"zoom: shift {shift:+.3f} mm", fontsize=7.5, color="tab:red", pad=2)
                ax.indicate_inset_zoom(ins, edgecolor="tab:red", alpha=0.6)
            elif shift != 0.0:
                ax.annotate("", xy=(0.0, c[1]), xytext=(0.0, c0),
                            arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
                ax.text(0.06 * R, (c[1] + c0) / 2, f"shift {shift:+.2f} mm", color="tab:red", fontsize=8,
                        va="center")
        head = f"{labels[k]}\n" if labels is not None and k < len(labels) else ""
        ax.set_title(f"{head}{joint}: u = {u:+.3f}  (r+ + r− = D = {rp + rm:.2f} mm)", fontsize=9)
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
                               paper_boxes: Mapping[str, Mapping[str, float]] | pd.DataFrame | None = None,
                               paper_intuitive_gq: float | None = None,
                               seed_bands: Sequence[Mapping[str, float]] | None = None):
    """IJRR Fig. 6: grasp quality of the random designs per class, then the two optimisation steps.

    Parameters
    ----------
    mc : DataFrame
        Monte Carlo designs with ``class`` and ``gq`` (N).
    step1, step2 : sequence of float
        GQ (N) of the optimised designs after step 1 and step 2 (in series).
    human_gq, intuitive_gq : float
        Our human and intuitive-2N grasp qualities (N), drawn as lines.
    paper_human_gq, paper_intuitive_gq : float, optional
        The paper's human value and intuitive-2N line, drawn dotted.
    paper_boxes : DataFrame or mapping, optional
        The paper's digitised boxes: :func:`handgrasp.published.fig6` (columns ``class``,
        ``whisker_low_N``, ``q1_N``, ``median_N``, ``q3_N``, ``whisker_high_N``; classes N+1 … 2N,
        ``step1``, ``step2``), or ``{label: {"median": …, "q1": …, "q3": …}}``. Drawn hatched beside
        each of our boxes: whatever the row has (box, median, whiskers); the legend names exactly
        the parts drawn.
    seed_bands : sequence of mappings, optional
        :func:`handgrasp.summary.numbers` of the study rerun with each other root seed
        (``bands.json``): their class medians (dots) and the min–max of their optimised designs
        (grey bars beside the steps).

    Returns
    -------
    matplotlib.figure.Figure
        The legend sits below the axes.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from .robot import paper_box, paper_legend_handles

    classes = [c for c in CLASS_ORDER if (mc["class"] == c).any()]
    data = [mc.loc[mc["class"] == c, "gq"].to_numpy(float) for c in classes]
    labels = classes + ["step 1\n(centres)", "step 2\n(tensions)"]
    keys = classes + ["step1", "step2"]
    data += [np.asarray(step1, float), np.asarray(step2, float)]
    fig, ax = plt.subplots(figsize=(9.0, 5.8))
    pos = np.arange(1, len(data) + 1) - 0.18
    bp = ax.boxplot(data, positions=pos, whis=(0, 100), widths=0.32, patch_artist=True, showfliers=False,
                    medianprops=dict(color="k", lw=1.6))
    for k, box in enumerate(bp["boxes"]):
        box.set_facecolor("0.85" if k < len(data) - 2 else "tab:cyan")
    for k, d in enumerate(data):
        if len(d) <= 20:
            ax.plot(np.full(len(d), pos[k]) + np.linspace(-0.09, 0.09, len(d)), d, ".", color="0.25", ms=4,
                    zorder=4)
    handles: list = [Patch(facecolor="0.85", edgecolor="k", label="ours, random designs: Q1–Q3, median, min–max"),
                     Patch(facecolor="tab:cyan", edgecolor="k", label="ours, optimised designs (dots: each design)")]
    drawn: set = set()
    if isinstance(paper_boxes, pd.DataFrame):
        for k, key in enumerate(keys):
            row = paper_boxes[paper_boxes["class"] == key]
            if not row.empty:
                drawn |= paper_box(ax, k + 1 + 0.18, row.iloc[0].to_dict(), 0.32)
    elif paper_boxes:
        for k, key in enumerate(keys):
            b = paper_boxes.get(key) or paper_boxes.get(labels[k].split("\n")[0])
            if b:
                row = {"q1_N": b.get("q1", np.nan), "median_N": b.get("median", np.nan),
                       "q3_N": b.get("q3", np.nan)}
                drawn |= paper_box(ax, k + 1 + 0.18, row, 0.32)
    if drawn:
        handles += paper_legend_handles(drawn)
    if seed_bands:
        for k, c in enumerate(classes):
            vals = [float(s[f"mc_median_{c}"]) for s in seed_bands if f"mc_median_{c}" in s]
            ax.plot(np.full(len(vals), pos[k]), vals, "o", ms=3.5, mfc="white", mec="k", mew=0.8, zorder=5)
        for k, step in ((len(classes), "step1"), (len(classes) + 1, "step2")):
            lo = [float(s[f"{step}_min"]) for s in seed_bands if f"{step}_min" in s]
            hi = [float(s[f"{step}_max"]) for s in seed_bands if f"{step}_max" in s]
            if lo and hi:
                ax.plot([k + 1 - 0.42, k + 1 - 0.42], [min(lo), max(hi)], color="0.45", lw=4, alpha=0.7,
                        solid_capstyle="butt")
        handles += [Line2D([], [], ls="", marker="o", ms=4, mfc="white", mec="k",
                           label=f"our class median with each of {len(seed_bands)} other root seeds"),
                    Line2D([], [], color="0.45", lw=4, alpha=0.7,
                           label=f"range of our optimised designs over those {len(seed_bands)} seeds")]
    ax.axhline(human_gq, color=HUMAN_COLOR, ls="--", lw=1.2)
    handles.append(Line2D([], [], color=HUMAN_COLOR, ls="--", label=f"human, ours ({human_gq:.1f} N)"))
    if paper_human_gq is not None:
        ax.axhline(paper_human_gq, color=HUMAN_COLOR, ls=":", lw=1.2)
        handles.append(Line2D([], [], color=HUMAN_COLOR, ls=":", label=f"human, paper ({paper_human_gq:.1f} N)"))
    ax.axhline(intuitive_gq, color=INTUITIVE_COLOR, lw=1.2)
    handles.append(Line2D([], [], color=INTUITIVE_COLOR, label=f"intuitive 2N, ours ({intuitive_gq:.1f} N)"))
    if paper_intuitive_gq is not None:
        ax.axhline(paper_intuitive_gq, color=INTUITIVE_COLOR, ls=":", lw=1.2)
        handles.append(Line2D([], [], color=INTUITIVE_COLOR, ls=":",
                              label=f"intuitive 2N, paper ({paper_intuitive_gq:.1f} N)"))
    ax.axvline(len(classes) + 0.5, color="0.6", lw=0.8)
    ax.set_xticks(range(1, len(labels) + 1), labels)
    ax.set_xlim(0.4, len(labels) + 0.6)
    ax.set_ylabel("grasp quality (N)")
    ymax = ax.get_ylim()[1] * 1.08
    ax.set_ylim(0, ymax)
    ax.text(0.5 + len(classes) / 2, ymax * 0.98, "random designs (Monte Carlo)", fontsize=8, va="top", ha="center")
    ax.text(len(classes) + 1.5, ymax * 0.98, "optimised, in series", fontsize=8, va="top", ha="center")
    ax.legend(handles=handles, fontsize=12, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
              frameon=False)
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


def _paper_bars(paper: pd.DataFrame | None, design: str | None, finger: str) -> pd.DataFrame | None:
    if paper is None or design is None:
        return None
    rows = paper[(paper["design"] == design) & (paper["finger"] == finger)].sort_values("tendon")
    return rows if len(rows) else None


def tensions_figure(tensions: Sequence[Mapping[str, np.ndarray]], titles: Sequence[str],
                    muscle_names: Mapping[str, Sequence[str]] | None = None, *,
                    paper: pd.DataFrame | None = None, paper_designs: Sequence[str | None] | None = None,
                    muscle_aliases: Mapping[str, Sequence[str]] | None = None):
    """IJRR Fig. 9 (middle): maximal tension distributions (N), ours beside the paper's, one column per design.

    Parameters
    ----------
    tensions : sequence of mappings ``{"index": (m,), "thumb": (m',)}`` (N)
    titles : sequence of str
    muscle_names : mapping, optional
        Tick labels for columns whose title contains "human".
    paper : DataFrame, optional
        The paper's digitised bars, :func:`handgrasp.published.fig9_tensions` (``design``, ``finger``,
        ``tendon``, ``label``, ``tension_N``).
    paper_designs : sequence of str or None, optional
        For each column, the paper's design drawn beside ours (``"fig9_result1"``, ``"fig9_result2"``,
        ``"human"``) or None.
    muscle_aliases : mapping, optional
        Other names of each human muscle (e.g. ``FDP`` for ``FP``), to match the paper's labels.

    Notes
    -----
    Our optimised designs are not the paper's (which are not published), so tendon k of ours and
    tendon k of the paper's are different tendons: the paper's bars (hatched outlines) sit beside
    ours to compare the *distributions*, not tendon by tendon. For the human hand both are the same
    physiological data: the paper's bars are matched muscle by muscle.
    """
    from matplotlib.patches import Patch

    # one row per design, the two fingers side by side: a figure 8 inches wide keeps its bars and labels
    # readable on a phone (three designs side by side were 13 inches, shrunk to a third)
    fig, axes_t = plt.subplots(len(tensions), 2, figsize=(8.0, 3.1 * len(tensions) + 0.6), squeeze=False)
    axes = axes_t.T
    ymax = max(float(np.max(t[f])) for t in tensions for f in ("index", "thumb"))
    if paper is not None:
        ymax = max(ymax, float(paper["tension_N"].max()))
    ymax *= 1.12
    any_paper = False
    for j, (t, title) in enumerate(zip(tensions, titles)):
        design = paper_designs[j] if paper_designs is not None and j < len(paper_designs) else None
        for i, finger in enumerate(("index", "thumb")):
            ax = axes[i, j]
            F = np.asarray(t[finger], float)
            color = INDEX_COLOR if finger == "index" else THUMB_COLOR
            pb = _paper_bars(paper, design, finger)
            human = muscle_names and "human" in title.lower()
            if pb is not None and human:
                names = list(muscle_names[finger])
                aliases = list(muscle_aliases.get(finger, names)) if muscle_aliases else names
                by_label = {str(lbl): float(v) for lbl, v in zip(pb["label"], pb["tension_N"])}
                vals = [by_label.get(n, by_label.get(a, np.nan)) for n, a in zip(names, aliases)]
                ax.bar(np.arange(len(F)) - 0.2, F, width=0.4, color=color)
                ax.bar(np.arange(len(F)) + 0.2, vals, width=0.4, facecolor="none", edgecolor="k", hatch="////",
                       lw=0.8)
                any_paper = True
            elif pb is not None:
                ax.bar(np.arange(len(F)) - 0.2, F, width=0.4, color=color)
                ax.bar(pb["tendon"].to_numpy(int) - 1 + 0.2, pb["tension_N"].to_numpy(float), width=0.4,
                       facecolor="none", edgecolor="k", hatch="////", lw=0.8)
                any_paper = True
            else:
                ax.bar(range(len(F)), F, color=color)
            n_ticks = max(len(F), 0 if pb is None or human else len(pb))
            if human:
                ax.set_xticks(range(len(F)), muscle_names[finger], rotation=60, fontsize=9)
            else:
                ax.set_xticks(range(n_ticks), [str(k + 1) for k in range(n_ticks)], fontsize=10)
            ax.tick_params(axis="y", labelsize=10)
            ax.set_ylim(0, ymax)
            ax.set_title(f"{title}: {finger}, Σ = {F.sum():.0f} N", fontsize=11)
            if i == 0:
                ax.set_ylabel("maximal tension (N)", fontsize=10)
    if any_paper:
        fig.legend(handles=[Patch(facecolor=INDEX_COLOR, label="ours, index"),
                            Patch(facecolor=THUMB_COLOR, label="ours, thumb"),
                            Patch(facecolor="none", edgecolor="k", hatch="////",
                                  label="paper, digitised Fig. 9 (optimised designs: the paper's own tendons)")],
                   loc="lower left", ncol=2, fontsize=10, frameon=False, bbox_to_anchor=(0.01, 0.0))
        fig.tight_layout(rect=(0, 0.9 / fig.get_figheight(), 1, 1))
    else:
        fig.tight_layout()
    return fig


def force_sets_figure(sets: Sequence[Mapping[str, np.ndarray]], titles: Sequence[str],
                      gqs: Sequence[float] | None = None, paper_gqs: Sequence[float | None] | None = None):
    """IJRR Fig. 9 (bottom): index and thumb feasible force sets, all to one scale.

    Parameters
    ----------
    sets : sequence of mappings ``{"index": (V, 3), "thumb": (V', 3)}``
        FFS vertices (N) in each digit's frame (x palmar, y ulnar, z proximal).
    titles : sequence of str
    gqs : sequence of float, optional
        Our grasp quality (N), printed under each title.
    paper_gqs : sequence of float or None, optional
        The paper's printed grasp quality of the matching panel (N), printed beside ours.

    Returns
    -------
    matplotlib.figure.Figure
        The legend is below the panels, clear of every title.
    """
    fig = plt.figure(figsize=(4.4 * len(sets), 5.0))
    allv = np.vstack([np.asarray(s[f]) for s in sets for f in ("index", "thumb")])
    for j, (s, title) in enumerate(zip(sets, titles)):
        ax = fig.add_subplot(1, len(sets), j + 1, projection="3d")
        for f, col in (("index", INDEX_COLOR), ("thumb", THUMB_COLOR)):
            polytope(ax, np.asarray(s[f]), col, alpha=0.22)
        equal_3d(ax, allv)
        ax.set_xlabel("palmar (N)", fontsize=10)
        ax.set_ylabel("ulnar (N)", fontsize=10)
        ax.set_zlabel("proximal (N)", fontsize=10)
        ax.tick_params(labelsize=8)
        ax.view_init(elev=18, azim=-55)
        sub = ""
        if gqs is not None:
            sub = f"\ngrasp quality {gqs[j]:.1f} N (ours)"
            pg = paper_gqs[j] if paper_gqs is not None and j < len(paper_gqs) else None
            if pg is not None:
                sub += f", paper {pg:.1f} N"
        ax.set_title(f"{title}{sub}", fontsize=12)
    fig.legend(handles=[plt.Line2D([], [], color=INDEX_COLOR, lw=6, alpha=0.5, label="index FFS"),
                        plt.Line2D([], [], color=THUMB_COLOR, lw=6, alpha=0.5, label="thumb FFS")],
               loc="lower left", ncol=2, fontsize=11, frameon=False, bbox_to_anchor=(0.01, 0.0))
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig
