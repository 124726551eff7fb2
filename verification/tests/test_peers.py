"""Peers: frame conversions on noise-free boards, and finite errors on the device's tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from inclino.models.angles import angle_error
from inclino.models.design import load_design
from inclino.verification.accuracy import ALL_TESTS, AZIMUTH_TESTS, run_tests
from inclino.verification.peers import (
    PEERS,
    PeerInput,
    complementary_gain,
    format_peer_table,
    heading_tilt_from_matrix,
    peer_report,
    run_ahrs_complementary,
    run_ahrs_mahony,
    run_fusion,
    triad_matrix,
)
from scipy.spatial.transform import Rotation

H_UT, V_UT = 20.0, 43.0  # horizontal and vertical (down) field
DT_S = 0.01


def rz(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def rx(deg: float) -> np.ndarray:
    a = math.radians(deg)
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def board(heading_deg: float, upside_down: bool) -> np.ndarray:
    """R body -> ENU as the plant builds it (Rz(-h) Rx(a)); upside down = about x by 180."""
    return rz(-heading_deg) @ rx(180.0 if upside_down else 0.0)


def static_input(rot: np.ndarray, n: int) -> PeerInput:
    accel = rot.T @ np.array([0.0, 0.0, 1.0])  # specific force: +1 g up
    mag = rot.T @ np.array([0.0, H_UT, -V_UT])  # north and down
    # a tiny rate: ahrs Mahony skips an update whose gyro is exactly zero
    gyro = np.full((n, 3), 1e-6)
    return PeerInput(gyro, np.tile(accel, (n, 1)), np.tile(mag, (n, 1)), DT_S)


def _expected(heading_deg: float, upside_down: bool) -> tuple[float, float]:
    # upside down about x, body y points the other way
    return (heading_deg + 180.0) % 360.0 if upside_down else heading_deg, (
        180.0 if upside_down else 0.0)


CASES = [(h, up) for up in (False, True) for h in (0.0, 90.0, 180.0, 270.0)]
IDS = [f"{'down' if up else 'up'}-{int(h)}" for h, up in CASES]


def test_the_synthetic_board_pointing_east_has_compass_heading_90():
    heading, tilt = heading_tilt_from_matrix(board(90.0, False)[None])
    assert heading[0] == pytest.approx(90.0) and tilt[0] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(("heading_deg", "upside_down"), CASES, ids=IDS)
def test_fusion_reads_the_board_heading_and_tilt(heading_deg, upside_down):
    rot = run_fusion(static_input(board(heading_deg, upside_down), 1500), 500.0)
    heading, tilt = heading_tilt_from_matrix(rot[-1:])
    want_h, want_t = _expected(heading_deg, upside_down)
    assert abs(angle_error(heading[0], want_h)) < 0.1
    assert tilt[0] == pytest.approx(want_t, abs=0.1)


@pytest.mark.parametrize(("heading_deg", "upside_down"), CASES, ids=IDS)
def test_ahrs_complementary_reads_the_board_heading_and_tilt(heading_deg, upside_down):
    rot = run_ahrs_complementary(static_input(board(heading_deg, upside_down), 50), 0.05)
    heading, tilt = heading_tilt_from_matrix(rot[-1:])
    want_h, want_t = _expected(heading_deg, upside_down)
    assert abs(angle_error(heading[0], want_h)) < 0.1
    assert tilt[0] == pytest.approx(want_t, abs=0.1)


@pytest.mark.parametrize(("heading_deg", "upside_down"), CASES, ids=IDS)
def test_ahrs_mahony_converges_to_the_board_heading_and_tilt(heading_deg, upside_down):
    # started 20 deg off in heading and 10 deg in tilt: where it converges to is its
    # own reading of the frames, not the start we gave it
    rot0 = board(heading_deg, upside_down) @ Rotation.from_euler(
        "zx", [20.0, 10.0], degrees=True).as_matrix()
    x, y, z, w = Rotation.from_matrix(rot0).as_quat()
    rot = run_ahrs_mahony(static_input(board(heading_deg, upside_down), 12000),
                          np.array([w, x, y, z]))
    heading, tilt = heading_tilt_from_matrix(rot[[0, -1]])
    want_h, want_t = _expected(heading_deg, upside_down)
    assert abs(angle_error(heading[0], want_h)) > 5.0  # it really started off
    assert abs(angle_error(heading[1], want_h)) < 0.5
    assert tilt[1] == pytest.approx(want_t, abs=0.5)


@pytest.mark.parametrize(("heading_deg", "upside_down"), CASES, ids=IDS)
def test_triad_start_attitude_is_the_board(heading_deg, upside_down):
    rot = board(heading_deg, upside_down)
    inp = static_input(rot, 1)
    np.testing.assert_allclose(triad_matrix(inp.accel_g[0], inp.mag_ut[0]), rot, atol=1e-12)


def test_complementary_gain_is_our_first_order_crossover():
    tau = 1.0 / (2.0 * math.pi * 0.05)
    g = complementary_gain(0.05, DT_S)
    # one step of x = g x + (1 - g) u is the backward-difference low-pass of tau
    assert (1.0 - g) == pytest.approx(DT_S / (tau + DT_S))


@pytest.fixture(scope="module")
def report():
    design = load_design()
    return peer_report(design, run_tests(design, ALL_TESTS, fixed_point=False))


def test_peers_run_on_every_test_with_finite_errors(report):
    for test in ALL_TESTS:
        for est in (*PEERS, "ours L0"):
            row = report.row(test, est)
            assert math.isfinite(row.tilt.max_deg) and math.isfinite(row.tilt.mean_deg)
            if test in AZIMUTH_TESTS:
                assert row.heading is not None
                assert math.isfinite(row.heading.max_deg)
                assert math.isfinite(row.heading.mean_deg)
            else:
                assert row.heading is None


def test_quaternion_peers_agree_with_the_truth_within_a_few_degrees(report):
    # a wrong frame mapping would show as tens of degrees on real data
    for test in AZIMUTH_TESTS:
        for peer in ("fusion", "ahrs_mahony"):
            row = report.row(test, peer)
            assert row.heading is not None and row.heading.max_deg < 5.0
            assert row.tilt.max_deg < 1.0


def test_peer_table_names_every_estimator_and_the_shortfalls(report):
    text = format_peer_table(report)
    for label in ("xio Fusion", "ahrs Complementary", "ahrs Mahony", "ours L0"):
        assert label in text
    assert "Where ours (L0) is worse" in text
    for s in report.shortfalls:
        assert s.by_deg > 0.0 and s.reason
