from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest
from inclino.models.angles import angle_error
from inclino.models.pipeline import run_float_model
from inclino.models.plant.scenario import load_scenario, parse_scenario, run_plant
from inclino.models.simulate import columns, simulate, summary, write_csv

SCENARIO = """
name = "pipeline_check"
seed = 42
[[segment]]
kind = "still"
duration_s = 5
label = "still"
[[segment]]
kind = "turn_z"
turns = 1
duration_s = 10
label = "cal_turn"
[[segment]]
kind = "turn_z"
turns = 1
duration_s = 12
label = "test_turn"
[sensors.imu]
accel_bias_g = [0.01, -0.02, 0.005]
gyro_bias_dps = [0.5, -0.3, 0.8]
accel_bias_rw_g_rts = 0.0
gyro_bias_rw_dps_rts = 0.0
accel_scale_error = [0.0, 0.0, 0.0]
gyro_scale_error = [0.0, 0.0, 0.0]
accel_misalignment = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
gyro_misalignment = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
[sensors.mmc]
hard_iron_g = [0.1, -0.15, 0.05]
soft_iron = [[1.05, 0, 0], [0, 0.95, 0], [0, 0, 1]]
misalignment = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
"""


@pytest.fixture(scope="module")
def frun(design):
    run = run_plant(parse_scenario(SCENARIO, "pipeline_check.toml"), design)
    return run_float_model(design, run)


def test_imu_offsets_recover_the_simulated_biases(design, frun):
    cal = frun.calibration
    lsb_g, lsb_dps = design.accel.lsb_per_g, design.gyro.lsb_per_dps
    # (1.4): offset = mean at rest, z (the gravity axis) minus 1 g; noise over 500 samples
    # averages to well under a count
    want_acc = np.array([0.01, -0.02, 0.005]) * lsb_g
    np.testing.assert_allclose(cal.accel_offset_cnt, want_acc, atol=1.0)
    np.testing.assert_allclose(cal.gyro_offset_cnt, np.array([0.5, -0.3, 0.8]) * lsb_dps, atol=0.5)
    assert cal.imu_samples == 500  # design.sampling.calibration_samples


def test_hard_and_soft_iron_recover_the_simulated_distortion(design, frun):
    mmc = frun.calibration.mmc
    zero, cpg = design.mmc5633.zero_field_count, design.mmc5633.counts_per_gauss
    # (1.11): the centre of the turned ellipse is the hard iron (x, y; z is constant
    # during a flat turn, so its "offset" is the whole z reading)
    np.testing.assert_allclose(mmc.offset_cnt[:2], zero + np.array([0.1, -0.15]) * cpg, atol=3.0)
    # (1.19)..(1.22): scales avg / delta undo the 1.05 / 0.95 axis gains
    avg = (1.05 + 0.95) / 2
    np.testing.assert_allclose(mmc.scale[:2], [avg / 1.05, avg / 0.95], rtol=0.01)


def test_azimuths_and_tilt_track_the_truth_after_calibration(frun):
    m = frun.test_mask()
    truth = frun.signals["truth_azimuth_deg"][m]
    mmc_err = np.abs(angle_error(frun.signals["azimuth_mmc_deg"][m], truth))
    cf_err = np.abs(angle_error(frun.signals["azimuth_filter_deg"][m], truth))
    assert mmc_err.max() < 3.0
    # the filter smooths the 0.5 deg MMC noise; with the gyro bias removed it must
    # beat the raw magnetometer on average
    assert cf_err.mean() < mmc_err.mean()
    tilt_err = np.abs(frun.signals["tilt_deg"][m] - frun.plant.trace.tilt_deg[m])
    assert tilt_err.max() < 0.3


def test_gyro_bias_left_in_makes_the_gyro_azimuth_drift(design):
    # without the offset calibration (no 'still' segment) the gyro z bias of 0.8 dps
    # integrates to about 0.8 * 27 s = 22 deg
    text = SCENARIO.replace('label = "still"', 'label = "rest"')
    frun = run_float_model(design, run_plant(parse_scenario(text, "x.toml"), design))
    assert any("no 'still' segment" in n for n in frun.calibration.notes)
    drift = angle_error(frun.signals["azimuth_gyro_rect_deg"][-1],
                        frun.signals["truth_azimuth_deg"][-1])
    assert abs(drift) == pytest.approx(0.8 * frun.plant.trace.t_s[-1], rel=0.15)


def test_convention_compass_shifts_every_azimuth_by_180(design):
    run = run_plant(load_scenario("smoke"), design)
    dev = run_float_model(design, run)
    comp_design = dataclasses.replace(
        design, output=dataclasses.replace(design.output, azimuth_convention="compass"))
    comp = run_float_model(comp_design, run)
    for key in ("azimuth_mmc_deg", "azimuth_filter_deg", "truth_azimuth_deg"):
        np.testing.assert_allclose(angle_error(dev.signals[key], comp.signals[key] + 180), 0,
                                   atol=1e-9)


def test_csv_has_truth_raw_and_float_columns(design, tmp_path):
    frun = simulate("smoke", design)
    path = write_csv(frun, tmp_path / "sub" / "run.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == frun.plant.trace.n
    for col in ("t_s", "phase", "truth_azimuth_deg", "truth_tilt_deg", "accel_z_raw",
                "gyro_z_raw", "mmc_x_raw", "bm_y_raw", "accel_cal_z_cnt", "tilt_deg",
                "azimuth_mmc_deg", "azimuth_bm_deg", "azimuth_gyro_rect_deg",
                "azimuth_gyro_trap_deg", "azimuth_filter_deg"):
        assert col in rows[0], col
    assert int(rows[10]["accel_z_raw"]) == frun.plant.accel_raw[10, 2]
    assert float(rows[-1]["azimuth_filter_deg"]) == pytest.approx(
        frun.signals["azimuth_filter_deg"][-1], rel=1e-9)
    assert list(columns(frun))[:2] == ["t_s", "phase"]
    assert "complementary filter" in summary(frun)
