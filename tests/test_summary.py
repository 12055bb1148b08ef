"""Reproduction table: the claims file, the numbers and the holds-rules on synthetic results."""

import shutil

import numpy as np
import pandas as pd
import pytest

from handgrasp import statistics, summary
from handgrasp.errors import DataFileError
from handgrasp.paths import DATA_DIR


def synthetic():
    rng = np.random.default_rng(0)
    mc = pd.DataFrame({"class": np.repeat(summary.CLASS_ORDER, 50), "gq": rng.uniform(1, 12, 200),
                       "floors_met": rng.random(200) < 0.1})
    crossover = {"selected": pd.DataFrame({"gq": [12.0, 11.0, 10.0]}),
                 "crossed": pd.DataFrame({"gq": [12.0, 11.0, 10.0, 3.0]})}
    step1 = {"designs": [{"gq": g} for g in (20.0, 19.5, 19.3)]}
    step2 = {"designs": [{"gq": g} for g in (34.8, 30.0, 29.0)]}
    it = np.arange(151)
    c1 = pd.concat([pd.DataFrame({"run": r, "iteration": it, "gq": 12 + 4 * (1 - np.exp(-it / (20 + r))),
                                  "miv_index": 3.0, "state_0": 0.01 * r, "state_1": -0.02 * r})
                    for r in range(11)])
    c2 = pd.concat([pd.DataFrame({"run": r, "iteration": it, "gq": 16 + 8 * (1 - np.exp(-it / 10)),
                                  "miv_index": 2.9, "state_0": 100.0 + r, "state_1": 664.0 - r})
                    for r in range(10)])
    conv = {"stats": statistics.convergence_stats(c1, c2, gain_iteration=50)}
    return mc, crossover, step1, step2, conv


def test_claims_file_is_complete():
    df = summary.claims()
    assert df["id"].is_unique
    assert set(df["id"]) == set(summary.CLAIM_RULES)
    assert {"T6", "T7", "T8", "T9", "T16", "T17", "T18", "T19", "T20"} <= set(df["target"])


def test_numbers_and_table():
    v = summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0)
    assert v["step1_min"] == 19.3 and v["step1_max"] == 20.0
    assert v["step1_below_human_min_pct"] == pytest.approx(100 * (1 - 20 / 24))
    assert v["step2_over_step1_mean_pct"] == pytest.approx(100 * np.mean([34.8 / 20, 30 / 19.5, 29 / 19.3]) - 100)
    assert v["step2_over_intuitive_max_pct"] == pytest.approx(100 * (34.8 / 6.5 - 1))
    assert v["best_design_1_gq"] == 34.8 and v["best_design_2_gq"] == 30.0
    assert v["conv2_gain_at_50_mean_pct"] == pytest.approx(100 * (1 - np.exp(-5)) / (1 - np.exp(-15)))
    assert 0 < v["conv1_range_pct_of_mean"] < 5
    st = synthetic()[4]["stats"]
    assert st["step1"]["final_state_range"] == pytest.approx([0.1, 0.2])
    assert st["step2"]["final_miv_index_min"] == 2.9



def _extra(v):
    """The numbers the synthetic study lacks (volumes, JMD counts), set to satisfy their claims."""
    return {**v, "human_index_over_thumb_volume": 4.0, "best_thumb_over_index_volume_min": 1.5,
            "best_thumb_over_human_thumb_volume_min": 3.0, "jmd_unique_lp_N+1": 12.0, "jmd_unique_lp_N+2": 80.0,
            "jmd_unique_lp_2N": 160.0, "conv1_joints_spread_over_0.2": 0.0}


def test_verdict_counts_are_a_recount_of_the_rows():
    v = _extra(summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    verd, table = summary.verdict(v)
    assert verd["claims_total"] == len(table) == len(summary.claims()) == len(verd["claims"])
    tol = [c for c in verd["claims"] if c["reproduced"] is not None]
    assert verd["with_tolerance"] == len(tol) == int((table["tolerance"] != "none").sum())
    assert verd["reproduced"] == sum(c["reproduced"] for c in tol)
    assert verd["consistent"] == sum(c["consistent"] for c in tol)
    directed = [c for c in verd["claims"] if c["direction"] is not None]
    assert verd["with_direction"] == len(directed) == sum(r is not None for r in summary.CLAIM_RULES.values())
    assert verd["direction_holds"] == sum(c["direction"] for c in directed)
    for c in verd["claims"]:
        assert {"paper", "ours", "band_lo", "band_hi", "tolerance", "reproduced", "consistent", "direction",
                "failed"} <= set(c)
        assert not any(k in c for k in ("within_tolerance", "holds")), "the old, flattering verdict names are gone"
    by = {c["id"]: c for c in verd["claims"]}
    assert by["best_design_1"]["reproduced"] and by["best_design_1"]["direction"]  # 34.8 = 34.8
    assert by["step1_range"]["paper"] == [19.3, 20.8] and by["step1_range"]["ours"] == [19.3, 20.0]


def test_the_far_end_of_the_seed_band_is_not_called_reproduced():
    # issue 17: the reported seed's best design is 26.78 N, another seed's 33.76 N, the paper's 34.8 N.
    # 26.78 is 23 % below 34.8 (tolerance 10 %): not reproduced; 33.76 is within 10 %: consistent with
    # seed variation, and that is all it may be called.
    v = _extra(summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    ours = {**v, "best_design_1_gq": 26.78}
    other = {**v, "best_design_1_gq": 33.76}
    by = {c["id"]: c for c in summary.verdict(ours, [other])[0]["claims"]}
    c = by["best_design_1"]
    assert c["reproduced"] is False and c["consistent"] is True
    assert c["direction"] is True  # 26.78 N is above the human's 24 N: the direction holds
    assert c["failed"] and c["failed"][0].startswith("not reproduced: ours 26.78 N is outside 31.32–38.28 N")
    shown = summary.format_table(summary.verdict(ours, [other])[1], 2).set_index("quantity")
    row = shown.loc["Best design (Result #1) (N)"]
    assert (row[summary.REPRODUCED], row[summary.CONSISTENT]) == ("no", "yes")
    assert "within tolerance" not in " ".join(shown.columns)


def test_a_numeric_claim_gets_no_factor_of_two_rule():
    # issue 17: the human 24.0 N "held" anywhere in 12-48 N, a step-1 shortfall of 33 % "held" against
    # the paper's 13-20 %. A number is judged by the numeric verdicts only.
    df = summary.claims().set_index("id")
    assert not df["rule"].str.contains("factor of 2").any(), df.loc[df["rule"].str.contains("factor"), "rule"]
    mc, cross, s1, s2, conv = synthetic()
    s1 = {"designs": [{"gq": 16.0 * f} for f in (1.0, 1.0, 1.0)]}  # 33 % below a 24 N human
    v = _extra(summary.numbers(mc, cross, s1, s2, conv, human_gq=24.0, intuitive_2n_gq=6.5,
                               intuitive_2n_asb12_gq=6.0))
    by = {c["id"]: c for c in summary.verdict({**v, "human_gq": 13.0})[0]["claims"]}
    assert by["human_gq"]["direction"] is None and by["human_gq"]["reproduced"] is False
    by = {c["id"]: c for c in summary.verdict(v)[0]["claims"]}
    for cid in ("step1_below_human", "step1_below_human_mean"):
        assert by[cid]["direction"] is None and by[cid]["reproduced"] is False and by[cid]["consistent"] is False
    assert by["step1_range"]["direction"]  # every step-1 design below the human: the order holds


def test_a_flattering_rule_is_not_held():
    # every step-1 design 47 % below the human: the paper says 13-20 % below; that claim must fail
    mc, cross, s1, s2, conv = synthetic()
    s1 = {"designs": [{"gq": 24.0 * 0.53} for _ in range(3)]}
    v = _extra(summary.numbers(mc, cross, s1, s2, conv, human_gq=24.0, intuitive_2n_gq=6.5,
                               intuitive_2n_asb12_gq=6.0))
    assert v["step1_below_human_min_pct"] == pytest.approx(47.0)
    verd, _ = summary.verdict(v)
    by = {c["id"]: c for c in verd["claims"]}
    assert not by["step1_below_human"]["reproduced"] and not by["step1_below_human"]["consistent"]
    assert by["step1_range"]["direction"]  # still below the human, which is all that claim says


def test_every_optimised_design_must_beat_the_human():
    mc, cross, s1, s2, conv = synthetic()
    s2 = {"designs": [{"gq": g} for g in (34.8, 30.0, 23.0)]}  # one below the human's 24
    v = _extra(summary.numbers(mc, cross, s1, s2, conv, human_gq=24.0, intuitive_2n_gq=6.5,
                               intuitive_2n_asb12_gq=6.0))
    by = {c["id"]: c for c in summary.verdict(v)[0]["claims"]}
    assert not by["step2_range"]["direction"]
    assert by["step2_range"]["failed"][-1] == ("direction fails: every step-2 design is above our human GQ (measured: "
                                              "the weakest step-2 design 23 N, our human GQ 24 N)")
    assert by["best_design_1"]["direction"]


def test_a_failing_claim_names_the_part_of_its_rule_that_failed():
    # issue 17: step-1 convergence failed "because of the GQ range", but the range passed and the
    # spread of the joint centres failed
    v = _extra(summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    v = {**v, "conv1_final_min": 16.1, "conv1_final_max": 16.15, "conv1_joints_spread_over_0.2": 3.0}
    c = {c["id"]: c for c in summary.verdict(v)[0]["claims"]}["conv1_final"]
    assert c["reproduced"] and c["consistent"] and c["direction"] is False
    assert len(c["failed"]) == 1 and c["failed"][0].startswith("direction fails: the final joint centres agree")
    assert c["failed"][0].endswith("(measured: joints whose final centres spread more than 0.2: 3)")


def test_within_the_band_is_consistent_not_reproduced():
    v = _extra(summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    far = {**v, "best_design_1_gq": 20.0}
    # our seed alone is far from 34.8 N; a second seed within 10 % brings the band to the paper
    alone = {c["id"]: c for c in summary.verdict(far)[0]["claims"]}
    banded = {c["id"]: c for c in summary.verdict(far, [{**v, "best_design_1_gq": 32.0}])[0]["claims"]}
    assert not alone["best_design_1"]["consistent"] and not alone["best_design_1"]["reproduced"]
    assert banded["best_design_1"]["consistent"] and not banded["best_design_1"]["reproduced"]
    assert banded["best_design_1"]["band_lo"] == 20.0 and banded["best_design_1"]["band_hi"] == 32.0
    assert banded["best_design_1"]["direction_fraction"] == 0.5  # 20 N is below the human 24 N, 32 N above


def test_a_failing_claim_is_reported():
    v = _extra(summary.numbers(*synthetic(), human_gq=40.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    by = {c["id"]: c for c in summary.verdict(v)[0]["claims"]}
    assert not by["step2_range"]["direction"] and not by["human_gq"]["reproduced"]


@pytest.mark.parametrize("counts, central, want", [
    ({"with_tolerance": 27, "reproduced": 21, "with_direction": 21, "direction_holds": 21}, True, "[Re]"),
    ({"with_tolerance": 27, "reproduced": 20, "with_direction": 21, "direction_holds": 21}, True, "[~Re]"),
    ({"with_tolerance": 27, "reproduced": 27, "with_direction": 21, "direction_holds": 20}, True, "[~Re]"),
    ({"with_tolerance": 27, "reproduced": 8, "with_direction": 21, "direction_holds": 19}, True, "[~Re]"),
    ({"with_tolerance": 27, "reproduced": 27, "with_direction": 21, "direction_holds": 21}, False, "[¬Re]"),
    ({"with_tolerance": 27, "reproduced": 27, "with_direction": 21, "direction_holds": 10}, True, "[¬Re]"),
])
def test_the_one_line_label_follows_its_written_rule(counts, central, want):
    # 21/27 = 0.78 >= 3/4 and 20/27 = 0.74 < 3/4 (RE_SHARE); 10/21 < 1/2 (NOT_RE_SHARE)
    lab, reason = summary.label(counts, central)
    assert lab == want, reason
    assert summary.RE_SHARE == 0.75 and summary.NOT_RE_SHARE == 0.5 and "75%" in summary.LABEL_RULE


def test_tolerances_parse_and_reject():
    assert summary.Tolerance.parse("rel 0.10").interval(20.0) == pytest.approx((18.0, 22.0))
    assert summary.Tolerance.parse("abs 5").interval(13.0) == (8.0, 18.0)
    assert summary.Tolerance.parse("exact").interval(80.0) == (80.0, 80.0)
    assert summary.Tolerance.parse("none").interval(1.0) is None
    for bad in ("rel", "rel -1", "rel x", "about 10 %"):
        with pytest.raises(DataFileError, match="tolerance"):
            summary.Tolerance.parse(bad)


def test_every_claim_has_a_tolerance_fixed_by_its_unit():
    df = summary.claims()
    want = {"N": "rel 0.10", "%": "abs 5", "count": "exact", "ratio": "none"}
    assert (df["tolerance"] == df["unit"].map(want)).all(), df[["id", "unit", "tolerance"]]


def test_bad_claims_file(tmp_path):
    shutil.copy(DATA_DIR / "paper_claims.provenance.json", tmp_path)
    text = (DATA_DIR / "paper_claims.csv").read_text()
    (tmp_path / "paper_claims.csv").write_text(text.replace("\nhuman_gq,", "\nunknown_claim,", 1))
    with pytest.raises(DataFileError, match="row 2: claim 'unknown_claim' has no rule"):
        summary.claims(tmp_path)


def test_a_failing_direction_rule_gives_ratios_without_a_unit_and_forces_in_newtons():
    # volume ratios end in _min like forces do; they must not read "0.2638 N"
    assert summary._measured("best_thumb_over_index_volume_min", 0.2638) == "the smaller ratio 0.2638"
    assert summary._measured("human_index_over_thumb_volume", 2.5) == "the ratio 2.5"
    assert summary._measured("step2_min", 22.9) == "the weakest step-2 design 22.9 N"
    # the same slip as the count: "the share by iteration 50 71 %" read as "50 71"
    assert summary._measured("conv2_gain_at_50_mean_pct", 71.0) == "the share by iteration 50: 71 %"


def test_a_measured_count_does_not_run_into_its_threshold():
    # issue 17: "joints whose final centres spread more than 0.2 3" read as "0.2 3"
    assert (summary._measured("conv1_joints_spread_over_0.2", 3.0)
            == "joints whose final centres spread more than 0.2: 3")


def test_a_claim_without_a_failure_shows_no_nan_in_what_failed():
    # issue 17: the table read back from disk has NaN, not "", where nothing failed; the results page
    # printed "Human grasp quality (N): nan" for every claim that did not fail
    v = _extra(summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    table = summary.verdict(v)[1]
    table["failed"] = table["failed"].replace("", float("nan"))
    shown = summary.format_table(table)
    assert "nan" not in " ".join(shown["what failed"]).lower()
    assert (shown["what failed"] == "–").any() and (shown["what failed"] != "–").any()
