"""Robotic finger designs, their force sets and the intuitive 2N designs."""

import numpy as np
import pytest

from handgrasp import ForceSet, config, robot
from handgrasp import structure as S
from handgrasp.errors import InadmissibleError, ParameterError, PostureError
from handgrasp.settings import hand_geometry

# An admissible N+1 index pattern (the first of the 304 in enumeration order).
FIG3 = np.array([[1, 1, -1, -1, -1], [0, 1, -1, 1, -1], [0, 0, 1, -1, -1], [0, 0, 0, 1, -1]])
#: The cadaver posture with the contacts at the tips, normals perpendicular (params/cadaver.yaml): the
#: geometry of the analytic cases below (J_v's last column is l_N n only with the contact at the tip).
CADAVER = hand_geometry(config.load("cadaver"))


def test_intuitive_2n_reference_numbers():
    """An independent implementation of the robot pipeline gives 7.36 N (IJRR wording) and 7.09 N (ASB12 naive).

    In the cadaver posture with the contacts at the tips, where that implementation was run.
    """
    gq, mi, mt = robot.hand_quality(robot.intuitive_2n("index"), robot.intuitive_2n("thumb"), **CADAVER)
    assert gq.value == pytest.approx(7.36, abs=0.01)
    assert gq.ball_radius == pytest.approx(1.35, abs=0.01)
    gq2, _, _ = robot.hand_quality(robot.intuitive_2n("index", "asb12"), robot.intuitive_2n("thumb", "asb12"),
                                   **CADAVER)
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
    # Shifted centres change the two sides' arms unequally and can destroy admissibility of R(u);
    # the force set then reports the degeneracy instead of a silent zero.
    for _ in range(10_000):
        shifted = t.replace(centres=rng.uniform(-1, 1, 5))
        if not S.is_admissible(shifted.moment_arms()):
            break
    else:
        pytest.fail("no centre shift destroyed admissibility in 10000 draws")
    gq, _, mt = robot.hand_quality(robot.FingerDesign.equal_tensions("index", FIG3), shifted)
    assert mt == 0.0 and "thumb" in gq.degenerate


def test_2n_designs_saturate_at_the_capped_friction_pyramid():
    """Why several random 2N designs have exactly the intuitive 2N design's GQ (7.361143 N).

    With two tendons on the distal joint, the fingertip normal force is capped by that joint alone
    (J_v's last column is l_N * n, so f_n <= F0 (D_N / 2) / l_N), and when the rest of the FFS
    contains the friction pyramid below that cap, FFS ∩ pyramid is exactly the capped pyramid:
    the same contact set, hence the same GQ, whatever the MIV (which also counts pulling forces).
    """
    from handgrasp.friction import friction_pyramid
    from handgrasp.grasp import finger_contact_vertices
    from handgrasp.settings import GraspModel

    pyr = friction_pyramid(GraspModel.of(mu=0.5, cone_sides=8))
    designs = {"intuitive": (robot.intuitive_2n("index"), robot.intuitive_2n("thumb")),
               # Monte Carlo seed 2013, class 2N, design 75
               "random": (robot.FingerDesign.equal_tensions("index", S.signs_from_string(
                   "-+--+-+-/00+-++++/0000+-++/000000+-")),
                   robot.FingerDesign.equal_tensions("thumb", S.signs_from_string(
                       "+--+++-+--/00+++-+-+-/0000--+-++/000000-+-+/00000000-+")))}
    gq = {}
    for name, (di, dt) in designs.items():
        q, mi, mt = robot.hand_quality(di, dt, **CADAVER)
        gq[name] = (q.value, mi, mt)
        for d, total, link in ((di, 764.0, 0.026), (dt, 478.0, 0.0275)):
            fs = robot.finger_forceset(d, posture=CADAVER[f"{d.finger}_posture"], contact=CADAVER[f"{d.finger}_contact"])
            s3, _ = finger_contact_vertices(fs, pyr, 0.5 / 7)
            cap = total / d.n_tendons * robot.joint_diameters(d.finger)[-1] / 2e3 / link
            assert np.allclose(s3[s3[:, 0] > 1e-9, 0], cap, rtol=1e-12)  # apex + 8 edges at the cap
            assert len(s3) == 9
    assert gq["random"][0] == pytest.approx(gq["intuitive"][0], rel=1e-12)
    assert gq["intuitive"][0] == pytest.approx(7.361143, abs=1e-6)
    assert gq["random"][1] < 0.2 * gq["intuitive"][1]  # very different index MIV, same GQ
