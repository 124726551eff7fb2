"""Coverage of the back-to-back tests (``make coverage``), from gcc's gcov data via gcovr.

Two groups, each from its own build (mk/coverage.mk):

- ``generated``: the L2 library (the generated C on the host, compiled with
  ``--coverage`` through ``INCLINO_HOST_CFLAGS``) as ``inclino verify`` ran it;
- ``firmware/app``: the firmware's C unit tests built with ``--coverage``.

Each group gives line and branch coverage per file, and every branch never taken
is listed (file, line, the source line, how often the line ran). The JSON
(``build/coverage/coverage.json``) is what the design report reads.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import inclino


class CoverageError(Exception):
    """gcovr is missing or failed, or there is no coverage data."""


@dataclass
class FileCov:
    path: str  # repository-relative (the build's copy of generated/ maps to generated/)
    lines: int
    lines_hit: int
    branches: int
    branches_taken: int
    untaken: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class Group:
    name: str
    files: list[FileCov]

    @property
    def lines(self) -> tuple[int, int]:
        return sum(f.lines_hit for f in self.files), sum(f.lines for f in self.files)

    @property
    def branches(self) -> tuple[int, int]:
        return sum(f.branches_taken for f in self.files), sum(f.branches for f in self.files)


def _pct(a: int, b: int) -> str:
    return f"{100.0 * a / b:.1f} %" if b else "-"


def gcovr_json(data_dir: Path, source_filter: str, root: Path) -> dict[str, Any]:
    exe = shutil.which("gcovr") or str(Path(inclino.REPO_ROOT, ".venv", "bin", "gcovr"))
    if not Path(exe).exists() and shutil.which(exe) is None:
        raise CoverageError("gcovr not found (pip install gcovr; `make setup` installs it)")
    if not data_dir.exists() or not any(data_dir.rglob("*.gcda")):
        raise CoverageError(f"no coverage data (*.gcda) under {data_dir}")
    cmd = [exe, "-r", str(root), "--filter", source_filter, "--json", "-", str(data_dir)]
    p = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=root)
    if p.returncode != 0:
        raise CoverageError(f"gcovr failed (exit {p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return json.loads(p.stdout)


def group_from(data: dict[str, Any], name: str, strip: str, root: Path) -> Group:
    """A group from gcovr's JSON; ``strip`` maps a build copy's path back into the repo."""
    files = []
    for f in data.get("files", []):
        path = f["file"]
        src = root / path
        text = src.read_text().splitlines() if src.exists() else []
        rel = path.removeprefix(strip) if strip else path
        lines = [ln for ln in f["lines"] if not ln.get("gcovr/noncode")]
        fc = FileCov(rel, len(lines), sum(1 for ln in lines if ln["count"] > 0), 0, 0)
        for ln in lines:
            for b in ln.get("branches", []):
                fc.branches += 1
                if b["count"] > 0:
                    fc.branches_taken += 1
                else:
                    n = ln["line_number"]
                    fc.untaken.append({
                        "line": n,
                        "branch": b.get("branchno", 0),
                        "line_count": ln["count"],
                        "function": ln.get("function_name", ""),
                        "source": text[n - 1].strip() if 0 < n <= len(text) else "",
                    })
        files.append(fc)
    files.sort(key=lambda x: x.path)
    return Group(name, files)


def table(groups: list[Group]) -> str:
    out = [f"{'file':<44} {'lines':>16} {'branches':>18}"]
    for g in groups:
        for f in g.files:
            out.append(f"{f.path:<44} {f.lines_hit:>6}/{f.lines:<5} {_pct(f.lines_hit, f.lines):>7}"
                       f" {f.branches_taken:>6}/{f.branches:<5} "
                       f"{_pct(f.branches_taken, f.branches):>7}")
        (lh, lt), (bh, bt) = g.lines, g.branches
        out.append(f"{'TOTAL ' + g.name:<44} {lh:>6}/{lt:<5} {_pct(lh, lt):>7}"
                   f" {bh:>6}/{bt:<5} {_pct(bh, bt):>7}")
        out.append("")
    return "\n".join(out)


def untaken_text(group: Group, limit: int = 400) -> str:
    out = [f"branches of {group.name} never taken ({sum(len(f.untaken) for f in group.files)}):"]
    n = 0
    for f in group.files:
        for u in f.untaken:
            if n >= limit:
                out.append("  ... (the rest in the JSON)")
                return "\n".join(out)
            out.append(f"  {f.path}:{u['line']} branch {u['branch']} (line ran {u['line_count']}x)"
                       f" in {u['function']}: {u['source']}")
            n += 1
    return "\n".join(out)


def to_json(groups: list[Group], meta: dict[str, Any]) -> dict[str, Any]:
    return {
        **meta,
        "groups": [
            {
                "name": g.name,
                "lines": list(g.lines),
                "branches": list(g.branches),
                "files": [
                    {"path": f.path, "lines": [f.lines_hit, f.lines],
                     "branches": [f.branches_taken, f.branches], "untaken": f.untaken}
                    for f in g.files
                ],
            }
            for g in groups
        ],
    }


def load_json(path: Path) -> dict[str, Any] | None:
    """The coverage JSON for the design report, or None when it does not exist."""
    if not path.exists():
        return None
    return json.loads(path.read_text())
