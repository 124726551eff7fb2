"""Angles from the gyroscope (SYSTEM.md 4.6): rectangle and trapezoid integration.

(2.8) angle = angle_prev + G * dt, dt the time since the previous sample.
(2.9) rectangle rule over one step: area = dt * f(b), the current sample.
(2.10) trapezoid rule over one step: area = (b - a) / 2 * (f(a) + f(b)), the sum
form (the printed original's minus sign is a misprint).

The azimuth increases clockwise seen from above (both output conventions). With
the body z axis up a clockwise turn is a negative rotation about +z, so the
heading rate is -G_z. The result is wrapped to 0..360 deg; the gyro azimuth has
no reference to north and starts wherever its state is initialised.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .angles import wrap360, wrap360_sx
from .blocks import Block, Coefficient, scalar_function
from .design import Design

#: clockwise heading rate per unit of gyro z rate (body z up)
HEADING_RATE_PER_GZ = -1.0


def gyro_rectangle_block(design: Design) -> Block:
    """Block ``gyro_rect``: (2.8)/(2.9) rectangle integration of the z rate."""
    dt = design.sampling.dt_s
    gz, prev = ca.SX.sym("gz_dps"), ca.SX.sym("azimuth_deg_prev")
    az = wrap360_sx(prev + HEADING_RATE_PER_GZ * gz * dt)  # (2.8), (2.9)
    fn = scalar_function(
        "gyro_rect", {"gz_dps": gz, "azimuth_deg_prev": prev}, {"azimuth_deg": az}
    )
    return Block(
        name="gyro_rect",
        function=fn,
        equations=("(2.8)", "(2.9)"),
        summary=f"gyro azimuth by rectangle integration, dt = {dt:g} s",
        units={"gz_dps": "deg/s", "azimuth_deg_prev": "deg", "azimuth_deg": "deg"},
        states={"azimuth_deg": "azimuth_deg_prev"},
        angle_outputs=("azimuth_deg",),
        coefficients=(Coefficient("dt", dt, f"the sample period, dt = {dt:g} s "
                                  "(design.toml [sampling])"),),
    )


def gyro_trapezoid_block(design: Design) -> Block:
    """Block ``gyro_trap``: (2.8)/(2.10) trapezoid integration, sum form."""
    dt = design.sampling.dt_s
    gz = ca.SX.sym("gz_dps")
    gz_prev = ca.SX.sym("gz_hold_dps_prev")
    prev = ca.SX.sym("azimuth_deg_prev")
    area = dt / 2.0 * (gz_prev + gz)  # (2.10), sum form
    az = wrap360_sx(prev + HEADING_RATE_PER_GZ * area)  # (2.8)
    fn = scalar_function(
        "gyro_trap",
        {"gz_dps": gz, "gz_hold_dps_prev": gz_prev, "azimuth_deg_prev": prev},
        {"azimuth_deg": az, "gz_hold_dps": gz},
    )
    return Block(
        name="gyro_trap",
        function=fn,
        equations=("(2.8)", "(2.10)"),
        summary=f"gyro azimuth by trapezoid integration, dt = {dt:g} s",
        units={
            "gz_dps": "deg/s",
            "gz_hold_dps_prev": "deg/s",
            "gz_hold_dps": "deg/s",
            "azimuth_deg_prev": "deg",
            "azimuth_deg": "deg",
        },
        states={"azimuth_deg": "azimuth_deg_prev", "gz_hold_dps": "gz_hold_dps_prev"},
        angle_outputs=("azimuth_deg",),
        coefficients=(Coefficient("half_dt", dt / 2.0, f"dt / 2 of the trapezoid (2.10), "
                                  f"dt = {dt:g} s (design.toml [sampling])"),),
    )


def integrate_rectangle(
    gz_dps: ArrayLike, dt_s: float, initial_deg: float = 0.0
) -> NDArray[np.float64]:
    """Numeric (2.9) over a rate series; sample k includes rate k. Wrapped to [0, 360)."""
    rate = HEADING_RATE_PER_GZ * np.asarray(gz_dps, dtype=float)
    return wrap360(initial_deg + np.cumsum(rate * dt_s))


def integrate_trapezoid(
    gz_dps: ArrayLike, dt_s: float, initial_deg: float = 0.0, gz_initial_dps: float | None = None
) -> NDArray[np.float64]:
    """Numeric (2.10) over a rate series; the first step pairs rate 0 with ``gz_initial_dps``
    (default: rate 0 itself, i.e. a rectangle step). Wrapped to [0, 360)."""
    g = np.asarray(gz_dps, dtype=float)
    first = g[0] if gz_initial_dps is None else gz_initial_dps
    prev = np.concatenate(([first], g[:-1]))
    rate = HEADING_RATE_PER_GZ * (g + prev) / 2.0
    return wrap360(initial_deg + np.cumsum(rate * dt_s))


def blocks(design: Design) -> list[Block]:
    return [gyro_rectangle_block(design), gyro_trapezoid_block(design)]
