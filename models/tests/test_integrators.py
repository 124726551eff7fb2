from __future__ import annotations

import math

import numpy as np
import pytest
from inclino.models.angles import angle_error, wrap360
from inclino.models.evaluate import evaluate_block
from inclino.models.integrators import (
    gyro_rectangle_block,
    gyro_trapezoid_block,
    integrate_rectangle,
    integrate_trapezoid,
)


def run(block, gz, start=0.0):
    state = {"azimuth_deg": start}
    if "gz_hold_dps" in block.states:
        state["gz_hold_dps"] = float(gz[0])
    return evaluate_block(block, {"gz_dps": gz}, {}, state)["azimuth_deg"]


def test_constant_rate_gives_a_linear_angle_clockwise(design):
    gz = np.full(250, -36.0)  # clockwise 36 deg/s for 2.5 s
    for blk in (gyro_rectangle_block(design), gyro_trapezoid_block(design)):
        az = run(blk, gz, start=350.0)
        assert az[-1] == pytest.approx(wrap360(350.0 + 90.0), abs=1e-9)
        assert np.all((az >= 0) & (az < 360))


def unwrapped_error(az, truth):
    return np.abs(angle_error(az, wrap360(truth)))


def test_trapezoid_beats_rectangle_on_a_fast_sine_turn(design):
    dt = design.sampling.dt_s
    t = np.arange(1, 201) * dt
    amp, f = 300.0, 1.0  # deg/s, Hz: a fast back-and-forth turn
    rate = amp * np.sin(2 * np.pi * f * t)
    gz = -rate  # clockwise heading rate is -G_z
    truth = amp / (2 * np.pi * f) * (1 - np.cos(2 * np.pi * f * t))
    rect = run(gyro_rectangle_block(design), gz)
    trap_blk = gyro_trapezoid_block(design)
    trap = evaluate_block(trap_blk, {"gz_dps": gz}, {}, {"azimuth_deg": 0.0, "gz_hold_dps": 0.0})
    e_rect = unwrapped_error(rect, truth).max()
    e_trap = unwrapped_error(trap["azimuth_deg"], truth).max()
    # rectangle error is O(dt): about dt/2 * (rate(t) - rate(0)), at most amp*dt/2;
    # |error| <= T_total * dt^2 / 12 * max|rate''| = 2 * 1e-4 / 12 * amp * (2 pi f)^2
    bound_trap = t[-1] * dt**2 / 12 * amp * (2 * np.pi * f) ** 2
    assert e_trap <= bound_trap * 1.01
    assert e_rect > 10 * e_trap
    assert e_rect == pytest.approx(amp * dt / 2, rel=0.05)


def test_slow_turn_rectangle_and_trapezoid_agree(design):
    t = np.arange(1000) * design.sampling.dt_s
    gz = -10.0 * np.sin(2 * np.pi * 0.05 * t)
    rect = run(gyro_rectangle_block(design), gz)
    trap = run(gyro_trapezoid_block(design), gz)
    # they differ by dt/2 * rate at most: 0.05 deg at 10 deg/s
    assert np.abs(angle_error(rect, trap)).max() <= 10.0 * design.sampling.dt_s / 2 * 1.001


def test_numeric_helpers_equal_the_blocks(design):
    rng = np.random.default_rng(7)
    gz = rng.normal(0, 100, 500)
    dt = design.sampling.dt_s
    np.testing.assert_allclose(
        angle_error(run(gyro_rectangle_block(design), gz, 10.0),
                    integrate_rectangle(gz, dt, 10.0)), 0, atol=1e-8)
    np.testing.assert_allclose(
        angle_error(run(gyro_trapezoid_block(design), gz, 10.0),
                    integrate_trapezoid(gz, dt, 10.0)), 0, atol=1e-8)


def test_trapezoid_is_the_sum_form(design):
    # one step from rate 0 to rate -100: area = dt/2 * (0 + 100) clockwise (2.10)
    out = gyro_trapezoid_block(design)(gz_dps=-100.0, gz_hold_dps_prev=0.0, azimuth_deg_prev=0.0)
    assert out["azimuth_deg"] == pytest.approx(design.sampling.dt_s / 2 * 100.0)
    assert out["gz_hold_dps"] == -100.0
    assert math.isfinite(out["azimuth_deg"])
