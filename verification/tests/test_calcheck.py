"""verification/calcheck.py, the Python statement of the device's calibration checks."""

from __future__ import annotations

import numpy as np
from inclino.models.design import load_design
from inclino.verification.calcheck import TURN_MIN_DEG, expected_refusal, turn_span_deg


def _imu(gz_step: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(1)
    out = {f"{p}_{a}": np.round(rng.standard_normal(500) * s).astype(np.int64)
           for p, s in (("accel", 8.1), ("gyro", 1.76)) for a in "xyz"}
    out["gyro_z"] = out["gyro_z"] + np.where(np.arange(500) >= 250, gz_step, 0)
    return out


def _turn(turns: float, cx: float = 32768, cy: float = 32000, r: float = 208):
    a = 2 * np.pi * turns * np.arange(500) / 499
    return (np.round(cx + r * np.cos(a)).astype(np.int64),
            np.round(cy + r * np.sin(a)).astype(np.int64))


def test_stillness_at_rest_and_moving():
    d = load_design()
    assert expected_refusal(d, "k", _imu())[0] is False
    refuse, why = expected_refusal(d, "k", _imu(gz_step=300))
    assert refuse and why.startswith("gyro_z spread ") and why.endswith("limit 19")


def test_turn_span_about_the_batch_centre():
    assert abs(turn_span_deg(*_turn(1.25)) - 450.0) < 0.5
    assert abs(turn_span_deg(*_turn(499 / 500)) - 359.28) < 0.5  # one turn passes
    assert turn_span_deg(*_turn(0.9)) < TURN_MIN_DEG
    x, y = _turn(0.5)
    assert expected_refusal(load_design(), "a", {"mmc_x": x, "mmc_y": y})[0] is True
    assert expected_refusal(load_design(), "f", {"bm_x": x - 32768, "bm_y": y})[0] is True
    x, y = _turn(1.25)
    assert expected_refusal(load_design(), "g", {"bm_x": x, "bm_y": y})[0] is False
    assert expected_refusal(load_design(), "l", {})[0] is False
