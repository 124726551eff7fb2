from __future__ import annotations

import numpy as np
import pytest
from inclino.models import fits
from inclino.models.design import load_design
from inclino.models.plant.scenario import load_scenario, run_plant

DESIGN = load_design()


def _faces(n: int = 40) -> np.ndarray:
    return np.array([f"face_{f}" for f in fits.FACES for _ in range(n)])


def test_six_position_recovers_offsets_and_per_axis_scales():
    lsb = DESIGN.accel.lsb_per_g
    gain = np.array([1.004, 0.997, 1.002])
    bias = np.array([50.0, -80.0, 120.0])
    phase = _faces()
    rows = []
    for f in fits.FACES:
        axis, sign = "xyz".index(f[0]), (1.0 if f[1] == "+" else -1.0)
        g = np.zeros(3)
        g[axis] = sign
        rows += [g * lsb * gain + bias] * 40
    raw = np.round(np.array(rows)).astype(np.int64)
    p = fits.six_position(DESIGN, raw, phase)
    for i, a in enumerate("xyz"):
        assert p[f"offset_{a}_cnt"] == pytest.approx(bias[i], abs=0.5)
        assert p[f"scale_{a}"] == pytest.approx(1 / gain[i], rel=1e-4)
    # both faces of each axis then read exactly +-1 g
    for i, a in enumerate("xyz"):
        up = (lsb * gain[i] + bias[i] - p[f"offset_{a}_cnt"]) * p[f"scale_{a}"]
        assert up == pytest.approx(lsb, rel=1e-4)


def test_six_position_needs_the_faces_and_falls_back_to_one_position():
    with pytest.raises(ValueError, match="face_x"):
        fits.six_position(DESIGN, np.zeros((10, 3), dtype=np.int64), np.array(["still"] * 10))
    plant = run_plant(load_scenario("smoke"), DESIGN)
    p = fits.fit_parameters(DESIGN, plant, "six_position.accel")
    assert p is not None and p["scale_x"] == 1.0  # no faces in smoke: (1.4) offsets


def test_ellipse_fit_makes_a_coupled_soft_iron_a_circle():
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    circle = np.column_stack([200 * np.cos(t), 200 * np.sin(t), np.full_like(t, 30.0)])
    soft = np.array([[1.06, 0.04, 0.0], [0.04, 0.95, 0.0], [0.0, 0.0, 1.0]])
    centre = np.array([32868.0, 32600.0, 32500.0])
    raw = np.round(circle @ soft.T + centre).astype(np.int64)
    p = fits.ellipse(raw, np.array(["cal_turn"] * len(t)))
    c = np.array([p["c_x_cnt"], p["c_y_cnt"]])
    w = np.array([[p["w_00"], p["w_01"]], [p["w_10"], p["w_11"]]])
    cal = (raw[:, :2] - c) @ w.T
    r = np.hypot(cal[:, 0], cal[:, 1])
    assert np.ptp(r) / r.mean() < 0.01  # a circle to within rounding of the counts
    assert p["w_22"] == 1.0 and p["c_z_cnt"] == pytest.approx(32500 + 30, abs=1)


def test_the_tilt_scenarios_carry_the_six_faces():
    for name in ("set_tilts", "tilt_edge_turn"):
        tr = run_plant(load_scenario(name), DESIGN).trace
        assert fits.has_faces(tr.phase)
        for f in fits.FACES:
            idx = fits.face_samples(tr.phase, f)
            axis, sign = "xyz".index(f[0]), (1.0 if f[1] == "+" else -1.0)
            np.testing.assert_allclose(tr.accel_true_g[idx, axis], sign, atol=1e-9)
