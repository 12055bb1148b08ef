"""Human cadaveric data files: contents, published scaling, Table 1, and loader validation."""

from __future__ import annotations

import json

import numpy as np
import pytest
from datacopy import copy_data, edit

from handgrasp import human
from handgrasp.errors import DataFileError
from handgrasp.paths import DATA_DIR

STEMS = ("human_index_basis", "human_thumb_basis", "human_index_moment_arms",
         "human_thumb_moment_arms", "paper_table1")


# ------------------------------------------------------------------ contents and scaling

def test_index_basis_shape_scaling_and_muscles():
    B = human.index_basis()
    assert B.shape == (4, 7)
    assert human.index_muscles() == ["FP", "FS", "EI", "EC", "LUM", "DI", "PI"]
    # VC00 Fig. 3, FS at 25 %: fx 17.0 N, tau_y 0.18 N m; at 100 % x 4.
    assert B[0, 1] == pytest.approx(68.0)
    assert B[3, 1] == pytest.approx(0.72)
    # PI fz -8.6 N at 25 %
    assert B[2, 6] == pytest.approx(-34.4)
    assert human.index_basis_sd()[0, 1] == pytest.approx(4.2)  # SDs stay unscaled


def test_thumb_basis_shape_scaling_and_muscles():
    B = human.thumb_basis()
    assert B.shape == (3, 10)
    assert human.thumb_muscles() == ["AbPB", "AbPL", "ADDo", "ADDt", "DIO", "EPB", "EPL", "FPB",
                                     "FPL", "OPP"]
    fpl = human.thumb_muscles().index("FPL")
    assert B[:, fpl] == pytest.approx([17.4, -2.7, 11.7])  # 3 x (5.8, -0.9, 3.9)


def test_tension_sums_match_the_paper():
    assert human.index_max_tensions().sum() == pytest.approx(764.0, abs=1e-9)
    assert human.thumb_max_tensions().sum() == pytest.approx(477.9, abs=1e-9)
    assert round(human.thumb_max_tensions().sum()) == 478  # the IJRR's rounding
    # IJRR Fig. 9 "physiological" bars
    assert list(human.index_max_tensions()) == [120, 240, 40, 100, 24, 120, 120]
    assert human.thumb_max_tensions() == pytest.approx(
        [31.5, 90, 43.2, 43.2, 37.8, 23.4, 37.8, 37.8, 78.3, 54.9])


def test_moment_arm_dependent_values():
    df = human.index_moment_arms()
    get = lambda j, m: float(df.loc[(df.joint == j) & (df.muscle == m), "moment_arm_mm"].iloc[0])
    assert get("MCP_abad", "FDS") == pytest.approx(0.5 * get("MCP_abad", "FDP"))
    assert get("MCP_flex", "FDS") == pytest.approx(13.2)
    assert get("MCP_flex", "EDC") == get("MCP_flex", "EIP") == -7.77
    assert get("PIP", "FDS") == pytest.approx(0.9 * 6.5)
    assert set(human.thumb_moment_arms().joint) == set(human.THUMB_JOINTS)


def test_joint_diameters_match_table1_to_printed_precision():
    cmp = human.table1_comparison()
    assert len(cmp) == 9
    assert cmp["matches"].all(), cmp
    for d, paper, dec in zip(cmp.diameter_mm, cmp.paper_mm, cmp.decimals):
        assert abs(d - paper) <= 0.5 * 10.0 ** -dec + 1e-9
    assert cmp.diameter_mm.to_numpy() == pytest.approx(
        [10.85, 20.97, 9.25, 5.14, 35.60, 40.40, 15.45, 20.20, 11.00])
    row = cmp.set_index("joint").loc["MCP_flex"]
    assert row.max_muscle == "FDS" and row.min_muscle == "EIP/EDC"


def test_table1_diameters_are_the_printed_values():
    d = human.table1_diameters()
    assert d["index"] == pytest.approx([10.9, 21.0, 9.25, 5.14])
    assert d["thumb"] == pytest.approx([35.6, 40.4, 15.5, 20.2, 11.0])


def test_every_file_has_a_provenance_record():
    for stem in STEMS:
        rec = json.loads((DATA_DIR / f"{stem}.provenance.json").read_text())
        assert rec["file"] == f"{stem}.csv"
        for key in ("source", "table_or_figure", "units", "loader_scaling", "transcription_notes",
                    "excluded"):
            assert key in rec, (stem, key)
    rec = json.loads((DATA_DIR / "human_thumb_basis.provenance.json").read_text())
    assert any("TRa" in e for e in rec["excluded"])
    assert any("minus" in n for n in rec["transcription_notes"])


# ------------------------------------------------------------------ malformed copies

@pytest.fixture
def data_copy(tmp_path):
    return copy_data(tmp_path, STEMS + ("paper_fig6", "paper_claims"))


def test_copy_loads_like_the_original(data_copy):
    assert np.array_equal(human.index_basis(data_copy), human.index_basis())
    assert np.array_equal(human.thumb_basis(data_copy), human.thumb_basis())


@pytest.mark.parametrize("loader, stem, old, new, needle", [
    (human.index_basis, "human_index_basis", "FS,FDS,240", "FX,FDS,240", "row 3, column 'muscle' is 'FX'; expected 'FS'"),
    (human.index_basis, "human_index_basis", "tau_y_Nm,", "tau_z_Nm,", "columns are"),
    (human.index_basis, "human_index_basis", "FS,FDS,240", "FS,FDS,250", "sum to 774"),
    (human.index_basis, "human_index_basis", "17.0,4.2", "nan,4.2", "finite number"),
    (human.index_basis, "human_index_basis", "17.0,4.2", "abc,4.2", "'fx_N'"),
    (human.index_basis, "human_index_basis", "17.0,4.2", "17.0,-4.2", "row 3, column 'fx_sd_N' is '-4.2'; expected a value >= 0"),
    (human.index_basis, "human_index_basis", "PI,FPI,120,-1.7,2.2,4.9,2.3,-8.6,3.0,0.015,0.038\n", "",
     "6 data rows; expected 7"),
    (human.thumb_basis, "human_thumb_basis", "FPL,26.1,5.8", "FPL,26.1,8.5", "transcription"),
    (human.thumb_basis, "human_thumb_basis", "OPP,18.3", "OPP,19.3", "sum to"),
    (human.thumb_basis, "human_thumb_basis", "norm_sd_N", "sd_N", "columns are"),
    (human.index_moment_arms, "human_index_moment_arms", "MCP_flex,FDS,13.2", "MCP_flex,FDS,13.3",
     "rule says"),
    (human.index_moment_arms, "human_index_moment_arms", "PIP,DI,0.0", "PIP,LUM,0.0", "rows differ"),
    (human.thumb_moment_arms, "human_thumb_moment_arms", "IP,EPL,-4.4", "IP,EPL,", "row 31, column 'moment_arm_mm' is empty"),
    (human.paper_table1, "paper_table1", "index,PIP", "thumb,PIP", "rows are"),
])
def test_malformed_csv_raises_named_error(data_copy, loader, stem, old, new, needle):
    edit(data_copy / f"{stem}.csv", old, new)
    with pytest.raises(DataFileError) as exc:
        loader(data_copy)
    assert f"{stem}.csv" in str(exc.value)
    assert needle in str(exc.value)


def test_missing_file_and_provenance(data_copy):
    (data_copy / "human_index_basis.csv").unlink()
    with pytest.raises(DataFileError, match="missing"):
        human.index_basis(data_copy)
    (data_copy / "human_thumb_basis.provenance.json").unlink()
    with pytest.raises(DataFileError, match="provenance record .* is missing"):
        human.thumb_basis(data_copy)


def test_provenance_must_agree(data_copy):
    p = data_copy / "human_index_basis.provenance.json"
    rec = json.loads(p.read_text())
    rec["loader_scaling"]["factor"] = 1.0
    p.write_text(json.dumps(rec))
    with pytest.raises(DataFileError, match="loader_scaling.factor"):
        human.index_basis(data_copy)
    rec["loader_scaling"]["factor"] = 4.0
    rec["tension_sum_N"] = 760
    p.write_text(json.dumps(rec))
    with pytest.raises(DataFileError, match="tension_sum_N"):
        human.index_basis(data_copy)
    p.write_text("{not json")
    with pytest.raises(DataFileError, match="unreadable"):
        human.index_basis(data_copy)


def test_empty_and_garbled_files(data_copy):
    (data_copy / "paper_table1.csv").write_text("")
    with pytest.raises(DataFileError, match="paper_table1.csv"):
        human.table1_diameters(data_copy)
    (data_copy / "human_thumb_moment_arms.csv").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(DataFileError, match="human_thumb_moment_arms.csv"):
        human.joint_diameters(data_copy)


# ---------------------------------------------------------------------------------------------
# every data file goes through the same validating loader (handgrasp.datafiles)

from handgrasp import datafiles, published, summary  # noqa: E402


def test_every_data_file_has_a_schema_and_loads():
    csvs = sorted(p.name for p in DATA_DIR.glob("*.csv"))
    assert csvs == sorted(datafiles.SCHEMAS), "each data/*.csv needs a schema in handgrasp.datafiles.SCHEMAS"
    for name in csvs:
        table, prov = datafiles.load_table(name)
        assert len(table) and prov["file"] == name


@pytest.mark.parametrize("stem, old, new, needle", [
    ("paper_fig6", "T12,original", "T12x,original", "row 3, column 'target' is 'T12x'; expected 'T12'"),
    ("paper_fig6", "1.48,3.28", "1.48,abc", "row 3, column 'q1_N' is 'abc'; expected a number"),
    ("paper_fig6", "1.48,3.28", "1.48,inf", "expected a finite number"),
    ("paper_fig6", "3.28,4.30", "4.31,4.30", "box statistics must be non-decreasing"),
    ("paper_claims", "human_gq,T6,Human grasp quality,N,24.0", "human_gq,T6,Human grasp quality,N,twenty",
     "row 2, column 'paper_value' is 'twenty'; expected a number"),
    ("paper_claims", ",N,24.0,", ",kN,24.0,", "column 'unit' is 'kN'; expected one of"),
])
def test_paper_tables_are_validated(data_copy, stem, old, new, needle):
    edit(data_copy / f"{stem}.csv", old, new)
    with pytest.raises(DataFileError) as exc:
        (published.fig6 if stem == "paper_fig6" else summary.claims)(data_copy)
    assert f"{stem}.csv" in str(exc.value) and needle in str(exc.value), str(exc.value)


def test_a_truncated_paper_table_does_not_load(data_copy):
    lines = (data_copy / "paper_fig6.csv").read_text().splitlines()
    (data_copy / "paper_fig6.csv").write_text("\n".join(lines[:2]) + "\n")  # header + one row
    with pytest.raises(DataFileError, match="paper_fig6.csv: 1 data rows; expected 11"):
        published.fig6(data_copy)
    lines = (data_copy / "paper_claims.csv").read_text().splitlines()
    (data_copy / "paper_claims.csv").write_text("\n".join(lines[:2] + lines[1:2] + lines[3:]) + "\n")  # a repeat
    with pytest.raises(DataFileError, match="repeats human_gq"):
        summary.claims(data_copy)
