"""Ellipsoid / ellipse fit: recovery, the cheap methods as special cases, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from inclino.models import calibration, ellipsoid
from inclino.models.blocks import ModelError
from inclino.models.design import load_design

coord = st.floats(-2000.0, 2000.0, allow_nan=False)
angle = st.floats(-math.pi, math.pi)


def rotation(a: float, b: float, c: float) -> np.ndarray:
    """Rotation from z-y-x Euler angles."""
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cc, sc = math.cos(c), math.sin(c)
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cc, -sc], [0, sc, cc]])
    return rz @ ry @ rx


def sphere(n: int, seed: int) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def normalised_gram(w: np.ndarray) -> np.ndarray:
    g = w.T @ w
    return g / np.linalg.norm(g)


@settings(max_examples=40, deadline=None)
@given(coord, coord, coord, angle, angle, angle,
       st.lists(st.floats(0.5, 2.0), min_size=3, max_size=3), st.floats(100.0, 600.0),
       st.integers(0, 2**32 - 1))
def test_fit_recovers_centre_and_matrix_of_a_random_ellipsoid(cx, cy, cz, a, b, c, eig,
                                                              field, seed):
    rot = rotation(a, b, c)
    w_true = rot @ np.diag(eig) @ rot.T  # symmetric positive definite
    centre = np.array([cx, cy, cz])
    rng = np.random.default_rng(seed)
    noise = 1e-3 * field
    pts = centre + (field * sphere(2000, seed)) @ np.linalg.inv(w_true).T
    pts += rng.normal(0.0, noise, size=pts.shape)
    fit = ellipsoid.fit_ellipsoid(pts, field_strength=field)
    extent = field / min(eig)
    np.testing.assert_allclose(fit.centre, centre, atol=5e-3 * extent)
    np.testing.assert_allclose(normalised_gram(fit.matrix), normalised_gram(w_true), atol=5e-3)
    np.testing.assert_allclose(fit.matrix, fit.matrix.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(fit.matrix) > 0)
    norms = np.linalg.norm(fit.apply(pts), axis=1)
    assert np.std(norms) / np.mean(norms) < 1e-2
    assert np.mean(norms) == pytest.approx(field, rel=1e-2)
    assert fit.rms_residual < 1e-2 * field
    np.testing.assert_allclose(fit.semi_axes, np.sort(field / np.array(eig)), rtol=1e-2)


def test_noise_free_fit_is_exact_and_normalisations_differ_only_in_scale():
    rot = rotation(0.4, -0.7, 1.1)
    w_true = rot @ np.diag([0.6, 1.0, 1.7]) @ rot.T
    centre = np.array([32768.0 + 150.0, 32768.0 - 60.0, 32768.0 + 20.0])
    pts = centre + (190.0 * sphere(300, 3)) @ np.linalg.inv(w_true).T
    by_axes = ellipsoid.fit_ellipsoid(pts)
    by_data = ellipsoid.fit_ellipsoid(pts, normalise="data")
    by_field = ellipsoid.fit_ellipsoid(pts, field_strength=190.0)
    np.testing.assert_allclose(by_field.matrix, w_true, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(by_axes.centre, centre, atol=1e-7)
    assert by_axes.radius == pytest.approx(np.mean(by_axes.semi_axes), rel=1e-12)
    for fit in (by_axes, by_data, by_field):
        np.testing.assert_allclose(fit.matrix / fit.radius, w_true / 190.0, rtol=1e-8,
                                   atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(fit.apply(pts), axis=1), fit.radius,
                                   rtol=1e-9)


@settings(max_examples=30, deadline=None)
@given(coord, coord, coord, st.lists(st.floats(50.0, 800.0), min_size=3, max_size=3))
def test_axis_aligned_fit_is_the_per_axis_method(cx, cy, cz, radii):
    # lat/long grid that holds the six extremes, so (1.11) and (1.19) are exact too
    lat = np.linspace(-np.pi / 2, np.pi / 2, 31)
    lon = 2.0 * np.pi * np.arange(72) / 72
    la, lo = np.meshgrid(lat, lon)
    u = np.column_stack([(np.cos(la) * np.cos(lo)).ravel(), (np.cos(la) * np.sin(lo)).ravel(),
                         np.sin(la).ravel()])
    pts = u * np.array(radii) + np.array([cx, cy, cz])
    fit = ellipsoid.fit_ellipsoid(pts)  # normalised to the mean semi-axis, the avg of (1.20)
    cheap = calibration.mag_calibration(pts, axes="xyz")
    scale_tol = 1e-7 * max(radii) / min(radii)
    np.testing.assert_allclose(fit.matrix, cheap.matrix, atol=scale_tol)  # diagonal, (1.21)
    np.testing.assert_allclose(fit.centre, cheap.offset, atol=1e-7 * max(radii))  # (1.11)
    np.testing.assert_allclose(fit.apply(pts), cheap.apply(pts), atol=1e-6 * max(radii))


@settings(max_examples=40, deadline=None)
@given(coord, coord, st.floats(50.0, 800.0), st.floats(0.3, 0.9), angle)
def test_ellipse_fit_agrees_with_the_rotation_method(cx, cy, r, ratio, theta):
    t = 2.0 * np.pi * np.arange(3600) / 3600
    c, s = math.cos(theta), math.sin(theta)
    x, y = r * np.cos(t), ratio * r * np.sin(t)
    pts = np.column_stack([c * x - s * y + cx, s * x + c * y + cy])
    fit = ellipsoid.fit_ellipse(pts, field_strength=ratio * r)  # the rotation method's q
    rot = calibration.rotation_method(pts)
    np.testing.assert_allclose(fit.centre, [cx, cy], atol=1e-6 * r)
    np.testing.assert_allclose(fit.matrix, rot.matrix(rotate_back=True), atol=2e-3)
    np.testing.assert_allclose(fit.semi_axes, [ratio * r, r], rtol=1e-9)


def test_calibration_object_feeds_the_matrix_apply_block():
    rot = rotation(0.2, 0.3, -0.5)
    w_true = rot @ np.diag([0.8, 1.0, 1.3]) @ rot.T
    pts = np.array([10.0, 20.0, -30.0]) + (100.0 * sphere(200, 5)) @ np.linalg.inv(w_true).T
    fit = ellipsoid.fit_ellipsoid(pts)
    blk = calibration.mag_calibrate_matrix_apply()
    params = fit.calibration.parameters()
    out = blk(mx_cnt=pts[0, 0], my_cnt=pts[0, 1], mz_cnt=pts[0, 2], **params)
    np.testing.assert_allclose([out[f"m{a}_cal_cnt"] for a in "xyz"], fit.apply(pts[:1])[0],
                               rtol=1e-12)
    assert ellipsoid.blocks(load_design()) == []


# --- degenerate input --------------------------------------------------------


def test_too_few_points_is_named():
    with pytest.raises(ModelError, match=r"too few points: 8 \(an ellipsoid fit needs at least 9"):
        ellipsoid.fit_ellipsoid(sphere(8, 1))
    with pytest.raises(ModelError, match=r"too few points: 4 \(an ellipse fit needs at least 5"):
        ellipsoid.fit_ellipse(sphere(4, 1)[:, :2])


def test_points_in_a_plane_are_rejected_not_fitted():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    flat = np.column_stack([300 * np.cos(t) + 5, 200 * np.sin(t), np.full_like(t, 40.0)])
    with pytest.raises(ModelError, match=r"points lie in a plane.*fit_ellipse"):
        ellipsoid.fit_ellipsoid(flat)
    # a tilted plane is a plane too
    tilted = flat @ rotation(0.3, 0.8, -0.2).T
    with pytest.raises(ModelError, match="plane"):
        ellipsoid.fit_ellipsoid(tilted)
    # a flat turn with 1 % noise on z is still a plane (PLANAR_TOL)
    noisy = flat + np.random.default_rng(4).normal(0.0, 2.5, size=flat.shape)
    with pytest.raises(ModelError, match="plane"):
        ellipsoid.fit_ellipsoid(noisy)
    # the documented alternative: fit x, y in 2-D
    fit = ellipsoid.fit_ellipse(flat[:, :2])
    np.testing.assert_allclose(fit.centre, [5.0, 0.0], atol=1e-9)


def test_collinear_and_repeated_points_are_rejected():
    line = np.column_stack([np.linspace(0, 1, 20), np.linspace(0, 2, 20)])
    with pytest.raises(ModelError, match="points lie on a line"):
        ellipsoid.fit_ellipse(line)
    with pytest.raises(ModelError, match="all points are the same"):
        ellipsoid.fit_ellipsoid(np.ones((20, 3)))


def test_points_on_two_circles_do_not_determine_a_quadric():
    t = np.linspace(0, 2 * np.pi, 50, endpoint=False)
    ring = np.column_stack([np.cos(t), np.sin(t)])
    pts = np.vstack([np.column_stack([0.8 * ring, np.full(50, 0.6)]),
                     np.column_stack([0.8 * ring, np.full(50, -0.6)])])
    with pytest.raises(ModelError, match="do not determine a unique quadric"):
        ellipsoid.fit_ellipsoid(pts)


def test_a_hyperboloid_is_not_an_ellipsoid():
    u = np.random.default_rng(2).uniform(-2, 2, size=(400, 2))
    z = np.sqrt(u[:, 0] ** 2 + u[:, 1] ** 2 + 1.0) * np.sign(np.arange(400) % 2 - 0.5)
    pts = np.column_stack([u, z])  # two-sheet hyperboloid z^2 - x^2 - y^2 = 1
    with pytest.raises(ModelError, match="not an ellipsoid"):
        ellipsoid.fit_ellipsoid(pts)


def test_bad_arguments_are_named():
    pts = sphere(50, 0)
    with pytest.raises(ModelError, match="normalise"):
        ellipsoid.fit_ellipsoid(pts, normalise="volume")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="field_strength"):
        ellipsoid.fit_ellipsoid(pts, field_strength=0.0)
    with pytest.raises(ModelError, match=r"expected \(N, 3\)"):
        ellipsoid.fit_ellipsoid(pts[:, :2])
