"""handgrasp.assumptions: the effect sizes of the assumptions chapter are the package's own numbers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from handgrasp import assumptions, config, kinematics, robot, structure


def test_g5_variants_equal_direct_intuitive_2n():
    got = assumptions.intuitive_variants()
    for v in robot.INTUITIVE_VARIANTS:
        q, _, _ = robot.hand_quality(robot.intuitive_2n("index", v), robot.intuitive_2n("thumb", v))
        assert got[v] == pytest.approx(float(q.value), rel=1e-12)
    assert got["ijrr"] != pytest.approx(got["asb12"], abs=1e-3)


def test_g6_smaller_torsion_coefficient_gives_smaller_gq():
    t = assumptions.torsion_effect()
    assert list(t["torsion_ratio"]) == pytest.approx([7.0, 210.0, 21.0, 12.0])
    # a larger torsion_ratio is a smaller physical torsion coefficient gamma
    by_gamma = t.sort_values("gamma_mm")["grasp_quality_N"].to_numpy()
    assert np.all(np.diff(by_gamma) > 0)


def test_g4_counts():
    c = structure.admissible_counts_3dof()
    assert list(c["lp"]) == [24, 88, 296, 936]
    assert list(c["svd"]) == [24, 72, 200, 264]
    assert list(c["published"]) == [24, 88, 296, 872]


def test_g7_default_flagged_and_circumscribed_larger():
    c = assumptions.cone_effect(sides=(8, 32))
    assert int(c["default"].sum()) == 1
    assert c.loc[c["default"], ["cone_sides", "cone"]].values.tolist() == [[8, "inscribed"]]
    g = c.set_index(["cone_sides", "cone"])["grasp_quality_N"]
    for k in (8, 32):
        assert g[(k, "circumscribed")] > g[(k, "inscribed")]


def test_posture_variants_within_limits_and_distinct():
    v = assumptions.posture_variants(10.0)
    assert v["variant"].iloc[0] == "default"
    keys = set()
    for _, r in v.iterrows():
        for f in ("index", "thumb"):
            p = np.array(r[f"{f}_posture"])
            lim = np.array(kinematics.JOINT_LIMITS[f])
            assert np.all(p >= lim[:, 0]) and np.all(p <= lim[:, 1])
        keys.add((r["index_posture"], r["thumb_posture"]))
    assert len(keys) == len(v)
    # thumb CMC flexion is at its lower limit (0 deg), so its "-10 deg" variant is dropped
    assert not any("CMC flex -" in s for s in v["variant"])


def test_floor_effect_and_ranges_on_a_tiny_table():
    mc = pd.DataFrame({"class": ["N+1", "N+1", "N+2", "N+2", "N+3", "N+3", "2N", "2N"],
                       "gq": [1.0, 3.0, 2.0, 4.0, 5.0, 7.0, 6.0, 8.0],
                       "floors_met": [False, True, False, False, True, True, False, True]})
    f = assumptions.floor_effect(mc).set_index("class")
    assert f.loc["all", "floors_met"] == pytest.approx(0.5)
    assert f.loc["N+1", "median_floors_met_N"] == pytest.approx(3.0)
    assert np.isnan(f.loc["N+2", "median_floors_met_N"])
    assert f.loc["all", "median_floors_met_N"] == pytest.approx(np.median([3.0, 5.0, 7.0, 8.0]))


def test_small_monte_carlo_is_paired_across_postures():
    p = assumptions.posture_effect(10.0, n_per_class=2, seed=5, workers=1)
    var = assumptions.posture_variants(10.0)
    assert len(p) == len(var)
    assert np.all(np.isfinite(p["median_all"]))
    # each posture's row is that posture's own Monte Carlo (the designs drawn once, shared)
    from handgrasp import montecarlo
    for n in (0, len(var) - 1):
        mc = montecarlo.run_monte_carlo(n_per_class=2, seed=5, workers=1, progress=False,
                                        index_posture=var["index_posture"].iloc[n],
                                        thumb_posture=var["thumb_posture"].iloc[n])
        assert p["median_all"].iloc[n] == float(mc["gq"].median())
    t = assumptions.template_effect(n_per_class=2, seed=5, workers=1, classes=(("thumb", "N+3"),))
    assert list(t["termination"]) == [",".join(map(str, x)) for x in assumptions.template_alternatives("thumb", "N+3")]
    assert t["default"].tolist() == [True] + [False] * (len(t) - 1)
    assert np.all(np.isfinite(t["median_N"]))


def test_template_alternatives_are_every_extension_of_n_plus_1():
    from math import comb
    for finger, n in (("index", 4), ("thumb", 5)):
        for cls, k in (("N+2", 1), ("N+3", 2)):
            alts = assumptions.template_alternatives(finger, cls)
            assert len(alts) == len(set(alts)) == comb(n + k - 1, k)  # multisets of k extra joints
            assert alts[0] == config.PAPER.terminations()[finger][cls]
            assert all(len(t) == n + 1 + k and t.count(n) >= 2 for t in alts)
    assert assumptions.crossings((1, 2, 3, 3, 4, 4, 5, 5), 5) == (8, 7, 6, 4, 2)


def test_crossing_effect_recovers_a_linear_dependence():
    # median = 2 N per tendon across joint 2 (constructed), none on joint 1 (constant count)
    rows = [{"finger": "index", "class": "N+2", "median_N": 1.0 + 2.0 * c2, "cross_j1": 6.0, "cross_j2": c2,
             "cross_j3": 3.0, "cross_j4": 2.0} for c2 in (4.0, 5.0, 6.0)]
    e = assumptions.crossing_effect(pd.DataFrame(rows)).set_index("joint")
    assert e.loc[2, "slope_N_per_tendon"] == pytest.approx(2.0)
    assert np.isnan(e.loc[1, "slope_N_per_tendon"])
    assert e.loc[2, "median_at_max_N"] == pytest.approx(13.0)


@pytest.mark.parametrize("study", ["sd", "rounding"])
def test_human_draws_equal_one_hand_at_a_time(study):
    """The perturbed human hands, batched, against each hand's own force sets and grasp_quality call.

    The hands are redrawn here from the same stream, in the order the docstrings give (per hand: the
    index matrix, then the thumb), so the draws themselves are checked too.
    """
    from handgrasp import human
    from handgrasp.forceset import ForceSet
    from handgrasp.quality import grasp_quality

    n = 12
    rng = np.random.default_rng(2024)
    hands = []
    if study == "sd":
        got = assumptions.sd_study(n, 2024)
        mean_i, sd_i = human.index_basis() / human.INDEX_SCALE, human.index_basis_sd()
        norms, sd_t = human.thumb_norms()
        for _ in range(n):
            Pi = human.INDEX_SCALE * (mean_i + rng.standard_normal(mean_i.shape) * sd_i)
            hands.append((Pi, human.thumb_basis() * np.maximum(0.0, 1.0 + rng.standard_normal(norms.shape) * sd_t / norms)))
    else:
        got = assumptions.rounding_study(n, 2024)
        Bi, Bt = human.index_basis() / human.INDEX_SCALE, human.thumb_basis() / human.THUMB_SCALE
        hi, ht = human.rounding_half_units()
        for _ in range(n):
            Pi = human.INDEX_SCALE * (Bi + rng.uniform(-1, 1, Bi.shape) * hi)
            hands.append((Pi, human.THUMB_SCALE * (Bt + rng.uniform(-1, 1, Bt.shape) * ht)))
    assert len(got) == n
    for row, (Pi, Pt) in zip(got.itertuples(), hands):
        ifs, tfs = ForceSet.from_basis(Pi[:3], Pi[3:4]), ForceSet.from_basis(Pt)
        q = grasp_quality(ifs, tfs)
        assert (row.index_miv, row.thumb_miv) == (float(ifs.miv), float(tfs.miv))  # bit for bit
        assert row.grasp_quality_N == pytest.approx(float(q.value), rel=1e-9, abs=0.0)
        assert row.ball_radius_N == pytest.approx(float(q.ball_radius), rel=1e-9, abs=0.0)
        assert row.characteristic_length_N == pytest.approx(float(q.characteristic_length), rel=1e-9, abs=0.0)
