"""Hand-design files: the shipped examples score like the library, bad files fail naming the field.

The examples under designs/ are the human hand, the intuitive 2N design and the paper's two best
designs as read from IJRR Fig. 9. Their scores must equal the library's for the same designs, and
the Fig. 9 files must hold exactly the digitised sign matrices and tension bars.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from handgrasp import cli, config, design, human, kinematics, published, robot, structure
from handgrasp.errors import DesignFileError, HandgraspError
from handgrasp.paths import ROOT
from handgrasp.settings import GraspModel

DESIGNS = ROOT / "designs"
FIG9 = ("fig9_result1", "fig9_result2")


def _numbers(q, mi, mt) -> dict:
    return {"grasp_quality": q.value, "ball_radius": q.ball_radius, "characteristic_length": q.characteristic_length,
            "index_miv": mi, "thumb_miv": mt}


def _assert_same(res: dict, want: dict) -> None:
    for key, value in want.items():
        assert res[key] == value, f"{key}: file gives {res[key]!r}, the library {value!r}"


def _fig9_finger(name: str, finger: str) -> robot.FingerDesign:
    t = published.fig9_tensions()
    F = t[(t.design == name) & (t.finger == finger)].sort_values("tendon")["tension_N"].to_numpy()
    S = published.routing_signs(name, finger)
    return robot.FingerDesign(finger, S, np.zeros(S.shape[0]), F)


# --------------------------------------------------------------------------- the examples


def test_every_example_loads_and_scores_positive():
    files = sorted(DESIGNS.glob("*.yaml"))
    assert {p.stem for p in files} >= {"human", "intuitive_2n", *FIG9}
    for p in files:
        res = design.evaluate(design.load_design(p))
        assert res["grasp_quality"] > 0 and res["degenerate"] is None, p.name
        assert res["grasp_quality"] == pytest.approx(res["ball_radius"] + res["characteristic_length"], rel=1e-12)


def test_human_file_scores_like_human_hand_numbers():
    d = design.load_design(DESIGNS / "human.yaml")
    assert d.kind == "human" and d.index is None and d.thumb is None
    res = design.evaluate(d)
    want = human.human_hand_numbers()
    _assert_same(res, {k: want[k] for k in ("grasp_quality", "ball_radius", "characteristic_length", "index_miv",
                                            "thumb_miv")})
    assert res["weakest_direction"] == want["weakest_direction"]


def test_intuitive_file_is_intuitive_2n_and_scores_like_hand_quality():
    d = design.load_design(DESIGNS / "intuitive_2n.yaml")
    lib = {f: robot.intuitive_2n(f) for f in ("index", "thumb")}
    for f in ("index", "thumb"):
        np.testing.assert_array_equal(d.finger(f).signs, lib[f].signs)
        np.testing.assert_array_equal(d.finger(f).tensions_N, lib[f].tensions)
        np.testing.assert_array_equal(d.finger(f).centres, lib[f].centres)
    res = design.evaluate(d)
    q, mi, mt = robot.hand_quality(lib["index"], lib["thumb"])
    _assert_same(res, _numbers(q, mi, mt))
    assert res["weakest_direction"] == [float(x) for x in q.weakest_direction]
    assert res["floors_met"] is True


@pytest.mark.parametrize("name", FIG9)
def test_fig9_files_hold_the_digitised_routings_and_tensions(name):
    d = design.load_design(DESIGNS / f"{name}.yaml")
    t = published.fig9_tensions()
    for f in ("index", "thumb"):
        np.testing.assert_array_equal(d.finger(f).signs, published.routing_signs(name, f))
        want = t[(t.design == name) & (t.finger == f)].sort_values("tendon")["tension_N"].to_numpy()
        np.testing.assert_array_equal(d.finger(f).tensions_N, want)
        assert not np.any(d.finger(f).centres), "Fig. 9 prints no joint centres: the files use 0"
        last = sorted(int(np.flatnonzero(col).max()) + 1 for col in d.finger(f).signs.T)
        assert tuple(last) == published.design_terminations()[(name, f)]


@pytest.mark.parametrize("name", FIG9)
def test_fig9_files_score_like_hand_quality(name):
    res = design.evaluate(design.load_design(DESIGNS / f"{name}.yaml"))
    q, mi, mt = robot.hand_quality(_fig9_finger(name, "index"), _fig9_finger(name, "thumb"))
    _assert_same(res, _numbers(q, mi, mt))


def test_floors_are_reported_against_the_paper_values():
    res = design.evaluate(design.load_design(DESIGNS / "fig9_result1.yaml"))
    assert (res["miv_floor_index"], res["miv_floor_thumb"]) == (robot.MIV_FLOOR["index"], robot.MIV_FLOOR["thumb"])
    assert res["index_floor_met"] == (res["index_miv"] >= robot.MIV_FLOOR["index"])
    assert res["floors_met"] == (res["index_floor_met"] and res["thumb_floor_met"])


def test_weakest_direction_is_a_unit_supporting_direction_at_r_ball():
    d = design.load_design(DESIGNS / "intuitive_2n.yaml")
    res = design.evaluate(d)
    u = np.array(res["weakest_direction"])
    assert u.shape == (6,) and np.linalg.norm(u) == pytest.approx(1.0, abs=1e-12)
    assert res["weakest_direction_labels"] == ["fx", "fy", "fz", "tx", "ty", "tz"]
    assert "tz" in res["weakest_direction_summary"]
    assert design.describe_direction(None).startswith("none")


# --------------------------------------------------------------------------- other forms of the same design


def _intuitive_raw() -> dict:
    return yaml.safe_load((DESIGNS / "intuitive_2n.yaml").read_text())


def _write(tmp_path: Path, raw, name: str = "mine.yaml") -> Path:
    p = tmp_path / name
    p.write_text(raw if isinstance(raw, str) else yaml.safe_dump(raw, sort_keys=False))
    return p


def test_sign_row_forms_are_equivalent(tmp_path):
    base = design.evaluate(design.load_design(DESIGNS / "intuitive_2n.yaml"))
    S = robot.intuitive_2n("index").signs
    for form in (structure.signs_to_string(S), [[int(v) for v in row] for row in S],
                 ["".join({1: "+", -1: "-", 0: "0"}[int(v)] for v in row) for row in S],
                 [", ".join({1: "+1", -1: "-1", 0: "0"}[int(v)] for v in row) for row in S]):
        raw = _intuitive_raw()
        raw["index"]["signs"] = form
        res = design.evaluate(design.load_design(_write(tmp_path, raw)))
        assert res["grasp_quality"] == base["grasp_quality"], form


def test_moment_arms_form_gives_the_same_hand(tmp_path):
    d = design.load_design(DESIGNS / "fig9_result2.yaml")
    raw = yaml.safe_load((DESIGNS / "fig9_result2.yaml").read_text())
    for f in ("index", "thumb"):
        for key in ("signs", "joint_diameters_mm", "centres"):
            del raw[f][key]
        raw[f]["moment_arms_mm"] = d.finger(f).moment_arms_mm.tolist()
    d2 = design.load_design(_write(tmp_path, raw))
    assert d2.finger("index").signs is None and d2.finger("index").structure_source == "moment_arms_mm"
    a, b = design.evaluate(d), design.evaluate(d2)
    for key in ("grasp_quality", "ball_radius", "characteristic_length", "index_miv", "thumb_miv"):
        assert b[key] == pytest.approx(a[key], rel=1e-9), key


def test_omitted_fields_default_to_the_paper_and_shadow_hand(tmp_path):
    raw = {"index": {"signs": structure.signs_to_string(robot.intuitive_2n("index").signs),
                     "tensions_N": [95.5] * 8},
           "thumb": {"signs": structure.signs_to_string(robot.intuitive_2n("thumb").signs),
                     "tensions_N": [47.8] * 10}}
    d = design.load_design(_write(tmp_path, raw, "short.yaml"))
    assert d.name == "short" and d.grasp == GraspModel.of(config.PAPER)
    np.testing.assert_array_equal(d.index.links_m, kinematics.LINK_AFTER_JOINT["index"])
    np.testing.assert_array_equal(d.thumb.joint_diameters_mm, robot.joint_diameters("thumb"))
    full = design.evaluate(design.load_design(DESIGNS / "intuitive_2n.yaml"))
    assert design.evaluate(d)["grasp_quality"] == full["grasp_quality"]


def test_every_geometry_field_changes_the_score(tmp_path):
    # the Fig. 9 design, not the intuitive one: the intuitive 2N's contact sets are cut by the friction
    # cone at a palmar force that no posture changes, so its GQ barely moves with the posture
    src = DESIGNS / "fig9_result2.yaml"
    base = design.evaluate(design.load_design(src))["grasp_quality"]
    for finger, key, value in (("index", "links_m", [0.0, 0.035, 0.020, 0.035]),
                               ("thumb", "links_m", [0.0, 0.045, 0.0, 0.030, 0.020]),
                               ("index", "posture_deg", [5.0, 30.0, 60.0, 20.0]),
                               ("thumb", "posture_deg", [30.0, 20.0, 5.0, 30.0, 20.0]),
                               ("index", "centres", [0.0, 0.3, -0.2, 0.1]),
                               ("thumb", "joint_diameters_mm", [30.0, 40.4, 15.5, 20.2, 11.0]),
                               ("index", "contact_position", 0.7),
                               ("thumb", "contact_tilt_deg", 15.0)):
        raw = yaml.safe_load(src.read_text())
        raw[finger][key] = value
        got = design.evaluate(design.load_design(_write(tmp_path, raw)))["grasp_quality"]
        assert abs(got - base) > 1e-3 * base, f"{finger}.{key} had no effect"
    raw = _intuitive_raw()
    raw["grasp"] = {"mu": 0.8}
    assert design.evaluate(design.load_design(_write(tmp_path, raw)))["grasp"]["mu"] == 0.8


def test_links_default_is_bit_identical_to_explicit_shadow_links():
    d = robot.intuitive_2n("thumb")
    a = robot.finger_forceset(d)
    b = robot.finger_forceset(d, links=kinematics.LINK_AFTER_JOINT["thumb"])
    np.testing.assert_array_equal(a.vertices, b.vertices)
    c = robot.finger_forceset(d, links=[0.0, 0.045, 0.0, 0.032, 0.0275])
    assert c.miv != a.miv
    q1, _, _ = robot.hand_quality(robot.intuitive_2n("index"), d)
    q2, _, _ = robot.hand_quality(robot.intuitive_2n("index"), d, index_links=kinematics.LINK_AFTER_JOINT["index"],
                                  thumb_links=kinematics.LINK_AFTER_JOINT["thumb"])
    assert q1.value == q2.value


def test_dump_and_load_round_trip(tmp_path):
    for name in ("intuitive_2n", "fig9_result1", "human"):
        d = design.load_design(DESIGNS / f"{name}.yaml")
        p = tmp_path / f"{name}.yaml"
        p.write_text(design.dump_design(d, header="written by the test\nsecond line"))
        assert p.read_text().startswith("# written by the test\n# second line\n")
        d2 = design.load_design(p)
        assert design.to_mapping(d2) == design.to_mapping(d)
        a, b = design.evaluate(d), design.evaluate(d2)
        assert a["grasp_quality"] == b["grasp_quality"]


def test_from_finger_designs_matches_hand_quality():
    i, t = _fig9_finger("fig9_result1", "index"), _fig9_finger("fig9_result1", "thumb")
    d = design.from_finger_designs(i, t, name="x")
    q, mi, mt = robot.hand_quality(i, t)
    _assert_same(design.evaluate(d), _numbers(q, mi, mt))
    with pytest.raises(DesignFileError, match="FingerDesign of the index"):
        design.from_finger_designs(t, i)


def test_tables_and_plot_inputs():
    d = design.load_design(DESIGNS / "intuitive_2n.yaml")
    tables = design.design_tables(d)
    assert list(tables) == ["index joints", "index tendons", "thumb joints", "thumb tendons"]
    assert tables["thumb tendons"].shape == (6, 10)
    assert tables["index tendons"].loc["max tension (N)"].sum() == pytest.approx(764.0)
    assert design.design_tables(design.load_design(DESIGNS / "human.yaml")) == {}
    inp = design.plot_inputs(d)
    assert inp["index_arms_mm"].shape == (4, 8) and inp["index_vertices"].shape[1] == 3
    assert design.plot_inputs(design.load_design(DESIGNS / "human.yaml"))["index_arms_mm"] is None


# --------------------------------------------------------------------------- the command


def test_cli_evaluate_json(capsys):
    assert cli.main(["evaluate", str(DESIGNS / "intuitive_2n.yaml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    q, mi, mt = robot.hand_quality(robot.intuitive_2n("index"), robot.intuitive_2n("thumb"))
    _assert_same(out, _numbers(q, mi, mt))
    assert out["figures"] == [] and out["floors_met"] is True


def test_cli_evaluate_text(capsys):
    assert cli.main(["evaluate", str(DESIGNS / "human.yaml")]) == 0
    out = capsys.readouterr().out
    want = human.human_hand_numbers()
    for needle in ("grasp quality", f"{want['grasp_quality']:8.3f} N", "largest-ball radius", "characteristic length",
                   "index MIV", "thumb MIV", "human floor 2.89 N", "weakest wrench direction", "tz"):
        assert needle in out, needle


def test_cli_evaluate_figures(tmp_path, capsys):
    assert cli.main(["evaluate", str(DESIGNS / "fig9_result1.yaml"), "--figures", str(tmp_path / "figs")]) == 0
    names = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert names == ["fig9_result1_force_sets.png", "fig9_result1_routings.png", "fig9_result1_tensions.png"]
    rec = json.loads(Image.open(tmp_path / "figs" / "fig9_result1_routings.png").info["Description"])
    assert rec["design"] == "IJRR Fig. 9 result 1 (as read)" and rec["seed"] is None
    assert "wrote" in capsys.readouterr().out
    assert cli.main(["evaluate", str(DESIGNS / "human.yaml"), "--figures", str(tmp_path / "h")]) == 0
    assert sorted(p.name for p in (tmp_path / "h").iterdir()) == ["human_force_sets.png", "human_tensions.png"]


def test_cli_bad_file_is_one_line_exit_2(tmp_path, capsys):
    raw = _intuitive_raw()
    raw["index"]["tensions_N"] = raw["index"]["tensions_N"][:7]
    assert cli.main(["evaluate", str(_write(tmp_path, raw))]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "index.tensions_N" in err and len(err.splitlines()) == 1
    assert cli.main(["evaluate", str(tmp_path / "nope.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err


# --------------------------------------------------------------------------- bad files


def _set(path: str, value):
    """A change of the intuitive design: set ``a.b`` (or delete it when value is _DEL)."""
    def change(raw: dict) -> dict:
        keys = path.split(".")
        node = raw
        for k in keys[:-1]:
            node = node[k]
        if value is _DEL:
            del node[keys[-1]]
        else:
            node[keys[-1]] = copy.deepcopy(value)
        return raw
    return change


_DEL = object()
_INADMISSIBLE_DIP = ["+ - 0 0 0 0 0 0", "0 0 + - + - + -", "0 0 0 0 + - + -", "0 0 0 0 0 0 + +"]

BAD = [
    # missing fields
    ("missing-tensions", _set("index.tensions_N", _DEL), ["index.tensions_N", "missing", "8 tendons"]),
    ("missing-finger", _set("thumb", _DEL), ["thumb", "missing", "signs", "tensions_N"]),
    ("no-structure", _set("index.signs", _DEL), ["index", "exactly one of 'signs'", "'moment_arms_mm'", "neither"]),
    ("both-structures", _set("index.moment_arms_mm", [[1.0] * 8] * 4), ["index", "exactly one", "both"]),
    # wrong shapes
    ("posture-length", _set("index.posture_deg", [0, 45, 45]), ["index.posture_deg", "expected 4", "got 3"]),
    ("tensions-length", _set("thumb.tensions_N", [47.8] * 9), ["thumb.tensions_N", "expected 10", "got 9"]),
    ("signs-rows", _set("index.signs", _INADMISSIBLE_DIP[:3]), ["index.signs", "expected 4 rows", "DIP"]),
    ("signs-ragged", _set("index.signs", ["+ - 0", "0 0 + - + - + -", "0 0 0 0 + - + -", "0 0 0 0 0 0 + -"]),
     ["index.signs", "different numbers of tendons", "[3, 8, 8, 8]"]),
    ("too-few-tendons", _set("index.signs", ["+ - 0 0", "0 + - 0", "0 0 + -", "+ 0 0 -"]),
     ["index.signs", "4 tendons", "expected 5 to 32"]),
    ("links-not-list", _set("index.links_m", 0.045), ["index.links_m", "expected a list of 4"]),
    ("arms-shape", lambda r: {**r, "index": {**{k: v for k, v in r["index"].items()
                                                if k not in ("signs", "centres", "joint_diameters_mm")},
                                             "moment_arms_mm": [[5.0, -5.0]] * 3}},
     ["index.moment_arms_mm", "expected 4 rows"]),
    # out-of-range values
    ("posture-range", _set("index.posture_deg", [0, 100, 45, 10]),
     ["index.posture_deg[1] (MCP flex)", "100", "[-15.0, 90.0]", "deg"]),
    ("link-in-mm", _set("index.links_m", [0, 45, 25, 26]), ["index.links_m[1] (MCP flex)", "[0.0, 0.5]", "m"]),
    ("distal-link-zero", _set("thumb.links_m", [0, 0.038, 0, 0.032, 0]), ["thumb.links_m[4] (IP)", "longer than 0"]),
    ("diameter-zero", _set("index.joint_diameters_mm", [10.9, 0, 9.25, 5.14]),
     ["index.joint_diameters_mm[1] (MCP flex)", "(0.0, 100.0]", "mm"]),
    ("centre-range", _set("thumb.centres", [0, 0, 1.5, 0, 0]), ["thumb.centres[2] (MP ab-ad)", "[-1.0, 1.0]"]),
    ("tension-negative", _set("index.tensions_N", [95.5] * 7 + [-1]), ["index.tensions_N[7] (tendon 8)", "-1",
                                                                       "(0.0, 100000.0]", "N"]),
    ("tension-text", _set("index.tensions_N", [95.5] * 7 + ["lots"]), ["index.tensions_N[7]", "lots (text)"]),
    ("tension-bool", _set("index.tensions_N", [95.5] * 7 + [True]), ["index.tensions_N[7]", "true (a boolean)"]),
    ("mu-range", _set("grasp", {"mu": 7}), ["grasp.mu", "7 (an integer)", "[0.0, 5.0]"]),
    ("cone-choice", _set("grasp", {"cone": "round"}), ["grasp.cone", "round (text)", "'inscribed', 'circumscribed'"]),
    ("cone-sides", _set("grasp", {"cone_sides": 2}), ["grasp.cone_sides", "an integer in [3, 512]"]),
    ("contact-position", _set("index.contact_position", 0.0), ["index.contact_position", "(0.0, 1.0]"]),
    ("contact-tilt", _set("thumb.contact_tilt_deg", 90), ["thumb.contact_tilt_deg", "[-60.0, 60.0]"]),
    ("sign-entry", _set("index.signs", ["+ x 0 0 0 0 0 0"] + _INADMISSIBLE_DIP[1:]),
     ["index.signs[0] (MCP ab-ad)", "'x'", "+ (flexion/abduction side)"]),
    ("sign-number", _set("index.signs", [[1, -2, 0, 0, 0, 0, 0, 0]] + _INADMISSIBLE_DIP[1:]),
     ["index.signs[0] (MCP ab-ad)", "-2 (int)"]),
    ("arm-range", lambda r: {**r, "index": {**{k: v for k, v in r["index"].items()
                                               if k not in ("signs", "centres", "joint_diameters_mm")},
                                            "moment_arms_mm": [[5.0, -500.0, 0, 0, 0, 0, 0, 0]] * 4}},
     ["index.moment_arms_mm[0] (MCP ab-ad)[1]", "-500.0", "[-100.0, 100.0]", "mm"]),
    ("arms-with-centres", lambda r: {**r, "index": {**{k: v for k, v in r["index"].items() if k != "signs"},
                                                    "moment_arms_mm": [[5.0, -5.0] * 4] * 4}},
     ["index.joint_diameters_mm", "only allowed with 'signs'"]),
    # unknown keys
    ("unknown-top", _set("fingers", 2), ["fingers", "unknown key", "allowed keys: kind, name, description, grasp, "
                                         "index, thumb"]),
    ("unknown-finger-key", _set("index.tension_N", [1.0] * 8), ["index.tension_N", "unknown key",
                                                                "did you mean tensions_N", "allowed keys in index"]),
    ("unknown-grasp-key", _set("grasp", {"friction": 0.5}), ["grasp.friction", "unknown key", "mu, torsion_ratio"]),
    ("kind", _set("kind", "alien"), ["kind", "alien (text)", "'robot', 'human'"]),
    ("human-with-fingers", _set("kind", "human"), ["index", "kind: human", "kind: robot"]),
    # admissibility and geometry
    ("inadmissible-signs", _set("index.signs", _INADMISSIBLE_DIP),
     ["index.signs", "is not admissible", "row_signs", "row(s) [4]"]),
    ("inadmissible-arms", lambda r: {**r, "index": {**{k: v for k, v in r["index"].items()
                                                       if k not in ("signs", "centres", "joint_diameters_mm")},
                                                    "moment_arms_mm": [[5.0, -5.0, 0, 0, 0, 0, 0, 0],
                                                                       [0, 0, 10, -10, 10, -10, 10, -10],
                                                                       [0, 0, 0, 0, 4, -4, 4, -4],
                                                                       [0, 0, 0, 0, 0, 0, 2, 2]]}},
     ["index.moment_arms_mm", "is not admissible"]),
    ("inadmissible-centres", _set("index.centres", [1.0, 0, 0, 0]),
     ["index.centres", "is not admissible", "with these joint centres"]),
    ("singular-posture", _set("index.posture_deg", [0, 0, 0, 0]), ["index.posture_deg", "singular"]),
]


def _refused_naming(p, needles):
    """Loading design file ``p`` fails with a message that starts with its path and holds every needle."""
    with pytest.raises(DesignFileError) as info:
        design.load_design(p)
    msg = str(info.value)
    assert msg.startswith(str(p)), msg
    for needle in needles:
        assert needle in msg, f"{needle!r} not in {msg!r}"


@pytest.mark.parametrize("change, needles", [pytest.param(c, n, id=i) for i, c, n in BAD])
def test_bad_design_names_the_field(tmp_path, change, needles):
    p = _write(tmp_path, change(_intuitive_raw()))
    _refused_naming(p, needles)


@pytest.mark.parametrize("text, needles", [
    pytest.param("index: [1, 2\n", ["not valid YAML", "line"], id="bad-yaml"),
    pytest.param("kind: robot\nkind: human\n", ["not valid YAML", "'kind' is given twice"], id="duplicate-key"),
    pytest.param("", ["empty"], id="empty"),
    pytest.param("- index\n- thumb\n", ["expected a mapping", "list"], id="not-a-mapping"),
    pytest.param("kind: human\nname: ''\n", ["name", "a non-empty string"], id="empty-name"),
])
def test_bad_yaml_text(tmp_path, text, needles):
    p = _write(tmp_path, text)
    with pytest.raises(DesignFileError) as info:
        design.load_design(p)
    for needle in needles:
        assert needle in str(info.value), f"{needle!r} not in {info.value}"


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(DesignFileError, match="does not exist.*intuitive_2n.yaml"):
        design.load_design(tmp_path / "nope.yaml")
    with pytest.raises(DesignFileError, match="is a folder"):
        design.load_design(tmp_path)


def test_errors_are_handgrasp_errors_and_evaluate_checks_its_argument():
    assert issubclass(DesignFileError, HandgraspError)
    with pytest.raises(DesignFileError, match="Design"):
        design.evaluate({"kind": "human"})


def test_relative_paths_resolve_from_the_repository_root(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    assert design.load_design("designs/human.yaml").kind == "human"


# --------------------------------------------------------------------------- the strict YAML reader

def test_numbers_are_read_as_yaml_1_2_numbers(tmp_path):
    # YAML 1.1 (PyYAML's default) reads 5e-1 and 3e-2 as strings; typed so they are the paper's settings
    text = (DESIGNS / "human.yaml").read_text()
    text = text.replace("mu: 0.5 ", "mu: 5e-1 ").replace("ball_radius: 0.03 ", "ball_radius: 3e-2 ")
    text = text.replace("torsion_ratio: 7.0 ", "torsion_ratio: +7 ")
    assert "mu: 5e-1" in text and "ball_radius: 3e-2" in text and "torsion_ratio: +7" in text
    d = design.load_design(_write(tmp_path, text))
    assert (d.grasp.mu, d.grasp.ball_radius, d.grasp.torsion_ratio) == (0.5, 0.03, 7.0)
    assert design.evaluate(d)["grasp_quality"] == design.evaluate(design.load_design(DESIGNS / "human.yaml"))[
        "grasp_quality"]
    robot_text = (DESIGNS / "intuitive_2n.yaml").read_text().replace("tensions_N: [95.5, ", "tensions_N: [9.55e1, ")
    assert "[9.55e1, " in robot_text
    assert design.load_design(_write(tmp_path, robot_text, "robot.yaml")).index.tensions_N[0] == 95.5


def test_a_key_given_twice_is_an_error_naming_the_key_and_the_lines(tmp_path):
    p = _write(tmp_path, "kind: human\ngrasp:\n  mu: 0.5\n  cone_sides: 8\n  mu: 0.8\n")
    with pytest.raises(DesignFileError, match=r"mine\.yaml: not valid YAML: line 5: key 'mu' is given twice "
                                              r"\(first on line 3\)"):
        design.load_design(p)


@pytest.mark.parametrize("text, needles", [
    pytest.param('kind: human\ngrasp:\n  ball_radius: "3e-2"\n',
                 ["line 3", "grasp.ball_radius", '"3e-2" (text)', "remove the quotes"], id="quoted-number"),
    pytest.param("kind: human\ngrasp:\n  mu: yes\n", ["line 3", "grasp.mu", "yes (text)"], id="yaml-1.1-boolean"),
    pytest.param("kind: human\ngrasp:\n  cone_sides: 8.0\n", ["line 3", "8.0 (a real number)", "an integer"],
                 id="real-for-integer"),
])
def test_a_wrong_value_is_reported_as_written(tmp_path, text, needles):
    p = _write(tmp_path, text)
    _refused_naming(p, needles)


def test_yaml_1_1_words_and_dates_are_text(tmp_path):
    d = design.load_design(_write(tmp_path, "kind: human\nname: no\ndescription: 2024-01-01\n"))
    assert (d.name, d.description) == ("no", "2024-01-01")


def test_a_written_design_reads_back_equal_even_with_number_like_names(tmp_path):
    d = design.load_design(DESIGNS / "intuitive_2n.yaml")
    d2 = design.parse_design({**design.to_mapping(d), "name": "1e-9", "description": "yes"})
    p = tmp_path / "back.yaml"
    p.write_text(design.dump_design(d2))
    back = design.load_design(p)
    assert (back.name, back.description) == ("1e-9", "yes")
    assert np.array_equal(back.index.moment_arms_mm, d.index.moment_arms_mm)
