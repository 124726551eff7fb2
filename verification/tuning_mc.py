"""Monte Carlo tuning of the complementary filter's crossover (``inclino tune``).

Each task is one (scenario, seed): the plant (models/plant, with the magnetic
disturbance of design.toml [disturbance] on the test segments), the float model
(models/pipeline.py) for the gyro z rate and the MMC azimuth, then the filter
(SYSTEM.md 4.8, the step of models/complementary.py) for every crossover of the
grid at once. The objective is the RMS heading error of the filter against the
truth, pooled over the test samples of every run (calibration segments excluded,
as in verification/accuracy.py).

Two optimisers on the same objective:

* a plain sweep over the grid (:func:`sweep_optimum`);
* CasADi: the filter unrolled over every run (``Function.mapaccum`` of the step
  with the coefficients as expressions of f_c), the mean squared error as an
  expression of x = log10(f_c), minimised by ``nlpsol`` (Ipopt, gradients by
  automatic differentiation through the unrolled filter), started from the
  analytic optimum (models/tuning.py), never from the sweep's.

The tasks run through one :class:`Executor` interface with two implementations:
:class:`LocalExecutor` (a process pool on this machine's cores) and
:class:`DaskExecutor` (a ``dask.distributed`` cluster, ``--scheduler
tcp://HOST:PORT``). Results come back in task order and are summed in that
order, so both give bit-identical sums and the same optimum for the same seeds.
"""

from __future__ import annotations

import functools
import math
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, TypeVar

import casadi as ca
import numpy as np
from inclino.models.angles import wrap180, wrap180_sx, wrap360, wrap360_sx
from inclino.models.blocks import ModelError
from inclino.models.complementary import CfCoefficients, cf_coefficients
from inclino.models.design import Design, load_design
from inclino.models.integrators import HEADING_RATE_PER_GZ
from inclino.models.pipeline import run_float_model
from inclino.models.plant.disturbance import HeadingDisturbance, disturbed_mask
from inclino.models.plant.scenario import ScenarioError, load_scenario, run_plant
from inclino.models.system import Instance, instance, start_state
from numpy.typing import NDArray
from tqdm import tqdm

FloatArray = NDArray[np.float64]
T = TypeVar("T")
R = TypeVar("R")

#: the flat scenarios the filter is tuned on: the device's azimuth tests
#: (verification/accuracy.py AZIMUTH_TESTS), hand-held use and rest
DEFAULT_SCENARIOS = (
    "slow_two_turns", "set_angles", "gyro_1p5_turns", "fast_turn", "handheld", "still",
)
DEFAULT_SEEDS = 8
DEFAULT_RANGE_HZ = (0.002, 1.0)
DEFAULT_POINTS = 25
#: ``--quick`` (what `make docs` uses): short scenarios, few seeds, a coarse grid
QUICK_SCENARIOS = ("slow_two_turns", "gyro_1p5_turns", "still")
QUICK_SEEDS = 2
QUICK_POINTS = 9


# --- executors ----------------------------------------------------------------------


class Executor(ABC):
    """Maps a picklable function over items; results in item order."""

    name: str = "executor"
    workers: int = 1

    @abstractmethod
    def map(
        self, fn: Callable[[T], R], items: Sequence[T], desc: str = "", quiet: bool = False
    ) -> list[R]: ...

    def close(self) -> None:  # noqa: B027 - optional hook
        pass

    def __enter__(self) -> Executor:
        return self

    def __exit__(
        self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def _bar(total: int, desc: str, quiet: bool) -> Any:
    return tqdm(total=total, desc=desc, unit="run", disable=quiet, leave=False, dynamic_ncols=True)


class LocalExecutor(Executor):
    """A process pool on this machine (``workers`` processes; 1 = in this process)."""

    def __init__(self, workers: int | None = None) -> None:
        n = workers if workers is not None else (os.cpu_count() or 1)
        if n < 1:
            raise ModelError(f"workers {n}: expected an integer >= 1")
        self.workers = n
        self.name = f"local, {n} process(es)"

    def map(
        self, fn: Callable[[T], R], items: Sequence[T], desc: str = "", quiet: bool = False
    ) -> list[R]:
        with _bar(len(items), desc, quiet) as bar:
            if self.workers == 1 or len(items) <= 1:
                out = []
                for it in items:
                    out.append(fn(it))
                    bar.update(1)
                return out
            with ProcessPoolExecutor(max_workers=min(self.workers, len(items))) as pool:
                futures = [pool.submit(fn, it) for it in items]
                for _ in as_completed(futures):
                    bar.update(1)
                return [f.result() for f in futures]


class DaskExecutor(Executor):
    """A ``dask.distributed`` cluster reached through its scheduler address."""

    def __init__(self, address: str) -> None:
        from distributed import Client

        try:
            self.client = Client(address, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ModelError(f"--scheduler {address}: cannot connect: {exc}") from exc
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.name = f"dask {address}, {self.workers} worker thread(s)"

    def map(
        self, fn: Callable[[T], R], items: Sequence[T], desc: str = "", quiet: bool = False
    ) -> list[R]:
        from distributed import as_completed as dask_completed

        futures = self.client.map(fn, list(items), pure=False)
        with _bar(len(items), desc, quiet) as bar:
            for _ in dask_completed(futures):
                bar.update(1)
        return list(self.client.gather(futures))

    def close(self) -> None:
        self.client.close()


def make_executor(scheduler: str | None = None, workers: int | None = None) -> Executor:
    """The Dask executor for a scheduler address, else the local process pool."""
    if scheduler:
        if "://" not in scheduler:
            raise ModelError(
                f"--scheduler {scheduler!r}: expected an address like tcp://HOST:PORT"
            )
        return DaskExecutor(scheduler)
    return LocalExecutor(workers)


# --- one run ------------------------------------------------------------------------


@dataclass(frozen=True)
class McTask:
    design: Design
    scenario: str
    seed: int
    grid_hz: tuple[float, ...]
    disturbed: bool = True


@dataclass
class RunData:
    """What one run contributes: the filter's inputs, the truth and its sweep errors."""

    scenario: str
    seed: int
    gz_dps: FloatArray
    mag_azimuth_deg: FloatArray
    truth_deg: FloatArray
    test_idx: NDArray[np.int64]
    sse: FloatArray  # (G,) sum of squared errors over the test samples per grid crossover

    @property
    def n_test(self) -> int:
        return int(self.test_idx.size)


@functools.lru_cache(maxsize=1)
def _filter_instance() -> Instance:
    return instance(load_design(), "comp_filter")


def filter_start(gz_dps: FloatArray, mag_deg: FloatArray) -> tuple[float, float, float]:
    """(azimuth, held MMC azimuth, held rate in dps) before the first step: the system's
    one start rule (models/system.py start_state) on the first inputs."""
    cf = _filter_instance()
    first = {cf.inputs["mag_azimuth_deg"]: float(mag_deg[0]), cf.inputs["gz_dps"]: float(gz_dps[0])}
    st = start_state(cf, first)
    return (st["azimuth_deg"], st.get("mag_hold_deg", float(mag_deg[0])),
            st.get("gz_hold_dps", float(gz_dps[0])))


def filter_grid(
    gz_dps: FloatArray, mag_deg: FloatArray, coeffs: Sequence[CfCoefficients]
) -> FloatArray:
    """The float model's filter step (models/complementary.py) for many crossovers.

    Returns (N, G): the azimuth after each sample for each coefficient set, started
    by the system's start rule (:func:`filter_start`).
    """
    b0 = np.array([c.b0 for c in coeffs])
    b1 = np.array([c.b1 for c in coeffs])
    g0 = np.array([c.g0 for c in coeffs])
    g1 = np.array([c.g1 for c in coeffs])
    g = HEADING_RATE_PER_GZ * np.asarray(gz_dps, dtype=float)
    m = np.asarray(mag_deg, dtype=float)
    out = np.empty((m.size, len(coeffs)))
    psi0, m_prev, gz_prev = filter_start(gz_dps, mag_deg)
    psi = np.full(len(coeffs), psi0)
    g_prev = HEADING_RATE_PER_GZ * gz_prev
    for k in range(m.size):
        incr = b0 * wrap180(m[k] - psi) + b1 * wrap180(m_prev - psi) + g0 * g[k] + g1 * g_prev
        psi = wrap360(psi + incr)
        out[k] = psi
        m_prev, g_prev = m[k], g[k]
    return out


def simulate_task(task: McTask) -> RunData:
    """Plant + float model of one (scenario, seed), and the filter's sweep errors."""
    d = task.design
    sc = load_scenario(task.scenario)
    dist = HeadingDisturbance.from_design(d.disturbance) if task.disturbed else None
    plant = run_plant(sc, d, task.seed, disturbance=dist)
    fr = run_float_model(d, plant)
    idx = np.flatnonzero(fr.test_mask()).astype(np.int64)
    gz = fr.signals["gyro_z_dps"]
    mag = fr.signals["azimuth_mmc_deg"]
    truth = fr.signals["truth_azimuth_deg"]
    coeffs = [cf_coefficients(f, d.sampling.dt_s, d.filter.discretisation) for f in task.grid_hz]
    psi = filter_grid(gz, mag, coeffs)
    err = wrap180(psi[idx] - truth[idx, None])
    return RunData(task.scenario, task.seed, gz, mag, truth, idx, np.sum(err * err, axis=0))


def test_samples(design: Design, scenarios: Iterable[str]) -> NDArray[np.int64]:
    """Test-sample indices of the scenarios, pooled (for the analytic bias term)."""
    out = [np.flatnonzero(disturbed_mask(run_plant(load_scenario(s), design).trace.phase))
           for s in scenarios]
    return np.concatenate(out).astype(np.int64)


# --- CasADi -------------------------------------------------------------------------


def coefficients_sx(fc: ca.SX | ca.MX, dt_s: float, method: str) -> tuple[Any, Any, Any, Any]:
    """(b0, b1, g0, g1) as expressions of the crossover (models/complementary.py)."""
    tau = 1.0 / (2.0 * math.pi * fc)
    if method == "backward_diff":
        a = tau / (tau + dt_s)
        return 1.0 - a, 0.0 * fc, a * dt_s, 0.0 * fc
    if method == "bilinear":
        k = 2.0 * tau / dt_s
        return 1.0 / (k + 1.0), 1.0 / (k + 1.0), tau / (k + 1.0), tau / (k + 1.0)
    if method == "zoh":
        p = ca.exp(-dt_s / tau)
        return 0.0 * fc, 1.0 - p, 0.0 * fc, tau * (1.0 - p)
    raise ModelError(f"discretisation {method!r}: expected backward_diff, bilinear or zoh")


def _step_function() -> ca.Function:
    psi = ca.SX.sym("psi")
    u = ca.SX.sym("u", 4)  # m_k, m_{k-1}, omega_k, omega_{k-1}
    p = ca.SX.sym("p", 4)  # b0, b1, g0, g1
    incr = (p[0] * wrap180_sx(u[0] - psi) + p[1] * wrap180_sx(u[1] - psi)
            + p[2] * u[2] + p[3] * u[3])
    return ca.Function("cf_step", [psi, u, p], [wrap360_sx(psi + incr)])


def unrolled_mse(runs: Sequence[RunData], dt_s: float, method: str) -> ca.Function:
    """x = log10(f_c) -> pooled mean squared heading error [deg^2], the filter unrolled."""
    x = ca.MX.sym("log10_fc")
    fc = 10.0**x
    coeffs = ca.vertcat(*coefficients_sx(fc, dt_s, method))
    step = _step_function()
    total = 0
    n = 0
    for r in runs:
        m = r.mag_azimuth_deg
        w = HEADING_RATE_PER_GZ * r.gz_dps
        psi0, m_hold, gz_hold = filter_start(r.gz_dps, m)
        u = np.vstack([m, np.r_[m_hold, m[:-1]], w,
                       np.r_[HEADING_RATE_PER_GZ * gz_hold, w[:-1]]])
        roll = step.mapaccum(f"cf_{r.scenario}_{r.seed}", m.size)
        psi = roll(psi0, ca.DM(u), ca.repmat(coeffs, 1, m.size))
        sel = ca.DM(np.isin(np.arange(m.size), r.test_idx).astype(float)).T
        err = wrap180_sx(psi - ca.DM(r.truth_deg).T)
        total = total + ca.dot(sel, err * err)
        n += r.n_test
    return ca.Function("mse", [x], [total / n])


@dataclass(frozen=True)
class CasadiResult:
    crossover_hz: float
    rms_deg: float
    start_hz: float
    iterations: int
    status: str


def casadi_optimum(
    runs: Sequence[RunData], design: Design, lo_hz: float, hi_hz: float, start_hz: float
) -> CasadiResult:
    """Minimise the pooled MSE over log10(f_c) in [lo, hi] with nlpsol (Ipopt)."""
    mse = unrolled_mse(runs, design.sampling.dt_s, design.filter.discretisation)
    x = ca.MX.sym("x")
    solver = ca.nlpsol(
        "tune", "ipopt", {"x": x, "f": mse(x)},
        {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
         "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-10,
         "ipopt.max_iter": 100},
    )
    x0 = math.log10(min(max(start_hz, lo_hz), hi_hz))
    sol = solver(x0=x0, lbx=math.log10(lo_hz), ubx=math.log10(hi_hz))
    stats = solver.stats()
    xs = float(sol["x"])
    return CasadiResult(
        10.0**xs, math.sqrt(float(sol["f"])), start_hz, int(stats.get("iter_count", -1)),
        str(stats.get("return_status", "")),
    )


# --- the whole Monte Carlo ----------------------------------------------------------


@dataclass
class McResult:
    grid_hz: list[float]
    scenarios: list[str]
    seeds: list[int]
    executor: str
    rms_deg: list[float]
    samples: int
    sweep_hz: float
    sweep_rms_deg: float
    casadi: CasadiResult | None
    per_scenario_rms_deg: dict[str, list[float]] = field(default_factory=dict)

    @property
    def agree(self) -> bool:
        """CasADi's optimum is no worse than the sweep's and in its neighbouring cells."""
        if self.casadi is None:
            return False
        i = self.grid_hz.index(self.sweep_hz)
        lo = self.grid_hz[max(i - 1, 0)]
        hi = self.grid_hz[min(i + 1, len(self.grid_hz) - 1)]
        return (lo <= self.casadi.crossover_hz * (1 + 1e-9)
                and self.casadi.crossover_hz <= hi * (1 + 1e-9)
                and self.casadi.rms_deg <= self.sweep_rms_deg * (1 + 1e-9))


def check_scenarios(names: Sequence[str]) -> list[str]:
    """Names or files of scenarios, each loaded once to fail early (names the bad one)."""
    if not names:
        raise ScenarioError("no scenario given: expected at least one scenario name")
    out = []
    for s in names:
        if not str(s).strip():
            raise ScenarioError(f"scenario {s!r}: expected a scenario name or file")
        load_scenario(s)
        out.append(str(s))
    return out


def monte_carlo(
    design: Design,
    scenarios: Sequence[str],
    seeds: Sequence[int],
    grid_hz: Sequence[float],
    executor: Executor,
    casadi_start_hz: float | None = None,
    quiet: bool = False,
    disturbed: bool = True,
) -> tuple[McResult, list[RunData]]:
    """Every (scenario, seed) through ``executor``, the sweep, and CasADi's optimum."""
    names = check_scenarios(scenarios)
    if not seeds:
        raise ModelError("no seeds: expected at least one seed")
    grid = tuple(float(f) for f in grid_hz)
    tasks = [McTask(design, s, int(seed), grid, disturbed) for s in names for seed in seeds]
    runs = executor.map(simulate_task, tasks, desc="tune: Monte Carlo", quiet=quiet)
    n = sum(r.n_test for r in runs)
    if n == 0:
        raise ScenarioError(
            "scenarios " + ", ".join(names) + ": no test samples outside the calibration segments"
        )
    sse = np.zeros(len(grid))
    for r in runs:  # task order: identical sums for every executor
        sse += r.sse
    rms = np.sqrt(sse / n)
    per: dict[str, list[float]] = {}
    for s in names:
        rs = [r for r in runs if r.scenario == s]
        k = sum(r.n_test for r in rs)
        if k:
            per[s] = [float(v) for v in np.sqrt(sum(r.sse for r in rs) / k)]
    i = int(np.argmin(rms))
    cas = None
    if casadi_start_hz is not None:
        cas = casadi_optimum(runs, design, grid[0], grid[-1], casadi_start_hz)
    res = McResult(
        list(grid), names, [int(s) for s in seeds], executor.name, [float(v) for v in rms], n,
        grid[i], float(rms[i]), cas, per,
    )
    return res, runs
