"""The book tooling: pin nbval outputs, run the notebooks with papermill, build the HTML book.

* :mod:`handgrasp.book.pin` — copy the pinned key-number outputs into the committed notebooks;
* :mod:`handgrasp.book.runner` — execute the notebooks all-or-nothing, in the book's order;
* :mod:`handgrasp.book.html` — ``jupyter-book build`` with warnings as errors;
* :mod:`handgrasp.book.build` — ``handgrasp build``: study, notebooks and HTML in one command;
* :mod:`handgrasp.book.environment` — the environment page's tables.
"""

from __future__ import annotations

from .build import build
from .html import HTML_DIR, build_html
from .pinning import FIGURES_DIR, INJECTED_TAG, PARAMETERS_TAG, PIN_TAG, cell_tags, pin, pin_all, read_notebook
from .runner import BUILD_TIMES_ENV, BuildError, notebook_order, parse_value, run_notebooks, toc_notebooks

__all__ = ["build", "build_html", "HTML_DIR", "FIGURES_DIR", "PIN_TAG", "INJECTED_TAG", "PARAMETERS_TAG",
           "cell_tags", "pin", "pin_all", "read_notebook", "BUILD_TIMES_ENV", "BuildError", "notebook_order",
           "parse_value", "run_notebooks", "toc_notebooks"]
