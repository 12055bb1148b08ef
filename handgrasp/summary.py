"""The reproduction table and its verdict: every claim of the paper next to ours.

:func:`numbers` turns one study's stage results into a flat dict of named numbers (N, %, counts or
ratios; the keys are the ``key`` columns of ``data/paper_claims.csv``). :func:`verdict` puts each
published claim beside the reproduced value and gives it three verdicts, each honest on its own,
decided by rules fixed in ``data/paper_claims.csv`` and :data:`CLAIM_RULES` before any number of
ours is looked at:

* **reproduced** — our *reported* (root) seed's value lies within the claim's tolerance of the
  paper's (``rel 0.10`` for forces, ``abs 5`` percentage points for percentages, ``exact`` for
  counts; a range needs both ends). Claims with tolerance ``none`` are qualitative only;
* **consistent with seed variation** — the paper's value lies inside our *band* (the range of our
  value over the study's root seeds, :data:`handgrasp.config.SPEC` ``band_seeds``) widened by the
  tolerance. This is weaker than "reproduced" and is never called "within tolerance": another
  seed's extreme agreeing with the paper says the paper's number is one our procedure can give,
  not that it gives it;
* **direction holds** — for claims whose sentence in the paper states a sign, an order or a
  ranking ("every design above the human"), numeric claims included, the rule of
  :data:`CLAIM_RULES` (worded in the ``rule`` column) is true for our reported seed. A claim whose
  sentence states none has no direction rule, and no number is widened into a "factor of two" band.

Each failing claim records which part of which rule failed (``failed``), and :func:`label` turns
the counts into a one-line verdict in the style of ReScience C ([Re] / [~Re] / [¬Re]) by
:data:`LABEL_RULE`.

Definitions (the paper's wording, made explicit):

* "x % below/above human" = ``100 (1 − GQ/GQ_human)`` / ``100 (GQ/GQ_human − 1)``, with our own
  human GQ (so the comparison is internally consistent);
* "random designs on average 73 % weaker" = ``100 (1 − mean GQ_MC / GQ_human)`` over all Monte
  Carlo designs (the abstract does not say which set);
* "step 2 on average 55 % higher" = mean over the optimised designs of ``GQ_2 / GQ_1 − 1``;
* "up to 435 % above the intuitive 2N" = ``max GQ_2 / GQ_2N − 1``;
* convergence: final-GQ range ``max − min`` over the chains, divided by their mean; the share of
  the improvement reached by iteration 50 is ``(GQ_50 − GQ_0) / (GQ_end − GQ_0)`` per chain,
  averaged over the chains that improved;
* force-set sizes: FFS volumes (N³); "much larger" = more than twice.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import config, crossover, published, robot, structure
from .errors import DataFileError, ParameterError
from .settings import GraspModel, hand_geometry

__all__ = ["best_designs", "paper_boxes", "format_table", "CLAIM_RULES", "DirectionRule", "CENTRAL_CLAIM",
           "LABEL_RULE", "RE_SHARE", "NOT_RE_SHARE", "REPRODUCED", "CONSISTENT", "DIRECTION", "Tolerance", "claims",
           "numbers", "monte_carlo_numbers", "intuitive_numbers", "jmd_counts", "label", "verdict", "build",
           "compare_readings", "rank_effects", "step2_table",
           "STEP2_VARIANTS"]

CLASS_ORDER = config.CLASSES


@dataclass(frozen=True)
class DirectionRule:
    """The qualitative (sign, order or ranking) part of a claim, tested on our numbers.

    Attributes
    ----------
    keys : tuple of str
        The numbers of :func:`numbers` the rule reads (shown with a failure).
    test : callable
        ``test(values) -> bool``.
    """

    keys: tuple[str, ...]
    test: Callable[[Mapping[str, float]], bool]


def _below_human(key: str) -> DirectionRule:
    return DirectionRule((key, "human_gq"), lambda v: v[key] < v["human_gq"])


def _above_human(key: str) -> DirectionRule:
    return DirectionRule((key, "human_gq"), lambda v: v[key] > v["human_gq"])


def _above(key: str, limit: float) -> DirectionRule:
    return DirectionRule((key,), lambda v: v[key] > limit)


#: Claim id -> the rule deciding whether the claim's *direction* holds (a sign, an order, a ranking,
#: "every design above the human"), or ``None`` for a claim that is a number and nothing more. The
#: wording of each rule is the ``rule`` column of ``data/paper_claims.csv``. No rule widens a
#: number into a band (the old "within a factor of two" rules are gone): numbers are judged by the
#: two numeric verdicts only.
CLAIM_RULES: dict[str, DirectionRule | None] = {
    "human_gq": None,
    "intuitive_2n_gq": _below_human("intuitive_2n_gq"),
    "random_weaker_pct": _above("mc_weaker_than_human_mean_pct", 0.0),
    "mc_median_n1": _below_human("mc_median_N+1"),
    "mc_median_n2": _below_human("mc_median_N+2"),
    "mc_median_n3": _below_human("mc_median_N+3"),
    "mc_median_2n": _below_human("mc_median_2N"),
    "mc_best": _below_human("mc_best_gq"),
    "step1_range": _below_human("step1_max"),
    "step1_below_human": None,
    "step1_below_human_mean": None,
    "step2_over_step1": _above("step2_over_step1_mean_pct", 0.0),
    "step2_range": _above_human("step2_min"),
    "step2_median": _above_human("step2_median"),
    "step2_above_human": None,
    "over_intuitive": DirectionRule(("step2_max", "intuitive_2n_gq"), lambda v: v["step2_max"] > v["intuitive_2n_gq"]),
    "best_design_1": _above_human("best_design_1_gq"),
    "best_design_2": _above_human("best_design_2_gq"),
    "conv1_final": DirectionRule(("conv1_joints_spread_over_0.2",), lambda v: v["conv1_joints_spread_over_0.2"] <= 1),
    "conv1_range_pct": None,
    "conv1_gain_50": _above("conv1_gain_at_50_mean_pct", 50.0),
    "conv2_range_pct": None,
    "conv2_gain_50": _above("conv2_gain_at_50_mean_pct", 50.0),
    "naive_2n_asb12": _below_human("intuitive_2n_asb12_gq"),
    "human_index_vs_thumb_ffs": _above("human_index_over_thumb_volume", 2.0),
    "optimised_thumb_vs_index_ffs": _above("best_thumb_over_index_volume_min", 1.0),
    "optimised_thumb_vs_human_thumb": _above("best_thumb_over_human_thumb_volume_min", 2.0),
    "jmd_count_n1": None,
    "jmd_count_n2": None,
    "jmd_count_2n": None,
}

#: The numbers the direction rules read, in words (a failing rule says what it measured, in prose).
MEASURED_WORDS = {
    "human_gq": "our human GQ", "intuitive_2n_gq": "the intuitive 2N design",
    "intuitive_2n_asb12_gq": "the naive 2N design",
    "mc_weaker_than_human_mean_pct": "the mean random design's shortfall", "mc_median_N+1": "the N+1 median",
    "mc_median_N+2": "the N+2 median", "mc_median_N+3": "the N+3 median", "mc_median_2N": "the 2N median",
    "mc_best_gq": "the best random design", "step1_max": "the best step-1 design",
    "step2_over_step1_mean_pct": "the mean step-2 gain", "step2_min": "the weakest step-2 design",
    "step2_median": "the median step-2 design", "step2_max": "the best step-2 design",
    "best_design_1_gq": "the best design", "best_design_2_gq": "the second-best design",
    "conv1_joints_spread_over_0.2": "joints whose final centres spread more than 0.2",
    "conv1_gain_at_50_mean_pct": "the share by iteration 50", "conv2_gain_at_50_mean_pct": "the share by iteration 50",
    "human_index_over_thumb_volume": "the ratio", "best_thumb_over_index_volume_min": "the smaller ratio",
    "best_thumb_over_human_thumb_volume_min": "the smaller ratio",
}


def _measured(key: str, value: float) -> str:
    """``"the weakest step-2 design 23 N"``: a measured number in words, with its unit."""
    ratio = "_over_" in key  # a ratio of two volumes or forces has no unit
    forces = not ratio and (key.endswith(("_gq", "_min", "_max", "_median")) or key.startswith("mc_median"))
    unit = " %" if key.endswith("_pct") else " N" if forces else ""
    words = MEASURED_WORDS.get(key, key)
    # words ending in a number (a count's threshold, "more than 0.2") take a colon, or "0.2 3" results
    sep = ": " if words[-1:].isdigit() else " "
    return f"{words}{sep}{value:.4g}{unit}"


#: The paper's central claim (its title): the best optimised hand exceeds the human hand.
CENTRAL_CLAIM = "best_design_1"
#: Share of the toleranced claims our reported seed must reproduce for the label [Re].
RE_SHARE = 0.75
#: Below this share of direction claims holding, the label is [¬Re].
NOT_RE_SHARE = 0.5
#: The rule choosing the one-line verdict, in the words the methods chapter prints.
LABEL_RULE = (f"[Re] (reproduced) when every direction claim holds and our reported seed reproduces at least "
              f"{RE_SHARE:.0%} of the claims that have a tolerance; [¬Re] (not reproduced) when the paper's "
              f"central claim (its best optimised design exceeds the human hand) fails or fewer than "
              f"{NOT_RE_SHARE:.0%} of the direction claims hold; [~Re] (partially reproduced) otherwise")


@dataclass(frozen=True)
class Tolerance:
    """How far our value may be from the paper's: ``rel`` (fraction), ``abs`` (same unit), ``exact``, ``none``."""

    kind: str
    value: float = 0.0

    @classmethod
    def parse(cls, text: str) -> Tolerance:
        """``"rel 0.10"``, ``"abs 5"``, ``"exact"`` or ``"none"``; :class:`DataFileError` otherwise."""
        parts = str(text).split()
        if parts in (["exact"], ["none"]):
            return cls(parts[0])
        if len(parts) == 2 and parts[0] in ("rel", "abs"):
            try:
                value = float(parts[1])
            except ValueError:
                value = -1.0
            if value >= 0 and math.isfinite(value):
                return cls(parts[0], value)
        raise DataFileError(f"tolerance {text!r} is not allowed: expected 'rel X', 'abs X', 'exact' or 'none'")

    def interval(self, paper: float) -> tuple[float, float] | None:
        """The values within tolerance of a published value (None for ``none``)."""
        if self.kind == "none":
            return None
        if self.kind == "exact":
            return (paper, paper)
        t = self.value * abs(paper) if self.kind == "rel" else self.value
        return (paper - t, paper + t)

    def __str__(self) -> str:
        return self.kind if self.kind in ("exact", "none") else f"{self.kind} {self.value:g}"


def claims(data_dir: str | Path | None = None) -> pd.DataFrame:
    """The paper's claims (``data/paper_claims.csv``), validated, with every rule and tolerance known.

    Raises
    ------
    DataFileError
        A malformed file, a claim without a rule in :data:`CLAIM_RULES`, or a bad tolerance.
    """
    df = published.claims(data_dir)
    for i, r in df.iterrows():
        if r["id"] not in CLAIM_RULES:
            raise DataFileError(f"paper_claims.csv: row {i + 2}: claim {r['id']!r} has no rule in "
                                "handgrasp.summary.CLAIM_RULES")
        tol = Tolerance.parse(r["tolerance"])
        if (tol.kind == "none") != (r["kind"] == "Q"):
            raise DataFileError(f"paper_claims.csv: row {i + 2}: claim {r['id']!r}: only qualitative claims "
                                "(kind Q) have tolerance 'none'")
        if r["kind"] == "Q" and CLAIM_RULES[r["id"]] is None:
            raise DataFileError(f"paper_claims.csv: row {i + 2}: qualitative claim {r['id']!r} needs a direction "
                                "rule in handgrasp.summary.CLAIM_RULES (it has no number to compare)")
    return df


def _pct_below(x, ref):
    return 100.0 * (1.0 - x / ref)


def _pct_above(x, ref):
    return 100.0 * (x / ref - 1.0)


def monte_carlo_numbers(mc: pd.DataFrame, *, human_gq: float) -> dict[str, float]:
    """The random designs' numbers of :func:`numbers`: per-class quartiles, mean, best, against the human.

    Parameters
    ----------
    mc : DataFrame
        Columns ``class``, ``gq`` (N) and ``floors_met`` (the Monte Carlo table's).
    human_gq : float
        The human hand's grasp quality (N).
    """
    v: dict[str, float] = {}
    g = mc["gq"].astype(float)
    for cls in CLASS_ORDER:
        x = mc.loc[mc["class"] == cls, "gq"].astype(float)
        if len(x):
            q = np.percentile(x, [0, 25, 50, 75, 100])
            for name, val in zip(("min", "q1", "median", "q3", "max"), q):
                v[f"mc_{name}_{cls}"] = float(val)
    v["mc_mean"] = float(g.mean())
    v["mc_median"] = float(g.median())
    v["mc_weaker_than_human_mean_pct"] = _pct_below(v["mc_mean"], human_gq)
    v["mc_weaker_than_human_median_pct"] = _pct_below(v["mc_median"], human_gq)
    v["mc_best_gq"] = float(g.max())
    v["mc_best_below_human_pct"] = _pct_below(v["mc_best_gq"], human_gq)
    v["mc_fraction_floors_met"] = float(mc["floors_met"].astype(bool).mean())
    v["n_designs_mc"] = float(len(mc))
    return v


def intuitive_numbers(cfg: Mapping[str, Any]) -> dict[str, float]:
    """``intuitive_2n_gq`` and ``intuitive_2n_asb12_gq`` (N): the two fixed 2N designs in a scenario."""
    grasp = GraspModel.of(cfg)
    post = hand_geometry(cfg)
    sums = {f: cfg[f"tension_sum_{f}"] for f in config.FINGERS}
    out = {}
    for key, variant in (("intuitive_2n_gq", "ijrr"), ("intuitive_2n_asb12_gq", "asb12")):
        q, _, _ = robot.hand_quality(robot.intuitive_2n("index", variant, total=sums["index"]),
                                     robot.intuitive_2n("thumb", variant, total=sums["thumb"]), **post,
                                     grasp_model=grasp)
        out[key] = float(q.value)
    return out


def numbers(mc: pd.DataFrame, crossover: Mapping[str, Any], step1: Mapping[str, Any], step2: Mapping[str, Any],
            convergence: Mapping[str, Any], *, human_gq: float, intuitive_2n_gq: float,
            intuitive_2n_asb12_gq: float, extra: Mapping[str, float] | None = None) -> dict[str, float]:
    """Every reproduced headline number of one study, as plain floats (N, %, counts, ratios).

    ``extra`` adds numbers computed elsewhere (force-set volumes, admissibility counts).
    """
    v: dict[str, float] = {"human_gq": float(human_gq), "intuitive_2n_gq": float(intuitive_2n_gq),
                           "intuitive_2n_asb12_gq": float(intuitive_2n_asb12_gq)}
    v.update(monte_carlo_numbers(mc, human_gq=human_gq))
    sel = crossover["selected"]
    v["crossover_best_gq"] = float(crossover["crossed"]["gq"].max())
    v["crossover_selected_min"] = float(sel["gq"].min())
    v["crossover_selected_max"] = float(sel["gq"].max())
    s1 = np.array([d["gq"] for d in step1["designs"]], float)
    s2 = np.array([d["gq"] for d in step2["designs"]], float)
    v["n_optimised"] = float(len(s1))
    v.update(step1_min=float(s1.min()), step1_max=float(s1.max()), step1_mean=float(s1.mean()))
    v["step1_below_human_min_pct"] = _pct_below(v["step1_max"], human_gq)
    v["step1_below_human_max_pct"] = _pct_below(v["step1_min"], human_gq)
    v["step1_below_human_mean_pct"] = _pct_below(v["step1_mean"], human_gq)
    q = np.percentile(s2, [0, 25, 50, 75, 100])
    v.update(step2_min=float(q[0]), step2_q1=float(q[1]), step2_median=float(q[2]), step2_q3=float(q[3]),
             step2_max=float(q[4]), step2_mean=float(s2.mean()))
    v["step2_over_step1_mean_pct"] = float(100.0 * np.mean(s2 / s1 - 1.0))
    v["step2_above_human_min_pct"] = _pct_above(v["step2_min"], human_gq)
    v["step2_above_human_max_pct"] = _pct_above(v["step2_max"], human_gq)
    v["step2_over_intuitive_max_pct"] = _pct_above(v["step2_max"], intuitive_2n_gq)
    v["n_step2_above_human"] = float(np.count_nonzero(s2 > human_gq))
    best = np.sort(s2)[::-1]
    v["best_design_1_gq"] = float(best[0])
    v["best_design_2_gq"] = float(best[1]) if len(best) > 1 else float("nan")
    st = convergence["stats"]
    for tag, pre in (("step1", "conv1"), ("step2", "conv2")):
        s = st[tag]
        v[f"{pre}_final_min"] = s["final_min"]
        v[f"{pre}_final_max"] = s["final_max"]
        v[f"{pre}_final_mean"] = s["final_mean"]
        v[f"{pre}_range_pct_of_mean"] = s["range_pct_of_mean"]
        v[f"{pre}_gain_at_50_mean_pct"] = (float("nan") if s["gain_fraction_mean"] is None
                                           else 100 * s["gain_fraction_mean"])
        v[f"{pre}_gain_at_50_first_pct"] = (float("nan") if s["gain_fraction_first_run"] is None
                                            else 100 * s["gain_fraction_first_run"])
    v["conv1_start_centre_gq"] = st["step1"]["start_gq"][0]
    v["conv_gain_iteration"] = float(st["gain_iteration"])
    spread = np.asarray(st["step1"]["final_state_range"], float)
    v["conv1_joints_spread_over_0.2"] = float(np.count_nonzero(spread > 0.2))
    v["conv1_final_state_max_spread"] = float(spread.max()) if spread.size else float("nan")
    spread2 = np.asarray(st["step2"]["final_state_range"], float)
    v["conv2_final_state_max_spread_N"] = float(spread2.max()) if spread2.size else float("nan")
    v.update({k: float(x) for k, x in (extra or {}).items()})
    return {k: float(x) for k, x in v.items()}


def jmd_counts() -> dict[str, float]:
    """Unique admissible routings of the JMD 2014 3-DOF base matrices, LP and canonical SVD tests.

    "Unique" = up to renumbering the tendons that end at the same joint (the same physical finger),
    as JMD counts them (:func:`handgrasp.crossover.canonical_signs`).
    """
    out: dict[str, float] = {}
    for name, T in published.jmd_templates().items():
        P = structure.sign_patterns(T)
        for test in ("lp", "svd"):
            ok = P[structure.is_admissible_batch(P, null_test=test)]
            out[f"jmd_all_{test}_{name}"] = float(len(ok))
            out[f"jmd_unique_{test}_{name}"] = float(len({crossover.canonical_signs(structure.signs_to_string(x))
                                                           for x in ok}))
    return out


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(float(x))


def _band(key: str, seeds: Sequence[Mapping[str, float]]) -> tuple[float, float]:
    vals = [float(s[key]) for s in seeds if key in s and _finite(s[key])]
    return (min(vals), max(vals)) if vals else (float("nan"), float("nan"))


def _overlaps(band: tuple[float, float], interval: tuple[float, float]) -> bool:
    return _finite(band[0]) and band[0] <= interval[1] and interval[0] <= band[1]


def _holds(rule: DirectionRule, values: Mapping[str, float]) -> bool:
    try:
        return bool(rule.test(values))
    except (KeyError, ZeroDivisionError, TypeError):
        return False


def _num(x: float, unit: str) -> str:
    """A number in a failure reason: as the table prints it, with its unit."""
    text = _fmt(x, unit)
    return f"{text} %" if unit == "%" else (f"{text} {unit}" if unit in ("N",) else text)


def _ends(ranged: bool) -> list[str]:
    return ["low end", "high end"] if ranged else [""]


def _reproduced_reasons(paper, ours, tol, unit, ranged) -> list[str]:
    """What fails in "our reported seed is within tolerance": one phrase per end outside it."""
    out = []
    for end, p, o in zip(_ends(ranged), paper, ours):
        lo, hi = tol.interval(p)
        if not (_finite(o) and lo <= o <= hi):
            where = f"{end}: " if end else ""
            allowed = _num(p, unit) if tol.kind == "exact" else f"{_fmt(lo, unit)}–{_num(hi, unit)}"
            out.append(f"{where}ours {_num(o, unit)} is outside {allowed} (the paper's {_num(p, unit)} "
                       f"{'exactly' if tol.kind == 'exact' else '± the tolerance'})")
    return out


def _consistent_reasons(paper, bands, tol, unit, ranged) -> list[str]:
    """What fails in "the paper's value lies in our seed band widened by the tolerance"."""
    out = []
    for end, p, b in zip(_ends(ranged), paper, bands):
        lo, hi = tol.interval(p)
        if not _overlaps(b, (lo, hi)):
            where = f"{end}: " if end else ""
            t = hi - p
            band = _span(b[0], b[1], unit) + (" %" if unit == "%" else f" {unit}" if unit == "N" else "")
            widened = ("nothing (exact)" if not t else f"{t:g} points" if unit == "%" else _num(t, unit))
            out.append(f"{where}the paper's {_num(p, unit)} is outside our seed band {band} widened by {widened}")
    return out


def label(counts: Mapping[str, Any], central_holds: bool | None) -> tuple[str, str]:
    """The one-line verdict in the style of ReScience C, by :data:`LABEL_RULE`.

    Parameters
    ----------
    counts : mapping
        ``with_tolerance``, ``reproduced``, ``with_direction``, ``direction_holds`` (of :func:`verdict`).
    central_holds : bool or None
        Whether the direction of :data:`CENTRAL_CLAIM` holds (None: not in the claims file).

    Returns
    -------
    label, reason : str
        ``"[Re]"``, ``"[~Re]"`` or ``"[¬Re]"``, and the sentence saying which part of the rule decided.
    """
    n_tol, k = counts["with_tolerance"], counts["reproduced"]
    n_dir, d = counts["with_direction"], counts["direction_holds"]
    share_dir = d / n_dir if n_dir else 1.0
    share_rep = k / n_tol if n_tol else 1.0
    if central_holds is False:
        return "[¬Re]", "the paper's central claim (its best optimised design exceeds the human hand) fails"
    if share_dir < NOT_RE_SHARE:
        return "[¬Re]", f"only {d} of {n_dir} direction claims hold (fewer than {NOT_RE_SHARE:.0%})"
    if d == n_dir and share_rep >= RE_SHARE:
        return "[Re]", (f"every direction claim holds and our reported seed reproduces {k} of {n_tol} "
                        f"toleranced claims (at least {RE_SHARE:.0%})")
    why = []
    if d < n_dir:
        why.append(f"{n_dir - d} of {n_dir} direction claims fail")
    if share_rep < RE_SHARE:
        why.append(f"our reported seed reproduces only {k} of {n_tol} toleranced claims (fewer than {RE_SHARE:.0%})")
    return "[~Re]", (f"the central claim holds, but {' and '.join(why)}")


def verdict(values: Mapping[str, float], seeds: Sequence[Mapping[str, float]] = (),
            claims_df: pd.DataFrame | None = None) -> tuple[dict[str, Any], pd.DataFrame]:
    """Three verdicts of every claim, each honest on its own, and the one-line label.

    * **reproduced** — our *reported* seed's value is within the claim's tolerance of the paper's
      (a range: both ends); ``None`` for a claim without a tolerance;
    * **consistent with seed variation** — the paper's value lies inside our band over the root
      seeds widened by the tolerance (a weaker statement, never called "within tolerance");
    * **direction holds** — the claim's sign, order or ranking (:data:`CLAIM_RULES`) is true for our
      reported seed; ``None`` for a claim that is a number only.

    Parameters
    ----------
    values : mapping
        :func:`numbers` of the main study (its seed is the one reported).
    seeds : sequence of mapping
        :func:`numbers` of the same study with the other root seeds (the band is over all).
    claims_df : DataFrame, optional
        :func:`claims` (default: ``data/paper_claims.csv``).

    Returns
    -------
    verdict : dict
        Counts ``claims_total``, ``with_tolerance``, ``reproduced``, ``consistent``,
        ``with_direction``, ``direction_holds``, ``seeds`` (root seeds in the band), ``label``,
        ``label_reason``, ``label_rule`` and ``claims``: per claim ``id``, ``quantity``, ``unit``,
        ``paper``, ``ours``, ``band_lo``, ``band_hi`` (scalars, or ``[low, high]`` lists for
        ranges), ``tolerance``, ``reproduced``, ``consistent``, ``direction`` (each True, False or
        None when it does not apply), ``direction_fraction`` (over the seeds), ``rule``, ``claim``
        and ``failed``: one phrase per failing part of its rules (empty when nothing fails).
    table : DataFrame
        The same, one row per claim, flat (``*_low``/``*_high`` columns for ranges).
    """
    claims_df = claims() if claims_df is None else claims_df
    every = [values, *seeds]
    out_claims, rows = [], []
    for _, r in claims_df.iterrows():
        tol = Tolerance.parse(r["tolerance"])
        rule = CLAIM_RULES[r["id"]]
        ranged = isinstance(r["key_low"], str)
        unit = r["unit"]
        base = {"id": r["id"], "target": r["target"], "quantity": r["quantity"], "unit": unit,
                "kind": r["kind"], "where": r["where"], "claim": r["claim"], "rule": r["rule"], "tolerance": str(tol)}
        if ranged:
            keys, paper = [r["key_low"], r["key_high"]], [float(r["paper_low"]), float(r["paper_high"])]
        else:
            keys, paper = [r["key"]], [float(r["paper_value"])] if _finite(r["paper_value"]) else [float("nan")]
        ours = [float(values.get(k, float("nan"))) for k in keys]
        bands = [_band(k, every) for k in keys]
        failed: list[str] = []
        if tol.kind == "none":
            reproduced = consistent = None
        else:
            why_rep = _reproduced_reasons(paper, ours, tol, unit, ranged)
            why_con = _consistent_reasons(paper, bands, tol, unit, ranged)
            reproduced, consistent = not why_rep, not why_con
            failed += [f"not reproduced: {t}" for t in why_rep]
            failed += [f"not consistent with seed variation: {t}" for t in why_con]
        if rule is None:
            direction, frac = None, None
        else:
            direction = _holds(rule, values)
            frac = float(np.mean([_holds(rule, s) for s in every]))
            if not direction:
                measured = ", ".join(_measured(k, values.get(k, float("nan"))) for k in rule.keys)
                failed.append(f"direction fails: {r['rule']} (measured: {measured})")
        one = (lambda x: x) if ranged else (lambda x: x[0])
        rec = {**base, "paper": one(paper), "ours": one(ours), "band_lo": one([b[0] for b in bands]),
               "band_hi": one([b[1] for b in bands]), "reproduced": reproduced, "consistent": consistent,
               "direction": direction, "direction_fraction": frac, "failed": failed}
        out_claims.append(rec)
        flat = dict(base, reproduced=reproduced, consistent=consistent, direction=direction,
                    direction_fraction=frac, failed="; ".join(failed))
        for name, vals in (("paper", paper), ("ours", ours), ("band_lo", [b[0] for b in bands]),
                           ("band_hi", [b[1] for b in bands])):
            if ranged:
                flat[f"{name}_low"], flat[f"{name}_high"] = vals
                flat[name] = float("nan")
            else:
                flat[name] = vals[0]
                flat[f"{name}_low"] = flat[f"{name}_high"] = float("nan")
        rows.append(flat)
    with_tol = [c for c in out_claims if c["reproduced"] is not None]
    with_dir = [c for c in out_claims if c["direction"] is not None]
    counts = {"claims_total": len(out_claims), "with_tolerance": len(with_tol),
              "reproduced": sum(bool(c["reproduced"]) for c in with_tol),
              "consistent": sum(bool(c["consistent"]) for c in with_tol),
              "with_direction": len(with_dir), "direction_holds": sum(bool(c["direction"]) for c in with_dir)}
    central = next((c["direction"] for c in out_claims if c["id"] == CENTRAL_CLAIM), None)
    lab, reason = label(counts, central)
    summary = {**counts, "seeds": len(every), "label": lab, "label_reason": reason, "label_rule": LABEL_RULE,
               "claims": [_json_clean(c) for c in out_claims]}
    return summary, pd.DataFrame(rows)


def _json_clean(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {k: _json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def design_volumes(design: Mapping[str, Any], cfg: Mapping[str, Any]) -> dict[str, float]:
    """FFS volumes (N³) of both fingers of a stored hand-design record."""
    post = hand_geometry(cfg)
    out = {}
    for f in config.FINGERS:
        r = design[f]
        d = robot.FingerDesign(f, structure.signs_from_string(r["signs"]), np.asarray(r["centres"], float),
                               np.asarray(r["tensions"], float))
        out[f] = float(robot.finger_forceset(d, posture=post[f"{f}_posture"],
                                             contact=post[f"{f}_contact"]).volume)
    return out


def study_numbers(up: Mapping[str, Any], cfg: Mapping[str, Any]) -> dict[str, float]:
    """:func:`numbers` of one study's stage outputs (``up``), with the volumes and counts."""
    hum = up["human"]["human"]
    fixed = intuitive_numbers(cfg)
    best = best_designs(up["step2"]["designs"], 2)
    vols = [design_volumes(d, cfg) for d in best]
    extra = {"human_index_volume": hum["index_volume"], "human_thumb_volume": hum["thumb_volume"],
             "human_index_over_thumb_volume": hum["index_volume"] / hum["thumb_volume"],
             "best_thumb_over_index_volume_min": min(v["thumb"] / v["index"] for v in vols),
             "best_thumb_over_human_thumb_volume_min": min(v["thumb"] / hum["thumb_volume"] for v in vols),
             **{f"best_design_{i + 1}_{f}_volume": v[f] for i, v in enumerate(vols) for f in config.FINGERS},
             **jmd_counts()}
    return numbers(up["montecarlo"]["designs"], up["crossover"], up["step1"], up["step2"], up["convergence"],
                   human_gq=hum["grasp_quality"], intuitive_2n_gq=fixed["intuitive_2n_gq"],
                   intuitive_2n_asb12_gq=fixed["intuitive_2n_asb12_gq"], extra=extra)


def build(up: Mapping[str, Any], cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The study's summary stage: ``{"summary": {...}, "table": DataFrame}``.

    ``summary`` holds this study's ``numbers``, the ``human`` and ``intuitive_2n`` results and the
    ``verdict`` (with the seed band of ``up["bands"]``, when the study has one).
    """
    vals = study_numbers(up, cfg)
    band = up["bands"]["bands"]["seeds"] if "bands" in up else []
    verd, table = verdict(vals, [s["numbers"] for s in band])
    summary = {"numbers": _json_clean(vals), "human": up["human"]["human"], "verdict": verd,
               "seed": cfg["seed"], "band_seeds": [cfg["seed"], *[s["seed"] for s in band]]}
    return {"summary": _json_clean(summary), "table": table}


def paper_boxes(claims_df: pd.DataFrame | None = None) -> dict[str, dict[str, float]]:
    """The paper's digitised Fig. 6 medians, keyed by box label (for :mod:`handgrasp.plotting.optimisation`)."""
    c = (claims() if claims_df is None else claims_df).set_index("id")
    ids = {"N+1": "mc_median_n1", "N+2": "mc_median_n2", "N+3": "mc_median_n3", "2N": "mc_median_2n",
           "step 2": "step2_median"}
    return {label: {"median": float(c.loc[i, "paper_value"])} for label, i in ids.items() if i in c.index}


def _fmt(x, unit):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    # percentages to 0.1 %; forces to 4 significant digits (the paper prints 16.08, 19.3, 34.8 N)
    return f"{x:.1f}" if unit == "%" else f"{x:.4g}"


def _ends_text(lo: Any, hi: Any, unit: str) -> str:
    """The two ends of a published range (both shown, even when equal); "to" between negative ends."""
    a, b = _fmt(lo, unit), _fmt(hi, unit)
    return f"{a} to {b}" if a.startswith("-") or b.startswith("-") else f"{a}–{b}"


def _span(lo: Any, hi: Any, unit: str) -> str:
    a, b = _fmt(lo, unit), _fmt(hi, unit)
    if a == b:
        return a
    # "-61.3–-55.8" reads badly: negative bounds get "to"
    return f"{a} to {b}" if a.startswith("-") or b.startswith("-") else f"{a}–{b}"


def _yes_no(x: Any) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return "yes" if bool(x) else "no"


#: Column names of :func:`format_table` (the book's tables use these words).
REPRODUCED = "reproduced"
CONSISTENT = "consistent with seed variation"
DIRECTION = "direction holds"


def format_table(table: pd.DataFrame, n_seeds: int | None = None) -> pd.DataFrame:
    """The reproduction table as display strings, one row per claim.

    Columns: quantity, paper, ours (the reported seed), seed band (min–max over the root seeds; for
    a range, the band of each end), tolerance, reproduced, consistent with seed variation, direction
    rule, direction holds (with the share of seeds where it holds, when not all), what failed, where
    printed. A verdict that does not apply to a claim is "–".
    """
    rows = []
    for _, r in table.iterrows():
        u = r["unit"]
        ranged = not _finite(r["paper"]) and _finite(r["paper_low"])
        if ranged:
            paper = _ends_text(r["paper_low"], r["paper_high"], u)
            ours = _ends_text(r["ours_low"], r["ours_high"], u)
            band = (f"low end {_span(r['band_lo_low'], r['band_hi_low'], u)}; "
                    f"high end {_span(r['band_lo_high'], r['band_hi_high'], u)}")
        else:
            paper, ours, band = _fmt(r["paper"], u), _fmt(r["ours"], u), _span(r["band_lo"], r["band_hi"], u)
        direction = _yes_no(r["direction"])
        frac = r["direction_fraction"]
        if n_seeds and direction != "–" and _finite(frac) and 0.0 < float(frac) < 1.0:
            direction += f" ({round(float(frac) * n_seeds)}/{n_seeds} seeds)"
        has_rule = direction != "–"
        rows.append({"quantity": f"{r['quantity']} ({u})", "paper": paper, "ours": ours, "seed band": band,
                     "tolerance": _tolerance_text(r["tolerance"], u), REPRODUCED: _yes_no(r["reproduced"]),
                     CONSISTENT: _yes_no(r["consistent"]),
                     "direction rule": r["rule"] if has_rule else "–", DIRECTION: direction,
                     "what failed": _failed_text(r["failed"]), "where printed": r["where"]})
    return pd.DataFrame(rows)


def _failed_text(failed: Any) -> str:
    """A claim's "what failed" text; "–" when nothing failed (read back from disk, that is NaN, not "")."""
    return failed if isinstance(failed, str) and failed.strip() else "–"


def _tolerance_text(tol: str, unit: str) -> str:
    t = Tolerance.parse(tol)
    if t.kind == "rel":
        return f"±{100 * t.value:g} %"
    if t.kind == "abs":
        return f"±{t.value:g} {'points' if unit == '%' else unit}"
    return {"exact": "exact", "none": "none"}[t.kind]  # "none": a qualitative claim (its direction rule decides)


def best_designs(designs: list[Mapping[str, Any]], k: int = 2) -> list[Mapping[str, Any]]:
    """The ``k`` hand-design records of highest grasp quality, best first (stable on ties)."""
    return sorted(designs, key=lambda d: -float(d["gq"]))[:k]


def compare_readings(readings: Mapping[str, Mapping[str, Any]]) -> pd.DataFrame:
    """Claim by claim, the verdicts of several studies of the same paper (e.g. two template readings).

    Parameters
    ----------
    readings : mapping
        ``{label: summary}``, each the ``summary`` object of a study's ``summary.json``.

    Returns
    -------
    DataFrame
        One row per claim (the order of the claims file): ``id``, ``quantity``, ``unit``, ``paper``
        (text), and per label ``<label>: ours`` (text, with the seed band), ``<label>: reproduced``,
        ``<label>: consistent`` and ``<label>: direction`` ("yes" / "no" / "–").
    """
    labels = list(readings)
    first = readings[labels[0]]["verdict"]["claims"]
    by = {lab: {c["id"]: c for c in readings[lab]["verdict"]["claims"]} for lab in labels}
    rows = []
    for c in first:
        u = c["unit"]
        row = {"id": c["id"], "quantity": c["quantity"], "unit": u, "paper": _claim_text(c["paper"], u)}
        for lab in labels:
            d = by[lab].get(c["id"])
            if d is None:
                raise ParameterError(f"reading {lab!r} has no claim {c['id']!r}: studies of other claim files")
            band = _band_text(d["band_lo"], d["band_hi"], u)
            row[f"{lab}: ours"] = _claim_text(d["ours"], u) + (f" (band {band})" if band else "")
            row[f"{lab}: reproduced"] = _yes_no(d["reproduced"])
            row[f"{lab}: consistent"] = _yes_no(d["consistent"])
            row[f"{lab}: direction"] = _yes_no(d["direction"])
        rows.append(row)
    return pd.DataFrame(rows)


def _claim_text(v: Any, unit: str) -> str:
    if isinstance(v, list):
        return f"{_fmt(v[0], unit)}–{_fmt(v[1], unit)}"
    return _fmt(v, unit)


def _band_text(lo: Any, hi: Any, unit: str) -> str:
    if isinstance(lo, list):
        a, b = _span(lo[0], hi[0], unit), _span(lo[1], hi[1], unit)
        return f"{a}; {b}" if (a, b) != (_fmt(lo[0], unit), _fmt(lo[1], unit)) else ""
    s = _span(lo, hi, unit)
    return s if s != _fmt(lo, unit) else ""


def rank_effects(effects: Mapping[str, tuple[float, Sequence[float]]]) -> pd.DataFrame:
    """Measured effects on one quantity, largest first.

    Parameters
    ----------
    effects : mapping
        ``{what was changed: (value with the default, [values with the alternatives])}``.

    Returns
    -------
    DataFrame
        ``effect``, ``default``, ``low``, ``high`` (over default and alternatives), ``low_pct``,
        ``high_pct`` (relative to the default), ``largest_pct`` (the larger magnitude, signed),
        sorted by ``abs(largest_pct)`` descending (stable).
    """
    rows = []
    for name, (default, alts) in effects.items():
        v = np.array([default, *[a for a in alts if _finite(a)]], float)
        lo, hi = float(v.min()), float(v.max())
        lp, hp = 100.0 * (lo / default - 1.0), 100.0 * (hi / default - 1.0)
        rows.append({"effect": name, "default": float(default), "low": lo, "high": hi, "low_pct": lp, "high_pct": hp,
                     "largest_pct": hp if abs(hp) >= abs(lp) else lp})
    df = pd.DataFrame(rows)
    order = np.argsort(-np.abs(df["largest_pct"].to_numpy()), kind="stable")
    return df.iloc[order].reset_index(drop=True)


#: The step-2 variants of the diagnostics stage, in display order, with what each one changes.
STEP2_VARIANTS = {"paper": "the paper's protocol", "long": "longer chains", "small_steps": "JMD 2014 step size"}


def step2_table(diagnostics: Mapping[str, Any]) -> pd.DataFrame:
    """The step-2 diagnostics (``diagnostics/diagnostics.json``) as one row per variant.

    Returns
    -------
    DataFrame
        Index ``variant`` (:data:`STEP2_VARIANTS`), columns ``iterations`` (per finger),
        ``sigma`` (% of the tension sum), ``accepted %``, ``rejected only by an MIV floor %``,
        ``no gain %``, ``invalid %`` (of all proposals), ``last acceptance`` (median iteration over
        the chains), ``GQ min``, ``GQ median``, ``GQ max`` (N, over the optimised designs).
    """
    rows = []
    for key, label in STEP2_VARIANTS.items():
        st = diagnostics["step2"][key]
        g = diagnostics["gq"][key]
        last = st["last_accepted"] or {}
        rows.append({"variant": label, "iterations": int(diagnostics["iterations"][key]),
                     "sigma": 100.0 * float(diagnostics["sigma_tensions"][key]),
                     "accepted %": 100.0 * st["accepted_rate"], "rejected only by an MIV floor %": 100.0 * st[
                         "floor_only_rate"], "no gain %": 100.0 * st["no_gain_rate"],
                     "invalid %": 100.0 * st["invalid_rate"], "last acceptance": last.get("median"),
                     "GQ min": g["lo"], "GQ median": g["median"], "GQ max": g["hi"]})
    return pd.DataFrame(rows).set_index("variant")
