"""Paths as the pipeline writes them into its outputs (report, manifest, tuning and
verification JSON): relative to the repository root, never the building machine's
absolute path, so an output does not depend on where the repository is checked out
(docs/architecture.md, "Interfaces")."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from inclino import REPO_ROOT


def repo_relative(path: str | Path, root: Path = REPO_ROOT) -> str:
    """``path`` relative to ``root`` in POSIX form (``models/design.toml``).

    A relative ``path`` is taken from the current directory. A file outside the
    repository is named by its file name alone, marked as such: the outputs that
    show it carry its sha256 as well, which identifies it.
    """
    p = Path(path)
    absolute = (p if p.is_absolute() else Path.cwd() / p).resolve()
    try:
        return absolute.relative_to(root.resolve()).as_posix()
    except ValueError:
        return f"{p.name} (outside the repository)"


def machine_paths(root: Path = REPO_ROOT) -> tuple[str, ...]:
    """Absolute paths of the building machine that must not appear in an output: the
    repository's own location, the home directory and the temporary directory."""
    candidates = {str(root.resolve()), str(root), str(Path.home()), tempfile.gettempdir(), "/tmp"}
    return tuple(sorted(c.rstrip("/") + "/" for c in candidates if c.strip("/")))


def absolute_paths_in(data: bytes | str, root: Path = REPO_ROOT) -> list[str]:
    """Every occurrence of a :func:`machine_paths` prefix in ``data``, with what follows it
    up to the next quote, blank or tag, for the message of a failing check."""
    raw = data.encode("utf-8", "replace") if isinstance(data, str) else data
    found: set[str] = set()
    for prefix in machine_paths(root):
        for m in re.finditer(re.escape(prefix.encode()) + rb"[^\s\"'<>\x00]*", raw):
            found.add(m.group().decode("utf-8", "replace")[:120])
    return sorted(found)
