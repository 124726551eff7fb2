"""Sensor models: truth motion -> raw integer counts as the parts deliver them.

Frames: all sensors measure in the body frame (the PCB's x/y/z, docs/device.md 2);
see :mod:`inclino.models.plant.motion` for the world frame (ENU) and ``R``.
The Earth field in the world frame is ``m_w = (0, H, -V)`` (points north and
down in the northern hemisphere), seen in the body as ``m_b = R^T m_w``.

Every sensor applies the same physical chain, per axis, in physical units::

    true -> misalignment M @ v -> gain (scale error or soft iron) -> + bias
         (+ bias random walk) -> + white noise -> quantise (round) -> saturate

- IIM-42652 accel/gyro: int16 counts at the design's full scale
  (``lsb_per_g``, ``lsb_per_dps``), saturating at -32768..32767.
- MMC5633NJL: unsigned offset binary, ``round(B_G * counts_per_gauss) +
  zero_field_count``, saturating at 0..2^bits - 1.
- BM1422AGMV: signed counts at ``lsb_per_ut``, saturating at
  +-(2^(bits - 1) - 1).

A sensor samples at its own ODR; when that is below the trace's sample rate the
output holds the last conversion (zero-order hold), and a conversion sees the
truth at the first trace sample at or after its time. White-noise sigma for the
IMU is ``density * sqrt(odr / 2)`` (one-sided bandwidth odr / 2); magnetometer
noise is given as RMS at the ODR.

Randomness: only :class:`numpy.random.Generator`. Each function splits the
generator it is given into child generators (bias walk and noise per
sub-sensor), so switching one error term off does not change the others'
draws; :func:`~inclino.models.plant.scenario.run_plant` gives each sensor its
own child of the scenario seed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any, TypeVar

import numpy as np
from inclino.models.design import Design
from numpy.typing import NDArray

from .motion import FloatArray, MotionTrace, ScenarioError

IntArray = NDArray[np.int64]
Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]

IDENTITY3: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
ZERO3: Vec3 = (0.0, 0.0, 0.0)

#: IIM-42652 accel noise density, typical [g/sqrt(Hz)] (docs/parts.md: 70 ug/sqrt(Hz))
IIM42652_ACCEL_NOISE_G_RTHZ = 70e-6
#: IIM-42652 gyro noise density, typical [dps/sqrt(Hz)] (docs/parts.md)
IIM42652_GYRO_NOISE_DPS_RTHZ = 0.0038
#: MMC5633NJL noise, RMS per axis [G] (docs/parts.md: 2 mG RMS)
MMC5633_NOISE_G_RMS = 2e-3
#: BM1422AGMV noise, RMS per axis [uT]. ASSUMED: not in docs/parts.md; the
#: order of a few counts at 24 LSB/uT.
BM1422_NOISE_UT_RMS_ASSUMED = 0.3
#: IMU raw range (int16 registers)
INT16_MIN, INT16_MAX = -32768, 32767


@dataclass(frozen=True)
class ImuErrors:
    """IIM-42652 error parameters (accel in g, gyro in deg/s).

    Defaults: typical noise densities from docs/parts.md and plausible part-to-part
    errors; the accel z bias of +4.6 mg is the original's about +76 counts at
    16384 LSB/g (its flat z read about 16460). Misalignment matrices act as
    ``v' = M @ v`` (identity = aligned); scale errors as ``v' = (1 + e) v``.
    """

    accel_noise_g_rthz: float = IIM42652_ACCEL_NOISE_G_RTHZ  # white noise density
    gyro_noise_dps_rthz: float = IIM42652_GYRO_NOISE_DPS_RTHZ  # white noise density
    accel_bias_g: Vec3 = (0.0031, -0.0024, 0.0046)  # constant bias per axis
    gyro_bias_dps: Vec3 = (0.35, -0.42, 0.18)  # constant bias per axis
    accel_bias_rw_g_rts: float = 2e-5  # bias random walk, per axis
    gyro_bias_rw_dps_rts: float = 2e-3  # bias random walk, per axis
    accel_scale_error: Vec3 = (0.002, -0.003, 0.004)  # gain - 1 per axis
    gyro_scale_error: Vec3 = (0.003, -0.002, 0.001)  # gain - 1 per axis
    accel_misalignment: Mat3 = (
        (1.0, 0.002, -0.001), (-0.0015, 1.0, 0.001), (0.001, -0.002, 1.0)
    )
    gyro_misalignment: Mat3 = (
        (1.0, -0.002, 0.0015), (0.001, 1.0, -0.001), (-0.001, 0.002, 1.0)
    )
    odr_hz: float | None = None  # output data rate [Hz]; None = design sample rate

    @classmethod
    def noise_only(cls) -> ImuErrors:
        """White noise at the typical densities, every other error off."""
        return cls(
            accel_bias_g=ZERO3, gyro_bias_dps=ZERO3, accel_bias_rw_g_rts=0.0,
            gyro_bias_rw_dps_rts=0.0, accel_scale_error=ZERO3, gyro_scale_error=ZERO3,
            accel_misalignment=IDENTITY3, gyro_misalignment=IDENTITY3,
        )


@dataclass(frozen=True)
class MmcErrors:
    """MMC5633NJL error parameters (field in gauss).

    The default hard iron gives offsets of about 50..125 counts at 16-bit
    (1024 counts/G); the soft iron ``v' = S @ v`` scales axes by a few percent
    with a small symmetric x-y coupling; ``misalignment`` is the mounting error
    ``v' = M @ v``, applied before S.
    """

    noise_g_rms: float = MMC5633_NOISE_G_RMS  # white noise RMS per axis at the ODR
    hard_iron_g: Vec3 = (0.080, -0.120, 0.050)  # additive field
    soft_iron: Mat3 = ((1.03, 0.02, 0.0), (0.02, 0.97, 0.01), (0.0, 0.01, 1.01))
    misalignment: Mat3 = ((1.0, 0.003, 0.0), (-0.003, 1.0, 0.002), (0.0, -0.002, 1.0))
    odr_hz: float | None = None  # output data rate [Hz]; None = design sample rate

    @classmethod
    def noise_only(cls) -> MmcErrors:
        """Noise only: no hard or soft iron, aligned."""
        return cls(hard_iron_g=ZERO3, soft_iron=IDENTITY3, misalignment=IDENTITY3)


@dataclass(frozen=True)
class BmErrors:
    """BM1422AGMV error parameters (field in microtesla).

    Larger distortion than the MMC (the original's BM azimuth was much worse):
    hard iron of a few hundred counts at 24 LSB/uT, soft iron of 5..6 %.
    Matrices as in :class:`MmcErrors`.
    """

    noise_ut_rms: float = BM1422_NOISE_UT_RMS_ASSUMED  # white noise RMS per axis (assumed)
    hard_iron_ut: Vec3 = (12.0, -9.0, 6.0)  # additive field
    soft_iron: Mat3 = ((1.06, 0.04, 0.0), (0.04, 0.95, 0.02), (0.0, 0.02, 1.02))
    misalignment: Mat3 = ((1.0, -0.004, 0.002), (0.004, 1.0, 0.0), (-0.002, 0.0, 1.0))
    odr_hz: float | None = None  # output data rate [Hz]; None = design sample rate

    @classmethod
    def noise_only(cls) -> BmErrors:
        """Noise only: no hard or soft iron, aligned."""
        return cls(hard_iron_ut=ZERO3, soft_iron=IDENTITY3, misalignment=IDENTITY3)


ErrorsT = TypeVar("ErrorsT", ImuErrors, MmcErrors, BmErrors)


def _finite(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)


def _kind(key: str, default: Any) -> str:
    """The shape of an error field, read from its name and default value."""
    if key == "odr_hz":
        return "odr"
    if isinstance(default, tuple):
        return "mat3" if isinstance(default[0], tuple) else "vec3"
    return "scalar"


def with_overrides(base: ErrorsT, overrides: Mapping[str, Any], where: str) -> ErrorsT:
    """``base`` with fields replaced from a TOML table, each checked.

    Raises :class:`ScenarioError` naming ``where`` and the key at fault.
    """
    by_name = {f.name: f for f in fields(base)}
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in by_name:
            raise ScenarioError(
                f"{where}: unknown key {key!r}; expected one of " + ", ".join(by_name)
            )
        kind = _kind(key, getattr(base, key))
        bad = f"{where}.{key} = {value!r}: expected "
        if kind == "scalar":
            if not _finite(value) or value < 0:
                raise ScenarioError(bad + "a finite number >= 0")
            changes[key] = float(value)
        elif kind == "odr":
            if not _finite(value) or value <= 0:
                raise ScenarioError(bad + "a finite number > 0 [Hz]")
            changes[key] = float(value)
        elif kind == "vec3":
            if not (isinstance(value, list) and len(value) == 3 and all(map(_finite, value))):
                raise ScenarioError(bad + "a list of 3 finite numbers")
            if key.endswith("scale_error") and min(value) <= -1.0:
                raise ScenarioError(bad + "scale errors > -1")
            changes[key] = tuple(float(x) for x in value)
        else:  # mat3
            ok = isinstance(value, list) and len(value) == 3 and all(
                isinstance(r, list) and len(r) == 3 and all(map(_finite, r)) for r in value
            )
            if not ok:
                raise ScenarioError(bad + "a 3x3 list of lists of finite numbers")
            changes[key] = tuple(tuple(float(x) for x in r) for r in value)
    return replace(base, **changes)


# --- the shared chain ---------------------------------------------------------


def _hold_indices(n: int, fs: float, odr_hz: float) -> tuple[IntArray, IntArray, float]:
    """(trace index seen by each conversion, conversion index per output, dt_s)."""
    idx = np.arange(n, dtype=np.int64)
    if odr_hz >= fs:
        return idx, idx, 1.0 / fs
    conv = np.floor(idx * (odr_hz / fs) + 1e-9).astype(np.int64)
    _, first = np.unique(conv, return_index=True)
    return first.astype(np.int64), conv, 1.0 / odr_hz


def _chain(
    true: FloatArray,
    fs: float,
    odr_hz: float,
    misalignment: Mat3,
    gain: FloatArray,
    bias: Vec3,
    bias_rw_rts: float,
    noise_sigma: float,
    rng: np.random.Generator,
) -> FloatArray:
    """Physical measurement (N, 3) in the sensor's unit, before quantisation."""
    rw_rng, noise_rng = rng.spawn(2)
    src, hold, dt = _hold_indices(true.shape[0], fs, odr_hz)
    v = true[src] @ np.asarray(misalignment).T @ gain.T + np.asarray(bias)
    m = v.shape[0]
    # Draw both streams even when a term is zero, so the draws never shift.
    steps = rw_rng.standard_normal((m, 3))
    noise = noise_rng.standard_normal((m, 3))
    v = v + np.cumsum(steps * (bias_rw_rts * math.sqrt(dt)), axis=0)
    v = v + noise * noise_sigma
    return v[hold]


def _quantise(v: FloatArray, lsb: float, zero: int, lo: int, hi: int) -> IntArray:
    counts = np.rint(v * lsb) + zero
    return np.clip(counts, lo, hi).astype(np.int64)


def _odr(errors_odr: float | None, design: Design) -> float:
    return design.sampling.sample_rate_hz if errors_odr is None else errors_odr


def earth_field_world_ut(design: Design) -> FloatArray:
    """Earth field in the world frame (ENU) [uT]: (0, H, -V)."""
    ef = design.earth_field
    return np.array([0.0, ef.horizontal_ut, -ef.vertical_down_ut])


def earth_field_body_ut(trace: MotionTrace, design: Design) -> FloatArray:
    """Earth field seen in the body frame, ``m_b = R^T m_w`` (N, 3) [uT]."""
    return np.einsum("nji,j->ni", trace.R, earth_field_world_ut(design))


# --- the parts -------------------------------------------------------------------------


def simulate_imu(
    trace: MotionTrace, design: Design, errors: ImuErrors, rng: np.random.Generator
) -> tuple[IntArray, IntArray]:
    """IIM-42652 raw (accel, gyro) counts, each (N, 3) int64 in int16 range."""
    accel_rng, gyro_rng = rng.spawn(2)
    fs = trace.sample_rate_hz
    odr = _odr(errors.odr_hz, design)
    accel = _chain(
        trace.accel_true_g, fs, odr, errors.accel_misalignment,
        np.diag(1.0 + np.asarray(errors.accel_scale_error)), errors.accel_bias_g,
        errors.accel_bias_rw_g_rts, errors.accel_noise_g_rthz * math.sqrt(odr / 2.0), accel_rng,
    )
    gyro = _chain(
        trace.omega_b_dps, fs, odr, errors.gyro_misalignment,
        np.diag(1.0 + np.asarray(errors.gyro_scale_error)), errors.gyro_bias_dps,
        errors.gyro_bias_rw_dps_rts, errors.gyro_noise_dps_rthz * math.sqrt(odr / 2.0), gyro_rng,
    )
    return (
        _quantise(accel, design.accel.lsb_per_g, 0, INT16_MIN, INT16_MAX),
        _quantise(gyro, design.gyro.lsb_per_dps, 0, INT16_MIN, INT16_MAX),
    )


def simulate_mmc(
    trace: MotionTrace, design: Design, errors: MmcErrors, rng: np.random.Generator
) -> IntArray:
    """MMC5633NJL raw counts (N, 3) int64, unsigned offset binary."""
    field_g = earth_field_body_ut(trace, design) / 100.0  # 1 G = 100 uT
    v = _chain(
        field_g, trace.sample_rate_hz, _odr(errors.odr_hz, design), errors.misalignment,
        np.asarray(errors.soft_iron), errors.hard_iron_g, 0.0, errors.noise_g_rms, rng,
    )
    cfg = design.mmc5633
    return _quantise(v, cfg.counts_per_gauss, cfg.zero_field_count, 0, cfg.max_count)


def simulate_bm(
    trace: MotionTrace, design: Design, errors: BmErrors, rng: np.random.Generator
) -> IntArray:
    """BM1422AGMV raw counts (N, 3) int64, signed."""
    v = _chain(
        earth_field_body_ut(trace, design), trace.sample_rate_hz, _odr(errors.odr_hz, design),
        errors.misalignment, np.asarray(errors.soft_iron), errors.hard_iron_ut, 0.0,
        errors.noise_ut_rms, rng,
    )
    cfg = design.bm1422
    return _quantise(v, cfg.lsb_per_ut, 0, -cfg.max_count, cfg.max_count)
