"""Collection rules for every test path, ``tests/`` and ``notebooks/``.

Here at the root they hold however pytest is called (``pytest``, ``pytest notebooks``,
``pytest tests/test_x.py``); the fixtures are in ``tests/conftest.py``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

#: Test modules whose module-scoped fixtures are whole computations (the test scenario's study and
#: search, a Dask cluster, a built wheel, the browser's walks through every page of the book): under
#: pytest-xdist each runs in one worker, so they are computed once. Other modules' tests are spread
#: one by one.
ONE_WORKER_MODULES = ("test_browser.py", "test_install.py", "test_search.py", "test_study.py")


def pytest_collection_modifyitems(config, items):
    """Mark the nbval items (each re-executes a whole notebook) and the built-book checks slow.

    Under pytest-xdist (``--dist loadgroup``) a notebook's cells share one kernel, so they run in one
    worker, in order: each notebook is one group, as is each module of :data:`ONE_WORKER_MODULES`.
    """
    for item in items:
        path = Path(str(getattr(item, "path", "") or item.fspath))
        if path.suffix == ".ipynb" or item.get_closest_marker("book") is not None:
            item.add_marker(pytest.mark.slow)
        if path.suffix == ".ipynb" or path.name in ONE_WORKER_MODULES:
            item.add_marker(pytest.mark.xdist_group(path.name))
