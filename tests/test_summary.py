"""Reproduction table: the claims file, the numbers and the holds-rules on synthetic results."""

import shutil

import numpy as np
import pandas as pd
import pytest

from handgrasp import mcmc, summary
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
    conv = {"stats": mcmc.convergence_stats(c1, c2, gain_iteration=50)}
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
    t = summary.reproduction_table(v)
    assert len(t) == len(summary.claims())
    row = t.set_index("id").loc["best_design_1"]
    assert row["ratio"] == pytest.approx(1.0) and row["holds"]
    assert t.set_index("id").loc["step1_range", "ratio_low"] == pytest.approx(1.0)
    assert t["holds"].all()  # the synthetic numbers were built to satisfy every claim


def test_a_failing_claim_is_reported():
    v = summary.numbers(*synthetic(), human_gq=40.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0)
    t = summary.reproduction_table(v).set_index("id")
    assert not t.loc["step2_range", "holds"] and not t.loc["human_gq", "holds"]


def test_bad_claims_file(tmp_path):
    shutil.copy(DATA_DIR / "paper_claims.provenance.json", tmp_path)
    text = (DATA_DIR / "paper_claims.csv").read_text()
    (tmp_path / "paper_claims.csv").write_text(text.replace("\nhuman_gq,", "\nunknown_claim,", 1))
    with pytest.raises(DataFileError, match="row 2: claim 'unknown_claim' has no rule"):
        summary.claims(tmp_path)
