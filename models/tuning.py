"""Analytic tuning of the complementary filter's crossover (docs/device.md 4.8).

The heading error of the linear filter is e = L(n_m + d) + (H/s)(n_w + b): the
magnetometer azimuth's white noise n_m and the magnetic disturbance d through the
low-pass L, the gyro's white rate noise n_w and its residual bias b through the
rate path H(s)/s = tau / (tau s + 1) (L + H = 1 cancels the true heading). Each
term is computed exactly for the discrete filter the firmware runs
(``control.sample_system`` of the continuous design, models/filter_lti.py) with
python-control:

* white noise, gyro and magnetometer: the stationary output variance
  C X C' + D W D' with X = A X A' + B W B' (``control.dlyap``);
* the disturbance (design.toml [disturbance], a first-order Gauss-Markov process
  d_k = phi d_{k-1} + sigma sqrt(1 - phi^2) w_k): its shaping filter in series with
  the magnetometer path (``control.series``), then ``control.dlyap``;
* the gyro bias: a random walk b_k = b_{k-1} + w_k (the plant's bias instability,
  density K [dps/sqrt(s)]) starting from the calibration's residual (variance
  sigma_w^2 / n + K^2 T_cal / 3 for the mean of n white samples over T_cal).
  It is not stationary, so its variance is propagated sample by sample,
  P_{k+1} = A P_k A' + Q, through the rate path augmented with the bias state,
  and averaged over the samples the error is measured on (the test samples of
  the scenarios, counted from the first sample, where the filter starts);
* the start: the filter starts at the first magnetometer azimuth
  (models/pipeline.py), so its first error is that sample's azimuth noise, which
  decays with the filter's discrete pole p (``control.poles``): variance
  sigma_m^2 p^(2k) at sample k, averaged over the same samples.

Noise sources (the plant's, models/plant/sensors.py): gyro noise density and
bias random walk (ImuErrors), plus the gyro's quantisation step^2 / 12 as white
noise; magnetometer noise per axis (MmcErrors) plus its quantisation, as an
azimuth noise sigma_axis / H_horizontal [rad] (the tangential component).

The heading error variance is the sum of the five terms (independent sources);
:func:`analytic_optimum` minimises its square root over the crossover.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

from .blocks import ModelError
from .design import Design
from .filter_lti import discrete_filter
from .plant.sensors import ImuErrors, MmcErrors


@dataclass(frozen=True)
class NoiseModel:
    """What the analytic heading error is computed from (module docstring)."""

    dt_s: float
    method: str
    gyro_white_var_dps2: float  # per-sample variance of the rate noise, incl. quantisation
    gyro_bias_rw_dps_rts: float  # K, bias random walk density
    calibration_samples: int
    mag_azimuth_noise_deg: float  # per-sample azimuth noise, incl. quantisation
    disturbance_rms_deg: float
    disturbance_corner_hz: float

    @property
    def bias_initial_var_dps2(self) -> float:
        """Variance of the calibration's residual gyro bias (module docstring)."""
        n = self.calibration_samples
        t_cal = n * self.dt_s
        return self.gyro_white_var_dps2 / n + self.gyro_bias_rw_dps_rts**2 * t_cal / 3.0

    @property
    def nyquist_hz(self) -> float:
        return 0.5 / self.dt_s


def noise_model(
    design: Design, imu: ImuErrors | None = None, mmc: MmcErrors | None = None
) -> NoiseModel:
    """The noise model of a design and the plant's sensor errors (default: typical)."""
    imu = imu or ImuErrors()
    mmc = mmc or MmcErrors()
    fs = design.sampling.sample_rate_hz
    odr = imu.odr_hz or fs
    gyro_lsb = 1.0 / design.gyro.lsb_per_dps
    gyro_var = imu.gyro_noise_dps_rthz**2 * odr / 2.0 + gyro_lsb**2 / 12.0
    mag_lsb_g = 1.0 / design.mmc5633.counts_per_gauss
    axis_g = math.sqrt(mmc.noise_g_rms**2 + mag_lsb_g**2 / 12.0)
    h_g = design.earth_field.horizontal_ut / 100.0  # 1 G = 100 uT
    return NoiseModel(
        dt_s=design.sampling.dt_s,
        method=design.filter.discretisation,
        gyro_white_var_dps2=gyro_var,
        gyro_bias_rw_dps_rts=imu.gyro_bias_rw_dps_rts,
        calibration_samples=design.sampling.calibration_samples,
        mag_azimuth_noise_deg=math.degrees(axis_g / h_g),
        disturbance_rms_deg=design.disturbance.heading_rms_deg,
        disturbance_corner_hz=design.disturbance.corner_hz,
    )


@dataclass(frozen=True)
class HeadingBudget:
    """Heading error variance [deg^2] of each source at one crossover."""

    crossover_hz: float
    gyro_white_var: float
    mag_white_var: float
    disturbance_var: float
    gyro_bias_var: float
    start_var: float = 0.0

    @property
    def total_var(self) -> float:
        return (self.gyro_white_var + self.mag_white_var + self.disturbance_var
                + self.gyro_bias_var + self.start_var)

    @property
    def rms_deg(self) -> float:
        return math.sqrt(self.total_var)


def _matrices(sys: control.StateSpace) -> tuple[NDArray[np.float64], ...]:
    return tuple(np.atleast_2d(np.asarray(m, dtype=float)) for m in (sys.A, sys.B, sys.C, sys.D))


def stationary_variance(sys: control.StateSpace, input_var: float) -> float:
    """Output variance of a stable discrete SISO system driven by white noise."""
    a, b, c, d = _matrices(sys)
    x = control.dlyap(a, b @ b.T * input_var)
    return float((c @ x @ c.T + d @ d.T * input_var)[0, 0])


def disturbance_shaping(rms_deg: float, corner_hz: float, dt_s: float) -> control.StateSpace:
    """d_k = phi d_{k-1} + sigma sqrt(1 - phi^2) w_{k-1}: unit white noise -> d [deg]."""
    phi = math.exp(-2.0 * math.pi * corner_hz * dt_s)
    return control.ss([[phi]], [[rms_deg * math.sqrt(1.0 - phi * phi)]], [[1.0]], [[0.0]], dt_s)


def _paths(crossover_hz: float, model: NoiseModel) -> tuple[control.StateSpace, ...]:
    sysd = discrete_filter(crossover_hz, model.dt_s, model.method)
    return sysd[0, 0], sysd[0, 1]  # from the magnetometer azimuth, from the rate


def bias_variance_series(
    crossover_hz: float, model: NoiseModel, samples: int
) -> NDArray[np.float64]:
    """Heading error variance from the gyro bias at samples 0 .. samples-1 [deg^2]."""
    _, from_rate = _paths(crossover_hz, model)
    a, b, c, d = _matrices(from_rate)
    n = a.shape[0]
    # z = (filter state, bias): x+ = A x + B b, b+ = b + w; heading error y = C x + D b
    az = np.zeros((n + 1, n + 1))
    az[:n, :n], az[:n, n:], az[n, n] = a, b, 1.0
    cz = np.hstack([c, d])
    q = np.zeros((n + 1, n + 1))
    q[n, n] = model.gyro_bias_rw_dps_rts**2 * model.dt_s
    p = np.zeros((n + 1, n + 1))
    p[n, n] = model.bias_initial_var_dps2
    out = np.empty(samples)
    for k in range(samples):
        out[k] = float((cz @ p @ cz.T)[0, 0])
        p = az @ p @ az.T + q
    return out


def heading_budget(
    crossover_hz: float, model: NoiseModel, test_samples: ArrayLike | None = None
) -> HeadingBudget:
    """Heading error variance per source at a crossover (module docstring).

    ``test_samples``: the sample indices (from the filter's start) the error is
    averaged over, pooled over runs (repeats count); default: the first 60 s.
    """
    check_crossover(crossover_hz, model.nyquist_hz)
    if test_samples is None:
        idx = np.arange(round(60.0 / model.dt_s))
    else:
        idx = np.asarray(test_samples, dtype=np.int64)
        if idx.size == 0 or idx.min() < 0:
            raise ModelError("test_samples: expected a non-empty list of sample indices >= 0")
    from_mag, from_rate = _paths(crossover_hz, model)
    gyro = stationary_variance(from_rate, model.gyro_white_var_dps2)
    mag = stationary_variance(from_mag, model.mag_azimuth_noise_deg**2)
    if model.disturbance_rms_deg > 0.0:
        shaping = disturbance_shaping(
            model.disturbance_rms_deg, model.disturbance_corner_hz, model.dt_s
        )
        dist = stationary_variance(control.series(shaping, from_mag), 1.0)
    else:
        dist = 0.0
    bias = bias_variance_series(crossover_hz, model, int(idx.max()) + 1)
    pole = float(np.max(np.abs(control.poles(from_mag))))
    start = model.mag_azimuth_noise_deg**2 * float(np.mean(pole ** (2.0 * idx)))
    return HeadingBudget(crossover_hz, gyro, mag, dist, float(bias[idx].mean()), start)


def check_crossover(crossover_hz: float, nyquist_hz: float, what: str = "crossover") -> None:
    """A crossover must be a finite number > 0 and below the Nyquist frequency."""
    if not (isinstance(crossover_hz, int | float) and math.isfinite(crossover_hz)):
        raise ModelError(f"{what} {crossover_hz!r} Hz: expected a finite number")
    if crossover_hz <= 0.0:
        raise ModelError(f"{what} {crossover_hz:g} Hz: expected a number > 0")
    if crossover_hz >= nyquist_hz:
        raise ModelError(
            f"{what} {crossover_hz:g} Hz: expected below the Nyquist frequency {nyquist_hz:g} Hz"
        )


def crossover_grid(lo_hz: float, hi_hz: float, points: int, nyquist_hz: float) -> list[float]:
    """Log-spaced crossovers from lo to hi [Hz], checked (names the bad value)."""
    check_crossover(lo_hz, nyquist_hz, "lowest crossover")
    check_crossover(hi_hz, nyquist_hz, "highest crossover")
    if not hi_hz > lo_hz:
        raise ModelError(
            f"crossover range {lo_hz:g} .. {hi_hz:g} Hz is empty: expected lowest < highest"
        )
    if isinstance(points, bool) or not isinstance(points, int) or points < 3:
        raise ModelError(f"grid points {points!r}: expected an integer >= 3")
    return [float(f) for f in np.geomspace(lo_hz, hi_hz, points)]


@dataclass(frozen=True)
class AnalyticResult:
    crossovers_hz: list[float]
    rms_deg: list[float]
    budgets: list[HeadingBudget]
    optimum: HeadingBudget


def analytic_optimum(
    model: NoiseModel, grid_hz: Iterable[float], test_samples: ArrayLike | None = None
) -> AnalyticResult:
    """The heading RMS on a grid and its minimum over the grid's range.

    The minimum is refined by a bounded scalar search on log10(f_c) between the
    grid neighbours of the grid's best point.
    """
    grid = [float(f) for f in grid_hz]
    budgets = [heading_budget(f, model, test_samples) for f in grid]
    rms = [b.rms_deg for b in budgets]
    i = int(np.argmin(rms))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = minimize_scalar(
        lambda x: heading_budget(10.0**x, model, test_samples).total_var,
        bounds=(math.log10(lo), math.log10(hi)),
        method="bounded",
        options={"xatol": 1e-5},
    )
    best = heading_budget(float(10.0 ** res.x), model, test_samples)
    if budgets[i].total_var < best.total_var:
        best = budgets[i]
    return AnalyticResult(grid, rms, budgets, best)
