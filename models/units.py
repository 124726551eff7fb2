"""Raw sensor counts -> physical units (docs/device.md 4.1, equations (1.1), (1.3), (1.10)).

Two forms of every conversion live here:

* per-sample CasADi blocks (:func:`blocks`), the form the code generator lowers to C;
* numpy functions of the same formulas, vectorised over samples, for the simulator.

All the digital parts follow one rule, ``value = (raw - zero) / lsb_per_unit``; the
sensitivities and zero counts are design constants (``models/design.toml`` picks the
range or resolution), so they appear as constants in the expressions, not as
parameters. The device calibrates on raw counts and converts afterwards (docs/device.md 4),
so the accelerometer and gyroscope blocks are normally fed calibrated counts.

Unit strings used in :attr:`Block.units`: ``count``, ``g``, ``m/s^2``, ``dps``,
``G`` (gauss), ``uT``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import numpy.typing as npt

from .blocks import Block, ModelError, scalar_function
from .design import Design

FloatArray = npt.NDArray[np.float64]

AXES = ("x", "y", "z")


# --- numpy / float helpers ---------------------------------------------------


def analog_to_unit(
    adc: npt.ArrayLike,
    vref_v: float,
    bits: int,
    v0_v: float,
    sensitivity_v_per_unit: float,
) -> FloatArray:
    """(1.3)/(1.10): an analog sensor read through an n-bit ADC.

    ``value = (adc * vref / (2^n - 1) - V0) / sensitivity``; with ``V0`` the output
    voltage at zero input [V] and ``sensitivity`` in V per unit (V/g for (1.3), V/G or
    V/T for the magnetometer form (1.10)). Returns the value in that unit.
    """
    if bits < 1:
        raise ModelError(f"analog_to_unit: bits = {bits!r}: expected an integer >= 1")
    if sensitivity_v_per_unit == 0.0:
        raise ModelError("analog_to_unit: sensitivity_v_per_unit = 0: expected a non-zero value")
    volts = np.asarray(adc, dtype=float) * vref_v / float((1 << bits) - 1)
    return (volts - v0_v) / sensitivity_v_per_unit


def digital_to_unit(raw: npt.ArrayLike, zero: float, lsb_per_unit: float) -> FloatArray:
    """Digital sensor: ``value = (raw - zero) / lsb_per_unit`` (docs/device.md 4.1)."""
    if lsb_per_unit == 0.0:
        raise ModelError("digital_to_unit: lsb_per_unit = 0: expected a non-zero value")
    return (np.asarray(raw, dtype=float) - zero) / lsb_per_unit


def g_to_m_s2(a_g: npt.ArrayLike, gravity_m_s2: float) -> FloatArray:
    """(1.1) ``a_real = a * g``: acceleration in g -> m/s^2."""
    return np.asarray(a_g, dtype=float) * gravity_m_s2


def accel_cnt_to_g(cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """IIM-42652 accelerometer counts (two's complement) -> g."""
    return digital_to_unit(cnt, 0.0, design.accel.lsb_per_g)


def accel_cnt_to_m_s2(cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """IIM-42652 accelerometer counts -> m/s^2 through (1.1)."""
    return g_to_m_s2(accel_cnt_to_g(cnt, design), design.accel.gravity_m_s2)


def gyro_cnt_to_dps(cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """IIM-42652 gyroscope counts (two's complement) -> deg/s."""
    return digital_to_unit(cnt, 0.0, design.gyro.lsb_per_dps)


def mmc_cnt_to_gauss(cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """MMC5633 raw counts (unsigned offset binary) -> gauss.

    The zero-field count (32768 at 16 bit) is subtracted here; counts that already
    had a hard-iron offset removed (which contains the zero-field count) are signed
    and convert with :func:`mmc_signed_cnt_to_gauss`.
    """
    return digital_to_unit(cnt, float(design.mmc5633.zero_field_count),
                           design.mmc5633.counts_per_gauss)


def mmc_signed_cnt_to_gauss(cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """MMC5633 counts centred on zero (e.g. after hard-iron correction) -> gauss."""
    return digital_to_unit(cnt, 0.0, design.mmc5633.counts_per_gauss)


def bm_cnt_to_ut(cnt: npt.ArrayLike, design: Design) -> FloatArray:
    """BM1422 counts (two's complement) -> microtesla (24 LSB/uT at 14 bit)."""
    return digital_to_unit(cnt, 0.0, design.bm1422.lsb_per_ut)


# --- per-sample blocks -------------------------------------------------------


def _digital_signals(
    prefix: str,
    out_suffix: str,
    out_unit: str,
    zero: float,
    lsb_per_unit: float,
) -> tuple[dict[str, ca.SX], dict[str, ca.SX], dict[str, str]]:
    """Inputs ``<prefix><axis>_cnt``, outputs ``<prefix><axis>_<suffix>`` and their units."""
    inputs = {f"{prefix}{a}_cnt": ca.SX.sym(f"{prefix}{a}_cnt") for a in AXES}
    outputs: dict[str, ca.SX] = {}
    units: dict[str, str] = {}
    for a in AXES:
        raw = inputs[f"{prefix}{a}_cnt"]
        # Multiply by the constant 1/lsb: the C side then has no division.
        outputs[f"{prefix}{a}_{out_suffix}"] = (raw - zero) * (1.0 / lsb_per_unit)
        units[f"{prefix}{a}_cnt"] = "count"
        units[f"{prefix}{a}_{out_suffix}"] = out_unit
    return inputs, outputs, units


def accel_to_g(design: Design) -> Block:
    """Accelerometer counts -> g, and m/s^2 through (1.1).

    Inputs ``ax_cnt, ay_cnt, az_cnt`` (normally offset-corrected, (1.5));
    outputs ``ax_g, ay_g, az_g, ax_m_s2, ay_m_s2, az_m_s2``.
    """
    inputs, outputs, units = _digital_signals(
        "a", "g", "g", 0.0, design.accel.lsb_per_g
    )
    for a in AXES:
        outputs[f"a{a}_m_s2"] = outputs[f"a{a}_g"] * design.accel.gravity_m_s2
        units[f"a{a}_m_s2"] = "m/s^2"
    return Block(
        name="accel_to_g",
        function=scalar_function("accel_to_g", inputs, outputs),
        equations=("(1.1)",),
        summary=f"accelerometer counts -> g ({design.accel.lsb_per_g:g} LSB/g) and m/s^2",
        units=units,
    )


def gyro_to_dps(design: Design) -> Block:
    """Gyroscope counts -> deg/s. Inputs ``gx_cnt..gz_cnt``; outputs ``gx_dps..gz_dps``."""
    inputs, outputs, units = _digital_signals(
        "g", "dps", "dps", 0.0, design.gyro.lsb_per_dps
    )
    return Block(
        name="gyro_to_dps",
        function=scalar_function("gyro_to_dps", inputs, outputs),
        equations=(),
        summary=f"gyroscope counts -> deg/s ({design.gyro.lsb_per_dps:g} LSB/dps)",
        units=units,
    )


def mmc_to_gauss(design: Design) -> Block:
    """MMC5633 raw offset-binary counts -> gauss (zero-field count subtracted).

    Inputs ``mx_cnt..mz_cnt``; outputs ``mx_gauss..mz_gauss``.
    """
    zero = float(design.mmc5633.zero_field_count)
    inputs, outputs, units = _digital_signals(
        "m", "gauss", "G", zero, design.mmc5633.counts_per_gauss
    )
    return Block(
        name="mmc_to_gauss",
        function=scalar_function("mmc_to_gauss", inputs, outputs),
        equations=(),
        summary=(
            f"MMC5633 counts -> gauss (zero field {design.mmc5633.zero_field_count}, "
            f"{design.mmc5633.counts_per_gauss:g} counts/G)"
        ),
        units=units,
    )


def bm_to_ut(design: Design) -> Block:
    """BM1422 counts -> microtesla. Inputs ``mx_cnt..mz_cnt``; outputs ``mx_ut..mz_ut``."""
    inputs, outputs, units = _digital_signals(
        "m", "ut", "uT", 0.0, design.bm1422.lsb_per_ut
    )
    return Block(
        name="bm_to_ut",
        function=scalar_function("bm_to_ut", inputs, outputs),
        equations=(),
        summary=f"BM1422 counts -> uT ({design.bm1422.lsb_per_ut:g} LSB/uT)",
        units=units,
    )


def blocks(design: Design) -> list[Block]:
    """The unit-conversion blocks of docs/device.md 4.1, in pipeline order."""
    return [accel_to_g(design), gyro_to_dps(design), mmc_to_gauss(design), bm_to_ut(design)]
