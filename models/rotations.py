"""Rotation matrices and the orientation parameterisation shared by models and plant.

World frame ENU (x east, y north, z up); body frame the PCB's x/y/z, z up when
flat. ``body_to_world(h, a, b) = Rz(-h) Rx(a) Ry(b)``: heading h clockwise from
north of the body y axis, then tips a about body x and b about body y.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def rot_x(deg: float) -> NDArray[np.float64]:
    t = math.radians(deg)
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(deg: float) -> NDArray[np.float64]:
    t = math.radians(deg)
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(deg: float) -> NDArray[np.float64]:
    t = math.radians(deg)
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def body_to_world(heading_deg: float, tip_a_deg: float = 0.0, tip_b_deg: float = 0.0) -> NDArray[
    np.float64
]:
    """R = Rz(-h) Rx(a) Ry(b), body -> world (ENU)."""
    return rot_z(-heading_deg) @ rot_x(tip_a_deg) @ rot_y(tip_b_deg)
