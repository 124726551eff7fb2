"""Angle helpers shared by the symbolic blocks and the numeric pipeline.

All angles are in degrees. ``wrap360`` maps to [0, 360); ``wrap180`` maps a
difference to [-180, 180). In the generated C both become free: angles are
binary angles (65536 = 360 deg) and their wrap is the integer wrap.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

RAD2DEG = 180.0 / math.pi


def wrap360_sx(x: ca.SX) -> ca.SX:
    """Symbolic wrap to [0, 360) deg."""
    return x - 360.0 * ca.floor(x / 360.0)


def wrap180_sx(x: ca.SX) -> ca.SX:
    """Symbolic wrap of an angle difference to [-180, 180) deg."""
    return x - 360.0 * ca.floor((x + 180.0) / 360.0)


def wrap360(x: ArrayLike) -> NDArray[np.float64]:
    """Numeric wrap to [0, 360) deg."""
    a = np.asarray(x, dtype=float)
    out = a - 360.0 * np.floor(a / 360.0)
    # floor can leave exactly 360.0 for tiny negative inputs; fold it back
    return np.where(out >= 360.0, out - 360.0, out)


def wrap180(x: ArrayLike) -> NDArray[np.float64]:
    """Numeric wrap of an angle difference to [-180, 180) deg."""
    a = np.asarray(x, dtype=float)
    return a - 360.0 * np.floor((a + 180.0) / 360.0)


def angle_error(measured: ArrayLike, truth: ArrayLike) -> NDArray[np.float64]:
    """Signed smallest difference measured - truth in deg, wrap-aware."""
    return wrap180(np.asarray(measured, dtype=float) - np.asarray(truth, dtype=float))
