"""Shadow-hand finger kinematics: chain geometry, contact frame, Jacobian, posture errors."""

import numpy as np
import pytest

from handgrasp import kinematics as K
from handgrasp.errors import ParameterError, PostureError
from handgrasp.settings import ContactGeometry


@pytest.mark.parametrize("finger", K.FINGERS)
def test_default_posture_within_limits_and_link_lengths(finger):
    chain = K.forward_kinematics(finger)
    seg = np.linalg.norm(np.diff(chain.points, axis=0), axis=1)
    expected = [x for x in K.LINK_AFTER_JOINT[finger] if x > 0]
    assert np.allclose(seg, expected)
    F = chain.contact_frame
    assert np.allclose(F.T @ F, np.eye(3)) and np.isclose(np.linalg.det(F), 1.0)


@pytest.mark.parametrize("finger", K.FINGERS)
def test_jacobian_matches_finite_differences(finger):
    q = np.array(K.DEFAULT_POSTURE[finger])
    J = K.contact_jacobian(finger, q)
    chain = K.forward_kinematics(finger, q)
    h = 1e-6
    for i in range(len(q)):
        dq = q.copy()
        dq[i] += np.rad2deg(h)
        tip = K.forward_kinematics(finger, dq).tip
        num = chain.contact_frame.T @ (tip - chain.tip) / h
        assert np.allclose(J[:, i], num, atol=1e-7)


def test_index_flexion_moves_tip_palmar_and_distal_joint_radius():
    # the cadaver posture with the contact at the tip, normal perpendicular (params/cadaver.yaml)
    J = K.contact_jacobian("index", [0.0, 45.0, 45.0, 10.0], contact=ContactGeometry("index", 1.0, 0.0))
    # DIP flexion: tip moves along the palmar normal by the distal link length (26 mm).
    assert np.allclose(J[:, 3], [0.026, 0.0, 0.0])
    # Every flexion column has a positive palmar component in this flexed posture.
    assert np.all(J[0, 1:] > 0)


def test_first_joint_does_not_change_contact_jacobian():
    a = K.contact_jacobian("thumb", (45, 0, 0, 10, 45))
    b = K.contact_jacobian("thumb", (-30, 0, 0, 10, 45))
    assert np.allclose(a, b)


def test_posture_errors():
    with pytest.raises(PostureError, match="MCP flex"):
        K.contact_jacobian("index", (0, 100, 45, 10))
    with pytest.raises(PostureError, match="singular"):
        K.contact_jacobian("index", (0, 0, 0, 0))
    with pytest.raises(PostureError, match="nearly singular"):
        K.contact_jacobian("index", (0, 1e-4, 0, 1e-4))
    with pytest.raises(ParameterError):
        K.contact_jacobian("index", (0, 45, 45))
    with pytest.raises(ParameterError):
        K.contact_jacobian("middle")


def test_left_null_space():
    J = K.contact_jacobian("thumb")
    Nl = K.left_null_space(J)
    assert Nl.shape == (5, 2)
    assert np.allclose(J @ Nl, 0) and np.allclose(Nl.T @ Nl, np.eye(2))
