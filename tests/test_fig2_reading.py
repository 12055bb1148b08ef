"""The reading of IJRR Fig. 2 (``data/fig2_posture.csv``), the default scenario's robot posture and contacts.

The data file stores the points read off the figure (pixels) next to the quantities derived from
them. These tests recompute every derived quantity from the stored points with their own code,
check that the model's forward kinematics, in the posture and contact geometry read, redraws the
figure's skeleton, that the default scenario (``params/paper.yaml``) is exactly the reading, mapped as
the provenance record says, and that ``params/cadaver.yaml`` keeps release 0.2.0's posture and contacts.
Each check has a negative control: the same check on a copy with one value changed must fail.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from handgrasp import config, datafiles, kinematics
from handgrasp.errors import DataFileError
from handgrasp.paths import DATA_DIR, PARAMS_DIR
from handgrasp.settings import ContactGeometry, hand_geometry

FILE = "fig2_posture.csv"
DEFAULT = PARAMS_DIR / "paper.yaml"
#: Drawn chains (points, proximal to distal) and the rows of the angles at their inner points.
CHAINS = {
    "index": (("p_index_base", "p_index_mcp", "p_index_pip", "p_index_dip", "p_index_contact"),
              ("index_mcp", "index_pip", "index_dip")),
    "thumb": (("p_thumb_base", "p_thumb_mp", "p_thumb_ip", "p_thumb_contact"), ("thumb_mp_flex", "thumb_ip")),
}
#: Values are stored to 0.1 deg and 0.001; points to 0.01 px, which moves a recomputed angle by far
#: less than 0.01 deg (links are > 130 px long). A recomputed value may differ from the stored one by
#: half the stored unit plus that.
ANGLE_TOL = 0.05 + 0.01
FRACTION_TOL = 0.0005 + 0.0001


def _load(directory: Path | None = None) -> tuple[pd.DataFrame, dict]:
    table, prov = datafiles.load_table(FILE, directory)
    return table.set_index("item", drop=False), prov


def _points(table: pd.DataFrame) -> dict[str, np.ndarray]:
    """Points in y-up coordinates (the render's rows count downwards)."""
    pts = table[table["kind"] == "point"]
    return {k: np.array([r.x_px, -r.y_px]) for k, r in pts.iterrows()}


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.hypot(*v)


def _cross(u: np.ndarray, v: np.ndarray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def _turn(u: np.ndarray, v: np.ndarray) -> float:
    """Signed angle (deg) from direction u to direction v, counter-clockwise positive."""
    return float(np.degrees(np.arctan2(_cross(u, v), u @ v)))


def _shadow_links(finger: str) -> list[float]:
    """The model's nonzero link lengths (m), proximal to distal (the drawn links)."""
    return [x for x in kinematics.LINK_AFTER_JOINT[finger] if x > 0]


def _recompute(table: pd.DataFrame) -> dict[str, float]:
    """Every derived quantity of the reading, from the stored points alone."""
    P = _points(table)
    ball = P["p_ball_centre"]
    out: dict[str, float] = {}
    for finger, (chain, angle_rows) in CHAINS.items():
        dirs = [_unit(P[b] - P[a]) for a, b in zip(chain[:-1], chain[1:])]
        contact, distal = P[chain[-1]], dirs[-1]
        to_ball = _unit(ball - contact)
        # flexion turns a finger toward its pad, which faces the ball: the sign comes from the figure
        side = np.sign(_cross(distal, to_ball))
        for row, u, v in zip(angle_rows, dirs[:-1], dirs[1:]):
            out[row] = side * _turn(u, v)
        lengths = [float(np.hypot(*(P[b] - P[a]))) for a, b in zip(chain[:-1], chain[1:])]
        L = _shadow_links(finger)
        scale = sum(lengths[-3:-1]) / sum(L[:2])  # px per m, from the two links before the distal one
        out[f"{finger}_contact_position"] = lengths[-1] / (scale * L[2])
        palmar = side * np.array([-distal[1], distal[0]])  # the distal link turned toward the pad
        out[f"{finger}_contact_tilt_deg"] = float(np.degrees(np.arctan2(to_ball @ distal, to_ball @ palmar)))
    return out


def _mismatches(table: pd.DataFrame) -> list[str]:
    bad = []
    for row, value in _recompute(table).items():
        tol = FRACTION_TOL if table.loc[row, "kind"] == "fraction" else ANGLE_TOL
        if abs(table.loc[row, "value"] - value) > tol:
            bad.append(f"{row}: stored {table.loc[row, 'value']:g}, from the points {value:.4f}")
    return bad


@pytest.fixture
def data_copy(tmp_path: Path) -> Path:
    for name in (FILE, "fig2_posture.provenance.json"):
        shutil.copy(DATA_DIR / name, tmp_path / name)
    return tmp_path


def _edit_value(folder: Path, item: str, column: str, new: str) -> None:
    path = folder / FILE
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    df.loc[df["item"] == item, column] = new
    df.to_csv(path, index=False)


# --- the data file ------------------------------------------------------------------------------

def test_the_reading_loads_through_the_loader_with_its_provenance():
    table, prov = _load()
    assert prov["read_by"] == "handgrasp maintainers"
    assert prov["source"]["doi"] == "10.1177/0278364913504247"
    assert "IJRR Fig. 2" in prov["table_or_figure"]
    assert pd.Timestamp(prov["date"]).year >= 2026
    for key in ("repeats", "projection", "angles", "contact_position", "contact_tilt"):
        assert prov["how_read"][key], key
    # every measured quantity has a picking spread and an interval around its value
    measured = table[table["kind"].isin(["angle", "fraction"])]
    assert (measured["pick_sd"] > 0).all()
    assert ((measured["low"] <= measured["value"]) & (measured["value"] <= measured["high"])).all()
    # every point has both coordinates; every model joint of both fingers has a row
    points = table[table["kind"] == "point"]
    assert points[["x_px", "y_px"]].notna().all().all()
    assert set(config.POSTURE_KEYS["index"]) | set(config.POSTURE_KEYS["thumb"]) <= set(table["maps_to"])


def test_a_damaged_reading_does_not_load(data_copy: Path):
    _load(data_copy)  # the copy loads
    _edit_value(data_copy, "index_pip", "maps_to", "index_pipp")
    with pytest.raises(DataFileError, match="fig2_posture.csv: row 15, column 'maps_to' is 'index_pipp'"):
        _load(data_copy)
    shutil.copy(DATA_DIR / FILE, data_copy / FILE)
    prov = (data_copy / "fig2_posture.provenance.json").read_text()
    (data_copy / "fig2_posture.provenance.json").write_text(prov.replace("handgrasp maintainers", "someone"))
    with pytest.raises(DataFileError, match="provenance 'read_by' is 'someone'"):
        _load(data_copy)


# --- geometric self-check -----------------------------------------------------------------------

def test_every_derived_value_is_recomputed_from_the_stored_points():
    table, _ = _load()
    assert _mismatches(table) == []


def test_the_self_check_catches_a_value_that_does_not_follow_from_the_points(data_copy: Path):
    _edit_value(data_copy, "index_dip", "value", "10.0")      # the cadaver DIP angle instead of the reading
    _edit_value(data_copy, "thumb_contact_tilt_deg", "value", "-32.8")  # the tilt's sign flipped
    _edit_value(data_copy, "p_index_contact", "y_px", "384.00")  # the index contact moved by 10 px
    bad = _mismatches(_load(data_copy)[0])
    assert any(b.startswith("index_dip") for b in bad)
    assert any(b.startswith("thumb_contact_tilt") for b in bad)
    assert any(b.startswith("index_contact_position") for b in bad), bad


def test_both_contacts_touch_the_ball_and_their_normals_meet_at_its_centre():
    table, _ = _load()
    P = _points(table)
    ball, radius = P["p_ball_centre"], table.loc["ball_radius", "value"]
    n_index = _unit(ball - P["p_index_contact"])
    n_thumb = _unit(ball - P["p_thumb_contact"])
    # a pinch: the two normals are opposite (the model's pinch puts the contacts at +-r on one axis);
    # allowed: the picking spread of the three points over the ~165 px from contact to centre
    sd = table.loc[["p_index_contact", "p_thumb_contact", "p_ball_centre"], "pick_sd"].to_numpy()
    spread = float(np.degrees(np.sqrt((sd ** 2).sum()) / radius))
    assert abs(abs(_turn(n_index, n_thumb)) - 180.0) < 2 * spread + 0.1
    # each contact dot touches the outline from outside: the dot's centre is within a dot radius
    # (10 px: twice the 5.7 px half-width of a link line at most) outside the ball
    for contact in ("p_index_contact", "p_thumb_contact"):
        gap = np.hypot(*(P[contact] - ball)) - radius
        assert 0.0 < gap < 11.4, (contact, gap)


def _reading(table: pd.DataFrame, finger: str) -> dict:
    """Posture (model joints; not-shown joints at the cadaver values) and this finger's contact."""
    cadaver = config.load("cadaver")
    posture = [table.loc[k, "value"] if table.loc[k, "kind"] == "angle" else cadaver[k]
               for k in config.POSTURE_KEYS[finger]]
    return {"posture": posture, "contact_position": table.loc[f"{finger}_contact_position", "value"],
            "contact_tilt_deg": table.loc[f"{finger}_contact_tilt_deg", "value"]}


def _redraw_residual(table: pd.DataFrame, finger: str) -> tuple[float, float]:
    """The model's chain in the reading, fitted onto the drawn points by a similarity transform.

    Returns the rms distance (px) of the model's joints and contact from the drawn ones, and the
    angle (deg) between the model's contact normal, carried by the same transform, and the drawn
    direction to the ball centre.
    """
    r = _reading(table, finger)
    chain = kinematics.forward_kinematics(finger, r["posture"], contact=ContactGeometry(
        finger, r["contact_position"], r["contact_tilt_deg"]))
    model = np.vstack([chain.points[:-1], chain.tip])  # joints of the drawn links, then the contact
    names = CHAINS[finger][0][-4:]
    P = _points(table)
    drawn = np.array([P[k] for k in names])
    # the chain is planar (the not-shown joints are 0 or the first joint): its own plane's coordinates
    centre = model.mean(0)
    _, _, Vt = np.linalg.svd(model - centre)
    flat = (model - centre) @ Vt[:2].T
    normal = chain.contact_frame[:, 0] @ Vt[:2].T
    # similarity transform (rotation, reflection allowed: the page's handedness is unknown) by Procrustes
    a, b = flat - flat.mean(0), drawn - drawn.mean(0)
    U, S, Wt = np.linalg.svd(a.T @ b)
    R = U @ Wt
    s = S.sum() / (a ** 2).sum()
    fitted = s * a @ R + drawn.mean(0)
    rms = float(np.sqrt(((fitted - drawn) ** 2).sum(1).mean()))
    n_page = normal @ R
    to_ball = P["p_ball_centre"] - drawn[-1]
    return rms, abs(_turn(n_page, to_ball))


@pytest.mark.parametrize("finger", ["index", "thumb"])
def test_the_model_in_the_reading_redraws_the_figure(finger):
    table, _ = _load()
    rms, normal_error = _redraw_residual(table, finger)
    # joints: within the picking spread of the drawn points plus the drawing's own link-length
    # scatter (the proximal links agree with the Shadow lengths to 0.3 % index, 1.5 % thumb, of
    # 250 px at most); normal: within twice the tilt's picking spread plus the fit's rotation error
    names = CHAINS[finger][0][-4:]
    pick = float(np.sqrt((table.loc[list(names), "pick_sd"] ** 2).mean()))
    scatter = {"index": 0.003, "thumb": 0.015}[finger] * 250
    assert rms < 2 * pick + scatter, (rms, pick, scatter)
    tilt_sd = table.loc[f"{finger}_contact_tilt_deg", "pick_sd"]
    assert normal_error < 2 * tilt_sd + np.degrees(rms / 130.0), normal_error


def test_the_redraw_check_catches_a_wrong_sign_or_a_wrong_joint(data_copy: Path):
    _edit_value(data_copy, "index_contact_tilt_deg", "value", "-28.8")   # the normal tilted toward the palm
    _edit_value(data_copy, "thumb_ip", "value", "45.0")              # the cadaver IP angle
    table, _ = _load(data_copy)
    assert _redraw_residual(table, "index")[1] > 50.0
    assert _redraw_residual(table, "thumb")[0] > 10.0


# --- the posture and the preset -----------------------------------------------------------------

def test_the_reading_and_its_intervals_are_inside_the_shadow_joint_limits():
    table, _ = _load()
    for finger in ("index", "thumb"):
        r = _reading(table, finger)
        kinematics.check_posture(finger, r["posture"])
        contact = ContactGeometry(finger, r["contact_position"], r["contact_tilt_deg"])  # validated: in range
        kinematics.contact_jacobian(finger, r["posture"], contact=contact)  # not singular
        for key, (lo, hi) in zip(config.POSTURE_KEYS[finger], kinematics.JOINT_LIMITS[finger]):
            if table.loc[key, "kind"] == "angle":
                assert lo <= table.loc[key, "low"] and table.loc[key, "high"] <= hi, key
        assert 0.0 < table.loc[f"{finger}_contact_position", "low"] <= table.loc[f"{finger}_contact_position",
                                                                                 "high"] <= 1.0
        assert -60.0 <= table.loc[f"{finger}_contact_tilt_deg", "low"] <= table.loc[f"{finger}_contact_tilt_deg",
                                                                               "high"] <= 60.0


#: Release 0.2.0's robot posture and contacts (the cadaver postures, contacts at the tips), written
#: out here rather than read from the preset under test.
CADAVER = {"index_ab": 0.0, "index_mcp": 45.0, "index_pip": 45.0, "index_dip": 10.0, "thumb_cmc_ab": 45.0,
           "thumb_cmc_flex": 0.0, "thumb_mp_ab": 0.0, "thumb_mp_flex": 10.0, "thumb_ip": 45.0,
           **{k: v for f in ("index", "thumb") for k, v in
              ((f"{f}_contact_position", 1.0), (f"{f}_contact_tilt_deg", 0.0))}}


def _default_mismatches(table: pd.DataFrame, default: dict) -> list[str]:
    """Where the default scenario is not the reading, mapped as the provenance record documents."""
    bad = []
    measured = table[table["kind"].isin(["angle", "fraction"]) & (table["maps_to"] != "")]
    for param, value in zip(measured["maps_to"], measured["value"]):
        if abs(default[param] - value) > 1e-9:
            bad.append(f"{param}: default {default[param]:g}, reading {value:g}")
    for param in table.loc[table["kind"] == "not_shown", "maps_to"]:
        if default[param] != CADAVER[param]:
            bad.append(f"{param}: not shown by the figure, the default must keep the cadaver value")
    return bad


def test_every_robot_geometry_parameter_is_read_or_kept():
    table, _ = _load()
    assert set(table["maps_to"].dropna()) - {""} == set(CADAVER)


def test_the_default_scenario_is_the_reading():
    default = config.load("paper")  # validates every value against config.SPEC
    assert default == config.load(DEFAULT)
    table, _ = _load()
    assert _default_mismatches(table, default) == []
    for finger in ("index", "thumb"):
        kinematics.check_posture(finger, hand_geometry(default)[f"{finger}_posture"])


def test_the_default_check_catches_a_departure_from_the_reading():
    table, _ = _load()
    default = config.load("paper")
    for change in ({"index_dip": 10.0}, {"thumb_contact_tilt_deg": 30.8}, {"thumb_cmc_flex": 5.0},
                   {"index_contact_position": 1.0}):
        assert _default_mismatches(table, {**default, **change}) != [], change


def test_the_cadaver_preset_is_release_020s_posture_and_nothing_else():
    raw = yaml.safe_load((PARAMS_DIR / "cadaver.yaml").read_text())
    assert raw["base"] == "paper" and raw["name"] == "cadaver"
    cadaver, default = config.load("cadaver"), config.load("paper")
    assert {k: cadaver[k] for k in CADAVER} == CADAVER
    assert {k for k in config.SPEC if cadaver[k] != default[k]} <= set(CADAVER)


def test_the_two_fingers_contacts_differ_beyond_their_picking_spread():
    # the provenance reports that one contact geometry cannot represent both fingers; keep it true
    table, _ = _load()
    for what in ("contact_position", "contact_tilt_deg"):
        i, t = table.loc[f"index_{what}"], table.loc[f"thumb_{what}"]
        assert abs(i["value"] - t["value"]) > 2 * np.hypot(i["pick_sd"], t["pick_sd"]), what
