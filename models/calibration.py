"""Calibration of the IMU offsets and of the magnetometers (SYSTEM.md 4.2-4.4).

Equations (1.4)..(1.9) (accelerometer and gyroscope offsets), (1.11)/(1.12) (hard
iron), (1.13)..(1.18) (2-D rotation method) and (1.19)..(1.22) (simplified per-axis
soft iron). The device calibrates on raw counts; every value here is in counts
unless its name says otherwise.

Three forms:

* **streaming blocks** (:func:`blocks`): what the device runs, and what the code
  generator lowers to C. A calibration is an *accumulate* block stepped once per
  sample (state as ``*_prev`` inputs) followed by a *finalize* block run once on the
  accumulated state, whose outputs carry the same names as the parameters of the
  matching *apply* block, so the pipeline wires them by name:

  ``imu_offset_accumulate`` -> ``accel_offset_finalize`` / ``gyro_offset_finalize``
  -> ``accel_offset_apply`` / ``gyro_offset_apply``;
  ``mag_minmax_accumulate`` -> ``mag_hard_iron_finalize`` + ``mag_soft_iron_finalize_xy``
  (or ``_xyz``) -> ``mag_calibrate_apply``.

  The finalize blocks divide by the sample count and by the axis spans: they run
  once per calibration, not per sample (the stated exception to the no-division
  rule of ARCHITECTURE.md). The per-sample apply blocks only subtract and multiply.
* **numpy batch functions** on ``(N, 3)`` (or ``(N, 2)``) sample arrays, for the
  simulator and for tests; they equal the streaming form.
* **parameter objects** (:class:`ImuOffsets`, :class:`MagCalibration`,
  :class:`MatrixCalibration`, :class:`RotationCalibration`) that the simulator passes
  around; each can apply itself and give the apply block's parameters by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from .blocks import Block, ModelError, scalar_function
from .design import Design

FloatArray = npt.NDArray[np.float64]

AXES = ("x", "y", "z")
MagAxes = Literal["xy", "xyz"]


# --- shared checks -----------------------------------------------------------


def as_samples(samples: npt.ArrayLike, width: int | tuple[int, ...], where: str,
               min_rows: int = 1) -> FloatArray:
    """``samples`` as a float ``(N, width)`` array, or :class:`ModelError` naming ``where``."""
    arr = np.asarray(samples, dtype=float)
    widths = (width,) if isinstance(width, int) else width
    if arr.ndim != 2 or arr.shape[1] not in widths:
        want = " or ".join(f"(N, {w})" for w in widths)
        raise ModelError(f"{where}: samples of shape {arr.shape}: expected {want}")
    if arr.shape[0] < min_rows:
        raise ModelError(
            f"{where}: too few samples: {arr.shape[0]} < {min_rows}"
        )
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{where}: samples contain NaN or infinity")
    return arr


def _vector(value: npt.ArrayLike, n: int, what: str) -> FloatArray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ModelError(f"{what}: shape {arr.shape}: expected ({n},)")
    return arr


# --- parameter objects -------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ImuOffsets:
    """Accelerometer and gyroscope offsets [counts], (1.4) and (1.8).

    Attributes:
        accel_cnt: (3,) accelerometer offsets x, y, z; the gravity axis has 1 g removed.
        gyro_cnt: (3,) gyroscope offsets x, y, z.
    """

    accel_cnt: FloatArray
    gyro_cnt: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "accel_cnt", _vector(self.accel_cnt, 3, "ImuOffsets.accel_cnt"))
        object.__setattr__(self, "gyro_cnt", _vector(self.gyro_cnt, 3, "ImuOffsets.gyro_cnt"))

    def apply_accel(self, samples_cnt: npt.ArrayLike) -> FloatArray:
        """(1.5) ``cal = new - offset`` on ``(N, 3)`` accelerometer counts."""
        return as_samples(samples_cnt, 3, "ImuOffsets.apply_accel") - self.accel_cnt

    def apply_gyro(self, samples_cnt: npt.ArrayLike) -> FloatArray:
        """(1.9) ``cal = new - offset`` on ``(N, 3)`` gyroscope counts."""
        return as_samples(samples_cnt, 3, "ImuOffsets.apply_gyro") - self.gyro_cnt

    def accel_parameters(self) -> dict[str, float]:
        """Parameters of ``accel_offset_apply``: ``ax_offset_cnt, ay_offset_cnt, az_offset_cnt``."""
        return {f"a{a}_offset_cnt": float(v) for a, v in zip(AXES, self.accel_cnt, strict=True)}

    def gyro_parameters(self) -> dict[str, float]:
        """Parameters of ``gyro_offset_apply``: ``gx_offset_cnt, gy_offset_cnt, gz_offset_cnt``."""
        return {f"g{a}_offset_cnt": float(v) for a, v in zip(AXES, self.gyro_cnt, strict=True)}


@dataclass(frozen=True, eq=False)
class MatrixCalibration:
    """Hard iron plus a soft-iron matrix: ``cal = W @ (m - c)``.

    Works for 2 axes (x, y) or 3. The per-axis method is the case ``W = diag(scale)``,
    the rotation method and the ellipsoid fit give a full (symmetric) ``W``.

    Attributes:
        centre: (k,) hard-iron offset c [counts].
        matrix: (k, k) soft-iron matrix W [1].
    """

    centre: FloatArray
    matrix: FloatArray

    def __post_init__(self) -> None:
        c = np.asarray(self.centre, dtype=float).reshape(-1)
        if c.shape not in ((2,), (3,)):
            raise ModelError(f"MatrixCalibration.centre: shape {c.shape}: expected (2,) or (3,)")
        w = np.asarray(self.matrix, dtype=float)
        if w.shape != (c.size, c.size):
            raise ModelError(
                f"MatrixCalibration.matrix: shape {w.shape}: expected ({c.size}, {c.size})"
            )
        object.__setattr__(self, "centre", c)
        object.__setattr__(self, "matrix", w)

    @property
    def n_axes(self) -> int:
        return int(self.centre.size)

    def apply(self, samples: npt.ArrayLike) -> FloatArray:
        """``W (m - c)`` for every row of ``(N, k)`` samples."""
        m = as_samples(samples, self.n_axes, "MatrixCalibration.apply")
        return (m - self.centre) @ self.matrix.T

    def parameters(self, z_offset_cnt: float = 0.0) -> dict[str, float]:
        """Parameters of ``mag_calibrate_matrix_apply``: ``c_x_cnt..c_z_cnt, w_00..w_22``.

        A 2-D calibration is embedded with ``w_22 = 1``, no z cross-terms and
        ``c_z_cnt = z_offset_cnt``, so z passes through.
        """
        c = np.zeros(3)
        w = np.eye(3)
        k = self.n_axes
        c[:k] = self.centre
        w[:k, :k] = self.matrix
        if k == 2:
            c[2] = z_offset_cnt
        out = {f"c_{a}_cnt": float(c[i]) for i, a in enumerate(AXES)}
        out.update({f"w_{i}{j}": float(w[i, j]) for i in range(3) for j in range(3)})
        return out


@dataclass(frozen=True, eq=False)
class MagCalibration:
    """Hard iron (1.11) and simplified per-axis soft iron (1.21), applied by (1.22).

    Attributes:
        offset: (3,) hard-iron offsets [counts] (for raw MMC counts they include the
            zero-field count).
        scale: (3,) soft-iron scale factors [1]; a 2-D calibration has ``scale[2] = 1``.
    """

    offset: FloatArray
    scale: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", _vector(self.offset, 3, "MagCalibration.offset"))
        object.__setattr__(self, "scale", _vector(self.scale, 3, "MagCalibration.scale"))

    @property
    def matrix(self) -> FloatArray:
        """The equivalent 3x3 soft-iron matrix ``W = diag(scale)``."""
        return np.diag(self.scale)

    def apply(self, samples_cnt: npt.ArrayLike) -> FloatArray:
        """(1.22) ``cal = (new - offset) * scale`` on ``(N, 3)`` counts."""
        m = as_samples(samples_cnt, 3, "MagCalibration.apply")
        return (m - self.offset) * self.scale

    def apply_hard_iron(self, samples_cnt: npt.ArrayLike) -> FloatArray:
        """(1.12) ``cal_HI = new - offset`` on ``(N, 3)`` counts."""
        return as_samples(samples_cnt, 3, "MagCalibration.apply_hard_iron") - self.offset

    def parameters(self) -> dict[str, float]:
        """Parameters of ``mag_calibrate_apply``: ``offset_x_cnt..z``, ``scale_x..z``."""
        out = {f"offset_{a}_cnt": float(v) for a, v in zip(AXES, self.offset, strict=True)}
        out.update({f"scale_{a}": float(v) for a, v in zip(AXES, self.scale, strict=True)})
        return out

    def to_matrix(self) -> MatrixCalibration:
        """The same calibration as ``W (m - c)`` with ``c = offset``, ``W = diag(scale)``."""
        return MatrixCalibration(centre=self.offset.copy(), matrix=self.matrix)


@dataclass(frozen=True, eq=False)
class RotationCalibration:
    """Result of the 2-D rotation method (1.13)..(1.18).

    Attributes:
        offset: (2,) hard-iron offset (1.11) of x, y [counts].
        alpha_rad: direction of the major semi-axis (1.16), in -pi/2..pi/2.
        r: major semi-axis |R| (1.14) [counts].
        q: minor semi-axis |Q| (1.15) [counts].
    """

    offset: FloatArray
    alpha_rad: float
    r: float
    q: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", _vector(self.offset, 2, "RotationCalibration.offset"))

    @property
    def sigma(self) -> float:
        """(1.18) ``sigma = q / r``, the scale applied to the major-axis component."""
        return self.q / self.r

    def rotation_in(self) -> FloatArray:
        """(1.17) rotation into the ellipse frame: ``[[cos a, sin a], [-sin a, cos a]]``."""
        c, s = math.cos(self.alpha_rad), math.sin(self.alpha_rad)
        return np.array([[c, s], [-s, c]])

    def matrix(self, rotate_back: bool = True) -> FloatArray:
        """The method as one 2x2 matrix ``M`` with ``cal = M (m - offset)``.

        ``rotate_back=False`` is the device's formula: rotate into the ellipse frame
        (1.17), scale the major-axis component by sigma (1.18), and stay in that frame,
        so every azimuth computed from the result is turned by ``-alpha``:
        ``M = diag(sigma, 1) Rot(-alpha)``.

        ``rotate_back=True`` (the default, for azimuth use) also rotates back, so the
        board's frame is unchanged: ``M = Rot(alpha) diag(sigma, 1) Rot(-alpha)``,
        symmetric positive definite with eigenvalues sigma (major axis) and 1. The
        calibrated circle has the radius of the minor semi-axis q.
        """
        rot = self.rotation_in()
        m = np.diag([self.sigma, 1.0]) @ rot
        return rot.T @ m if rotate_back else m

    def apply(self, xy_cnt: npt.ArrayLike, rotate_back: bool = True) -> FloatArray:
        """Hard iron (1.12), then rotation (1.17) and scaling (1.18) of ``(N, 2)`` x, y."""
        m = as_samples(xy_cnt, 2, "RotationCalibration.apply")
        return (m - self.offset) @ self.matrix(rotate_back).T

    def to_matrix(self, rotate_back: bool = True) -> MatrixCalibration:
        """The calibration as a 2-D :class:`MatrixCalibration`."""
        return MatrixCalibration(centre=self.offset.copy(), matrix=self.matrix(rotate_back))


# --- numpy batch functions ---------------------------------------------------


def gyro_offsets(samples_cnt: npt.ArrayLike) -> FloatArray:
    """(1.8) gyroscope offsets: the per-axis mean of ``(N, 3)`` samples at rest."""
    return as_samples(samples_cnt, 3, "gyro_offsets").mean(axis=0)


def accel_offsets(samples_cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """(1.4) accelerometer offsets: per-axis mean at rest, minus 1 g on the gravity axis.

    The board lies flat with ``design.accel.gravity_axis`` pointing up, so that axis
    reads +1 g (``lsb_per_g`` counts) after (1.5).
    """
    offsets = as_samples(samples_cnt, 3, "accel_offsets").mean(axis=0)
    offsets[AXES.index(design.accel.gravity_axis)] -= design.accel.lsb_per_g
    return offsets


def imu_offsets(accel_cnt: npt.ArrayLike, gyro_cnt: npt.ArrayLike, design: Design) -> ImuOffsets:
    """(1.4) and (1.8) from one batch of samples at rest (terminal command ``k``)."""
    return ImuOffsets(accel_cnt=accel_offsets(accel_cnt, design), gyro_cnt=gyro_offsets(gyro_cnt))


def hard_iron_offsets(samples_cnt: npt.ArrayLike) -> FloatArray:
    """(1.11) ``offset = (max + min) / 2`` per axis of ``(N, 2)`` or ``(N, 3)`` samples."""
    m = as_samples(samples_cnt, (2, 3), "hard_iron_offsets")
    return (m.max(axis=0) + m.min(axis=0)) / 2.0


def soft_iron_scales(corrected_cnt: npt.ArrayLike) -> FloatArray:
    """(1.19)..(1.21) per-axis scales ``avg / delta`` of ``(N, 2)`` or ``(N, 3)`` samples.

    ``delta = (max - min) / 2`` on hard-iron-corrected data; a shift does not change a
    span, so raw samples give the same scales. ``avg`` is over the axes given.
    """
    m = as_samples(corrected_cnt, (2, 3), "soft_iron_scales", min_rows=2)
    delta = (m.max(axis=0) - m.min(axis=0)) / 2.0
    flat = [AXES[i] for i in np.flatnonzero(delta <= 0.0)]
    if flat:
        raise ModelError(
            f"soft_iron_scales: no spread on axis {', '.join(flat)} (max = min): "
            "turn the board through 360 deg"
        )
    return delta.mean() / delta


def mag_calibration(samples_cnt: npt.ArrayLike, axes: MagAxes = "xyz",
                    z_offset_cnt: float = 0.0) -> MagCalibration:
    """Hard iron (1.11) and per-axis soft iron (1.19)..(1.21) from ``(N, 3)`` raw samples.

    ``axes="xyz"`` calibrates all three axes (the board turned about several axes).
    ``axes="xy"`` is the device's 2-D case (one turn about z): x and y only, the
    average of (1.20) over x and y, and z passed through with ``scale_z = 1`` and
    ``offset_z = z_offset_cnt`` (a turn about z gives no hard-iron information on z;
    pass the zero-field count for raw MMC counts).
    """
    m = as_samples(samples_cnt, 3, "mag_calibration", min_rows=2)
    if axes == "xyz":
        return MagCalibration(offset=hard_iron_offsets(m), scale=soft_iron_scales(m))
    if axes == "xy":
        off = np.append(hard_iron_offsets(m[:, :2]), z_offset_cnt)
        scale = np.append(soft_iron_scales(m[:, :2]), 1.0)
        return MagCalibration(offset=off, scale=scale)
    raise ModelError(f"mag_calibration: axes = {axes!r}: expected 'xy' or 'xyz'")


def rotation_method(xy_cnt: npt.ArrayLike) -> RotationCalibration:
    """The 2-D rotation method (1.13)..(1.18) on ``(N, 2)`` samples of one full turn.

    (1.11) hard iron first, then on the corrected points: R the farthest from the
    centre and Q the nearest (1.13); ``r = |R|`` (1.14), ``q = |Q|`` (1.15);
    ``alpha = asin(y1 / r)`` (1.16).

    ``asin`` alone gives the major axis only for ``x1 >= 0``: the ellipse is centrally
    symmetric, so R and -R are equally far, and for R in the left half plane asin
    returns the mirror angle. R is therefore taken in the right half plane (R -> -R
    when x1 < 0, the same axis), which makes (1.16) exact for every orientation.
    """
    m = as_samples(xy_cnt, 2, "rotation_method", min_rows=3)
    offset = hard_iron_offsets(m)
    d = m - offset
    radius = np.hypot(d[:, 0], d[:, 1])
    i_far = int(np.argmax(radius))
    i_near = int(np.argmin(radius))
    r = float(radius[i_far])
    q = float(radius[i_near])
    if q <= 0.0 or r <= 0.0:
        raise ModelError(
            "rotation_method: a corrected sample lies at the centre: the data do not "
            "describe an ellipse around the hard-iron offset"
        )
    x1, y1 = d[i_far]
    if x1 < 0.0:
        x1, y1 = -x1, -y1
    alpha = math.asin(min(1.0, max(-1.0, float(y1) / r)))
    return RotationCalibration(offset=offset, alpha_rad=alpha, r=r, q=q)


# --- streaming blocks --------------------------------------------------------


def _syms(names: list[str]) -> dict[str, ca.SX]:
    return {n: ca.SX.sym(n) for n in names}


def imu_offset_accumulate() -> Block:
    """Step of (1.4)/(1.8): running per-axis sum and sample count.

    Inputs ``x_cnt, y_cnt, z_cnt`` (one accelerometer or gyroscope sample) and state
    ``sum_x_cnt_prev, sum_y_cnt_prev, sum_z_cnt_prev, n_prev``; outputs
    ``sum_x_cnt, sum_y_cnt, sum_z_cnt, n``. Initial state: all zero
    (:func:`accumulate_initial_state`). One instance per sensor.
    """
    sample = _syms([f"{a}_cnt" for a in AXES])
    prev = _syms([f"sum_{a}_cnt_prev" for a in AXES] + ["n_prev"])
    outputs = {f"sum_{a}_cnt": prev[f"sum_{a}_cnt_prev"] + sample[f"{a}_cnt"] for a in AXES}
    outputs["n"] = prev["n_prev"] + 1.0
    units = {n: "count" for n in [*sample, *prev, *outputs]}
    units["n"] = units["n_prev"] = "1"
    return Block(
        name="imu_offset_accumulate",
        function=scalar_function("imu_offset_accumulate", {**sample, **prev}, outputs),
        equations=("(1.4)", "(1.8)"),
        summary="running per-axis sum and count of samples at rest",
        units=units,
        states={out: f"{out}_prev" for out in outputs},
    )


def accumulate_initial_state() -> dict[str, float]:
    """Initial state of ``imu_offset_accumulate``: zero sums, zero samples.

    Keyed by state (output) name, as :func:`inclino.models.evaluate.evaluate_block`
    takes it; the matching input is ``Block.states[name]`` (``name + "_prev"``).
    """
    return {"sum_x_cnt": 0.0, "sum_y_cnt": 0.0, "sum_z_cnt": 0.0, "n": 0.0}


def _sum_inputs() -> dict[str, ca.SX]:
    return _syms([f"sum_{a}_cnt" for a in AXES] + ["n"])


def accel_offset_finalize(design: Design) -> Block:
    """(1.4) accelerometer offsets from the accumulated sums.

    Inputs ``sum_x_cnt, sum_y_cnt, sum_z_cnt, n``; outputs ``ax_offset_cnt,
    ay_offset_cnt, az_offset_cnt`` = sum / n, minus ``lsb_per_g`` (1 g) on
    ``design.accel.gravity_axis`` so that the calibrated gravity axis reads +1 g.
    """
    inputs = _sum_inputs()
    g_axis = design.accel.gravity_axis
    outputs: dict[str, ca.SX] = {}
    for a in AXES:
        mean = inputs[f"sum_{a}_cnt"] / inputs["n"]
        outputs[f"a{a}_offset_cnt"] = mean - design.accel.lsb_per_g if a == g_axis else mean
    units = {n: "count" for n in [*inputs, *outputs]}
    units["n"] = "1"
    return Block(
        name="accel_offset_finalize",
        runs="per_batch",
        at_least={"n": 1.0},
        function=scalar_function("accel_offset_finalize", inputs, outputs),
        equations=("(1.4)",),
        summary=f"accelerometer offsets = mean at rest, {g_axis} less 1 g",
        units=units,
    )


def gyro_offset_finalize() -> Block:
    """(1.8) gyroscope offsets = sum / n on every axis (each should read 0 at rest).

    Inputs ``sum_x_cnt, sum_y_cnt, sum_z_cnt, n``; outputs ``gx_offset_cnt,
    gy_offset_cnt, gz_offset_cnt``.
    """
    inputs = _sum_inputs()
    outputs = {f"g{a}_offset_cnt": inputs[f"sum_{a}_cnt"] / inputs["n"] for a in AXES}
    units = {n: "count" for n in [*inputs, *outputs]}
    units["n"] = "1"
    return Block(
        name="gyro_offset_finalize",
        runs="per_batch",
        at_least={"n": 1.0},
        function=scalar_function("gyro_offset_finalize", inputs, outputs),
        equations=("(1.8)",),
        summary="gyroscope offsets = mean at rest",
        units=units,
    )


def _offset_apply(name: str, prefix: str, equation: str, part: str) -> Block:
    raw = _syms([f"{prefix}{a}_cnt" for a in AXES])
    off = _syms([f"{prefix}{a}_offset_cnt" for a in AXES])
    outputs = {
        f"{prefix}{a}_cal_cnt": raw[f"{prefix}{a}_cnt"] - off[f"{prefix}{a}_offset_cnt"]
        for a in AXES
    }
    return Block(
        name=name,
        function=scalar_function(name, {**raw, **off}, outputs),
        equations=(equation,),
        summary=f"{part} offset correction cal = new - offset",
        units={n: "count" for n in [*raw, *off, *outputs]},
        parameters=tuple(off),
    )


def accel_offset_apply() -> Block:
    """(1.5) ``cal = new - offset``: ``ax_cnt..`` and parameters ``ax_offset_cnt..``
    -> ``ax_cal_cnt, ay_cal_cnt, az_cal_cnt``."""
    return _offset_apply("accel_offset_apply", "a", "(1.5)", "accelerometer")


def gyro_offset_apply() -> Block:
    """(1.9) ``cal = new - offset``: ``gx_cnt..`` and parameters ``gx_offset_cnt..``
    -> ``gx_cal_cnt, gy_cal_cnt, gz_cal_cnt``."""
    return _offset_apply("gyro_offset_apply", "g", "(1.9)", "gyroscope")


def mag_hard_iron_apply() -> Block:
    """(1.12) ``cal_HI = new - offset``: the hard-iron correction alone.

    Inputs ``mx_cnt..``, parameters ``mx_offset_cnt..`` (the (1.11) offsets) ->
    ``mx_cal_cnt, my_cal_cnt, mz_cal_cnt``: the samples of the device's hard-iron
    check (commands c, h) and of its soft-iron pass (b, g).
    """
    return _offset_apply("mag_hard_iron_apply", "m", "(1.12)", "magnetometer hard-iron")


def mag_minmax_accumulate() -> Block:
    """Step of (1.11)/(1.19): running per-axis minimum and maximum.

    Inputs ``mx_cnt, my_cnt, mz_cnt`` and state ``min_x_cnt_prev.., max_x_cnt_prev..``;
    outputs ``min_x_cnt, min_y_cnt, min_z_cnt, max_x_cnt, max_y_cnt, max_z_cnt``.
    Initial state: min at the largest count, max at the smallest
    (:func:`minmax_initial_state`), so the first sample sets both.
    """
    sample = _syms([f"m{a}_cnt" for a in AXES])
    prev = _syms([f"{k}_{a}_cnt_prev" for k in ("min", "max") for a in AXES])
    outputs: dict[str, ca.SX] = {}
    for a in AXES:
        outputs[f"min_{a}_cnt"] = ca.fmin(prev[f"min_{a}_cnt_prev"], sample[f"m{a}_cnt"])
    for a in AXES:
        outputs[f"max_{a}_cnt"] = ca.fmax(prev[f"max_{a}_cnt_prev"], sample[f"m{a}_cnt"])
    return Block(
        name="mag_minmax_accumulate",
        function=scalar_function("mag_minmax_accumulate", {**sample, **prev}, outputs),
        equations=("(1.11)", "(1.19)"),
        summary="running per-axis min and max of magnetometer samples over a turn",
        units={n: "count" for n in [*sample, *prev, *outputs]},
        states={out: f"{out}_prev" for out in outputs},
        ordered=tuple((f"min_{a}_cnt", f"max_{a}_cnt", 0.0) for a in AXES),
    )


def minmax_initial_state(lo_cnt: float, hi_cnt: float) -> dict[str, float]:
    """Initial state of ``mag_minmax_accumulate`` for counts in ``lo_cnt..hi_cnt``.

    Minimum at ``hi_cnt``, maximum at ``lo_cnt`` (e.g. 0 and 65535 for raw 16-bit MMC
    counts), so the first sample sets both. Keyed by state (output) name, as
    :func:`accumulate_initial_state`.
    """
    state = {f"min_{a}_cnt": float(hi_cnt) for a in AXES}
    state.update({f"max_{a}_cnt": float(lo_cnt) for a in AXES})
    return state


def _minmax_inputs(axes: tuple[str, ...]) -> dict[str, ca.SX]:
    return _syms([f"{k}_{a}_cnt" for k in ("min", "max") for a in axes])


def mag_hard_iron_finalize() -> Block:
    """(1.11) ``offset = (max + min) / 2`` per axis.

    Inputs ``min_x_cnt.., max_x_cnt..``; outputs ``offset_x_cnt, offset_y_cnt, offset_z_cnt``.
    """
    inputs = _minmax_inputs(AXES)
    outputs = {
        f"offset_{a}_cnt": (inputs[f"max_{a}_cnt"] + inputs[f"min_{a}_cnt"]) * 0.5 for a in AXES
    }
    return Block(
        name="mag_hard_iron_finalize",
        runs="per_batch",
        function=scalar_function("mag_hard_iron_finalize", inputs, outputs),
        equations=("(1.11)",),
        summary="hard-iron offsets = (max + min) / 2",
        units={n: "count" for n in [*inputs, *outputs]},
        ordered=tuple((f"min_{a}_cnt", f"max_{a}_cnt", 0.0) for a in AXES),
    )


def mag_soft_iron_finalize(axes: MagAxes = "xyz") -> Block:
    """(1.19)..(1.21) per-axis soft-iron scales from the min/max of a turn.

    ``delta = (max - min) / 2`` (1.19), ``avg`` the mean delta over the axes in use
    (1.20), ``scale = avg / delta`` (1.21). The spans are those of the
    hard-iron-corrected data; a shift leaves a span unchanged, so the min/max of the
    raw pass serve too. Named ``mag_soft_iron_finalize_xy`` (inputs ``min_x_cnt,
    min_y_cnt, max_x_cnt, max_y_cnt``; outputs ``scale_x, scale_y``) or ``_xyz``
    (all three axes). The division by delta runs once per calibration.
    """
    if axes not in ("xy", "xyz"):
        raise ModelError(f"mag_soft_iron_finalize: axes = {axes!r}: expected 'xy' or 'xyz'")
    use = tuple(axes)
    inputs = _minmax_inputs(use)
    delta = {a: (inputs[f"max_{a}_cnt"] - inputs[f"min_{a}_cnt"]) * 0.5 for a in use}
    avg = sum(delta.values(), ca.SX(0.0)) * (1.0 / len(use))
    outputs = {f"scale_{a}": avg / delta[a] for a in use}
    name = f"mag_soft_iron_finalize_{axes}"
    units = {n: "count" for n in inputs}
    units.update({n: "1" for n in outputs})
    return Block(
        name=name,
        runs="per_batch",
        function=scalar_function(name, inputs, outputs),
        equations=("(1.19)", "(1.20)", "(1.21)"),
        summary=f"per-axis soft-iron scales avg / delta over {', '.join(use)}",
        units=units,
        # a span the scales' design range admits (a turn spans at least 400 counts)
        ordered=tuple((f"min_{a}_cnt", f"max_{a}_cnt", 400.0) for a in use),
    )


def _offset_scale_apply(
    name: str, prefix: str, equations: tuple[str, ...], summary: str
) -> Block:
    """``cal = (new - offset) * scale`` per axis on ``{prefix}x_cnt .. {prefix}z_cnt``.

    Parameters ``offset_x_cnt..offset_z_cnt, scale_x..scale_z``; outputs
    ``{prefix}x_cal_cnt .. {prefix}z_cal_cnt``.
    """
    inputs = _syms([f"{prefix}{a}_cnt" for a in AXES])
    params = _syms([f"offset_{a}_cnt" for a in AXES] + [f"scale_{a}" for a in AXES])
    outputs = {
        f"{prefix}{a}_cal_cnt": (inputs[f"{prefix}{a}_cnt"] - params[f"offset_{a}_cnt"])
        * params[f"scale_{a}"]
        for a in AXES
    }
    units = {n: "count" for n in [*inputs, *outputs]}
    units.update({f"offset_{a}_cnt": "count" for a in AXES})
    units.update({f"scale_{a}": "1" for a in AXES})
    return Block(
        name=name,
        function=scalar_function(name, {**inputs, **params}, outputs),
        equations=equations,
        summary=summary,
        units=units,
        parameters=tuple(params),
    )


def mag_calibrate_apply() -> Block:
    """(1.12) + (1.22) ``cal = (new - offset) * scale`` per axis.

    Inputs ``mx_cnt, my_cnt, mz_cnt``; parameters ``offset_x_cnt..offset_z_cnt,
    scale_x..scale_z``; outputs ``mx_cal_cnt, my_cal_cnt, mz_cal_cnt``. A 2-D
    calibration sets ``scale_z = 1``.
    """
    return _offset_scale_apply(
        "mag_calibrate_apply", "m", ("(1.12)", "(1.22)"),
        "hard-iron and per-axis soft-iron correction (new - offset) * scale",
    )


def mag_calibrate_matrix_apply() -> Block:
    """Hard iron and a full soft-iron matrix: ``cal = W (m - c)``.

    The general form of (1.12)/(1.22) that the rotation method (1.13)..(1.18) and the
    ellipsoid fit (``models/ellipsoid.py``) feed. Inputs ``mx_cnt, my_cnt, mz_cnt``;
    parameters ``c_x_cnt, c_y_cnt, c_z_cnt, w_00 .. w_22`` (row i, column j);
    outputs ``mx_cal_cnt, my_cal_cnt, mz_cal_cnt``.
    """
    raw = _syms([f"m{a}_cnt" for a in AXES])
    centre = _syms([f"c_{a}_cnt" for a in AXES])
    w = _syms([f"w_{i}{j}" for i in range(3) for j in range(3)])
    d = [raw[f"m{a}_cnt"] - centre[f"c_{a}_cnt"] for a in AXES]
    outputs = {
        f"m{a}_cal_cnt": w[f"w_{i}0"] * d[0] + w[f"w_{i}1"] * d[1] + w[f"w_{i}2"] * d[2]
        for i, a in enumerate(AXES)
    }
    units = {n: "count" for n in [*raw, *centre, *outputs]}
    units.update({n: "1" for n in w})
    return Block(
        name="mag_calibrate_matrix_apply",
        function=scalar_function(
            "mag_calibrate_matrix_apply", {**raw, **centre, **w}, outputs
        ),
        equations=("(1.12)", "(1.18)", "(1.22)"),
        summary="hard-iron and soft-iron matrix correction W (m - c)",
        units=units,
        parameters=(*centre, *w),
    )


def accel_calibrate_apply() -> Block:
    """(1.5) with per-axis scales: ``cal = (new - offset) * scale`` per axis.

    The parameters come from the six-position calibration (models/fits.py), which
    also removes each axis' scale error; with unit scales it is (1.5).
    """
    return _offset_scale_apply(
        "accel_calibrate_apply", "a", ("(1.5)",),
        "accelerometer offsets and per-axis scales applied (six-position calibration)",
    )


def blocks(design: Design) -> list[Block]:
    """The calibration blocks of SYSTEM.md 4.2-4.4, accumulate -> finalize -> apply."""
    return [
        imu_offset_accumulate(),
        accel_offset_finalize(design),
        gyro_offset_finalize(),
        accel_offset_apply(),
        accel_calibrate_apply(),
        gyro_offset_apply(),
        mag_hard_iron_apply(),
        mag_minmax_accumulate(),
        mag_hard_iron_finalize(),
        mag_soft_iron_finalize("xy"),
        mag_soft_iron_finalize("xyz"),
        mag_calibrate_apply(),
        mag_calibrate_matrix_apply(),
    ]
