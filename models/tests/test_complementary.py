from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from inclino.models.angles import angle_error, wrap360
from inclino.models.complementary import (
    cf_coefficients,
    run_filter,
)
from inclino.models.design import DISCRETISATIONS
from inclino.models.evaluate import evaluate_block
from inclino.models.filter_lti import discrete_filter, discrete_paths
from inclino.models.system import instance, start_state


def with_filter(design, crossover_hz, method):
    return dataclasses.replace(
        design, filter=dataclasses.replace(design.filter, crossover_hz=crossover_hz,
                                           discretisation=method))


def run_block(design, gz, mag, psi0):
    cf = instance(design, "comp_filter")
    ins = {"gz_dps": gz, "mag_azimuth_deg": mag}
    # the system's start rule for the held inputs; the azimuth starts where the test says
    state = start_state(cf, {cf.inputs[k]: float(v[0]) for k, v in ins.items()})
    state["azimuth_deg"] = psi0
    return evaluate_block(cf.block, ins, {}, state)["azimuth_deg"]


@settings(max_examples=60, deadline=None)
@given(fc=st.floats(0.001, 10.0), method=st.sampled_from(DISCRETISATIONS))
def test_coefficients_equal_python_controls_discretisation(fc, method):
    dt = 0.01
    c = cf_coefficients(fc, dt, method)
    from_mag, from_rate = discrete_paths(fc, dt, method)
    # both paths: (n0 + n1 z^-1) / (1 - p z^-1); python-control gives them in z
    for tf, (n0, n1) in ((from_mag, (c.b0, c.b1)), (from_rate, (c.g0, c.g1))):
        num = np.atleast_1d(np.squeeze(tf.num[0][0]))
        den = np.atleast_1d(np.squeeze(tf.den[0][0]))
        num = num / den[0]
        den = den / den[0]
        assert den == pytest.approx([1.0, -c.pole], rel=1e-9, abs=1e-12)
        want = [n0, n1] if num.size == 2 else [n1]
        assert num == pytest.approx(want, rel=1e-8, abs=1e-12)


@pytest.mark.parametrize("method", DISCRETISATIONS)
def test_step_and_impulse_responses_equal_python_controls(design, method):
    d = with_filter(design, 0.2, method)
    n = 400
    sysd = discrete_filter(0.2, d.sampling.dt_s, method)
    # magnetometer step of 30 deg from 0, no rotation
    mag = np.full(n, 30.0)
    mag[0] = 0.0
    got = run_block(d, np.zeros(n), mag, 0.0)
    u = np.vstack([mag, np.zeros(n)])
    ref = control.forced_response(sysd, T=np.arange(n) * d.sampling.dt_s, U=u).outputs
    np.testing.assert_allclose(got, np.squeeze(ref), atol=1e-9)
    # gyro rate impulse: one sample of 100 deg/s clockwise (G_z = -100)
    gz = np.zeros(n)
    gz[1] = -100.0
    got = run_block(d, gz, np.zeros(n), 0.0)
    u = np.vstack([np.zeros(n), -gz])
    ref = control.forced_response(sysd, T=np.arange(n) * d.sampling.dt_s, U=u).outputs
    np.testing.assert_allclose(angle_error(got, np.squeeze(ref)), 0.0, atol=1e-9)


@pytest.mark.parametrize("method", DISCRETISATIONS)
def test_a_true_angle_seen_by_both_sensors_passes_unchanged(design, method):
    # L + H = 1: a consistent gyro rate and magnetometer angle give the angle itself
    d = with_filter(design, 0.5, method)
    dt = d.sampling.dt_s
    k = np.arange(2000)
    rate = 40.0  # clockwise, deg/s, constant: the rectangle rule (2.9) is exact
    truth = wrap360(180.0 + rate * k * dt)
    out = run_block(d, np.full(k.size, -rate), truth, 180.0 - rate * dt)
    if method in ("backward_diff", "bilinear"):
        # exact once the held inputs (started at sample 0, not -1) have decayed
        start = 0 if method == "backward_diff" else 1000
        np.testing.assert_allclose(angle_error(out[start:], truth[start:]), 0.0, atol=1e-9)
    else:
        # zoh holds m over the step, so the magnetometer path lags a ramp: the steady
        # error is r (tau - T / (1 - p)), about -r T / 2
        c = cf_coefficients(0.5, dt, method)
        lag = rate * (c.tau_s - dt / (1.0 - c.pole))
        assert lag == pytest.approx(-rate * dt / 2, rel=0.01)
        np.testing.assert_allclose(angle_error(out[-200:], truth[-200:]), lag, atol=1e-9)


@pytest.mark.parametrize("method", DISCRETISATIONS)
def test_heading_crossing_north_never_jumps(design, method):
    d = with_filter(design, 0.1, method)
    n = 3000
    rng = np.random.default_rng(11)
    dt = d.sampling.dt_s
    truth = 300.0 + np.cumsum(np.full(n, 20.0 * dt))  # crosses 360 twice
    mag_unwrapped = truth + rng.normal(0, 2.0, n)
    gz = -np.full(n, 20.0) + rng.normal(0, 0.5, n)
    wrapped = run_block(d, gz, wrap360(mag_unwrapped), float(wrap360(truth[0])))
    # the same filter on unwrapped angles (no wrap can occur below 360 + 300 + 600):
    # equal modulo 360 at every sample
    ref = run_filter(gz, mag_unwrapped, cf_coefficients(0.1, dt, method), truth[0])
    assert np.abs(angle_error(wrapped, ref)).max() < 1e-6
    steps = np.abs(angle_error(wrapped[1:], wrapped[:-1]))
    assert steps.max() < 1.0  # 0.2 deg per sample of turn plus a little noise
    assert np.all((wrapped >= 0) & (wrapped < 360))


def test_block_equals_the_numeric_reference(design):
    rng = np.random.default_rng(5)
    n = 500
    gz = rng.normal(0, 30, n)
    mag = wrap360(rng.normal(180, 40, n))
    for method in DISCRETISATIONS:
        d = with_filter(design, 0.3, method)
        blk = run_block(d, gz, mag, 10.0)
        ref = run_filter(gz, mag, cf_coefficients(0.3, d.sampling.dt_s, method), 10.0)
        assert np.abs(angle_error(blk, ref)).max() < 1e-8


def test_bad_crossover_is_rejected():
    with pytest.raises(ValueError, match="crossover_hz"):
        cf_coefficients(0.0, 0.01, "backward_diff")
    with pytest.raises(ValueError, match="Nyquist"):
        cf_coefficients(60.0, 0.01, "backward_diff")
    with pytest.raises(ValueError, match="discretisation 'euler'"):
        cf_coefficients(0.1, 0.01, "euler")
