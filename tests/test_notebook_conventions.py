"""Every notebooks/*.ipynb follows the conventions the pipeline relies on; the pin and staging tools work.

The conventions (README, "Notebook conventions"): kernelspec ``python3``; the first
code cell is tagged ``parameters`` and holds plain literals (the scenario); the second
validates them with ``handgrasp.config.notebook("<name>", globals())``, and the notebook is
registered in ``handgrasp.config.NOTEBOOKS``; no ``def``/``class`` in notebooks; exactly
the cells tagged ``nbval-check-output`` carry committed outputs, with a non-null
execution_count (nbval silently passes cells without one); every notebook is in the
book's table of contents.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import nbformat
import pytest
import yaml

from conftest import load_notebook, source_notebooks
from handgrasp import book, config
from handgrasp.paths import BOOK_DIR

NOTEBOOKS = source_notebooks()
IDS = [p.stem for p in NOTEBOOKS]


def code_cells(nb: dict) -> list[dict]:
    return [c for c in nb["cells"] if c["cell_type"] == "code"]


def tags(cell: dict) -> list[str]:
    return list(cell.get("metadata", {}).get("tags", []))


def source(cell: dict) -> str:
    s = cell["source"]
    return "".join(s) if isinstance(s, list) else s


def python_source(cell: dict) -> str:
    """Cell source with IPython magics/shell lines blanked, so ``ast`` can parse it."""
    return "\n".join("" if re.match(r"\s*[%!]", ln) else ln for ln in source(cell).splitlines())


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebooks/*.ipynb found"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_valid_nbformat_and_kernel(path: Path):
    nbformat.validate(nbformat.read(str(path), as_version=4))
    ks = load_notebook(path)["metadata"].get("kernelspec", {})
    assert ks.get("name") == "python3", f"{path.name}: kernelspec name must be 'python3', got {ks.get('name')!r}"
    assert ks.get("language", "python") == "python"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_every_cell_has_a_unique_id_on_disk(path: Path):
    # nbformat.read fills missing ids in memory (with a MissingIDFieldWarning that papermill prints
    # in the build), so read the raw JSON: nbformat 4.5 requires an id on every cell.
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    missing = [i for i, c in enumerate(cells) if not c.get("id")]
    assert missing == [], f"{path.name}: cells {missing} have no id"
    ids = [c["id"] for c in cells]
    assert len(set(ids)) == len(ids), f"{path.name}: duplicate cell ids"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_first_code_cell_is_parameters_with_literals(path: Path):
    cells = code_cells(load_notebook(path))
    assert cells, f"{path.name} has no code cells"
    first = cells[0]
    assert "parameters" in tags(first), f"{path.name}: the first code cell must be tagged 'parameters'"
    assert sum("parameters" in tags(c) for c in cells) == 1, f"{path.name}: only one cell may be tagged 'parameters'"
    for node in ast.parse(python_source(first)).body:
        assert isinstance(node, (ast.Assign, ast.AnnAssign)), (
            f"{path.name}: the parameters cell may only assign plain literals (found {type(node).__name__})"
        )
        ast.literal_eval(node.value)  # raises ValueError if not a plain literal


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_second_code_cell_validates_parameters(path: Path):
    cells = code_cells(load_notebook(path))
    assert len(cells) >= 2, f"{path.name}: needs a second code cell validating the parameters"
    call = f'P = handgrasp.config.notebook("{path.stem}", globals())'
    assert call in source(cells[1]), f"{path.name}: the second code cell must run {call}"
    assert path.stem in config.NOTEBOOKS, f"{path.name}: register its parameters in handgrasp.config.NOTEBOOKS"
    # nothing but imports before the validation: every name defined so far is a parameter
    head = source(cells[1]).split(call)[0]
    for node in ast.parse(head).body:
        assert isinstance(node, (ast.Import, ast.ImportFrom)), f"{path.name}: only imports may precede {call}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_no_definitions_in_notebooks(path: Path):
    for i, cell in enumerate(code_cells(load_notebook(path)), start=1):
        for node in ast.walk(ast.parse(python_source(cell))):
            assert not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)), (
                f"{path.name}: code cell {i} defines {type(node).__name__}; model code belongs in handgrasp/"
            )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_only_pinned_cells_carry_outputs(path: Path):
    cells = code_cells(load_notebook(path))
    pinned = [c for c in cells if book.PIN_TAG in tags(c)]
    assert pinned, f"{path.name}: no cell tagged {book.PIN_TAG!r} (the key-numbers cell)"
    for c in pinned:
        assert c.get("outputs"), f"{path.name}: the pinned cell has no stored outputs (pin it: handgrasp pin)"
        assert c.get("execution_count") is not None, (
            f"{path.name}: the pinned cell's execution_count is null, so nbval would never compare it"
        )
        assert not [o for o in c["outputs"] if o.get("output_type") == "error"], f"{path.name}: pinned an error"
        assert "key_numbers(" in source(c), f"{path.name}: the pinned cell must call handgrasp.plotting.key_numbers"
    assert book.PIN_TAG in tags(cells[-1]), f"{path.name}: the last code cell must be the {book.PIN_TAG} cell"
    for i, c in enumerate(cells, start=1):
        if book.PIN_TAG not in tags(c):
            assert not c.get("outputs") and c.get("execution_count") is None, (
                f"{path.name}: code cell {i} carries outputs/execution_count; only {book.PIN_TAG} cells may "
                f"(re-pin with `handgrasp pin`)"
            )


def test_registry_names_only_notebooks_and_parameters():
    assert set(config.NOTEBOOKS) == {p.stem for p in NOTEBOOKS}
    for name, keys in config.NOTEBOOKS.items():
        assert set(keys) <= set(config.SPEC), name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_notebook_is_in_toc(path: Path):
    assert path.stem in book.toc_notebooks(), (
        f"{path.name} is not in book/_toc.yml: add '- file: figures/{path.stem}' under its chapter"
    )


def test_toc_lists_only_existing_notebooks():
    book.notebook_order()  # raises BuildError naming the missing notebook


def test_toc_pages_exist():
    toc = yaml.safe_load((BOOK_DIR / "_toc.yml").read_text())
    pages = [toc["root"]] + [c["file"] for c in toc.get("chapters", [])]
    for page in pages:
        assert (BOOK_DIR / f"{page}.md").exists() or page.startswith("figures/"), f"book/{page}.md missing"


# --------------------------------------------------------------------------- pin tool


def _nb(cells, injected: bool = False):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = cells
    return nb


def _src_cells():
    return [
        nbformat.v4.new_code_cell("x = 1", metadata={"tags": ["parameters"]}),
        nbformat.v4.new_markdown_cell("text"),
        nbformat.v4.new_code_cell("print(x)"),
        nbformat.v4.new_code_cell("print('k', x)", metadata={"tags": [book.PIN_TAG]}),
    ]


def _executed(x: int = 1, injected: bool = True, pinned_output: str | None = None):
    cells = _src_cells()
    if injected:
        cells.insert(1, nbformat.v4.new_code_cell(f"x = {x}", metadata={"tags": ["injected-parameters"]}))
    for n, c in enumerate([c for c in cells if c.cell_type == "code"], start=1):
        c.execution_count = n
        c.outputs = [nbformat.v4.new_output("stream", name="stdout", text=f"out {n}\n")]
    cells[-1].outputs = [nbformat.v4.new_output("stream", name="stdout", text=pinned_output or f"k {x}\n")]
    return _nb(cells)


def test_pin_copies_only_pinned_cells(tmp_path):
    src, run = tmp_path / "a.ipynb", tmp_path / "a.run.ipynb"
    nbformat.write(_nb(_src_cells()), src)
    nbformat.write(_executed(), run)
    assert book.pin(src, run) == 1
    nb = json.loads(src.read_text())
    code = code_cells(nb)
    assert [c["execution_count"] for c in code] == [None, None, 4]
    assert [bool(c["outputs"]) for c in code] == [False, False, True]
    assert "".join(code[-1]["outputs"][0]["text"]) == "k 1\n"
    assert source(nb["cells"][1]) == "text"


def test_pin_refuses_changed_source(tmp_path):
    src, run = tmp_path / "a.ipynb", tmp_path / "a.run.ipynb"
    cells = _src_cells()
    cells[2].source = "print(x + 1)"
    nbformat.write(_nb(cells), src)
    nbformat.write(_executed(), run)
    before = src.read_text()
    with pytest.raises(ValueError, match="cell 3 differs"):
        book.pin(src, run)
    assert src.read_text() == before


def test_pin_refuses_error_and_missing_pin_cell(tmp_path):
    src, run = tmp_path / "a.ipynb", tmp_path / "a.run.ipynb"
    nbformat.write(_nb(_src_cells()), src)
    bad = _executed()
    bad.cells[-1].outputs = [nbformat.v4.new_output("error", ename="ParameterError", evalue="nope", traceback=[])]
    nbformat.write(bad, run)
    with pytest.raises(ValueError, match="ParameterError: nope"):
        book.pin(src, run)
    cells = _src_cells()
    cells[-1].metadata = {}
    nbformat.write(_nb(cells), src)
    nbformat.write(_executed(), run)
    with pytest.raises(ValueError, match="no code cell is tagged"):
        book.pin(src, run)


@pytest.mark.parametrize(
    "text, value",
    [("True", True), ("False", False), ("None", None), ("3", 3), ("-2", -2), ("0.5", 0.5), ("1e-3", 1e-3), ("abc", "abc")],
)
def test_parse_value_like_papermill(text, value):
    out = book.parse_value(text)
    assert out == value and type(out) is type(value)


# --------------------------------------------------------------------------- staged runs


def test_failed_run_names_notebook_and_cell_and_leaves_figures(tmp_path):
    nbs, figures = tmp_path / "notebooks", tmp_path / "figures"
    nbs.mkdir()
    figures.mkdir()
    (figures / "keep.txt").write_text("previous build")
    good = _nb(_src_cells())
    bad = _nb(_src_cells())
    bad.cells[2].source = "raise RuntimeError('boom in cell two')"
    nbformat.write(good, nbs / "good.ipynb")
    nbformat.write(bad, nbs / "bad.ipynb")
    with pytest.raises(book.BuildError) as info:
        book.run_notebooks(["good", "bad"], parameters={}, notebooks_dir=nbs, figures_dir=figures,
                           log=lambda *a: None)
    msg = str(info.value)
    assert "notebook bad" in msg and "RuntimeError" in msg and "boom in cell two" in msg and "In [2]" in msg
    assert sorted(p.name for p in figures.iterdir()) == ["keep.txt"]
    assert not list(tmp_path.glob(".figures-staging-*")), "staging folder left behind"


def test_unknown_notebook_is_rejected_before_running(tmp_path):
    nbs = tmp_path / "notebooks"
    nbs.mkdir()
    nbformat.write(_nb(_src_cells()), nbs / "good.ipynb")
    with pytest.raises(book.BuildError, match="no notebook named 'gone'"):
        book.run_notebooks(["good", "gone"], parameters={}, notebooks_dir=nbs, figures_dir=tmp_path / "f")
    assert not (tmp_path / "f").exists()


# --------------------------------------------------------------------------- the book's prose and figures (issue 12)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_no_myst_role_inside_inline_code(path: Path):
    """A role in backticks (`` `{glue:text}`x`` ``) is shown raw to the reader, as on the Fig. 7 page once."""
    for i, cell in enumerate(load_notebook(path)["cells"], start=1):
        if cell["cell_type"] != "markdown":
            continue
        bad = re.findall(r"`\{(?:glue|doc|ref|term|eq|download)[^}]*\}`[^`\s]*``", source(cell))
        assert not bad, f"{path.name}: markdown cell {i} puts a MyST role inside inline code: {bad}"


def test_role_in_code_check_can_fail():
    assert re.findall(r"`\{(?:glue|doc|ref|term|eq|download)[^}]*\}`[^`\s]*``", "are `{glue:text}`good_signs`` and")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_every_figure_has_a_caption_for_its_alt_text(path: Path):
    """``show_figure`` derives each image's alt text from its caption (or ``alt=``): never a file name."""
    for i, cell in enumerate(code_cells(load_notebook(path)), start=1):
        for node in ast.walk(ast.parse(python_source(cell))):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in (
                    "show_figure", "show_interactive"):
                kw = {k.arg for k in node.keywords}
                assert kw & {"caption", "alt"}, f"{path.name}: code cell {i} shows a figure without caption or alt"



class _Item:
    """The part of a pytest item the conftest's collection hook reads and writes."""

    def __init__(self, path: Path):
        self.path, self.markers = path, []

    def add_marker(self, mark):
        self.markers.append(mark.mark if hasattr(mark, "mark") else mark)

    def get_closest_marker(self, name):
        return next((m for m in self.markers if m.name == name), None)

    def iter_markers(self, name):
        return (m for m in self.markers if m.name == name)


def test_each_notebooks_cells_run_in_one_worker(request):
    """nbval cells share their notebook's kernel: spread over pytest-xdist workers one at a time, a
    cell would run in a fresh kernel without the cells before it. Each notebook is one xdist group
    (``--dist loadgroup``), so its cells run in order in one worker."""
    import importlib.util

    from handgrasp.paths import ROOT

    opts = " ".join(request.config.getini("addopts"))
    assert "--dist loadgroup" in opts, f"addopts {opts!r}: the notebooks' groups need --dist loadgroup"
    # the rule lives in the repository's root conftest.py, so `pytest notebooks` has it too
    spec = importlib.util.spec_from_file_location("root_conftest", ROOT / "conftest.py")
    assert spec is not None and spec.loader is not None, "no conftest.py at the repository root"
    rules = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rules)
    fake = [_Item(p) for p in NOTEBOOKS] + [_Item(Path("tests/test_quality.py"))]
    rules.pytest_collection_modifyitems(request.config, fake)
    for it in fake[:-1]:
        assert [m.args[0] for m in it.iter_markers("xdist_group")] == [it.path.name], it.path
    assert not list(fake[-1].iter_markers("xdist_group")), "an ordinary module's tests are spread one by one"
    # and this run's own notebook items, when it collected them
    for it in request.session.items:
        if Path(str(it.path)).suffix == ".ipynb":
            groups = [m.args[0] for m in it.iter_markers("xdist_group")]
            assert groups == [Path(str(it.path)).name], f"{it.nodeid}: xdist groups {groups}"
