"""The calibration targets and objective (handgrasp.calibration), fixed before any fit.

* the three sets partition the paper's claims: every claim of ``data/paper_claims.csv`` in exactly one
  of calibration, held_out and neither; the calibration set is the paper's pre-optimisation numbers;
* no held-out (or neither, or any other) value can change the objective, and every calibration value
  does;
* the objective's analytic cases, and a named error for every value that cannot enter it;
* the loader refuses a copy that differs from its source, and the spec refuses an objective or a
  free input the module does not implement.
"""

import json
import math
from collections import Counter

import pytest
from datacopy import copy_data, edit

from handgrasp import calibration, config, published
from handgrasp.errors import CalibrationError, DataFileError

#: The pre-optimisation numbers the issue names (Fig. 6 quartiles per class, the intuitive and naive
#: 2N, the best random design, "73 % weaker on average").
CALIBRATION_IDS = {f"mc_{s}_{c}" for s in ("q1", "median", "q3") for c in ("n1", "n2", "n3", "2n")} | {
    "intuitive_2n_gq", "naive_2n_asb12", "mc_best", "random_weaker_pct"}
#: Every optimisation-stage claim of paper_claims.csv (steps 1 and 2, Fig. 8, the 13-45 % and 435 %, Fig. 9).
OPTIMISATION_CLAIMS = {"step1_range", "step1_below_human", "step1_below_human_mean", "step2_over_step1",
                       "step2_range", "step2_median", "step2_above_human", "over_intuitive", "best_design_1",
                       "best_design_2", "conv1_final", "conv1_range_pct", "conv1_gain_50", "conv2_range_pct",
                       "conv2_gain_50", "optimised_thumb_vs_index_ffs", "optimised_thumb_vs_human_thumb"}


def keys_of(df):
    """Every key cell of a table's rows (key, key_low, key_high), empty cells left out."""
    return {k for c in ("key", "key_low", "key_high") for k in df[c] if isinstance(k, str) and k}


def paper_values():
    """A value for every calibration key equal to the paper's (J = 0), and for every other key of the file."""
    df = calibration.targets()
    values = {k: 50.0 for k in keys_of(df)}
    values.update({t.key: t.paper for t in calibration.calibration_set()})
    return values


# ---------------------------------------------------------------------------------------------
# the partition

def test_sets_partition_every_claim_exactly_once():
    df = calibration.targets()
    assert set(df["set"]) == set(published.CALIBRATION_SETS)
    rows = df[df["source"] == "paper_claims.csv"]
    counts = Counter(rows["claim"])
    assert set(counts) == set(published.claims()["id"]) and set(counts.values()) == {1}
    by_set = {s: set(df.loc[df["set"] == s, "id"]) for s in published.CALIBRATION_SETS}
    assert not (by_set["calibration"] & by_set["held_out"]) and not (by_set["calibration"] & by_set["neither"])
    assert not (by_set["held_out"] & by_set["neither"])
    assert sum(map(len, by_set.values())) == len(df) == df["id"].nunique()


def test_calibration_set_is_the_pre_optimisation_numbers_and_every_optimisation_claim_is_held_out():
    df = calibration.targets().set_index("id")
    assert set(df.index[df["set"] == "calibration"]) == CALIBRATION_IDS
    assert [t.id for t in calibration.calibration_set()] == list(df.index[df["set"] == "calibration"])
    held = set(df.index[df["set"] == "held_out"])
    assert OPTIMISATION_CLAIMS | {"fig7a_good"} == held
    neither = df[df["set"] == "neither"]
    assert set(neither.index) == {"human_gq", "human_index_vs_thumb_ffs", "jmd_count_n1", "jmd_count_n2",
                                  "jmd_count_2n"}
    assert all(isinstance(r, str) and r.strip() for r in df["reason"])
    # the Fig. 6 quartiles are the study's per-class box statistics (handgrasp.summary.numbers keys)
    for cls, tag in zip(config.CLASSES, ("n1", "n2", "n3", "2n")):
        assert [df.loc[f"mc_{s}_{tag}", "key"] for s in ("q1", "median", "q3")] == [
            f"mc_{s}_{cls}" for s in ("q1", "median", "q3")]


def test_calibration_keys_are_read_by_no_other_row():
    df = calibration.targets()
    cal = [t.key for t in calibration.calibration_set()]
    assert len(set(cal)) == len(cal) == len(CALIBRATION_IDS)
    assert not set(cal) & keys_of(df[df["set"] != "calibration"])


# ---------------------------------------------------------------------------------------------
# held-out values never change the objective; calibration values always do

@pytest.mark.parametrize("wild", [1e12, -1e12, 0.0, math.nan, math.inf, None, "text"])
def test_no_held_out_value_changes_the_objective(wild):
    values = paper_values()
    values[calibration.calibration_set()[0].key] *= 1.3  # J > 0, so a change could show
    base = calibration.objective(values)
    assert base > 0
    df = calibration.targets()  # which key is held out is read from the file, not from the module under test
    cal = keys_of(df[df["set"] == "calibration"])
    held = keys_of(df[df["set"] == "held_out"])
    assert len(held) >= len(OPTIMISATION_CLAIMS) and not held & cal
    perturbed = dict(values)
    for k in set(perturbed) - cal:  # every held-out and neither key, and every other number of a study
        perturbed[k] = wild
    assert held <= {k for k, v in perturbed.items() if v is wild}
    perturbed["some_other_number"] = wild
    assert calibration.objective(perturbed) == base
    assert calibration.residuals(perturbed) == calibration.residuals(values)
    only_cal = {k: v for k, v in values.items() if k in cal}  # held-out values absent altogether
    assert calibration.objective(only_cal) == base


@pytest.mark.parametrize("target", [t.id for t in calibration.calibration_set()])
def test_every_calibration_value_changes_the_objective(target):
    t = next(x for x in calibration.calibration_set() if x.id == target)
    values = paper_values()
    assert calibration.objective(values) == 0.0
    values[t.key] = t.paper * 0.9
    assert calibration.objective(values) > 0
    assert [k for k, r in calibration.residuals(values).items() if r != 0] == [target]


# ---------------------------------------------------------------------------------------------
# the objective's analytic cases

def test_objective_is_zero_at_the_paper_and_one_for_a_factor_e():
    values = paper_values()
    assert calibration.objective(values) == 0.0
    assert set(calibration.residuals(values).values()) == {0.0}
    force = next(t for t in calibration.calibration_set() if t.enters == "log_ratio")
    for factor, sign in ((math.e, 1), (1 / math.e, -1)):  # symmetric: over- and undershoot cost the same
        v = dict(values, **{force.key: factor * force.paper})
        assert calibration.objective(v) == pytest.approx(1.0, rel=1e-12)
        assert calibration.residuals(v)[force.id] == pytest.approx(sign, rel=1e-12)
    square = dict(values, **{force.key: math.e ** 2 * force.paper})  # squared: r = 2 costs 4
    assert calibration.objective(square) == pytest.approx(4.0, rel=1e-12)
    both = dict(values, **{t.key: math.e * t.paper for t in calibration.calibration_set()[:2]})
    assert calibration.objective(both) == pytest.approx(2.0, rel=1e-12)  # equal weights


def test_a_percentage_enters_through_its_complement():
    pct = next(t for t in calibration.calibration_set() if t.enters == "log_complement_ratio")
    assert pct.id == "random_weaker_pct" and pct.unit == "%"
    values = paper_values()
    # the mean random design e times the paper's share of the human hand: 100 - ours = e (100 - paper)
    values[pct.key] = 100 - math.e * (100 - pct.paper)
    assert calibration.residuals(values)[pct.id] == pytest.approx(1.0, rel=1e-12)
    assert calibration.objective(values) == pytest.approx(1.0, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# values that cannot enter the objective raise the named error

@pytest.mark.parametrize("bad, needle", [
    (math.nan, "not a finite number"), (math.inf, "not a finite number"), (-math.inf, "not a finite number"),
    (None, "not a finite number"), ("4.7", "not a finite number"), (True, "not a finite number"),
    (0.0, "must be > 0"), (-1.0, "must be > 0")])
def test_bad_force_value_is_a_named_error(bad, needle):
    t = calibration.calibration_set()[0]
    values = dict(paper_values(), **{t.key: bad})
    with pytest.raises(CalibrationError, match=needle) as info:
        calibration.objective(values)
    assert repr(t.id) in str(info.value) and repr(t.key) in str(info.value)
    with pytest.raises(CalibrationError):
        calibration.residuals(values)


@pytest.mark.parametrize("bad", [100.0, 120.0])
def test_percentage_at_or_above_100_is_a_named_error(bad):
    values = dict(paper_values(), mc_weaker_than_human_mean_pct=bad)
    with pytest.raises(CalibrationError, match="must be < 100"):
        calibration.objective(values)


@pytest.mark.parametrize("target", [t.id for t in calibration.calibration_set()])
def test_a_missing_calibration_value_is_a_named_error_never_skipped(target):
    t = next(x for x in calibration.calibration_set() if x.id == target)
    values = paper_values()
    del values[t.key]
    with pytest.raises(CalibrationError, match="no value given") as info:
        calibration.objective(values)
    assert repr(target) in str(info.value)


# ---------------------------------------------------------------------------------------------
# the loader: copies equal their sources, the partition is complete

@pytest.fixture
def data_copy(tmp_path):
    return copy_data(tmp_path, ("calibration_targets", "paper_claims", "paper_fig6"))


def test_copy_loads_like_the_original(data_copy):
    assert calibration.targets(data_copy).equals(calibration.targets())
    assert calibration.calibration_set(data_copy) == calibration.calibration_set()


@pytest.mark.parametrize("old, new, needle", [
    ("mc_best,calibration,paper_claims.csv,mc_best,,Best random design,N,13.1,",
     "mc_best,calibration,paper_claims.csv,mc_best,,Best random design,N,13.2,", "paper_claims.csv has 13.1"),
    ("Monte Carlo N+1 first quartile,N,3.65,", "Monte Carlo N+1 first quartile,N,3.70,", "paper_fig6.csv has 3.65"),
    ("mc_weaker_than_human_mean_pct,,,log_complement_ratio", "mc_weaker_than_human_mean_pct,,,log_ratio",
     "enters 'log_complement_ratio'"),
    ("best_design_1_gq,,,none", "best_design_1_gq,,,log_ratio", "only calibration rows enter the objective"),
    ("step2_median,held_out,", "step2_median,calibration,", "key 'step2_median', enters 'none'"),
    ("mc_q3_N+1,,,log_ratio", "mc_q1_N+1,,,log_ratio", "read by more than one row"),
    ("mc_q1_2N,,,log_ratio", "step2_median,,,log_ratio", "a calibration row and a held-out or neither row"),
    ("jmd_count_2n,neither,paper_claims.csv,jmd_count_2n,", "jmd_count_2x,neither,paper_claims.csv,jmd_count_2n,",
     "named after the claim"),
])
def test_loader_refuses_a_broken_row(data_copy, old, new, needle):
    edit(data_copy / "calibration_targets.csv", old, new)
    with pytest.raises(DataFileError, match="calibration_targets.csv") as info:
        calibration.targets(data_copy)
    assert needle in str(info.value)


def test_loader_refuses_a_claim_missing_or_listed_twice(data_copy):
    path = data_copy / "calibration_targets.csv"
    text = path.read_text()
    jmd = next(line for line in text.splitlines() if line.startswith("jmd_count_2n,"))
    # missing: the claim's row replaced by another (the file keeps its 39 rows)
    fig7b = "fig7b_poor,neither,paper_fig6.csv,T21b,value_N,Fig. 7b design,N,2.33,,,,,,none,a reason"
    path.write_text(text.replace(jmd, fig7b))
    with pytest.raises(DataFileError, match=r"listed exactly once .*missing: \['jmd_count_2n'\]"):
        calibration.targets(data_copy)
    # twice: a second row of a claim in another set
    human = next(line for line in text.splitlines() if line.startswith("human_gq,"))
    path.write_text(text.replace(jmd, human.replace(",neither,", ",held_out,")))
    with pytest.raises(DataFileError, match="column 'id' repeats human_gq"):
        calibration.targets(data_copy)


# ---------------------------------------------------------------------------------------------
# the spec: the objective the module computes, free inputs in the model's ranges, nothing unlisted

def test_spec_states_the_objective_and_the_free_inputs():
    s = calibration.spec()
    assert s.objective["formula"] == calibration.FORMULA and s.objective["weights"] == "equal"
    assert set(s.free) == {"index_mcp", "index_pip", "index_dip", "thumb_cmc_flex", "thumb_mp_ab", "thumb_mp_flex",
                           "thumb_ip", "index_contact_position", "thumb_contact_position", "index_contact_tilt_deg",
                           "thumb_contact_tilt_deg"}
    limits = {k: lim for f in config.FINGERS for k, lim in zip(config.POSTURE_KEYS[f], config.JOINT_LIMITS[f])}
    for name, rng in s.free.items():
        if name in limits:
            assert rng == limits[name], name  # posture: the Shadow joint limits
    assert not set(s.free) & set(s.fixed)
    assert {"index_ab", "thumb_cmc_ab", "mu", "torsion_ratio", "tension_sum_index", "tension_sum_thumb",
            "terminations", "link_lengths", "joint_diameters", "study"} <= set(s.fixed)


def _edit_prov(data_copy, change):
    path = data_copy / "calibration_targets.provenance.json"
    rec = json.loads(path.read_text())
    change(rec)
    path.write_text(json.dumps(rec))


@pytest.mark.parametrize("change, needle", [
    (lambda r: r["objective"].update(formula="J = sum of |r_i|"), "'objective' must state"),
    (lambda r: r["objective"].update(weights="1 / sd^2"), "'objective' must state"),
    (lambda r: r["objective"].update(reason=""), "needs its 'reason'"),
    (lambda r: r["free_inputs"][0].update(low=-30.0), "leaves what the model accepts"),
    (lambda r: r["free_inputs"][7].update(high=1.2), "leaves what the model accepts"),
    (lambda r: r["free_inputs"].append({"name": "mu", "low": 0.3, "high": 1.0, "reason": "x"}),
     "not a posture angle"),
    (lambda r: r["fixed_inputs"].pop(2), "neither free nor fixed: mu"),
    (lambda r: r["fixed_inputs"].append({"name": "index_mcp", "reason": "x"}), "also free"),
])
def test_spec_refuses_what_the_module_does_not_implement(data_copy, change, needle):
    _edit_prov(data_copy, change)
    with pytest.raises(DataFileError, match="calibration_targets.provenance.json") as info:
        calibration.spec(data_copy)
    assert needle in str(info.value)
