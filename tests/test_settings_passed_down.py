"""The grasp model and the contact geometry travel as value objects, never as loose keywords.

:mod:`handgrasp.settings` holds :class:`~handgrasp.settings.GraspModel` and
:class:`~handgrasp.settings.ContactGeometry`. Below the scenario, a library function takes one of them
(``grasp_model=``, ``contact=``, ``index_contact=`` …), so each quantity keeps one name from the
parameter file to the innermost function and is validated once, when its object is made. This test
walks every public function and method of the package and fails on a parameter that carries one of
those quantities on its own.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Callable
from typing import Any

import handgrasp
from handgrasp import config

#: Names that would carry a grasp setting or a contact setting on its own (the scenario's names
#: and the other names they had on their way down before the value objects).
LOOSE = (set(config.GRASP_KEYS) | set(config.CONTACT_KEYS)
         | {"contact_position", "contact_tilt_deg", "object_radius", "K"})

#: Where such a name is right, with the reason.
ALLOWED: dict[tuple[str, str], str] = {
    # the value objects themselves: their fields are the quantities
    **{("handgrasp.settings.GraspModel.__init__", k): "the value object's field" for k in config.GRASP_KEYS},
    ("handgrasp.settings.ContactGeometry.__init__", "contact_position"): "the value object's field",
    ("handgrasp.settings.ContactGeometry.__init__", "contact_tilt_deg"): "the value object's field",
    # results that record what they were made with
    **{("handgrasp.friction.FrictionPyramid.__init__", k): "a result's record of its pyramid"
       for k in ("mu", "cone_sides", "cone")},
    ("handgrasp.quality.GraspQuality.__init__", "ball_radius"): "the metric r_ball (N), a result",
    # geometry of the object alone: the pinch contacts and grasp maps depend on the radius only
    ("handgrasp.grasp.pinch_contacts", "ball_radius"): "object geometry alone",
    ("handgrasp.grasp.grasp_map", "ball_radius"): "object geometry alone",
    ("handgrasp.reference.reference_wrenches", "ball_radius"): "object geometry alone",
    ("handgrasp.kinematics.grasp_placement", "ball_radius"): "object geometry alone (a drawing)",
    ("handgrasp.plotting.robot.plot_posture", "ball_radius"): "object geometry alone (a drawing)",
    ("handgrasp.plotting.human.object_force_sets_figure", "mu"): "the cone a figure draws",
    # sweeps over a setting (each call takes many values, not the scenario's one)
    ("handgrasp.assumptions.sensitivity_table", "cone_sides"): "a sweep of pyramid sizes",
    # tables of the cone experiment handed to the gap table, named after the experiment
    ("handgrasp.assumptions.effect_ranges", "cone"): "the cone experiment's table",
    ("handgrasp.gaps.gap_table", "cone"): "the cone experiment's table",
}


def public_callables(package: Any = handgrasp) -> list[tuple[str, Callable[..., Any]]]:
    """``(qualified name, function)`` of every public function and method (and ``__init__``) of ``package``."""
    out = []
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        if info.name.endswith("__main__") or info.name.endswith(".cli"):
            continue  # the command line turns flags into the value objects
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isfunction(obj):
                out.append((f"{mod.__name__}.{name}", obj))
            elif inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    fn = getattr(member, "__func__", member)
                    if (mname == "__init__" or not mname.startswith("_")) and inspect.isfunction(fn):
                        out.append((f"{mod.__name__}.{name}.{mname}", fn))
    return out


def loose_parameters(callables: list[tuple[str, Callable[..., Any]]]) -> list[str]:
    """``"qualified name: parameter"`` for every loose grasp or contact parameter not in :data:`ALLOWED`."""
    return [f"{qn}: {p}" for qn, fn in callables for p in inspect.signature(fn).parameters
            if p in LOOSE and (qn, p) not in ALLOWED]


def test_the_rule_finds_a_loose_keyword():
    def grasp_quality(index, thumb, *, mu=None, cone_sides=None):  # the old form
        return index, thumb, mu, cone_sides

    def finger_forceset(design, *, contact_position=None, contact_tilt_deg=None):
        return design, contact_position, contact_tilt_deg

    def new_form(index, thumb, grasp_model=None, *, method="fast"):
        return index, thumb, grasp_model, method

    found = loose_parameters([("old.grasp_quality", grasp_quality), ("old.finger_forceset", finger_forceset),
                              ("new.grasp_quality", new_form)])
    assert found == ["old.grasp_quality: mu", "old.grasp_quality: cone_sides",
                     "old.finger_forceset: contact_position", "old.finger_forceset: contact_tilt_deg"]


def test_no_library_function_takes_a_grasp_or_contact_setting_on_its_own():
    found = loose_parameters(public_callables())
    assert not found, ("pass a handgrasp.settings.GraspModel (grasp_model=) or ContactGeometry (contact=) "
                       "instead of the loose settings:\n" + "\n".join(found))


def test_every_allowed_exception_still_exists():
    # an entry whose function or parameter is gone must leave the list, so that it only shrinks
    present = {(qn, p) for qn, fn in public_callables() for p in inspect.signature(fn).parameters}
    stale = sorted(set(ALLOWED) - present)
    assert not stale, f"ALLOWED lists parameters that no longer exist: {stale}"
