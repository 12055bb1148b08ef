"""The calibration fit (``handgrasp calibrate``): its evaluation, optimiser, resumption and scenario file."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from handgrasp import best_designs, config, faults, summary
from handgrasp.calibration import calibration_numbers, draw_sample, evaluate, fit, objective, report, spec
from handgrasp.paths import DATA_DIR, PARAMS_DIR
from handgrasp.settings import GraspModel, hand_geometry

TEST = config.load("test")


def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "handgrasp", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=600, start_new_session=True)


def test_the_calibration_numbers_are_the_studys_monte_carlo_numbers():
    # the fit's own scoring of the random designs against the study's Monte Carlo stage, bit for bit
    from handgrasp import montecarlo
    sample = draw_sample(TEST)
    got = calibration_numbers(TEST, sample)
    keys = ("terminations", "null_test", "tension_sum_index", "tension_sum_thumb", "miv_floor_index",
            "miv_floor_thumb")
    mc = montecarlo.run_monte_carlo(n_per_class=TEST["n_per_class"], seed=TEST["seed"], workers=1, progress=False,
                                    **hand_geometry(TEST), grasp_model=GraspModel.of(TEST),
                                    **{k: TEST[k] for k in keys})
    want = summary.monte_carlo_numbers(mc, human_gq=got["human_gq"])
    assert want == {k: got[k] for k in want}
    assert got["intuitive_2n_gq"] == summary.intuitive_numbers(TEST)["intuitive_2n_gq"]


def test_the_random_designs_do_not_depend_on_the_robot_inputs():
    moved = TEST.replace(index_dip=20.0, thumb_contact_tilt_deg=5.0)
    assert draw_sample(TEST) == draw_sample(moved)
    a, b = calibration_numbers(TEST, draw_sample(TEST)), calibration_numbers(moved, draw_sample(TEST))
    assert a["mc_median_N+1"] != b["mc_median_N+1"]  # ... while their scores do


def test_trials_stay_inside_the_ranges_and_differ_from_their_members():
    rng = np.random.default_rng(1)
    lo, hi = np.array([0.0, -10.0, 0.5]), np.array([1.0, 45.0, 1.0])
    pop = fit._latin(rng, 12, lo, hi)
    assert np.all((pop >= lo) & (pop <= hi))
    # every bin of each range holds one member (a Latin hypercube)
    for d in range(3):
        assert sorted(np.floor((pop[:, d] - lo[d]) / (hi[d] - lo[d]) * 12).astype(int)) == list(range(12))
    for _ in range(20):
        t = fit._trials(rng, pop, lo, hi)
        assert np.all((t >= lo) & (t <= hi))
        assert np.all(np.any(t != pop, axis=1))  # at least one crossed component per trial


def test_profiles_find_the_minimum_and_tell_pinned_from_free_inputs():
    rng = np.random.default_rng(2)
    xs, ys = rng.uniform(0, 1, 400), rng.uniform(0, 1, 400)
    history = [{"a": float(x), "b": float(y), "J": float((x - 0.3) ** 2)} for x, y in zip(xs, ys)]
    history.append({"a": 0.5, "b": 0.5, "J": None})  # an unscorable candidate is skipped
    prof = fit.profiles(history, {"a": (0.0, 1.0), "b": (0.0, 1.0)}, near_J=0.001)
    a, b = prof["inputs"]["a"], prof["inputs"]["b"]
    assert a["pinned"] and not b["pinned"]  # J depends on a only
    assert a["near_low"] >= 0.3 - math.sqrt(0.001) - 1e-12 and a["near_high"] <= 0.3 + math.sqrt(0.001) + 1e-12
    best_bin = min((j, c) for c, j in a["profile"] if j is not None)[1]
    assert abs(best_bin - 0.35) < 1e-12 or abs(best_bin - 0.25) < 1e-12
    assert prof["n_scored"] == 400


def test_the_fit_improves_on_its_start_and_reads_only_the_calibration_set(tmp_path: Path):
    res = fit.run_fit(TEST, out=tmp_path / "calibration", workers=1, log=None)
    assert res["J"] <= res["J_start"]
    held = pd.read_csv(DATA_DIR / "calibration_targets.csv")  # the sets as the file states them
    cal, other = held[held["set"] == "calibration"], held[held["set"] != "calibration"]
    assert list(res["residuals"]) == list(cal["id"])
    assert set(res["numbers"]) == set(cal["key"])
    assert not set(res["residuals"]) & set(other["id"])
    assert set(res["inputs"]) == set(spec().free)
    for name, (lo, hi) in spec().free.items():
        assert lo <= res["inputs"][name] <= hi
    # the recorded objective is the one of the recorded inputs
    values = calibration_numbers({**TEST, **res["inputs"]}, draw_sample(TEST))
    assert objective(values) == res["J"]
    # cached: a second call reads the file
    assert fit.run_fit(TEST, out=tmp_path / "calibration", workers=2, log=None) == res


@pytest.mark.slow  # two calibrations through the CLI, one killed: about 6 s
def test_an_interrupted_fit_resumes_to_the_same_result(tmp_path: Path):
    whole, cut = tmp_path / "whole" / "calibration", tmp_path / "cut" / "calibration"
    assert _cli("calibrate", "--config", "test", "--out", str(whole), "--workers", "1").returncode == 0
    killed = _cli("calibrate", "--config", "test", "--out", str(cut), "--workers", "2",
                  env={faults.SIGNAL_ENV: "SIGKILL@calibration/state"})
    assert killed.returncode != 0
    assert not (cut / fit.RESULT_FILE).exists() and list(cut.glob(".checkpoints/*/state.json"))
    again = _cli("calibrate", "--config", "test", "--out", str(cut), "--workers", "2")
    assert again.returncode == 0, again.stderr
    assert "resuming after generation 0" in again.stdout
    for name in (fit.RESULT_FILE, fit.HISTORY_FILE):
        assert (whole / name).read_bytes() == (cut / name).read_bytes(), name


def test_the_written_scenario_validates_and_holds_the_fitted_inputs(tmp_path: Path):
    res = fit.run_fit(TEST, out=tmp_path / "calibration", workers=1, log=None)
    path = fit.write_scenario(res, tmp_path / "mine.yaml", name="mine")
    scen = config.load(path)
    assert scen.name == "mine"
    assert {k: scen[k] for k in res["inputs"]} == res["inputs"]
    assert {k for k in config.SPEC if scen[k] != TEST[k]} <= set(res["inputs"])
    assert json.loads((tmp_path / "mine.fit.json").read_text())["J"] == res["J"]


@pytest.mark.slow
def test_the_calibrated_scenario_reproduces_its_recorded_objective():
    path = PARAMS_DIR / "calibrated.yaml"
    record = json.loads((PARAMS_DIR / "calibrated.fit.json").read_text())
    scen = config.load(path)  # validates every value
    base = config.load(record["scenario"])
    assert {k for k in config.SPEC if scen[k] != base[k]} <= set(spec().free)
    assert {k: scen[k] for k in record["inputs"]} == record["inputs"]
    values = calibration_numbers(scen, draw_sample(scen, workers=2))
    assert objective(values) == pytest.approx(record["J"], rel=1e-12)
    assert record["J"] <= record["J_start"]
    assert evaluate.CHUNK == 50


# --- the verdict split by set -------------------------------------------------------------------

def _summary_with(claims: list[dict]) -> dict:
    return {"verdict": {"claims": claims}}


def _claim(cid: str, reproduced: bool | None, direction: bool | None = None) -> dict:
    return {"id": cid, "quantity": cid, "unit": "N", "paper": 1.0, "ours": 1.0, "band_lo": 1.0, "band_hi": 1.0,
            "reproduced": reproduced, "consistent": reproduced, "direction": direction}


def test_set_counts_count_held_out_claims_apart_and_never_a_calibration_target():
    held = pd.read_csv(DATA_DIR / "calibration_targets.csv")
    cal_claims = list(dict.fromkeys(held.loc[held["set"] == "calibration", "claim"]))
    ho_claims = list(dict.fromkeys(held.loc[held["set"] == "held_out", "claim"]))
    s = _summary_with([_claim(c, True, True) for c in cal_claims[:3]] + [_claim(ho_claims[0], False, True),
                                                                          _claim(ho_claims[1], True, None),
                                                                          _claim(ho_claims[2], None, False)])
    counts = report.set_counts(s)
    assert counts["held_out"] == {"n": 2, "reproduced": 1, "consistent": 1, "with_direction": 2,
                                  "direction_holds": 1}
    assert counts["calibration"]["reproduced"] == 3  # shown, but a separate set
    table = report.readings_table({"a": s, "b": s})
    assert list(table["set"]).index("calibration") > list(table["set"]).index("held_out")


def test_the_sentences_say_a_failing_fit_first():
    rec = {"J": 0.3, "residuals": {"x": 0.5, "y": 0.01, "z": -0.2}}
    text = report.fit_sentence(rec, {"Fig. 2": 0.44}, labels={"x": "the X box"})
    assert text.startswith("No posture") and "1 of 3" in text
    assert "1 stay above the paper's and 1 below, so no input moves them all toward the paper" in text
    assert text.endswith("the largest miss is the X box at +65 %.")
    assert report.fit_sentence({"J": 0.0001, "residuals": {"x": 0.01}}, {}).startswith("The best posture")


# --- the paper's Fig. 9 designs -----------------------------------------------------------------

def test_step1_on_the_fig9_designs_climbs_and_respects_the_floors():
    free = best_designs.step1_scores(TEST, seeds=[0, 1], with_floors=False)
    assert (free["gq_step1"] >= free["gq_centred"]).all() and (free["gq_step1"] > free["gq_centred"]).any()
    kept = best_designs.step1_scores(TEST, seeds=[0], with_floors=True)
    for _, r in kept.iterrows():
        met = all(r[f"miv_{f}"] >= TEST[f"miv_floor_{f}"] for f in config.FINGERS)
        # with a floor never reached, step 1 accepts no move
        assert met or r["step1_moves_index"] == r["step1_moves_thumb"] == 0
    assert (free[["step1_moves_index", "step1_moves_thumb"]].to_numpy().sum(axis=1) > 0).all()
    # each seed is its own stream
    assert free.loc[0, "gq_step1"] != free.loc[1, "gq_step1"]


def test_the_verdict_box_labels_the_calibrated_reading_and_counts_only_held_out_claims():
    from handgrasp.book import facts
    assert facts.calibration_markdown({}) == ""
    c = {"J": 0.31, "J_start": 0.44, "targets": 16, "within_10pct": 9, "step2": [25.0, 30.0],
         "held_out": {"n": 15, "reproduced": 6}, "held_out_default": {"n": 15, "reproduced": 4}}
    text = facts.calibration_markdown({"calibration": c})
    assert "fitted, not evidence" in text and "6 of the 15 held-out claims" in text and "default: 4" in text
    assert "no posture and contacts fit all of them" in text
    assert "every one fitted" in facts.calibration_markdown({"calibration": {**c, "within_10pct": 16}})


def test_the_spread_points_are_the_best_then_the_farthest_near_best_candidates():
    history = [{"a": 0.5, "b": 0.5, "J": 0.10}, {"a": 0.52, "b": 0.5, "J": 0.11}, {"a": 0.0, "b": 0.0, "J": 0.12},
               {"a": 1.0, "b": 1.0, "J": 0.13}, {"a": 0.9, "b": 0.1, "J": 0.9}]  # the last is not near-best
    prof = fit.profiles(history, {"a": (0.0, 1.0), "b": (0.0, 1.0)}, near_J=0.05, spread_points=3)
    picked = [(p["inputs"]["a"], p["inputs"]["b"]) for p in prof["near_best"]]
    assert picked[0] == (0.5, 0.5) and set(picked[1:]) == {(0.0, 0.0), (1.0, 1.0)}
    assert fit.profiles(history, {"a": (0.0, 1.0), "b": (0.0, 1.0)}, near_J=0.05)["near_best"] == []


def test_departures_name_what_differs_from_the_fits_scenario_outside_the_fitted_inputs():
    rec = {"scenario": "paper", "inputs": {"index_dip": 30.0}}
    assert fit.departures("paper", rec) == []
    moved = fit.departures(config.load("paper").replace(mu=0.6, index_dip=20.0), rec)
    assert moved == ["mu"]
    assert "n_per_class" in fit.departures(TEST, rec) and "index_dip" not in fit.departures(TEST, rec)
    assert fit.calibrated_scenario("paper", rec)["index_dip"] == 30.0


def test_the_prediction_spread_brackets_each_held_out_value_and_skips_direction_only_claims():
    runs = pd.DataFrame({"step2_min": [26.0, 28.0], "step2_max": [30.0, 31.0], "step2_median": [29.0, 29.5],
                         "best_thumb_over_index_volume_min": [0.5, 2.0], "mc_median_N+1": [1.0, 9.0]})
    sp = report.prediction_spread(runs).set_index("key")
    assert sp.loc["step2_min", "paper_inside"] and not sp.loc["step2_max", "paper_inside"]  # 27.2 in, 34.8 out
    assert (sp.loc["step2_min", "low"], sp.loc["step2_min", "high"]) == (26.0, 28.0)
    assert "best_thumb_over_index_volume_min" not in sp.index  # no published value
    assert "mc_median_N+1" not in sp.index  # a calibration target, not held out
