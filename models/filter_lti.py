"""The complementary filter as an LTI design in python-control, and its analysis.

Continuous: L(s) = 1 / (tau s + 1) on the magnetometer azimuth, H(s) = tau s / (tau s + 1)
on the gyro angle, L + H = 1, tau = 1 / (2 pi f_c). As a two-input state-space
system (x = psi): x' = -x / tau + m / tau + omega, y = x, inputs (m, omega).

Discrete: :func:`discrete_filter` samples that system with ``control.sample_system``
(method selectable; the default is the one design.toml names, which the CasADi
step in models/complementary.py implements).

Analysis for the report and the tuning: Bode data of L, H and L + H, the -3 dB
frequency, and the heading noise produced by gyro rate noise and magnetometer
azimuth noise for a crossover.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .blocks import ModelError
from .design import DISCRETISATIONS


def tau_s(crossover_hz: float) -> float:
    if not crossover_hz > 0.0:
        raise ModelError(f"crossover_hz = {crossover_hz!r}: expected a number > 0")
    return 1.0 / (2.0 * math.pi * crossover_hz)


def lowpass(crossover_hz: float) -> control.TransferFunction:
    """L(s) = 1 / (tau s + 1), applied to the magnetometer azimuth."""
    return control.tf([1.0], [tau_s(crossover_hz), 1.0], name="lowpass_mag")


def highpass(crossover_hz: float) -> control.TransferFunction:
    """H(s) = tau s / (tau s + 1), applied to the integrated gyro angle."""
    t = tau_s(crossover_hz)
    return control.tf([t, 0.0], [t, 1.0], name="highpass_gyro")


def continuous_filter(crossover_hz: float) -> control.StateSpace:
    """The filter as one state-space system, inputs (m [deg], omega [deg/s]), output psi [deg]."""
    t = tau_s(crossover_hz)
    return control.ss(
        [[-1.0 / t]],
        [[1.0 / t, 1.0]],
        [[1.0]],
        [[0.0, 0.0]],
        inputs=["mag_azimuth_deg", "rate_dps"],
        outputs=["azimuth_deg"],
        name="comp_filter",
    )


def discrete_filter(crossover_hz: float, dt_s: float, method: str) -> control.StateSpace:
    """``control.sample_system`` of :func:`continuous_filter` with the given method."""
    if method not in DISCRETISATIONS:
        raise ModelError(
            f"discretisation {method!r}: expected one of " + ", ".join(DISCRETISATIONS)
        )
    if crossover_hz >= 0.5 / dt_s:
        raise ModelError(
            f"crossover_hz = {crossover_hz!r}: expected below the Nyquist frequency "
            f"{0.5 / dt_s:g} Hz"
        )
    return control.sample_system(continuous_filter(crossover_hz), dt_s, method=method)


def discrete_paths(
    crossover_hz: float, dt_s: float, method: str
) -> tuple[control.TransferFunction, control.TransferFunction]:
    """Discrete transfer functions (from m, from omega) of the sampled filter."""
    sysd = discrete_filter(crossover_hz, dt_s, method)
    tfd = control.ss2tf(sysd)
    from_mag = control.tf(tfd.num[0][0], tfd.den[0][0], dt_s)
    from_rate = control.tf(tfd.num[0][1], tfd.den[0][1], dt_s)
    return from_mag, from_rate


@dataclass(frozen=True)
class BodeData:
    """Magnitude [dB] and phase [deg] of L, H and L + H on a frequency grid [Hz]."""

    freq_hz: NDArray[np.float64]
    lowpass_db: NDArray[np.float64]
    lowpass_deg: NDArray[np.float64]
    highpass_db: NDArray[np.float64]
    highpass_deg: NDArray[np.float64]
    sum_db: NDArray[np.float64]
    sum_deg: NDArray[np.float64]


def _response(sys: control.LTI, freq_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
    return np.asarray(sys(2j * np.pi * freq_hz if sys.dt == 0 else
                          np.exp(2j * np.pi * freq_hz * sys.dt)), dtype=complex).ravel()


def bode_data(
    crossover_hz: float,
    freq_hz: ArrayLike | None = None,
    dt_s: float | None = None,
    method: str = "backward_diff",
) -> BodeData:
    """Bode data of the continuous design, or of the discrete one when ``dt_s`` is given.

    In the discrete case L is the path from m and H the path from the gyro angle,
    i.e. the path from omega times the discrete differentiator (1 - z^-1) / T of
    the rectangle-rule angle, so that L + H is the response to a common angle.
    """
    if freq_hz is None:
        top = 0.5 / dt_s if dt_s else 100.0 * crossover_hz
        f = np.logspace(math.log10(crossover_hz / 100.0), math.log10(top), 400)
        if dt_s:
            f = f[f < 0.5 / dt_s]
    else:
        f = np.asarray(freq_hz, dtype=float)
    if dt_s is None:
        lo, hi = lowpass(crossover_hz), highpass(crossover_hz)
        rl, rh = _response(lo, f), _response(hi, f)
    else:
        from_mag, from_rate = discrete_paths(crossover_hz, dt_s, method)
        z = control.tf([1.0, 0.0], [1.0], dt_s)
        diff = (z - 1) / (z * dt_s)  # omega from the angle, (2.9) inverted
        rl = _response(from_mag, f)
        rh = _response(control.minreal(from_rate * diff, verbose=False), f)
    rs = rl + rh

    def db(r: NDArray[np.complex128]) -> NDArray[np.float64]:
        return 20.0 * np.log10(np.maximum(np.abs(r), 1e-300))

    def deg(r: NDArray[np.complex128]) -> NDArray[np.float64]:
        return np.degrees(np.angle(r))

    return BodeData(f, db(rl), deg(rl), db(rh), deg(rh), db(rs), deg(rs))


def minus3db_hz(sys: control.LTI, lo_hz: float = 1e-6, hi_hz: float | None = None) -> float:
    """Frequency where a low-pass falls to 1/sqrt(2) of its DC gain (bisection on |G|)."""
    if hi_hz is None:
        hi_hz = 0.5 / sys.dt if sys.dt else 1e6
    dc = abs(complex(np.asarray(_response(sys, np.array([0.0])))[0]))
    target = dc / math.sqrt(2.0)

    def mag(f: float) -> float:
        return abs(complex(_response(sys, np.array([f]))[0]))

    if not (mag(lo_hz) > target > mag(hi_hz * 0.999999)):
        raise ModelError("the system has no -3 dB point in the searched band")
    lo, hi = lo_hz, hi_hz * 0.999999
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if mag(mid) > target:
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


@dataclass(frozen=True)
class HeadingNoise:
    """Standard deviation [deg] of the filtered heading from white sensor noise."""

    crossover_hz: float
    from_gyro_deg: float
    from_mag_deg: float

    @property
    def total_deg(self) -> float:
        return math.hypot(self.from_gyro_deg, self.from_mag_deg)


def heading_noise(
    crossover_hz: float,
    dt_s: float,
    method: str,
    gyro_noise_dps_rthz: float,
    mag_azimuth_noise_deg: float,
) -> HeadingNoise:
    """Exact steady-state heading noise of the discrete filter (discrete Lyapunov equation).

    Gyro rate noise of density N [dps/sqrt(Hz)] sampled at 1/T is white with
    variance N^2 / (2 T); the magnetometer azimuth noise is white with the given
    standard deviation per sample. The output variance of each path is
    C X C' + D W D' with X = A X A' + B W B' (``control.dlyap``).
    """
    sysd = discrete_filter(crossover_hz, dt_s, method)
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sysd.A, sysd.B, sysd.C, sysd.D))
    var_rate = gyro_noise_dps_rthz**2 / (2.0 * dt_s)
    var_mag = mag_azimuth_noise_deg**2

    def path_var(col: int, w: float) -> float:
        bc = b[:, [col]]
        x = control.dlyap(a, bc @ bc.T * w)
        return float((c @ x @ c.T + d[:, [col]] @ d[:, [col]].T * w)[0, 0])

    return HeadingNoise(
        crossover_hz, math.sqrt(path_var(1, var_rate)), math.sqrt(path_var(0, var_mag))
    )


def heading_noise_continuous(
    crossover_hz: float, dt_s: float, gyro_noise_dps_rthz: float, mag_azimuth_noise_deg: float
) -> HeadingNoise:
    """Continuous-time approximation: var_gyro = N^2 tau / 4, var_mag = sigma^2 T / (2 tau)."""
    t = tau_s(crossover_hz)
    return HeadingNoise(
        crossover_hz,
        math.sqrt(gyro_noise_dps_rthz**2 * t / 4.0),
        math.sqrt(mag_azimuth_noise_deg**2 * dt_s / (2.0 * t)),
    )


def gyro_bias_error_deg(crossover_hz: float, bias_dps: float) -> float:
    """Steady heading error from a constant gyro bias: DC gain tau of H(s)/s."""
    return tau_s(crossover_hz) * bias_dps


def mag_azimuth_noise_deg(field_noise: float, horizontal_field: float) -> float:
    """Azimuth noise [deg] from field noise and horizontal field in the same unit."""
    return math.degrees(field_noise / horizontal_field)
