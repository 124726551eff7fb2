"""Every reference in the code and the docs resolves inside the repository.

- each `docs/<page>.md` named in any source, template, comment or document exists,
  and the section it cites (`docs/device.md 4.7`, `docs/parts.md, "ROHM BM1422AGMV"`)
  is a heading of that page;
- each relative Markdown link in a `*.md` file points to a file inside the repository;
- each repository path in backticks in README.md and docs/*.md exists;
- nothing points at the specification documents the docs/ pages replace.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: folders that are not the repository's own text (outputs, environments, VCS)
SKIP_DIRS = {".git", ".venv", "build", "__pycache__", ".ruff_cache", ".pytest_cache"}
TEXT_SUFFIXES = {
    ".py", ".c", ".h", ".j2", ".md", ".toml", ".mk", ".sh", ".json", ".txt", ".deps", ".cfg",
}
#: the top-level folders a path in the README or the docs may start with
REPO_DIRS = (
    "models", "codegen", "verification", "firmware", "templates", "generated",
    "inclino", "bench", "tools", "mk", "docs",
)
#: paths the docs name that are made by a tool, not committed (gitignored)
NOT_COMMITTED = ("firmware/hal/pic24/mcc_generated_files",)

DOC_REF = re.compile(
    r"docs/(?P<page>[\w-]+\.md)"
    r"(?:\)?(?P<num>\s+\d+(?:\.\d+)?)(?![\d.]*\s*(?:ms|s|Hz|bits?)\b)|, \"(?P<title>[^\"\n]+)\")?"
)
MD_LINK = re.compile(r"\[[^\]\n]*\]\((?P<target>[^)\s]+)\)")
BACKTICK = re.compile(r"`(?P<path>[^`\s]+)`")
#: names of the specification documents that docs/ replaces
SPEC_NAMES = re.compile(r"\b(ARCHITECTURE|SYSTEM|SENSORS|STYLE)\.md\b|shared/spec|\.\./shared")


def _is_skipped(path: Path) -> bool:
    rel = path.relative_to(ROOT)
    return any(part in SKIP_DIRS or part.endswith(".egg-info") for part in rel.parts)


@functools.cache
def _text_files() -> tuple[Path, ...]:
    """The repository's text files, without this test (it holds bad references)."""
    me = Path(__file__).resolve()
    return tuple(
        path
        for path in sorted(ROOT.rglob("*"))
        if path.is_file()
        and (path.suffix in TEXT_SUFFIXES or path.name == "Makefile")
        and not _is_skipped(path)
        and path.resolve() != me
    )


def _headings(page: Path) -> list[str]:
    return [
        line.lstrip("#").strip()
        for line in page.read_text().splitlines()
        if line.startswith("#")
    ]


def _has_numbered_section(headings: list[str], number: str) -> bool:
    # "## 4. Algorithms" or "### 4.7 Azimuth from the magnetometer"
    return any(re.match(rf"{re.escape(number)}\.?(\s|$)", h) for h in headings)


def _check_doc_refs(path: Path, text: str) -> list[str]:
    errors = []
    for number, line in enumerate(text.splitlines(), start=1):
        for m in DOC_REF.finditer(line):
            where = f"{path.relative_to(ROOT)}:{number}"
            page = ROOT / "docs" / m.group("page")
            if not page.is_file():
                errors.append(f"{where}: docs/{m.group('page')} does not exist")
                continue
            headings = _headings(page)
            num = (m.group("num") or "").strip()
            if num and not _has_numbered_section(headings, num):
                errors.append(f"{where}: docs/{m.group('page')} has no section {num}")
            if m.group("title") and m.group("title") not in headings:
                errors.append(
                    f"{where}: docs/{m.group('page')} has no section \"{m.group('title')}\""
                )
    return errors


def test_the_pages_exist() -> None:
    pages = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert {"device.md", "architecture.md", "protocol.md", "eeprom.md", "conventions.md"} <= pages


def test_every_docs_reference_resolves() -> None:
    errors: list[str] = []
    count = 0
    for path in _text_files():
        text = path.read_text(errors="replace")
        count += len(DOC_REF.findall(text))
        errors += _check_doc_refs(path, text)
    assert count > 50, f"only {count} docs/ references found: is the pattern right?"
    assert not errors, "\n".join(errors)


def test_the_reference_check_sees_a_bad_section() -> None:
    fake = ROOT / "models" / "x.py"
    bad = _check_doc_refs(fake, 'see docs/device.md 9.9 and docs/parts.md, "No Such Part"')
    assert len(bad) == 2
    assert _check_doc_refs(fake, "docs/device.md 4.7, docs/nothing.md") == [
        "models/x.py:1: docs/nothing.md does not exist"
    ]


def test_markdown_links_stay_inside_the_repository() -> None:
    errors = []
    for path in _text_files():
        if path.suffix != ".md":
            continue
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            for m in MD_LINK.finditer(line):
                target = m.group("target")
                if re.match(r"[a-z]+:", target) or target.startswith("#"):
                    continue  # a URL or an anchor in the same page
                resolved = (path.parent / target.split("#", 1)[0]).resolve()
                where = f"{path.relative_to(ROOT)}:{number}"
                if not resolved.is_relative_to(ROOT):
                    errors.append(f"{where}: {target} points outside the repository")
                elif not resolved.exists():
                    errors.append(f"{where}: {target} does not exist")
    assert not errors, "\n".join(errors)


def test_paths_in_the_readme_and_docs_exist() -> None:
    errors = []
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for page in pages:
        for number, line in enumerate(page.read_text().splitlines(), start=1):
            for m in BACKTICK.finditer(line):
                path = m.group("path").rstrip(".,:;")
                if not path.startswith(tuple(d + "/" for d in REPO_DIRS)):
                    continue
                if any(c in path for c in "<>*{}$") or path.startswith(NOT_COMMITTED):
                    continue  # a pattern, a placeholder, or a tool's output
                if not (ROOT / path).exists():
                    errors.append(f"{page.relative_to(ROOT)}:{number}: `{path}` does not exist")
    assert not errors, "\n".join(errors)


def test_nothing_points_at_the_replaced_specification() -> None:
    hits = []
    for path in _text_files():
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
            if SPEC_NAMES.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not hits, "references outside the repository (use docs/):\n" + "\n".join(hits)
