"""A book page's own computations, remembered: computed once per code, data and arguments.

The sensitivity and calibration pages run experiments that are not stages of a study (Monte Carlo
runs under other modelling choices, the Fig. 9 comparison of two readings). The build executes each
page once and the notebook tests execute it again, and a reader rerunning a page with another
figure parameter should not wait for them again. :func:`remembered` computes such a call once and
reads it back afterwards, for as long as the code the function runs
(:func:`handgrasp.cache.code_sources`), the files under ``data/``, the arguments and the numpy,
pandas and Python versions are the same; anything else is a new key, so a remembered value is
never stale.

Values are kept in ``<results>/.remembered/<module>.<function>/<key>.pickle`` (atomically, with a
checksummed provenance sidecar, as every results file). The value returned is always the one read
back from that file, so a first and a later call give the same objects.
"""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pandas as pd

from . import cache
from .errors import ParameterError, ResultsFileError
from .paths import RESULTS_DIR
from .provenance import canonical_json, record
from .storage import read_result, write_result

__all__ = ["remembered", "REMEMBERED_DIR", "NOT_KEYS"]

T = TypeVar("T")

#: Folder of the remembered values, under the results folder.
REMEMBERED_DIR = ".remembered"
#: Arguments that do not change a result (results do not depend on the number of workers).
NOT_KEYS = ("workers",)


def _plain(name: str, value: Any) -> Any:
    """The JSON-able form of an argument (settings objects by their fields), or a named error."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"type": type(value).__qualname__,
                **{f.name: _plain(name, getattr(value, f.name)) for f in dataclasses.fields(value)}}
    if isinstance(value, Mapping):
        return {str(k): _plain(name, v) for k, v in value.items()}
    if isinstance(value, (list, tuple, range)):
        return [_plain(name, v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise ParameterError(f"remembered: argument {name!r} of type {type(value).__name__} cannot be part of a key; "
                         "allowed: numbers, strings, None, sequences, mappings and settings objects")


def key_of(fn: Callable[..., Any], kwargs: Mapping[str, Any]) -> str:
    """The key of ``fn(**kwargs)``: SHA-256 of its code, the data, the arguments and the versions."""
    args = {k: _plain(k, v) for k, v in kwargs.items() if k not in NOT_KEYS}
    return hashlib.sha256(canonical_json({
        "function": f"{fn.__module__}.{fn.__qualname__}", "arguments": args, "sources": cache.code_sources(fn),
        "data": cache.data_hashes(), "python": sys.version.split()[0], "numpy": np.__version__,
        "pandas": pd.__version__}).encode()).hexdigest()


def path_of(fn: Callable[..., Any], kwargs: Mapping[str, Any], results: Path | None = None) -> Path:
    """The file that holds (or will hold) ``fn(**kwargs)``."""
    root = RESULTS_DIR if results is None else Path(results)
    return root / REMEMBERED_DIR / f"{fn.__module__}.{fn.__qualname__}" / f"{key_of(fn, kwargs)}.pickle"


def remembered(fn: Callable[..., T], /, *, results: Path | None = None, **kwargs: Any) -> T:
    """``fn(**kwargs)``, computed once and then read back (see the module's description).

    Parameters
    ----------
    fn : callable
        A function of the package, pure in its arguments.
    results : path, optional
        The results folder holding the remembered values (default that of the studies).
    **kwargs
        Its arguments, by name: numbers, strings, None, sequences, mappings and settings objects
        (:class:`handgrasp.settings.GraspModel`, :class:`~handgrasp.settings.ContactGeometry`).
        ``workers`` is passed on but not part of the key.

    Raises
    ------
    ParameterError
        An argument that cannot be part of a key (named), before anything is computed.
    """
    path = path_of(fn, kwargs, results)
    try:
        data, _ = read_result(path)
    except ResultsFileError:  # not computed yet, or damaged: computed (again)
        value = fn(**kwargs)
        data = pickle.dumps(value, protocol=5)
        write_result(path, data, record({k: _plain(k, v) for k, v in kwargs.items() if k not in NOT_KEYS},
                                        function=f"{fn.__module__}.{fn.__qualname__}"))
    out: T = pickle.loads(data)
    return out
