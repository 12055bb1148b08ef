"""How much each gap of the reproduction matters, computed with the package's own code.

The paper, its companion papers and the cadaveric data leave fifteen things open (gaps G1-G15,
:data:`handgrasp.gaps.GAPS`). This module measures the effect of every gap that can be measured cheaply
by re-running the existing model with the alternative settings:

* G1 robot posture: intuitive-2N GQ and small seeded Monte Carlo medians at postures with one (or
  every) flexion angle moved by +-step (within the joint limits); ours / paper class medians of the
  cached paper-scale study;
* G3 templates: Monte Carlo medians of the index and thumb N+2 and N+3 classes for every termination
  vector that extends the N+1 template, and the effect of the number of tendons crossing each
  joint (:func:`crossing_effect`);
* G4 positive-null test: the 3-DOF admissible counts (LP, SVD, published) and the Monte Carlo median
  with the SVD test;
* G5 intuitive 2N: the IJRR and ASB12 variants;
* G6 torsion ratio: the human GQ under the four readings (:func:`torsion_sensitivity`);
* G7 cone linearisation: the human GQ for 8 / 32 sides, inscribed / circumscribed (the engine has no
  pyramid-phase option, so the phase is not varied);
* G9 rounding of the cadaveric means: :func:`rounding_study`;
* G11 MIV filtering: the fraction of the cached Monte Carlo designs meeting both floors and the class
  medians of those designs.

The other gaps (G2, G8, G10, G12-G15) are conventions or unrecoverable inputs; :data:`handgrasp.gaps.GAPS`
states them qualitatively. Nothing here draws or words: :mod:`handgrasp.plotting.assumptions` draws
:func:`effect_ranges`, and :func:`handgrasp.gaps.gap_table` turns these results into the chapter's gap table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import config, human, kinematics, montecarlo, published, robot, structure
from .batch import grasp_quality_batch
from .errors import ParameterError
from .forceset import forcesets_from_basis
from .params import Choice, Int, check_value
from .quality import grasp_quality
from .settings import ContactGeometry, GraspModel, resolve_model

__all__ = [
    "SENSITIVITY_CONE_SIDES",
    "torsion_readings",
    "sensitivity_table",
    "torsion_sensitivity",
    "rounding_study",
    "sd_study",
    "TEMPLATE_CLASSES",
    "template_alternatives",
    "crossings",
    "crossing_effect",
    "posture_variants",
    "posture_effect",
    "paper_ratio",
    "template_effect",
    "null_test_effect",
    "intuitive_variants",
    "torsion_effect",
    "cone_effect",
    "rounding_effect",
    "floor_effect",
    "effect_ranges",
]

_N = config.PAPER["sensitivity_n_per_class"]
_SEED = config.PAPER["sensitivity_seed"]
#: Cone side counts of the human cone-sensitivity study (those above a page's maximum are skipped).
SENSITIVITY_CONE_SIDES = (4, 6, 8, 12, 16, 32, 64)

#: The classes whose templates the G3 study varies (N+1 and 2N are printed by the paper).
TEMPLATE_CLASSES = (("index", "N+2"), ("index", "N+3"), ("thumb", "N+2"), ("thumb", "N+3"))


def template_alternatives(finger: str, design_class: str) -> list[tuple[int, ...]]:
    """Every termination vector of a class that extends the N+1 template, the default first.

    The N+1 template ``(1, 2, …, N, N)`` plus ``k - 1`` extra tendons (class N+k), each ending at any
    joint: every multiset of ``k - 1`` joints (index N+2: 4, N+3: 10; thumb N+2: 5, N+3: 15).
    """
    from itertools import combinations_with_replacement

    n = config.N_JOINTS[finger]
    k = {"N+1": 1, "N+2": 2, "N+3": 3}.get(design_class)
    if k is None:
        raise ParameterError(f"design_class must be N+1, N+2 or N+3 (2N has one template), got {design_class!r}")
    base = tuple(range(1, n + 1)) + (n,)
    default = tuple(config.PAPER.terminations()[finger][design_class])
    alts = [tuple(sorted(base + extra)) for extra in combinations_with_replacement(range(1, n + 1), k - 1)]
    return [default] + [t for t in dict.fromkeys(alts) if t != default]


def crossings(termination: Sequence[int], n_joints: int) -> tuple[int, ...]:
    """How many tendons cross each joint (proximal to distal) under a termination vector."""
    return tuple(sum(1 for t in termination if t >= j) for j in range(1, n_joints + 1))


def torsion_readings(grasp_model: GraspModel | None = None) -> pd.DataFrame:
    """Readings of the paper's "ratio of linear to rotational friction = 7" as ``torsion_ratio``.

    ``grasp_quality`` bounds the scaled torsion by ``lambda |tau_n| <= (mu / torsion_ratio) f_n``
    with ``lambda = 1 / ball_radius``. A physical torsional coefficient gamma (a length, ``|tau_n| <=
    gamma f_n``) is therefore the setting ``torsion_ratio = mu * ball_radius / gamma``
    (the book's {ref}`methods-torsion`).

    Parameters
    ----------
    grasp_model : GraspModel or None
        Its ``mu``, ``torsion_ratio`` (the paper's ratio, 7) and ``ball_radius`` (r, m, the torque
        scale length); ``None``: the paper scenario's.

    Returns
    -------
    DataFrame
        Columns ``reading``, ``gamma_mm`` (physical torsional coefficient, mm), ``scaled``
        (``lambda gamma``, dimensionless) and ``torsion_ratio`` (the equivalent argument of
        ``grasp_quality``).
    """
    g = resolve_model(grasp_model)
    mu, ratio, r_mm = g.mu, g.torsion_ratio, 1000.0 * g.ball_radius
    gammas = {
        "mu/7 in the scaled wrench space (default)": r_mm * mu / ratio,
        "gamma = (mu/7) mm": mu / ratio,
        "gamma = (mu/7) cm": 10.0 * mu / ratio,
        "gamma = 2.5 mm x mu (T-RO)": 2.5 * mu,
    }
    rows = [{"reading": k, "gamma_mm": g, "scaled": g / r_mm, "torsion_ratio": mu * r_mm / g}
            for k, g in gammas.items()]
    return pd.DataFrame(rows)


def sensitivity_table(grasp_model: GraspModel | None = None, *, cone_sides: Sequence[int] = SENSITIVITY_CONE_SIDES,
                      data_dir: str | Path | None = None) -> pd.DataFrame:
    """Human GQ, r_ball and CL versus the friction-pyramid linearisation.

    Parameters
    ----------
    grasp_model : GraspModel or None
        The fixed grasp settings (``mu``, ``torsion_ratio``, ``ball_radius``; its pyramid is the
        one varied); ``None``: the paper scenario's.
    cone_sides : sequence of int
        Pyramid side counts K.

    Returns
    -------
    DataFrame
        One row per (K, kind): ``cone_sides``, ``cone``, ``ball_radius_N``, ``characteristic_length_N``,
        ``grasp_quality_N``.
    """
    G = resolve_model(grasp_model)
    ifs, tfs = human.index_forceset(data_dir), human.thumb_forceset(data_dir)
    rows = []
    for K in cone_sides:
        for kind in ("inscribed", "circumscribed"):
            q = grasp_quality(ifs, tfs, G.replace(cone_sides=int(K), cone=kind))
            rows.append({"cone_sides": int(K), "cone": kind, "ball_radius_N": float(q.ball_radius),
                         "characteristic_length_N": float(q.characteristic_length),
                         "grasp_quality_N": float(q.value)})
    return pd.DataFrame(rows)


def torsion_sensitivity(grasp_model: GraspModel | None = None, *, data_dir: str | Path | None = None) -> pd.DataFrame:
    """Human r_ball, CL and GQ for each reading of the torsion ratio (:func:`torsion_readings`).

    Returns
    -------
    DataFrame
        :func:`torsion_readings` plus ``ball_radius_N``, ``characteristic_length_N``,
        ``grasp_quality_N``.
    """
    G = resolve_model(grasp_model)
    ifs, tfs = human.index_forceset(data_dir), human.thumb_forceset(data_dir)
    df = torsion_readings(G)
    res = [grasp_quality(ifs, tfs, G.replace(torsion_ratio=float(t))) for t in df["torsion_ratio"]]
    df["ball_radius_N"] = [float(q.ball_radius) for q in res]
    df["characteristic_length_N"] = [float(q.characteristic_length) for q in res]
    df["grasp_quality_N"] = [float(q.value) for q in res]
    return df



def rounding_study(n_draws: int = config.PAPER["rounding_draws"], seed: int = config.PAPER["rounding_seed"], *,
                   data_dir: str | Path | None = None, grasp_model: GraspModel | None = None) -> pd.DataFrame:
    """How much the published 2-significant-figure rounding can move the human numbers.

    Each draw adds to every printed mean an independent uniform error within half a unit of its
    last printed digit (:func:`handgrasp.human.rounding_half_units`), applies the published scaling (x4, x3) and
    recomputes MIVs and GQ. This is the spread to expect between the printed means and the
    authors' presumably unrounded specimen means.

    Parameters
    ----------
    n_draws : int
        Number of perturbed data sets.
    seed : int
        Seed of ``numpy.random.default_rng``.
    grasp_model : GraspModel or None
        The grasp model (``None``: the paper scenario's).

    Returns
    -------
    DataFrame
        One row per draw: ``index_miv``, ``thumb_miv``, ``ball_radius_N``,
        ``characteristic_length_N``, ``grasp_quality_N``.
    """
    n_draws = check_value("n_draws", n_draws, Int(0, None))
    rng = np.random.default_rng(seed)
    Bi, Bt = human.index_basis(data_dir) / human.INDEX_SCALE, human.thumb_basis(data_dir) / human.THUMB_SCALE
    hi, ht = human.rounding_half_units(data_dir)
    # the draws in the stream's order: each data set's index means, then its thumb means
    hands = [(human.INDEX_SCALE * (Bi + rng.uniform(-1, 1, Bi.shape) * hi),
              human.THUMB_SCALE * (Bt + rng.uniform(-1, 1, Bt.shape) * ht)) for _ in range(n_draws)]
    return _human_numbers(hands, grasp_model)


def _human_numbers(hands: Sequence[tuple[np.ndarray, np.ndarray]], grasp_model: GraspModel | None) -> pd.DataFrame:
    """MIVs, r_ball, CL and GQ of human hands given by their basis matrices ``(index (4, 7), thumb (3, 10))``.

    The index's fourth row is its tau_y constraint. Every hand's force sets are built in one call (bit
    for bit :meth:`ForceSet.from_basis`, interleaved index, thumb, so a bad matrix raises as it would
    hand by hand), then their grasp qualities in one batch (:func:`grasp_quality_batch`).
    """
    sets = forcesets_from_basis([m for Pi, Pt in hands for m in (Pi[:3], Pt)],
                                [c for Pi, _ in hands for c in (Pi[3:4], None)])
    pairs = list(zip(sets[0::2], sets[1::2]))
    rows = [{"index_miv": float(ifs.miv), "thumb_miv": float(tfs.miv), "ball_radius_N": float(q.ball_radius),
             "characteristic_length_N": float(q.characteristic_length), "grasp_quality_N": float(q.value)}
            for (ifs, tfs), q in zip(pairs, grasp_quality_batch(pairs, grasp_model))]
    return pd.DataFrame(rows, columns=["index_miv", "thumb_miv", "ball_radius_N", "characteristic_length_N",
                                       "grasp_quality_N"])


def sd_study(n_draws: int, seed: int | np.random.SeedSequence, *, kind: str = "specimen",
             data_dir: str | Path | None = None, grasp_model: GraspModel | None = None) -> pd.DataFrame:
    """The human grasp quality when the cadaveric basis vectors vary as their published SDs say.

    Index (VC00 Fig. 3): every component fx, fy, fz, tau_y of every muscle is drawn independently
    from N(mean, SD) at 25 % of maximal tension and scaled by 4. Thumb (P04 Table 1): only the SD of
    each vector's magnitude is published, so each muscle's vector is scaled by
    ``max(0, 1 + z SD/||F||)``, z ~ N(0, 1), its direction kept.

    Parameters
    ----------
    n_draws : int
        Number of perturbed hands (>= 0).
    seed : int or numpy.random.SeedSequence
        Seed of ``numpy.random.default_rng``.
    kind : {"specimen", "mean"}
        ``"specimen"``: the printed between-specimen SDs (how much one cadaveric hand may differ
        from the mean); ``"mean"``: SD / sqrt(specimens) (the uncertainty of the published means:
        11 index and 13 thumb specimens).
    grasp_model : GraspModel or None
        The grasp model (``None``: the paper scenario's).

    Returns
    -------
    DataFrame
        One row per draw: ``index_miv``, ``thumb_miv``, ``ball_radius_N``, ``characteristic_length_N``,
        ``grasp_quality_N``.
    """
    n_draws = check_value("n_draws", n_draws, Int(0, None))
    kind = check_value("kind", kind, Choice("specimen", "mean"))
    rng = np.random.default_rng(seed)
    mean_i = human.index_basis(data_dir) / human.INDEX_SCALE
    sd_i = human.index_basis_sd(data_dir)
    norms, sd_t = human.thumb_norms(data_dir)
    mean_t = human.thumb_basis(data_dir)
    if kind == "mean":
        sd_i = sd_i / np.sqrt(human.INDEX_SPECIMENS)
        sd_t = sd_t / np.sqrt(human.THUMB_SPECIMENS)
    # the draws in the stream's order: each hand's index components, then its thumb magnitudes
    hands = []
    for _ in range(n_draws):
        Pi = human.INDEX_SCALE * (mean_i + rng.standard_normal(mean_i.shape) * sd_i)
        scale = np.maximum(0.0, 1.0 + rng.standard_normal(norms.shape) * sd_t / norms)
        hands.append((Pi, mean_t * scale[None, :]))
    return _human_numbers(hands, grasp_model)


def _fmt_posture(p: Sequence[float]) -> str:
    return "(" + ", ".join(f"{a:g}" for a in p) + ")"


def posture_variants(step_deg: float = config.PAPER["posture_step_deg"],
                     posture: Mapping[str, Sequence[float]] | None = None) -> pd.DataFrame:
    """A grasp posture (default: the scenario's) and postures with flexion angles moved by ``+-step_deg``.

    One variant per flexion joint and sign (index MCP, PIP, DIP; thumb CMC, MP, IP flexion), plus
    "every flexion angle" +step and -step. Angles are clipped to
    :data:`handgrasp.kinematics.JOINT_LIMITS`; a variant that clipping makes equal to the default is
    dropped.

    Parameters
    ----------
    step_deg : float
        Change of the flexion angle(s) (deg, > 0).
    posture : mapping, optional
        ``{finger: angles}`` (deg) of the posture varied (the row ``"default"``); default the paper
        scenario's (:data:`handgrasp.kinematics.DEFAULT_POSTURE`).

    Returns
    -------
    DataFrame
        Columns ``variant`` (label; ``"default"`` first), ``index_posture``, ``thumb_posture``
        (tuples, deg).
    """
    step = float(step_deg)
    given = kinematics.DEFAULT_POSTURE if posture is None else posture
    base = {f: np.array([float(a) for a in kinematics.check_posture(f, given[f])], float) for f in kinematics.FINGERS}
    lim = {f: np.array(kinematics.JOINT_LIMITS[f], float) for f in kinematics.FINGERS}
    flex = {f: [i for i, t in enumerate(kinematics.JOINT_TYPES[f]) if t == "flex"] for f in kinematics.FINGERS}
    rows = [{"variant": "default", "index_posture": tuple(base["index"]), "thumb_posture": tuple(base["thumb"])}]
    seen = {(tuple(base["index"]), tuple(base["thumb"]))}

    def add(label, post):
        post = {f: np.clip(post[f], lim[f][:, 0], lim[f][:, 1]) for f in post}
        key = (tuple(post["index"]), tuple(post["thumb"]))
        if key not in seen:
            seen.add(key)
            rows.append({"variant": label, "index_posture": key[0], "thumb_posture": key[1]})

    for f in kinematics.FINGERS:
        for i in flex[f]:
            for s in (+1, -1):
                post = {g: base[g].copy() for g in base}
                post[f][i] += s * step
                add(f"{f} {kinematics.JOINT_NAMES[f][i]} {'+' if s > 0 else '-'}{step:g} deg", post)
    for s in (+1, -1):
        post = {g: base[g].copy() for g in base}
        for f in base:
            post[f][flex[f]] += s * step
        add(f"every flexion angle {'+' if s > 0 else '-'}{step:g} deg", post)
    return pd.DataFrame(rows)


def _medians(mc: pd.DataFrame) -> dict[str, float]:
    out = {f"median_{c}": float(mc.loc[mc["class"] == c, "gq"].median()) for c in structure.CLASSES
           if (mc["class"] == c).any()}
    out["median_all"] = float(mc["gq"].median())
    return out


def posture_effect(step_deg: float = config.PAPER["posture_step_deg"], *, n_per_class: int = _N, seed: int = _SEED,
                   workers: int = 1, posture: Mapping[str, Sequence[float]] | None = None,
                   grasp_model: GraspModel | None = None, index_contact: ContactGeometry | None = None,
                   thumb_contact: ContactGeometry | None = None) -> pd.DataFrame:
    """G1: intuitive-2N GQ and Monte Carlo medians at each posture of :func:`posture_variants`.

    Every posture uses the same seed, hence the same random sign matrices (admissibility does not
    depend on the posture), so the medians are paired comparisons.

    Parameters
    ----------
    step_deg : float
        See :func:`posture_variants`.
    n_per_class : int
        Designs per class of each Monte Carlo run.
    seed, workers : int
        Passed to :func:`handgrasp.montecarlo.run_monte_carlo`.
    posture : mapping, optional
        The posture varied (:func:`posture_variants`; default the paper scenario's).
    grasp_model : GraspModel or None
        The grasp model (``None``: the paper scenario's).
    index_contact, thumb_contact : ContactGeometry or None
        The fingers' contact geometry (``None``: the paper scenario's).

    Returns
    -------
    DataFrame
        :func:`posture_variants` plus ``intuitive_2n_gq``, ``median_<class>`` and ``median_all`` (N).
    """
    var = posture_variants(step_deg, posture)
    ii, it = robot.intuitive_2n("index"), robot.intuitive_2n("thumb")
    # the same designs in every posture (paired): drawn once
    routings = montecarlo.draw_routings(n_per_class=n_per_class, seed=seed, workers=workers, progress=False)
    rows = []
    for _, v in var.iterrows():
        q, _, _ = robot.hand_quality(ii, it, index_posture=v["index_posture"], thumb_posture=v["thumb_posture"],
                                     grasp_model=grasp_model, index_contact=index_contact,
                                     thumb_contact=thumb_contact)
        mc = montecarlo.run_monte_carlo(n_per_class=n_per_class, seed=seed, workers=workers, progress=False,
                                        index_posture=v["index_posture"], thumb_posture=v["thumb_posture"],
                                        grasp_model=grasp_model, index_contact=index_contact,
                                        thumb_contact=thumb_contact, routings=routings)
        rows.append({"intuitive_2n_gq": float(q.value), **_medians(mc)})
    out = pd.concat([var, pd.DataFrame(rows)], axis=1)
    out["index_posture"] = out["index_posture"].map(_fmt_posture)
    out["thumb_posture"] = out["thumb_posture"].map(_fmt_posture)
    return out


def paper_ratio(mc: pd.DataFrame) -> pd.DataFrame:
    """Ours / paper class medians of a Monte Carlo table (e.g. the cached paper-scale study).

    Returns
    -------
    DataFrame
        ``class``, ``ours_median_N``, ``paper_median_N`` (IJRR Fig. 6, digitised), ``ratio``.
    """
    paper = published.fig6()
    paper = paper[paper["quantity"] == "original Monte Carlo box"].set_index("class")["median_N"]
    rows = []
    for c in structure.CLASSES:
        ours = float(mc.loc[mc["class"] == c, "gq"].median())
        rows.append({"class": c, "ours_median_N": ours, "paper_median_N": float(paper[c]),
                     "ratio": ours / float(paper[c])})
    return pd.DataFrame(rows)


def template_effect(*, n_per_class: int = _N, seed: int = _SEED, workers: int = 1,
                    classes: Sequence[tuple[str, str]] = TEMPLATE_CLASSES, grasp_model: GraspModel | None = None,
                    index_contact: ContactGeometry | None = None, thumb_contact: ContactGeometry | None = None
                    ) -> pd.DataFrame:
    """G3: GQ of random designs of a class for every termination vector of one finger.

    For each ``(finger, class)``, every :func:`template_alternatives` vector replaces the default
    template of that finger (the other finger keeps its default), and ``n_per_class`` random
    designs are drawn with the same seed (paired draws).

    Returns
    -------
    DataFrame
        ``finger``, ``class``, ``termination`` (string; the default first within each class),
        ``default`` (bool), ``crossings`` (tendons across each joint, proximal to distal, as a
        string), ``cross_j1`` … ``cross_j5`` (the same as numbers; NaN past the finger's joints),
        ``median_N``, ``q1_N``, ``q3_N``, ``floors_met`` (fraction).
    """
    rows = []
    for finger, cls in classes:
        n = config.N_JOINTS[finger]
        alts = template_alternatives(finger, cls)
        for i, t in enumerate(alts):
            mc = montecarlo.run_monte_carlo(n_per_class=n_per_class, classes=(cls,), seed=seed, workers=workers,
                                            progress=False, terminations={finger: {cls: tuple(t)}},
                                            grasp_model=grasp_model, index_contact=index_contact,
                                            thumb_contact=thumb_contact)
            g = mc["gq"].astype(float)
            c = crossings(t, n)
            rows.append({"finger": finger, "class": cls, "termination": ",".join(map(str, t)), "default": i == 0,
                         "crossings": "/".join(map(str, c)),
                         **{f"cross_j{j + 1}": (float(c[j]) if j < n else float("nan")) for j in range(5)},
                         "median_N": float(g.median()), "q1_N": float(g.quantile(0.25)),
                         "q3_N": float(g.quantile(0.75)), "floors_met": float(mc["floors_met"].astype(bool).mean())})
    return pd.DataFrame(rows)


def crossing_effect(templates: pd.DataFrame) -> pd.DataFrame:
    """G3 by joint: the median GQ against the number of tendons crossing each joint.

    For every ``(finger, class, joint)``, the least-squares slope of ``median_N`` on the number of
    tendons crossing that joint over the class's termination vectors (N per extra tendon), and the
    medians of the vectors with the fewest and the most crossings there.

    Returns
    -------
    DataFrame
        ``finger``, ``class``, ``joint`` (1 = proximal), ``crossings_min``, ``crossings_max``,
        ``median_at_min_N``, ``median_at_max_N`` (mean over the vectors with that count),
        ``slope_N_per_tendon`` (NaN when the count never changes).
    """
    rows = []
    for (finger, cls), g in templates.groupby(["finger", "class"], sort=False):
        for j in range(1, config.N_JOINTS[finger] + 1):
            x = g[f"cross_j{j}"].to_numpy(float)
            y = g["median_N"].to_numpy(float)
            lo, hi = float(x.min()), float(x.max())
            slope = float(np.polyfit(x, y, 1)[0]) if hi > lo else float("nan")
            rows.append({"finger": finger, "class": cls, "joint": j, "crossings_min": lo, "crossings_max": hi,
                         "median_at_min_N": float(y[x == lo].mean()), "median_at_max_N": float(y[x == hi].mean()),
                         "slope_N_per_tendon": slope})
    return pd.DataFrame(rows)


def null_test_effect(*, n_per_class: int = _N, seed: int = _SEED, workers: int = 1,
                     grasp_model: GraspModel | None = None, index_contact: ContactGeometry | None = None,
                     thumb_contact: ContactGeometry | None = None) -> pd.DataFrame:
    """G4: Monte Carlo medians with the LP (default) and the paper-literal SVD positive-null test.

    Returns
    -------
    DataFrame
        ``null_test`` ("lp", "svd"), ``median_<class>``, ``median_all`` (N).
    """
    rows = []
    for test in ("lp", "svd"):
        mc = montecarlo.run_monte_carlo(n_per_class=n_per_class, seed=seed, workers=workers, progress=False,
                                        null_test=test, grasp_model=grasp_model, index_contact=index_contact,
                                        thumb_contact=thumb_contact)
        rows.append({"null_test": test, **_medians(mc)})
    return pd.DataFrame(rows)


def intuitive_variants(grasp_model: GraspModel | None = None, **geometry: Any) -> dict[str, float]:
    """G5: GQ (N) of the intuitive 2N hand, ``{"ijrr": ..., "asb12": ...}`` (:func:`robot.intuitive_2n`).

    ``geometry``: postures and contacts, as the keywords of :func:`handgrasp.robot.hand_quality`.
    """
    out = {}
    for v in robot.INTUITIVE_VARIANTS:
        q, _, _ = robot.hand_quality(robot.intuitive_2n("index", v), robot.intuitive_2n("thumb", v),
                                     grasp_model=grasp_model, **geometry)
        out[v] = float(q.value)
    return out


def torsion_effect(grasp_model: GraspModel | None = None) -> pd.DataFrame:
    """G6: human r_ball, CL, GQ for each reading of the torsion ratio (default reading first).

    :func:`torsion_sensitivity` with the given (default: the paper's) grasp model.
    """
    return torsion_sensitivity(grasp_model)


def cone_effect(grasp_model: GraspModel | None = None, *, sides: Sequence[int] = (8, 32)) -> pd.DataFrame:
    """G7: human GQ for each pyramid in ``sides`` x (inscribed, circumscribed).

    ``cone_sides`` and ``cone`` name the default pyramid (flagged in column ``default``). The pyramid
    phase is not varied: :func:`handgrasp.grasp_quality` has no phase option.

    Returns
    -------
    DataFrame
        :func:`sensitivity_table` rows plus ``default`` (bool).
    """
    G = resolve_model(grasp_model)
    ks = sorted(set(int(k) for k in sides) | {G.cone_sides})
    t = sensitivity_table(G, cone_sides=ks)
    t["default"] = (t["cone_sides"] == G.cone_sides) & (t["cone"] == G.cone)
    return t


def rounding_effect(n_draws: int = config.PAPER["rounding_draws"], seed: int = config.PAPER["rounding_seed"],
                    grasp_model: GraspModel | None = None) -> dict[str, float]:
    """G9: spread of the human GQ over perturbed cadaveric means (:func:`rounding_study`).

    Returns
    -------
    dict
        ``n_draws``, ``gq_sd``, ``gq_lo`` / ``gq_hi`` (2.5 / 97.5 % quantiles), ``gq_min``, ``gq_max``
        (N); NaN when ``n_draws`` is 0.
    """
    d = rounding_study(n_draws, seed, grasp_model=grasp_model)
    q = d["grasp_quality_N"].astype(float)
    if not len(q):
        return {"n_draws": 0.0, **{k: float("nan") for k in ("gq_sd", "gq_lo", "gq_hi", "gq_min", "gq_max")}}
    return {"n_draws": float(len(q)), "gq_sd": float(q.std()), "gq_lo": float(q.quantile(0.025)),
            "gq_hi": float(q.quantile(0.975)), "gq_min": float(q.min()), "gq_max": float(q.max())}


def floor_effect(mc: pd.DataFrame) -> pd.DataFrame:
    """G11: per class (and ``"all"``), the fraction meeting both MIV floors, and the medians.

    The medians are given for all designs and for only those meeting both floors.

    Returns
    -------
    DataFrame
        ``class``, ``n``, ``floors_met`` (fraction), ``median_all_N``, ``median_floors_met_N``
        (NaN if none meets them).
    """
    rows = []
    for c in structure.CLASSES + ("all",):
        sub = mc if c == "all" else mc[mc["class"] == c]
        ok = sub["floors_met"].astype(bool)
        rows.append({"class": c, "n": int(len(sub)), "floors_met": float(ok.mean()),
                     "median_all_N": float(sub["gq"].median()),
                     "median_floors_met_N": float(sub.loc[ok, "gq"].median()) if ok.any() else float("nan")})
    return pd.DataFrame(rows)


def effect_ranges(*, posture: pd.DataFrame, templates: pd.DataFrame, null_tests: pd.DataFrame,
                  intuitive: Mapping[str, float], torsion: pd.DataFrame, cone: pd.DataFrame,
                  rounding: Mapping[str, float], floors: pd.DataFrame,
                  contact: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per quantified effect: the default value and the range over the alternatives.

    Returns
    -------
    DataFrame
        ``gap``, ``quantity``, ``default_N``, ``low_N``, ``high_N`` (over the default and all
        alternatives), ``low_pct``, ``high_pct`` (relative to the default, %). ``contact`` (optional)
        is :func:`handgrasp.study.run_variants` of the contact-geometry variants.
    """
    rows = []

    def add(gap, quantity, default, values):
        v = np.asarray([default] + [x for x in values if np.isfinite(x)], float)
        rows.append({"gap": gap, "quantity": quantity, "default_N": float(default), "low_N": float(v.min()),
                     "high_N": float(v.max())})

    add("G1", "intuitive 2N GQ, postures", posture["intuitive_2n_gq"].iloc[0], posture["intuitive_2n_gq"].iloc[1:])
    add("G1", "random-design median GQ, postures", posture["median_all"].iloc[0], posture["median_all"].iloc[1:])
    if contact is not None:  # whole studies (handgrasp.study.run_variants), default first
        for key, what in (("mc_median", "random-design median GQ"), ("step2_max", "best optimised GQ")):
            add("G1", f"{what}, contact geometry", contact[key].iloc[0], contact[key].iloc[1:])
    for (finger, cls), g in templates.groupby(["finger", "class"], sort=False):
        add("G3", f"{cls} median GQ, {finger} {cls} templates", g["median_N"].iloc[0], g["median_N"].iloc[1:])
    add("G4", "random-design median GQ, LP vs SVD test", null_tests["median_all"].iloc[0],
        null_tests["median_all"].iloc[1:])
    add("G5", "intuitive 2N GQ, IJRR vs ASB12", intuitive["ijrr"], [intuitive["asb12"]])
    add("G6", "human GQ, torsion readings", torsion["grasp_quality_N"].iloc[0], torsion["grasp_quality_N"].iloc[1:])
    dflt = cone.loc[cone["default"], "grasp_quality_N"]
    add("G7", "human GQ, pyramid sides / kind", float(dflt.iloc[0]), cone.loc[~cone["default"], "grasp_quality_N"])
    human_gq = float(torsion["grasp_quality_N"].iloc[0])
    add("G9", "human GQ, rounding (95 % of draws)", human_gq, [rounding["gq_lo"], rounding["gq_hi"]])
    allrow = floors[floors["class"] == "all"].iloc[0]
    add("G11", "random-design median GQ, floor-meeting only", allrow["median_all_N"], [allrow["median_floors_met_N"]])
    df = pd.DataFrame(rows)
    df["low_pct"] = 100.0 * (df["low_N"] / df["default_N"] - 1.0)
    df["high_pct"] = 100.0 * (df["high_N"] / df["default_N"] - 1.0)
    return df
