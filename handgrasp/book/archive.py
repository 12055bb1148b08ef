"""``handgrasp archive`` (also ``handgrasp build --archive``): one dated, self-contained archive of the book.

The archive ``handgrasp-book-<date>-<commit>.tar.gz`` holds one folder of the same name with

* ``html/`` — the built book (open ``html/index.html``; it needs no network, and every download
  link points into ``html/_downloads/``); ready to publish as a static site (``.nojekyll`` included);
* ``results/<scenario>/`` — the study results the book shows (every stage's files with their
  provenance records; the per-seed studies behind the seed band are summarised in
  ``bands/bands.json`` and left out unless ``seed_studies=True``);
* ``data/`` — the published input data with their provenance records;
* ``notebooks/`` and ``params/`` — the notebooks and scenario files that made it;
* ``BUILD.json`` — commit, build time, scenario, verdict counts and test status of the build;
* ``SHA256SUMS`` — the SHA-256 of every other file, checkable with ``sha256sum -c SHA256SUMS``.

Next to the archive, ``<archive>.sha256`` holds the archive's own checksum. The archive is
deterministic for the same inputs: entries are sorted, owned by root and stamped with the build
time, and the gzip header carries no time.
"""

from __future__ import annotations

import datetime as _dt
import gzip
import hashlib
import io
import json
import os
import tarfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..paths import DATA_DIR, NOTEBOOKS_DIR, PARAMS_DIR, ROOT
from . import facts as hfacts
from .html import HTML_DIR
from .runner import BuildError

__all__ = ["archive", "archive_name", "verify_archive", "DEFAULT_OUT"]

#: Where archives go by default (git-ignored).
DEFAULT_OUT = ROOT / "artifacts"
_SKIP_NAMES = {".lock", ".DS_Store", "__pycache__", ".ipynb_checkpoints", "BUILD_FAILED.txt"}


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _files(root: Path, *, skip_dirs: tuple[str, ...] = ()) -> Iterator[Path]:
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if any(part in _SKIP_NAMES for part in rel.parts) or p.name.endswith(".tmp"):
            continue
        if any(rel.as_posix() == d or rel.as_posix().startswith(d + "/") for d in skip_dirs):
            continue
        if p.is_file() and not p.is_symlink():
            yield p


def archive_name(info: dict[str, Any]) -> str:
    """``handgrasp-book-<YYYY-MM-DD>-<commit7>[-dirty]`` from a build's ``hg-build.json``."""
    built = str(info.get("built") or "")
    try:
        day = _dt.datetime.fromisoformat(built).strftime("%Y-%m-%d")
    except ValueError:
        day = _dt.date.today().isoformat()
    commit = str(info.get("commit") or "unknown")[:7]
    return f"handgrasp-book-{day}-{commit}{'-dirty' if info.get('dirty') else ''}"


def _mtime(info: dict[str, Any]) -> int:
    try:
        return int(_dt.datetime.fromisoformat(str(info.get("built"))).timestamp())
    except (TypeError, ValueError):
        return 0


def archive(html_dir: str | os.PathLike = HTML_DIR, out_dir: str | os.PathLike = DEFAULT_OUT, *,
            seed_studies: bool = False, log: Callable[[str], None] = print) -> Path:
    """Write the archive of the built book; return its path (see the module docstring).

    Raises
    ------
    BuildError
        No complete built book (run ``handgrasp build``), or its results folder is gone.
    """
    html_dir, out_dir = Path(html_dir), Path(out_dir)
    if (html_dir / "BUILD_FAILED.txt").exists() or not (html_dir / "index.html").is_file():
        raise BuildError(f"no complete book in {html_dir}: run `handgrasp build` first")
    info = hfacts.read_build_info(html_dir)
    if not info:
        raise BuildError(f"{html_dir / hfacts.BUILD_JSON} is missing: rebuild the book with `handgrasp build`")
    try:
        facts = hfacts.read_facts()
    except FileNotFoundError as exc:
        raise BuildError(str(exc)) from None
    if hfacts.build_id(facts) != info.get("build"):
        raise BuildError("book/figures/book_facts.json belongs to another build than book/_build/html; "
                         "rebuild with `handgrasp build`")
    results = Path(facts["results_dir"])
    if not results.is_dir():
        raise BuildError(f"the results the book shows are gone ({results.name}); rerun `handgrasp build`")
    status_js = html_dir / hfacts.TEST_STATUS_JS
    status = {}
    if status_js.is_file():
        text = status_js.read_text()
        start = text.find("window.HG_TEST_STATUS = ")
        if start >= 0:
            line = text[start:].split("\n", 1)[0]
            try:
                status = json.loads(line.split("=", 1)[1].strip().rstrip(";"))
            except ValueError:
                status = {}
    name = archive_name(info)
    members: list[tuple[str, Path]] = []
    members += [(f"html/{p.relative_to(html_dir).as_posix()}", p) for p in _files(html_dir)]
    skip = () if seed_studies else ("bands/seeds",)
    members += [(f"results/{results.name}/{p.relative_to(results).as_posix()}", p)
                for p in _files(results, skip_dirs=skip)]
    members += [(f"data/{p.relative_to(DATA_DIR).as_posix()}", p) for p in _files(DATA_DIR)]
    members += [(f"notebooks/{p.name}", p) for p in sorted(NOTEBOOKS_DIR.glob("*.ipynb"))]
    members += [(f"params/{p.name}", p) for p in sorted(PARAMS_DIR.glob("*.yaml"))]
    build = {**info, "tests": status, "archived": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0)
             .isoformat(), "results": f"results/{results.name}", "seed_studies_included": seed_studies,
             "open": "html/index.html", "verify": "sha256sum -c SHA256SUMS"}
    extra = {"BUILD.json": (json.dumps(build, indent=1, sort_keys=True) + "\n").encode()}
    sums = [f"{_sha256(p)}  {arc}" for arc, p in members]
    sums += [f"{hashlib.sha256(data).hexdigest()}  {arc}" for arc, data in extra.items()]
    extra["SHA256SUMS"] = ("\n".join(sorted(sums, key=lambda s: s.split("  ", 1)[1])) + "\n").encode()

    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{name}.tar.gz"
    tmp = target.with_name(target.name + ".tmp")
    mtime = _mtime(info)

    def _info(arcname: str, size: int) -> tarfile.TarInfo:
        ti = tarfile.TarInfo(f"{name}/{arcname}")
        ti.size, ti.mtime, ti.mode = size, mtime, 0o644
        ti.uid = ti.gid = 0
        ti.uname = ti.gname = "root"
        return ti

    with open(tmp, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0, filename="") as gz, \
            tarfile.open(fileobj=gz, mode="w", format=tarfile.PAX_FORMAT) as tar:
        for arc, data in sorted(extra.items()):
            tar.addfile(_info(arc, len(data)), io.BytesIO(data))
        for arc, path in sorted(members):
            with open(path, "rb") as fh:
                tar.addfile(_info(arc, path.stat().st_size), fh)
    os.replace(tmp, target)
    digest = _sha256(target)
    (out_dir / f"{target.name}.sha256").write_text(f"{digest}  {target.name}\n")
    log(f"handgrasp archive: {target} ({target.stat().st_size / 1e6:.1f} MB, {len(members) + 2} files; "
        f"sha256 {digest[:16]}…)")
    return target


def verify_archive(path: str | os.PathLike) -> dict[str, Any]:
    """Check every file of an archive against its ``SHA256SUMS``; return ``BUILD.json``.

    Raises
    ------
    ValueError
        A file whose checksum does not match, a listed file missing, or an unlisted file.
    """
    with tarfile.open(path, "r:gz") as tar:
        files = {m.name.split("/", 1)[1]: tar.extractfile(m).read() for m in tar.getmembers() if m.isfile()}
    if "SHA256SUMS" not in files:
        raise ValueError(f"{path}: no SHA256SUMS")
    listed = {}
    for line in files["SHA256SUMS"].decode().splitlines():
        digest, name = line.split("  ", 1)
        listed[name] = digest
    problems = [n for n, d in listed.items() if n not in files or hashlib.sha256(files[n]).hexdigest() != d]
    problems += [f"{n} (not listed)" for n in files if n not in listed and n != "SHA256SUMS"]
    if problems:
        raise ValueError(f"{path}: checksum mismatch or missing: {', '.join(problems[:10])}")
    return json.loads(files["BUILD.json"])
