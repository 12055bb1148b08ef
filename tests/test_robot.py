"""Robotic finger designs, their force sets and the intuitive 2N designs."""

import numpy as np
import pytest

from handgrasp import ForceSet, robot
from handgrasp import structure as S
from handgrasp.errors import InadmissibleError, ParameterError, PostureError

# An admissible N+1 index pattern (the first of the 304 in enumeration order).
FIG3 = np.array([[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]])


def test_intuitive_2n_reference_numbers():
    """method.md section 7 calibration: 7.36 N (IJRR wording) and 7.09 N (ASB12 naive)."""
    gq, mi, mt = robot.hand_quality(robot.intuitive_2n("index"), robot.intuitive_2n("thumb"))
    assert gq.value == pytest.approx(7.36, abs=0.01)
    assert gq.ball_radius == pytest.approx(1.35, abs=0.01)
    gq2, _, _ = robot.hand_quality(robot.intuitive_2n("index", "asb12"), robot.intuitive_2n("thumb", "asb12"))
    assert gq2.value == pytest.approx(7.09, abs=0.01)
    ab = robot.intuitive_2n("index").signs[0]
    assert ab.tolist() == [1, -1, 0, 0, 0, 0, 0, 0]
    assert robot.intuitive_2n("index", "asb12").signs[0].tolist() == [1, -1] * 4


def test_forceset_is_the_static_slice():
    d = robot.FingerDesign.equal_tensions("index", FIG3)
    fs = robot.finger_forceset(d)
    assert isinstance(fs, ForceSet) and fs.degenerate is None and fs.miv > 0
    assert np.isclose(d.tensions.sum(), robot.TENSION_SUM["index"])
    # every vertex f is balanced by admissible activations: J^T f = R F0 a for some a in [0,1]^m
    J, _, _ = robot.finger_jacobian("index")
    RF = d.moment_arms() * d.tensions
    from scipy.optimize import linprog
    for f in fs.vertices[:6]:
        res = linprog(np.zeros(5), A_eq=RF, b_eq=J.T @ f, bounds=[(0, 1)] * 5, method="highs")
        assert res.status == 0


def test_design_validation():
    with pytest.raises(InadmissibleError, match="row_signs"):
        robot.FingerDesign.equal_tensions("index", np.array([[1, 1, 1, 1, 1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]]))
    with pytest.raises(ParameterError):
        robot.FingerDesign.equal_tensions("thumb", FIG3)
    with pytest.raises(ParameterError):
        robot.FingerDesign("index", FIG3, np.zeros(4), np.array([1.0, 1, 1, 1, -1]))
    with pytest.raises(ParameterError):
        robot.FingerDesign("index", FIG3, np.full(4, 1.2), np.ones(5))
    d = robot.FingerDesign.equal_tensions("index", FIG3)
    with pytest.raises(ValueError):
        d.signs[0, 0] = 5
    with pytest.raises(PostureError):
        robot.finger_forceset(d, posture=(0, 0, 0, 0))


def test_hand_quality_unequal_tensions_and_centres():
    rng = np.random.default_rng(3)
    T = S.class_template("thumb", "N+3")
    while True:
        s = S.random_signs(T, rng)
        if S.is_admissible(s):
            break
    t = robot.FingerDesign("thumb", s, np.zeros(5), rng.dirichlet(np.ones(8)) * 478)
    gq, mi, mt = robot.hand_quality(robot.FingerDesign.equal_tensions("index", FIG3), t)
    assert gq.degenerate is None and gq.value > 0 and mi > 0 and mt > 0
    # Shifted centres change the two sides' arms unequally and can destroy admissibility of R(u):
    # this one does; the force set then reports the degeneracy instead of a silent zero.
    u = np.array([-0.49690656, -0.05272412, 0.17776285, 0.12832499, 0.30636896])
    shifted = t.replace(centres=u)
    assert not S.is_admissible(shifted.moment_arms())
    gq, _, mt = robot.hand_quality(robot.FingerDesign.equal_tensions("index", FIG3), shifted)
    assert mt == 0.0 and "thumb" in gq.degenerate
