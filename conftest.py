"""Repository-wide pytest hooks: skips under strict mode (verification/strict.py).

With INCLINO_STRICT=1 (CI, .ci/run) a skipped test, a test module skipped
at import (pytest.importorskip) or at collection (pytestmark skipif) is a
failure that names the test and the reason. Without it, skips stay skips
and are listed loudly at the end of the run.
"""

from __future__ import annotations

from collections.abc import Generator

import pytest
from _pytest.terminal import TerminalReporter
from inclino.verification.strict import ENV, strict


def _reason(longrepr: object) -> str:
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2])
    return str(longrepr)


def _fail_skip(report: pytest.TestReport | pytest.CollectReport, what: str) -> None:
    report.outcome = "failed"
    report.longrepr = (f"{ENV}=1: a skip is a failure: {what} was skipped: "
                       f"{_reason(report.longrepr)}")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Generator[None]:
    outcome = yield
    report = outcome.get_result()
    if report.skipped and strict() and not hasattr(report, "wasxfail"):
        _fail_skip(report, item.nodeid)


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> Generator[None]:
    outcome = yield
    report = outcome.get_result()
    if report.skipped and strict():
        _fail_skip(report, collector.nodeid)


def pytest_terminal_summary(terminalreporter: TerminalReporter, exitstatus: int,
                            config: pytest.Config) -> None:
    skips = terminalreporter.stats.get("skipped", [])
    if not skips:
        return
    terminalreporter.section(f"{len(skips)} SKIPPED (not run; with {ENV}=1 each one fails)",
                             sep="!", red=True, bold=True)
    for rep in skips:
        terminalreporter.write_line(f"SKIPPED {rep.nodeid}: {_reason(rep.longrepr)}", red=True)
