"""Inclination from the accelerometer (docs/device.md 4.5): roll, pitch and tilt.

Frame: body x/y/z of the PCB, z up when the board lies flat, so the
accelerometer at rest reads the specific force, +1 g on z when flat.

(2.1)/(2.2) one axis: Ax = 1 g sin(phi), Az = 1 g cos(phi); (2.3) Ax/Az = tan(phi);
(2.4) at rest Ax^2 + Ay^2 + Az^2 = (1 g)^2.

The three angles are ratios of accelerometer components, so they are computed
directly on calibrated counts: the scale (LSB/g) cancels.

(2.5) phi   = atan(Ax / sqrt(Ay^2 + Az^2))   roll: x axis from the horizontal plane
(2.6) theta = atan(Ay / sqrt(Ax^2 + Az^2))   pitch: y axis from the horizontal plane
(2.7) psi   = atan(sqrt(Ax^2 + Ay^2) / Az)   tilt: z axis from the vertical

The plain atan of (2.7) only covers 0..90 deg. The tilt must reach 180 deg (z
pointing down), so it is written as the four-quadrant atan2 of the non-negative
horizontal magnitude and the signed Az. (2.5) and (2.6) have a non-negative
denominator and are written as atan2 too, which is the same angle in -90..90
and stays defined when the denominator is 0.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .angles import RAD2DEG
from .blocks import Block, scalar_function
from .design import Design


def roll_pitch_tilt_block(design: Design) -> Block:
    """Block ``attitude``: roll (2.5), pitch (2.6) and tilt (2.7) from calibrated accel counts."""
    del design
    ax, ay, az = (ca.SX.sym(n) for n in ("ax_cnt", "ay_cnt", "az_cnt"))
    roll = RAD2DEG * ca.atan2(ax, ca.sqrt(ay * ay + az * az))  # (2.5)
    pitch = RAD2DEG * ca.atan2(ay, ca.sqrt(ax * ax + az * az))  # (2.6)
    tilt = RAD2DEG * ca.atan2(ca.sqrt(ax * ax + ay * ay), az)  # (2.7), four-quadrant
    fn = scalar_function(
        "attitude",
        {"ax_cnt": ax, "ay_cnt": ay, "az_cnt": az},
        {"roll_deg": roll, "pitch_deg": pitch, "tilt_deg": tilt},
    )
    return Block(
        name="attitude",
        function=fn,
        equations=("(2.5)", "(2.6)", "(2.7)"),
        summary="roll, pitch and tilt from the calibrated accelerometer (tilt 0..180 deg)",
        units={
            "ax_cnt": "count",
            "ay_cnt": "count",
            "az_cnt": "count",
            "roll_deg": "deg",
            "pitch_deg": "deg",
            "tilt_deg": "deg",
        },
    )


def tilt_deg(accel: ArrayLike) -> NDArray[np.float64]:
    """Numeric (2.7) over an (N, 3) array of accelerometer values in any unit."""
    a = np.asarray(accel, dtype=float)
    return RAD2DEG * np.arctan2(np.hypot(a[..., 0], a[..., 1]), a[..., 2])


def roll_deg(accel: ArrayLike) -> NDArray[np.float64]:
    """Numeric (2.5)."""
    a = np.asarray(accel, dtype=float)
    return RAD2DEG * np.arctan2(a[..., 0], np.hypot(a[..., 1], a[..., 2]))


def pitch_deg(accel: ArrayLike) -> NDArray[np.float64]:
    """Numeric (2.6)."""
    a = np.asarray(accel, dtype=float)
    return RAD2DEG * np.arctan2(a[..., 1], np.hypot(a[..., 0], a[..., 2]))


def blocks(design: Design) -> list[Block]:
    return [roll_pitch_tilt_block(design)]
