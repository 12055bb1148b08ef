"""The scenario home: every parameter of the package, its rule and meaning, and the parameter files.

A **scenario** is one complete set of parameter values: the grasp model, the human and robot
fingers, the study and the settings of the book's pages. Its values live in YAML parameter files
(``params/paper.yaml`` is the paper's scenario; ``params/quick.yaml`` and ``params/test.yaml``
shrink its sizes). A file may hold any subset of the parameters plus ``base: <name or path>``;
the rest come from the base (default ``paper``). Every value goes through one validation path,
:func:`handgrasp.params.validate` with the rules of :data:`SPEC`, whether it comes from a file,
the command line (``-p NAME VALUE``), papermill (``-p``/``-f``) or a function call.

The library takes its defaults from the paper's scenario, :data:`PAPER`: change
``params/paper.yaml`` and every default follows. Modules read them through the helpers below
(:data:`MIV_FLOOR`, :data:`TENSION_SUM`, :func:`posture`, :func:`terminations`; the grasp model
and the contact geometry as the value objects of :mod:`handgrasp.settings`) rather than typing
numbers: a library parameter named after a scenario parameter defaults to ``None`` (= this
scenario's value, resolved where the value is checked) or to a value read from here, never to a
literal (``tests/test_single_source.py``). What the paper *prints* (its claims, figure
statistics, routings) is read from ``data/`` through :mod:`handgrasp.published`.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import numbers
import types
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .errors import ParameterError
from .params import Bool, Choice, Int, Real, Rule, Str, describe_value, validate
from .paths import PARAMS_DIR
from .yamlio import Span, YAMLInputError, kind_of, load_yaml

__all__ = [
    "Param",
    "SPEC",
    "FINGERS",
    "N_JOINTS",
    "JOINT_LIMITS",
    "CLASSES",
    "GRASP_KEYS",
    "POSTURE_KEYS",
    "ROBOT_KEYS",
    "STUDY_KEYS",
    "MODEL_KEYS",
    "NOTEBOOKS",
    "TERMINATION_PRESETS",
    "DEFAULT_TERMINATIONS",
    "Scenario",
    "load",
    "read_file",
    "notebook",
    "PAPER",
    "floors_of",
    "CONTACT_KEYS",
    "FINGER_CONTACT_KEYS",
    "check",
    "MIV_FLOOR",
    "TENSION_SUM",
    "posture",
    "terminations",
    "check_termination",
]

#: The two digits of the pinch, and their numbers of joints (IJRR section 2.2).
FINGERS = ("index", "thumb")
N_JOINTS = {"index": 4, "thumb": 5}
#: Tendon classes of the study (IJRR section 2.3.1), N = number of joints.
CLASSES = ("N+1", "N+2", "N+3", "2N")


# --------------------------------------------------------------------------------------------
# termination vectors: the rule that makes a template (used by the scenario and by structure)

def check_termination(t: Any, n_joints: int | None = None) -> tuple[int, ...]:
    """Validate a termination vector and return it as a tuple of int.

    A termination vector ``t`` (length m) gives, for each tendon, the last joint (1-based) it
    crosses: tendon j crosses joints 1..t_j. Rules: non-decreasing, values in 1..N, at least two
    tendons ending at the last joint N (one flexor, one extensor), and m >= N + 1 tendons
    (Lee & Tsai 1991).

    Raises
    ------
    ParameterError
        Naming the broken rule.
    """
    if isinstance(t, (str, bytes)) or not hasattr(t, "__len__"):
        raise ParameterError(f"termination vector must be a sequence of integers, got {t!r}")
    vals = list(t)
    if not vals or any(isinstance(v, bool) or not isinstance(v, numbers.Integral) for v in vals):
        raise ParameterError(f"termination vector must be a non-empty sequence of integers, got {t!r}")
    vals = [int(v) for v in vals]
    n = max(vals) if n_joints is None else int(n_joints)
    if min(vals) < 1 or max(vals) > n:
        raise ParameterError(f"termination vector entries must lie in 1..{n} (joints), got {tuple(vals)}")
    if any(b < a for a, b in zip(vals, vals[1:])):
        raise ParameterError(f"termination vector must be non-decreasing (tendons ordered by last joint), "
                             f"got {tuple(vals)}")
    if vals.count(n) < 2:
        raise ParameterError(f"termination vector {tuple(vals)}: at least two tendons must end at the last "
                             f"joint {n} (one flexor and one extensor)")
    if len(vals) < n + 1:
        raise ParameterError(f"termination vector {tuple(vals)}: m = {len(vals)} tendons < N + 1 = {n + 1}; "
                             "N joints need at least N + 1 tendons (Lee & Tsai 1991)")
    return tuple(vals)


#: Named template tables ``{finger: {class: termination vector}}``.
#:
#: ``figures`` (the default): every extra tendon ends just proximal of the last joint, the next
#: one a joint further proximal, and so on: N+1 ends (…, N, N), N+2 (…, N−1, N−1, N, N),
#: N+3 (…, N−2, N−2, N−1, N−1, N, N). It reproduces every template the papers draw or print: the
#: index N+1 of IJRR Fig. 3 and Fig. 7b, the index N+3 of Fig. 7a and of both Fig. 9 results, the
#: thumb N+3 of both Fig. 9 results (two tendons across the IP, four across the MP flexion, six
#: across the MP ab-ad, seven across the CMC flexion: ``data/paper_routings.csv``) and the 2N of
#: the intuitive design (IJRR Fig. 6); the N+2 templates follow from the same rule (no N+2 design
#: is drawn).
#:
#: ``spread``: the earlier reading, the printed index N+1 and 2N and, for the other classes, "spread
#: the extra tendons from proximal to distal". Its thumb N+3 ``(1,2,2,3,3,4,5,5)`` contradicts
#: Fig. 9 (one tendon ends at joint 4, two at joint 2).
TERMINATION_PRESETS: dict[str, dict[str, dict[str, tuple[int, ...]]]] = {
    "figures": {
        "index": {"N+1": (1, 2, 3, 4, 4), "N+2": (1, 2, 3, 3, 4, 4), "N+3": (1, 2, 2, 3, 3, 4, 4),
                  "2N": (1, 1, 2, 2, 3, 3, 4, 4)},
        "thumb": {"N+1": (1, 2, 3, 4, 5, 5), "N+2": (1, 2, 3, 4, 4, 5, 5), "N+3": (1, 2, 3, 3, 4, 4, 5, 5),
                  "2N": (1, 1, 2, 2, 3, 3, 4, 4, 5, 5)},
    },
    "spread": {
        "index": {"N+1": (1, 2, 3, 4, 4), "N+2": (1, 2, 2, 3, 4, 4), "N+3": (1, 2, 2, 3, 3, 4, 4),
                  "2N": (1, 1, 2, 2, 3, 3, 4, 4)},
        "thumb": {"N+1": (1, 2, 3, 4, 5, 5), "N+2": (1, 2, 2, 3, 4, 5, 5), "N+3": (1, 2, 2, 3, 3, 4, 5, 5),
                  "2N": (1, 1, 2, 2, 3, 3, 4, 4, 5, 5)},
    },
}
#: The preset a partial ``terminations`` table is completed from.
DEFAULT_TERMINATIONS = "figures"
_CLASS_SIZE = {"N+1": 1, "N+2": 2, "N+3": 3}


def _resolve_terminations(value: Any) -> dict[str, dict[str, tuple[int, ...]]]:
    """A preset name or a ``{finger: {class: t}}`` table (partial tables complete :data:`DEFAULT_TERMINATIONS`)."""
    if isinstance(value, str):
        if value not in TERMINATION_PRESETS:
            raise ValueError
        return {f: dict(tab) for f, tab in TERMINATION_PRESETS[value].items()}
    if not isinstance(value, Mapping) or not set(value) <= set(FINGERS):
        raise ValueError
    base = TERMINATION_PRESETS[DEFAULT_TERMINATIONS]
    out = {f: dict(base[f]) for f in FINGERS}
    for finger, table in value.items():
        if not isinstance(table, Mapping) or not set(table) <= set(CLASSES):
            raise ValueError
        for cls, t in table.items():
            tt = check_termination(t, N_JOINTS[finger])
            n = N_JOINTS[finger]
            want = 2 * n if cls == "2N" else n + _CLASS_SIZE[cls]
            if len(tt) != want:
                raise ParameterError(f"terminations: {finger} {cls} needs {want} tendons, got {tt}")
            out[finger][cls] = tt
    return out


class Terminations(Rule):
    """A template preset name, or a table ``{finger: {class: termination vector}}``."""

    def describe(self) -> str:
        """What is allowed, in words."""
        return ("one of " + ", ".join(repr(k) for k in TERMINATION_PRESETS)
                + ", or a mapping {index|thumb: {N+1|N+2|N+3|2N: [last joint of each tendon, ...]}}")

    def check(self, value: Any) -> Any:
        """The preset name as given, or the table with every termination vector as a list."""
        _resolve_terminations(value)  # raises ValueError / ParameterError
        if isinstance(value, str):
            return value
        return {f: {c: list(check_termination(t)) for c, t in tab.items()} for f, tab in value.items()}


# --------------------------------------------------------------------------------------------
# the parameters

@dataclass(frozen=True)
class Param:
    """One scenario parameter: its validation rule, meaning, unit and group."""

    rule: Rule
    doc: str
    unit: str = ""
    group: str = "page"


#: Joint limits (deg) of the Shadow Dexterous Hand, (low, high) per joint proximal to distal:
#: index FFJ4..FFJ1, thumb THJ5..THJ1 (the robot's posture must stay inside them).
JOINT_LIMITS = {
    "index": ((-20.0, 20.0), (-15.0, 90.0), (0.0, 90.0), (0.0, 90.0)),
    "thumb": ((-60.0, 60.0), (0.0, 70.0), (-12.0, 12.0), (-40.0, 40.0), (-15.0, 90.0)),
}
#: Parameter names of each finger's posture angles (deg), proximal to distal.
POSTURE_KEYS = {
    "index": ("index_ab", "index_mcp", "index_pip", "index_dip"),
    "thumb": ("thumb_cmc_ab", "thumb_cmc_flex", "thumb_mp_ab", "thumb_mp_flex", "thumb_ip"),
}
_POSTURE_DOC = {
    "index_ab": "index MCP ab-adduction angle", "index_mcp": "index MCP flexion angle",
    "index_pip": "index PIP flexion angle", "index_dip": "index DIP flexion angle",
    "thumb_cmc_ab": "thumb CMC ab-adduction angle", "thumb_cmc_flex": "thumb CMC flexion angle",
    "thumb_mp_ab": "thumb MP ab-adduction angle", "thumb_mp_flex": "thumb MP flexion angle",
    "thumb_ip": "thumb IP flexion angle",
}

_SEED = Int(0, 2**63 - 1)

SPEC: dict[str, Param] = {
    # grasp model
    "mu": Param(Real(0.0, 5.0), "Coulomb friction coefficient of both fingertips (0: no friction, degenerate)",
                "", "grasp"),
    # beyond 1e6 the torsion axis of the wrench space is so thin against the others that the 6-D
    # volume loses digits (1e10: 32 % off the exact 1/ratio law); inf is the exact limit
    "torsion_ratio": Param(Real(1e-4, 1e6, allow_inf=True),
                           "ratio of linear to rotational friction, mu_rot = mu / ratio in the lambda-scaled "
                           "wrench space (inf: no torsion, degenerate)", "", "grasp"),
    "cone_sides": Param(Int(3, 512), "facets of the linearised friction cone", "", "grasp"),
    "cone": Param(Choice("inscribed", "circumscribed"), "friction pyramid inside or around the Coulomb cone",
                  "", "grasp"),
    "ball_radius": Param(Real(0.001, 1.0), "object (ball) radius, also the torque scale length lambda = 1/r",
                         "m", "grasp"),
    # human
    "human_thumb_posture": Param(Choice("opposition"), "thumb posture of the human moment arms (VC03)",
                                 "", "human"),
    # robot
    "tension_sum_index": Param(Real(0.0, 1e5, open_low=True), "sum of the index's maximal tendon tensions",
                               "N", "robot"),
    "tension_sum_thumb": Param(Real(0.0, 1e5, open_low=True), "sum of the thumb's maximal tendon tensions",
                               "N", "robot"),
    "miv_floor_index": Param(Real(0.0, 1e5), "smallest index MIV an optimised design may have", "N", "robot"),
    "miv_floor_thumb": Param(Real(0.0, 1e5), "smallest thumb MIV an optimised design may have", "N", "robot"),
    **{k: Param(Real(*lim), _POSTURE_DOC[k], "deg", "robot")
       for f in FINGERS for k, lim in zip(POSTURE_KEYS[f], JOINT_LIMITS[f])},
    **{k: Param(rule, f"robot {f} {doc}", unit, "robot")
       for f in FINGERS for k, (rule, doc, unit) in zip(
           (f"{f}_contact_position", f"{f}_contact_tilt_deg"),
           ((Real(0.0, 1.0, open_low=True), "contact point along the distal link, fraction of its length from "
             "the last joint (1 = its end)", ""),
            (Real(-60.0, 60.0), "contact normal turned toward the fingertip about the distal lateral axis",
             "deg")))},
    "terminations": Param(Terminations(), "templates of the tendon classes (termination vectors)", "", "robot"),
    "null_test": Param(Choice("lp", "linprog", "svd"), "test of 'a strictly positive null vector exists' "
                       "(admissibility)", "", "robot"),
    # study
    "seed": Param(_SEED, "root seed of every random stream of the study", "", "study"),
    "n_per_class": Param(Int(1, 100000), "random (index, thumb) designs per tendon class", "", "study"),
    "n_top": Param(Int(1, 1000), "structure matrices of highest MIV per finger that are crossed over", "", "study"),
    "n_designs": Param(Int(1, 10**6), "crossed designs of highest grasp quality that are optimised", "", "study"),
    "unique_structures": Param(Bool(), "a structure matrix drawn twice counts once in the crossover", "", "study"),
    "require_floors": Param(Bool(), "rank crossed designs meeting both MIV floors first", "", "study"),
    "n_iter_centres": Param(Int(0, 100000), "step 1 (joint centres): iterations per finger", "", "study"),
    "n_iter_tensions": Param(Int(0, 100000), "step 2 (maximal tensions): iterations per finger", "", "study"),
    "sigma_centres": Param(Real(0.0, 0.5, open_low=True), "step 1 proposal SD, fraction of the joint diameter",
                           "", "study"),
    "sigma_tensions": Param(Real(0.0, 0.5, open_low=True), "step 2 proposal SD, fraction of the tension sum",
                            "", "study"),
    "nonnegativity": Param(Choice("iterate", "reject"), "step 2: handling of a tension pushed below 0", "",
                           "study"),
    "max_rounds": Param(Int(1, 10000), "step 2: reflection/projection rounds of 'iterate'", "", "study"),
    "min_relative_gain": Param(Real(0.0, 1e-3), "smallest relative GQ rise a greedy step accepts", "", "study"),
    "finger_order": Param(Choice("index,thumb", "thumb,index"), "order in which the fingers are optimised", "",
                          "study"),
    "convergence_design": Param(Int(0, 10**6), "Fig. 8: the optimised design whose index finger is studied", "",
                                "study"),
    "n_random_starts": Param(Int(0, 1000), "Fig. 8a: random starts of the step-1 chain", "", "study"),
    "n_tension_seeds": Param(Int(1, 1000), "Fig. 8: seeds of the step-2 chain", "", "study"),
    "gain_iteration": Param(Int(0, 10**6), "iteration at which the share of the gain is measured", "", "study"),
    "max_redraws": Param(Int(1, 10**7), "Fig. 8a: redraws of a start that violates an MIV floor", "", "study"),
    "checkpoint_every": Param(Int(0, 10**6), "iterations between mid-chain checkpoints (0: none); no effect "
                              "on results", "", "study"),
    "band_seeds": Param(Int(1, 1000), "root seeds of the seed band: the study is rerun with seed, seed + 1, …, "
                        "seed + band_seeds − 1 (1: no band)", "", "study"),
    "human_sd_draws": Param(Int(0, 10**6), "draws of the human basis vectors within their published SDs, per "
                            "reading of the SD (specimen spread, standard error of the mean)", "", "study"),
    "human_sd_seed": Param(_SEED, "seed of the human SD draws", "", "study"),
    "diagnostic_iterations": Param(Int(0, 100000), "step-2 diagnostics: iterations per finger of the long "
                                   "chains", "", "study"),
    "diagnostic_sigma_tensions": Param(Real(0.0, 0.5, open_low=True), "step-2 diagnostics: proposal SD of the "
                                       "small-step variant, fraction of the tension sum", "", "study"),
    # pages
    "load_maintained": Param(Real(0.0, 1e6, open_low=True), "Fig. 1e: test load the grasp holds", "N"),
    "load_failed": Param(Real(0.0, 1e6, open_low=True), "Fig. 1e: test load it does not hold", "N"),
    "sensitivity_max_cone_sides": Param(Int(4, 512), "largest pyramid of the human cone study"),
    "rounding_draws": Param(Int(0, 100000), "perturbed data sets of the rounding study"),
    "rounding_seed": Param(_SEED, "seed of the rounding study"),
    "sensitivity_n_per_class": Param(Int(1, 10000), "designs per class of the assumptions page's Monte Carlo runs"),
    "sensitivity_seed": Param(_SEED, "root seed of those runs"),
    "posture_step_deg": Param(Real(0.0, 45.0, open_low=True), "flexion-angle change of the G1 postures", "deg"),
    "example_signs": Param(Str(), "admissibility page: a sign matrix, rows of +/-/0 joined by '/'"),
    "u_example": Param(Real(-1.0, 1.0), "admissibility page: a centre shift to try"),
    "procedure_finger": Param(Choice(*FINGERS), "Fig. 3: finger whose random fill is traced"),
    "procedure_class": Param(Choice(*CLASSES), "Fig. 3: its tendon class"),
    "procedure_seed": Param(_SEED, "Fig. 3: seed of the traced draws"),
    "joint_centre_finger": Param(Choice(*FINGERS), "Fig. 4: finger of the drawn joint"),
    "joint_centre_joint": Param(Int(0, 4), "Fig. 4: joint row (0 = proximal)"),
    "joint_centre_seed": Param(_SEED, "Fig. 4: seed of the drawn proposal"),
    "joint_centre_shift": Param(Real(-1.0, 1.0), "Fig. 4: a larger centre shift, for legibility"),
    "tension_demo_total": Param(Real(0.0, 1e5, open_low=True), "Fig. 5: tension sum of the example", "N"),
    "tension_demo_flexor_arm_mm": Param(Real(0.0, 100.0, open_low=True), "Fig. 5: flexor moment arm", "mm"),
    "tension_demo_extensor_arm_mm": Param(Real(0.0, 100.0, open_low=True), "Fig. 5: extensor moment arm", "mm"),
    "tension_demo_start": Param(Real(0.0, 1.0, open_low=True), "Fig. 5: starting flexor share of the sum"),
    "tension_demo_sigma": Param(Real(0.0, 0.5, open_low=True), "Fig. 5: proposal SD / sum"),
    "tension_demo_iterations": Param(Int(1, 10000), "Fig. 5: iterations"),
    "tension_demo_seed": Param(_SEED, "Fig. 5: seed"),
    "convergence_dim_x": Param(Int(0, 3), "Fig. 8a: joint centre on the horizontal axis"),
    "convergence_dim_y": Param(Int(0, 3), "Fig. 8a: joint centre on the vertical axis"),
    "design": Param(Str(), "evaluate-your-own-design page: the hand-design file (YAML, handgrasp.design; a "
                    "relative path is taken from the repository root)"),
    "other_reading": Param(Choice(*TERMINATION_PRESETS), "results chapter: the template preset whose whole "
                           "study is shown beside the scenario's"),
    "timing_digits": Param(Int(0, 3), "environment page: decimals of the build-time table"),
    "show_all_locked": Param(Bool(), "environment page: list every locked package"),
    # the design search (handgrasp.search; `handgrasp search`)
    "search_seed": Param(_SEED, "root seed of the design search's optimisers (the greedy baseline uses the "
                         "study's seeds seed, seed + 1, …)", "", "search"),
    "search_budget": Param(Int(1, 10**9), "grasp-quality evaluations given to each optimiser (the same for "
                           "all)", "", "search"),
    "search_greedy_restarts": Param(Int(1, 10**4), "greedy baseline: independent runs of the paper's protocol "
                                    "(Monte Carlo, crossover, step 1, step 2) sharing its budget", "", "search"),
    "search_restarts": Param(Int(1, 10**4), "local search: independent restarts sharing its budget", "",
                             "search"),
    "search_screen_share": Param(Real(0.0, 0.9, open_low=True), "local search: share of a restart's budget "
                                 "spent on random admissible routings (centred joints, equal tensions)", "",
                                 "search"),
    "search_starts": Param(Int(1, 4096), "local search: best screened routings entering the successive halving",
                           "", "search"),
    "search_anneal_share": Param(Real(0.0, 0.9), "local search: share of a restart's budget spent annealing "
                                 "over routings (one-sign flips) after the halving (0: none)", "", "search"),
    "search_flip_evals": Param(Int(1, 10**6), "local search: evaluations of the local solve after one routing "
                               "flip", "", "search"),
    "search_t_start": Param(Real(0.0, 1e3, open_low=True), "routing annealing: first temperature (GQ units)",
                            "N", "search"),
    "search_t_end": Param(Real(0.0, 1e3, open_low=True), "routing annealing: last temperature (≤ "
                          "search_t_start)", "N", "search"),
    "search_solver": Param(Choice("direct", "cobyla"), "local search: solver of the continuous part (tensions and "
                           "centres under the MIV floors): 'direct', a derivative-free direct search in plain Python "
                           "floats (no BLAS: the same bits on every CPU); 'cobyla', scipy's COBYLA (its result "
                           "depends on the BLAS kernel; kept for comparisons)", "", "search"),
    "search_rhobeg": Param(Real(0.0, 10.0, open_low=True), "local search: first trust-region radius of COBYLA "
                           "(log-tension and joint-centre units)", "", "search"),
    "search_top": Param(Int(1, 1000), "best designs (distinct routings) kept in search.json", "", "search"),
    "search_curve_points": Param(Int(2, 10**4), "points of each GQ-versus-evaluations curve", "", "search"),
    # calibration of the unpublished robot inputs (handgrasp calibrate)
    "calibration_seed": Param(_SEED, "root seed of the calibration's differential evolution", "", "calibration"),
    "calibration_population": Param(Int(4, 10**4), "differential evolution: candidate inputs per generation "
                                    "(the first is the scenario's own inputs)", "", "calibration"),
    "calibration_generations": Param(Int(1, 10**5), "differential evolution: generations after the first",
                                     "", "calibration"),
    "calibration_near_J": Param(Real(0.0, 100.0, open_low=True), "identifiability: inputs whose objective lies "
                                "within this of the best fit count as fitting as well (0.05: every one of the 16 "
                                "residuals moving by 5.7 % at once)", "", "calibration"),
    "calibration_spread_points": Param(Int(0, 100), "identifiability: near-best candidates, far apart, at which the "
                                       "whole study runs again (the spread of the held-out predictions)", "",
                                       "calibration"),
}

GRASP_KEYS = tuple(k for k, p in SPEC.items() if p.group == "grasp")
ROBOT_KEYS = tuple(k for k, p in SPEC.items() if p.group == "robot")
STUDY_KEYS = tuple(k for k, p in SPEC.items() if p.group == "study")
#: Everything the study's results depend on (grasp model, robot fingers, study settings).
MODEL_KEYS = GRASP_KEYS + ROBOT_KEYS + STUDY_KEYS

#: The parameters each notebook uses (shown on its page, hashed into its figures' provenance).
NOTEBOOKS: dict[str, tuple[str, ...]] = {
    "table1_joint_diameters": ("human_thumb_posture",),
    "fig1_human_hand": GRASP_KEYS + ("load_maintained", "load_failed"),
    "human_sensitivity": GRASP_KEYS + ("sensitivity_max_cone_sides", "rounding_draws", "rounding_seed"),
    "fig2_posture": GRASP_KEYS + ROBOT_KEYS,
    "fig3_procedure": ("procedure_finger", "procedure_class", "procedure_seed", "null_test", "terminations"),
    "admissibility": ("example_signs", "u_example"),
    "fig6a_monte_carlo": MODEL_KEYS,
    "fig7_routings": MODEL_KEYS,
    "fig4_joint_centre": ("joint_centre_finger", "joint_centre_joint", "joint_centre_seed", "joint_centre_shift",
                          "sigma_centres"),
    "fig5_tension_mcmc": ("tension_demo_total", "tension_demo_flexor_arm_mm", "tension_demo_extensor_arm_mm",
                          "tension_demo_start", "tension_demo_sigma", "tension_demo_iterations",
                          "tension_demo_seed"),
    "fig8_convergence": MODEL_KEYS + ("convergence_dim_x", "convergence_dim_y"),
    "fig6_optimised": MODEL_KEYS,
    "fig9_best_designs": MODEL_KEYS,
    "results_table": MODEL_KEYS,
    "evaluate_design": ("design",),
    "assumptions": MODEL_KEYS + ("sensitivity_n_per_class", "sensitivity_seed", "posture_step_deg",
                                 "rounding_draws", "rounding_seed"),
    "what_remains": MODEL_KEYS + ("other_reading",),
    "calibration": MODEL_KEYS + tuple(k for k, p in SPEC.items() if p.group == "calibration"),
    "environment": ("timing_digits", "show_all_locked"),
    "search": MODEL_KEYS + tuple(k for k, p in SPEC.items() if p.group == "search"),
}

#: Keys a parameter file may hold besides the parameters.
FILE_KEYS = ("name", "base")


# --------------------------------------------------------------------------------------------
# scenarios

def _unknown(key: str, where: str) -> ParameterError:
    close = difflib.get_close_matches(key, list(SPEC) + list(FILE_KEYS), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    allowed = ", ".join(list(FILE_KEYS) + list(SPEC))
    return ParameterError(f"{where}: unknown parameter {key!r}{hint}; allowed: {allowed}")


def _resolve_path(source: str | Path, relative_to: Path | None = None) -> Path:
    """A parameter file: a path as given, or a scenario name.

    A name is ``<name>.yaml`` next to the file that names it as its base, else in ``params/``.
    """
    p = Path(source)
    if p.suffix in (".yaml", ".yml") or p.exists() or "/" in str(source):
        return p if p.is_absolute() or relative_to is None else relative_to / p
    if relative_to is not None and (relative_to / f"{source}.yaml").exists():
        return relative_to / f"{source}.yaml"
    return PARAMS_DIR / f"{source}.yaml"


def _check_as_written(path: Path, key: str, value: Any, span: Span | None) -> None:
    """One value of a parameter file checked by its rule, reported with the text the user wrote.

    The scenario is validated again as a whole (:func:`_make`); this earlier check only gives the
    message the file's line and the value as typed (``"0.5"`` in quotes is text, not a number).
    """
    if key in FILE_KEYS:  # name and base are read as text whatever they look like
        return
    rule = SPEC[key].rule
    try:
        rule.check(value)
    except (TypeError, ValueError):
        shown = span.text if span is not None else repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        where = f"{path}, line {span.line}" if span is not None else str(path)
        quoted = isinstance(value, str) and shown[:1] in ("'", '"')
        hint = " (quoted, so YAML reads it as text: remove the quotes)" if quoted and _is_number(value) else ""
        raise ParameterError(f"{where}: parameter {key!r} = {shown} ({kind_of(value)}) is not allowed: "
                             f"expected {rule.describe()}{hint}") from None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_file(source: str | Path, _seen: tuple[Path, ...] = (), _relative_to: Path | None = None
              ) -> tuple[dict[str, Any], str]:
    """The raw values of a parameter file with its ``base`` chain resolved, and the scenario name.

    Parameters
    ----------
    source : str or Path
        A scenario name (``paper``, ``quick``, ``test``: ``params/<name>.yaml``) or a file path.

    Returns
    -------
    values : dict
        Unvalidated values (the base's, overridden by the file's).
    name : str
        The file's ``name``, else its stem.

    Raises
    ------
    ParameterError
        Missing or unreadable file, not a mapping, an unknown key (naming the file), a base cycle.
    """
    path = _resolve_path(source, _relative_to)
    if path.resolve() in _seen:
        raise ParameterError(f"{path}: 'base' chain loops back to itself ({' -> '.join(map(str, _seen))})")
    try:
        raw, spans = load_yaml(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        known = ", ".join(sorted(p.stem for p in PARAMS_DIR.glob("*.yaml")))
        raise ParameterError(f"parameter file {path} does not exist (named scenarios: {known})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"parameter file {path} is not readable: {exc}") from None
    except YAMLInputError as exc:
        raise ParameterError(f"parameter file {path} is not valid YAML: {exc}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ParameterError(f"{path}: a parameter file must be a mapping of name: value, got {kind_of(raw)}")
    for key in raw:
        if not isinstance(key, str) or (key not in SPEC and key not in FILE_KEYS):
            raise _unknown(str(key), str(path))
    for key, value in raw.items():
        _check_as_written(path, key, value, spans.at((key,)))
    name = str(raw.get("name") or path.stem)
    base = raw.get("base")
    if base is None:
        if path.resolve() != (PARAMS_DIR / "paper.yaml").resolve():
            base = "paper"
    values: dict[str, Any] = {}
    if base is not None:
        values, _ = read_file(str(base), _seen + (path.resolve(),), path.parent)
    values.update({k: v for k, v in raw.items() if k not in FILE_KEYS})
    return values, name


class Scenario(Mapping[str, Any]):
    """One validated, complete set of parameter values (an immutable mapping name -> value).

    Attributes
    ----------
    name : str
        ``paper``, ``quick``, a file's name or stem; ``<base>-<hash>`` when a parameter the study
        depends on (:data:`MODEL_KEYS`) is overridden (other overrides keep the name, so the
        scenario's cached study is reused).
    source : str
        Where the values came from (file path, plus overrides).
    """

    def __init__(self, values: Mapping[str, Any], name: str, source: str) -> None:
        self._values = dict(values)
        self.name = name
        self.source = source

    def __getitem__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise _unknown(key, "scenario") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, {len(self)} parameters, from {self.source})"

    def subset(self, keys: tuple[str, ...] | list[str]) -> dict[str, Any]:
        """``{key: value}`` for ``keys`` (JSON-ready values)."""
        return {k: self._values[k] for k in keys}

    def replace(self, **overrides: Any) -> Scenario:
        """A copy with some values changed (validated; the name gets a hash suffix)."""
        return _make(self._values, overrides, self.name, self.source)

    def posture(self, finger: str) -> tuple[float, ...]:
        """A finger's posture angles (deg), proximal to distal."""
        return tuple(float(self._values[k]) for k in POSTURE_KEYS[finger])

    def terminations(self) -> dict[str, dict[str, tuple[int, ...]]]:
        """The template table ``{finger: {class: termination vector}}``."""
        return _resolve_terminations(self._values["terminations"])

    def parameters_table(self, keys: tuple[str, ...] | list[str]) -> pd.DataFrame:
        """The parameters ``keys`` as a table (name, value, unit, meaning) for a book page."""
        rows = [{"parameter": k, "value": describe_value(self._values[k]), "unit": SPEC[k].unit,
                 "meaning": SPEC[k].doc} for k in keys]
        return pd.DataFrame(rows).set_index("parameter")


def _make(base: Mapping[str, Any], overrides: Mapping[str, Any], name: str, source: str) -> Scenario:
    for key in overrides:
        if key not in SPEC:
            raise _unknown(key, "overrides")
    values = {**base, **overrides}
    missing = sorted(set(SPEC) - set(values))
    if missing:
        raise ParameterError(f"{source}: missing parameter(s) {', '.join(missing)}")
    try:
        checked = validate(values, {k: p.rule for k, p in SPEC.items()})
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    changed = {k: checked[k] for k in overrides if canonical(checked[k]) != canonical(base.get(k))}
    if changed:
        source = f"{source} + " + ", ".join(f"{k}={v!r}" for k, v in sorted(changed.items()))
    # the name (hence the results folder) changes only with what the study's results depend on: a
    # page's own parameter (a design file, a figure's seed) reuses the scenario's cached study
    study_changed = {k: v for k, v in changed.items() if k in MODEL_KEYS}
    if study_changed:
        digest = hashlib.sha256(json.dumps({k: canonical(v) for k, v in sorted(study_changed.items())},
                                           sort_keys=True).encode()).hexdigest()[:8]
        name = f"{name}-{digest}"
    return Scenario(checked, name, source)


def canonical(value: Any) -> Any:
    """JSON-comparable form of a parameter value (tuples as lists, floats exact)."""
    if isinstance(value, Mapping):
        return {str(k): canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    return value


def load(source: str | Path | Mapping[str, Any] | Scenario = "paper", **overrides: Any) -> Scenario:
    """The validated scenario of a parameter file (or name), with optional overrides.

    Parameters
    ----------
    source : str, Path, mapping or Scenario
        ``"paper"``, ``"quick"``, ``"test"`` (``params/<name>.yaml``), a path to a YAML file, a
        mapping of values (completed from the paper's scenario; may hold ``name``/``base``), or a
        Scenario.
    **overrides
        Parameter values replacing the file's (e.g. from ``-p NAME VALUE``).

    Raises
    ------
    ParameterError
        Unknown file or key, or a value outside its allowed range (the message names the file,
        the key, the value and what is allowed).
    """
    if isinstance(source, Scenario):
        return source.replace(**overrides) if overrides else source
    if isinstance(source, Mapping):
        raw = dict(source)
        for key in raw:
            if key not in SPEC and key not in FILE_KEYS:
                raise _unknown(str(key), "scenario mapping")
        base_name = str(raw.pop("base", "paper"))
        name = str(raw.pop("name", "custom"))
        base_values, _ = read_file(base_name)
        scen = _make(base_values, {}, base_name, f"params {base_name}")
        merged = {**raw, **overrides}
        out = _make(scen._values, merged, name, "mapping")
        out.name = name if not overrides else out.name
        return out
    values, name = read_file(source)
    path = _resolve_path(source)
    return _make(values, overrides, name, str(path))


def notebook(name: str, namespace: Mapping[str, Any]) -> Scenario:
    """The scenario of a notebook run: its ``parameters`` cell plus whatever papermill injected.

    Called in a notebook's validation cell as ``P = handgrasp.config.notebook("<name>", globals())``.
    Every user-defined name in ``namespace`` (not a module, not private, not IPython's own) must be
    ``scenario`` (a scenario name or parameter-file path, default ``paper``), a parameter file's
    ``base``/``name``, or a parameter of :data:`SPEC`; anything else (a misspelt ``-p``) raises
    :class:`ParameterError` naming it and listing the notebook's parameters.
    """
    if name not in NOTEBOOKS:
        raise ParameterError(f"notebook {name!r} is not registered in handgrasp.config.NOTEBOOKS")
    hidden: set[str] = set()
    try:
        ip = namespace["get_ipython"]()
        hidden = set(getattr(ip, "user_ns_hidden", {}) or {})
    except (KeyError, TypeError):
        pass
    user = {k: v for k, v in namespace.items()
            if not k.startswith("_") and k not in hidden and not isinstance(v, types.ModuleType)
            and not callable(v)}
    source = user.pop("scenario", None)
    base = user.pop("base", None)
    user.pop("name", None)
    for key in user:
        if key not in SPEC:
            close = difflib.get_close_matches(key, list(SPEC), n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise ParameterError(f"notebook {name}: unknown parameter {key!r}{hint}; this notebook's parameters: "
                                 f"scenario, {', '.join(NOTEBOOKS[name])} (all parameters: params/paper.yaml)")
    return load(source or base or "paper", **user)


#: The paper's scenario (``params/paper.yaml``): the library's defaults.
PAPER = load("paper")


#: The robot contact geometry of each finger: position along the distal link and tilt of the normal.
FINGER_CONTACT_KEYS = {f: (f"{f}_contact_position", f"{f}_contact_tilt_deg") for f in FINGERS}
#: Every contact parameter (index, then thumb).
CONTACT_KEYS = FINGER_CONTACT_KEYS["index"] + FINGER_CONTACT_KEYS["thumb"]


def floors_of(values: Mapping[str, Any]) -> tuple[float, float]:
    """The MIV floors ``(index, thumb)`` (N) of a scenario's values."""
    return (float(values["miv_floor_index"]), float(values["miv_floor_thumb"]))


def check(name: str, value: Any) -> Any:
    """One parameter value validated by its rule in :data:`SPEC` (the same messages everywhere)."""
    if name not in SPEC:
        raise _unknown(name, "parameter")
    return validate({name: value}, {name: SPEC[name].rule})[name]


#: Human MIVs (N), IJRR section 2.2: the floors every optimised design must meet.
MIV_FLOOR = {"index": PAPER["miv_floor_index"], "thumb": PAPER["miv_floor_thumb"]}
#: Sums of the maximal tendon tensions (N), IJRR section 2.2.
TENSION_SUM = {"index": PAPER["tension_sum_index"], "thumb": PAPER["tension_sum_thumb"]}


def posture(finger: str) -> tuple[float, ...]:
    """The paper scenario's grasp posture of ``finger`` (deg)."""
    return PAPER.posture(finger)


def terminations() -> dict[str, dict[str, tuple[int, ...]]]:
    """The paper scenario's template table."""
    return PAPER.terminations()


def describe(keys: tuple[str, ...] | list[str] | None = None) -> list[dict[str, Any]]:
    """Name, default, allowed values, unit and meaning of parameters (for ``handgrasp params``)."""
    return [{"parameter": k, "default": describe_value(PAPER[k]), "allowed": SPEC[k].rule.describe(),
             "unit": SPEC[k].unit, "group": SPEC[k].group, "meaning": SPEC[k].doc}
            for k in (keys or SPEC)]
