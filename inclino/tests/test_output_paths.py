"""Paths in what the pipeline writes are relative to the repository (inclino/paths.py).

The outputs themselves are checked where they are built: the design report and the
verification JSON in verification/tests/test_report.py, the FMUs and the SSP in
verification/tests/test_fmu.py, the tuning JSON in inclino/tests/test_tune_cli.py;
generated/ (manifest.json and the C) here.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from inclino.models.design import DEFAULT_DESIGN_PATH

from inclino import REPO_ROOT
from inclino.paths import absolute_paths_in, machine_paths, repo_relative


def test_a_file_in_the_repository_is_named_from_its_root():
    assert repo_relative(DEFAULT_DESIGN_PATH) == "models/design.toml"
    assert repo_relative(REPO_ROOT / "generated" / "manifest.json") == "generated/manifest.json"
    assert repo_relative(REPO_ROOT / "models" / ".." / "docs" / "device.md") == "docs/device.md"


def test_a_relative_path_is_taken_from_the_current_directory(monkeypatch):
    monkeypatch.chdir(REPO_ROOT / "models")
    assert repo_relative("design.toml") == "models/design.toml"
    assert repo_relative("../generated/manifest.json") == "generated/manifest.json"


def test_a_file_outside_the_repository_is_named_not_located(tmp_path):
    shown = repo_relative(tmp_path / "copy" / "design.toml")
    assert shown == "design.toml (outside the repository)"


@pytest.mark.parametrize(
    "text",
    [
        f"design file {REPO_ROOT}/models/design.toml",
        f'"design_file": "{tempfile.gettempdir()}/pytest-7/design.toml"',
        f"<code>{REPO_ROOT}/generated/manifest.json</code>",
    ],
)
def test_the_check_finds_a_machine_path(text):
    hits = absolute_paths_in(text)
    assert len(hits) == 1 and hits[0].endswith(("design.toml", "manifest.json")), hits


def test_the_check_passes_relative_paths():
    text = 'From <code>generated/manifest.json</code>, "design_file": "models/design.toml"'
    assert absolute_paths_in(text) == []
    prefixes = machine_paths()
    assert all(p.endswith("/") and p != "/" for p in prefixes)
    assert str(REPO_ROOT) + "/" in prefixes and "/tmp/" in prefixes
    # the home directory too, unless it is the root (then it says nothing)
    assert Path.home() == Path("/") or str(Path.home()).rstrip("/") + "/" in prefixes


def test_generated_names_no_path_of_the_building_machine():
    hits = []
    for path in sorted((REPO_ROOT / "generated").iterdir()):
        hits += [f"generated/{path.name}: {h}" for h in absolute_paths_in(path.read_bytes())]
    assert hits == []
