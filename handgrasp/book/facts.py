"""What the book says about itself, read from files: the verdict box, the badge row, the rerun commands.

``handgrasp build`` writes ``book/figures/book_facts.json`` after the notebooks have run and before
the HTML is built (:func:`write_facts`): the commit and dirty flag, the build time, the scenario
and the verdict of the study's ``summary`` stage (``summary.json``). The book's Sphinx extension
(``book/_ext/handgrasp_book.py``) renders from that file only:

* the **verdict box** at the top of the introduction and of the results chapter
  (:func:`verdict_markdown`): our headline numbers beside the paper's, "k of n claims within
  tolerance, m hold qualitatively", and each failing claim with the measured reason;
* the **badge row** on the first page (:func:`badges_html`): commit, build date, k/n within
  tolerance and the test status of this build;
* the **rerun commands** of the own-parameters page (:func:`commands_markdown`);
* single claim values in prose, ``{claim}`best_design_1:paper```  (:func:`claim_text`).

The test status cannot be known when the book is built (the tests run on the built book), so the
badge reads it from ``_static/hg-test-status.js``: the build writes it as "not tested yet" and the
test run overwrites it for the build it tested (:func:`write_test_status`).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..paths import BOOK_DIR
from ..provenance import git_state
from ..storage import atomic_write_text
from ..version import __version__

__all__ = ["FACTS_FILE", "HEADLINE_CLAIMS", "collect", "write_facts", "read_facts", "build_id", "claim_rows",
           "claim_text", "failing_claims", "verdict_markdown", "badges_html", "commands_markdown",
           "TEST_STATUS_JS", "BUILD_JSON", "test_status_js", "write_test_status", "read_build_info",
           "EXAMPLE_PARAMETER", "paper_vs_ours", "verdict_counts"]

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
    """The text of ``"<claim id>:<field>"``: ``paper``, ``ours``, ``band``, ``within``, ``holds``, ``quantity``.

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
              "within": shown.get("within tolerance"), "holds": shown.get("holds"),
              "quantity": rows[cid].get("quantity"), "tolerance": shown.get("tolerance")}
    if field not in fields:
        raise KeyError(f"claim field {field!r}: expected one of {', '.join(fields)}")
    text = str(fields[field])
    if field in ("paper", "ours", "band") and unit and text not in ("–", ""):
        text = f"{text} {unit}" if unit != "%" else f"{text} %"
    return text


def _unit(unit: Any) -> str:
    """A unit as prose shows it after a number (forces and percentages; counts and ratios bare)."""
    return str(unit) if unit in ("N", "%", "N³", "mm") else ""


def _deviation(c: Mapping[str, Any]) -> str:
    """How far our value is from the paper's, in the claim's tolerance units."""
    paper, ours, unit = c.get("paper"), c.get("ours"), _unit(c.get("unit", ""))
    tol = str(c.get("tolerance", ""))
    pairs = list(zip(paper, ours)) if isinstance(paper, list) else [(paper, ours)]
    parts = []
    for p, o in pairs:
        if not (_finite(p) and _finite(o)):
            continue
        if tol.startswith("rel") and p != 0:
            parts.append(f"{100 * (o / p - 1):+.0f} %")
        else:
            parts.append(f"{o - p:+.3g} {'points' if unit == '%' else unit}".rstrip())
    return " / ".join(parts)


def _with_unit(text: Any, unit: str) -> str:
    return f"{text} {unit}" if unit else str(text)


def failing_claims(facts: Mapping[str, Any]) -> dict[str, list[str]]:
    """Markdown lines for the claims that are outside tolerance and those that fail qualitatively."""
    out: dict[str, list[str]] = {"tolerance": [], "qualitative": []}
    n_seeds = facts.get("verdict", {}).get("seeds") or 1
    for c in claim_rows(facts).values():
        s = c["shown"]
        u = _unit(c.get("unit", ""))
        paper, ours = _with_unit(s.get("paper"), u), _with_unit(s.get("ours"), u)
        if c.get("within_tolerance") is False:
            tol = "an exact match" if s.get("tolerance") == "exact" else f"a tolerance of {s.get('tolerance')}"
            out["tolerance"].append(f"{c['quantity']}: paper {paper}, ours {ours} (seed band {s.get('seed band')}), "
                                    f"{_deviation(c)} against {tol}")
        if not c.get("holds"):
            k = round(float(c.get("holds_fraction") or 0.0) * n_seeds)
            out["qualitative"].append(f"{c['quantity']}: the rule *{c.get('rule')}* fails for ours ({ours}); "
                                      f"it holds for {k} of {n_seeds} root seeds")
    return out


def _rel(target: str | os.PathLike, docdir: Path) -> str:
    return os.path.relpath(Path(target).resolve(), docdir.resolve()).replace(os.sep, "/")


def verdict_markdown(facts: Mapping[str, Any], *, docdir: Path = BOOK_DIR, results_doc: str = "figures/results_table",
                     headline: Sequence[str] = HEADLINE_CLAIMS) -> str:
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
    """
    v = facts.get("verdict", {})
    rows = claim_rows(facts)
    n, n_tol = v.get("claims_total", 0), v.get("with_tolerance", 0)
    k, m = v.get("within_tolerance", 0), v.get("qualitative_holds", 0)
    seeds = v.get("seeds", 1)
    lines = [
        f"**{k} of {n_tol} claims are within tolerance** of the paper's values, and **{m} of {n} hold "
        f"qualitatively** ({n - n_tol} claims have no numeric tolerance). \"Within tolerance\" means the "
        f"paper's value lies within the claim's tolerance of our range over {seeds} root seeds; \"holds\" "
        "applies the claim's stated rule to our main seed. Both rules were fixed before any number was "
        f"computed; every claim is in {{doc}}`the reproduction table <{_doc_rel(results_doc, docdir)}>`.",
        "",
        "| claim | paper | ours | seed band | within tolerance | holds |",
        "|---|---|---|---|---|---|",
    ]
    for cid in headline:
        if cid not in rows:
            continue
        s, u = rows[cid]["shown"], rows[cid].get("unit", "")
        lines.append(f"| {rows[cid]['quantity']} ({u}) | {s.get('paper')} | {s.get('ours')} | {s.get('seed band')} "
                     f"| {s.get('within tolerance')} | {s.get('holds')} |")
    fails = failing_claims(facts)
    if fails["qualitative"]:
        lines += ["", f"**Claims that do not hold ({len(fails['qualitative'])})**, with what we measured:", ""]
        lines += [f"* {t}" for t in fails["qualitative"]]
    if fails["tolerance"]:
        lines += ["", f"<details class=\"hg-details\"><summary><strong>Outside tolerance "
                      f"({len(fails['tolerance'])})</strong>: ours against the paper's, with the deviation"
                      "</summary>", ""]
        lines += [f"* {t}" for t in fails["tolerance"]]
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
        Columns claim, paper, ours, seed band, tolerance, within tolerance, holds (display strings of
        :func:`handgrasp.summary.format_table`; the unit is in the claim's name).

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
    return pd.DataFrame(rows[["claim", "paper", "ours", "seed band", "tolerance", "within tolerance", "holds"]])


def verdict_counts(summary_stage: Mapping[str, Any], ids: Sequence[str] | None = None) -> dict[str, int]:
    """``{"claims", "with_tolerance", "within_tolerance", "holds"}`` over ``ids`` (default: every claim)."""
    claims = (summary_stage["summary"].get("verdict") or {}).get("claims", [])
    chosen = [c for c in claims if ids is None or c["id"] in set(ids)]
    tol = [c for c in chosen if c.get("within_tolerance") is not None]
    return {"claims": len(chosen), "with_tolerance": len(tol), "within_tolerance": sum(bool(c["within_tolerance"])
                                                                                       for c in tol),
            "holds": sum(bool(c.get("holds")) for c in chosen)}


# ------------------------------------------------------------------------------------------ badges

def _esc(text: Any) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;"))


def badges_html(facts: Mapping[str, Any], *, root_rel: str = "") -> str:
    """HTML of the badge row: commit, build date, k/n within tolerance, test status (filled by a script).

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
    k, n = v.get("within_tolerance", 0), v.get("with_tolerance", 0)
    m, total = v.get("qualitative_holds", 0), v.get("claims_total", 0)
    tol_class = "hg-ok" if n and k == n else "hg-warn"
    scen = facts.get("scenario", "?")
    extra = f", -p {', '.join(f'{a}={b}' for a, b in facts.get('overrides', {}).items())}" if facts.get(
        "overrides") else ""
    badges = [
        ("commit", f"{commit}{dirty}", "hg-info" if not facts.get("dirty") else "hg-warn"),
        ("built", when, "hg-info"),
        ("scenario", f"{scen}{extra}", "hg-info" if scen == "paper" and not extra else "hg-warn"),
        ("within tolerance", f"{k}/{n} claims", tol_class),
        ("hold qualitatively", f"{m}/{total} claims", "hg-ok" if m == total else "hg-warn"),
    ]
    spans = "".join(f'<span class="hg-badge {cls}"><span class="hg-badge-key">{_esc(key)}</span>'
                    f'<span class="hg-badge-value">{_esc(val)}</span></span>' for key, val, cls in badges)
    tests = (f'<span class="hg-badge hg-unknown" id="hg-badge-tests" data-build="{_esc(build_id(facts))}">'
             '<span class="hg-badge-key">tests</span><span class="hg-badge-value">not run on this build yet'
             '</span></span>')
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
            "  var v = el.querySelector('.hg-badge-value');\n"
            "  if (v && s.text) v.textContent = s.text;\n"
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
        cmd = f"handgrasp build --only {name}"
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
