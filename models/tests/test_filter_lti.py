from __future__ import annotations

import math

import control
import numpy as np
import pytest
from inclino.models.complementary import cf_coefficients, run_filter
from inclino.models.filter_lti import (
    bode_data,
    discrete_paths,
    gyro_bias_error_deg,
    heading_noise,
    heading_noise_continuous,
    highpass,
    lowpass,
    minus3db_hz,
)


@pytest.mark.parametrize("fc", [0.01, 0.05, 0.2, 1.0])
def test_lowpass_and_highpass_sum_to_one(fc):
    total = control.minreal(lowpass(fc) + highpass(fc), verbose=False)
    w = np.logspace(-4, 3, 50)
    np.testing.assert_allclose(np.abs(total(1j * w)), 1.0, atol=1e-12)


@pytest.mark.parametrize("fc", [0.01, 0.05, 0.2, 1.0])
def test_lowpass_is_3db_down_at_the_crossover(fc):
    assert minus3db_hz(lowpass(fc)) == pytest.approx(fc, rel=1e-9)
    # the sampled filter at 100 Hz keeps its -3 dB point within 1 % for these crossovers
    from_mag, _ = discrete_paths(fc, 0.01, "bilinear")
    assert minus3db_hz(from_mag) == pytest.approx(fc, rel=0.01)


def test_bode_data_sums_to_0_db_discrete_and_continuous():
    for dt in (None, 0.01):
        b = bode_data(0.05, dt_s=dt)
        assert np.abs(b.sum_db).max() < 1e-6
        assert np.abs(b.sum_deg).max() < 1e-6
        i = np.argmin(np.abs(b.freq_hz - 0.05))
        assert b.lowpass_db[i] == pytest.approx(-3.01, abs=0.1)
        assert b.highpass_db[i] == pytest.approx(-3.01, abs=0.1)


def test_heading_noise_matches_a_monte_carlo_run_of_the_step():
    fc, dt, method = 0.2, 0.01, "backward_diff"
    gyro_nd, mag_sd = 0.05, 1.5  # dps/sqrt(Hz), deg
    pred = heading_noise(fc, dt, method, gyro_nd, mag_sd)
    rng = np.random.default_rng(2024)
    n = 60000
    gz = rng.normal(0, gyro_nd / math.sqrt(2 * dt), n)
    mag = 180.0 + rng.normal(0, mag_sd, n)
    out = run_filter(gz, mag, cf_coefficients(fc, dt, method), 180.0)
    sim = np.std(out[2000:] - 180.0)
    assert sim == pytest.approx(pred.total_deg, rel=0.06)
    # and the continuous approximation agrees for a crossover far below Nyquist
    cont = heading_noise_continuous(fc, dt, gyro_nd, mag_sd)
    assert cont.from_mag_deg == pytest.approx(pred.from_mag_deg, rel=0.02)
    assert cont.from_gyro_deg == pytest.approx(pred.from_gyro_deg, rel=0.02)


def test_noise_trade_off_has_an_interior_minimum():
    fcs = np.logspace(-3, 0.5, 40)
    tot = [heading_noise(f, 0.01, "backward_diff", 0.0038, 0.5).total_deg for f in fcs]
    i = int(np.argmin(tot))
    assert 0 < i < len(fcs) - 1


def test_gyro_bias_error_is_tau_times_bias():
    fc, bias = 0.05, 0.2
    rng_free = run_filter(np.full(20000, -bias), np.full(20000, 90.0),
                          cf_coefficients(fc, 0.01, "backward_diff"), 90.0)
    assert rng_free[-1] - 90.0 == pytest.approx(gyro_bias_error_deg(fc, bias), rel=0.01)
