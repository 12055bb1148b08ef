"""Figures of the human-hand chapter: Table 1 moment arms, IJRR Fig. 1 (a-e), the sensitivity study.

Drawing only: every number comes in as an argument (computed by :mod:`handgrasp.human`). The
convex-hull triangulations below are for display (faces of polytopes whose vertices are given).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")  # figures are rendered to PNG by show_figure; no display needed

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import equal_3d, polytope  # noqa: E402

__all__ = [
    "moment_arms_figure",
    "basis_vectors_figure",
    "force_sets_figure",
    "object_force_sets_figure",
    "wrench_force_part_figure",
    "grasp_test_figure",
    "sensitivity_figure",
]

INDEX_COLOR = "tab:blue"
THUMB_COLOR = "tab:orange"
SUM_COLOR = "tab:green"
DIGIT_AXES = ("palmar x (N)", "ulnar y (N)", "proximal z (N)")
OBJECT_AXES = ("X (N)", "Y (N)", "Z (N)")


# ------------------------------------------------------------------------------ helpers

def _labels(ax, names):
    ax.set_xlabel(names[0], labelpad=-2, fontsize=8)
    ax.set_ylabel(names[1], labelpad=-2, fontsize=8)
    ax.set_zlabel(names[2], labelpad=-2, fontsize=8)
    ax.tick_params(labelsize=7, pad=0)


def _sphere(ax, radius, centre=(0.0, 0.0, 0.0), color="0.3", alpha=0.35, n=24, wire=False):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2))
    x = centre[0] + radius * np.cos(u) * np.sin(v)
    y = centre[1] + radius * np.sin(u) * np.sin(v)
    z = centre[2] + radius * np.cos(v)
    if wire:
        ax.plot_wireframe(x, y, z, color=color, alpha=alpha, linewidth=0.3)
    else:
        ax.plot_surface(x, y, z, color=color, alpha=alpha, linewidth=0, shade=True)


# ------------------------------------------------------------------------------ Table 1

def moment_arms_figure(index_arms, thumb_arms, diameters):
    """Moment arms per joint with the implied joint diameter (IJRR Table 1).

    Parameters
    ----------
    index_arms, thumb_arms : DataFrame
        Columns ``joint``, ``muscle``, ``moment_arm_mm`` (from ``human.index_moment_arms`` /
        ``human.thumb_moment_arms``).
    diameters : DataFrame
        ``human.joint_diameters()`` (columns ``finger``, ``joint``, ``max_arm_mm``, ``min_arm_mm``,
        ``diameter_mm``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [4, 5]})
    for ax, finger, arms, color in ((axes[0], "index", index_arms, INDEX_COLOR),
                                    (axes[1], "thumb", thumb_arms, THUMB_COLOR)):
        d = diameters[diameters["finger"] == finger].reset_index(drop=True)
        for i, row in d.iterrows():
            ax.plot([row["min_arm_mm"], row["max_arm_mm"]], [i, i], color=color, lw=6, alpha=0.25,
                    solid_capstyle="butt")
            ax.text(row["max_arm_mm"] + 1.2, i + 0.05, f"D = {row['diameter_mm']:.2f} mm", fontsize=7,
                    color=color)
            g = arms[arms["joint"] == row["joint"]].sort_values("moment_arm_mm")
            ax.scatter(g["moment_arm_mm"], np.full(len(g), i), s=14, color=color, zorder=3)
            for k, (_, m) in enumerate(g.iterrows()):
                ax.annotate(m["muscle"].replace("_", " "), (m["moment_arm_mm"], i),
                            xytext=(0, -9 - 7 * (k % 3)), textcoords="offset points", fontsize=5.5,
                            ha="center", color="0.25")
        ax.axvline(0, color="0.6", lw=0.6)
        ax.set_yticks(range(len(d)))
        ax.set_yticklabels([j.replace("_", " ") for j in d["joint"]], fontsize=8)
        ax.set_ylim(len(d) - 0.5, -0.7)
        ax.set_xlabel("moment arm (mm); + = flexion / adduction (index), flexion / abduction (thumb)",
                      fontsize=7)
        ax.set_title(f"{finger} ({'VC98 nominal' if finger == 'index' else 'VC03 opposition pinch'})",
                     fontsize=9)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 1a

def basis_vectors_figure(index_forces, index_names, thumb_forces, thumb_names):
    """IJRR Fig. 1a: each digit's basis vectors as labelled arrows in its own frame.

    Parameters
    ----------
    index_forces : (3, 7) array
        Index force rows at maximal tension (N), digit frame (palmar, ulnar, proximal).
    index_names : sequence of str
    thumb_forces : (3, 10) array
        Thumb basis at maximal tension (N).
    thumb_names : sequence of str

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = plt.figure(figsize=(10, 4.8))
    for k, (F, names, color, title) in enumerate((
            (index_forces, index_names, INDEX_COLOR, "index finger"),
            (thumb_forces, thumb_names, THUMB_COLOR, "thumb"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        F = np.asarray(F, dtype=float)
        o = np.zeros(F.shape[1])
        ax.quiver(o, o, o, F[0], F[1], F[2], color=color, arrow_length_ratio=0.12, linewidth=1.2)
        for j, name in enumerate(names):
            ax.text(*(1.08 * F[:, j]), name, fontsize=7, ha="center")
        equal_3d(ax, np.vstack([F.T, -0.1 * F.T, np.zeros((1, 3))]))
        _labels(ax, DIGIT_AXES)
        ax.view_init(elev=20, azim=-60)
        ax.set_title(f"{title}: {F.shape[1]} muscles at maximal tension", fontsize=9)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 1b

def force_sets_figure(index_vertices, index_miv, thumb_vertices, thumb_miv):
    """IJRR Fig. 1b: the two feasible force sets with their MIV balls (digit frames).

    Parameters
    ----------
    index_vertices, thumb_vertices : (V, 3) arrays
        FFS vertices (N), digit frame.
    index_miv, thumb_miv : float
        MIV (N): radius of the largest origin-centred ball in each FFS.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = plt.figure(figsize=(10, 4.8))
    for k, (V, miv, color, title) in enumerate((
            (index_vertices, index_miv, INDEX_COLOR, "index finger FFS (τy = 0 slice)"),
            (thumb_vertices, thumb_miv, THUMB_COLOR, "thumb FFS (zonotope)"))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        polytope(ax, V, color)
        _sphere(ax, miv, color="0.15", alpha=0.55)
        ax.scatter(*np.asarray(V).T, s=3, color=color)
        equal_3d(ax, V)
        _labels(ax, DIGIT_AXES)
        ax.view_init(elev=20, azim=-60)
        ax.set_title(f"{title}\nMIV ball radius {miv:.3f} N (dark)", fontsize=9)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 1c

def object_force_sets_figure(sets: Mapping[str, Mapping[str, np.ndarray]], mu, display_radius=None):
    """IJRR Fig. 1c: each finger's FOFS (FFS ∩ friction pyramid) at its contact on the ball.

    The ball is drawn schematically with radius ``display_radius`` in force units, so that both the
    contact positions and the force sets (N) can share one set of axes.

    Parameters
    ----------
    sets : dict
        ``human.contact_sets(...)``: per finger ``ffs`` and ``fofs`` vertices (object frame, N),
        ``normal`` (3,).
    mu : float
        Friction coefficient (draws the exact circular cone for reference).
    display_radius : float, optional
        Drawing radius of the ball (in N on these axes); default: large enough that the two FOFS,
        which point into the ball, do not overlap.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if display_radius is None:
        depth = [float(np.max(sets[f]["fofs"] @ np.asarray(sets[f]["normal"]))) for f in ("index", "thumb")]
        display_radius = 0.55 * sum(depth)
    fig = plt.figure(figsize=(6.4, 6.2))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    _sphere(ax, display_radius, color="0.55", alpha=0.18, wire=True)
    pts = [np.array([[0, 0, display_radius], [0, 0, -display_radius]])]
    for name, color in (("index", INDEX_COLOR), ("thumb", THUMB_COLOR)):
        s = sets[name]
        n = np.asarray(s["normal"], dtype=float)
        at = -display_radius * n  # contact point on the drawn ball (normal points inward)
        pts.append(polytope(ax, s["fofs"], color, alpha=0.35, offset=at))
        # the exact Coulomb cone, drawn out to the largest normal force of the FOFS
        h = float(np.max(s["fofs"] @ n))
        t1 = np.cross(n, [1.0, 0, 0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(n, t1)
        th = np.linspace(0, 2 * np.pi, 49)
        rim = at + h * (n + mu * (np.outer(np.cos(th), t1) + np.outer(np.sin(th), t2)))
        ax.plot(*rim.T, color=color, lw=0.7, ls="--")
        for k in range(0, 48, 6):
            ax.plot(*np.vstack([at, rim[k]]).T, color=color, lw=0.5, ls="--")
        ax.scatter(*at, color="k", s=12)
        ax.text(*(at - 0.25 * display_radius * n), name, fontsize=8, color=color, ha="center")
    equal_3d(ax, np.vstack(pts))
    _labels(ax, OBJECT_AXES)
    ax.view_init(elev=12, azim=-60)
    ax.set_title("feasible object force sets: FFS ∩ friction pyramid (solid)\n"
                 f"Coulomb cone μ = {mu:g} (dashed); ball schematic", fontsize=9)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 1d

def wrench_force_part_figure(sum_vertices, sets: Mapping[str, Mapping[str, np.ndarray]]):
    """IJRR Fig. 1d: the force part of the feasible object wrench set (FOFS_index ⊕ FOFS_thumb).

    Parameters
    ----------
    sum_vertices : (V, 3) array
        Vertices of the Minkowski sum of the two FOFS (object frame, N).
    sets : dict
        ``human.contact_sets(...)`` (each FOFS drawn faintly at the origin for comparison).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = plt.figure(figsize=(6.4, 6.0))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    polytope(ax, sum_vertices, SUM_COLOR, alpha=0.2)
    for name, color in (("index", INDEX_COLOR), ("thumb", THUMB_COLOR)):
        polytope(ax, sets[name]["fofs"], color, alpha=0.25, edge_alpha=0.3)
    ax.scatter(0, 0, 0, color="k", s=10)
    equal_3d(ax, sum_vertices)
    _labels(ax, OBJECT_AXES)
    ax.view_init(elev=15, azim=-60)
    ax.set_title("net force the pinch can apply to the ball (green) = FOFS index (blue) ⊕ FOFS thumb "
                 "(orange)\n(the 3-D force part of the 6-D grasp wrench set)", fontsize=8)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ Fig. 1e

def grasp_test_figure(cases: Sequence[Mapping], ball_radius_m, max_load, force_scale=None):
    """IJRR Fig. 1e: a maintained and a failed grasp, side view (object X-Z plane).

    Parameters
    ----------
    cases : sequence of dict
        Each ``human.resists_wrench(...)`` result plus ``title``; when not maintained, optional
        ``best`` = ``human.external_wrench_test(...)`` result (the fingers' forces at the largest
        resistible load along the same direction).
    ball_radius_m : float
        Ball radius (m), for the drawing.
    max_load : float
        Largest resistible load along the tested direction (N), printed on the figure.
    force_scale : float, optional
        Arrow length per N in cm (default: the largest force spans one ball radius).

    Returns
    -------
    matplotlib.figure.Figure
    """
    r = 100.0 * ball_radius_m  # cm
    fmax = max(max(np.linalg.norm(c["external"][:3]) for c in cases), 1e-9)
    k = force_scale if force_scale is not None else 1.1 * r / fmax
    fig, axes = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 4.6))
    axes = np.atleast_1d(axes)
    for ax, case in zip(axes, cases):
        ok = case["maintained"]
        ax.add_patch(plt.Circle((0, 0), r, facecolor="0.92", edgecolor="0.4"))
        ext = np.asarray(case["external"][:3])
        ax.annotate("", xy=(k * ext[0], k * ext[2]), xytext=(0, 0),
                    arrowprops=dict(arrowstyle="-|>", color="tab:red" if not ok else "k", lw=2))
        ax.text(0, 1.75 * r, f"external load {np.linalg.norm(ext):.1f} N",
                ha="center", fontsize=8, color="tab:red" if not ok else "k")
        fingers = case if ok else case.get("best")
        for name, z, color in (("index", r, INDEX_COLOR), ("thumb", -r, THUMB_COLOR)):
            ax.scatter(0, z, color=color, s=30, zorder=3)
            ax.text(-0.25 * r, z + 0.12 * r * np.sign(z), name, color=color, fontsize=8, ha="right")
            if fingers is not None:
                f = np.asarray(fingers[f"{name}_wrench"][:3])
                ax.annotate("", xy=(k * f[0], z + k * f[2]), xytext=(0, z),
                            arrowprops=dict(arrowstyle="-|>", color=color, lw=1.6,
                                            ls="-" if ok else ":"))
        verdict = "maintained" if ok else "fails"
        sub = ("lightest finger forces that balance it (arrows)" if ok else
               f"fingers at their limit, {max_load:.1f} N (dotted)")
        ax.set_title(f"{case.get('title', '')}: grasp {verdict}\n{sub}", fontsize=9)
        lim = 2.3 * r
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("X (cm; arrows ∝ force)", fontsize=8)
        ax.set_ylabel("Z (cm)", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------ sensitivity

def sensitivity_figure(table, torsion, paper_gq=None):
    """Human GQ, CL and r_ball versus cone sides; GQ versus the torsion reading.

    Parameters
    ----------
    table : DataFrame
        ``human.sensitivity_table(...)``.
    torsion : DataFrame
        Columns ``reading``, ``torsion_ratio``, ``grasp_quality_N`` (one row per reading).
    paper_gq : float, optional
        The paper's human GQ (IJRR Fig. 9), drawn dashed; ``None`` = the published claim
        ``human_gq``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.lines import Line2D

    if paper_gq is None:
        from ..published import paper_value

        paper_gq = float(paper_value("human_gq"))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw={"width_ratios": [3, 2]})
    ax = axes[0]
    # colour = quantity, line and marker = pyramid: the legend shows both separately, so the two
    # pyramids never look alike in it (a short dashed sample reads as solid)
    styles = {"inscribed": dict(ls="-", marker="o", mfc=None), "circumscribed": dict(ls="--", marker="s", mfc="white")}
    quantities = (("grasp_quality_N", "GQ", "k"), ("characteristic_length_N", "CL", SUM_COLOR),
                  ("ball_radius_N", "r_ball", "tab:purple"))
    for kind, st in styles.items():
        t = table[table["cone"] == kind]
        for col, _, color in quantities:
            ax.plot(t["cone_sides"], t[col], st["ls"], marker=st["marker"], ms=4, color=color,
                    mfc=st["mfc"] or color, mec=color)
    ax.axhline(paper_gq, color="tab:red", ls=":", lw=1)
    handles = [Line2D([], [], color=c, lw=2, label=q) for _, q, c in quantities]
    handles += [Line2D([], [], color="0.3", ls=st["ls"], marker=st["marker"], mfc=st["mfc"] or "0.3", mec="0.3",
                       label=f"{kind} pyramid") for kind, st in styles.items()]
    handles.append(Line2D([], [], color="tab:red", ls=":", label=f"paper GQ {paper_gq:g} N"))
    ax.set_xscale("log", base=2)
    ax.set_xticks(sorted(set(table["cone_sides"])))
    ax.set_xticklabels([str(k) for k in sorted(set(table["cone_sides"]))])
    ax.set_xlabel("friction-pyramid sides K", fontsize=8)
    ax.set_ylabel("N", fontsize=8)
    ax.legend(handles=handles, fontsize=7.5, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.14),
              frameon=False, handlelength=3.2)
    ax.tick_params(labelsize=7)
    ax.set_title("cone linearisation (torsion ratio 7, scaled space)", fontsize=9)
    ax = axes[1]
    y = np.arange(len(torsion))
    ax.barh(y, torsion["grasp_quality_N"], color="0.6")
    ax.axvline(paper_gq, color="tab:red", ls=":", lw=1)
    for i, (gq, tr) in enumerate(zip(torsion["grasp_quality_N"], torsion["torsion_ratio"])):
        ax.text(gq + 0.3, i, f"{gq:.2f} N (ratio {tr:g})", va="center", fontsize=7)
    ax.set_yticks(y)
    ax.set_yticklabels(torsion["reading"], fontsize=7)
    ax.set_xlim(0, 1.45 * max(paper_gq, float(torsion["grasp_quality_N"].max())))
    ax.invert_yaxis()
    ax.set_xlabel("human GQ (N), 8-sided inscribed pyramid", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title("reading of 'ratio 7'", fontsize=9)
    fig.tight_layout()
    return fig
