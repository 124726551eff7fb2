"""Offsets (1.4)-(1.9), hard iron (1.11)/(1.12), soft iron (1.13)-(1.22)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from inclino.models import calibration, units
from inclino.models.blocks import Block, ModelError
from inclino.models.design import AccelConfig, load_design
from inclino.models.evaluate import evaluate_block

DESIGN = load_design()
LSB_PER_G = DESIGN.accel.lsb_per_g

seeds = st.integers(0, 2**32 - 1)
coord = st.floats(-2000.0, 2000.0, allow_nan=False)


def stream(block: Block, samples: np.ndarray, signals: list[str],
           state: dict[str, float]) -> dict[str, float]:
    """Step ``block`` sample by sample from ``state`` (keyed by state output name)."""
    out: dict[str, float] = {}
    state = {block.states[k]: v for k, v in state.items()}
    for row in samples:
        out = block(**dict(zip(signals, map(float, row), strict=True)), **state)
        state = {prev: out[new] for new, prev in block.states.items()}
    return out


def ellipse(centre, rx, ry, theta, n=3600, phase=0.0) -> np.ndarray:
    """Points of a full turn on an ellipse with semi-axes rx, ry turned by theta."""
    t = phase + 2.0 * np.pi * np.arange(n) / n
    x, y = rx * np.cos(t), ry * np.sin(t)
    c, s = math.cos(theta), math.sin(theta)
    return np.column_stack([c * x - s * y, s * x + c * y]) + np.asarray(centre)


def ellipsoid_grid(centre, radii, n_lat=91, n_lon=360) -> np.ndarray:
    """Axis-aligned ellipsoid on a latitude/longitude grid holding its six extremes."""
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat)
    lon = 2.0 * np.pi * np.arange(n_lon) / n_lon
    la, lo = np.meshgrid(lat, lon)
    u = np.column_stack([(np.cos(la) * np.cos(lo)).ravel(), (np.cos(la) * np.sin(lo)).ravel(),
                         np.sin(la).ravel()])
    return u * np.asarray(radii) + np.asarray(centre)


def at_rest(seed: int, bias: np.ndarray, noise_cnt: float, design=DESIGN, n=500) -> np.ndarray:
    rng = np.random.default_rng(seed)
    g = np.zeros(3)
    g[calibration.AXES.index(design.accel.gravity_axis)] = design.accel.lsb_per_g
    return bias + g + rng.normal(0.0, noise_cnt, size=(n, 3))


# --- accelerometer and gyroscope offsets -------------------------------------


@settings(max_examples=30, deadline=None)
@given(seeds, st.lists(st.floats(-500.0, 500.0), min_size=3, max_size=3),
       st.floats(0.5, 50.0))
def test_batch_mean_recovers_the_bias(seed, bias, noise_cnt):
    bias = np.array(bias)
    samples = at_rest(seed, bias, noise_cnt)
    tol = 6.0 * noise_cnt / math.sqrt(len(samples))
    np.testing.assert_allclose(calibration.accel_offsets(samples, DESIGN), bias, atol=tol)
    gyro = bias + np.random.default_rng(seed + 1).normal(0.0, noise_cnt, size=(500, 3))
    np.testing.assert_allclose(calibration.gyro_offsets(gyro), bias, atol=tol)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_gravity_axis_reads_plus_1_g_after_calibration(axis):
    design = dataclasses.replace(DESIGN, accel=AccelConfig(2, axis, 9.81))
    samples = at_rest(7, np.array([40.0, -25.0, 76.0]), 20.0, design)
    offsets = calibration.imu_offsets(samples, samples, design)
    cal_g = units.accel_cnt_to_g(offsets.apply_accel(samples), design)
    i = calibration.AXES.index(axis)
    assert cal_g[:, i].mean() == pytest.approx(1.0, abs=1e-12)
    others = [j for j in range(3) if j != i]
    np.testing.assert_allclose(cal_g[:, others].mean(axis=0), 0.0, atol=1e-12)
    # the gyro reads 0 on every axis, gravity or not (1.8)
    np.testing.assert_allclose(offsets.apply_gyro(samples).mean(axis=0), 0.0, atol=1e-9)


def test_original_device_z_offset_is_mean_minus_16384():
    # SENSORS.md: at +-2 g the original's z read about 16,460 counts at rest.
    samples = np.tile([0.0, 0.0, 16460.0], (500, 1))
    assert calibration.accel_offsets(samples, DESIGN)[2] == pytest.approx(76.0)


@settings(max_examples=10, deadline=None)
@given(seeds, st.lists(st.floats(-500.0, 500.0), min_size=3, max_size=3))
def test_streaming_accumulate_finalize_equals_numpy_batch(seed, bias):
    samples = np.round(at_rest(seed, np.array(bias), 30.0, n=200))  # integer counts
    acc = calibration.imu_offset_accumulate()
    sums = stream(acc, samples, ["x_cnt", "y_cnt", "z_cnt"],
                  calibration.accumulate_initial_state())
    assert sums["n"] == len(samples)
    fin_a = calibration.accel_offset_finalize(DESIGN)(**sums)
    fin_g = calibration.gyro_offset_finalize()(**sums)
    np.testing.assert_allclose([fin_a[f"a{a}_offset_cnt"] for a in "xyz"],
                               calibration.accel_offsets(samples, DESIGN), rtol=0, atol=1e-9)
    np.testing.assert_allclose([fin_g[f"g{a}_offset_cnt"] for a in "xyz"],
                               calibration.gyro_offsets(samples), rtol=0, atol=1e-9)
    # finalize outputs are named as the apply block's parameters: wiring by name
    assert set(fin_a) == set(calibration.accel_offset_apply().parameters)
    assert set(fin_g) == set(calibration.gyro_offset_apply().parameters)


def test_mapaccum_series_of_the_accumulators_equals_numpy_batch():
    samples = np.round(at_rest(11, np.array([12.0, -30.0, 76.0]), 40.0))
    sig = {f"{a}_cnt": samples[:, i] for i, a in enumerate("xyz")}
    run = evaluate_block(calibration.imu_offset_accumulate(), sig,
                         initial_state=calibration.accumulate_initial_state())
    last = {k: float(v[-1]) for k, v in run.items()}
    fin = calibration.accel_offset_finalize(DESIGN)(**last)
    np.testing.assert_allclose([fin[f"a{a}_offset_cnt"] for a in "xyz"],
                               calibration.accel_offsets(samples, DESIGN), atol=1e-9)
    pts = ellipse((32768.0 + 150.0, 32768.0 - 40.0), 190.0, 170.0, 0.4, n=500)
    mag = np.column_stack([pts, np.full(len(pts), 32768.0 + 300.0)])
    sig = {f"m{a}_cnt": mag[:, i] for i, a in enumerate("xyz")}
    run = evaluate_block(calibration.mag_minmax_accumulate(), sig,
                         initial_state=calibration.minmax_initial_state(0.0, 65535.0))
    last = {k: float(v[-1]) for k, v in run.items()}
    off = calibration.mag_hard_iron_finalize()(**last)
    np.testing.assert_allclose([off[f"offset_{a}_cnt"] for a in "xyz"],
                               calibration.hard_iron_offsets(mag), atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.lists(coord, min_size=6, max_size=6))
def test_offset_apply_blocks_equal_subtraction(v):
    raw, off = np.array(v[:3]), np.array(v[3:])
    offsets = calibration.ImuOffsets(accel_cnt=off, gyro_cnt=-off)
    a = calibration.accel_offset_apply()(
        ax_cnt=raw[0], ay_cnt=raw[1], az_cnt=raw[2], **offsets.accel_parameters())
    g = calibration.gyro_offset_apply()(
        gx_cnt=raw[0], gy_cnt=raw[1], gz_cnt=raw[2], **offsets.gyro_parameters())
    np.testing.assert_array_equal([a[f"a{x}_cal_cnt"] for x in "xyz"], raw - off)
    np.testing.assert_array_equal([g[f"g{x}_cal_cnt"] for x in "xyz"], raw + off)
    np.testing.assert_array_equal(offsets.apply_accel(raw[None, :])[0], raw - off)


def test_offset_objects_check_their_shapes():
    with pytest.raises(ModelError, match="accel_cnt"):
        calibration.ImuOffsets(accel_cnt=np.zeros(2), gyro_cnt=np.zeros(3))
    with pytest.raises(ModelError, match=r"accel_offsets: samples of shape \(5,\)"):
        calibration.accel_offsets(np.zeros(5), DESIGN)
    with pytest.raises(ModelError, match="too few samples"):
        calibration.gyro_offsets(np.zeros((0, 3)))


# --- hard iron ---------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(coord, coord, st.floats(20.0, 800.0), st.floats(20.0, 800.0),
       st.floats(-math.pi, math.pi), st.floats(0.0, 2 * math.pi))
def test_hard_iron_recovers_the_centre_of_a_turned_ellipse(cx, cy, rx, ry, theta, phase):
    pts = ellipse((cx, cy), rx, ry, theta, n=720, phase=phase)
    # extremes are missed by at most r (1 - cos(dt / 2)) ~ 5e-6 r for 720 samples
    np.testing.assert_allclose(calibration.hard_iron_offsets(pts), [cx, cy],
                               atol=1e-4 * max(rx, ry))


@settings(max_examples=10, deadline=None)
@given(coord, coord, coord, seeds)
def test_minmax_streaming_equals_batch_and_recovers_c(cx, cy, cz, seed):
    rng = np.random.default_rng(seed)
    radii = rng.uniform(100.0, 400.0, 3)
    pts = ellipsoid_grid((cx, cy, cz), radii, n_lat=13, n_lon=24)
    pts = pts[rng.permutation(len(pts))]
    acc = calibration.mag_minmax_accumulate()
    mm = stream(acc, pts, ["mx_cnt", "my_cnt", "mz_cnt"],
                calibration.minmax_initial_state(-1e9, 1e9))
    np.testing.assert_array_equal([mm[f"min_{a}_cnt"] for a in "xyz"], pts.min(axis=0))
    np.testing.assert_array_equal([mm[f"max_{a}_cnt"] for a in "xyz"], pts.max(axis=0))
    off = calibration.mag_hard_iron_finalize()(**mm)
    batch = calibration.hard_iron_offsets(pts)
    np.testing.assert_allclose([off[f"offset_{a}_cnt"] for a in "xyz"], batch, atol=1e-9)
    np.testing.assert_allclose(batch, [cx, cy, cz], atol=1e-9 * 3000)
    scales = calibration.mag_soft_iron_finalize("xyz")(**mm)
    np.testing.assert_allclose([scales[f"scale_{a}"] for a in "xyz"],
                               calibration.soft_iron_scales(pts), rtol=1e-12)


# --- per-axis soft iron ------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(coord, coord, st.floats(20.0, 800.0), st.floats(20.0, 800.0))
def test_per_axis_scales_make_an_axis_aligned_ellipse_a_circle(cx, cy, rx, ry):
    pts = ellipse((cx, cy), rx, ry, 0.0, n=3600)  # holds the four extremes exactly
    corrected = pts - calibration.hard_iron_offsets(pts)
    scale = calibration.soft_iron_scales(corrected)
    avg = (rx + ry) / 2.0
    np.testing.assert_allclose(scale, [avg / rx, avg / ry], rtol=1e-9)
    radius = np.linalg.norm(corrected * scale, axis=1)
    np.testing.assert_allclose(radius, avg, rtol=1e-9)


def test_soft_iron_scales_do_not_depend_on_the_hard_iron_shift():
    pts = ellipse((310.0, -120.0), 180.0, 230.0, 0.3, n=500)
    np.testing.assert_allclose(calibration.soft_iron_scales(pts),
                               calibration.soft_iron_scales(pts - [310.0, -120.0]), rtol=1e-12)


@settings(max_examples=30, deadline=None)
@given(coord, coord, coord, st.lists(st.floats(20.0, 800.0), min_size=3, max_size=3))
def test_per_axis_scales_make_an_axis_aligned_ellipsoid_a_sphere(cx, cy, cz, radii):
    pts = ellipsoid_grid((cx, cy, cz), radii)
    cal = calibration.mag_calibration(pts, axes="xyz")
    avg = float(np.mean(radii))
    np.testing.assert_allclose(cal.offset, [cx, cy, cz], atol=1e-9 * 3000)
    np.testing.assert_allclose(cal.scale, avg / np.array(radii), rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(cal.apply(pts), axis=1), avg, rtol=1e-9)
    np.testing.assert_array_equal(cal.matrix, np.diag(cal.scale))


def test_2d_calibration_uses_x_y_and_passes_z_through():
    xy = ellipse((200.0, -80.0), 190.0, 150.0, 0.0, n=400)
    pts = np.column_stack([xy, np.full(len(xy), 32768.0 - 300.0)])
    cal = calibration.mag_calibration(pts, axes="xy", z_offset_cnt=32768.0)
    avg = (190.0 + 150.0) / 2.0
    np.testing.assert_allclose(cal.offset, [200.0, -80.0, 32768.0], atol=1e-9)
    np.testing.assert_allclose(cal.scale, [avg / 190.0, avg / 150.0, 1.0], rtol=1e-12)
    np.testing.assert_allclose(cal.apply(pts)[:, 2], -300.0)
    # the xy finalize block averages over x and y only
    mm = {f"{k}_{a}_cnt": float(getattr(pts[:, i], k)()) for k in ("min", "max")
          for i, a in enumerate("xy")}
    out = calibration.mag_soft_iron_finalize("xy")(**mm)
    assert out == pytest.approx({"scale_x": cal.scale[0], "scale_y": cal.scale[1]}, rel=1e-12)


def test_soft_iron_rejects_an_axis_without_spread():
    pts = np.column_stack([np.linspace(-1, 1, 10), np.ones(10), np.linspace(0, 1, 10)])
    with pytest.raises(ModelError, match="no spread on axis y"):
        calibration.soft_iron_scales(pts)
    with pytest.raises(ModelError, match="axes"):
        calibration.mag_calibration(pts, axes="xz")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="axes"):
        calibration.mag_soft_iron_finalize("yz")  # type: ignore[arg-type]


@settings(max_examples=40, deadline=None)
@given(st.lists(coord, min_size=6, max_size=6),
       st.lists(st.floats(0.2, 5.0), min_size=3, max_size=3))
def test_apply_blocks_equal_the_numpy_calibrations(v, scale):
    raw, off = np.array(v[:3]), np.array(v[3:])
    cal = calibration.MagCalibration(offset=off, scale=np.array(scale))
    sig = dict(zip(["mx_cnt", "my_cnt", "mz_cnt"], map(float, raw), strict=True))
    out = calibration.mag_calibrate_apply()(**sig, **cal.parameters())
    expect = cal.apply(raw[None, :])[0]
    np.testing.assert_allclose([out[f"m{a}_cal_cnt"] for a in "xyz"], expect, rtol=1e-14)
    # the diagonal matrix form is the same calibration
    mat = cal.to_matrix()
    out_m = calibration.mag_calibrate_matrix_apply()(**sig, **mat.parameters())
    np.testing.assert_allclose([out_m[f"m{a}_cal_cnt"] for a in "xyz"], expect,
                               rtol=1e-12, atol=1e-9)
    # and a full matrix is W (m - c)
    w = np.outer(scale, scale[::-1]) + np.eye(3)
    full = calibration.MatrixCalibration(centre=off, matrix=w)
    out_f = calibration.mag_calibrate_matrix_apply()(**sig, **full.parameters())
    np.testing.assert_allclose([out_f[f"m{a}_cal_cnt"] for a in "xyz"], w @ (raw - off),
                               rtol=1e-12, atol=1e-8)


# --- rotation method ---------------------------------------------------------


def _mod_pi(angle: float) -> float:
    return (angle + math.pi / 2) % math.pi - math.pi / 2


@settings(max_examples=80, deadline=None)
@given(coord, coord, st.floats(50.0, 800.0), st.floats(0.3, 0.9),
       st.floats(-math.pi, math.pi), st.floats(0.0, 2 * math.pi))
def test_rotation_method_recovers_angle_and_ratio_of_a_turned_ellipse(
        cx, cy, r, ratio, theta, phase):
    q = ratio * r
    pts = ellipse((cx, cy), r, q, theta, n=3600, phase=phase)
    rot = calibration.rotation_method(pts)
    # the far point is off the major axis by at most half a sample step
    step = 2 * math.pi / 3600
    assert abs(_mod_pi(rot.alpha_rad - theta)) < step
    assert -math.pi / 2 <= rot.alpha_rad <= math.pi / 2
    assert rot.sigma == pytest.approx(ratio, rel=1e-5)
    for back in (True, False):
        radius = np.linalg.norm(rot.apply(pts, rotate_back=back), axis=1)
        np.testing.assert_allclose(radius, q, rtol=2 * step)


def test_rotation_matrix_forms_and_the_device_frame():
    pts = ellipse((15.0, -40.0), 200.0, 120.0, math.radians(120.0), n=3600)
    rot = calibration.rotation_method(pts)
    assert math.degrees(rot.alpha_rad) == pytest.approx(-60.0, abs=0.1)  # 120 mod 180
    back = rot.matrix(rotate_back=True)
    np.testing.assert_allclose(back, back.T, atol=1e-15)
    np.testing.assert_allclose(np.linalg.eigvalsh(back), [rot.sigma, 1.0], rtol=1e-12)
    # the device's formula stays in the ellipse frame: its output is the rotated-back
    # output turned by -alpha (1.17), so its azimuths are shifted by alpha
    dev = rot.apply(pts, rotate_back=False)
    np.testing.assert_allclose(dev, rot.apply(pts) @ rot.rotation_in().T, atol=1e-9)
    # the major axis maps onto x_rot (1.17): the far point R lands on (r, 0)
    far = np.argmax(np.linalg.norm(pts - rot.offset, axis=1))
    x_rot = (pts[far] - rot.offset) @ rot.rotation_in().T
    assert abs(x_rot[0]) == pytest.approx(rot.r, rel=1e-12)
    assert x_rot[1] == pytest.approx(0.0, abs=1e-9)
    # a 2-D matrix calibration embeds into the 3x3 apply block with z passed through
    params = rot.to_matrix().parameters(z_offset_cnt=5.0)
    assert params["w_22"] == 1.0 and params["w_02"] == 0.0 and params["c_z_cnt"] == 5.0


def test_rotation_method_rejects_data_through_the_centre():
    pts = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ModelError, match="centre"):
        calibration.rotation_method(pts)


# --- the block list ----------------------------------------------------------


def test_blocks_list_and_their_metadata():
    blks = {b.name: b for b in calibration.blocks(DESIGN)}
    assert list(blks) == [
        "imu_offset_accumulate", "accel_offset_finalize", "gyro_offset_finalize",
        "accel_offset_apply", "accel_calibrate_apply", "gyro_offset_apply",
        "mag_hard_iron_apply", "mag_minmax_accumulate",
        "mag_hard_iron_finalize", "mag_soft_iron_finalize_xy", "mag_soft_iron_finalize_xyz",
        "mag_calibrate_apply", "mag_calibrate_matrix_apply",
    ]
    acc = blks["mag_minmax_accumulate"]
    assert acc.states["min_x_cnt"] == "min_x_cnt_prev"
    assert acc.signal_inputs == ["mx_cnt", "my_cnt", "mz_cnt"]
    assert blks["mag_calibrate_apply"].signal_inputs == ["mx_cnt", "my_cnt", "mz_cnt"]
    assert len(blks["mag_calibrate_matrix_apply"].parameters) == 12
    assert "(1.4)" in blks["accel_offset_finalize"].equations
    assert blks["mag_soft_iron_finalize_xyz"].units["scale_z"] == "1"
    # the soft-iron finalize reads the accumulator's outputs by name
    assert set(blks["mag_soft_iron_finalize_xyz"].inputs) == set(acc.outputs)
    assert set(blks["mag_hard_iron_finalize"].outputs) <= set(
        blks["mag_calibrate_apply"].parameters)
