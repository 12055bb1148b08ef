"""``handgrasp build --jobs``: notebooks side by side give the book of a serial run, and say how long is left."""

from __future__ import annotations

import importlib
import json
from pathlib import Path

import nbformat
import papermill
import pytest

from handgrasp import book
from handgrasp.book.runner import _Estimate, previous_times

hbuild = importlib.import_module("handgrasp.book.build")  # the module (handgrasp.book.build is also a function)


def _notebook(body: str) -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    params = nbformat.v4.new_code_cell("x = 1")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(body)]
    return nb


def _outputs(path) -> list:
    nb = nbformat.read(path, as_version=4)
    return [(c.source, [o.get("text", o.get("data")) for o in c.get("outputs", [])]) for c in nb.cells
            if c.cell_type == "code"]


@pytest.mark.slow
def test_notebooks_side_by_side_equal_a_serial_run(tmp_path):
    nbs = tmp_path / "notebooks"
    nbs.mkdir()
    names = ["a", "b", "c", "environment"]
    for n, name in enumerate(names):
        nbformat.write(_notebook(f"print('{name}', x * {n + 2})"), nbs / f"{name}.ipynb")
    lines: list[str] = []
    runs = {}
    for jobs in (1, 3):
        figures = tmp_path / f"figures{jobs}"
        info = book.run_notebooks(names, parameters={"x": 5}, notebooks_dir=nbs, figures_dir=figures, jobs=jobs,
                                  log=lines.append)
        assert list(info["notebooks"])[-1] == "environment"  # always last: it reports the others' times
        runs[jobs] = {n: _outputs(figures / f"{n}.ipynb") for n in names}
    assert runs[1] == runs[3]
    printed = [out for src, out in runs[3]["c"] if src.startswith("print")]
    assert printed == [["c 20\n"]]  # the -p value (papermill's injected cell) reached every notebook
    assert any("3 at a time" in line for line in lines)


def test_a_failing_notebook_stops_a_parallel_run_and_names_it(tmp_path):
    nbs, figures = tmp_path / "notebooks", tmp_path / "figures"
    nbs.mkdir()
    figures.mkdir()
    (figures / "keep.txt").write_text("previous build")
    nbformat.write(_notebook("print('fine')"), nbs / "good.ipynb")
    nbformat.write(_notebook("raise ValueError('broken page')"), nbs / "bad.ipynb")
    with pytest.raises(book.BuildError, match="notebook bad failed.*broken page"):
        book.run_notebooks(["good", "bad"], parameters={}, notebooks_dir=nbs, figures_dir=figures, jobs=2,
                           log=lambda s: None)
    assert sorted(p.name for p in figures.iterdir()) == ["keep.txt"]


def test_time_left_comes_from_the_last_build(tmp_path):
    (tmp_path / "build_times.json").write_text(json.dumps({"notebooks": {"a": {"seconds": 10.0},
                                                                         "b": {"seconds": 30.0}}}))
    prev = previous_times(tmp_path)
    assert prev == {"a": 10.0, "b": 30.0}
    eta = _Estimate(["a", "b", "new"], prev, jobs=2)
    # "new" has no time of its own: the median of the known ones (30 s of [10, 30]) stands in
    assert eta.left("a") == "  (2 left, about 30 s by the last build)"
    assert eta.left("b") == "  (1 left, about 15 s by the last build)"
    assert eta.left("new") == ""
    assert previous_times(tmp_path / "none") == {}


def test_bad_job_count_is_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(hbuild.study, "run_study", lambda *a, **k: pytest.fail("the study must not start"))
    with pytest.raises(book.BuildError, match="--jobs 0 is not allowed"):
        hbuild.build(scenario="test", jobs=0, html=False, log=lambda s: None)


class _DiesStarting:
    """papermill.execute_notebook whose kernel dies at start-up the first ``n`` times (a port taken by
    another kernel started at the same moment), then runs; or raises ``other`` at once."""

    def __init__(self, n: int, other: Exception | None = None):
        self.n, self.other, self.calls = n, other, 0

    def __call__(self, src, out, **kwargs):
        self.calls += 1
        if self.other is not None:
            raise self.other
        if self.calls <= self.n:
            raise RuntimeError("Kernel died before replying to kernel_info")
        Path(out).write_text(Path(src).read_text())


def test_a_kernel_that_dies_starting_is_started_again(tmp_path, monkeypatch):
    runner = importlib.import_module("handgrasp.book.runner")
    nbformat.write(_notebook("print(x)"), tmp_path / "a.ipynb")
    fake = _DiesStarting(runner.KERNEL_START_TRIES - 1)
    monkeypatch.setattr(papermill, "execute_notebook", fake)  # what runner._execute calls
    (tmp_path / "out").mkdir()
    runner._execute("a", {}, tmp_path / "out", tmp_path)
    assert fake.calls == runner.KERNEL_START_TRIES and (tmp_path / "out" / "a.ipynb").exists()
    # dying every time is one named error, after the last try
    fake = _DiesStarting(runner.KERNEL_START_TRIES)
    monkeypatch.setattr(papermill, "execute_notebook", fake)  # what runner._execute calls
    with pytest.raises(book.BuildError, match=r"notebook a could not be executed \(its kernel started 3 times\)"):
        runner._execute("a", {}, tmp_path / "out", tmp_path)
    assert fake.calls == runner.KERNEL_START_TRIES
    # any other failure is not retried
    fake = _DiesStarting(0, other=RuntimeError("Kernel died while waiting for execute reply"))
    monkeypatch.setattr(papermill, "execute_notebook", fake)  # what runner._execute calls
    with pytest.raises(book.BuildError, match="waiting for execute reply"):
        runner._execute("a", {}, tmp_path / "out", tmp_path)
    assert fake.calls == 1
