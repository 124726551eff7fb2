"""Thresholds of the device's calibration checks, derived from the sensor noise model.

``k`` (offsets at rest, (1.4) (1.8)) must refuse a batch during which the board
moved. The measure is the spread (max - min) of each raw axis over the batch; at
rest it is white noise only (models/plant/sensors.py: the IIM-42652's typical
noise densities from SENSORS.md, integrated over the ODR's Nyquist band, the
sample rate / 2 of design.toml [sampling]). The expected range of N normal
samples is about 6 sigma for N = 500; the threshold is ``SIGMAS`` sigmas plus one
count of quantisation, so that a board at rest is refused with a probability
below 1e-3 per batch (each extreme beyond 5 sigma: 500 * 5.7e-7 per axis), while
any turn or tap (hundreds of counts of gyro rate) is caught.

The magnetometer coverage check of a, b, f, g (one full turn of the horizontal
field) needs no noise figure: its limit is in firmware/app/app_calcheck.h.

Rendered into ``generated/inc_checks.h`` (templates/c/inc_checks.h.j2), used by
firmware/app/app_calcheck.c.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from inclino.models.design import Design
from inclino.models.plant.sensors import (
    IIM42652_ACCEL_NOISE_G_RTHZ,
    IIM42652_GYRO_NOISE_DPS_RTHZ,
)
from jinja2 import Environment

#: stillness threshold in noise sigmas (see the module docstring)
SIGMAS = 10.0


@dataclass(frozen=True)
class StillThresholds:
    accel_sigma_cnt: float
    gyro_sigma_cnt: float
    accel_spread_max_cnt: int
    gyro_spread_max_cnt: int
    bandwidth_hz: float


def still_thresholds(design: Design) -> StillThresholds:
    bw = design.sampling.sample_rate_hz / 2.0
    a_sigma = IIM42652_ACCEL_NOISE_G_RTHZ * math.sqrt(bw) * design.accel.lsb_per_g
    g_sigma = IIM42652_GYRO_NOISE_DPS_RTHZ * math.sqrt(bw) * design.gyro.lsb_per_dps
    return StillThresholds(
        a_sigma, g_sigma,
        math.ceil(SIGMAS * a_sigma) + 1, math.ceil(SIGMAS * g_sigma) + 1, bw,
    )


def render(design: Design, env: Environment, common: dict[str, object]) -> dict[str, str]:
    t = still_thresholds(design)
    text = env.get_template("c/inc_checks.h.j2").render(
        t=t, sigmas=SIGMAS, accel_density=IIM42652_ACCEL_NOISE_G_RTHZ,
        gyro_density=IIM42652_GYRO_NOISE_DPS_RTHZ, lsb_per_g=design.accel.lsb_per_g,
        lsb_per_dps=design.gyro.lsb_per_dps, **common,
    )
    return {"inc_checks.h": text}
