"""Sensor models: field directions, noise statistics, counts, saturation, seeding."""

import math
from dataclasses import replace

import numpy as np
import pytest
from inclino.models.design import load_design
from inclino.models.plant.motion import build_motion
from inclino.models.plant.scenario import load_scenario, run_plant
from inclino.models.plant.sensors import (
    BmErrors,
    ImuErrors,
    MmcErrors,
    earth_field_body_ut,
    simulate_bm,
    simulate_imu,
    simulate_mmc,
)
from scipy.signal import welch

DESIGN = load_design()
FS = DESIGN.sampling.sample_rate_hz
H = DESIGN.earth_field.horizontal_ut
V = DESIGN.earth_field.vertical_down_ut


def _still(duration_s):
    return build_motion([{"kind": "still", "duration_s": duration_s}], FS, np.random.default_rng(0))


def _noise_free_imu():
    return replace(ImuErrors.noise_only(), accel_noise_g_rthz=0.0, gyro_noise_dps_rthz=0.0)


def test_earth_field_at_the_cardinal_headings():
    tr = build_motion(
        [{"kind": "set_angles", "start_deg": 0, "stop_deg": 270, "step_deg": 90, "dwell_s": 0.2}],
        FS,
        np.random.default_rng(0),
    )
    m = earth_field_body_ut(tr, DESIGN)
    # h = 90: body y points east, body x south, so the north field lies along -x.
    expected = {0.0: (0.0, H, -V), 90.0: (-H, 0.0, -V), 180.0: (0.0, -H, -V), 270.0: (H, 0.0, -V)}
    for h, e in expected.items():
        sel = tr.set_value_deg == h
        assert sel.sum() == 20
        np.testing.assert_allclose(m[sel], np.tile(e, (20, 1)), atol=1e-9)


def test_earth_field_upside_down():
    tr = build_motion([{"kind": "tilt_turn", "duration_s": 4, "turns": 0.5},
                       {"kind": "still", "duration_s": 0.1}], FS, np.random.default_rng(0))
    m = earth_field_body_ut(tr, DESIGN)
    # Flipped about body x: body y points south, body z down.
    np.testing.assert_allclose(m[-1], (0.0, -H, V), atol=1e-9)
    assert H == pytest.approx(48.0 * math.cos(math.radians(65.0)))


def _std_with_quantisation(sigma, lsb):
    return math.sqrt(sigma**2 + 1.0 / (12.0 * lsb**2))


def test_imu_white_noise_std_and_psd_match_the_density():
    tr = _still(600.0)
    errors = ImuErrors.noise_only()
    accel, gyro = simulate_imu(tr, DESIGN, errors, np.random.default_rng(11))
    for raw, lsb, density in (
        (accel, DESIGN.accel.lsb_per_g, errors.accel_noise_g_rthz),
        (gyro, DESIGN.gyro.lsb_per_dps, errors.gyro_noise_dps_rthz),
    ):
        x = raw / lsb
        x = x - x.mean(axis=0)
        sigma = density * math.sqrt(FS / 2.0)
        expected = _std_with_quantisation(sigma, lsb)
        np.testing.assert_allclose(x.std(axis=0), expected, rtol=0.03)
        # Quantisation itself is a white floor of (1/lsb)^2 / 12 spread over fs / 2.
        expected_psd = density**2 + 2.0 / (12.0 * lsb**2 * FS)
        for axis in range(3):
            _, p = welch(x[:, axis], fs=FS, nperseg=1024)
            assert np.mean(p[1:-1]) == pytest.approx(expected_psd, rel=0.10)
            assert np.mean(p[1:-1]) == pytest.approx(density**2, rel=0.10)


def test_magnetometer_noise_matches_its_rms():
    tr = _still(300.0)
    mmc = simulate_mmc(tr, DESIGN, MmcErrors.noise_only(), np.random.default_rng(12))
    bm = simulate_bm(tr, DESIGN, BmErrors.noise_only(), np.random.default_rng(13))
    cpg = DESIGN.mmc5633.counts_per_gauss
    np.testing.assert_allclose(
        (mmc / cpg).std(axis=0), _std_with_quantisation(2e-3, cpg), rtol=0.03
    )
    lsb = DESIGN.bm1422.lsb_per_ut
    np.testing.assert_allclose(
        (bm / lsb).std(axis=0), _std_with_quantisation(BmErrors().noise_ut_rms, lsb), rtol=0.03
    )
    # Means: the true field, offset binary around zero_field_count for the MMC.
    zero = DESIGN.mmc5633.zero_field_count
    np.testing.assert_allclose(
        (mmc.mean(axis=0) - zero) / cpg * 100.0, (0.0, H, -V), atol=0.05
    )
    np.testing.assert_allclose(bm.mean(axis=0) / lsb, (0.0, H, -V), atol=0.05)


def test_noise_free_counts_are_exact():
    tr = _still(1.0)
    # The original's flat z read about 16460: +76 counts of bias at 16384 LSB/g.
    errors = replace(_noise_free_imu(), accel_bias_g=(0.0, 0.0, 76 / 16384),
                     gyro_bias_dps=(1.0, 0.0, -0.5))
    accel, gyro = simulate_imu(tr, DESIGN, errors, np.random.default_rng(0))
    assert accel.dtype == np.int64 and gyro.dtype == np.int64
    np.testing.assert_array_equal(accel, np.tile([0, 0, 16460], (tr.n, 1)))
    np.testing.assert_array_equal(gyro, np.tile([66, 0, -33], (tr.n, 1)))  # 65.5 LSB/dps, rint
    mmc = simulate_mmc(tr, DESIGN, replace(MmcErrors.noise_only(), noise_g_rms=0.0),
                       np.random.default_rng(0))
    z = DESIGN.mmc5633.zero_field_count
    cpg = DESIGN.mmc5633.counts_per_gauss
    np.testing.assert_array_equal(
        mmc[0], [z, z + round(H / 100 * cpg), z + round(-V / 100 * cpg)]
    )
    bm = simulate_bm(tr, DESIGN, replace(BmErrors.noise_only(), noise_ut_rms=0.0,
                                         hard_iron_ut=(10.0, 0.0, 0.0)), np.random.default_rng(0))
    lsb = DESIGN.bm1422.lsb_per_ut
    np.testing.assert_array_equal(bm[0], [240, round(H * lsb), round(-V * lsb)])


def test_scale_and_misalignment_apply_in_order():
    tr = _still(0.1)
    m = ((1.0, 0.0, 0.01), (0.0, 1.0, -0.02), (0.0, 0.0, 1.0))
    errors = replace(_noise_free_imu(), accel_misalignment=m, accel_scale_error=(0.0, 0.5, 0.1))
    accel, _ = simulate_imu(tr, DESIGN, errors, np.random.default_rng(0))
    # (1 g on z) -> M -> (0.01, -0.02, 1) -> scale -> (0.01, -0.03, 1.1) g
    np.testing.assert_array_equal(accel[0], np.rint(np.array([0.01, -0.03, 1.1]) * 16384))


def test_saturation():
    tr = _still(0.1)
    ten_g = replace(tr, accel_true_g=tr.accel_true_g * 10.0,
                    omega_b_dps=np.tile([1000.0, -1000.0, 0.0], (tr.n, 1)))
    accel, gyro = simulate_imu(ten_g, DESIGN, ImuErrors(), np.random.default_rng(0))
    assert DESIGN.accel.full_scale_g == 2
    assert np.all(accel[:, 2] == 32767)
    assert np.all(gyro[:, 0] == 32767) and np.all(gyro[:, 1] == -32768)
    neg = replace(tr, accel_true_g=-tr.accel_true_g * 10.0)
    accel, _ = simulate_imu(neg, DESIGN, ImuErrors(), np.random.default_rng(0))
    assert np.all(accel[:, 2] == -32768)
    mmc = simulate_mmc(tr, DESIGN, replace(MmcErrors(), hard_iron_g=(40.0, -40.0, 0.0)),
                       np.random.default_rng(0))
    assert np.all(mmc[:, 0] == 65535) and np.all(mmc[:, 1] == 0)
    bm = simulate_bm(tr, DESIGN, replace(BmErrors(), hard_iron_ut=(1000.0, -1000.0, 0.0)),
                     np.random.default_rng(0))
    assert np.all(bm[:, 0] == 8191) and np.all(bm[:, 1] == -8191)


def test_slower_odr_holds_samples():
    tr = _still(20.0)
    odr = 25.0
    errors = replace(ImuErrors.noise_only(), odr_hz=odr)
    accel, _ = simulate_imu(tr, DESIGN, errors, np.random.default_rng(5))
    step = round(FS / odr)
    blocks = accel.reshape(-1, step, 3)
    assert np.all(blocks == blocks[:, :1, :])
    held = blocks[:, 0, :] / DESIGN.accel.lsb_per_g
    sigma = errors.accel_noise_g_rthz * math.sqrt(odr / 2.0)
    np.testing.assert_allclose(held.std(axis=0), sigma, rtol=0.08)
    mmc = simulate_mmc(tr, DESIGN, replace(MmcErrors(), odr_hz=odr), np.random.default_rng(5))
    mb = mmc.reshape(-1, step, 3)
    assert np.all(mb == mb[:, :1, :])


def test_gyro_bias_and_random_walk():
    tr = _still(400.0)
    errors = replace(ImuErrors.noise_only(), gyro_bias_dps=(0.5, -0.3, 0.2))
    _, gyro = simulate_imu(tr, DESIGN, errors, np.random.default_rng(3))
    np.testing.assert_allclose(gyro.mean(axis=0) / 65.5, (0.5, -0.3, 0.2), atol=0.005)
    walk = replace(errors, gyro_bias_rw_dps_rts=0.05, gyro_noise_dps_rthz=0.0)
    _, gyro_w = simulate_imu(tr, DESIGN, walk, np.random.default_rng(3))
    drift = gyro_w[-1] / 65.5 - np.array([0.5, -0.3, 0.2])
    # A walk of 0.05 dps/sqrt(s) over 400 s spreads 1 dps RMS: it moved, boundedly.
    assert np.all(np.abs(drift) < 5.0) and np.any(np.abs(drift) > 0.05)


def test_same_seed_same_counts_and_sensors_independent():
    design = DESIGN
    sc = load_scenario("smoke")
    a = run_plant(sc, design)
    b = run_plant(sc, design)
    for key in ("accel_raw", "gyro_raw", "mmc_raw", "bm_raw"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    c = run_plant(sc, design, seed=sc.seed + 1)
    for key in ("accel_raw", "gyro_raw", "mmc_raw", "bm_raw"):
        assert not np.array_equal(getattr(a, key), getattr(c, key))
    other_bm = replace(sc, bm=replace(sc.bm, hard_iron_ut=(0.0, 0.0, 0.0), noise_ut_rms=1.0))
    d = run_plant(other_bm, design)
    np.testing.assert_array_equal(a.accel_raw, d.accel_raw)
    np.testing.assert_array_equal(a.gyro_raw, d.gyro_raw)
    np.testing.assert_array_equal(a.mmc_raw, d.mmc_raw)
    assert not np.array_equal(a.bm_raw, d.bm_raw)
    # Switching the gyro off entirely leaves the accelerometer's draws alone.
    quiet = replace(sc, imu=replace(sc.imu, gyro_noise_dps_rthz=0.0, gyro_bias_rw_dps_rts=0.0))
    e = run_plant(quiet, design)
    np.testing.assert_array_equal(a.accel_raw, e.accel_raw)
    assert not np.array_equal(a.gyro_raw, e.gyro_raw)
