"""The settings value objects (handgrasp.settings): the grasp model and a fingertip's contact geometry.

Each is frozen, validated once at construction and built from a scenario.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import handgrasp
from handgrasp import config, human, kinematics, robot
from handgrasp.batch import grasp_quality_batch
from handgrasp.errors import ParameterError
from handgrasp.quality import grasp_quality
from handgrasp.settings import ContactGeometry, GraspModel, hand_geometry

#: One value outside its rule per field (the message must name that field).
BAD = [("mu", -0.1), ("mu", math.nan), ("mu", "0.5"), ("torsion_ratio", 0.0), ("torsion_ratio", -7.0),
       ("cone_sides", 2), ("cone_sides", 8.0), ("cone_sides", True), ("cone", "outer"), ("ball_radius", 0.0),
       ("ball_radius", math.inf)]


@pytest.fixture(scope="module")
def human_pair():
    return human.index_forceset(), human.thumb_forceset()


def test_a_grasp_model_is_frozen_and_hashable():
    m = GraspModel.of()
    for key in config.GRASP_KEYS:
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(m, key, getattr(m, key))
    assert m == GraspModel.of() and hash(m) == hash(GraspModel.of())  # a cache key (pinch constants, blocks)
    assert handgrasp.GraspModel is GraspModel and "GraspModel" in handgrasp.__all__


@pytest.mark.parametrize("key,bad", BAD)
def test_a_bad_value_is_refused_at_construction_naming_its_field(key, bad):
    pattern = rf"^parameter '{key}' = .* is not allowed: expected "
    with pytest.raises(ParameterError, match=pattern):
        GraspModel(**{**GraspModel.of().as_dict(), key: bad})
    with pytest.raises(ParameterError, match=pattern):
        GraspModel.of(**{key: bad})
    with pytest.raises(ParameterError, match=pattern):
        GraspModel.of({**config.PAPER, key: bad})  # a scenario-like mapping with the bad value


def test_construction_normalises_the_types():
    m = GraspModel.of(mu=1, ball_radius=0.05, cone_sides=np.int64(16))
    assert (m.mu, m.ball_radius, m.cone_sides) == (1.0, 0.05, 16)
    assert type(m.mu) is float and type(m.torsion_ratio) is float and type(m.cone_sides) is int


def test_an_unknown_setting_is_refused():
    with pytest.raises(ParameterError, match=r"^unknown grasp setting 'friction'; allowed: mu, torsion_ratio"):
        GraspModel.of(friction=0.5)
    with pytest.raises(ParameterError, match=r"^unknown grasp setting 'object_radius'"):
        GraspModel.of().replace(object_radius=0.03)


@pytest.mark.parametrize("scenario", ["paper", "cadaver", "quick", "test", "calibrated",
                                      config.load("paper", mu=0.8, cone_sides=16, ball_radius=0.05)])
def test_of_a_scenario_has_the_scenarios_values(scenario):
    s = config.load(scenario)
    m = GraspModel.of(s)  # the scenario's other keys are ignored
    assert m.as_dict() == {k: s[k] for k in config.GRASP_KEYS}
    assert list(m.as_dict()) == list(config.GRASP_KEYS)
    assert GraspModel.of(dict(s)) == m
    assert GraspModel.of(s, mu=0.25) == GraspModel(**{**m.as_dict(), "mu": 0.25})
    assert GraspModel.of() == GraspModel.of(None) == GraspModel.of(config.PAPER)


def test_replace_revalidates_and_leaves_the_original_alone():
    m = GraspModel.of()
    r = m.replace(cone_sides=16, cone="circumscribed")
    assert (r.cone_sides, r.cone) == (16, "circumscribed") and r.mu == m.mu and r.ball_radius == m.ball_radius
    assert (m.cone_sides, m.cone) == (config.PAPER["cone_sides"], config.PAPER["cone"])
    assert m.replace() == m
    for key, bad in BAD:
        with pytest.raises(ParameterError, match=rf"^parameter '{key}' = .* is not allowed: expected "):
            m.replace(**{key: bad})


@pytest.mark.parametrize("not_a_model", ["not a model", {"mu": 0.5}, 0.5, ("paper",)])
def test_the_api_refuses_what_is_not_a_grasp_model(human_pair, not_a_model):
    pattern = r"^grasp_model must be a handgrasp.GraspModel or None, got "
    with pytest.raises(ParameterError, match=pattern):
        grasp_quality(*human_pair, not_a_model)
    with pytest.raises(ParameterError, match=pattern):
        grasp_quality_batch([human_pair], not_a_model)
    with pytest.raises(ParameterError, match=pattern):
        human.human_grasp_quality(not_a_model)


def test_none_is_the_paper_scenarios_model_bit_for_bit(human_pair):
    paper = GraspModel.of(config.PAPER)
    for a, b in ((grasp_quality(*human_pair), grasp_quality(*human_pair, paper)),
                 (grasp_quality_batch([human_pair])[0], grasp_quality_batch([human_pair], paper)[0]),
                 (human.human_grasp_quality(), human.human_grasp_quality(paper))):
        assert a.grasp_model == b.grasp_model == paper
        assert (a.value, a.ball_radius, a.characteristic_length, a.volume, a.degenerate) == \
            (b.value, b.ball_radius, b.characteristic_length, b.volume, b.degenerate)
        np.testing.assert_array_equal(a.weakest_direction, b.weakest_direction)
    assert human.human_hand_numbers() == human.human_hand_numbers(paper)
    # and another model gives other numbers (the argument is used)
    assert grasp_quality(*human_pair, paper.replace(cone_sides=16)).value != grasp_quality(*human_pair).value


# ------------------------------------------------------------------------------ the contact geometry

#: One value outside its rule per field, with the start of the message it must give.
BAD_CONTACT = [("contact_position", 0.0, r"^contact_position=0\.0 is not allowed: expected a fraction of the distal "
                                          r"link in \(0, 1\]"),
               ("contact_position", -0.2, r"^contact_position=-0\.2 is not allowed: expected a fraction"),
               ("contact_position", 1.01, r"^contact_position=1\.01 is not allowed: expected a fraction"),
               ("contact_position", math.nan, r"^contact_position=nan is not allowed: expected a fraction"),
               ("contact_position", math.inf, r"^contact_position=inf is not allowed: expected a fraction"),
               ("contact_tilt_deg", 60.5, r"^contact_tilt_deg=60\.5 is not allowed: expected an angle in "
                                          r"\[-60, 60\] deg"),
               ("contact_tilt_deg", -90, r"^contact_tilt_deg=-90 is not allowed: expected an angle in \[-60, 60\]"),
               ("contact_tilt_deg", math.nan, r"^contact_tilt_deg=nan is not allowed: expected an angle"),
               ("contact_position", "tip", r"^contact_position and contact_tilt_deg must be numbers, got 'tip', "),
               ("contact_tilt_deg", None, r"^contact_position and contact_tilt_deg must be numbers, got .*, None$"),
               # a boolean is not a position (GraspModel refuses booleans the same way)
               ("contact_position", True, r"^contact_position and contact_tilt_deg must be numbers, got True, "),
               ("contact_tilt_deg", False, r"^contact_position and contact_tilt_deg must be numbers, got .*, False$")]


def _same_forceset(a, b):
    assert (a.miv, a.degenerate) == (b.miv, b.degenerate)
    for name in ("A", "normals", "offsets", "vertices"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.interior_point is None) == (b.interior_point is None)


def _fixed_design(finger):
    """The intuitive 2N design with its moment-arm centres moved off zero (a fixed, less special design)."""
    d = robot.intuitive_2n(finger)
    return d.replace(centres=np.linspace(-0.3, 0.3, robot.N_JOINTS[finger]))


@pytest.mark.parametrize("finger", config.FINGERS)
def test_a_contact_geometry_is_frozen_and_hashable(finger):
    c = ContactGeometry.of(finger)
    for key in ("finger", "contact_position", "contact_tilt_deg"):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(c, key, getattr(c, key))
    assert c == ContactGeometry.of(finger) and hash(c) == hash(ContactGeometry.of(finger))
    assert handgrasp.ContactGeometry is ContactGeometry and "ContactGeometry" in handgrasp.__all__


@pytest.mark.parametrize("finger", config.FINGERS)
@pytest.mark.parametrize("key,bad,message", BAD_CONTACT)
def test_a_bad_contact_value_is_refused_at_construction_with_its_message(finger, key, bad, message):
    good = {"contact_position": 0.9, "contact_tilt_deg": 20.0}
    with pytest.raises(ParameterError, match=message):
        ContactGeometry(finger, **{**good, key: bad})
    with pytest.raises(ParameterError, match=message):
        ContactGeometry.of(finger, **{key: bad})
    with pytest.raises(ParameterError, match=message):
        ContactGeometry.of(finger, {**config.PAPER, f"{finger}_{key}": bad})  # a scenario-like mapping
    with pytest.raises(ParameterError, match=message):
        ContactGeometry.of(finger).replace(**{key: bad})


def test_an_unknown_finger_or_contact_setting_is_refused():
    with pytest.raises(ParameterError, match=r"^finger must be one of \('index', 'thumb'\), got 'middle'"):
        ContactGeometry("middle", 1.0, 0.0)
    with pytest.raises(ParameterError, match=r"^finger must be one of .*, got 'middle'"):
        ContactGeometry.of("middle")
    with pytest.raises(ParameterError, match=r"^unknown contact setting 'tilt'; allowed: contact_position, "):
        ContactGeometry.of("index", tilt=10.0)
    # replace changes the contact of the same finger, never the finger
    with pytest.raises(ParameterError, match=r"^unknown contact setting 'tilt'; allowed: contact_position, "):
        ContactGeometry.of("index").replace(tilt=10.0)
    with pytest.raises(ParameterError, match=r"^unknown contact setting 'finger'; allowed: contact_position, "):
        ContactGeometry.of("index").replace(finger="thumb")


def test_the_boundaries_of_the_contact_ranges_are_allowed_and_the_types_normalised():
    for s, t in ((1.0, 60.0), (1e-9, -60.0), (1, np.int64(0))):
        c = ContactGeometry("index", s, t)
        assert (c.contact_position, c.contact_tilt_deg) == (float(s), float(t))
        assert type(c.contact_position) is float and type(c.contact_tilt_deg) is float


@pytest.mark.parametrize("scenario", ["paper", "cadaver", "quick", "test", "calibrated",
                                      config.load("paper", index_contact_position=0.75, thumb_contact_tilt_deg=-12.5)])
@pytest.mark.parametrize("finger", config.FINGERS)
def test_contact_of_a_scenario_has_the_scenarios_values(scenario, finger):
    s = config.load(scenario)
    position, tilt = config.FINGER_CONTACT_KEYS[finger]
    c = ContactGeometry.of(finger, s)  # the scenario's other keys (and the other finger's) are ignored
    assert (c.finger, c.contact_position, c.contact_tilt_deg) == (finger, s[position], s[tilt])
    assert ContactGeometry.of(finger, dict(s)) == c == ContactGeometry(finger, s[position], s[tilt])
    assert ContactGeometry.of(finger, s, contact_tilt_deg=7.0) == ContactGeometry(finger, s[position], 7.0)
    assert c.replace(contact_position=0.5) == ContactGeometry(finger, 0.5, s[tilt])
    assert ContactGeometry.of(finger) == ContactGeometry.of(finger, None) == ContactGeometry.of(finger, config.PAPER)
    geometry = hand_geometry(s)
    assert geometry[f"{finger}_contact"] == c and geometry[f"{finger}_posture"] == s.posture(finger)


@pytest.mark.parametrize("finger", config.FINGERS)
def test_another_fingers_contact_is_refused(finger):
    other = "thumb" if finger == "index" else "index"
    wrong = ContactGeometry.of(other)
    pattern = rf"^the contact geometry is the {other}'s, not the {finger}'s"
    with pytest.raises(ParameterError, match=pattern):
        robot.finger_forceset(_fixed_design(finger), contact=wrong)
    with pytest.raises(ParameterError, match=pattern):
        kinematics.forward_kinematics(finger, contact=wrong)
    with pytest.raises(ParameterError, match=r"^contact must be a handgrasp.ContactGeometry or None, got dict"):
        robot.finger_forceset(_fixed_design(finger), contact={"contact_position": 1.0, "contact_tilt_deg": 0.0})


@pytest.mark.parametrize("finger", config.FINGERS)
def test_none_is_the_paper_scenarios_contact_bit_for_bit(finger):
    d = _fixed_design(finger)
    paper = ContactGeometry.of(finger, config.PAPER)
    _same_forceset(robot.finger_forceset(d), robot.finger_forceset(d, contact=paper))
    a, b = kinematics.forward_kinematics(finger), kinematics.forward_kinematics(finger, contact=paper)
    np.testing.assert_array_equal(a.tip, b.tip)
    np.testing.assert_array_equal(a.contact_frame, b.contact_frame)
    # and another contact gives other numbers (the argument is used)
    moved = robot.finger_forceset(d, contact=paper.replace(contact_position=0.6, contact_tilt_deg=0.0))
    assert moved.miv != robot.finger_forceset(d).miv


def test_the_paper_hand_geometry_is_the_default_of_hand_quality():
    designs = (_fixed_design("index"), _fixed_design("thumb"))
    geometry = hand_geometry(config.PAPER)
    assert geometry == hand_geometry() and set(geometry) == {"index_posture", "thumb_posture", "index_contact",
                                                             "thumb_contact"}
    (qa, mia, mta), (qb, mib, mtb) = robot.hand_quality(*designs), robot.hand_quality(*designs, **geometry)
    assert (mia, mta) == (mib, mtb)
    assert (qa.value, qa.ball_radius, qa.characteristic_length, qa.volume, qa.degenerate, qa.grasp_model) == \
        (qb.value, qb.ball_radius, qb.characteristic_length, qb.volume, qb.degenerate, qb.grasp_model)
    np.testing.assert_array_equal(qa.weakest_direction, qb.weakest_direction)
    # and the geometry is used: the cadaver's gives another quality
    assert robot.hand_quality(*designs, **hand_geometry(config.load("cadaver")))[0].value != qa.value
