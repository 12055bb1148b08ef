"""Human-hand force sets, grasp quality and the ``handgrasp human`` command."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from handgrasp import assumptions, cli, grasp, human
from handgrasp.paths import ROOT
from handgrasp.settings import GraspModel


@pytest.fixture(scope="module")
def numbers():
    return human.human_hand_numbers()


def test_mivs_reproduce_the_paper(numbers):
    assert numbers["index_miv"] == pytest.approx(2.885, abs=0.005)   # paper 2.89 N
    assert numbers["thumb_miv"] == pytest.approx(5.371, abs=0.005)   # paper 5.37 N


def test_force_sets_match_the_recomputed_reference():
    ifs, tfs = human.index_forceset(), human.thumb_forceset()
    assert len(ifs.vertices) == 40 and ifs.volume == pytest.approx(76215, rel=1e-4)
    assert len(tfs.vertices) == 92 and tfs.volume == pytest.approx(17462, rel=1e-4)
    # every index FFS vertex is a tau_y = 0 combination; palmar force range of an independent implementation (43.9 N)
    assert ifs.vertices[:, 0].max() == pytest.approx(43.9, abs=0.05)
    assert ifs.vertices[:, 0].min() == pytest.approx(-12.6, abs=0.05)
    assert tfs.vertices[:, 0].max() == pytest.approx(32.4, abs=0.05)


def test_ignoring_the_torque_row_or_the_scaling_breaks_the_miv():
    from handgrasp import ForceSet
    B = human.index_basis()
    assert ForceSet.from_basis(B[:3]).miv == pytest.approx(8.66, abs=0.01)
    assert ForceSet.from_basis(B[:3] / 4, B[3:4] / 4).miv == pytest.approx(0.72, abs=0.01)


def test_human_grasp_quality_in_band(numbers):
    assert 22.5 <= numbers["grasp_quality"] <= 24.5                  # paper 24.0 N
    assert numbers["ball_radius"] == pytest.approx(4.486, abs=0.001)
    assert numbers["characteristic_length"] == pytest.approx(18.561, abs=0.001)
    assert numbers["grasp_quality"] == pytest.approx(
        numbers["ball_radius"] + numbers["characteristic_length"])
    wd = np.array(numbers["weakest_direction"])
    assert wd.shape == (6,) and np.linalg.norm(wd) == pytest.approx(1.0)
    assert abs(wd[5]) > 0.99  # weakest wrench: torsion about the grasp axis


def test_circumscribed_cone_and_torsion_readings():
    q = human.human_hand_numbers(GraspModel.of(cone="circumscribed"))
    assert q["characteristic_length"] == pytest.approx(19.154, abs=0.001)
    tr = assumptions.torsion_readings().set_index("reading")["torsion_ratio"]
    assert list(tr) == pytest.approx([7.0, 210.0, 21.0, 12.0])
    gq = [human.human_hand_numbers(GraspModel.of(torsion_ratio=t))["grasp_quality"] for t in tr.iloc[1:]]
    # values of an independent implementation of the four readings (the book's methods-torsion table)
    assert gq == pytest.approx([10.68, 16.96, 19.59], abs=0.01)


def test_resisted_wrench_membership_is_exact():
    sets = grasp.contact_sets(human.index_forceset(), human.thumb_forceset())
    res = grasp.external_wrench_test([-1, 0, 0, 0, 0, 0], sets)
    assert res["max_load"] > 0
    inside = grasp.resists_wrench(0.99 * res["max_load"] * np.array([-1.0, 0, 0, 0, 0, 0]), sets)
    outside = grasp.resists_wrench(1.01 * res["max_load"] * np.array([-1.0, 0, 0, 0, 0, 0]), sets)
    assert inside["maintained"] and not outside["maintained"]
    # the contact forces found balance the load
    total = inside["index_wrench"] + inside["thumb_wrench"]
    assert total == pytest.approx(-inside["external"], abs=1e-6)


def test_cli_function(capsys):
    assert cli.main(["human", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["grasp_quality"] == pytest.approx(23.047, abs=0.001)
    assert cli.main(["human", "--mu", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "'mu'" in err
    assert cli.main(["human", "--cone", "round"]) == 2
    assert "cone" in capsys.readouterr().err
    assert cli.main(["human"]) == 0
    assert "grasp quality" in capsys.readouterr().out


def test_cli_subprocess_json(capsys):
    run = subprocess.run([sys.executable, "-m", "handgrasp", "human", "--json", "--cone-sides", "16"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    for key in ("index_miv", "thumb_miv", "ball_radius", "characteristic_length", "grasp_quality",
                "weakest_direction"):
        assert key in out
    assert out["params"]["cone_sides"] == 16
    assert out["characteristic_length"] == pytest.approx(18.8535, abs=0.001)
    assert cli.main(["human", "--torsion-ratio", "0"]) == 2  # the refusal needs no second process
    assert "torsion_ratio" in capsys.readouterr().err
