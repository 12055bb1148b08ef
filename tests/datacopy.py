"""Editable copies of data files, shared by the data-file tests (imported by them; not a test file)."""

from __future__ import annotations

import shutil
from pathlib import Path

from handgrasp.paths import DATA_DIR


def copy_data(folder: Path, stems: tuple[str, ...]) -> Path:
    """``folder`` holding a copy of each ``<stem>.csv`` of ``data/`` and its provenance record."""
    for stem in stems:
        for suffix in (".csv", ".provenance.json"):
            shutil.copy(DATA_DIR / f"{stem}{suffix}", folder / f"{stem}{suffix}")
    return folder


def edit(path: Path, old: str, new: str) -> None:
    """Replace the first ``old`` in the file by ``new`` (``old`` must be there: a test edits what it means to)."""
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))
