"""codegen/checks.py: the stillness thresholds of `k` follow the noise model and the design."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from inclino.codegen.checks import SIGMAS, still_thresholds
from inclino.models.design import load_design

DESIGN = Path(__file__).resolve().parents[2] / "models" / "design.toml"


def test_thresholds_are_ten_sigma_of_the_datasheet_noise_plus_a_count():
    t = still_thresholds(load_design())
    # SENSORS.md: 70 ug/sqrt(Hz) and 0.0038 dps/sqrt(Hz); 100 Hz ODR -> 50 Hz band;
    # +-2 g -> 16384 LSB/g, +-500 dps -> 65.5 LSB/dps
    assert t.accel_sigma_cnt == math.sqrt(50.0) * 70e-6 * 16384
    assert t.accel_spread_max_cnt == math.ceil(10 * 8.1096) + 1 == 83
    assert t.gyro_spread_max_cnt == math.ceil(10 * 0.0038 * math.sqrt(50.0) * 65.5) + 1 == 19


def test_a_coarser_range_gives_a_smaller_count_threshold(tmp_path):
    text = DESIGN.read_text().replace("full_scale_g = 2 ", "full_scale_g = 4 ")
    assert "full_scale_g = 4" in text
    p = tmp_path / "design.toml"
    p.write_text(text)
    t = still_thresholds(load_design(p))
    assert t.accel_spread_max_cnt == math.ceil(10 * 70e-6 * math.sqrt(50.0) * 8192) + 1


def test_rest_passes_and_a_slow_turn_does_not():
    """500 samples of white noise at the model's sigma: the spread stays under the
    threshold in 2000 batches; a turn at 2 dps (131 counts) starting halfway does not."""
    t = still_thresholds(load_design())
    rng = np.random.default_rng(7)
    noise = np.round(rng.standard_normal((2000, 500)) * t.gyro_sigma_cnt)
    spreads = noise.max(axis=1) - noise.min(axis=1)
    assert spreads.max() <= t.gyro_spread_max_cnt
    assert np.median(spreads) < 0.7 * SIGMAS * t.gyro_sigma_cnt
    turn = noise[0] + np.where(np.arange(500) >= 250, 2.0 * 65.5, 0.0)
    assert turn.max() - turn.min() > t.gyro_spread_max_cnt
