"""The plant FMU: models/plant's sensor models producing raw counts (FMI 2.0 CS).

Approach, and why. ``inclino simulate`` draws its noise and bias random walks
from seeded numpy generators (PCG64 through ``SeedSequence.spawn``) and builds
the truth motion with numpy. A C FMU cannot draw numpy's sequences itself, and
re-implementing PCG64, numpy's ziggurat normal sampler and the spawn tree in C
would be a second random-number library to keep in step with numpy. So the
work is split where it is honest to split it:

* **data** (``resources/``, written by this module): the truth motion of the
  scenario as models/plant/motion.py builds it (specific force, body rate, the
  Earth field in the body frame, truth azimuth (in the controller's convention,
  design.toml [output]) and tilt), and, per sensor, the
  exact standard-normal draws numpy makes for that seed (the bias-walk steps
  and the white noise, one row per conversion), obtained with the same
  seeding as :func:`inclino.models.plant.scenario.run_plant`;
* **model** (the FMU's C, rendered from ``templates/fmu/plant.c.j2``): the
  sensor chain of models/plant/sensors.py per sample: misalignment, gain or
  soft iron, bias, the bias random walk (the running sum of its steps), white
  noise, the output data rate's zero-order hold, quantisation (nearest, ties
  to even) and saturation, for the IIM-42652 (accel, gyro), the MMC5633
  (offset binary) and the BM1422. The error terms are the FMU's parameters.

CasADi's ``DaeBuilder.export_fmu`` (FMI 3.0 Model Exchange, experimental) was
not used: the plant is a sampled, seeded measurement chain, not a DAE, and its
numpy noise cannot be expressed in CasADi.

Equality with ``inclino simulate`` is tested (verification/tests/test_fmu_plant.py),
not assumed. The C evaluates in plain IEEE double arithmetic; numpy's matrix
products go through BLAS, whose kernels may fuse multiply-adds, so the physical
value before quantisation can differ in its last bit. The FMU's outputs are
the raw counts, and those are equal on every bundled scenario.
"""

from __future__ import annotations

import io
import math
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from inclino.models.azimuth import compass_to_convention
from inclino.models.design import Design
from inclino.models.plant.scenario import _STREAMS, PlantRun, Scenario, run_plant
from inclino.models.plant.sensors import INT16_MAX, INT16_MIN, _hold_indices, _odr
from numpy.typing import NDArray

import inclino

from .fmu_build import MAX_SAMPLES_PER_STEP, c_double, compile_binary, pack, render, write_unpacked
from .fmu_controller import convention_text

MODEL_IDENTIFIER = "inclino_plant"
PARTS = ("accel", "gyro", "mmc", "bm")
TRUTH_COLUMNS = ("accel_x_g", "accel_y_g", "accel_z_g", "omega_x_dps", "omega_y_dps",
                 "omega_z_dps", "field_x_ut", "field_y_ut", "field_z_ut", "azimuth_deg",
                 "tilt_deg")


@dataclass
class Chain:
    """One sensor's measurement chain (models/plant/sensors.py ``_chain``, ``_quantise``)."""

    part: str
    truth_col: int  # first of its three truth columns
    truth_div: float  # truth / this before the chain (MMC: uT -> G)
    misalignment: list[list[float]]
    gain: list[list[float]]
    bias: list[float]
    rw_step: float  # bias random walk per conversion: rts * sqrt(dt)
    sigma: float
    lsb: float
    zero: int
    lo: int
    hi: int
    hold: bool  # output data rate below the sample rate
    ratio: float  # odr / fs
    steps: NDArray[np.float64]  # (m, 3) standard normals of the walk
    noise: NDArray[np.float64]  # (m, 3) standard normals of the noise
    c_params: list[dict[str, Any]] = field(default_factory=list)  # (vr, C literal, name)

    def params(self) -> list[tuple[str, float, str]]:
        out: list[tuple[str, float, str]] = []
        for i in range(3):
            for j in range(3):
                out.append((f"misalignment_{i}{j}", self.misalignment[i][j], "v' = M v"))
        for i in range(3):
            for j in range(3):
                out.append((f"gain_{i}{j}", self.gain[i][j], "gain (scale errors) or soft iron"))
        for i, a in enumerate("xyz"):
            out.append((f"bias_{a}", self.bias[i], "bias, in the truth's unit"))
        out += [
            ("bias_rw_step", self.rw_step, "random-walk step per conversion, rts * sqrt(dt)"),
            ("noise_sigma", self.sigma, "white noise sigma per conversion"),
            ("counts_per_unit", self.lsb, "quantisation: counts per unit"),
        ]
        return out


@dataclass
class PlantData:
    scenario: str
    seed: int
    n: int
    sample_period_s: float
    guid: str = ""
    chains: list[Chain] = field(default_factory=list)
    truth: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 11)))
    variables: list[dict[str, Any]] = field(default_factory=list)
    period_vr: int = 0
    azimuth_convention: str = "device"


def sensor_draws(seed: int, m: dict[str, int]) -> dict[str, tuple[NDArray[np.float64],
                                                                   NDArray[np.float64]]]:
    """The standard normals each chain draws, seeded as run_plant seeds it.

    run_plant: one SeedSequence per run spawned into ``_STREAMS`` children;
    simulate_imu spawns its generator into (accel, gyro); each ``_chain`` spawns
    its generator into (walk, noise) and draws (m, 3) from each.
    """
    children = np.random.SeedSequence(seed).spawn(len(_STREAMS))
    rngs = {k: np.random.Generator(np.random.PCG64(c))
            for k, c in zip(_STREAMS, children, strict=True)}
    accel_rng, gyro_rng = rngs["imu"].spawn(2)
    gens = {"accel": accel_rng, "gyro": gyro_rng, "mmc": rngs["mmc"], "bm": rngs["bm"]}
    out = {}
    for part in PARTS:
        rw_rng, noise_rng = gens[part].spawn(2)
        out[part] = (rw_rng.standard_normal((m[part], 3)), noise_rng.standard_normal((m[part], 3)))
    return out


def plant_data(design: Design, scenario: Scenario, seed: int | None = None) -> PlantData:
    """Truth, draws and sensor parameters of one run of ``scenario``."""
    run: PlantRun = run_plant(scenario, design, seed)
    tr = run.trace
    fs = tr.sample_rate_hz
    n = tr.n
    imu, mmc, bm = run.imu_errors, run.mmc_errors, run.bm_errors
    spec = {
        "accel": (0, 1.0, _odr(imu.odr_hz, design), imu.accel_misalignment,
                  np.diag(1.0 + np.asarray(imu.accel_scale_error)), imu.accel_bias_g,
                  imu.accel_bias_rw_g_rts,
                  imu.accel_noise_g_rthz * math.sqrt(_odr(imu.odr_hz, design) / 2.0),
                  design.accel.lsb_per_g, 0, INT16_MIN, INT16_MAX),
        "gyro": (3, 1.0, _odr(imu.odr_hz, design), imu.gyro_misalignment,
                 np.diag(1.0 + np.asarray(imu.gyro_scale_error)), imu.gyro_bias_dps,
                 imu.gyro_bias_rw_dps_rts,
                 imu.gyro_noise_dps_rthz * math.sqrt(_odr(imu.odr_hz, design) / 2.0),
                 design.gyro.lsb_per_dps, 0, INT16_MIN, INT16_MAX),
        "mmc": (6, 100.0, _odr(mmc.odr_hz, design), mmc.misalignment,
                np.asarray(mmc.soft_iron), mmc.hard_iron_g, 0.0, mmc.noise_g_rms,
                design.mmc5633.counts_per_gauss, design.mmc5633.zero_field_count, 0,
                design.mmc5633.max_count),
        "bm": (6, 1.0, _odr(bm.odr_hz, design), bm.misalignment, np.asarray(bm.soft_iron),
               bm.hard_iron_ut, 0.0, bm.noise_ut_rms, design.bm1422.lsb_per_ut, 0,
               -design.bm1422.max_count, design.bm1422.max_count),
    }
    holds = {p: _hold_indices(n, fs, s[2]) for p, s in spec.items()}
    draws = sensor_draws(run.seed, {p: int(h[0].size) for p, h in holds.items()})
    conv = design.output.azimuth_convention
    d = PlantData(scenario.name, run.seed, n, 1.0 / fs, azimuth_convention=conv)
    for part, (col, div, odr, mis, gain, bias, rw, sigma, lsb, zero, lo, hi) in spec.items():
        dt = holds[part][2]
        d.chains.append(Chain(
            part, col, div, [list(map(float, r)) for r in mis],
            [list(map(float, r)) for r in np.asarray(gain)], [float(b) for b in bias],
            float(rw * math.sqrt(dt)), float(sigma), float(lsb), int(zero), int(lo), int(hi),
            odr < fs, float(odr / fs), draws[part][0], draws[part][1],
        ))
    # the truth azimuth in the controller's convention (as inclino simulate writes it)
    d.truth = np.column_stack([tr.accel_true_g, tr.omega_b_dps, run.field_body_ut,
                               compass_to_convention(tr.azimuth_deg, conv), tr.tilt_deg])
    _variables(d)
    key = repr((d.scenario, d.seed, d.n, [v["name"] for v in d.variables]))
    d.guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "inclino-plant:" + key)) + "}"
    return d


def _variables(d: PlantData) -> None:
    vr_int = 0
    vr_real = 0
    vs = d.variables
    for part in PARTS:
        for a in "xyz":
            vs.append({"name": f"raw.{part}_{a}", "vr": vr_int, "type": "Integer",
                       "causality": "output", "variability": "discrete", "start": "0",
                       "description": f"{part} {a} raw counts as the part delivers them"})
            vr_int += 1
    truth_text = {
        "truth.azimuth_deg": "truth azimuth of the motion profile, "
        + convention_text(d.azimuth_convention) + ", as the controller's azimuth outputs",
        "truth.tilt_deg": "truth tilt of the motion profile (0 flat .. 180 upside down)",
    }
    for name, text in truth_text.items():
        vs.append({"name": name, "vr": vr_real, "type": "Real", "causality": "output",
                   "variability": "discrete", "start": "0.0", "unit": "deg",
                   "description": text, "depends": []})
        vr_real += 1
    for ch in d.chains:
        for name, value, text in ch.params():
            vs.append({"name": f"{ch.part}.{name}", "vr": vr_real, "type": "Real",
                       "causality": "parameter", "variability": "fixed",
                       "start": repr(float(value)), "description": text})
            ch.c_params.append({"vr": vr_real, "value": c_double(value), "name": name})
            vr_real += 1
    vs.append({"name": "sample_period_s", "vr": vr_real, "type": "Real", "causality": "local",
               "variability": "constant", "start": repr(d.sample_period_s), "unit": "s",
               "description": "one sample: a step of n sample periods runs n samples; a step "
               "that is not a multiple of it is refused"})
    d.period_vr = vr_real
    for k, v in enumerate(vs, start=1):
        v["index"] = k
    # raw count j of a sensor at sample 0 (Initialization Mode): the chain of
    # models/plant/sensors.py, v_j = sum_k G_jk (M x)_k + bias_j + walk_j + noise_j,
    # times counts_per_unit, reads all of M, row j of G, bias_j, the walk step,
    # sigma and counts_per_unit of its own sensor
    index = {v["name"]: v["index"] for v in vs}
    for ch in d.chains:
        for j, a in enumerate("xyz"):
            deps = [f"misalignment_{r}{c}" for r in range(3) for c in range(3)]
            deps += [f"gain_{j}{c}" for c in range(3)]
            deps += [f"bias_{a}", "bias_rw_step", "noise_sigma", "counts_per_unit"]
            raw = next(v for v in vs if v["name"] == f"raw.{ch.part}_{a}")
            raw["depends"] = sorted(index[f"{ch.part}.{n}"] for n in deps)


def _csv(arr: NDArray[np.float64], header: list[str]) -> bytes:
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for row in arr:
        buf.write(",".join(repr(float(x)) for x in row) + "\n")
    return buf.getvalue().encode("ascii")


def resources(d: PlantData) -> dict[str, bytes]:
    res = {"truth.csv": _csv(d.truth, list(TRUTH_COLUMNS))}
    for ch in d.chains:
        hdr = [f"step_{a}" for a in "xyz"] + [f"noise_{a}" for a in "xyz"]
        res[f"draws_{ch.part}.csv"] = _csv(np.column_stack([ch.steps, ch.noise]), hdr)
    return res


def fmu_name(scenario: str, seed: int, default_seed: int) -> str:
    return f"plant_{scenario}" + ("" if seed == default_seed else f"_seed{seed}")


def build_plant(design: Design, scenario: Scenario, out_dir: Path, seed: int | None = None,
                compile_it: bool = True) -> Path:
    """``out_dir/plant_<scenario>.fmu`` (``_seed<N>`` when the seed is not the scenario's)."""
    d = plant_data(design, scenario, seed)
    name = fmu_name(scenario.name, d.seed, scenario.seed)
    data = {"d": d, "model_identifier": MODEL_IDENTIFIER, "version": inclino.__version__,
            "max_samples_per_step": MAX_SAMPLES_PER_STEP,
            "stop_time": repr((d.n - 1) * d.sample_period_s)}
    unpacked = out_dir / name
    write_unpacked(
        unpacked,
        render("plant_md.xml.j2", data),
        {"inclino_fmu_plant.c": render("plant.c.j2", data)},
        resources=resources(d),
    )
    if compile_it:
        compile_binary(unpacked, out_dir / f"cmake-{name}")
    return pack(unpacked, out_dir / f"{name}.fmu")
