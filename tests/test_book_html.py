"""The built book (book/_build/html) is complete and fully offline.

Needs ``handgrasp build`` first; without a built book these tests FAIL (never skip),
because a green run without a book would prove nothing.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml

from handgrasp.paths import BOOK_DIR, NOTEBOOKS_DIR

pytestmark = pytest.mark.book

#: Tags whose URL attributes the browser fetches by itself.
FETCHING_TAGS = {"script", "link", "img", "iframe", "source", "video", "audio", "embed", "object", "track", "input"}
URL_ATTRS = {"src", "href", "srcset", "data", "poster"}
REMOTE = re.compile(r"^\s*(?:[a-zA-Z][a-zA-Z0-9+.-]*:)?//", re.I)  # http://, https://, //host, ftp://, ...
CSS_COMMENT = re.compile(r"/\*.*?\*/", re.S)
CSS_URL = re.compile(r"""url\(\s*(['"]?)([^'")]+)\1\s*\)|@import\s+(?:url\()?\s*['"]?([^'");\s]+)""", re.I)


def css_remote_refs(css: str) -> list[str]:
    """Remote ``url(...)`` / ``@import`` targets in CSS text (comments ignored)."""
    css = CSS_COMMENT.sub("", css)
    refs = [m.group(2) or m.group(3) for m in CSS_URL.finditer(css)]
    return [r for r in refs if r and REMOTE.match(r)]


class PageScan(HTMLParser):
    """Collects remote references, images and inline script/style text of one page."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.remote: list[str] = []
        self.images: list[str] = []
        self._in: str | None = None
        self.inline_scripts: list[str] = []
        self.inline_styles: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag in FETCHING_TAGS:
            for name in URL_ATTRS & a.keys():
                values = [v.strip().split()[0] for v in (a[name] or "").split(",") if v.strip()] if name == "srcset" else [a[name] or ""]
                self.remote += [f"<{tag} {name}={v}>" for v in values if REMOTE.match(v)]
        if tag == "img":
            self.images.append(a.get("src") or "")
        if a.get("style"):
            self.remote += [f"<{tag} style=url({r})>" for r in css_remote_refs(a["style"])]
        if tag in ("script", "style"):
            self._in = tag

    def handle_endtag(self, tag):
        if tag == self._in:
            self._in = None

    def handle_data(self, data):
        if self._in == "script":
            self.inline_scripts.append(data)
        elif self._in == "style":
            self.inline_styles.append(data)


def scan(path: Path) -> PageScan:
    p = PageScan()
    p.feed(path.read_text(encoding="utf-8", errors="replace"))
    return p


def toc_files() -> list[str]:
    toc = yaml.safe_load((BOOK_DIR / "_toc.yml").read_text())
    files = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            if isinstance(node.get("file"), str) and node is not toc:
                files.append(node["file"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc.get("chapters", []))
    return files


def html_pages(html: Path) -> list[Path]:
    return sorted(p for p in html.rglob("*.html") if "_static" not in p.parts)


def test_every_toc_page_is_built(built_book: Path):
    missing = [f for f in toc_files() if not (built_book / f"{f}.html").exists()]
    assert not missing, f"pages listed in _toc.yml but not built: {missing}"
    assert (built_book / "index.html").exists()


def test_no_remote_references_in_pages(built_book: Path):
    problems = []
    for page in html_pages(built_book):
        s = scan(page)
        problems += [f"{page.relative_to(built_book)}: {r}" for r in s.remote]
        for style in s.inline_styles:
            problems += [f"{page.relative_to(built_book)}: <style> url({r})" for r in css_remote_refs(style)]
        for script in s.inline_scripts:
            problems += [f"{page.relative_to(built_book)}: inline script mentions {u}" for u in re.findall(r"https?://[^\s\"']+", script)]
    assert not problems, "remote references in the built book:\n" + "\n".join(problems[:50])


def test_no_remote_references_in_css(built_book: Path):
    problems = []
    for css in sorted(built_book.rglob("*.css")):
        problems += [f"{css.relative_to(built_book)}: {r}" for r in css_remote_refs(css.read_text(errors="replace"))]
    assert not problems, "remote url()/@import in CSS:\n" + "\n".join(problems)


def test_mathjax_is_local(built_book: Path):
    assert (built_book / "_static" / "mathjax" / "tex-mml-chtml.js").is_file(), "local MathJax was not copied"
    with_math = [p for p in html_pages(built_book) if "tex-mml-chtml.js" in p.read_text(errors="replace")]
    assert (built_book / "methods.html") in with_math, "methods.html loads no MathJax (it should hold the equations)"
    for page in with_math:
        srcs = [s for s in re.findall(r'<script[^>]+src="([^"]*tex-mml-chtml[^"]*)"', page.read_text()) if s]
        assert srcs and all("_static/mathjax/tex-mml-chtml.js" in s for s in srcs), f"{page.name}: MathJax from {srcs}"


def figure_notebook_pages() -> list[str]:
    """Notebook pages of the toc whose source notebook draws a figure (calls ``show_figure``)."""
    pages = []
    for f in toc_files():
        if f.startswith("figures/"):
            src = NOTEBOOKS_DIR / f"{Path(f).name}.ipynb"
            if not src.exists() or "show_figure(" in src.read_text(encoding="utf-8"):
                pages.append(f)
    return pages


def test_figure_pages_have_images_and_provenance(built_book: Path):
    figure_pages = figure_notebook_pages()
    assert figure_pages, "no figure notebook pages in _toc.yml"
    for f in figure_pages:
        page = built_book / f"{f}.html"
        text = page.read_text(encoding="utf-8")
        assert scan(page).images, f"{f}.html has no <img> (every notebook page shows a stamped figure)"
        assert "params " in text and "commit " in text, f"{f}.html has no provenance footer (params …, commit …)"


def test_no_error_outputs_in_pages(built_book: Path):
    bad = []
    for page in html_pages(built_book):
        text = page.read_text(encoding="utf-8", errors="replace")
        if "Traceback (most recent call last)" in text or 'class="output traceback' in text:
            bad.append(str(page.relative_to(built_book)))
    assert not bad, f"pages showing a Python traceback: {bad}"
