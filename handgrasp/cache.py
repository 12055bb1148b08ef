"""Content-addressed stage cache and checkpoints of the study (style.md §4, items 9 and 11).

A stage's **key** is the SHA-256 of the canonical JSON of

* the stage name,
* the stage's parameters (only those it depends on),
* the seed,
* the library source: the SHA-256 of every ``handgrasp/**/*.py`` file except those that only
  draw or route commands (:data:`SOURCE_EXCLUDE`: recolouring a plot must not rerun the MCMC),
* the SHA-256 of every file in ``data/``,
* the keys of the upstream stages.

Each finished stage folder holds a ``manifest.json`` (written last, atomically, checksummed)
listing its inputs and output files. A stage is *cached* when the manifest reads back valid,
its key equals the expected key and every listed output passes
:func:`handgrasp.storage.read_result`. Otherwise :func:`status` says why it must be recomputed:
no results yet, parameters changed (with the old → new values), library source changed (with
the files), data changed, an upstream stage changed, or a results file is corrupted.

Checkpoints of an unfinished stage live in ``<stage>/.checkpoints/<key>/``: a checkpoint made
under another key is never reused. They are deleted once the stage's manifest is written.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path
from typing import Any, Mapping

from . import faults
from .errors import ResultsFileError
from .paths import DATA_DIR
from .provenance import canonical_json, record
from .storage import read_json, read_result, write_json

__all__ = [
    "SOURCE_EXCLUDE",
    "source_hashes",
    "data_hashes",
    "stage_key",
    "inputs",
    "status",
    "write_manifest",
    "Checkpoints",
]

PACKAGE_DIR = Path(__file__).resolve().parent

#: Package files that cannot change a study result: figures, the book runner, the CLI router, and
#: ``assumptions.py``, which only reads the study's results and reruns small side studies of its own.
SOURCE_EXCLUDE = ("plotting/", "book.py", "cli.py", "__main__.py", "assumptions.py")

#: Files in ``data/`` that describe rather than feed the computation.
DATA_EXCLUDE = ("README.md",)

MANIFEST = "manifest.json"


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def source_hashes(package_dir: Path = PACKAGE_DIR) -> dict[str, str]:
    """``{relative path: sha256}`` of the package's Python sources that can change results."""
    out = {}
    for p in sorted(package_dir.rglob("*.py")):
        rel = p.relative_to(package_dir).as_posix()
        if any(rel.startswith(x) for x in SOURCE_EXCLUDE):
            continue
        out[rel] = _sha(p)
    return out


def data_hashes(data_dir: Path = DATA_DIR) -> dict[str, str]:
    """``{file name: sha256}`` of every file under ``data/``."""
    if not data_dir.is_dir():
        return {}
    return {p.relative_to(data_dir).as_posix(): _sha(p) for p in sorted(data_dir.rglob("*"))
            if p.is_file() and p.name not in DATA_EXCLUDE}


def inputs(stage: str, params: Mapping[str, Any], seed: int | None, upstream: Mapping[str, str],
           sources: Mapping[str, str] | None = None, data: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Everything a stage's key is made of, as a JSON-serialisable dict."""
    return {
        "stage": stage,
        "params": dict(params),
        "seed": seed,
        "sources": dict(source_hashes() if sources is None else sources),
        "data": dict(data_hashes() if data is None else data),
        "upstream": dict(upstream),
    }


def stage_key(inp: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of :func:`inputs`."""
    return hashlib.sha256(canonical_json(inp).encode()).hexdigest()


def _diff(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    out = []
    for k in sorted(set(old) | set(new)):
        if k not in old:
            out.append(f"{k} added")
        elif k not in new:
            out.append(f"{k} removed")
        elif canonical_json(old[k]) != canonical_json(new[k]):
            out.append(f"{k} {old[k]!r} → {new[k]!r}")
    return out


def status(stage_dir: Path, inp: Mapping[str, Any]) -> tuple[bool, str]:
    """Is the stage in ``stage_dir`` cached for inputs ``inp``? ``(True, "cached (key …)")`` or ``(False, reason)``."""
    key = stage_key(inp)
    mpath = Path(stage_dir) / MANIFEST
    if not mpath.exists():
        return False, "no results yet"
    try:
        man, _ = read_json(mpath)
    except ResultsFileError as exc:
        return False, f"results file corrupted: {exc}"
    if man.get("key") != key:
        old = man.get("inputs", {})
        reasons = []
        d = _diff(old.get("params", {}), inp["params"])
        if d:
            reasons.append("parameters changed (" + "; ".join(d) + ")")
        if old.get("seed") != inp["seed"]:
            reasons.append(f"seed changed ({old.get('seed')} → {inp['seed']})")
        d = _diff(old.get("sources", {}), inp["sources"])
        if d:
            reasons.append("library source changed (" + ", ".join(x.split(" ")[0] for x in d) + ")")
        d = _diff(old.get("data", {}), inp["data"])
        if d:
            reasons.append("data changed (" + ", ".join(x.split(" ")[0] for x in d) + ")")
        d = _diff(old.get("upstream", {}), inp["upstream"])
        if d:
            reasons.append("upstream changed (" + ", ".join(x.split(" ")[0] for x in d) + ")")
        return False, "; ".join(reasons) or "key changed"
    for name in man.get("files", []):
        try:
            read_result(Path(stage_dir) / name)
        except ResultsFileError as exc:
            return False, f"results file corrupted: {exc}"
    return True, f"cached (key {key[:8]}…)"


def write_manifest(stage_dir: Path, inp: Mapping[str, Any], files: list[str]) -> str:
    """Record a finished stage (after its outputs are written); return its key."""
    key = stage_key(inp)
    man = {"stage": inp["stage"], "key": key, "files": sorted(files), "inputs": dict(inp)}
    write_json(Path(stage_dir) / MANIFEST, man, record(inp["params"], inp["seed"], stage=inp["stage"], key=key))
    return key


class Checkpoints:
    """Atomic, checksummed JSON checkpoints of one stage run, scoped by its key.

    Parameters
    ----------
    stage_dir : Path
        The stage's results folder.
    key : str
        The stage key; checkpoints live in ``stage_dir/.checkpoints/<key[:16]>/``.
    """

    def __init__(self, stage_dir: Path, key: str, log=None):
        self.stage = Path(stage_dir).name
        self.root = Path(stage_dir) / ".checkpoints"
        self.dir = self.root / key[:16]
        self.key = key
        self.log = log

    def path(self, name: str) -> Path:
        return self.dir / f"{name}.json"

    def save(self, name: str, obj: Any) -> None:
        write_json(self.path(name), obj, {"stage_key": self.key, "checkpoint": name})
        faults.after_checkpoint(self.stage, name)

    def load(self, name: str) -> Any | None:
        """The checkpoint ``name``, or None if absent; a corrupted one is reported and ignored."""
        p = self.path(name)
        if not p.exists():
            return None
        try:
            obj, _ = read_json(p)
        except ResultsFileError as exc:
            if self.log:
                self.log(f"  checkpoint {name} ignored: {exc}")
            return None
        return obj

    def discard(self, name: str) -> None:
        for p in (self.path(name), self.path(name).with_name(self.path(name).name + ".meta.json")):
            p.unlink(missing_ok=True)

    def clear(self) -> None:
        """Remove every checkpoint of the stage (all keys)."""
        shutil.rmtree(self.root, ignore_errors=True)
