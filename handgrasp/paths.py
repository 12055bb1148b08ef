"""Where things live, resolved from the package, never from the working directory.

papermill, nbval and the book run kernels in different working directories, so
every data or results path goes through these constants.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["ROOT", "DATA_DIR", "PARAMS_DIR", "NOTEBOOKS_DIR", "BOOK_DIR", "RESULTS_DIR", "DESIGNS_DIR", "results_dir"]

#: Repository root (the package is installed editable from a checkout).
ROOT = Path(__file__).resolve().parents[1]
DATA_DIR = ROOT / "data"
#: Parameter files of the named scenarios (paper, quick, test).
PARAMS_DIR = ROOT / "params"
#: Example design files (``handgrasp evaluate``).
DESIGNS_DIR = ROOT / "designs"
NOTEBOOKS_DIR = ROOT / "notebooks"
BOOK_DIR = ROOT / "book"
#: Study results (generated, git-ignored).  ``HANDGRASP_RESULTS`` overrides it.
RESULTS_DIR = Path(os.environ.get("HANDGRASP_RESULTS", ROOT / "results"))


def results_dir(config: str) -> Path:
    """Folder holding the study results of one named configuration (``paper``, ``quick``)."""
    return RESULTS_DIR / config
