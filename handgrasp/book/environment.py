"""The book's environment page: locked versus installed packages, platform, build timings."""

from __future__ import annotations

import json
import os
import platform
import re
import sys
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd

from ..paths import ROOT
from ..provenance import git_state
from ..version import __version__
from .pinning import FIGURES_DIR
from .runner import BUILD_TIMES_ENV

__all__ = ["read_lock", "package_table", "lock_check", "platform_info", "read_build_times", "build_times_table"]


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def read_lock(path: str | os.PathLike = ROOT / "environment.lock") -> dict[str, str]:
    """``{normalised package name: version}`` of the ``name==version`` lines of a hashed lock."""
    out: dict[str, str] = {}
    for line in Path(path).read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(\[[^\]]*\])?==([^\s;\\]+)", line)
        if m:
            out[_norm(m.group(1))] = m.group(3)
    return out


def _installed() -> dict[str, str]:
    return {_norm(d.metadata["Name"]): d.version for d in metadata.distributions() if d.metadata["Name"]}


def _imported() -> set[str]:
    top = {m.split(".")[0] for m in list(sys.modules)}
    dists = metadata.packages_distributions()
    return {_norm(d) for t in top for d in dists.get(t, [])}


def package_table(show_all: bool = False, lock: str | os.PathLike = ROOT / "environment.lock"):
    """Table (pandas DataFrame) of locked packages: locked version, installed version, imported now.

    Parameters
    ----------
    show_all : bool
        ``False``: only the packages imported in this Python process (the ones the
        notebooks actually used); ``True``: every package of the lock.
    """
    locked, installed, imported = read_lock(lock), _installed(), _imported()
    rows = []
    for name in sorted(locked):
        if not show_all and name not in imported:
            continue
        have = installed.get(name)
        rows.append(
            {
                "package": name,
                "locked": locked[name],
                "installed": have or "missing",
                "matches lock": have == locked[name],
                "imported": name in imported,
            }
        )
    return pd.DataFrame(rows).set_index("package")


def lock_check(lock: str | os.PathLike = ROOT / "environment.lock") -> dict[str, int]:
    """Counts for the pinned key numbers: locked packages, how many are missing or at another version."""
    locked, installed = read_lock(lock), _installed()
    missing = sum(1 for n in locked if n not in installed)
    mismatched = sum(1 for n, v in locked.items() if n in installed and installed[n] != v)
    return {"locked_packages": len(locked), "locked_missing": missing, "locked_mismatched": mismatched}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _shown_path(path: str) -> str:
    """A path as a reader may see it: relative to the repository, never the building machine's."""
    p = Path(path)
    try:
        return p.relative_to(ROOT).as_posix()
    except ValueError:
        return p.name


def platform_info() -> dict[str, Any]:
    """Python, operating system, CPU and git state of the process that ran the notebooks."""
    git = git_state()
    return {
        "handgrasp": __version__,
        "git commit": git["commit"],
        "uncommitted changes (dirty)": git["dirty"],
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "python executable": _shown_path(sys.executable),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": _cpu_model(),
        "logical cpus": os.cpu_count(),
    }


def read_build_times(path: str | os.PathLike | None = None) -> dict[str, Any]:
    """The current build's record: ``$HANDGRASP_BUILD_TIMES`` during a build, else ``book/figures/build_times.json``.

    Returns ``{}`` when no build has run yet (e.g. the notebook run by hand or by nbval).
    """
    p = Path(path or os.environ.get(BUILD_TIMES_ENV) or FIGURES_DIR / "build_times.json")
    if not p.exists():
        return {}
    return json.loads(p.read_text())


def build_times_table(info: Mapping[str, Any], digits: int = 1):
    """Per-notebook wall time and parameters of a build record (pandas DataFrame)."""
    rows = []
    study = info.get("study") or {}
    if study.get("ran"):
        rows.append({"step": f"study ({study.get('scenario')})", "seconds": round(float(study["seconds"]), digits),
                     "parameters": ""})
    for name, nb in info.get("notebooks", {}).items():
        params = nb.get("parameters") or {}
        scenario = str(params.get("scenario", "paper"))
        if "/" in scenario or scenario.endswith((".yaml", ".yml")):
            scenario = _shown_path(scenario)  # a parameter file: never the building machine's path
        rows.append(
            {
                "step": name,
                "seconds": round(float(nb["seconds"]), digits),
                "parameters": ", ".join(f"{k}={v!r}" for k, v in params.items() if k != "scenario")
                or f"scenario {scenario}",
            }
        )
    if not rows:
        note = "(no earlier step in this build)" if info else "(no build record: run `handgrasp build`)"
        return pd.DataFrame({"step": [note], "seconds": [None], "parameters": [""]}).set_index("step")
    return pd.DataFrame(rows).set_index("step")
