"""Truth motion: the parameterisation, body rates, specific force and segments."""

import math

import numpy as np
import pytest
from inclino.models.plant.motion import ScenarioError, build_motion
from scipy.integrate import trapezoid
from scipy.spatial.transform import Rotation


def _rng(seed=0):
    return np.random.default_rng(seed)


MIXED = [
    {"kind": "still", "duration_s": 0.5},
    {"kind": "turn_z", "turns": 1, "duration_s": 3},
    {"kind": "tilt_turn", "turns": 0.5, "duration_s": 2},
    {"kind": "handheld", "duration_s": 4, "heading_rms_deg": 30, "tilt_rms_deg": 10},
    {"kind": "set_angles", "start_deg": 0, "stop_deg": 60, "step_deg": 30, "dwell_s": 0.3},
    {"kind": "set_tilts", "start_deg": 10, "stop_deg": 50, "step_deg": 20, "dwell_s": 0.3},
    {"kind": "turn_z", "angle_deg": 200, "duration_s": 2, "direction": "ccw"},
]


def test_rotation_matches_scipy_intrinsic_zxy():
    tr = build_motion(MIXED, 100.0, _rng())
    # R = Rz(-h) Rx(a) Ry(b) is the intrinsic z-x'-y'' sequence (-h, a, b).
    ref = Rotation.from_euler(
        "ZXY", np.stack([-tr.heading_deg, tr.tip_a_deg, tr.tip_b_deg], -1), degrees=True
    ).as_matrix()
    np.testing.assert_allclose(tr.R, ref, atol=1e-12)


def test_body_rate_matches_finite_difference_of_R():
    fs = 1000.0
    tr = build_motion(MIXED, fs, _rng())
    R = tr.R
    dR = (R[2:] - R[:-2]) * (fs / 2.0)
    W = np.einsum("nji,njk->nik", R[1:-1], dR)  # R^T dR/dt = skew(w) [rad/s]
    np.testing.assert_allclose(W + np.transpose(W, (0, 2, 1)), 0.0, atol=1e-3)
    w_fd = np.degrees(np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1))
    scale = np.abs(tr.omega_b_dps).max()
    assert scale > 100.0
    np.testing.assert_allclose(w_fd, tr.omega_b_dps[1:-1], atol=1e-4 * scale)


@pytest.mark.parametrize(("direction", "sign"), [("cw", 1.0), ("ccw", -1.0)])
def test_turn_z_gyro_integral_equals_heading_change(direction, sign):
    fs = 100.0
    tr = build_motion(
        [
            {"kind": "still", "duration_s": 0.5},
            {"kind": "turn_z", "turns": 2, "duration_s": 7, "direction": direction},
            {"kind": "still", "duration_s": 0.5},
        ],
        fs,
        _rng(),
    )
    change = tr.heading_deg[-1] - tr.heading_deg[0]
    assert change == pytest.approx(sign * 720.0, abs=1e-9)
    # Turning clockwise seen from above makes gyro z negative.
    integral = -trapezoid(tr.omega_b_dps[:, 2], dx=1.0 / fs)
    assert integral == pytest.approx(sign * 720.0, abs=1e-6)
    assert np.all(sign * tr.omega_b_dps[:, 2] <= 1e-12)
    assert np.all(sign * tr.heading_rate_dps >= -1e-12)
    np.testing.assert_allclose(tr.omega_b_dps[:, :2], 0.0, atol=1e-12)
    assert tr.azimuth_deg.min() >= 0.0 and tr.azimuth_deg.max() < 360.0


def test_turn_z_rate_is_smooth_and_reaches_its_plateau():
    fs = 100.0
    ramp_s = 1.0
    tr = build_motion(
        [{"kind": "turn_z", "turns": 1, "duration_s": 10, "ramp_s": ramp_s}], fs, _rng()
    )
    peak = 360.0 / (10.0 - ramp_s)
    assert tr.heading_rate_dps.max() == pytest.approx(peak, rel=1e-9)
    assert tr.heading_rate_dps[0] == 0.0
    # The cosine ramp's steepest slope is peak * pi / (2 ramp): no jumps beyond it.
    assert np.abs(np.diff(tr.heading_rate_dps)).max() <= peak * math.pi / (2 * ramp_s) / fs


def test_specific_force_unit_norm_and_flat():
    tr = build_motion(MIXED, 100.0, _rng())
    np.testing.assert_allclose(np.linalg.norm(tr.accel_true_g, axis=1), 1.0, atol=1e-12)
    flat = tr.phase == "still"
    assert flat.sum() == 50
    np.testing.assert_allclose(tr.accel_true_g[flat], [[0.0, 0.0, 1.0]] * 50, atol=1e-12)
    np.testing.assert_allclose(tr.tilt_deg[flat], 0.0, atol=1e-6)


def test_tilt_turn_goes_0_180_0():
    fs = 100.0
    tr = build_motion(
        [{"kind": "tilt_turn", "duration_s": 10}, {"kind": "still", "duration_s": 0.5}], fs, _rng()
    )
    n_half = 500
    assert tr.tilt_deg[0] == pytest.approx(0.0, abs=1e-6)
    assert tr.tilt_deg[n_half] == pytest.approx(180.0, abs=1e-6)
    assert tr.tilt_deg[-1] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.diff(tr.tilt_deg[:n_half]) >= 0.0)
    assert np.all(np.diff(tr.tilt_deg[n_half:1000]) <= 0.0)
    # Upside down: gravity's reaction along -z of the body.
    np.testing.assert_allclose(tr.accel_true_g[n_half], [0.0, 0.0, -1.0], atol=1e-12)
    # Rotation about body x only: gyro x carries it, a full turn is 360 deg.
    assert trapezoid(tr.omega_b_dps[:, 0], dx=1.0 / fs) == pytest.approx(360.0, abs=1e-6)


def test_set_angles_dwell_headings_equal_set_values():
    tr = build_motion(
        [
            {"kind": "still", "duration_s": 1},
            {"kind": "turn_z", "turns": 1, "duration_s": 5},  # ends at 360 = north
            {"kind": "set_angles", "dwell_s": 1.5, "move_s": 0.5},
        ],
        100.0,
        _rng(),
    )
    dwell = ~np.isnan(tr.set_value_deg)
    values = np.unique(tr.set_value_deg[dwell])
    np.testing.assert_array_equal(values, np.arange(0.0, 361.0, 10.0))
    assert dwell.sum() == 37 * 150
    err = (tr.azimuth_deg[dwell] - tr.set_value_deg[dwell] + 180.0) % 360.0 - 180.0
    np.testing.assert_allclose(err, 0.0, atol=1e-9)
    np.testing.assert_allclose(tr.omega_b_dps[dwell], 0.0, atol=1e-12)
    # Always the short way: 10 deg steps clockwise, never a turn back.
    assert np.all(tr.heading_rate_dps[tr.phase == "set_angles"] >= -1e-12)


def test_set_tilts_dwell_tilts_equal_set_values():
    tr = build_motion(
        [
            {"kind": "handheld", "duration_s": 3, "tilt_rms_deg": 10},
            {"kind": "set_tilts", "dwell_s": 1.0, "move_s": 0.5},
        ],
        100.0,
        _rng(3),
    )
    dwell = ~np.isnan(tr.set_value_deg)
    np.testing.assert_array_equal(np.unique(tr.set_value_deg[dwell]), np.arange(0.0, 181.0, 10.0))
    np.testing.assert_allclose(tr.tilt_deg[dwell], tr.set_value_deg[dwell], atol=1e-6)


def test_handheld_is_seeded_smooth_and_returns_to_rest():
    seg = [{"kind": "handheld", "duration_s": 20, "heading_rms_deg": 20, "tilt_rms_deg": 5}]
    a = build_motion(seg, 100.0, _rng(7))
    b = build_motion(seg, 100.0, _rng(7))
    c = build_motion(seg, 100.0, _rng(8))
    np.testing.assert_array_equal(a.R, b.R)
    assert not np.array_equal(a.R, c.R)
    assert 5.0 < np.std(a.heading_deg) < 40.0
    assert 0.5 < np.sqrt(np.mean(a.tilt_deg**2)) < 15.0
    assert a.tilt_deg[0] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(a.omega_b_dps[0], 0.0, atol=1e-9)
    assert abs(a.heading_deg[-1]) < 0.01


def test_labels_default_to_kind():
    tr = build_motion(
        [{"kind": "still", "duration_s": 1, "label": "still"}, {"kind": "turn_z", "duration_s": 2}],
        100.0,
        _rng(),
    )
    assert list(np.unique(tr.phase)) == ["still", "turn_z"]
    assert tr.n == 300
    np.testing.assert_array_equal(np.bincount(tr.segment_index), [100, 200])


@pytest.mark.parametrize(
    ("segments", "words"),
    [
        ([{"kind": "spin", "duration_s": 1}], ["segment 0", "spin"]),
        ([{"kind": "still", "duration_s": 1}, {"kind": "turn_z", "duration_s": 1, "speed": 3}],
         ["segment 1", "turn_z", "speed"]),
        ([{"kind": "turn_z", "duration_s": -1}], ["segment 0", "turn_z", "duration_s"]),
        ([{"kind": "turn_z", "duration_s": 1, "direction": "up"}], ["turn_z", "direction"]),
        ([{"kind": "turn_z", "duration_s": 1, "turns": 1, "angle_deg": 90}],
         ["turns", "angle_deg"]),
        ([{"kind": "still"}], ["segment 0", "still", "duration_s"]),
        ([{"kind": "set_tilts", "stop_deg": 200}], ["set_tilts", "stop_deg"]),
        ([{"kind": "still", "duration_s": 0.001}], ["still", "duration_s"]),
        ([{"kind": "still", "duration_s": True}], ["still", "duration_s"]),
        ([], ["segment"]),
    ],
)
def test_bad_segments_raise_naming_index_kind_and_key(segments, words):
    with pytest.raises(ScenarioError) as exc:
        build_motion(segments, 100.0, _rng())
    for w in words:
        assert w in str(exc.value)
