from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from inclino.models.attitude import pitch_deg, roll_deg, roll_pitch_tilt_block, tilt_deg
from inclino.models.rotations import body_to_world


@pytest.mark.parametrize(
    ("acc", "roll", "pitch", "tilt"),
    [
        ((0, 0, 16384), 0, 0, 0),
        ((0, 0, -16384), 0, 0, 180),
        ((16384, 0, 0), 90, 0, 90),
        ((-16384, 0, 0), -90, 0, 90),
        ((0, 16384, 0), 0, 90, 90),
        ((0, -16384, 0), 0, -90, 90),
        ((1, 0, 1), 45, 0, 45),
        ((0, 1, -1), 0, 45, 135),
        ((1, 1, 0), 45, 45, 90),
        ((0, 0, 0), 0, 0, 0),  # atan2(0, 0) = 0: defined, not NaN
    ],
)
def test_hand_derived_vectors(design, acc, roll, pitch, tilt):
    out = roll_pitch_tilt_block(design)(ax_cnt=acc[0], ay_cnt=acc[1], az_cnt=acc[2])
    assert out["roll_deg"] == pytest.approx(roll, abs=1e-9)
    assert out["pitch_deg"] == pytest.approx(pitch, abs=1e-9)
    assert out["tilt_deg"] == pytest.approx(tilt, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(
    h=st.floats(0, 360),
    a=st.floats(-180, 180),
    b=st.floats(-180, 180),
    scale=st.floats(0.01, 30000),
)
def test_tilt_is_the_angle_between_body_z_and_up(design, h, a, b, scale):
    r = body_to_world(h, a, b)
    accel = scale * (r.T @ np.array([0.0, 0.0, 1.0]))
    # body z in the world is R's third column; its angle from up (atan2 form: acos is
    # ill-conditioned near 0 and 180 deg)
    truth = math.degrees(math.atan2(math.hypot(r[0, 2], r[1, 2]), r[2, 2]))
    out = roll_pitch_tilt_block(design)(ax_cnt=accel[0], ay_cnt=accel[1], az_cnt=accel[2])
    assert out["tilt_deg"] == pytest.approx(truth, abs=1e-7)
    assert 0.0 <= out["tilt_deg"] <= 180.0
    # (2.5)/(2.6): elevation of the x and y axes above the horizontal plane
    assert out["roll_deg"] == pytest.approx(math.degrees(math.asin(r[2, 0])), abs=1e-6)
    assert out["pitch_deg"] == pytest.approx(math.degrees(math.asin(r[2, 1])), abs=1e-6)


def test_numeric_helpers_equal_the_block(design):
    rng = np.random.default_rng(3)
    acc = rng.normal(size=(50, 3)) * 10000
    blk = roll_pitch_tilt_block(design)
    for row, t, r, p in zip(acc, tilt_deg(acc), roll_deg(acc), pitch_deg(acc), strict=True):
        out = blk(ax_cnt=row[0], ay_cnt=row[1], az_cnt=row[2])
        assert out["tilt_deg"] == pytest.approx(t, abs=1e-9)
        assert out["roll_deg"] == pytest.approx(r, abs=1e-9)
        assert out["pitch_deg"] == pytest.approx(p, abs=1e-9)


def test_tilt_turn_about_a_horizontal_axis_goes_0_180_0(design):
    angles = np.linspace(0, 360, 73)
    acc = np.array([body_to_world(0, t).T @ [0, 0, 1] for t in angles])
    tilt = tilt_deg(acc)
    assert tilt[0] == pytest.approx(0, abs=1e-9)
    assert tilt[36] == pytest.approx(180, abs=1e-9)
    assert tilt[-1] == pytest.approx(0, abs=1e-6)
    np.testing.assert_allclose(tilt, 180 - np.abs(180 - angles), atol=1e-9)
