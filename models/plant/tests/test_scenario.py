"""Scenario files: every bundled one loads and runs; bad files say what and where."""

import time

import numpy as np
import pytest
from inclino.models.design import load_design
from inclino.models.plant.scenario import (
    ScenarioError,
    list_scenarios,
    load_scenario,
    run_plant,
    scenarios_dir,
)
from scipy.integrate import trapezoid

EXPECTED = {
    "calibration_turn", "fast_turn", "gyro_1p5_turns", "handheld", "set_angles", "set_tilts",
    "slow_two_turns", "smoke", "still", "tilt_edge_turn",
}

GOOD = """
name = "tmp"
seed = 3
[[segment]]
kind = "still"
duration_s = 1
label = "still"
"""


def test_the_bundled_scenarios_are_all_there():
    assert EXPECTED <= set(list_scenarios())
    assert sorted(p.stem for p in scenarios_dir().glob("*.toml")) == list_scenarios()


def test_every_scenario_loads_and_runs_fast():
    design = load_design()
    fs = design.sampling.sample_rate_hz
    t0 = time.perf_counter()
    for name in list_scenarios():
        sc = load_scenario(name)
        assert sc.name == name
        assert sc.description
        run = run_plant(sc, design)
        tr = run.trace
        n = tr.n
        for raw in (run.accel_raw, run.gyro_raw, run.mmc_raw, run.bm_raw):
            assert raw.shape == (n, 3) and raw.dtype == np.int64
        assert run.seed == sc.seed
        # The float pipeline's calibration batches come first: rest, then a full turn.
        assert tr.phase[0] == "still"
        cal = tr.phase == "cal_turn"
        assert cal.any()
        turned = trapezoid(-tr.omega_b_dps[cal, 2], dx=1.0 / fs)
        assert abs(turned) >= 359.0 - 400.0 / fs  # the last sample lands one step short
        still = tr.phase == "still"
        np.testing.assert_allclose(tr.omega_b_dps[still], 0.0, atol=1e-12)
        np.testing.assert_allclose(tr.tilt_deg[still], 0.0, atol=1e-9)
        # Nothing the device should see saturates.
        assert np.abs(run.gyro_raw).max() < 32767
        assert np.abs(run.accel_raw).max() < 32767
        assert np.abs(tr.omega_b_dps).max() < design.gyro.full_scale_dps
        assert 0 < run.mmc_raw.min() and run.mmc_raw.max() < design.mmc5633.max_count
        assert np.abs(run.bm_raw).max() < design.bm1422.max_count
        if name == "smoke":
            assert n * design.sampling.dt_s == pytest.approx(3.0)
    assert time.perf_counter() - t0 < 10.0


def test_unknown_name_lists_the_available_ones():
    with pytest.raises(ScenarioError) as exc:
        load_scenario("no_such_scenario")
    msg = str(exc.value)
    assert "no_such_scenario" in msg
    for name in EXPECTED:
        assert name in msg


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ('colour = "red"\n', "colour"),
        ('[sensors.imu]\ngyro_bias_dsp = [0.0, 0.0, 0.0]\n', "gyro_bias_dsp"),
        ('[sensors.gps]\n', "sensors.gps"),
        ('[[segment]]\nkind = "turn_z"\nduration_s = 2\nspeed_dps = 5\n', "speed_dps"),
    ],
)
def test_bad_key_names_the_key_and_file(tmp_path, extra, key):
    p = tmp_path / "bad.toml"
    p.write_text(GOOD + extra)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(str(p))
    assert key in str(exc.value)
    assert str(p) in str(exc.value)


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        ('[sensors.mmc]\nhard_iron_g = [1.0, 2.0]\n', ["hard_iron_g", "3"]),
        ('[sensors.bm]\nsoft_iron = [[1, 0, 0], [0, 1, 0]]\n', ["soft_iron", "3x3"]),
        ('[sensors.imu]\naccel_noise_g_rthz = -1.0\n', ["accel_noise_g_rthz"]),
        ('[sensors.imu]\nodr_hz = 0\n', ["odr_hz"]),
        ('[[segment]]\nkind = "handheld"\nduration_s = 2\nbandwidth_hz = "fast"\n',
         ["segment 1", "handheld", "bandwidth_hz"]),
    ],
)
def test_bad_values_name_the_key(tmp_path, extra, words):
    p = tmp_path / "bad.toml"
    p.write_text(GOOD + extra)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    for w in [*words, str(p)]:
        assert w in str(exc.value)


def test_toml_syntax_error_names_file_and_line(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text('name = "x"\nseed = 1\nthis is not toml\n')
    with pytest.raises(ScenarioError) as exc:
        load_scenario(str(p))
    assert str(p) in str(exc.value) and "line 3" in str(exc.value)


def test_unreadable_file_is_named(tmp_path):
    p = tmp_path / "missing.toml"
    with pytest.raises(ScenarioError) as exc:
        load_scenario(str(p))
    assert str(p) in str(exc.value)


def test_missing_required_keys(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text('name = "x"\n[[segment]]\nkind = "still"\nduration_s = 1\n')
    with pytest.raises(ScenarioError, match="seed"):
        load_scenario(str(p))


def test_overrides_and_seed_reach_the_run(tmp_path):
    p = tmp_path / "o.toml"
    p.write_text(GOOD + '[sensors.imu]\ngyro_bias_dps = [0.3, -0.2, 0.4]\nodr_hz = 50\n')
    sc = load_scenario(str(p))
    assert sc.imu.gyro_bias_dps == (0.3, -0.2, 0.4)
    assert sc.imu.odr_hz == 50.0
    run = run_plant(sc, load_design(), seed=99)
    assert run.seed == 99
    assert run.imu_errors.gyro_bias_dps == (0.3, -0.2, 0.4)
    assert not np.array_equal(run.gyro_raw, run_plant(sc, load_design()).gyro_raw)
