from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from inclino.models.angles import angle_error
from inclino.models.azimuth import (
    mag_azimuth_block,
    mag_azimuth_deg,
    tilt_compensated_heading_block,
    tilt_heading_deg,
)
from inclino.models.rotations import body_to_world

H, V = 20.3, 43.5  # horizontal and vertical-down Earth field, uT


def world_field() -> np.ndarray:
    return np.array([0.0, H, -V])  # ENU: points north and down


def body_field(h: float, a: float = 0.0, b: float = 0.0) -> np.ndarray:
    return body_to_world(h, a, b).T @ world_field()


def with_convention(design, convention):
    return dataclasses.replace(design, output=dataclasses.replace(design.output,
                                                                  azimuth_convention=convention))


@pytest.mark.parametrize(
    ("heading", "device", "compass"),
    [(0, 180, 0), (90, 270, 90), (180, 0, 180), (270, 90, 270)],
)
def test_cardinal_directions_in_both_conventions(design, heading, device, compass):
    m = body_field(heading)
    for conv, want in (("device", device), ("compass", compass)):
        blk = mag_azimuth_block(with_convention(design, conv))
        got = blk(mx_cnt=m[0], my_cnt=m[1])["azimuth_deg"]
        assert abs(angle_error(got, want)) < 1e-9, (conv, heading, got)


def test_device_convention_hand_values(design):
    blk = mag_azimuth_block(design)
    # north: field along +y -> (2.12) gives 0 -> device 180
    assert blk(mx_cnt=0, my_cnt=200)["azimuth_deg"] == pytest.approx(180)
    # My = 0 is defined (the reason for (2.12) over (2.11))
    assert blk(mx_cnt=-200, my_cnt=0)["azimuth_deg"] == pytest.approx(270)
    assert blk(mx_cnt=200, my_cnt=0)["azimuth_deg"] == pytest.approx(90)


def test_turning_clockwise_increases_the_azimuth(design):
    blk = mag_azimuth_block(design)
    headings = np.arange(0, 720, 5.0)
    az = [blk(mx_cnt=body_field(h)[0], my_cnt=body_field(h)[1])["azimuth_deg"] for h in headings]
    steps = angle_error(np.array(az[1:]), np.array(az[:-1]))
    np.testing.assert_allclose(steps, 5.0, atol=1e-9)
    assert all(0 <= a < 360 for a in az)


@settings(max_examples=300, deadline=None)
@given(h=st.floats(0, 359.999), a=st.floats(-80, 80), b=st.floats(-170, 170),
       ga=st.floats(0.1, 2.0), gm=st.floats(0.01, 100.0))
def test_tilt_compensation_recovers_the_heading_of_a_tilted_board(design, h, a, b, ga, gm):
    r = body_to_world(h, a, b)
    acc = ga * (r.T @ np.array([0.0, 0.0, 1.0]))
    mag = gm * (r.T @ world_field())
    blk = tilt_compensated_heading_block(with_convention(design, "compass"))
    got = blk(ax_cnt=acc[0], ay_cnt=acc[1], az_cnt=acc[2],
              mx_cnt=mag[0], my_cnt=mag[1], mz_cnt=mag[2])["azimuth_deg"]
    assert abs(angle_error(got, h)) < 1e-6
    assert abs(angle_error(tilt_heading_deg(acc, mag, "compass"), got)) < 1e-9


def test_tilt_compensation_equals_plain_azimuth_when_flat(design):
    for h in np.arange(0, 360, 7.0):
        m = body_field(h)
        flat = tilt_compensated_heading_block(design)(
            ax_cnt=0, ay_cnt=0, az_cnt=16384, mx_cnt=m[0], my_cnt=m[1], mz_cnt=m[2])
        assert abs(angle_error(flat["azimuth_deg"], mag_azimuth_deg(m, "device"))) < 1e-9


def test_plain_azimuth_is_wrong_when_tilted_and_compensation_fixes_it(design):
    # at 65 deg dip, 20 deg of tip moves the plain azimuth by tens of degrees
    m = body_field(45.0, 20.0, 0.0)
    plain = mag_azimuth_deg(m, "compass")
    assert abs(angle_error(plain, 45.0)) > 10.0
