"""The reproduction table: every headline number of the paper next to ours.

:func:`numbers` turns the study's stage results into a flat dict of named numbers (all in N
or %; the keys are the ``key`` columns of ``data/paper_claims.csv``). :func:`reproduction_table`
puts each published claim beside the reproduced value, their ratio and whether the paper's
*qualitative* statement holds for the reproduction, decided by an explicit rule in
:data:`CLAIM_RULES`. The study's ``summary`` stage (:func:`build`) writes both to
``results/<config>/summary/`` (``summary.json`` and ``reproduction_table.csv``).

Definitions (the paper's wording, made explicit):

* "x % below/above human" = ``100 (1 − GQ/GQ_human)`` / ``100 (GQ/GQ_human − 1)``, with our own
  human GQ (so the comparison is internally consistent);
* "random designs on average 73 % weaker" = ``100 (1 − mean GQ_MC / GQ_human)`` over all Monte
  Carlo designs (the abstract does not say which set);
* "step 2 on average 55 % higher" = mean over the optimised designs of ``GQ_2 / GQ_1 − 1``;
* "up to 435 % above the intuitive 2N" = ``max GQ_2 / GQ_2N − 1``;
* convergence: final-GQ range ``max − min`` over the chains, divided by their mean; the share of
  the improvement reached by iteration 50 is ``(GQ_50 − GQ_0) / (GQ_end − GQ_0)`` per chain,
  averaged over the chains that improved.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from . import config, datafiles, human, robot
from .errors import DataFileError

__all__ = ["best_designs", "paper_boxes", "format_table", "CLAIM_RULES", "claims", "numbers",
           "reproduction_table", "build"]

CLASS_ORDER = config.CLASSES


#: Claim id → rule on the reproduced numbers deciding whether the paper's qualitative claim holds.
CLAIM_RULES: dict[str, Callable[[Mapping[str, float]], bool]] = {
    "human_gq": lambda v: abs(v["human_gq"] / 24.0 - 1.0) <= 0.05,
    "intuitive_2n_gq": lambda v: v["intuitive_2n_gq"] < 0.5 * v["human_gq"],
    "random_weaker_pct": lambda v: v["mc_weaker_than_human_mean_pct"] > 50.0,
    "mc_median_n1": lambda v: v["mc_median_N+1"] < 0.5 * v["human_gq"],
    "mc_median_n2": lambda v: v["mc_median_N+2"] < 0.5 * v["human_gq"],
    "mc_median_n3": lambda v: v["mc_median_N+3"] < 0.5 * v["human_gq"],
    "mc_median_2n": lambda v: v["mc_median_2N"] < 0.5 * v["human_gq"],
    "mc_best": lambda v: v["mc_best_gq"] < v["human_gq"],
    "step1_range": lambda v: v["step1_max"] < v["human_gq"],
    "step1_below_human": lambda v: v["step1_below_human_min_pct"] > 0.0,
    "step1_below_human_mean": lambda v: v["step1_below_human_mean_pct"] > 0.0,
    "step2_over_step1": lambda v: v["step2_over_step1_mean_pct"] > 0.0,
    "step2_range": lambda v: v["step2_min"] > v["human_gq"],
    "step2_median": lambda v: v["step2_median"] > v["human_gq"],
    "step2_above_human": lambda v: v["step2_above_human_min_pct"] > 0.0,
    "over_intuitive": lambda v: v["step2_over_intuitive_max_pct"] > 100.0,
    "best_design_1": lambda v: v["best_design_1_gq"] > v["human_gq"],
    "best_design_2": lambda v: v["best_design_2_gq"] > v["human_gq"],
    "conv1_final": lambda v: v["conv1_range_pct_of_mean"] < 5.0,
    "conv1_range_pct": lambda v: v["conv1_range_pct_of_mean"] < 5.0,
    "conv1_gain_50": lambda v: v["conv1_gain_at_50_mean_pct"] > 50.0,
    "conv2_range_pct": lambda v: v["conv2_range_pct_of_mean"] < 10.0,
    "conv2_gain_50": lambda v: v["conv2_gain_at_50_mean_pct"] > 50.0,
    "naive_2n_asb12": lambda v: v["intuitive_2n_asb12_gq"] < 0.5 * v["human_gq"],
}


def claims(data_dir=None) -> pd.DataFrame:
    """The paper's headline claims (``data/paper_claims.csv``), validated.

    Raises
    ------
    DataFileError
        A malformed file (see :func:`handgrasp.datafiles.load_table`), a claim with neither a single
        value nor a range, or a claim without a rule in :data:`CLAIM_RULES`.
    """
    df, _ = datafiles.load_table("paper_claims.csv", data_dir)
    df = df.replace({"key": {"": None}, "key_low": {"": None}, "key_high": {"": None}})
    for i, r in df.iterrows():
        single = not pd.isna(r["paper_value"]) and isinstance(r["key"], str)
        ranged = not pd.isna(r["paper_low"]) and isinstance(r["key_low"], str) and isinstance(r["key_high"], str)
        if single == ranged:
            raise DataFileError(f"paper_claims.csv: row {i + 2}: claim {r['id']!r} needs either paper_value+key "
                                "or paper_low/high+key_low/high")
        if r["id"] not in CLAIM_RULES:
            raise DataFileError(f"paper_claims.csv: row {i + 2}: claim {r['id']!r} has no rule in "
                                "handgrasp.summary.CLAIM_RULES")
    return df


def _pct_below(x, ref):
    return 100.0 * (1.0 - x / ref)


def _pct_above(x, ref):
    return 100.0 * (x / ref - 1.0)


def numbers(mc: pd.DataFrame, crossover: Mapping[str, Any], step1: Mapping[str, Any], step2: Mapping[str, Any],
            convergence: Mapping[str, Any], *, human_gq: float, intuitive_2n_gq: float,
            intuitive_2n_asb12_gq: float) -> dict[str, float]:
    """Every reproduced headline number, as plain floats (N or %)."""
    v: dict[str, float] = {"human_gq": float(human_gq), "intuitive_2n_gq": float(intuitive_2n_gq),
                           "intuitive_2n_asb12_gq": float(intuitive_2n_asb12_gq)}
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
        v[f"{pre}_gain_at_50_mean_pct"] = float("nan") if s["gain_fraction_mean"] is None else 100 * s["gain_fraction_mean"]
        v[f"{pre}_gain_at_50_first_pct"] = (float("nan") if s["gain_fraction_first_run"] is None
                                            else 100 * s["gain_fraction_first_run"])
    v["conv1_start_centre_gq"] = st["step1"]["start_gq"][0]
    v["conv_gain_iteration"] = float(st["gain_iteration"])
    return {k: float(x) for k, x in v.items()}


def reproduction_table(values: Mapping[str, float], claims_df: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per claim: paper value(s), ours, the ratio ours/paper and whether the claim holds."""
    claims_df = claims() if claims_df is None else claims_df
    rows = []
    for _, r in claims_df.iterrows():
        single = isinstance(r["key"], str)
        row = {"id": r["id"], "target": r["target"], "quantity": r["quantity"], "unit": r["unit"], "kind": r["kind"],
               "where": r["where"], "claim": r["claim"]}
        if single:
            ours = values.get(r["key"], float("nan"))
            row.update(paper=float(r["paper_value"]), paper_low=float("nan"), paper_high=float("nan"),
                       ours=ours, ours_low=float("nan"), ours_high=float("nan"),
                       ratio=ours / float(r["paper_value"]), ratio_low=float("nan"), ratio_high=float("nan"))
        else:
            lo, hi = values.get(r["key_low"], float("nan")), values.get(r["key_high"], float("nan"))
            row.update(paper=float("nan"), paper_low=float(r["paper_low"]), paper_high=float(r["paper_high"]),
                       ours=float("nan"), ours_low=lo, ours_high=hi, ratio=float("nan"),
                       ratio_low=lo / float(r["paper_low"]), ratio_high=hi / float(r["paper_high"]))
        try:
            row["holds"] = bool(CLAIM_RULES[r["id"]](values))
        except (KeyError, ZeroDivisionError):
            row["holds"] = False
        rows.append(row)
    return pd.DataFrame(rows)


def build(up: Mapping[str, Any], cfg: Mapping[str, Any]) -> dict[str, Any]:
    """The study's summary stage: ``{"summary": {...}, "table": DataFrame}``."""
    grasp = config.grasp_of(cfg)
    post = config.postures_of(cfg)
    sums = {f: cfg[f"tension_sum_{f}"] for f in config.FINGERS}
    hum = human.human_hand_numbers(**grasp)
    i2n, i2n_mi, i2n_mt = robot.hand_quality(robot.intuitive_2n("index", total=sums["index"]),
                                             robot.intuitive_2n("thumb", total=sums["thumb"]), **post, **grasp)
    a2n, _, _ = robot.hand_quality(robot.intuitive_2n("index", "asb12", total=sums["index"]),
                                   robot.intuitive_2n("thumb", "asb12", total=sums["thumb"]), **post, **grasp)
    vals = numbers(up["montecarlo"]["designs"], up["crossover"], up["step1"], up["step2"], up["convergence"],
                   human_gq=hum["grasp_quality"], intuitive_2n_gq=i2n.value, intuitive_2n_asb12_gq=a2n.value)
    table = reproduction_table(vals)
    clean = {k: (None if not math.isfinite(x) else x) for k, x in vals.items()}
    summary = {"numbers": clean, "claims_holding": int(table["holds"].sum()), "claims_total": int(len(table)),
               "human": {k: hum[k] for k in ("index_miv", "thumb_miv", "ball_radius", "characteristic_length",
                                             "grasp_quality")},
               "intuitive_2n": {"gq": float(i2n.value), "miv_index": float(i2n_mi), "miv_thumb": float(i2n_mt)},
               "table": [{k: (None if isinstance(x, float) and not math.isfinite(x) else x) for k, x in row.items()}
                         for row in table.to_dict("records")]}
    return {"summary": summary, "table": table}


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


def format_table(table: pd.DataFrame) -> pd.DataFrame:
    """The reproduction table as display strings: quantity, paper, ours, ratio, claim, holds."""
    rows = []
    for _, r in table.iterrows():
        single = not (isinstance(r["paper"], float) and math.isnan(r["paper"]))
        if single:
            paper, ours, ratio = _fmt(r["paper"], r["unit"]), _fmt(r["ours"], r["unit"]), f"{r['ratio']:.2f}"
        else:
            paper = f"{_fmt(r['paper_low'], r['unit'])}–{_fmt(r['paper_high'], r['unit'])}"
            ours = f"{_fmt(r['ours_low'], r['unit'])}–{_fmt(r['ours_high'], r['unit'])}"
            ratio = f"{r['ratio_low']:.2f} / {r['ratio_high']:.2f}"
        rows.append({"target": r["target"], "quantity": f"{r['quantity']} ({r['unit']})", "paper": paper,
                     "ours": ours, "ours / paper": ratio, "qualitative claim": r["claim"],
                     "holds": "yes" if r["holds"] else "no", "where printed": r["where"]})
    return pd.DataFrame(rows)


def best_designs(designs: list[Mapping[str, Any]], k: int = 2) -> list[Mapping[str, Any]]:
    """The ``k`` hand-design records of highest grasp quality, best first (stable on ties)."""
    return sorted(designs, key=lambda d: -float(d["gq"]))[:k]
