"""Provenance of every figure and results file.

A provenance record says which code made a result (package version, git
commit and whether the tree had uncommitted changes), with which parameters
(a hash of their canonical JSON) and which seed.  It is stored in each results
file's metadata, in each saved figure's PNG metadata, and printed as a small
footer under each figure in the book.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from functools import lru_cache
from typing import Any, Mapping

import numpy as np

from .paths import CHECKOUT
from .version import __version__

__all__ = ["canonical_json", "params_hash", "git_state", "record", "footer"]


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float):
        # repr round-trips exactly, so equal floats hash equally
        return float(repr(obj))
    return obj


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no whitespace: equal parameters give equal text."""
    return json.dumps(_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def params_hash(params: Mapping[str, Any], length: int = 12) -> str:
    """Short SHA-256 of the canonical JSON of ``params``."""
    return hashlib.sha256(canonical_json(params).encode()).hexdigest()[:length]


@lru_cache(maxsize=1)
def git_state() -> dict[str, Any]:
    """``{"commit": sha or "unknown", "dirty": bool or None}`` of the checkout holding the package.

    An installed package (no checkout, :data:`handgrasp.paths.CHECKOUT` is None) is ``"unknown"``:
    a git repository around its site-packages (a venv inside some checkout) is not its source.
    """
    if CHECKOUT is None:
        return {"commit": "unknown", "dirty": None}
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=CHECKOUT, capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=CHECKOUT, capture_output=True, text=True, check=True, timeout=10,
        ).stdout
        return {"commit": commit, "dirty": bool(status.strip())}
    except (OSError, subprocess.SubprocessError):
        return {"commit": "unknown", "dirty": None}


def record(params: Mapping[str, Any], seed: int | None = None, **extra: Any) -> dict[str, Any]:
    """Provenance record for a result made with ``params`` and ``seed``.

    Parameters
    ----------
    params : mapping
        The parameters that determine the result (JSON-serialisable).
    seed : int, optional
        Root seed of the random streams, if any.
    **extra
        Further fields (e.g. ``notebook="fig1_human_hand"``, ``stage="montecarlo"``).
    """
    git = git_state()
    rec = {
        "package": "handgrasp",
        "version": __version__,
        "commit": git["commit"],
        "dirty": git["dirty"],
        "params_hash": params_hash(params),
        "seed": seed,
    }
    rec.update(_jsonable(extra))
    return rec


def footer(rec: Mapping[str, Any]) -> str:
    """One-line human-readable stamp, e.g. ``handgrasp 0.1.0 · 1a2b3c4 (dirty) · params 9f… · seed 7``."""
    commit = str(rec.get("commit", "unknown"))[:7]
    dirty = " (dirty)" if rec.get("dirty") else ""
    parts = [f"handgrasp {rec.get('version')}", f"commit {commit}{dirty}", f"params {rec.get('params_hash')}"]
    parts.append(f"seed {rec['seed']}" if rec.get("seed") is not None else "no randomness")
    for key in ("notebook", "stage"):
        if rec.get(key):
            parts.append(f"{key} {rec[key]}")
    return " · ".join(parts)
