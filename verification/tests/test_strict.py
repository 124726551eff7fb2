"""Strict mode (INCLINO_STRICT=1, verification/strict.py): every skip fails.

The repository's conftest.py hooks run in a pytest of their own (pytester)
on a module that skips one test and a module skipped at import; the
Makefile's c-avr-check and verify's L3 are run with their tool taken away.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from inclino.models.design import load_design
from inclino.verification import harness, strict

pytest_plugins = ["pytester"]

REPO = Path(__file__).resolve().parents[2]

_MODULES = {
    "test_one_skips": "import pytest\n\ndef test_runs():\n    pass\n\n"
                      "def test_skips():\n    pytest.skip('no frobnicator here')\n",
    "test_module_skips": "import pytest\n\npytest.importorskip('no_such_module_xyz')\n\n"
                         "def test_never():\n    pass\n",
}


@pytest.fixture
def skipping(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makeconftest((REPO / "conftest.py").read_text())
    pytester.makepyfile(**_MODULES)
    return pytester


def test_strict_mode_fails_every_skip_naming_it(skipping, monkeypatch):
    monkeypatch.setenv(strict.ENV, "1")
    r = skipping.runpytest_subprocess("-p", "no:cacheprovider", "--continue-on-collection-errors")
    out = r.stdout.str()
    assert r.ret != 0, out
    r.assert_outcomes(passed=1, failed=1, errors=1)
    assert "test_one_skips.py::test_skips was skipped: Skipped: no frobnicator here" in out
    assert "test_module_skips.py was skipped" in out and "no_such_module_xyz" in out


def test_outside_strict_mode_a_skip_stays_a_skip_and_is_listed(skipping, monkeypatch):
    monkeypatch.delenv(strict.ENV, raising=False)
    r = skipping.runpytest_subprocess("-p", "no:cacheprovider")
    out = r.stdout.str()
    assert r.ret == 0, out
    r.assert_outcomes(passed=1, skipped=2)
    assert "2 SKIPPED (not run; with INCLINO_STRICT=1 each one fails)" in out
    assert "SKIPPED test_one_skips.py::test_skips: Skipped: no frobnicator here" in out


@pytest.mark.parametrize("value,on", [("1", True), ("yes", True), ("0", False), ("", False)])
def test_the_switch(monkeypatch, value, on):
    monkeypatch.setenv(strict.ENV, value)
    assert strict.strict() is on


def test_verify_without_l3_tools_fails_in_strict_mode_and_warns_outside(
        monkeypatch, tmp_path, capsys):
    from inclino.verification import l3

    monkeypatch.setattr(l3, "have_l3", lambda: False)
    monkeypatch.setattr(l3, "missing_tools", lambda: ["simavr (Debian: simavr)"])
    # no scenario runs: the L2 library is not needed (not built)
    monkeypatch.setattr(harness, "build_library", lambda *_a, **_k: None)
    monkeypatch.setattr(harness, "CBlock", lambda _lib, _ir: None)
    design = load_design()
    monkeypatch.setenv(strict.ENV, "1")
    with pytest.raises(strict.StrictSkipError, match=r"L3 \(simavr\) SKIPPED: missing simavr"):
        harness.verify(design, [], tmp_path / "a", l3=None)
    monkeypatch.setenv(strict.ENV, "0")
    assert harness.verify(design, [], tmp_path / "b", l3=None) == []
    assert "WARNING: verify: level L3 (simavr) SKIPPED: missing simavr" in capsys.readouterr().err
    # L3 switched off on purpose (--l3 no) is no skip
    monkeypatch.setenv(strict.ENV, "1")
    assert harness.verify(design, [], tmp_path / "c", l3=False) == []


@pytest.mark.parametrize("value,rc", [("1", 2), ("0", 0)])
def test_c_avr_check_without_avr_gcc(value, rc):
    assert shutil.which("make") is not None, "make is needed"
    r = subprocess.run(["make", "-s", "--no-print-directory", "c-avr-check",
                        "AVR_CC=no-such-avr-gcc", f"INCLINO_STRICT={value}"],
                       cwd=REPO, capture_output=True, text=True)
    assert "c-avr-check: SKIPPED, no-such-avr-gcc not found" in r.stdout, r.stdout + r.stderr
    assert r.returncode == rc, r.stdout + r.stderr
