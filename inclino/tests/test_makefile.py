"""The Makefile in parts (Makefile + mk/*.mk): every target defined once, every
.PHONY target listed by `make help` with one line."""

from __future__ import annotations

import fnmatch
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MAKE = shutil.which("make")

pytestmark = pytest.mark.skipif(MAKE is None, reason="no make")

# A rule's head: not indented (recipes and continuations are), not a comment,
# targets before a single or double colon that does not start an assignment.
_RULE = re.compile(r"^(?P<targets>[^\s#=:][^#=:]*?)\s*::?(?!=)")


def _makefiles() -> list[Path]:
    return [ROOT / "Makefile", *sorted((ROOT / "mk").glob("*.mk"))]


def _rule_heads(path: Path) -> list[tuple[str, int]]:
    """(target, line) of every rule head in one makefile, outside define blocks."""
    heads: list[tuple[str, int]] = []
    in_define = False
    continued = False
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        was_continued, continued = continued, line.endswith("\\")
        if was_continued:
            continue
        word = line.split(maxsplit=1)[0] if line.strip() else ""
        if word == "define":
            in_define = True
        elif word == "endef":
            in_define = False
        if in_define or line.startswith("\t"):
            continue
        match = _RULE.match(line)
        if match is None or word in {"ifeq", "ifneq", "ifdef", "ifndef", "else", "endif"}:
            continue
        for target in match.group("targets").split():
            if not target.startswith("."):
                heads.append((target, number))
    return heads


def _make(*args: str) -> str:
    result = subprocess.run(
        [MAKE, "--no-print-directory", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    return result.stdout


def _phony_targets() -> set[str]:
    phony: set[str] = set()
    for line in _make("-qp").splitlines():
        if line.startswith(".PHONY:"):
            phony.update(line.split(":", 1)[1].split())
    return phony


def test_rule_heads_are_found() -> None:
    heads = {t for path in _makefiles() for t, _ in _rule_heads(path)}
    # a few that must be there, from different parts (guards the parser itself)
    assert {"all", "test", "setup", "generate", "c-test", "docs", "fmu", "help"} <= heads
    assert "MAIN_JOB" not in heads and "XC16_CC" not in heads


def test_every_target_is_defined_once() -> None:
    seen: dict[str, str] = {}
    twice: list[str] = []
    for path in _makefiles():
        for target, number in _rule_heads(path):
            where = f"{path.relative_to(ROOT)}:{number}"
            if target in seen:
                twice.append(f"{target}: {seen[target]} and {where}")
            else:
                seen[target] = where
    assert not twice, "targets defined more than once:\n" + "\n".join(twice)


def test_help_lists_every_phony_target_once() -> None:
    lines = [line.split() for line in _make("help").splitlines() if line.strip()]
    names = [words[0] for words in lines]
    assert all(len(words) >= 2 for words in lines), "a help line without a description"
    assert len(names) == len(set(names)), f"listed twice: {names}"
    phony = _phony_targets()
    assert {"all", "test", "help", "generate", "verify", "docs", "fmu", "retune"} <= phony

    def listed(target: str) -> list[str]:
        return [n for n in names if fnmatch.fnmatchcase(target, n.replace("%", "*"))]

    missing = sorted(t for t in phony if not listed(t))
    assert not missing, f".PHONY targets without a `## target: text` help line: {missing}"
    stale = sorted(n for n in names if not any(listed(t) == [n] for t in phony))
    assert not stale, f"help lines for no .PHONY target: {stale}"
