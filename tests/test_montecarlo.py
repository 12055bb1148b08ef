"""The Monte Carlo over structure matrices: streams, determinism across workers, table contents."""

import numpy as np
import pytest

from handgrasp import montecarlo as MC
from handgrasp import robot
from handgrasp import structure as S
from handgrasp.errors import ParameterError, PostureError
from handgrasp.settings import GraspModel


@pytest.fixture(scope="module")
def small():
    return MC.run_monte_carlo(n_per_class=3, seed=7, workers=1)


def test_identical_for_one_and_two_workers(small):
    assert MC.run_monte_carlo(n_per_class=3, seed=7, workers=2).equals(small)
    one = MC.run_monte_carlo(n_per_class=3, seed=7, workers=1, chunk_size=2)
    assert MC.run_monte_carlo(n_per_class=3, seed=7, workers=2, chunk_size=2).equals(one)
    # another chunking changes the batch evaluation, hence at most the round-off
    assert one.drop(columns=["gq", "r_ball", "cl"]).equals(small.drop(columns=["gq", "r_ball", "cl"]))
    assert np.allclose(one["gq"], small["gq"], rtol=1e-12, atol=0)


def test_design_stream_independent_of_other_designs(small):
    sub = MC.run_monte_carlo(n_per_class=2, classes=("2N", "N+1"), seed=7, workers=1)
    for cls in ("2N", "N+1"):
        a = sub[sub["class"] == cls].reset_index(drop=True)
        b = small[small["class"] == cls].iloc[:2].reset_index(drop=True)
        # the draws are the same bits; the GQ comes from a batch of another size (round-off only)
        assert a.drop(columns=["gq", "r_ball", "cl"]).equals(b.drop(columns=["gq", "r_ball", "cl"]))
        assert np.allclose(a["gq"], b["gq"], rtol=1e-12, atol=0)


def test_table_contents(small):
    assert list(small.columns) == list(MC.COLUMNS) and len(small) == 12
    for _, r in small.iterrows():
        si, st = MC.signs_from_string(r["index_signs"]), MC.signs_from_string(r["thumb_signs"])
        assert S.is_admissible(si) and S.is_admissible(st)
        assert np.array_equal(np.abs(si), S.class_template("index", r["class"]))
        assert np.array_equal(np.abs(st), S.class_template("thumb", r["class"]))
        assert r["n_tendons_index"] == si.shape[1] and r["index_draws"] >= 1
        assert r["floors_met"] == (r["index_miv"] >= 2.89 and r["thumb_miv"] >= 5.37)
        assert not r["degenerate"] and r["gq"] == pytest.approx(r["r_ball"] + r["cl"])
    # one row recomputed from scratch
    r = small.iloc[5]
    gq, mi, mt = robot.hand_quality(robot.FingerDesign.equal_tensions("index", MC.signs_from_string(r["index_signs"])),
                                    robot.FingerDesign.equal_tensions("thumb", MC.signs_from_string(r["thumb_signs"])))
    # the table comes from the batch kernel, this from grasp_quality: equal up to round-off
    assert gq.value == pytest.approx(r["gq"], rel=1e-12) and mi == r["index_miv"] and mt == r["thumb_miv"]


def test_draw_admissible_counts_draws():
    T = S.class_template("index", "N+1")
    signs, draws = MC.draw_admissible(T, np.random.default_rng(0))
    rng = np.random.default_rng(0)
    seq = np.concatenate([S.random_signs(T, rng, size=64) for _ in range((draws + 63) // 64)])
    ok = S.is_admissible_batch(seq)
    assert np.flatnonzero(ok)[0] + 1 == draws and np.array_equal(seq[draws - 1], signs)


def test_bad_arguments():
    with pytest.raises(ParameterError, match="classes"):
        MC.run_monte_carlo(n_per_class=1, classes=("N+4",))
    with pytest.raises(ParameterError, match="unknown"):
        MC.run_monte_carlo(n_per_class=1, friction=0.3)
    with pytest.raises(ParameterError, match="mu"):
        MC.run_monte_carlo(n_per_class=1, grasp_model=GraspModel.of(mu=-1.0))
    with pytest.raises(ParameterError, match=r"unknown Monte Carlo parameter\(s\) \['mu'\]"):
        MC.run_monte_carlo(n_per_class=1, mu=0.5)  # the grasp model is one object, not keywords
    with pytest.raises(ParameterError, match="grasp_model must be a handgrasp.GraspModel"):
        MC.run_monte_carlo(n_per_class=1, grasp_model={"mu": 0.5})
    with pytest.raises(ParameterError, match="n_per_class"):
        MC.run_monte_carlo(n_per_class=0)
    with pytest.raises(PostureError):
        MC.run_monte_carlo(n_per_class=1, index_posture=(0, 0, 0, 0))
    with pytest.raises(ParameterError, match="termination"):
        MC.run_monte_carlo(n_per_class=1, terminations={"index": {"N+2": (1, 2, 3, 4)}})


def test_alternative_templates():
    df = MC.run_monte_carlo(n_per_class=1, classes=("N+2",), seed=1, workers=1,
                            terminations={"index": {"N+2": (1, 2, 3, 4, 4, 4)}})
    assert df["index_signs"][0].split("/")[3].count("0") == 3


def test_routings_drawn_alone_are_the_monte_carlos_and_give_it_back(small):
    """draw_routings equals the Monte Carlo's routing columns, and the Monte Carlo from them is the same table."""
    r = MC.draw_routings(n_per_class=3, seed=7, workers=1)
    assert list(r.columns) == list(MC.ROUTING_COLUMNS)
    assert r.equals(small[list(MC.ROUTING_COLUMNS)])
    for checked in (False, True):
        again = MC.run_monte_carlo(n_per_class=3, seed=7, workers=2, routings=r, routings_checked=checked)
        assert again.to_csv(index=False) == small.to_csv(index=False)  # every bit
    # other geometry, the same routings: the same designs, other scores (computed, not copied)
    moved = MC.run_monte_carlo(n_per_class=3, seed=7, workers=1, routings=r, grasp_model=GraspModel.of(mu=0.8))
    direct = MC.run_monte_carlo(n_per_class=3, seed=7, workers=1, grasp_model=GraspModel.of(mu=0.8))
    assert moved.to_csv(index=False) == direct.to_csv(index=False)
    assert not np.array_equal(moved["gq"], small["gq"])
    # the given routings are the designs (not drawn again): another seed's, scored under this call's seed
    r8 = MC.draw_routings(n_per_class=3, seed=8, workers=1)
    used = MC.run_monte_carlo(n_per_class=3, seed=7, workers=1, routings=r8)
    assert used[list(MC.ROUTING_COLUMNS)].equals(r8) and not r8.equals(r)


def test_bad_routings_are_refused_by_name():
    r = MC.draw_routings(n_per_class=3, classes=("N+1", "2N"), seed=2, workers=1)
    with pytest.raises(ParameterError, match="class N[+]1 must hold designs 0 .. 3"):
        MC.run_monte_carlo(n_per_class=4, classes=("N+1",), seed=2, workers=1, routings=r)
    with pytest.raises(ParameterError, match="class N[+]2 must hold designs"):
        MC.run_monte_carlo(n_per_class=3, classes=("N+2",), seed=2, workers=1, routings=r)
    with pytest.raises(ParameterError, match="missing column"):
        MC.run_monte_carlo(n_per_class=3, classes=("N+1",), seed=2, workers=1, routings=r.drop(columns="index_draws"))
    with pytest.raises(ParameterError, match="DataFrame"):
        MC.run_monte_carlo(n_per_class=3, classes=("N+1",), seed=2, workers=1, routings=r.to_dict())
    # a matrix that does not fill its class's template (another termination) or is not admissible
    other = r.copy()
    other.loc[0, "index_signs"] = other.loc[other["class"] == "2N", "index_signs"].iloc[0]
    for checked in (False, True):  # the sampler's own table read back is still held to its templates
        with pytest.raises(ParameterError, match="does not fill the index template"):
            MC.run_monte_carlo(n_per_class=3, classes=("N+1",), seed=2, workers=1, routings=other,
                               routings_checked=checked)
    bad = r.copy()
    signs = MC.signs_from_string(bad.loc[0, "index_signs"])
    bad.loc[0, "index_signs"] = S.signs_to_string(np.abs(signs))  # every tendon on one side: not admissible
    with pytest.raises(ParameterError, match="is not admissible"):
        MC.run_monte_carlo(n_per_class=3, classes=("N+1",), seed=2, workers=1, routings=bad)
    with pytest.raises(ParameterError, match="unknown routing parameter"):
        MC.draw_routings(n_per_class=3, seed=2, workers=1, index_posture=(0, 40, 30, 20))
