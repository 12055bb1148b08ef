"""The book's own Sphinx extension: verdict box, badges, rerun commands, alt texts, offline 3-D views.

Everything it shows is read from files at build time, never typed into a page:

* ``{verdict-box}`` (directive): the one-line label, the answer in one sentence, the summary figure,
  the largest measured causes, the design search's result, the three verdicts' counts, the
  headline claims beside the paper's, the failing claims with the part of the rule that failed,
  and the data behind them as downloads; from ``book/figures/book_facts.json``, which
  ``handgrasp build`` writes from the study's ``summary.json`` (:mod:`handgrasp.book.facts`);
* ``{badge-row}`` (directive): commit, build date, scenario, the label and the three counts, and the
  test status of this build (shown only once ``_static/hg-test-status.js``, which the test run
  rewrites, holds its result);
* ``{rerun-commands}`` (directive): the exact ``handgrasp build --only … -p …`` command of every page;
* ``{verdict-rule}`` (directive): the rule choosing the one-line verdict, from ``handgrasp.summary``;
* ``{setup-command}`` (directive): the README's one-command setup (the installation page);
* ``{claim}`id:field``` (role): one value of the verdict in prose (``paper``, ``ours``, ``band``, …);
* figure alt texts: ``handgrasp.plotting.show_figure`` stores a description in each PNG output's
  metadata; it replaces myst-nb's default alt text (the image's file name);
* interactive 3-D views: pages that contain one (``class="hg-plotly"``) load plotly.js from the
  book's own ``_static/plotly/`` (one copy, from the locked ``plotly`` package), nothing from a CDN;
* every figure page ends with "Rerun this figure" (the command, its measured time, experiments
  whose result the book computed) and with its notebook as downloads (source and executed copy);
* figures enlarge on click (``_static/hg-enlarge.js``); a table too wide for its column, even with
  wrapped cells, is shown as one card per row (``_static/hg-tables.js``), so no column hides;
* ``.nojekyll`` in the built site, so GitHub Pages serves the ``_static`` folders.
"""

from __future__ import annotations

import base64
import hashlib
import json
import shutil
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx import addnodes
from sphinx.util.docutils import SphinxDirective, SphinxRole

from handgrasp.book import facts as hfacts

STATIC = Path(__file__).resolve().parent / "static"
PLOTLY_JS = "plotly/plotly.min.js"
PLOTLY_MARKER = 'class="hg-plotly"'


def _facts(env):
    env.note_dependency(str(hfacts.FACTS_FILE))
    return hfacts.read_facts()


def _root_rel(docname: str) -> str:
    return "../" * docname.count("/")


class _FactsDirective(SphinxDirective):
    has_content = False
    optional_arguments = 0

    def facts(self):
        try:
            return _facts(self.env)
        except FileNotFoundError as exc:
            raise self.error(str(exc)) from None

    def parse_markdown(self, text: str, into: nodes.Element) -> nodes.Element:
        self.state.nested_parse(StringList(text.splitlines(), source=str(hfacts.FACTS_FILE)), self.content_offset,
                                into)
        return into


class VerdictBox(_FactsDirective):
    """The verdict box (see the module docstring)."""

    def run(self):
        f = self.facts()
        box = nodes.admonition(classes=["hg-verdict"])
        box += nodes.title(text=hfacts.verdict_title(f))
        docdir = Path(self.env.doc2path(self.env.docname)).parent
        return [self.parse_markdown(hfacts.verdict_markdown(f, docdir=docdir), box)]


class BadgeRow(_FactsDirective):
    """The badge row of the first page."""

    def run(self):
        f = self.facts()
        html = hfacts.badges_html(f, root_rel=_root_rel(self.env.docname))
        return [nodes.raw("", html, format="html")]


class VerdictRule(SphinxDirective):
    """The rule choosing the one-line verdict, as :mod:`handgrasp.summary` applies it (never retyped)."""

    has_content = False

    def run(self):
        from handgrasp import summary

        para = nodes.paragraph(classes=["hg-verdict-rule"])
        para += nodes.strong(text="The rule: ")
        para += nodes.Text(summary.LABEL_RULE + ".")
        return [para]


README = Path(__file__).resolve().parents[2] / "README.md"


def setup_command(readme: Path = README) -> str:
    """The one-command setup of the README (the first ``bash`` block under "## Set up")."""
    import re

    text = readme.read_text(encoding="utf-8")
    m = re.search(r"^## Set up[^\n]*\n(.*?)^```bash\n(.*?)^```", text, re.S | re.M)
    if not m:
        raise ValueError(f"{readme}: no ```bash block under '## Set up'; the installation page shows that command")
    return m.group(2).strip()


class SetupCommand(SphinxDirective):
    """The README's setup command as a code block (the installation page)."""

    has_content = False

    def run(self):
        self.env.note_dependency(str(README))
        try:
            cmd = setup_command()
        except (OSError, ValueError) as exc:
            raise self.error(str(exc)) from None
        block = nodes.literal_block(cmd, cmd, language="bash")
        return [block]


class RerunCommands(SphinxDirective):
    """Table of the exact rerun command of every notebook page."""

    has_content = False

    def run(self):
        container = nodes.container(classes=["hg-commands"])
        self.state.nested_parse(StringList(hfacts.commands_markdown().splitlines()), self.content_offset, container)
        return [container]


class ClaimRole(SphinxRole):
    """``{claim}`best_design_1:paper``` → the paper's value of that claim, with its unit."""

    def run(self):
        try:
            text = hfacts.claim_text(_facts(self.env), self.text)
        except (FileNotFoundError, KeyError) as exc:
            msg = self.inliner.reporter.error(f"{{claim}}`{self.text}`: {exc}", line=self.lineno)
            return [self.inliner.problematic(self.rawtext, self.rawtext, msg)], [msg]
        return [nodes.inline(text=text, classes=["hg-claim"])], []


def _alt_texts(app, doctree) -> None:
    """Replace myst-nb's file-name alt text by the description stored in the PNG output's metadata."""
    src = Path(app.env.doc2path(app.env.docname))
    if src.suffix != ".ipynb" or not src.is_file():
        return
    alts: dict[str, str] = {}
    legends: dict[str, int] = {}
    for cell in json.loads(src.read_text(encoding="utf-8")).get("cells", []):
        for out in cell.get("outputs", []) or []:
            data, meta = out.get("data") or {}, out.get("metadata") or {}
            png_meta = meta.get("image/png") or {}
            alt = png_meta.get("alt")
            if not alt or "image/png" not in data:
                continue
            b64 = data["image/png"]
            raw = base64.b64decode("".join(b64) if isinstance(b64, list) else b64)
            key = hashlib.sha256(raw).hexdigest()
            alts[key] = str(alt)
            if png_meta.get("legend_pt") and png_meta.get("width_in"):
                legends[key] = round(100 * float(png_meta["legend_pt"]) / float(png_meta["width_in"]))
    for img in doctree.findall(nodes.image):
        key = Path(str(img.get("uri", ""))).stem
        if key in alts:
            img["alt"] = alts[key]
        if key in legends:  # legend points per inch of figure width, for the browser's legibility check
            img["classes"] = [*img.get("classes", []), f"hg-legend-ptin-{legends[key]}"]


NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


def _download(docname: str, target: str, text: str) -> addnodes.download_reference:
    ref = addnodes.download_reference("", "", reftarget=target, refdoc=docname, refdomain="", reftype="download",
                                      refexplicit=True, refwarn=False)
    ref += nodes.literal(text, text)
    return ref


def _notebook_downloads(app, doctree) -> None:
    """End every notebook page with its notebook as downloads: the source and the executed copy.

    Runs before Sphinx's download collector (priority 400 < 500), which then copies both files into
    ``_downloads/``; a missing notebook is a build warning (an error with ``-W``).
    """
    docname = app.env.docname
    src = Path(app.env.doc2path(docname))
    if src.suffix != ".ipynb":
        return
    source_nb = NOTEBOOKS / src.name
    section = nodes.section(ids=["this-page-s-notebook"], names=["this page's notebook"], classes=["hg-notebook"])
    section += nodes.title(text="This page's notebook")
    para = nodes.paragraph()
    para += nodes.Text("Download ")
    if source_nb.is_file():
        para += _download(docname, _rel_posix(source_nb, src.parent), f"notebooks/{src.name}")
        para += nodes.Text(" (the source: rerun it with papermill, or into the book with ")
        para += nodes.literal(text=f"{hfacts.CLI} build --only {src.stem}")
        para += nodes.Text(") or ")
    para += _download(docname, src.name, f"the executed copy ({src.name})")
    para += nodes.Text(", with every output shown on this page.")
    section += para
    top = next(iter(doctree.findall(nodes.section)), None)  # the page's title section: an h2 at its end
    (top if top is not None else doctree).append(section)


#: Cells that serve the build and the tests, not the reader: the notebook's own parameter cell (papermill
#: shows the values actually used in its injected cell right after it) and the pinned key numbers.
PLUMBING_TAGS = ("parameters", "nbval-check-output")


def _hide_plumbing(app, doctree) -> None:
    """Drop the parameter and key-numbers cells from the page (they stay in the notebook).

    The notebooks also tag them ``remove-cell``; this covers a notebook that does not (yet).
    """
    for node in list(doctree.findall(nodes.container)):
        if any(f"tag_{t}" in node.get("classes", []) for t in PLUMBING_TAGS) and node.parent is not None:
            node.parent.remove(node)


def _rerun_box(app, doctree) -> None:
    """End every figure page with "Rerun this figure": the command, its measured time, experiments.

    The time is this page's own in the build's timings (``book/figures/build_times.json``); each
    experiment's result was computed elsewhere in the book (:data:`handgrasp.book.facts.EXPERIMENTS`).
    Runs before the notebook downloads (priority 390 < 400), so those stay the page's last section.
    """
    src = Path(app.env.doc2path(app.env.docname))
    if src.suffix != ".ipynb":
        return
    app.env.note_dependency(str(src.parent / "build_times.json"))
    box = hfacts.rerun_box(src.stem)
    section = nodes.section(ids=["rerun-this-figure"], names=["rerun this figure"], classes=["hg-rerun"])
    section += nodes.title(text="Rerun this figure")
    para = nodes.paragraph()
    para += nodes.Text("From the repository's root, after the installation: ")
    para += nodes.literal(text=box["command"])
    if box["seconds"] is not None:
        scen = box["scenario"] or "this"
        para += nodes.Text(f" (this page took {box['seconds']:.0f} s in this build, scenario {scen}, with the "
                           "study already computed).")
    else:
        para += nodes.Text(".")
    section += para
    if box["experiments"]:
        section += nodes.paragraph(text="Worth trying, with the result this book already computed:")
        items = nodes.bullet_list()
        for what, cmd, result in box["experiments"]:
            p = nodes.paragraph()
            p += nodes.Text(f"{what}: ")
            p += nodes.literal(text=cmd)
            p += nodes.Text(f"; {result}.")
            items += nodes.list_item("", p)
        section += items
    top = next(iter(doctree.findall(nodes.section)), None)
    (top if top is not None else doctree).append(section)


def _rel_posix(target: Path, start: Path) -> str:
    import os

    return os.path.relpath(target, start).replace(os.sep, "/")


def _page_assets(app, pagename, templatename, context, doctree) -> None:
    if PLOTLY_MARKER in str(context.get("body", "")):
        app.add_js_file(PLOTLY_JS, priority=200)


def _plotly_source() -> Path:
    import plotly

    js = Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"
    if not js.is_file():
        raise FileNotFoundError(f"plotly.min.js not found in {js.parent}; is plotly installed from the lock?")
    return js


def _finish(app, exception) -> None:
    if exception is not None or app.builder.format != "html":
        return
    out = Path(app.outdir)
    (out / ".nojekyll").write_text("")
    target = out / "_static" / PLOTLY_JS
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(_plotly_source(), target)
    try:
        f = hfacts.read_facts()
    except FileNotFoundError:
        return
    v = f.get("verdict", {})
    info = {"build": hfacts.build_id(f), "built": f.get("built"), "commit": f.get("commit"), "dirty": f.get("dirty"),
            "scenario": f.get("scenario"), "overrides": f.get("overrides", {}),
            "label": v.get("label"), "reproduced": v.get("reproduced"), "consistent": v.get("consistent"),
            "with_tolerance": v.get("with_tolerance"), "direction_holds": v.get("direction_holds"),
            "with_direction": v.get("with_direction"), "claims_total": v.get("claims_total"),
            "version": f.get("version")}
    (out / hfacts.BUILD_JSON).write_text(json.dumps(info, indent=1, sort_keys=True) + "\n")
    # "untested" leaves the tests badge hidden: it appears only with a result of this build's test run
    hfacts.write_test_status(out, {"build": info["build"], "state": "untested", "text": "",
                                   "title": "run `pytest` after `handgrasp build`; it records its result here"})


def _static_path(app, config) -> None:
    config.html_static_path.append(str(STATIC))


def setup(app):
    app.connect("config-inited", _static_path)
    app.add_css_file("handgrasp.css")
    app.add_directive("verdict-box", VerdictBox)
    app.add_directive("badge-row", BadgeRow)
    app.add_directive("rerun-commands", RerunCommands)
    app.add_directive("verdict-rule", VerdictRule)
    app.add_directive("setup-command", SetupCommand)
    app.add_role("claim", ClaimRole())
    app.connect("doctree-read", _alt_texts)
    app.connect("doctree-read", _hide_plumbing)
    app.connect("doctree-read", _rerun_box, priority=390)
    app.connect("doctree-read", _notebook_downloads, priority=400)
    app.add_js_file("hg-enlarge.js")
    app.add_js_file("hg-tables.js")
    app.connect("html-page-context", _page_assets)
    app.connect("build-finished", _finish)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
