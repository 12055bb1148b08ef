"""What the book says about itself, read from files: the verdict box, the badge row, the rerun commands.

``handgrasp build`` writes ``book/figures/book_facts.json`` after the notebooks have run and before
the HTML is built (:func:`write_facts`): the commit and dirty flag, the build time, the scenario
and the verdict of the study's ``summary`` stage (``summary.json``). The book's Sphinx extension
(``book/_ext/handgrasp_book.py``) renders from that file only:

* the **verdict box** at the top of the introduction and of the results chapter
  (:func:`verdict_markdown`): the one-line label ([Re] / [~Re] / [¬Re], computed by
  :func:`handgrasp.summary.label`), the answer in one sentence from the computed numbers, the
  summary figure, the three largest measured causes (the ranking of the *what remains* page, read
  from its executed notebook), the design search's result with its caveat, the three verdicts'
  counts, the headline claims and each failing claim with the part of its rule that failed;
* the **badge row** on the first page (:func:`badges_html`): commit, build date, scenario, the
  label and the three counts, and the test status of this build;
* the **rerun commands** of the own-parameters page (:func:`commands_markdown`) and the **rerun box**
  at the end of each figure page (:func:`rerun_box_markdown`), with the build's measured times;
* single claim values in prose, ``{claim}`best_design_1:paper```  (:func:`claim_text`).

The test status cannot be known when the book is built (the tests run on the built book), so the
badge reads it from ``_static/hg-test-status.js``: the build writes it as "untested", which leaves
the badge hidden, and the test run overwrites it for the build it tested (:func:`write_test_status`).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import HandgraspError
from ..paths import BOOK_DIR
from ..provenance import git_state
from ..storage import atomic_write_text
from ..summary import CONSISTENT, DIRECTION, REPRODUCED
from ..version import __version__

__all__ = ["FACTS_FILE", "HEADLINE_CLAIMS", "collect", "write_facts", "read_facts", "build_id", "claim_rows",
           "claim_text", "failing_claims", "verdict_markdown", "badges_html", "commands_markdown",
           "TEST_STATUS_JS", "BUILD_JSON", "test_status_js", "write_test_status", "read_build_info",
           "EXAMPLE_PARAMETER", "paper_vs_ours", "verdict_counts", "glued", "measured_causes",
           "search_result", "calibration_result", "calibration_markdown", "headline_numbers", "headline_sentence",
           "verdict_title", "rerun_box", "EXPERIMENTS",
           "SUMMARY_FIGURE_KEY", "shared_features_text"]

#: Written by ``handgrasp build`` before the HTML; read by the book's extension.
FACTS_FILE = BOOK_DIR / "figures" / "book_facts.json"
#: In the built book: the test status of this build (a script, so it also works from ``file://``).
TEST_STATUS_JS = "_static/hg-test-status.js"
#: In the built book: which build this is (commit, time, scenario), for the test run and the archive.
BUILD_JSON = "_static/hg-build.json"

#: Claims shown in the verdict box, in this order (the first page's headline numbers).
HEADLINE_CLAIMS = ("human_gq", "intuitive_2n_gq", "random_weaker_pct", "step1_range", "step2_range",
                   "best_design_1", "step2_above_human", "over_intuitive")

#: Parameter shown in each notebook's example rerun command (the paper's value is printed with it).
EXAMPLE_PARAMETER = {
    "table1_joint_diameters": "human_thumb_posture", "fig1_human_hand": "mu", "human_sensitivity": "cone_sides",
    "fig2_posture": "index_pip", "fig3_procedure": "procedure_seed", "admissibility": "u_example",
    "fig6a_monte_carlo": "n_per_class", "fig7_routings": "n_per_class", "fig4_joint_centre": "joint_centre_shift",
    "fig5_tension_mcmc": "tension_demo_seed", "fig8_convergence": "convergence_dim_x",
    "fig6_optimised": "n_iter_tensions", "fig9_best_designs": "n_iter_tensions", "results_table": "band_seeds",
    "assumptions": "posture_step_deg", "environment": "show_all_locked",
}


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


# ------------------------------------------------------------------------------------------ facts

def collect(scenario: Any, *, built: str | None = None, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The facts of a build: git state, time, scenario and the verdict read from ``summary.json``.

    Parameters
    ----------
    scenario : Scenario or str
        The scenario the book was built with (its results folder holds the summary).
    built : str, optional
        ISO time of the build (default: now, UTC).
    overrides : mapping, optional
        The ``-p`` values of the build (shown with the scenario).

    Raises
    ------
    FileNotFoundError
        When the scenario has no ``summary`` results (run ``handgrasp study`` first).
    """
    from .. import config, study

    scen = config.load(scenario) if not isinstance(scenario, config.Scenario) else scenario
    sdir = study.stage_dir("summary", scen)
    out = study.read_outputs(sdir, "summary")
    summ = out["summary"]
    table = out["table"]
    git = git_state()
    from ..summary import format_table

    verdict = summ.get("verdict") or {}
    shown = format_table(table, verdict.get("seeds")).to_dict(orient="records")
    rows = {r["id"]: dict(s, id=r["id"]) for r, s in zip(table.to_dict(orient="records"), shown)}
    return {
        "headline": headline_numbers(summ),
        "causes": measured_causes(),
        "search": search_result(scen),
        "calibration": calibration_result(scen, summ),
        "built": built or _now(),
        "commit": git["commit"],
        "dirty": git["dirty"],
        "version": __version__,
        "scenario": scen.name,
        "scenario_source": str(scen.source),
        "overrides": dict(overrides or {}),
        "seed": summ.get("seed"),
        "band_seeds": summ.get("band_seeds", []),
        "verdict": verdict,
        "rows": rows,
        "summary_dir": str(sdir),
        "results_dir": str(study.results_root(scen)),
    }


#: Glue key of the summary figure (ours ÷ paper per claim), drawn on the results table's page.
SUMMARY_FIGURE_KEY = "summary_ratio_figure"
#: Claims of the optimisation stages whose ours ÷ paper the headline sentence summarises (forces, N).
STAGE_CLAIMS = ("step1_range", "step2_median", "step2_range", "best_design_1", "best_design_2")
#: The executed page whose ranking of measured causes the verdict box quotes, and the glue key holding it.
CAUSES_NOTEBOOK, CAUSES_KEY = "what_remains", "causes_json"


def headline_numbers(summ: Mapping[str, Any]) -> dict[str, Any]:
    """The numbers of the headline sentence, from a study's ``summary`` (never typed).

    Returns
    -------
    dict
        ``n_optimised``, ``n_above_human``, ``human_gq``, ``best_gq``, ``best_above_pct`` (the best
        optimised design over our human hand), ``paper_above`` (the paper's "13–45 %", a pair),
        ``stage_ratio_lo``/``stage_ratio_hi`` (the smallest and largest ours ÷ paper over
        :data:`STAGE_CLAIMS`, every end of a range counted).
    """
    n = summ.get("numbers") or {}
    claims = {c["id"]: c for c in (summ.get("verdict") or {}).get("claims", [])}
    ratios = []
    for cid in STAGE_CLAIMS:
        c = claims.get(cid)
        if not c:
            continue
        pairs = zip(c["paper"], c["ours"]) if isinstance(c["paper"], list) else [(c["paper"], c["ours"])]
        ratios += [o / p for p, o in pairs if _finite(p) and _finite(o) and p]
    above = claims.get("step2_above_human", {}).get("paper")
    return {"n_optimised": n.get("n_optimised"), "n_above_human": n.get("n_step2_above_human"),
            "human_gq": n.get("human_gq"), "best_gq": n.get("best_design_1_gq"),
            "best_above_pct": (100 * (n["best_design_1_gq"] / n["human_gq"] - 1)
                               if _finite(n.get("best_design_1_gq")) and _finite(n.get("human_gq")) else None),
            "paper_above": above if isinstance(above, list) else None,
            "stage_ratio_lo": min(ratios) if ratios else None, "stage_ratio_hi": max(ratios) if ratios else None}


def glued(notebook: str, key: str, figures_dir: str | os.PathLike | None = None) -> Any:
    """A value a notebook glued (``myst_nb.glue``), read from its executed copy in ``book/figures/``.

    Returns None when the page was not built or glued no such key. Numbers and strings come back as
    Python values (numpy scalars as floats).
    """
    import ast
    import re

    path = Path(figures_dir or BOOK_DIR / "figures") / f"{notebook}.ipynb"
    try:
        nb = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    for cell in nb.get("cells", []):
        for out in cell.get("outputs", []) or []:
            book = (out.get("metadata") or {}).get("scrapbook", {})
            if book.get("name") == key:
                # glue(..., display=False) stores it under papermill's record prefix
                text = (out.get("data") or {}).get(f"{book.get('mime_prefix', '')}text/plain", "")
                text = "".join(text) if isinstance(text, list) else text
                text = re.sub(r"^np\.\w+\((.*)\)$", r"\1", text.strip())
                try:
                    return ast.literal_eval(text)
                except (ValueError, SyntaxError):
                    return text
    return None


def measured_causes(figures_dir: str | os.PathLike | None = None, k: int = 3) -> list[dict[str, Any]]:
    """The ``k`` largest measured causes, as the *what remains* page ranked them (its glued ranking).

    Read from the executed notebook ``figures/what_remains.ipynb`` (glue key :data:`CAUSES_KEY`), so
    the first page quotes the ranking the book computed and nothing else; ``[]`` when the page was
    not built.
    """
    text = glued(CAUSES_NOTEBOOK, CAUSES_KEY, figures_dir)
    return list(json.loads(text))[:k] if isinstance(text, str) else []


def search_result(scenario: Any) -> dict[str, Any] | None:
    """The design search's result (``search.json``) when it has been computed; None otherwise."""
    try:
        from ..search.runner import RESULT_FILE, search_dir

        res = json.loads((search_dir(scenario) / RESULT_FILE).read_text())
        opt = res["optimisers"]
        return {"local_best": float(opt["local"]["best_gq"]), "greedy_best": float(opt["greedy"]["best_gq"]),
                "budget": int(res["budget"]["per_optimiser"]), "feasible": bool(res["best"][0]["feasible"])}
    except (OSError, ValueError, KeyError, IndexError, TypeError):
        return None


def calibration_result(scenario: Any, summ: Mapping[str, Any]) -> dict[str, Any] | None:
    """The calibrated reading beside the default: the fit's objective and the held-out claims of both.

    From ``params/calibrated.fit.json`` and the study at the fitted inputs, when both exist (the
    calibration page's build computes that study); None otherwise. Held-out claims are counted apart:
    the calibration targets were fitted, so they are never counted.
    """
    try:
        from .. import study
        from ..calibration import fit, report

        rec = fit.load_record()
        cal = study.read_outputs(study.stage_dir("summary", fit.calibrated_scenario(scenario, rec)), "summary")
    except (OSError, ValueError, KeyError, HandgraspError):
        return None
    theirs = cal["summary"]
    res = rec["residuals"]
    return {"J": float(rec["J"]), "J_start": float(rec["J_start"]), "targets": len(res),
            "within_10pct": report.within(res), "held_out": report.set_counts(theirs)["held_out"],
            "held_out_default": report.set_counts(summ)["held_out"],
            "step2": [float(theirs["numbers"]["step2_min"]), float(theirs["numbers"]["step2_max"])]}


def calibration_markdown(facts: Mapping[str, Any]) -> str:
    """The calibrated reading in the verdict box, labelled as fitted (empty when it was not computed)."""
    c = facts.get("calibration")
    if not c:
        return ""
    h, d = c["held_out"], c["held_out_default"]
    fits = ("no posture and contacts fit all of them within 10 %" if c["within_10pct"] < c["targets"]
            else "every one fitted within 10 %")
    return (f"**A calibrated reading (fitted, not evidence):** the posture and contacts fitted to the paper's "
            f"{c['targets']} pre-optimisation numbers bring the objective from {c['J_start']:.3f} to {c['J']:.3f} "
            f"({fits}); out of sample they reproduce {h['reproduced']} of the {h['n']} held-out claims (the default: "
            f"{d['reproduced']}), with optimised designs of {c['step2'][0]:.1f}–{c['step2'][1]:.1f} N "
            "({doc}`calibration </figures/calibration>`).")


def write_facts(facts: Mapping[str, Any], path: str | os.PathLike = FACTS_FILE) -> Path:
    """Write the facts file atomically (indented JSON); return its path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(p, json.dumps(facts, indent=1, sort_keys=True, default=str) + "\n")
    return p


def read_facts(path: str | os.PathLike = FACTS_FILE) -> dict[str, Any]:
    """The facts of the last build; :class:`FileNotFoundError` naming the command when there are none."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p} does not exist: the book's verdict box and badges are read from it; "
                                "run `handgrasp build` (it writes the file before building the HTML)")
    return json.loads(p.read_text())


def build_id(facts: Mapping[str, Any]) -> str:
    """A build's identity: its time and commit (the test status is only shown for the same build)."""
    return f"{facts.get('built')}@{str(facts.get('commit'))[:12]}"


# ------------------------------------------------------------------------------------------ claims

def claim_rows(facts: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Per claim id: the verdict record (``verdict.claims``) merged with its display strings."""
    rows = facts.get("rows", {})
    return {c["id"]: {**c, "shown": rows.get(c["id"], {})} for c in facts.get("verdict", {}).get("claims", [])}


def claim_text(facts: Mapping[str, Any], spec: str) -> str:
    """The text of ``"<claim id>:<field>"`` (one value of the verdict in prose).

    Fields: ``paper``, ``ours``, ``band``, ``reproduced``, ``consistent``, ``direction``, ``quantity``
    or ``tolerance``.

    Raises
    ------
    KeyError
        An unknown claim id or field.
    """
    cid, _, field = spec.partition(":")
    rows = claim_rows(facts)
    if cid not in rows:
        raise KeyError(f"no claim {cid!r} in the verdict (known: {', '.join(rows)})")
    shown = rows[cid]["shown"]
    unit = rows[cid].get("unit", "")
    fields = {"paper": shown.get("paper"), "ours": shown.get("ours"), "band": shown.get("seed band"),
              "reproduced": shown.get(REPRODUCED), "consistent": shown.get(CONSISTENT),
              "direction": shown.get(DIRECTION), "quantity": rows[cid].get("quantity"),
              "tolerance": shown.get("tolerance")}
    if field not in fields:
        raise KeyError(f"claim field {field!r}: expected one of {', '.join(fields)}")
    text = str(fields[field])
    if field in ("paper", "ours", "band") and unit and text not in ("–", ""):
        text = f"{text} {unit}" if unit != "%" else f"{text} %"
    return text


def _unit(unit: Any) -> str:
    """A unit as prose shows it after a number (forces and percentages; counts and ratios bare)."""
    return str(unit) if unit in ("N", "%", "N³", "mm") else ""


def _with_unit(text: Any, unit: str) -> str:
    return f"{text} {unit}" if unit else str(text)


def failing_claims(facts: Mapping[str, Any]) -> dict[str, list[str]]:
    """Markdown lines for the claims our reported seed does not reproduce and those whose direction fails.

    Each line says which part of the claim's rule failed (the ``failed`` phrases of the verdict).
    """
    out: dict[str, list[str]] = {"reproduced": [], "direction": []}
    n_seeds = facts.get("verdict", {}).get("seeds") or 1
    for c in claim_rows(facts).values():
        s = c["shown"]
        failed = c.get("failed") or []
        if c.get("reproduced") is False:
            parts = [t.removeprefix("not reproduced: ") for t in failed if t.startswith("not reproduced")]
            seeds = ("; consistent with seed variation" if c.get("consistent") else
                     "; not even consistent with seed variation")
            out["reproduced"].append(f"{c['quantity']} (seed band {s.get('seed band')}): {'; '.join(parts)}{seeds}")
        if c.get("direction") is False:
            k = round(float(c.get("direction_fraction") or 0.0) * n_seeds)
            parts = [t.removeprefix("direction fails: ") for t in failed if t.startswith("direction fails")]
            out["direction"].append(f"{c['quantity']}: the direction rule fails: {'; '.join(parts)}; it holds for "
                                    f"{k} of {n_seeds} root seeds")
    return out


#: What each one-line label says in words.
LABEL_WORDS = {"[Re]": "reproduced", "[~Re]": "partially reproduced", "[¬Re]": "not reproduced"}


def verdict_title(facts: Mapping[str, Any]) -> str:
    """The title of the verdict box: the one-line label and the three counts."""
    v = facts.get("verdict", {})
    lab = v.get("label", "?")
    return (f"{lab} {LABEL_WORDS.get(lab, '')}: {v.get('reproduced', 0)} of {v.get('with_tolerance', 0)} claims "
            f"reproduced, {v.get('consistent', 0)} of {v.get('with_tolerance', 0)} consistent with seed variation, "
            f"{v.get('direction_holds', 0)} of {v.get('with_direction', 0)} directions hold")


def headline_sentence(facts: Mapping[str, Any]) -> str:
    """The answer in one sentence, from the computed numbers (the words follow the numbers' signs)."""
    from .prose import of

    h = facts.get("headline") or {}
    if not all(_finite(h.get(k)) for k in ("n_optimised", "n_above_human", "human_gq", "best_gq")):
        return ""
    n, k = int(h["n_optimised"]), int(h["n_above_human"])
    beat = f"{of(k, n, 'optimised design')} {'beats' if k == 1 and n == 1 else 'beat'} our human hand"
    if k == 0:
        beat = f"{of(k, n, 'optimised design')} beat our human hand"
    pct = h.get("best_above_pct")
    paper = h.get("paper_above")
    best = (f"the best by {pct:.0f} %" if pct >= 0 else f"the best falls {-pct:.0f} % short") if _finite(pct) else ""
    if best and paper:
        best += f" (paper: {paper[0]:g}–{paper[1]:g} %)"
    lo, hi = h.get("stage_ratio_lo"), h.get("stage_ratio_hi")
    stages = ""
    if _finite(lo) and _finite(hi):
        a, b = 100 * (1 - hi), 100 * (1 - lo)  # shortfalls, smallest first
        if a >= 0:
            stages = f"the optimised designs of both steps sit {a:.0f}–{b:.0f} % below the paper's"
        elif b <= 0:
            stages = f"the optimised designs of both steps sit {-b:.0f}–{-a:.0f} % above the paper's"
        else:
            stages = f"the optimised designs of both steps sit between {b:.0f} % below and {-a:.0f} % above the paper's"
    text = f"**The answer:** {beat} ({h['human_gq']:.1f} N)"
    text += f", {best}" if best else ""
    text += f"; {stages}." if stages else "."
    return text


def causes_markdown(facts: Mapping[str, Any]) -> list[str]:
    """The three largest measured causes (the *what remains* ranking), as list lines."""
    causes = facts.get("causes") or []
    return [f"* {c['effect']}: {c['largest_pct']:+.1f} % on the best optimised design" for c in causes
            if _finite(c.get("largest_pct"))]


#: How the search page words a routing feature all of a group of designs share (``{f}``: the finger).
_FEATURE_PHRASES = {
    "class": "{f} class {v}", "tendons": "{v} {f} tendons",
    "flexor_side": "{f} tendons on the flexion side of the joints {v}",
    "extensor_side": "{f} tendons on the extension side of the joints {v}",
    "pure_flexors": "{v} pure {f} flexor(s)", "pure_extensors": "{v} pure {f} extensor(s)",
    "largest_tendon_joints": "the strongest {f} tendon crosses {v} joints",
    "largest_tendon_distal_side": "the strongest {f} tendon passes on the {v} side of the last joint it crosses",
}
_SIDES = {"+": "flexion", "-": "extension"}


def shared_features_text(shared: Mapping[str, Any]) -> str:
    """The routing features a group of designs share, in words (``"none"`` if none).

    Parameters
    ----------
    shared : mapping
        ``"finger.feature" -> value`` (:func:`handgrasp.search.shared_features`); a per-joint
        feature is a list (tendons per joint, proximal first), printed as its numbers.

    Examples
    --------
    >>> shared_features_text({"index.class": "2N", "thumb.extensor_side": [4, 2, 1]})
    'index class 2N; thumb tendons on the extension side of the joints 4 2 1'
    >>> shared_features_text({})
    'none'
    """
    words = []
    for key, value in shared.items():
        finger, feature = key.split(".", 1)
        shown = " ".join(str(x) for x in value) if isinstance(value, (list, tuple)) else _SIDES.get(value, value)
        words.append(_FEATURE_PHRASES[feature].format(f=finger, v=shown))
    return "; ".join(words) or "none"


def search_markdown(facts: Mapping[str, Any]) -> str:
    """The design search's result with its caveat (empty when the search was not computed)."""
    r = facts.get("search")
    h = facts.get("headline") or {}
    if not r:
        return ""
    gain = 100 * (r["local_best"] / r["greedy_best"] - 1) if r["greedy_best"] else float("nan")
    human = (f", {100 * (r['local_best'] / h['human_gq'] - 1):.0f} % above our human hand"
             if _finite(h.get("human_gq")) else "")
    floors = "meeting both MIV floors" if r["feasible"] else "which does not meet both MIV floors"
    return (f"**Beyond the paper's search:** with the same budget ({r['budget']} grasp-quality evaluations per "
            f"optimiser), a constrained local search found a design of {r['local_best']:.1f} N {floors}, "
            f"against {r['greedy_best']:.1f} N for the paper's greedy protocol ({gain:+.0f} %){human}. "
            "Caveat: it is a search within the paper's constraints, not the paper's procedure.")


def _rel(target: str | os.PathLike, docdir: Path) -> str:
    return os.path.relpath(Path(target).resolve(), docdir.resolve()).replace(os.sep, "/")


def verdict_markdown(facts: Mapping[str, Any], *, docdir: Path = BOOK_DIR, results_doc: str = "figures/results_table",
                     headline: Sequence[str] = HEADLINE_CLAIMS, figure: bool = True) -> str:
    """MyST Markdown of the verdict box (rendered inside an admonition by the book's extension).

    Parameters
    ----------
    facts : mapping
        :func:`read_facts`.
    docdir : Path
        Folder of the page showing the box (the download links are relative to it).
    results_doc : str
        Document of the full reproduction table, linked from the box.
    headline : sequence of str
        Claim ids of the headline table.
    figure : bool
        Include the summary figure (glued by the results table's notebook, key :data:`SUMMARY_FIGURE_KEY`).
    """
    v = facts.get("verdict", {})
    rows = claim_rows(facts)
    n_tol, n_dir = v.get("with_tolerance", 0), v.get("with_direction", 0)
    seeds = v.get("seeds", 1)
    lab = v.get("label", "?")
    lines = [f"**{lab} — {LABEL_WORDS.get(lab, '')}**: {v.get('label_reason', '')} (the rule is in "
             "{doc}`the methods </methods>`).", ""]
    sentence = headline_sentence(facts)
    if sentence:
        lines += [sentence, ""]
    if figure:
        lines += ["```{glue} " + SUMMARY_FIGURE_KEY, f":doc: /{results_doc}.ipynb", "```", ""]
    causes = causes_markdown(facts)
    if causes:
        lines += ["**The largest measured causes** of what remains (ranked on "
                  "{doc}`what remains </figures/what_remains>`):", ""] + causes + [""]
    search = search_markdown(facts)
    if search:
        lines += [search, ""]
    calibrated = calibration_markdown(facts)
    if calibrated:
        lines += [calibrated, ""]
    lines += [
        f"**Three verdicts, each on its own.** *Reproduced* ({v.get('reproduced', 0)} of {n_tol}): our reported "
        f"seed's value is within the claim's tolerance. *Consistent with seed variation* ({v.get('consistent', 0)} "
        f"of {n_tol}): the paper's value lies in our range over {seeds} root seeds widened by the tolerance, a "
        f"weaker statement. *Direction holds* ({v.get('direction_holds', 0)} of {n_dir}): the claim's sign, order "
        f"or ranking is true for our reported seed; a claim that is only a number has no direction rule. "
        f"Every claim is in {{doc}}`the reproduction table <{_doc_rel(results_doc, docdir)}>`.",
        "",
        "| claim | paper | ours | seed band | reproduced | consistent with seeds | direction holds |",
        "|---|---|---|---|---|---|---|",
    ]
    for cid in headline:
        if cid not in rows:
            continue
        s, u = rows[cid]["shown"], rows[cid].get("unit", "")
        lines.append(f"| {rows[cid]['quantity']} ({u}) | {s.get('paper')} | {s.get('ours')} | {s.get('seed band')} "
                     f"| {s.get(REPRODUCED)} | {s.get(CONSISTENT)} | {s.get(DIRECTION)} |")
    fails = failing_claims(facts)
    if fails["direction"]:
        lines += ["", f"**Claims whose direction fails ({len(fails['direction'])})**, with what we measured:", ""]
        lines += [f"* {t}" for t in fails["direction"]]
    if fails["reproduced"]:
        lines += ["", f"<details class=\"hg-details\"><summary><strong>Not reproduced by our reported seed "
                      f"({len(fails['reproduced'])})</strong>: which end fails, and by how much</summary>", ""]
        lines += [f"* {t}" for t in fails["reproduced"]]
        lines += ["", "</details>"]
    summary_dir = facts.get("summary_dir")
    if summary_dir and Path(summary_dir).is_dir():
        sj, tab = Path(summary_dir) / "summary.json", Path(summary_dir) / "reproduction_table.csv"
        lines += ["", f"Data behind this box: {{download}}`summary.json <{_rel(sj, docdir)}>` (every number and "
                  f"verdict) and {{download}}`reproduction_table.csv <{_rel(tab, docdir)}>` (one row per claim), "
                  f"from the `{facts.get('scenario')}` study, seed {facts.get('seed')}."]
    return "\n".join(lines) + "\n"


def _doc_rel(doc: str, docdir: Path) -> str:
    """A ``{doc}`` target for ``doc`` (relative to the book root) from a page in ``docdir``: absolute form."""
    return "/" + doc.lstrip("/")


def paper_vs_ours(summary_stage: Mapping[str, Any], ids: Sequence[str]):
    """The "paper vs ours" table of a figure page: the given claims of the study's verdict, as text.

    Parameters
    ----------
    summary_stage : mapping
        ``handgrasp.study.load_stage("summary", P)`` (``{"summary": ..., "table": DataFrame}``).
    ids : sequence of str
        Claim ids (``data/paper_claims.csv``), in the order to show.

    Returns
    -------
    DataFrame
        Columns claim, paper, ours, seed band, tolerance, reproduced, consistent with seed variation,
        direction holds (display strings of :func:`handgrasp.summary.format_table`; the unit is in
        the claim's name).

    Raises
    ------
    KeyError
        An id that is not a claim of the verdict.
    """
    import pandas as pd

    from ..summary import format_table

    table = summary_stage["table"]
    n_seeds = (summary_stage["summary"].get("verdict") or {}).get("seeds")
    shown = format_table(table, n_seeds)
    shown.insert(0, "id", list(table["id"]))
    known = set(shown["id"])
    missing = [i for i in ids if i not in known]
    if missing:
        raise KeyError(f"no claim {missing[0]!r} in the study's verdict (known: {', '.join(sorted(known))})")
    rows = shown.set_index("id").loc[list(ids)].reset_index(drop=True)
    rows = rows.rename(columns={"quantity": "claim"})
    return pd.DataFrame(rows[["claim", "paper", "ours", "seed band", "tolerance", REPRODUCED, CONSISTENT, DIRECTION]])


def verdict_counts(summary_stage: Mapping[str, Any], ids: Sequence[str] | None = None) -> dict[str, int]:
    """The three verdicts' counts over ``ids`` (default: every claim).

    Returns
    -------
    dict
        ``claims``, ``with_tolerance``, ``reproduced``, ``consistent``, ``with_direction``,
        ``direction_holds``.
    """
    claims = (summary_stage["summary"].get("verdict") or {}).get("claims", [])
    chosen = [c for c in claims if ids is None or c["id"] in set(ids)]
    tol = [c for c in chosen if c.get("reproduced") is not None]
    directed = [c for c in chosen if c.get("direction") is not None]
    return {"claims": len(chosen), "with_tolerance": len(tol), "reproduced": sum(bool(c["reproduced"]) for c in tol),
            "consistent": sum(bool(c["consistent"]) for c in tol), "with_direction": len(directed),
            "direction_holds": sum(bool(c["direction"]) for c in directed)}


# ------------------------------------------------------------------------------------------ badges

def _esc(text: Any) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;"))


def badges_html(facts: Mapping[str, Any], *, root_rel: str = "") -> str:
    """HTML of the badge row: commit, build date, scenario, the label and three counts, test status.

    The tests badge is shown only when ``_static/hg-test-status.js`` holds a result (passed or failed)
    of a test run of this build; otherwise it stays hidden.

    ``root_rel`` is the relative path from the page to the book's root (``""`` on the first page).
    """
    v = facts.get("verdict", {})
    commit = str(facts.get("commit", "unknown"))[:7]
    dirty = " (uncommitted changes)" if facts.get("dirty") else ""
    built = str(facts.get("built", ""))
    try:
        when = _dt.datetime.fromisoformat(built).strftime("%Y-%m-%d %H:%M UTC")
    except ValueError:
        when = built
    n, n_dir = v.get("with_tolerance", 0), v.get("with_direction", 0)
    k, c, d = v.get("reproduced", 0), v.get("consistent", 0), v.get("direction_holds", 0)
    lab = v.get("label", "?")
    scen = facts.get("scenario", "?")
    extra = f", -p {', '.join(f'{a}={b}' for a, b in facts.get('overrides', {}).items())}" if facts.get(
        "overrides") else ""
    badges = [
        ("commit", f"{commit}{dirty}", "hg-info" if not facts.get("dirty") else "hg-warn"),
        ("built", when, "hg-info"),
        ("scenario", f"{scen}{extra}", "hg-info" if scen == "paper" and not extra else "hg-warn"),
        ("verdict", f"{lab} {LABEL_WORDS.get(lab, '')}", "hg-ok" if lab == "[Re]" else "hg-warn"),
        ("reproduced", f"{k}/{n} claims", "hg-ok" if n and k == n else "hg-warn"),
        ("consistent with seed variation", f"{c}/{n} claims", "hg-ok" if n and c == n else "hg-warn"),
        ("direction holds", f"{d}/{n_dir} claims", "hg-ok" if d == n_dir else "hg-warn"),
    ]
    spans = "".join(f'<span class="hg-badge {cls}"><span class="hg-badge-key">{_esc(key)}</span>'
                    f'<span class="hg-badge-value">{_esc(val)}</span></span>' for key, val, cls in badges)
    # hidden until the status script confirms a test run of this very build: a badge that only says
    # "not run yet" tells a reader nothing, so without a result it is absent
    tests = (f'<span class="hg-badge hg-unknown" id="hg-badge-tests" data-build="{_esc(build_id(facts))}" hidden>'
             '<span class="hg-badge-key">tests</span><span class="hg-badge-value"></span></span>')
    return (f'<div class="hg-badges" role="list" aria-label="reproduction status of this build">{spans}{tests}</div>'
            f'<script src="{root_rel}{TEST_STATUS_JS}"></script>')


def test_status_js(status: Mapping[str, Any]) -> str:
    """The script that fills the tests badge when its build matches ``status["build"]``."""
    data = json.dumps(dict(status), sort_keys=True)
    return ("// Written by the build (not tested yet) and by the test run (its result for this build).\n"
            f"window.HG_TEST_STATUS = {data};\n"
            "(function () {\n"
            "  var s = window.HG_TEST_STATUS, el = document.getElementById('hg-badge-tests');\n"
            "  if (!el || !s || el.getAttribute('data-build') !== s.build) return;\n"
            "  if (s.state !== 'passed' && s.state !== 'failed') return;\n"
            "  var v = el.querySelector('.hg-badge-value');\n"
            "  if (v && s.text) v.textContent = s.text;\n"
            "  el.hidden = false;\n"
            "  if (s.title) el.title = s.title;\n"
            "  el.className = 'hg-badge ' + (s.state === 'passed' ? 'hg-ok' : s.state === 'failed' ? 'hg-bad' : "
            "'hg-unknown');\n"
            "})();\n")


def read_build_info(html_dir: str | os.PathLike) -> dict[str, Any]:
    """``_static/hg-build.json`` of a built book (``{}`` when it has none)."""
    p = Path(html_dir) / BUILD_JSON
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return {}


def write_test_status(html_dir: str | os.PathLike, status: Mapping[str, Any]) -> Path:
    """Write ``_static/hg-test-status.js`` of a built book (atomically) and return its path."""
    p = Path(html_dir) / TEST_STATUS_JS
    p.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(p, test_status_js(status))
    return p


# ------------------------------------------------------------------------------------------ commands

def commands_markdown(order: Sequence[str] | None = None) -> str:
    """MyST list: for every notebook page, the exact command that reruns it and the parameters it reads.

    The example value after ``-p`` is the paper's (``params/paper.yaml``); put your own in its place.
    """
    from .. import config
    from .runner import toc_notebooks

    names = list(order or toc_notebooks())
    lines = []
    for name in names:
        keys = config.NOTEBOOKS.get(name, ())
        p = EXAMPLE_PARAMETER.get(name)
        if p not in keys:
            p = next((k for k in keys if not isinstance(config.PAPER[k], (list, dict))), None)
        cmd = f"{CLI} build --only {name}"
        if p is not None:
            value = config.PAPER[p]
            text = value if isinstance(value, str) else json.dumps(value)
            cmd += f" -p {p} {text}"
        if len(keys) > 8:
            shown = f"{len(keys)} study parameters (`handgrasp params` lists them)"
        else:
            shown = ", ".join(f"`{k}`" for k in keys) or "the scenario only"
        lines.append(f"* {{doc}}`/figures/{name}`: `{cmd}` (reads {shown})")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------ rerun box

#: The command as the installation page writes it: from the repository's root, the venv not activated.
CLI = ".venv/bin/handgrasp"


#: Per figure page, experiments worth trying whose result the book already computed:
#: ``(what to change, the command, the result as a template of glued values, the page that glued them)``;
#: a ``{name}`` the page did not glue is the parameter's value in ``params/paper.yaml``.
EXPERIMENTS: dict[str, list[tuple[str, str, str, str]]] = {
    "fig1_human_hand": [
        ("the friction pyramid around the cone instead of inside it", f"{CLI} human --cone circumscribed",
         "the human grasp quality becomes {gq8c:.2f} N (inscribed: {gq8i:.2f} N)", "human_sensitivity")],
    "human_sensitivity": [
        ("the cadaveric force vectors drawn within their standard errors", f"{CLI} build --only what_remains",
         "95 % of the non-degenerate draws give {sd_lo:.1f}–{sd_hi:.1f} N", "what_remains")],
    "fig2_posture": [
        ("every flexion angle of the robot moved (gap G1)", f"{CLI} build --only assumptions",
         "the intuitive 2N design scores {int_span} over the postures", "assumptions")],
    "fig3_procedure": [
        ("the paper-literal SVD test of a positive null vector, in the assumptions page's small Monte Carlo",
         f"{CLI} build --only assumptions",
         "with {n_small} designs per class, its median moves from {mc_lp:.2f} N (LP test) to {mc_svd:.2f} N",
         "assumptions")],
    "admissibility": [
        ("the paper-literal SVD test of a positive null vector, in the assumptions page's small Monte Carlo",
         f"{CLI} build --only assumptions",
         "with {n_small} designs per class, its median moves from {mc_lp:.2f} N (LP test) to {mc_svd:.2f} N",
         "assumptions")],
    "fig6a_monte_carlo": [
        ("one or every flexion angle moved by the posture step (gap G1)",
         f"{CLI} build --only assumptions",
         "the small Monte Carlo median moves by {post_lo_pct:+.1f} to {post_hi_pct:+.1f} %", "assumptions")],
    "fig6_optimised": [
        ("{it_long} tension iterations instead of the protocol's {it_paper}",
         f"{CLI} build -p n_iter_tensions {{it_long}}",
         "the best step-2 design reaches {gq600_max:.2f} N instead of {gq150_max:.2f} N", "what_remains"),
        ("the contact at 3/4 of the distal link",
         f"{CLI} build -p index_contact_position 0.75 -p thumb_contact_position 0.75",
         "the best step-2 design reaches {contact_34_max:.2f} N", "what_remains")],
    "fig8_convergence": [
        ("the smaller step-2 steps of the authors' 2014 follow-up",
         f"{CLI} build -p sigma_tensions {{diagnostic_sigma_tensions}}",
         "the best design reaches {gqsmall_max:.2f} N (median {gqsmall_med:.2f} N)", "what_remains")],
    "fig9_best_designs": [
        ("{it_long} tension iterations instead of the protocol's {it_paper}",
         f"{CLI} build -p n_iter_tensions {{it_long}}",
         "the best design reaches {gq600_max:.2f} N instead of {gq150_max:.2f} N", "what_remains"),
        ("the paper's own Fig. 9 designs, as read from the figure", f"{CLI} evaluate designs/fig9_result1.yaml",
         "they score {fig9_result1_gq:.2f} N (Result #1) and {fig9_result2_gq:.2f} N (Result #2) here",
         "evaluate_design")],
    "results_table": [
        ("the earlier reading of the unprinted templates", f"{CLI} build -p terminations spread",
         "the optimised designs span {b_s2min:.2f}–{b_s2max:.2f} N (default reading: {a_s2min:.2f}–{a_s2max:.2f} N)",
         "what_remains")],
}


def _fill(template: str, notebook: str, fallback: Mapping[str, Any]) -> str | None:
    """``template`` with the values ``notebook`` glued (else ``fallback``'s); None when one is missing."""
    import string

    values = {}
    known = set(fallback)  # a Scenario raises on an unknown key, so look before reading
    for _, key, _, _ in string.Formatter().parse(template):
        if key:
            v = glued(notebook, key)
            v = (fallback[key] if key in known else None) if v is None else v
            if not isinstance(v, (int, float, str)) or isinstance(v, bool):
                return None
            values[key] = v
    return template.format(**values)


def rerun_box(name: str, times_path: str | os.PathLike | None = None) -> dict[str, Any]:
    """What the "Rerun this figure" box of one figure page says.

    Returns
    -------
    dict
        ``command`` (exact), ``seconds`` and ``scenario`` of this page's last run in the build's own
        timings (``book/figures/build_times.json``; None when absent) and ``experiments``: a list of
        ``(what, command, result)`` whose results were computed elsewhere in the book (an
        experiment whose result is missing is left out).
    """
    p = Path(times_path or BOOK_DIR / "figures" / "build_times.json")
    try:
        times = json.loads(p.read_text())
    except (OSError, ValueError):
        times = {}
    rec = (times.get("notebooks") or {}).get(name) or {}
    from .. import config

    experiments = []
    for what, cmd, template, source in EXPERIMENTS.get(name, []):
        filled = [_fill(t, source, config.PAPER) for t in (what, cmd, template)]
        if None not in filled:
            experiments.append(tuple(filled))
    return {"command": f"{CLI} build --only {name}", "seconds": rec.get("seconds"),
            "scenario": times.get("scenario"), "experiments": experiments}
