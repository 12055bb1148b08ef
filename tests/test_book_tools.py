"""The book's own tools: prose numbers, the facts behind the verdict box and badges, downloads, the archive.

Fast unit tests on small inputs (no built book, no study): each checks one promise of issue 12 that
the built-book tests then check on the real book.
"""

from __future__ import annotations

import hashlib
import io
import json
import tarfile
from pathlib import Path

import pandas as pd
import pytest

from handgrasp.book import archive as harchive
from handgrasp.book import downloads, facts, prose
from handgrasp.book.runner import BuildError, toc_notebooks
from handgrasp.plotting import common

# --------------------------------------------------------------------------- prose


@pytest.mark.parametrize("lo, hi, fmt, unit, want", [
    (10.7881, 10.7884, ".3f", "N", "10.788 N (all equal)"),   # the Fig. 6 crossover defect
    (7.361, 7.3614, ".2f", "N", "7.36 N (all equal)"),        # the assumptions defect
    (19.3, 20.8, ".1f", "N", "19.3–20.8 N"),
    (13.0, 45.0, ".0f", "%", "13–45 %"),
])
def test_span_collapses_a_range_whose_ends_print_the_same(lo, hi, fmt, unit, want):
    assert prose.span(lo, hi, fmt, unit) == want


def test_pair_collapses_equal_values():
    assert prose.pair(9.961, 9.957, ".2f", "N") == "9.96 N (both)"   # the Fig. 8 defect
    assert prose.pair(9.96, 13.6, ".1f", "N") == "10.0 N and 13.6 N"


def test_paper_values_come_from_the_claims_file():
    assert prose.paper_value("human_gq") == pytest.approx(24.0)
    assert prose.paper_value("step1_range") == (pytest.approx(19.3), pytest.approx(20.8))
    assert prose.paper_span("step1_range", ".1f", "N") == "19.3–20.8 N"
    with pytest.raises(KeyError, match="no claim"):
        prose.paper_value("no_such_claim")


# --------------------------------------------------------------------------- facts


def _facts(within=(True, False), holds=(True, False)) -> dict:
    claims = [
        {"id": "human_gq", "quantity": "Human grasp quality", "unit": "N", "paper": 24.0, "ours": 23.05,
         "band_lo": 23.0, "band_hi": 23.1, "tolerance": "rel 0.1", "within_tolerance": within[0],
         "holds": holds[0], "holds_fraction": 1.0, "rule": "within a factor of 2"},
        {"id": "best_design_1", "quantity": "Best design (Result #1)", "unit": "N", "paper": 34.8, "ours": 26.8,
         "band_lo": 25.6, "band_hi": 27.0, "tolerance": "rel 0.1", "within_tolerance": within[1],
         "holds": holds[1], "holds_fraction": 0.3, "rule": "above our human GQ"},
    ]
    rows = {"human_gq": {"paper": "24", "ours": "23.05", "seed band": "23–23.1", "tolerance": "±10 %",
                         "within tolerance": "yes", "holds": "yes"},
            "best_design_1": {"paper": "34.8", "ours": "26.8", "seed band": "25.6–27", "tolerance": "±10 %",
                              "within tolerance": "no", "holds": "no (3/10 seeds)"}}
    return {"built": "2026-01-02T03:04:05+00:00", "commit": "abcdef1234567890", "dirty": False, "scenario": "paper",
            "overrides": {}, "seed": 1, "rows": rows,
            "verdict": {"claims_total": 2, "with_tolerance": 2, "within_tolerance": sum(within),
                        "qualitative_holds": sum(holds), "seeds": 10, "claims": claims}}


def test_verdict_box_states_counts_and_each_failing_claim_with_its_measurement():
    md = facts.verdict_markdown(_facts())
    assert "**1 of 2 claims are within tolerance**" in md and "**1 of 2 hold" in md
    assert "Best design (Result #1): the rule *above our human GQ* fails for ours (26.8 N); it holds for 3 of 10" in md
    assert "paper 34.8 N, ours 26.8 N (seed band 25.6–27), -23 % against a tolerance of ±10 %" in md
    assert "Human grasp quality (N) | 24 | 23.05" in md
    ok = facts.verdict_markdown(_facts(within=(True, True), holds=(True, True)))
    assert "do not hold" not in ok and "Outside tolerance" not in ok


def test_claim_role_text_and_errors():
    f = _facts()
    assert facts.claim_text(f, "best_design_1:paper") == "34.8 N"
    assert facts.claim_text(f, "best_design_1:band") == "25.6–27 N"
    with pytest.raises(KeyError, match="no claim"):
        facts.claim_text(f, "nope:paper")
    with pytest.raises(KeyError, match="field"):
        facts.claim_text(f, "human_gq:colour")


def test_badges_are_read_from_the_facts_and_tied_to_the_build():
    f = _facts()
    html = facts.badges_html(f)
    assert "abcdef1" in html and "1/2 claims" in html and "2026-01-02 03:04 UTC" in html
    assert f'data-build="{facts.build_id(f)}"' in html and facts.TEST_STATUS_JS in html
    js = facts.test_status_js({"build": facts.build_id(f), "state": "passed", "text": "passed: 3/3"})
    assert facts.build_id(f) in js and "passed: 3/3" in js


def test_read_facts_names_the_command_when_missing(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="handgrasp build"):
        facts.read_facts(tmp_path / "none.json")
    facts.write_facts(_facts(), tmp_path / "f.json")
    assert facts.read_facts(tmp_path / "f.json")["commit"] == "abcdef1234567890"


def test_paper_vs_ours_table_selects_claims_in_order():
    table = pd.DataFrame([
        {"id": "a", "quantity": "A", "unit": "N", "paper": 1.0, "paper_low": float("nan"), "paper_high": float("nan"),
         "ours": 1.05, "ours_low": float("nan"), "ours_high": float("nan"), "band_lo": 1.0, "band_hi": 1.1,
         "band_lo_low": float("nan"), "band_hi_low": float("nan"), "band_lo_high": float("nan"),
         "band_hi_high": float("nan"), "tolerance": "rel 0.1", "within_tolerance": True, "holds": True,
         "holds_fraction": 1.0, "rule": "r", "where": "w"},
        {"id": "b", "quantity": "B", "unit": "%", "paper": 50.0, "paper_low": float("nan"), "paper_high": float("nan"),
         "ours": 80.0, "ours_low": float("nan"), "ours_high": float("nan"), "band_lo": 79.0, "band_hi": 81.0,
         "band_lo_low": float("nan"), "band_hi_low": float("nan"), "band_lo_high": float("nan"),
         "band_hi_high": float("nan"), "tolerance": "abs 5", "within_tolerance": False, "holds": False,
         "holds_fraction": 0.0, "rule": "r", "where": "w"},
    ])
    stage = {"table": table, "summary": {"verdict": {"seeds": 10, "claims": [
        {"id": "a", "within_tolerance": True, "holds": True}, {"id": "b", "within_tolerance": False, "holds": False}]}}}
    out = facts.paper_vs_ours(stage, ["b", "a"])
    assert list(out["claim"]) == ["B (%)", "A (N)"] and list(out["within tolerance"]) == ["no", "yes"]
    assert facts.verdict_counts(stage, ["a", "b"]) == {"claims": 2, "with_tolerance": 2, "within_tolerance": 1,
                                                       "holds": 1}
    with pytest.raises(KeyError, match="no claim 'c'"):
        facts.paper_vs_ours(stage, ["c"])


def test_rerun_commands_cover_every_page_with_its_parameter():
    md = facts.commands_markdown()
    for name in toc_notebooks():
        assert f"`handgrasp build --only {name}" in md, name
    assert "handgrasp build --only fig1_human_hand -p mu 0.5" in md


# --------------------------------------------------------------------------- downloads and provenance lines


def test_download_roles_are_relative_and_name_the_file_not_the_machine(tmp_path: Path):
    md = downloads.downloads_markdown(data=["paper_fig6.csv"])
    assert "{download}`paper_fig6.csv <../../data/paper_fig6.csv>`" in md
    assert "{download}`paper_fig6.provenance.json <../../data/paper_fig6.provenance.json>`" in md
    assert str(Path.cwd()) not in md and "/work/" not in md
    with pytest.raises(FileNotFoundError):
        downloads.data_file("no_such.csv")
    with pytest.raises(KeyError, match="no results file"):
        downloads.result_file("montecarlo/nope")


def test_provenance_line_links_the_notebook_and_names_functions():
    from handgrasp import human

    rec = {"version": "0", "commit": "abc", "params_hash": "h", "seed": None, "notebook": "fig1_human_hand"}
    line = common.provenance_line(rec, notebook="fig1_human_hand", caption="A figure of the hand",
                                  computed_by=[human.index_forceset], drawn_by="handgrasp.plotting.human.x")
    assert "{download}`notebooks/fig1_human_hand.ipynb <../../notebooks/fig1_human_hand.ipynb>`" in line
    assert "`handgrasp.human.index_forceset`" in line and "`handgrasp.plotting.human.x`" in line


def test_cell_library_calls_resolves_module_aliases():
    import handgrasp
    from handgrasp import grasp, human
    from handgrasp.plotting import human as hplot

    src = ("s = grasp.contact_sets(human.index_forceset(), human.thumb_forceset())\n"
           "fig = hplot.force_sets_figure(1, 2, 3, 4)\n"
           "handgrasp.plotting.show_figure(fig, notebook='x', params={})\n")
    ns = {"handgrasp": handgrasp, "grasp": grasp, "human": human, "hplot": hplot}
    assert common.cell_library_calls(src, ns) == [
        "handgrasp.grasp.contact_sets", "handgrasp.human.index_forceset", "handgrasp.human.thumb_forceset",
        "handgrasp.plotting.human.force_sets_figure"]


def test_alt_text_must_describe():
    assert common.alt_text("(a) Basis vectors at maximal tension", None, "x") == "(a) Basis vectors at maximal tension"
    with pytest.raises(ValueError, match="descriptive"):
        common.alt_text(None, None, "x")


# --------------------------------------------------------------------------- archive


@pytest.fixture()
def built(tmp_path: Path, monkeypatch):
    html = tmp_path / "html"
    (html / "_static").mkdir(parents=True)
    (html / "index.html").write_text("<html>book</html>")
    (html / "_downloads").mkdir()
    (html / "_downloads" / "summary.json").write_text("{}")
    results = tmp_path / "results" / "paper"
    (results / "summary").mkdir(parents=True)
    (results / "summary" / "summary.json").write_text('{"verdict": {}}')
    (results / "bands" / "seeds" / "s1").mkdir(parents=True)
    (results / "bands" / "seeds" / "s1" / "big.csv").write_text("x\n")
    (results / ".lock").write_text("")
    f = _facts()
    f["results_dir"] = str(results)
    facts_file = tmp_path / "facts.json"
    facts.write_facts(f, facts_file)
    monkeypatch.setattr(facts, "FACTS_FILE", facts_file)
    monkeypatch.setattr(facts, "read_facts", lambda path=facts_file: json.loads(Path(path).read_text()))
    (html / facts.BUILD_JSON).write_text(json.dumps({"build": facts.build_id(f), "built": f["built"],
                                                     "commit": f["commit"], "dirty": False}))
    facts.write_test_status(html, {"build": facts.build_id(f), "state": "passed", "text": "passed: 1/1"})
    return html, tmp_path / "out"


def test_archive_is_dated_checksummed_and_self_contained(built):
    html, out = built
    path = harchive.archive(html, out, log=lambda *_: None)
    assert path.name == "handgrasp-book-2026-01-02-abcdef1.tar.gz"
    info = harchive.verify_archive(path)
    assert info["tests"]["state"] == "passed" and info["open"] == "html/index.html"
    with tarfile.open(path) as tar:
        names = {m.name.split("/", 1)[1] for m in tar.getmembers()}
    assert {"html/index.html", "html/_downloads/summary.json", "results/paper/summary/summary.json",
            "SHA256SUMS", "BUILD.json"} <= names
    assert any(n.startswith("data/") for n in names) and any(n.startswith("notebooks/") for n in names)
    assert not any(".lock" in n or "bands/seeds" in n for n in names)
    side = (out / f"{path.name}.sha256").read_text().split()
    assert side == [hashlib.sha256(path.read_bytes()).hexdigest(), path.name]


def _members(path: Path) -> dict[str, bytes]:
    with tarfile.open(path) as tar:
        return {m.name: tar.extractfile(m).read() for m in tar.getmembers()}


def test_archive_is_deterministic(built):
    html, out = built
    a = _members(harchive.archive(html, out / "a", log=lambda *_: None))
    b = _members(harchive.archive(html, out / "b", log=lambda *_: None))
    assert a.keys() == b.keys()
    # only BUILD.json (it records when it was archived) and the checksum line of it may differ
    differ = {n.split("/", 1)[1] for n in a if a[n] != b[n]}
    assert differ <= {"BUILD.json", "SHA256SUMS"}


def test_verify_archive_detects_a_changed_file(built, tmp_path: Path):
    html, out = built
    path = harchive.archive(html, out, log=lambda *_: None)
    bad = tmp_path / "bad.tar.gz"
    with tarfile.open(path) as src, tarfile.open(bad, "w:gz") as dst:
        for m in src.getmembers():
            data = src.extractfile(m).read()
            if m.name.endswith("html/index.html"):
                data = b"<html>tampered</html>"
                m.size = len(data)
            dst.addfile(m, io.BytesIO(data))
    with pytest.raises(ValueError, match="checksum mismatch"):
        harchive.verify_archive(bad)


def test_archive_refuses_without_a_complete_book(tmp_path: Path):
    with pytest.raises(BuildError, match="handgrasp build"):
        harchive.archive(tmp_path / "nothing", tmp_path / "out", log=lambda *_: None)
