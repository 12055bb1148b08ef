"""A bad ``papermill -p`` fails in the first cells with a ParameterError naming the parameter and range.

Runs the cheapest notebook (``environment``) with a wrong type and an out-of-range
value, and, when a notebook with a ``mu`` or ``cone_sides`` parameter exists, the
same for the first such notebook (the validation happens before any compute).
"""

from __future__ import annotations

from pathlib import Path

import papermill as pm
import pytest
from papermill.exceptions import PapermillExecutionError

from handgrasp import book
from handgrasp.paths import NOTEBOOKS_DIR, ROOT


def _first_with(name: str) -> str | None:
    for path in sorted(NOTEBOOKS_DIR.glob("*.ipynb")):
        if path.stem != "environment" and name in book.notebook_parameters(path):
            return path.stem
    return None


CASES = [
    pytest.param("environment", "timing_digits", 7, ["'timing_digits'", "7", "an integer in [0, 3]"], id="environment-out-of-range"),
    pytest.param("environment", "timing_digits", "abc", ["'timing_digits'", "'abc'", "(str)", "an integer in [0, 3]"], id="environment-wrong-type"),
]
for _param, _value, _needles in [("cone_sides", 2, ["'cone_sides'", "= 2"]), ("mu", "abc", ["'mu'", "'abc'", "a real number"])]:
    _nb = _first_with(_param)
    if _nb is not None:
        CASES.append(pytest.param(_nb, _param, _value, _needles, id=f"{_nb}-{_param}-{_value}"))


@pytest.mark.parametrize("notebook, name, value, needles", CASES)
def test_bad_parameter_fails_early_naming_it(tmp_path: Path, notebook, name, value, needles):
    with pytest.raises(PapermillExecutionError) as info:
        pm.execute_notebook(
            str(NOTEBOOKS_DIR / f"{notebook}.ipynb"),
            str(tmp_path / "out.ipynb"),
            parameters={name: value},
            kernel_name="python3",
            cwd=str(ROOT),
            progress_bar=False,
        )
    err = info.value
    assert err.ename == "ParameterError", f"expected ParameterError, got {err.ename}: {err.evalue}"
    for needle in needles:
        assert needle in err.evalue, f"{needle!r} not in the error message {err.evalue!r}"
    # parameters cell (1), papermill's injected cell (2), validation cell (3): nothing heavier ran
    assert err.exec_count <= 3, f"the error came from cell In [{err.exec_count}], not from the validation cell"
