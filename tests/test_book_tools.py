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


def test_counts_and_plurals_follow_the_numbers():
    # issue 17: "1 perturbations", "9 of the nine"
    assert prose.plural(1, "perturbation") == "1 perturbation" and prose.plural(2, "perturbation") == "2 perturbations"
    assert prose.of(9, 9, "computed diameter") == "all 9 computed diameters"
    assert prose.of(8, 9, "computed diameter") == "8 of 9 computed diameters"
    assert prose.of(0, 400, "perturbed data set") == "none of the 400 perturbed data sets"


def test_a_verb_agrees_with_its_count():
    # issue 17: "1 perturbation left the square and were reflected back", "(1 of 8 are consistent ...)"
    assert prose.agree(1, "was", "were") == "was" and prose.agree(3, "was", "were") == "were"
    assert prose.agree(0, "is", "are") == "are"
    assert f"{prose.of(1, 8)} {prose.agree(1, 'is', 'are')}" == "1 of 8 is"


def test_a_rounding_statement_is_checked_against_its_number():
    # issue 17: the index MIV 2.8846 N was said to round to the printed 2.89 N; it rounds to 2.88
    assert not prose.rounds_to(2.8846, "2.89", ".2f") and prose.rounds_to(2.8846, "2.88", ".2f")
    assert prose.rounds_to(5.3702, "5.37", ".2f")


# --------------------------------------------------------------------------- facts


def _facts(best=26.78, other_best=33.76, step2=(26.78, 30.0, 23.0)) -> dict:
    """Facts of a synthetic study, made by the real verdict: the issue-17 case by default.

    The reported seed's best design is 26.78 N, another seed's 33.76 N, the paper's 34.8 N; one of
    three optimised designs (23 N) is below the 24 N human hand.
    """
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_summary import _extra, synthetic

    from handgrasp import summary

    mc, cross, s1, _, conv = synthetic()
    s2 = {"designs": [{"gq": g} for g in step2]}
    v = _extra(summary.numbers(mc, cross, s1, s2, conv, human_gq=24.0, intuitive_2n_gq=6.5,
                               intuitive_2n_asb12_gq=6.0))
    v = {**v, "best_design_1_gq": best}
    verd, table = summary.verdict(v, [{**v, "best_design_1_gq": other_best}])
    shown = summary.format_table(table, verd["seeds"]).to_dict(orient="records")
    rows = {r["id"]: dict(x, id=r["id"]) for r, x in zip(table.to_dict(orient="records"), shown)}
    summ = {"numbers": v, "verdict": verd}
    return {"built": "2026-01-02T03:04:05+00:00", "commit": "abcdef1234567890", "dirty": False, "scenario": "paper",
            "overrides": {}, "seed": 1, "rows": rows, "verdict": verd, "headline": facts.headline_numbers(summ),
            "causes": [{"effect": "templates 'spread' instead of 'figures'", "largest_pct": -21.3},
                       {"effect": "600 instead of 150 step-2 iterations", "largest_pct": 9.94},
                       {"effect": "another of the 10 root seeds", "largest_pct": 4.0}],
            "search": {"local_best": 36.0, "greedy_best": 27.0, "budget": 30300, "feasible": True}}


def test_verdict_box_opens_with_the_label_and_the_answer_then_the_three_verdicts():
    f = _facts()
    md = facts.verdict_markdown(f)
    v = f["verdict"]
    assert md.startswith(f"**{v['label']} — ")
    assert v["label"] == "[~Re]"  # the central claim holds, not every direction does
    assert "**The answer:** 2 of 3 optimised designs beat our human hand (24.0 N), the best by 12 %" in md
    assert "(paper: 13–45 %)" in md
    lines = md.splitlines()
    causes = [ln for ln in lines if ln.startswith("* ") and "on the best optimised design" in ln]
    assert causes == ["* templates 'spread' instead of 'figures': -21.3 % on the best optimised design",
                      "* 600 instead of 150 step-2 iterations: +9.9 % on the best optimised design",
                      "* another of the 10 root seeds: +4.0 % on the best optimised design"]
    assert "36.0 N meeting both MIV floors, against 27.0 N for the paper's greedy protocol (+33 %)" in md
    assert "Caveat:" in md
    assert f"*Reproduced* ({v['reproduced']} of {v['with_tolerance']})" in md
    # the case: the far end of the seed band is not called reproduced, and the box says why
    row = next(ln for ln in lines if ln.startswith("| Best design (Result #1)"))
    assert row.endswith("| no | yes | yes |"), row
    assert ("Best design (Result #1) (seed band 26.78–33.76): ours 26.78 N is outside 31.32–38.28 N") in md
    assert "Step-2 designs (tensions optimised): the direction rule fails: every step-2 design is above our " \
           "human GQ (measured: the weakest step-2 design 23 N, our human GQ 24 N)" in md
    assert "within tolerance" not in md.lower()
    assert "```{glue} " + facts.SUMMARY_FIGURE_KEY in md


def test_headline_sentence_follows_the_numbers():
    f = _facts(step2=(26.78, 30.0, 25.0))
    assert "all 3 optimised designs beat our human hand" in facts.headline_sentence(f)
    f["headline"].update(stage_ratio_lo=0.75, stage_ratio_hi=0.80)
    assert "the optimised designs of both steps sit 20–25 % below the paper's" in facts.headline_sentence(f)
    f["headline"].update(stage_ratio_lo=0.9, stage_ratio_hi=1.1)
    assert "between 10 % below and 10 % above" in facts.headline_sentence(f)


def test_verdict_title_gives_the_label_and_three_counts():
    f = _facts()
    v = f["verdict"]
    assert facts.verdict_title(f) == (f"[~Re] partially reproduced: {v['reproduced']} of {v['with_tolerance']} "
                                      f"claims reproduced, {v['consistent']} of {v['with_tolerance']} consistent "
                                      f"with seed variation, {v['direction_holds']} of {v['with_direction']} "
                                      "directions hold")


def test_causes_are_read_from_the_executed_what_remains_page(tmp_path: Path):
    ranking = [{"effect": "a", "largest_pct": -20.0}, {"effect": "b", "largest_pct": 9.0},
               {"effect": "c", "largest_pct": 4.0}, {"effect": "d", "largest_pct": 1.0}]
    text = json.dumps(ranking)
    nb = {"cells": [{"cell_type": "code", "outputs": [
        {"output_type": "display_data", "data": {"application/papermill.record/text/plain": repr(text)},
         "metadata": {"scrapbook": {"name": facts.CAUSES_KEY, "mime_prefix": "application/papermill.record/"}}}]}]}
    (tmp_path / "what_remains.ipynb").write_text(json.dumps(nb))
    assert facts.measured_causes(tmp_path) == ranking[:3]
    assert facts.measured_causes(tmp_path / "nowhere") == []


def test_rerun_box_has_the_command_its_time_and_computed_experiments(tmp_path: Path):
    times = tmp_path / "build_times.json"
    times.write_text(json.dumps({"scenario": "quick", "notebooks": {"fig6_optimised": {"seconds": 31.1}}}))
    box = facts.rerun_box("fig6_optimised", times)
    # the command as the installation page writes it (the venv is not activated there)
    assert box["command"] == ".venv/bin/handgrasp build --only fig6_optimised" and box["seconds"] == 31.1
    assert box["scenario"] == "quick"
    # the experiments' results are glued by other pages; without those pages, none is invented
    assert all(r for _, _, r in box["experiments"])
    nb = {"cells": [{"cell_type": "code", "outputs": [
        {"output_type": "display_data", "data": {"text/plain": v}, "metadata": {"scrapbook": {"name": k}}}
        for k, v in (("gq600_max", "29.5"), ("gq150_max", "np.float64(26.78)"))]}]}
    (tmp_path / "what_remains.ipynb").write_text(json.dumps(nb))
    assert facts.glued("what_remains", "gq150_max", tmp_path) == 26.78
    assert facts.glued("what_remains", "missing", tmp_path) is None


def test_claim_role_text_and_errors():
    f = _facts()
    assert facts.claim_text(f, "best_design_1:paper") == "34.8 N"
    assert facts.claim_text(f, "best_design_1:band") == "26.78–33.76 N"
    assert facts.claim_text(f, "best_design_1:reproduced") == "no"
    assert facts.claim_text(f, "best_design_1:consistent") == "yes"
    with pytest.raises(KeyError, match="no claim"):
        facts.claim_text(f, "nope:paper")
    with pytest.raises(KeyError, match="field"):
        facts.claim_text(f, "human_gq:colour")


def test_badges_are_read_from_the_facts_and_tied_to_the_build():
    f = _facts()
    v = f["verdict"]
    html = facts.badges_html(f)
    assert "abcdef1" in html and "2026-01-02 03:04 UTC" in html and "[~Re] partially reproduced" in html
    for key, k, n in (("reproduced", v["reproduced"], v["with_tolerance"]),
                      ("consistent with seed variation", v["consistent"], v["with_tolerance"]),
                      ("direction holds", v["direction_holds"], v["with_direction"])):
        assert f'{key}</span><span class="hg-badge-value">{k}/{n} claims' in html, key
    assert f'data-build="{facts.build_id(f)}"' in html and facts.TEST_STATUS_JS in html
    # without a test result of this build the tests badge is absent, never "not run yet"
    tests = html[html.index('id="hg-badge-tests"'):]
    assert tests.split(">", 1)[0].endswith(" hidden") and "not run" not in html
    js = facts.test_status_js({"build": facts.build_id(f), "state": "passed", "text": "passed: 3/3"})
    assert facts.build_id(f) in js and "passed: 3/3" in js
    assert "s.state !== 'passed' && s.state !== 'failed'" in js and "el.hidden = false" in js


def test_read_facts_names_the_command_when_missing(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="handgrasp build"):
        facts.read_facts(tmp_path / "none.json")
    facts.write_facts(_facts(), tmp_path / "f.json")
    assert facts.read_facts(tmp_path / "f.json")["commit"] == "abcdef1234567890"


def test_paper_vs_ours_table_selects_claims_in_order():
    from handgrasp import summary

    mc_ids = ["best_design_1", "human_gq"]
    verd, stage_table = summary.verdict(*_verdict_inputs())
    stage = {"table": stage_table, "summary": {"verdict": verd}}
    out = facts.paper_vs_ours(stage, mc_ids)
    assert list(out["claim"]) == ["Best design (Result #1) (N)", "Human grasp quality (N)"]
    assert list(out[summary.REPRODUCED]) == ["no", "yes"] and list(out[summary.CONSISTENT]) == ["yes", "yes"]
    assert list(out[summary.DIRECTION]) == ["yes", "–"]
    counts = facts.verdict_counts(stage, mc_ids)
    assert counts == {"claims": 2, "with_tolerance": 2, "reproduced": 1, "consistent": 2, "with_direction": 1,
                      "direction_holds": 1}
    with pytest.raises(KeyError, match="no claim 'c'"):
        facts.paper_vs_ours(stage, ["c"])


def _verdict_inputs():
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_summary import _extra, synthetic

    from handgrasp import summary

    v = _extra(summary.numbers(*synthetic(), human_gq=24.0, intuitive_2n_gq=6.5, intuitive_2n_asb12_gq=6.0))
    return {**v, "best_design_1_gq": 26.78}, [{**v, "best_design_1_gq": 33.76}]


def test_rerun_commands_cover_every_page_with_its_parameter():
    md = facts.commands_markdown()
    for name in toc_notebooks():
        assert f"`.venv/bin/handgrasp build --only {name}" in md, name
    assert ".venv/bin/handgrasp build --only fig1_human_hand -p mu 0.5" in md


def test_every_experiment_command_is_the_installation_page_s_form():
    # issue 17: the boxes printed `handgrasp …`, the installation page `.venv/bin/handgrasp …`
    for name, experiments in facts.EXPERIMENTS.items():
        for _, cmd, _, _ in experiments:
            assert cmd.startswith(".venv/bin/handgrasp "), (name, cmd)


def test_an_experiment_quoting_the_small_monte_carlo_reruns_the_page_that_computed_it():
    # issue 17: "handgrasp build -p null_test svd" reruns the full-scale study, but the box quoted the
    # assumptions page's small Monte Carlo (100 designs per class)
    for name, experiments in facts.EXPERIMENTS.items():
        for what, cmd, result, source in experiments:
            if "small Monte Carlo" in what + result:
                assert cmd == f".venv/bin/handgrasp build --only {source}", (name, cmd)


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


def test_a_collapsed_range_in_the_gap_table_prints_one_value():
    # issue 17: the assumptions page's gap table read "intuitive 2N GQ 7.36–7.36 N (default 7.36 N)"
    from handgrasp import gaps

    assert gaps._lo_hi([7.3612, 7.3598, 7.3604], 7.3612) == "7.36 N in every case (the default included)"
    assert gaps._lo_hi([3.9, 4.1, 4.0], 4.0) == "3.90–4.10 N (default 4.00 N)"


def test_shared_routing_features_read_as_words_whatever_their_type():
    # a per-joint feature is a list: the quick search's best designs once all shared one, and the
    # search page failed with "unhashable type: 'list'" (the words came from a dict lookup)
    text = facts.shared_features_text({"index.class": "N+2", "thumb.extensor_side": [4, 2, 1, 1, 0],
                                       "thumb.largest_tendon_distal_side": "-", "index.pure_flexors": 2})
    assert text == ("index class N+2; thumb tendons on the extension side of the joints 4 2 1 1 0; "
                    "the strongest thumb tendon passes on the extension side of the last joint it crosses; "
                    "2 pure index flexor(s)")
    assert "[" not in text and facts.shared_features_text({}) == "none"
