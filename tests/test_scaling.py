"""Scaling laws of the engine, exact over the whole allowed range, and named errors outside it.

* A force scale s multiplies every force (MIV, r_ball, CL, GQ) by s and the volumes by s^3 (FFS)
  and s^6 (GWS).
* With antipodal contacts the torsion of both fingers maps to the same wrench axis and nothing else
  does, so mu_rot = mu / torsion_ratio scales that axis alone: the GWS volume is proportional to
  1 / torsion_ratio, and CL = volume^(1/6) to torsion_ratio^(-1/6).
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handgrasp import config, human, montecarlo, robot, structure
from handgrasp.errors import ParameterError
from handgrasp.forceset import FORCE_RANGE, ForceSet
from handgrasp.quality import grasp_quality
from handgrasp.settings import GraspModel


def _pairs():
    out = [(human.index_forceset(), human.thumb_forceset())]
    mc = montecarlo.run_monte_carlo(n_per_class=1, seed=11, workers=1)
    for _, r in mc.iterrows():
        f = [robot.finger_forceset(robot.FingerDesign.equal_tensions(
            finger, structure.signs_from_string(r[f"{finger}_signs"]), total=config.PAPER[f"tension_sum_{finger}"]))
            for finger in config.FINGERS]
        out.append(tuple(f))
    return out


PAIRS = _pairs()


def _scaled(fs, s):
    return ForceSet.from_basis(s * fs.A, fs.C)


def _largest_force(fs):
    return float(np.max(np.linalg.norm(fs.A, axis=0)))


def _allowed_scales(a, b):
    """``(low, high)``: the scales s that keep both fingers' largest tendon force inside FORCE_RANGE."""
    big = (_largest_force(a), _largest_force(b))
    # a hair inside, so that rounding of s * force cannot step over an end
    return FORCE_RANGE[0] / min(big) * (1 + 1e-12), FORCE_RANGE[1] / max(big) * (1 - 1e-12)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(PAIRS) - 1), st.floats(0.0, 1.0))
def test_every_force_result_scales_linearly_over_the_allowed_range(k, u):
    # u spans the whole allowed range of this pair, both ends included (its forces set the range:
    # a finger of 150 N leaves less room up to 1e40 N than one of 50 N)
    a, b = PAIRS[k]
    lo, hi = _allowed_scales(a, b)
    s = float(np.exp(np.log(lo) + u * (np.log(hi) - np.log(lo))))
    s = min(max(s, lo), hi)
    q0, q = grasp_quality(a, b), grasp_quality(_scaled(a, s), _scaled(b, s))
    assert q.degenerate == q0.degenerate
    for field in ("value", "ball_radius", "characteristic_length"):
        assert getattr(q, field) == pytest.approx(s * getattr(q0, field), rel=1e-9), field
    assert q.volume == pytest.approx(s ** 6 * q0.volume, rel=1e-9)
    fa = _scaled(a, s)
    assert fa.miv == pytest.approx(s * a.miv, rel=1e-9)
    assert fa.volume == pytest.approx(s ** 3 * a.volume, rel=1e-9)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(PAIRS) - 1), st.floats(-4.0, 6.0))
def test_the_torsion_axis_scales_the_volume_exactly(k, log_ratio):
    a, b = PAIRS[k]
    ratio = 10.0 ** log_ratio
    ref = grasp_quality(a, b, GraspModel.of(torsion_ratio=7.0))
    q = grasp_quality(a, b, GraspModel.of(torsion_ratio=ratio))
    assert q.volume == pytest.approx(ref.volume * 7.0 / ratio, rel=1e-9)
    assert q.characteristic_length == pytest.approx(ref.characteristic_length * (7.0 / ratio) ** (1 / 6), rel=1e-9)


@pytest.mark.parametrize("target", [FORCE_RANGE[0] / 10, FORCE_RANGE[1] * 10, 1e200, 1e-200])
def test_forces_outside_the_range_are_refused_by_name(target):
    a = PAIRS[0][0]
    s = target / float(np.max(np.linalg.norm(a.A, axis=0)))  # largest tendon force = target
    with pytest.raises(ParameterError, match=r"outside the range the engine computes exactly, \[1e-40, 1e\+40\] N"):
        _scaled(a, s)


@pytest.mark.parametrize("ratio", [1e10, 1e-6])
def test_torsion_ratios_outside_the_exact_range_are_refused(ratio):
    a, b = PAIRS[0]
    with pytest.raises(ParameterError, match="torsion_ratio"):
        grasp_quality(a, b, GraspModel.of(torsion_ratio=ratio))


def test_no_torsion_is_the_exact_degenerate_limit():
    q = grasp_quality(*PAIRS[0], GraspModel.of(torsion_ratio=float("inf")))
    assert q.value == 0.0 and q.degenerate


def test_complex_and_boolean_input_is_refused():
    a = PAIRS[0][0]
    with pytest.raises(ParameterError, match="complex"):
        ForceSet.from_basis(a.A.astype(complex))
    with pytest.raises(ParameterError, match="complex"):
        robot.finger_forceset(robot.intuitive_2n("index"), posture=[0, 45j, 45, 10])
    d = robot.intuitive_2n("index")
    with pytest.raises(ParameterError, match="complex"):
        robot.FingerDesign("index", d.signs, d.centres, d.tensions.astype(complex))
    with pytest.raises(ParameterError, match="booleans"):
        ForceSet.from_basis(np.ones((3, 4), dtype=bool))


def test_cone_sides_are_capped_in_the_api_as_in_the_cli():
    with pytest.raises(ParameterError, match=r"cone_sides.*\[3, 512\]"):
        grasp_quality(*PAIRS[0], GraspModel.of(cone_sides=5000))
