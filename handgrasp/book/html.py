"""Building the HTML book with Jupyter Book 1.x (warnings as errors, never a half-built book)."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from ..paths import BOOK_DIR, ROOT
from .runner import BuildError, now

__all__ = ["HTML_DIR", "build_html"]

#: Where ``jupyter-book build`` writes the HTML (``index.html`` is the entry page).
HTML_DIR = BOOK_DIR / "_build" / "html"


def _jupyter_book() -> str:
    exe = Path(sys.executable).parent / "jupyter-book"
    if exe.exists():
        return str(exe)
    found = shutil.which("jupyter-book")
    if not found:
        raise BuildError("jupyter-book is not installed in this environment (run the README's setup command)")
    return found


def build_html(book_dir: str | os.PathLike = BOOK_DIR, *, full: bool = True,
               log: Callable[[str], None] = print) -> float:
    """``jupyter-book build book --builder html -W -n --keep-going``; return wall seconds.

    On failure the built site is marked as failed (its ``index.html`` is removed and
    ``BUILD_FAILED.txt`` written), so a stale or half-built book never looks complete.
    """
    book_dir = Path(book_dir)
    html = book_dir / "_build" / "html"
    cmd = [_jupyter_book(), "build", str(book_dir), "--builder", "html", "-W", "-n", "--keep-going"]
    if full:
        cmd.append("--all")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    marker = html / "BUILD_FAILED.txt"
    if proc.returncode != 0:
        if proc.returncode < 0 and -proc.returncode == signal.SIGINT:
            raise KeyboardInterrupt
        lines = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr).strip().splitlines()
        problems = [ln for ln in lines if "WARNING" in ln or "ERROR" in ln or "Error" in ln]
        html.mkdir(parents=True, exist_ok=True)
        (html / "index.html").unlink(missing_ok=True)
        marker.write_text(
            f"The last book build failed ({now()}); this folder is NOT a complete book.\n"
            f"Command: {' '.join(cmd)}\n\n" + "\n".join(lines[-200:]) + "\n"
        )
        detail = "\n".join(problems[-20:] or lines[-30:])
        raise BuildError(
            f"jupyter-book build failed (rc={proc.returncode}); book/_build/html is marked failed "
            f"(index.html removed, see {marker})\n{detail}",
            figures_updated=True,
        )
    marker.unlink(missing_ok=True)
    log(f"  book built in {seconds:.1f} s → {html / 'index.html'}")
    return seconds
