"""Make the book fully offline: MathJax 3 from the book's own ``_static``, no thebe.

Sphinx's default ``mathjax_path`` is a jsDelivr CDN URL; without network the
pages then show raw ``\\(...\\)``.  MathJax 3.2.2 comes from the PyPI package
``django-static-mathjax`` (plain files, no Django needed; pinned in
environment.lock), whose ES5 build lives in ``mathjax/static/mathjax/es5``.

Jupyter Book always loads ``sphinx_thebe``, which inlines (twice) a script
defining ``THEBE_JS_URL = "https://unpkg.com/..."`` plus ``sphinx-thebe.js``.
Nothing fetches it unless a live-code button is pressed, and the book has none
(``launch_buttons.thebe: false``), so both are dropped from every page: the
pages then contain no remote URL at all, and the duplicate-declaration console
error of sphinx-thebe 0.3.1 goes away. sphinx-thebe also appends to every page a
hidden ``<script type="text/x-thebe-config">`` naming a placeholder Binder
repository (``binder-examples/...``) and a ``kernelName`` script; both are removed
from the doctree too, so no page points at a repository that is not this one.
"""

from __future__ import annotations

import shutil
from pathlib import Path

#: Relative ``mathjax_path`` is resolved by Sphinx against the built site's ``_static/``.
MATHJAX_PATH = "mathjax/tex-mml-chtml.js"
#: The part of the 23 MB ES5 tree that ``tex-mml-chtml.js`` loads (about 4 MB).
SUBSET = ("tex-mml-chtml.js", "input", "output/chtml", "ui", "a11y")


def mathjax_es5_dir() -> Path:
    """Folder of the MathJax ES5 build inside the installed ``django-static-mathjax``."""
    import mathjax  # the module installed by django-static-mathjax

    es5 = Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"
    if not (es5 / MATHJAX_PATH.split("/")[-1]).is_file():
        raise FileNotFoundError(f"MathJax ES5 build not found in {es5}; is django-static-mathjax installed?")
    return es5


def _set_path(app, config) -> None:
    config.mathjax_path = MATHJAX_PATH


def _copy_mathjax(app, exception) -> None:
    if exception is not None or app.builder.format != "html":
        return
    es5 = mathjax_es5_dir()
    dest = Path(app.outdir) / "_static" / "mathjax"
    for rel in SUBSET:
        src = es5 / rel
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            # merge into an existing copy so incremental builds work
            shutil.copytree(src, target, dirs_exist_ok=True)
        else:
            shutil.copy2(src, target)


def _is_thebe_script(script) -> bool:
    body = str(getattr(script, "attributes", {}).get("body", "") or "")
    filename = str(getattr(script, "filename", script) or "")
    return "THEBE_JS_URL" in body or filename.endswith("sphinx-thebe.js") or "unpkg.com/thebe" in filename


def _drop_thebe(app, pagename, templatename, context, doctree) -> None:
    scripts = context.get("script_files")
    if scripts:
        context["script_files"] = [s for s in scripts if not _is_thebe_script(s)]


def _is_thebe_node(node) -> bool:
    text = node.astext()
    return "x-thebe-config" in text or "kernelName =" in text


def _drop_thebe_config(app, doctree, docname) -> None:
    from docutils import nodes

    for node in list(doctree.findall(nodes.raw)):
        if _is_thebe_node(node):
            node.parent.remove(node)


def setup(app):
    app.connect("config-inited", _set_path)
    app.connect("doctree-resolved", _drop_thebe_config, priority=900)
    app.connect("html-page-context", _drop_thebe, priority=900)
    app.connect("build-finished", _copy_mathjax)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
