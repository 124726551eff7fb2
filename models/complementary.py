"""The complementary filter (SYSTEM.md 4.8) as a discrete, wrap-safe CasADi step.

Continuous design. With tau = 1 / (2 pi f_c), the heading psi follows

    psi' = omega + (m - psi) / tau

where omega is the clockwise heading rate from the gyro (-G_z) and m the
magnetometer azimuth. From m to psi this is the low-pass L(s) = 1 / (tau s + 1);
from the gyro angle (integral of omega) to psi the high-pass
H(s) = tau s / (tau s + 1); L + H = 1, so a true angle seen by both sensors
passes unchanged. From the rate itself the path is H(s)/s = tau / (tau s + 1).

Discrete step. Every discretisation used here gives a step of one shape,

    psi_k = wrap360(psi_{k-1} + b0 * wrap180(m_k     - psi_{k-1})
                               + b1 * wrap180(m_{k-1} - psi_{k-1})
                               + g0 * omega_k + g1 * omega_{k-1})

so the magnetometer enters only through wrapped differences: the filter is
correct across the 0/360 wrap. Its transfer functions are
(b0 + b1 z^-1) / (1 - p z^-1) from m and (g0 + g1 z^-1) / (1 - p z^-1) from
omega, with p = 1 - b0 - b1. The coefficients per method (T the sample period):

* ``backward_diff`` (s = (1 - z^-1)/T), the classic
  psi_k = a (psi_{k-1} + omega_k T) + (1 - a) m_k with a = tau / (tau + T):
  b0 = 1 - a, b1 = 0, g0 = a T, g1 = 0;
* ``bilinear`` (Tustin), k = 2 tau / T: b0 = b1 = 1 / (k + 1), g0 = g1 = tau / (k + 1);
* ``zoh``, p = exp(-T / tau): b0 = 0, b1 = 1 - p, g0 = 0, g1 = tau (1 - p).

models/filter_lti.py builds the same filter in python-control and its tests prove
these coefficients equal ``control.sample_system``'s for each method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .angles import wrap180, wrap180_sx, wrap360, wrap360_sx
from .blocks import Block, Coefficient, ModelError, scalar_function
from .design import DISCRETISATIONS, Design
from .integrators import HEADING_RATE_PER_GZ


@dataclass(frozen=True)
class CfCoefficients:
    """Coefficients of the discrete complementary-filter step (module docstring)."""

    method: str
    crossover_hz: float
    dt_s: float
    b0: float
    b1: float
    g0: float
    g1: float

    @property
    def pole(self) -> float:
        """p = 1 - b0 - b1, the discrete pole of both paths."""
        return 1.0 - self.b0 - self.b1

    @property
    def tau_s(self) -> float:
        return 1.0 / (2.0 * math.pi * self.crossover_hz)

    @property
    def uses_previous_mag(self) -> bool:
        return self.b1 != 0.0

    @property
    def uses_previous_rate(self) -> bool:
        return self.g1 != 0.0


def cf_coefficients(crossover_hz: float, dt_s: float, method: str) -> CfCoefficients:
    """Discrete coefficients of the filter for a crossover [Hz], period [s] and method."""
    if not (crossover_hz > 0.0 and math.isfinite(crossover_hz)):
        raise ModelError(f"crossover_hz = {crossover_hz!r}: expected a number > 0")
    if not dt_s > 0.0:
        raise ModelError(f"dt_s = {dt_s!r}: expected a number > 0")
    if crossover_hz >= 0.5 / dt_s:
        raise ModelError(
            f"crossover_hz = {crossover_hz!r}: expected below the Nyquist frequency "
            f"{0.5 / dt_s:g} Hz"
        )
    tau = 1.0 / (2.0 * math.pi * crossover_hz)
    if method == "backward_diff":
        a = tau / (tau + dt_s)
        return CfCoefficients(method, crossover_hz, dt_s, 1.0 - a, 0.0, a * dt_s, 0.0)
    if method == "bilinear":
        k = 2.0 * tau / dt_s
        return CfCoefficients(
            method, crossover_hz, dt_s, 1.0 / (k + 1.0), 1.0 / (k + 1.0),
            tau / (k + 1.0), tau / (k + 1.0),
        )
    if method == "zoh":
        p = math.exp(-dt_s / tau)
        return CfCoefficients(method, crossover_hz, dt_s, 0.0, 1.0 - p, 0.0, tau * (1.0 - p))
    raise ModelError(
        f"discretisation {method!r}: expected one of " + ", ".join(DISCRETISATIONS)
    )


def design_coefficients(design: Design) -> CfCoefficients:
    return cf_coefficients(
        design.filter.crossover_hz, design.sampling.dt_s, design.filter.discretisation
    )


def complementary_filter_block(design: Design) -> Block:
    """Block ``comp_filter``: one wrap-safe step of the complementary filter (4.8)."""
    c = design_coefficients(design)
    gz = ca.SX.sym("gz_dps")
    mag = ca.SX.sym("mag_azimuth_deg")
    prev = ca.SX.sym("azimuth_deg_prev")
    inputs: dict[str, ca.SX] = {"gz_dps": gz, "mag_azimuth_deg": mag, "azimuth_deg_prev": prev}
    outputs: dict[str, ca.SX] = {}
    states = {"azimuth_deg": "azimuth_deg_prev"}
    units = {
        "gz_dps": "deg/s",
        "mag_azimuth_deg": "deg",
        "azimuth_deg_prev": "deg",
        "azimuth_deg": "deg",
    }
    rate = HEADING_RATE_PER_GZ * gz
    incr = c.b0 * wrap180_sx(mag - prev) + c.g0 * rate
    if c.uses_previous_mag:
        mag_prev = ca.SX.sym("mag_hold_deg_prev")
        inputs["mag_hold_deg_prev"] = mag_prev
        incr = incr + c.b1 * wrap180_sx(mag_prev - prev)
        states["mag_hold_deg"] = "mag_hold_deg_prev"
        units |= {"mag_hold_deg_prev": "deg", "mag_hold_deg": "deg"}
    if c.uses_previous_rate:
        gz_prev = ca.SX.sym("gz_hold_dps_prev")
        inputs["gz_hold_dps_prev"] = gz_prev
        incr = incr + c.g1 * HEADING_RATE_PER_GZ * gz_prev
        states["gz_hold_dps"] = "gz_hold_dps_prev"
        units |= {"gz_hold_dps_prev": "deg/s", "gz_hold_dps": "deg/s"}
    outputs["azimuth_deg"] = wrap360_sx(prev + incr)
    if c.uses_previous_mag:
        outputs["mag_hold_deg"] = mag
    if c.uses_previous_rate:
        outputs["gz_hold_dps"] = gz
    fn = scalar_function("comp_filter", inputs, outputs)
    angle_outputs = ("azimuth_deg", "mag_hold_deg") if c.uses_previous_mag else ("azimuth_deg",)
    return Block(
        name="comp_filter",
        function=fn,
        equations=("(2.8)", "(2.9)", "(2.12)"),
        summary=(
            f"complementary filter, crossover {c.crossover_hz:g} Hz, {c.method}: "
            f"b0={c.b0:.9g} b1={c.b1:.9g} g0={c.g0:.9g} g1={c.g1:.9g}"
        ),
        units=units,
        states=states,
        angle_outputs=angle_outputs,
        angle_inputs=("mag_azimuth_deg",),
        coefficients=tuple(
            Coefficient(k, v, f"{k} of the {c.method} filter at crossover_hz = "
                        f"{c.crossover_hz:g} Hz, dt = {c.dt_s:g} s (cf_coefficients, "
                        "models/complementary.py)")
            for k, v in (("b0", c.b0), ("b1", c.b1), ("g0", c.g0), ("g1", c.g1)) if v != 0.0
        ),
    )


def run_filter(
    gz_dps: ArrayLike,
    mag_azimuth_deg: ArrayLike,
    coeffs: CfCoefficients,
    initial_deg: float | None = None,
) -> NDArray[np.float64]:
    """Numeric reference of the step over whole series (for analysis and tests).

    The filter starts at ``initial_deg`` (default: the first magnetometer azimuth);
    the held previous inputs start equal to the first inputs.
    """
    g = HEADING_RATE_PER_GZ * np.asarray(gz_dps, dtype=float)
    m = np.asarray(mag_azimuth_deg, dtype=float)
    out = np.empty_like(m)
    psi = float(m[0]) if initial_deg is None else float(initial_deg)
    m_prev, g_prev = float(m[0]), float(g[0])
    for k in range(m.size):
        incr = (
            coeffs.b0 * float(wrap180(m[k] - psi))
            + coeffs.b1 * float(wrap180(m_prev - psi))
            + coeffs.g0 * g[k]
            + coeffs.g1 * g_prev
        )
        psi = float(wrap360(psi + incr))
        out[k] = psi
        m_prev, g_prev = float(m[k]), float(g[k])
    return out


def blocks(design: Design) -> list[Block]:
    return [complementary_filter_block(design)]
