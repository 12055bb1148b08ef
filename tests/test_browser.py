"""Open every page of the built book in headless Chromium, offline, and check it renders.

The pages are served by a throw-away ``http.server`` on 127.0.0.1 (random free port,
in a thread) rather than opened as ``file://`` URLs: over HTTP a missing file is a
real 404 response that the test can see, and the pages load exactly as they will
from any static web server.  Every request to another host is reported, and fails at a dead proxy,
so the test proves the book needs no network.

Needs Debian's ``chromium`` (README setup command); Playwright's own browser
download is never used.  Without chromium, or without a built book, the test FAILS.
"""

from __future__ import annotations

import dataclasses
import functools
import http.server
import re
import shutil
import threading
from pathlib import Path
from urllib.parse import urlsplit

import pytest

from handgrasp.paths import ROOT

pytestmark = pytest.mark.book

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
#: Every request but the book server's (127.0.0.1, bypassed) goes to this proxy, a local port nothing
#: listens on: it fails at once, offline or not.
DEAD_PROXY = {"server": "http://127.0.0.1:9", "bypass": "127.0.0.1"}
SCREENSHOT = ROOT / "artifacts" / "book-screenshot.png"
#: Preferred page for the screenshot (the human-hand figure); the first existing one is used.
SCREENSHOT_PAGES = ["figures/fig1_human_hand", "figures/table1_joint_diameters", "figures/human_sensitivity", "figures/environment"]


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # keep pytest's output clean
        pass

    def end_headers(self):
        # the book's files do not change during a run: the browser may keep them without asking again
        self.send_header("Cache-Control", "max-age=3600")
        super().end_headers()


@pytest.fixture(scope="module")
def server(built_book: Path):
    handler = functools.partial(_QuietHandler, directory=str(built_book))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)


@pytest.fixture(scope="module")
def browser():
    exe = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(exe).exists():
        pytest.fail(
            "chromium is not installed: run the README setup command "
            "(command -v chromium || (apt-get update && apt-get install -y chromium))"
        )
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS, headless=True, proxy=DEAD_PROXY)
        try:
            yield b
        finally:
            b.close()


def book_pages(html: Path) -> list[str]:
    return sorted(str(p.relative_to(html)) for p in html.rglob("*.html") if "_static" not in p.parts)


def has_math(source: str) -> bool:
    return 'class="math' in source or "\\(" in source or "$$" in source


WAIT_MATHJAX = """async () => {
  if (!window.MathJax || !MathJax.startup || !MathJax.startup.promise) return false;
  await MathJax.startup.promise;
  return true;
}"""

BROKEN_IMAGES = """async () => {
  const imgs = [...document.images];
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => { i.onload = i.onerror = r; })));
  return imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.currentSrc || i.src);
}"""

UNTYPESET_MATH = """() => [...document.querySelectorAll('.math')]
  .filter(e => !e.querySelector('mjx-container'))
  .map(e => e.textContent.slice(0, 60))"""


def test_every_page_renders_offline(walks):
    """Every page at both widths: no failed or remote request, no HTTP error, no JavaScript error, every
    image loaded, math typeset by MathJax (the redirecting index.html only forwards to the root page)."""
    problems, n_math = [], 0
    for width in WIDTHS:
        walk = walks(width)
        assert walk.pages, "no pages in the built book"
        problems += [f"{width}px {p}" for p in walk.render]
        n_math += walk.math_pages
    assert not problems, "browser check failed:\n" + "\n".join(problems[:60])
    assert n_math >= 2, "no page with math was checked (methods.md should have equations)"


def test_screenshot_of_figure_page(built_book: Path, server: str, browser):
    target = next((p for p in SCREENSHOT_PAGES if (built_book / f"{p}.html").exists()), None)
    assert target, f"none of {SCREENSHOT_PAGES} was built"
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    page.goto(f"{server}/{target}.html", wait_until="load")
    page.evaluate(BROKEN_IMAGES)
    page.evaluate(WAIT_MATHJAX)
    SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOT), full_page=True)
    methods = SCREENSHOT.with_name("book-methods-screenshot.png")
    page.goto(f"{server}/methods.html", wait_until="load")
    page.evaluate(WAIT_MATHJAX)
    page.screenshot(path=str(methods), full_page=True)
    page.close()
    assert SCREENSHOT.stat().st_size > 10_000, f"{SCREENSHOT} looks empty"


# --------------------------------------------------------------------------- issue 12: layout, 3-D views, screenshots

#: Screenshots of every page at a laptop and a phone width.
SCREENSHOT_DIR = ROOT / "artifacts" / "screenshots"
#: The phone width, at which the figure checks run (legend size, enlarging on click).
PHONE_WIDTH = 400
WIDTHS = (1400, PHONE_WIDTH)

LAYOUT_PROBLEMS = """() => {
  const out = [];
  const vw = document.documentElement.clientWidth;
  if (document.documentElement.scrollWidth > vw + 2)
    out.push(`the page scrolls sideways: ${document.documentElement.scrollWidth}px content in a ${vw}px window`);
  const scrolls = el => { for (let e = el.parentElement; e; e = e.parentElement) {
      const o = getComputedStyle(e).overflowX; if (o === 'auto' || o === 'scroll') return e; } return null; };
  const main = document.querySelector('main') || document.body;
  for (const t of main.querySelectorAll('table')) {
    const box = t.getBoundingClientRect(), host = scrolls(t);
    const limit = host ? host.getBoundingClientRect().right : main.getBoundingClientRect().right;
    if (!host && box.right > limit + 2)
      out.push(`a table is cut off: its right edge ${Math.round(box.right)}px > ${Math.round(limit)}px, nothing scrolls it`);
    // a table that only fits by scrolling hides its last columns from most readers (issue 17)
    if (host && box.right > host.getBoundingClientRect().right + 2) {
      const head = [...t.querySelectorAll('th')].map(h => h.textContent.trim()).filter(x => x).slice(0, 3).join(' | ');
      out.push(`a table hides columns behind a scroll bar: ${Math.round(box.width)}px in ${Math.round(host.clientWidth)}px (${head.slice(0, 60)})`);
    }
    for (const cell of [...t.querySelectorAll('td, th')].slice(0, 400)) {
      const s = getComputedStyle(cell);
      const pad = parseFloat(s.paddingLeft) + parseFloat(s.paddingRight);
      if (cell.textContent.trim() && pad < 4) {
        out.push(`table cells without padding run together: "${cell.textContent.trim().slice(0, 30)}"`); break; }
    }
  }
  for (const img of main.querySelectorAll('img')) {
    const r = img.getBoundingClientRect();
    if (r.width > vw + 2) out.push(`an image is wider than the window: ${img.currentSrc}`);
  }
  return out;
}"""

PLOTLY_RENDERED = """async () => {
  const views = [...document.querySelectorAll('.hg-plotly')];
  const t0 = Date.now();
  while (Date.now() - t0 < 15000) {
    if (views.every(v => v.querySelector('.js-plotly-plot .main-svg') && v.querySelector('canvas'))) break;
    await new Promise(r => setTimeout(r, 200));
  }
  return views.map(v => ({
    plot: !!v.querySelector('.js-plotly-plot'),
    svg: !!v.querySelector('.main-svg'),
    canvas: v.querySelectorAll('canvas').length,
    noWebgl: /WebGL is not supported/i.test(v.textContent),
    plotly: typeof window.Plotly === 'object' && !!window.Plotly.newPlot,
  }));
}"""


def _offline_context(browser, server: str, width: int, problems: list[str]):
    """A browser context in which every request to a host other than the book's server is a problem.

    The browser's proxy is a closed local port (:data:`DEAD_PROXY`), so such a request fails at once
    and never leaves the machine; the context's request listener records it. No request routing:
    routing would switch off the browser's HTTP cache, and every page would fetch its scripts again.
    """
    host = urlsplit(server).netloc

    def seen(request):
        url = urlsplit(request.url)
        if url.scheme not in ("data", "blob") and url.netloc != host:
            problems.append(f"request to a non-local host: {request.url}")

    context = browser.new_context(viewport={"width": width, "height": 900}, service_workers="block")
    context.on("request", seen)
    return context


@dataclasses.dataclass
class Walk:
    """What one visit of every page at one width found; each list holds the problems of one check."""

    width: int
    pages: list[str] = dataclasses.field(default_factory=list)
    render: list[str] = dataclasses.field(default_factory=list)   # requests, HTTP and JS errors, images, math
    math_pages: int = 0
    layout: list[str] = dataclasses.field(default_factory=list)   # content pages: sideways scroll, tables, cells
    shots: list[Path] = dataclasses.field(default_factory=list)   # content pages' full-page screenshots
    figures: list[str] = dataclasses.field(default_factory=list)  # figures at the phone width: legends, enlarging
    zoomed: int = 0
    plotly_pages: list[str] = dataclasses.field(default_factory=list)
    plotly: list[str] = dataclasses.field(default_factory=list)   # interactive views that did not render
    titles: list[str] = dataclasses.field(default_factory=list)   # 3-D scene titles that overlap or run out


def _walk(built_book: Path, server: str, browser, width: int) -> Walk:
    """Open every page of the book once at ``width``, offline, and run every page check on it.

    The checks that change the page (enlarging a figure) run after its screenshot.
    """
    walk = Walk(width)
    walk.pages = book_pages(built_book)
    context = _offline_context(browser, server, width, walk.render)
    page = context.new_page()
    current = {"page": ""}
    page.on("requestfailed", lambda req: walk.render.append(f"{current['page']}: request failed {req.url} ({req.failure})"))
    page.on("response", lambda resp: resp.status >= 400 and walk.render.append(f"{current['page']}: HTTP {resp.status} {resp.url}"))
    page.on("pageerror", lambda err: walk.render.append(f"{current['page']}: JavaScript error: {err}"))
    out = SCREENSHOT_DIR / str(width)
    out.mkdir(parents=True, exist_ok=True)
    for rel in walk.pages:
        current["page"] = rel
        source = (built_book / rel).read_text(errors="replace")
        redirect = re.search(r'http-equiv="Refresh" content="\d+;\s*url=([^"]+)"', source, re.I)
        page.goto(f"{server}/{rel}", wait_until="load")
        if redirect:  # index.html only forwards to the root page, which is checked on its own
            page.wait_for_url(f"**/{redirect.group(1)}", wait_until="load")
            continue
        walk.render += [f"{rel}: image did not load: {src}" for src in page.evaluate(BROKEN_IMAGES)]
        typeset = page.evaluate(WAIT_MATHJAX)
        if has_math(source) and "mathjax" in page.content().lower():
            walk.math_pages += 1
            if not typeset:
                walk.render.append(f"{rel}: MathJax did not start")
            else:
                if page.locator("mjx-container").count() == 0:
                    walk.render.append(f"{rel}: math on the page but no mjx-container (MathJax did not typeset)")
                walk.render += [f"{rel}: untypeset math: {t!r}" for t in page.evaluate(UNTYPESET_MATH)]
                if "\\(" in page.inner_text("main") if page.locator("main").count() else "":
                    walk.render.append(f"{rel}: raw \\( left in the rendered text")
        if 'class="hg-plotly"' in source:
            walk.plotly_pages.append(rel)
            for k, v in enumerate(page.evaluate(PLOTLY_RENDERED)):
                if not (v["plotly"] and v["plot"] and v["svg"] and v["canvas"] and not v["noWebgl"]):
                    walk.plotly.append(f"{rel}: interactive view {k + 1} did not render: {v}")
            walk.titles += [f"{width}px {rel}: {p}" for p in page.evaluate(TITLE_OVERLAPS)]
        if rel not in ("search.html", "genindex.html"):
            walk.layout += [f"{width}px {rel}: {p}" for p in page.evaluate(LAYOUT_PROBLEMS)]
            walk.shots.append(out / (rel.replace("/", "__").removesuffix(".html") + ".png"))
            page.screenshot(path=str(walk.shots[-1]), full_page=True)
        if "cell_output" in source and width == PHONE_WIDTH:
            walk.figures += [f"{width}px {rel}: {p}" for p in page.evaluate(FIGURE_CHECKS)]
            z = page.evaluate(ZOOM)
            if z is not None:
                walk.zoomed += 1
                if z["zoomed"] < min(z["natural"], PHONE_WIDTH) - 2 or z["zoomed"] <= z["shown"] or not z["closed"]:
                    walk.figures.append(f"{width}px {rel}: clicking the figure does not enlarge it (or does not "
                                        f"close): {z}")
    context.close()
    return walk


@pytest.fixture(scope="module")
def walks(built_book: Path, server: str, browser):
    """``walks(width)``: the :class:`Walk` at that width, made once per module run and shared by the
    checks that read it (the module runs in one worker: ``ONE_WORKER_MODULES`` of conftest.py)."""
    done: dict[int, Walk] = {}

    def get(width: int) -> Walk:
        if width not in done:
            done[width] = _walk(built_book, server, browser, width)
        return done[width]

    return get


def test_interactive_views_render_without_network(walks):
    problems = []
    for width in WIDTHS:
        walk = walks(width)
        assert walk.plotly_pages, "no page has an interactive 3-D view"
        problems += [f"{width}px {p}" for p in walk.plotly]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("width", WIDTHS)
def test_layout_and_screenshots_at_laptop_and_phone_width(width: int, walks):
    """Every content page at 1400 px and at 400 px: no sideways page scroll, no cut-off table, padded cells.

    The screenshots (full page) go to ``artifacts/screenshots/<width>/<page>.png`` for review.
    """
    walk = walks(width)
    missing = [p.name for p in walk.shots if not p.is_file() or p.stat().st_size == 0]
    assert walk.shots and not missing, f"{len(walk.shots)} content pages, screenshots not written: {missing}"
    assert not walk.layout, "layout problems a reader would trip over:\n" + "\n".join(walk.layout[:60])


def test_layout_check_can_fail(browser):
    page = browser.new_page(viewport={"width": 400, "height": 600})
    page.set_content("<main><table><tr><td style='padding:0'>296192</td><td style='padding:0'>296</td></tr></table>"
                     "<table style='width:900px'><tr><td>wide</td></tr></table></main>")
    found = page.evaluate(LAYOUT_PROBLEMS)
    page.close()
    assert any("run together" in p for p in found) and any("cut off" in p or "sideways" in p for p in found), found


def test_offline_check_can_fail(server: str, browser):
    """A page that asks other hosts for an image and a script: both requests are problems, and both
    fail (at the dead proxy, never on the network)."""
    problems: list[str] = []
    context = _offline_context(browser, server, 1400, problems)
    page = context.new_page()
    failed: list[str] = []
    page.on("requestfailed", lambda req: failed.append(req.url))
    page.goto(f"{server}/intro.html", wait_until="load")
    page.set_content("<img src='http://198.51.100.7/figure.png'><script src='https://cdn.example.org/x.js'></script>",
                     wait_until="load")
    context.close()
    remote = ["http://198.51.100.7/figure.png", "https://cdn.example.org/x.js"]
    assert sorted(p.removeprefix("request to a non-local host: ") for p in problems) == sorted(remote), problems
    assert sorted(failed) == sorted(remote), failed


def test_tests_badge_is_filled_by_the_status_script(built_book: Path, server: str, browser):
    problems: list[str] = []
    context = _offline_context(browser, server, 1400, problems)
    page = context.new_page()
    page.goto(f"{server}/intro.html", wait_until="load")
    badge = page.evaluate("""() => { const el = document.getElementById('hg-badge-tests');
        return el && {build: el.getAttribute('data-build'), status: window.HG_TEST_STATUS || null,
                      text: el.textContent, visible: !el.hidden && el.getBoundingClientRect().width > 0}; }""")
    context.close()
    assert not problems, problems
    assert badge and badge["status"], "the tests badge or its status script is missing"
    assert badge["status"]["build"] == badge["build"], "the status script belongs to another build"
    # the badge shows the result of this build's test run, or nothing: never "not run yet"
    if badge["status"].get("state") in ("passed", "failed"):
        assert badge["visible"] and badge["status"]["text"] in badge["text"]
    else:
        assert not badge["visible"], f"the tests badge is shown without a test result: {badge['text']!r}"


# --------------------------------------------------------------------------- issue 17: figures and 3-D titles

#: Smallest legend type a reader can read on a phone, in CSS pixels, before enlarging the figure.
MIN_LEGEND_PX = 6.0

FIGURE_CHECKS = """() => {
  const out = [];
  for (const img of document.querySelectorAll('.bd-article .cell_output img')) {
    const cls = [...img.classList].find(c => c.startsWith('hg-legend-ptin-'));
    if (cls) {
      const ptPerIn = parseInt(cls.slice('hg-legend-ptin-'.length)) / 100;
      const px = ptPerIn * img.getBoundingClientRect().width / 72;
      if (px < %(min)s) out.push(`legend type ${px.toFixed(1)}px high on screen: ${img.alt.slice(0, 50)}`);
    }
    if (!img.classList.contains('hg-zoomable')) out.push(`a figure that does not enlarge on click: ${img.alt.slice(0, 50)}`);
  }
  return out;
}""" % {"min": MIN_LEGEND_PX}

ZOOM = """async () => {
  const img = [...document.querySelectorAll('.bd-article .cell_output img.hg-zoomable')]
    .find(i => i.naturalWidth > i.getBoundingClientRect().width + 20);
  if (!img) return null;
  const shown = img.getBoundingClientRect().width;
  img.click();
  await new Promise(r => setTimeout(r, 100));
  const big = document.querySelector('.hg-zoom-overlay img');
  const res = {shown, natural: img.naturalWidth, zoomed: big ? big.getBoundingClientRect().width : 0};
  document.querySelector('.hg-zoom-overlay')?.click();
  res.closed = !document.querySelector('.hg-zoom-overlay');
  return res;
}"""

TITLE_OVERLAPS = """async () => {
  const t0 = Date.now();
  while (Date.now() - t0 < 15000 && !document.querySelector('.hg-plotly .annotation-text')) {
    await new Promise(r => setTimeout(r, 200));
  }
  const out = [];
  for (const view of document.querySelectorAll('.hg-plotly')) {
    const boxes = [...view.querySelectorAll('.annotation-text')].map(e => e.getBoundingClientRect())
      .filter(b => b.width > 0);
    for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++) {
      const a = boxes[i], b = boxes[j];
      if (a.left < b.right - 1 && b.left < a.right - 1 && a.top < b.bottom - 1 && b.top < a.bottom - 1)
        out.push(`3-D scene titles overlap (${Math.round(a.left)}-${Math.round(a.right)} and ${Math.round(b.left)}-${Math.round(b.right)} px)`);
    }
    const vw = view.getBoundingClientRect();
    for (const b of boxes) if (b.left < vw.left - 1 || b.right > vw.right + 1) out.push('a 3-D scene title runs out of its view');
  }
  return out;
}"""


def test_figures_enlarge_and_legends_read_on_a_phone(walks):
    walk = walks(PHONE_WIDTH)
    assert walk.zoomed >= 5, f"only {walk.zoomed} pages had a shrunk figure to enlarge"
    assert not walk.figures, "\n".join(walk.figures[:60])


def test_3d_titles_do_not_overlap(walks):
    problems = []
    for width in WIDTHS:
        walk = walks(width)
        assert walk.plotly_pages, "no page has an interactive 3-D view"
        problems += walk.titles
    assert not problems, "\n".join(problems)


def test_figure_checks_can_fail(browser):
    page = browser.new_page(viewport={"width": 400, "height": 600})
    page.set_content("<article class='bd-article'><div class='cell_output'>"
                     "<img class='hg-legend-ptin-100' alt='a wide figure' style='width:353px' "
                     "src='data:image/gif;base64,R0lGODlhAQABAAAAACw='></div></article>")
    found = page.evaluate(FIGURE_CHECKS)
    page.close()
    assert any("legend type 4.9px" in p for p in found) and any("does not enlarge" in p for p in found), found
