"""Atomic, checksummed results files.

Every results file ``X`` is written to a temporary file in the same folder and
renamed into place (``os.replace`` is atomic on POSIX), then a sidecar
``X.meta.json`` records its SHA-256, size and provenance.  Reading verifies
the checksum, so a truncated or corrupted file is *detected* and reported as
:class:`~handgrasp.errors.ResultsFileError` instead of being read as valid.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping

import pandas as pd

from .errors import ResultsFileError

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "ensure_writable_dir",
    "write_result",
    "read_result",
    "write_json",
    "read_json",
    "write_table",
    "read_table",
    "meta_path",
    "is_valid",
]


def meta_path(path: Path | str) -> Path:
    """The metadata sidecar ``X.meta.json`` of a results file ``X``."""
    path = Path(path)
    return path.with_name(path.name + ".meta.json")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old or the new file, never half.

    The file gets the normal permissions of a new file (``0o666`` minus the umask), not the
    ``0o600`` of a temporary file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path: Path | str, text: str) -> None:
    """:func:`atomic_write_bytes` of UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"))


def ensure_writable_dir(path: Path | str) -> Path:
    """Create ``path`` (and parents) if needed and check that files can be written in it.

    Raises
    ------
    OSError
        ``path`` names an existing file (``NotADirectoryError``), or it cannot be created or
        written (e.g. a read-only folder): with the path in the message, before any work starts.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "not a folder (it is an existing file)", str(path))
    path.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".write-test.", dir=path)
    os.close(fd)
    os.unlink(tmp)
    return path


def write_result(path: Path | str, data: bytes, provenance: Mapping[str, Any]) -> Path:
    """Write ``data`` atomically with a checksummed metadata sidecar; return ``path``.

    The data file is replaced first and the sidecar second, so a crash in between
    leaves a checksum mismatch, which :func:`read_result` detects.
    """
    path = Path(path)
    meta = {
        "file": path.name,
        "sha256": hashlib.sha256(data).hexdigest(),
        "bytes": len(data),
        "provenance": dict(provenance),
    }
    atomic_write_bytes(path, data)
    atomic_write_bytes(meta_path(path), (json.dumps(meta, indent=1, sort_keys=True) + "\n").encode())
    return path


def read_result(path: Path | str) -> tuple[bytes, dict[str, Any]]:
    """Read a file written by :func:`write_result` and verify it.

    Returns
    -------
    data : bytes
    meta : dict
        The sidecar, with ``meta["provenance"]``.

    Raises
    ------
    ResultsFileError
        If the file or its sidecar is missing, unreadable, or the checksum/size differ.
    """
    path = Path(path)
    mpath = meta_path(path)
    try:
        meta = json.loads(mpath.read_text())
        data = path.read_bytes()
    except FileNotFoundError as exc:
        raise ResultsFileError(f"results file {path} or its metadata {mpath.name} is missing") from exc
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ResultsFileError(f"metadata {mpath} is unreadable: {exc}") from exc
    if not isinstance(meta, dict) or "sha256" not in meta:
        raise ResultsFileError(f"metadata {mpath} has no checksum")
    digest = hashlib.sha256(data).hexdigest()
    if len(data) != meta.get("bytes") or digest != meta["sha256"]:
        raise ResultsFileError(
            f"results file {path} is truncated or corrupted: {len(data)} bytes with sha256 "
            f"{digest[:12]}…, metadata expects {meta.get('bytes')} bytes with {str(meta['sha256'])[:12]}…"
        )
    return data, meta


def is_valid(path: Path | str) -> bool:
    """``True`` if ``path`` exists and passes :func:`read_result`'s checks."""
    try:
        read_result(path)
    except ResultsFileError:
        return False
    return True


def write_json(path: Path | str, obj: Any, provenance: Mapping[str, Any], compact: bool = False) -> Path:
    """Write ``obj`` as JSON (no NaN) with a checksummed provenance sidecar.

    Indented for a person to read; ``compact`` for machine-only files such as checkpoints: one line
    without spaces, written by the json module's C encoder (indentation makes it fall back to its
    pure-Python one, which dominated the chains' checkpoint time). Both round-trip every float exactly.
    """
    if compact:
        text = json.dumps(obj, separators=(",", ":"), sort_keys=True, allow_nan=False) + "\n"
    else:
        text = json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n"
    return write_result(path, text.encode(), provenance)


def read_json(path: Path | str) -> tuple[Any, dict[str, Any]]:
    """A JSON results file and its sidecar, verified (:func:`read_result`)."""
    data, meta = read_result(path)
    return json.loads(data), meta


def write_table(path: Path | str, df: pd.DataFrame, provenance: Mapping[str, Any]) -> Path:
    """Write a tidy table as CSV (floats in round-trip precision) with provenance."""
    buf = io.StringIO()
    df.to_csv(buf, index=False, float_format="%.17g", lineterminator="\n")
    return write_result(path, buf.getvalue().encode(), provenance)


def read_table(path: Path | str) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A CSV results table and its sidecar, verified (:func:`read_result`)."""
    data, meta = read_result(path)
    return pd.read_csv(io.BytesIO(data)), meta
