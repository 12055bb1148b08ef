"""Where things live, resolved from the package, never from the working directory.

papermill, nbval and the book run kernels in different working directories, so every data or
results path goes through these constants.

The input files (``data/``, ``params/``, ``designs/``) are package data: they are read through
:mod:`importlib.resources` from ``handgrasp/_resources/``, which in a checkout (and so in an
editable install) holds symbolic links to the repository's top-level folders, the one copy, and in a
wheel or a regular ``pip install`` the files themselves (a build follows the links). The notebooks
and the book exist only in a checkout (:data:`CHECKOUT`): ``handgrasp build``, ``archive`` and
``pin`` call :func:`require_checkout`.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from .errors import HandgraspError

__all__ = ["ROOT", "CHECKOUT", "DATA_DIR", "PARAMS_DIR", "NOTEBOOKS_DIR", "BOOK_DIR", "RESULTS_DIR", "DESIGNS_DIR",
           "results_dir", "resource_dir", "require_checkout", "CheckoutRequiredError"]


class CheckoutRequiredError(HandgraspError):
    """A command needs the repository (notebooks, book) but the package was installed without one."""


#: The folder above the package: the repository root in a checkout, ``site-packages`` in an install.
ROOT = Path(__file__).resolve().parents[1]


def _is_checkout(root: Path) -> bool:
    return (root / "pyproject.toml").is_file() and (root / "notebooks").is_dir() and (root / "book").is_dir()


#: The repository root when the package runs from a checkout (or an editable install), else None.
CHECKOUT: Path | None = ROOT if _is_checkout(ROOT) else None


def resource_dir(name: str) -> Path:
    """A folder of package data (``data``, ``params``, ``designs``), as a real path.

    Raises
    ------
    HandgraspError
        The installation lacks it (a broken install, or a package imported from a zip file).
    """
    folder = resources.files(__package__ or "handgrasp").joinpath("_resources", name)
    if not isinstance(folder, Path) or not folder.is_dir():
        raise HandgraspError(f"the package data folder {name}/ is missing from this handgrasp installation "
                             f"({folder}); reinstall the package (pip install handgrasp, or -e . in a checkout)")
    return folder.resolve()  # in a checkout: the repository's own folder, so paths read as before


DATA_DIR = resource_dir("data")
#: Parameter files of the named scenarios (paper, quick, test).
PARAMS_DIR = resource_dir("params")
#: Example design files (``handgrasp evaluate``).
DESIGNS_DIR = resource_dir("designs")
NOTEBOOKS_DIR = ROOT / "notebooks"
BOOK_DIR = ROOT / "book"
#: Study results (generated, git-ignored): ``results/`` of the checkout, or of the current folder when
#: the package is installed without one. ``HANDGRASP_RESULTS`` overrides both.
RESULTS_DIR = Path(os.environ.get("HANDGRASP_RESULTS") or (CHECKOUT or Path.cwd()) / "results").absolute()


def results_dir(config: str) -> Path:
    """Folder holding the study results of one named configuration (``paper``, ``quick``)."""
    return RESULTS_DIR / config


def require_checkout(what: str) -> Path:
    """The repository root, or a one-line :class:`CheckoutRequiredError` naming ``what`` needs it."""
    if CHECKOUT is None:
        raise CheckoutRequiredError(f"{what} needs a source checkout of handgrasp (its notebooks/ and book/), but "
                                    f"this installation ({ROOT / 'handgrasp'}) has none: clone the repository and "
                                    "run it there; human, evaluate, study, search and params work anywhere")
    return CHECKOUT
