"""``inclino tune`` and ``inclino retune`` end to end, on temporary copies only."""

from __future__ import annotations

import json
import shutil

import control
import numpy as np
import pytest
from inclino.models.design import DEFAULT_DESIGN_PATH

from inclino import REPO_ROOT
from inclino.cli import main
from inclino.paths import absolute_paths_in

KEYS = ("crossovers_hz", "analytic_rms_deg", "simulated_rms_deg", "analytic_optimum_hz",
        "analytic_optimum_rms_deg", "simulated_optimum_hz", "simulated_optimum_rms_deg",
        "casadi_optimum_hz", "casadi_optimum_rms_deg", "chosen_hz", "scenarios", "seeds",
        "disturbance")
SMALL = ["--scenario", "gyro_1p5_turns", "--seeds", "1", "--points", "5", "--workers", "1",
         "--quiet"]


@pytest.fixture
def design_copy(tmp_path):
    p = tmp_path / "design.toml"
    shutil.copyfile(DEFAULT_DESIGN_PATH, p)
    return p


def test_tune_writes_json_and_dry_run_keeps_the_file(design_copy, tmp_path, capsys):
    before = design_copy.read_bytes()
    out = tmp_path / "tune.json"
    rc = main(["tune", "--design", str(design_copy), "--json", str(out), "--dry-run", *SMALL])
    assert rc == 0
    assert design_copy.read_bytes() == before
    data = json.loads(out.read_text())
    for k in KEYS:
        assert k in data, k
    n = len(data["crossovers_hz"])
    assert n == 5 and len(data["analytic_rms_deg"]) == n and len(data["simulated_rms_deg"]) == n
    assert data["simulated_optimum_hz"] in data["crossovers_hz"]
    i = data["crossovers_hz"].index(data["simulated_optimum_hz"])
    assert data["simulated_optimum_rms_deg"] == min(data["simulated_rms_deg"]) == \
        data["simulated_rms_deg"][i]
    assert data["analytic_optimum_rms_deg"] <= min(data["analytic_rms_deg"]) + 1e-12
    assert data["chosen_hz"] == 0.05 and data["seeds"] == [0]
    assert data["scenarios"] == ["gyro_1p5_turns"]
    assert data["disturbance"] == {"heading_rms_deg": 0.5, "corner_hz": 0.05}
    # the design copy lies outside the repository: named, not located
    assert data["design_file"] == "design.toml (outside the repository)"
    assert absolute_paths_in(out.read_bytes()) == []
    text = capsys.readouterr().out
    assert "analytic optimum" in text and "simulated optimum" in text and "dry run" in text


def test_tune_write_sets_the_crossover_and_keeps_comments(design_copy, capsys):
    before = design_copy.read_text().splitlines()
    assert main(["tune", "--design", str(design_copy), "--write", "--pick", "sweep",
                 *SMALL]) == 0
    after = design_copy.read_text().splitlines()
    changed = [(a, b) for a, b in zip(before, after, strict=True) if a != b]
    assert len(changed) == 1 and changed[0][0] == "crossover_hz = 0.05"
    assert changed[0][1].startswith("crossover_hz = ")
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "needle"), [
    (["--min-hz", "-0.5"], "-0.5 Hz: expected a number > 0"),
    (["--max-hz", "80"], "80 Hz: expected below the Nyquist frequency 50 Hz"),
    (["--min-hz", "0.3", "--max-hz", "0.1"], "0.3 .. 0.1 Hz is empty"),
    (["--scenario", "no_such_scenario"], "'no_such_scenario'"),
    (["--scenario", ""], "scenario ''"),
    (["--seeds", "0"], "--seeds 0"),
    (["--write", "--dry-run"], "--write and --dry-run"),
    (["--scheduler", "localhost:1"], "tcp://HOST:PORT"),
])
def test_tune_bad_input_is_a_clear_error(args, needle, design_copy, capsys):
    before = design_copy.read_bytes()
    assert main(["tune", "--design", str(design_copy), "--quick", "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert "inclino: error:" in err and needle in err and "Traceback" not in err
    assert design_copy.read_bytes() == before


@pytest.mark.parametrize("value", ["-0.1", "0", "50", "75"])
def test_retune_rejects_bad_crossovers(value, design_copy, tmp_path, capsys):
    before = design_copy.read_bytes()
    gen = tmp_path / "gen"
    rc = main(["retune", "--crossover-hz", value, "--design", str(design_copy),
               "--generated-out", str(gen), "--quiet"])
    assert rc == 2
    assert f"--crossover-hz {float(value):g} Hz" in capsys.readouterr().err
    assert design_copy.read_bytes() == before and not gen.exists()


def _sampled_coefficients(fc: float, dt: float) -> dict[str, float]:
    """b0 b1 g0 g1 from python-control's own sampling of L(s) and H(s)/s (Tustin):
    (b0 + b1 z^-1) / (1 - p z^-1) from the magnetometer, (g0 + g1 z^-1) / (...) from
    the rate, independently of models/complementary.py's formulas."""
    tau = 1 / (2 * np.pi * fc)
    lp = control.sample_system(control.tf([1.0], [tau, 1.0]), dt, method="bilinear")
    rate = control.sample_system(control.tf([tau], [tau, 1.0]), dt, method="bilinear")
    out = {}
    for (k0, k1), sys in ((("b0", "b1"), lp), (("g0", "g1"), rate)):
        num, den = np.ravel(sys.num[0][0]), np.ravel(sys.den[0][0])
        num, den = num / den[0], den / den[0]
        out[k0], out[k1] = num[0], num[1]
    return out


def test_retune_on_a_copy_and_back(design_copy, tmp_path, capsys):
    gen = tmp_path / "gen"
    shutil.copytree(REPO_ROOT / "generated", gen)
    original = design_copy.read_bytes()
    rc = main(["retune", "--crossover-hz", "0.2", "--design", str(design_copy),
               "--generated-out", str(gen), "--build-dir", str(tmp_path / "build"),
               "--no-docs", "--quiet"])
    text = capsys.readouterr().out
    assert rc == 0, text
    manifest = json.loads((gen / "manifest.json").read_text())
    assert manifest["crossover_hz"] == 0.2
    blk = next(b for b in manifest["blocks"] if b["instance"] == "comp_filter")
    want = _sampled_coefficients(0.2, 0.01)
    # "complementary filter, crossover 0.2 Hz, bilinear: b0=... b1=... g0=... g1=..."
    got = {kv.split("=")[0]: float(kv.split("=")[1])
           for kv in blk["summary"].split(": ")[1].split()}
    for k in ("b0", "b1", "g0", "g1"):
        assert got[k] == pytest.approx(want[k], rel=1e-8), k
        assert f"{got[k]:.9g}" in text  # printed as the new value
    assert "0.0015683328 -> " in text  # the old b0
    assert "make retune-build ok" in text and "verify --short: " in text
    assert "5/5 docs: skipped (--no-docs)" in text
    assert "filter azimuth accuracy" in text
    assert "retune: done" in text
    # back at the old value: byte-identical design file and generated/
    assert main(["retune", "--crossover-hz", "0.05", "--design", str(design_copy),
                 "--generated-out", str(gen), "--no-build", "--no-verify", "--quiet"]) == 0
    assert design_copy.read_bytes() == original
    for p in sorted((REPO_ROOT / "generated").iterdir()):
        assert (gen / p.name).read_bytes() == p.read_bytes(), p.name
    assert sorted(x.name for x in gen.iterdir()) == sorted(
        x.name for x in (REPO_ROOT / "generated").iterdir())
