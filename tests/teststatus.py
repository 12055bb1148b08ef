"""The test run's result for the built book's tests badge (``_static/hg-test-status.js``).

:class:`RunStatus` is a pytest plugin registered by ``conftest.py`` in the process that reports the
run: the only process without pytest-xdist, the controller with it (workers send it every report),
so the counts are those of the whole run whichever way it is spread over cores. At the end of a
session that ran the built-book checks it writes the counts for the build it tested, and the same
record to ``artifacts/test-status.json``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from handgrasp.book import facts as hfacts
from handgrasp.paths import ROOT

#: The checks whose run ties a test result to a build: without them the run says nothing of the book.
BOOK_CHECKS = "tests/test_book_html.py"


class RunStatus:
    """The plugin: counts every report of the run, then writes the badge script at the end of the session."""

    def __init__(self, html: Path, config: Any, artifacts: Path = ROOT / "artifacts") -> None:
        self.html, self.config, self.artifacts = html, config, artifacts
        self.counts = {"passed": 0, "failed": 0, "skipped": 0, "error": 0}
        self.book_checked = False

    def pytest_runtest_logreport(self, report: Any) -> None:
        if report.when == "call" or (report.when == "setup" and report.outcome != "passed"):
            key = {"passed": "passed", "failed": "failed" if report.when == "call" else "error",
                   "skipped": "skipped"}[report.outcome]
            self.counts[key] += 1
            self.book_checked = self.book_checked or report.nodeid.startswith(BOOK_CHECKS)

    def pytest_sessionfinish(self, session: Any, exitstatus: int) -> None:
        info = hfacts.read_build_info(self.html)
        # a failed build's checks say nothing of the pages left from an earlier one
        if not info or not self.book_checked or (self.html / "BUILD_FAILED.txt").exists():
            return
        from handgrasp.provenance import git_state

        c = self.counts
        total = sum(c.values())
        ok = int(exitstatus) == 0 and not c["failed"] and not c["error"]
        args = " ".join(str(a) for a in self.config.invocation_params.args) or "(all of tests/ and notebooks/)"
        commit = git_state()["commit"]
        same = str(commit)[:12] == str(info.get("commit"))[:12]
        text = (f"{'passed' if ok else 'FAILED'}: {c['passed']}/{total}"
                + (f", {c['failed'] + c['error']} failed" if not ok else "")
                + ("" if same else f" (code at {str(commit)[:7]})"))
        status = {"build": info["build"], "state": "passed" if ok else "failed", "text": text,
                  "title": f"pytest {args}; {c}", "counts": c, "commit": commit, "exitstatus": int(exitstatus)}
        hfacts.write_test_status(self.html, status)
        out = self.artifacts / "test-status.json"
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(status, indent=1, sort_keys=True) + "\n")
