"""Azimuth from the magnetometer (docs/device.md 4.7) and, beyond the device, tilt compensation.

Frame: body x/y/z of the PCB, z up when flat; the heading is that of the body y
axis, clockwise from magnetic north. With the board flat and y pointing north
the horizontal field lies along +y.

(2.11) psi = atan(Mx / My) covers only -90..90 deg and fails at My = 0, so the
device uses (2.12) psi = 180/pi * atan2(Mx, My) in -180..180 deg and maps it to
its output convention. For this frame the mappings are:

* ``device``  (docs/device.md 4.7): az = wrap360(180 - psi): north 180, east 270,
  south 0, west 90, increasing clockwise;
* ``compass``: az = wrap360(-psi): north 0, east 90, clockwise.

Both are ``wrap360(offset - psi)`` with offset 180 or 0 deg; the calibrated
counts enter directly, since atan2 does not depend on the common scale.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .angles import RAD2DEG, wrap360, wrap360_sx
from .blocks import Block, ModelError, scalar_function
from .design import Design

#: output convention -> heading offset [deg] added to -(2.12)
CONVENTION_OFFSET_DEG = {"device": 180.0, "compass": 0.0}


def convention_offset_deg(convention: str) -> float:
    try:
        return CONVENTION_OFFSET_DEG[convention]
    except KeyError:
        raise ModelError(
            f"unknown azimuth convention {convention!r}; expected one of "
            + ", ".join(CONVENTION_OFFSET_DEG)
        ) from None


def mag_azimuth_block(design: Design) -> Block:
    """Block ``mag_azimuth``: (2.12) on calibrated x/y counts, in the configured convention."""
    offset = convention_offset_deg(design.output.azimuth_convention)
    mx, my = ca.SX.sym("mx_cnt"), ca.SX.sym("my_cnt")
    psi = RAD2DEG * ca.atan2(mx, my)  # (2.12)
    az = wrap360_sx(offset - psi)
    fn = scalar_function("mag_azimuth", {"mx_cnt": mx, "my_cnt": my}, {"azimuth_deg": az})
    return Block(
        name="mag_azimuth",
        function=fn,
        equations=("(2.11)", "(2.12)"),
        summary=f"magnetometer azimuth of a flat board, {design.output.azimuth_convention} "
        "convention",
        units={"mx_cnt": "count", "my_cnt": "count", "azimuth_deg": "deg"},
        angle_outputs=("azimuth_deg",),
    )


def tilt_compensated_heading_block(design: Design) -> Block:
    """Block ``tilt_heading``: heading of a tilted board from accel and magnetometer.

    The gravity direction (from the accelerometer) defines the level frame: the
    board is rotated back about its y axis by b = atan2(-Ax, Az), then about x by
    the pitch (2.6), and (2.12) is applied to the levelled field. Writing the
    rotations with the accelerometer ratios instead of sin/cos of angles and
    scaling both atan2 arguments by sqrt(Ax^2 + Az^2) * |A| leaves one square root
    and no division:

        heading = atan2((Mz Ax - Mx Az) |A|, My (Ax^2 + Az^2) - Ay (Mx Ax + Mz Az))

    which reduces to (2.12)'s atan2(-Mx, My) when the board is flat. Valid while
    the y axis is not vertical (|pitch| < 90 deg).
    """
    offset = convention_offset_deg(design.output.azimuth_convention)
    names = ("ax_cnt", "ay_cnt", "az_cnt", "mx_cnt", "my_cnt", "mz_cnt")
    ax, ay, az, mx, my, mz = (ca.SX.sym(n) for n in names)
    norm_a = ca.sqrt(ax * ax + ay * ay + az * az)  # (2.4)
    east = (mz * ax - mx * az) * norm_a
    north = my * (ax * ax + az * az) - ay * (mx * ax + mz * az)
    heading = wrap360_sx(offset + RAD2DEG * ca.atan2(east, north))
    fn = scalar_function(
        "tilt_heading",
        dict(zip(names, (ax, ay, az, mx, my, mz), strict=True)),
        {"azimuth_deg": heading},
    )
    return Block(
        name="tilt_heading",
        function=fn,
        equations=("(2.4)", "(2.6)", "(2.12)"),
        summary="tilt-compensated magnetometer heading (beyond the device)",
        units={**dict.fromkeys(names, "count"), "azimuth_deg": "deg"},
        angle_outputs=("azimuth_deg",),
    )


def mag_azimuth_deg(mag: ArrayLike, convention: str) -> NDArray[np.float64]:
    """Numeric (2.12) + convention over an (N, >=2) array of calibrated field values."""
    m = np.asarray(mag, dtype=float)
    psi = RAD2DEG * np.arctan2(m[..., 0], m[..., 1])
    return wrap360(convention_offset_deg(convention) - psi)


def tilt_heading_deg(accel: ArrayLike, mag: ArrayLike, convention: str) -> NDArray[np.float64]:
    """Numeric tilt-compensated heading, same formula as :func:`tilt_compensated_heading_block`."""
    a = np.asarray(accel, dtype=float)
    m = np.asarray(mag, dtype=float)
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    mx, my, mz = m[..., 0], m[..., 1], m[..., 2]
    norm_a = np.sqrt(ax * ax + ay * ay + az * az)
    east = (mz * ax - mx * az) * norm_a
    north = my * (ax * ax + az * az) - ay * (mx * ax + mz * az)
    return wrap360(convention_offset_deg(convention) + RAD2DEG * np.arctan2(east, north))


def compass_to_convention(heading_deg: ArrayLike, convention: str) -> NDArray[np.float64]:
    """Map a compass heading (north 0, clockwise) to the configured output convention."""
    return wrap360(np.asarray(heading_deg, dtype=float) + convention_offset_deg(convention))


def blocks(design: Design) -> list[Block]:
    return [mag_azimuth_block(design), tilt_compensated_heading_block(design)]
