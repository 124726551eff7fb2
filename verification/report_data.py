"""The design report's data: every number it shows, computed here from live sources.

Sources, never hand-written numbers:

* the design (models/design.toml) and the device's signal flow (models/system.py);
* the model blocks (models/catalog.py): their CasADi expressions and equation numbers;
* the filter's python-control design (models/filter_lti.py);
* the plant and the calibration blocks/fits (models/pipeline.py, models/fits.py) on
  the ``calibration_turn`` scenario (and ``set_tilts`` for the six faces);
* the device's tests (verification/accuracy.py) and the peer filters
  (verification/peers.py);
* generated/manifest.json (formats, ranges, error bounds), the AVR sizes and cycles
  (verification/code_cost.py), ``inclino verify --json`` rows and ``inclino tune
  --json`` results (files, validated by :func:`load_verify_json`, :func:`load_tune_json`).
"""

from __future__ import annotations

import json
import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import control
import numpy as np
from inclino.models import fits
from inclino.models.catalog import all_blocks, block_sources
from inclino.models.complementary import CfCoefficients, design_coefficients
from inclino.models.design import Design
from inclino.models.filter_lti import (
    BodeData,
    bode_data,
    discrete_paths,
    heading_noise,
    mag_azimuth_noise_deg,
    minus3db_hz,
)
from inclino.models.pipeline import FloatRun, run_float_model
from inclino.models.plant.scenario import PlantRun, load_scenario, run_plant
from inclino.models.plant.sensors import IIM42652_GYRO_NOISE_DPS_RTHZ, MMC5633_NOISE_G_RMS
from inclino.models.system import FreeParameter, raw_sources, system
from numpy.typing import NDArray

import inclino
from inclino.paths import repo_relative

FloatArray = NDArray[np.float64]


class ReportError(ValueError):
    """The report cannot be made: a bad input file (named, with the key) or a missing tool."""


# --- provenance -------------------------------------------------------------------------


def git_revision() -> str:
    """The repository's commit (with '+ local changes' when the tree is dirty), or why not."""
    try:
        rev = subprocess.run(["git", "-C", str(inclino.REPO_ROOT), "rev-parse", "--short=12",
                              "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(inclino.REPO_ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return rev + (" + local changes" if dirty else "")


# --- the device and its data flow ---------------------------------------------------------


@dataclass(frozen=True)
class Node:
    name: str
    label: str
    kind: str  # "sensor" | "fit" | "calibration" | "batch" | "update" | "sample" | "alternative"
    depth: int


@dataclass(frozen=True)
class Edge:
    src: str
    dst: str
    kind: str  # "signal" | "parameter"


@dataclass
class SystemGraph:
    nodes: list[Node]
    edges: list[Edge]


SENSOR_LABELS = {
    "accel": "IIM-42652 accel",
    "gyro": "IIM-42652 gyro",
    "mmc": "MMC5633",
    "bm": "BM1422",
}


def system_graph(design: Design) -> SystemGraph:
    """The instances of models/system.py, their sensor sources and host fits, as a graph.

    Raw channels are grouped by sensor; a free parameter set by a host-side fit
    (models/fits.py) becomes a fit node fed by its sensor; depth is the longest path
    from a sensor (the diagram's column).
    """
    from inclino.verification.float_baseline import update_instances

    insts = system(design)
    update = set(update_instances(design))
    depth: dict[str, int] = {}
    nodes: list[Node] = []
    edges: set[Edge] = set()
    for part, label in SENSOR_LABELS.items():
        depth[part] = 0
        nodes.append(Node(part, label, "sensor", 0))
    consumers: dict[str, int] = {}
    for inst in insts:
        for ref in [*inst.inputs.values(),
                    *(p for p in inst.parameters.values() if isinstance(p, str))]:
            up = ref.split(".", 1)[0]
            consumers[up] = consumers.get(up, 0) + 1

    def source_of(ref: str) -> str:
        up, sig = ref.split(".", 1)
        return sig.split("_", 1)[0] if up == "raw" else up

    for inst in insts:
        ups: list[tuple[str, str]] = [(source_of(r), "signal") for r in inst.inputs.values()]
        for p in inst.parameters.values():
            if isinstance(p, str):
                ups.append((source_of(p), "parameter"))
            elif isinstance(p, FreeParameter) and p.fit:
                fit_node = f"fit:{p.fit}"
                if fit_node not in depth:
                    sensor = p.fit.split(".", 1)[1]
                    depth[fit_node] = 1
                    nodes.append(Node(fit_node, f"host fit\n{p.fit}", "fit", 1))
                    edges.add(Edge(sensor, fit_node, "signal"))
                ups.append((fit_node, "parameter"))
        d = 1 + max(depth[u] for u, _ in ups)
        depth[inst.name] = d
        if inst.phase in ("still", "cal_turn"):
            kind = "calibration"
        elif inst.phase == "batch":
            kind = "batch"
        elif inst.name in update:
            kind = "update"
        elif not consumers.get(inst.name) and not any(
                o.endswith("_deg") for o in inst.block.outputs):
            kind = "alternative"  # calibrated values nothing reads: the other method's
        else:
            kind = "sample"
        nodes.append(Node(inst.name, inst.name, kind, d))
        for u, k in ups:
            edges.add(Edge(u, inst.name, k))
    return SystemGraph(nodes, sorted(edges, key=lambda e: (e.src, e.dst, e.kind)))


def device_facts(design: Design) -> list[tuple[str, str]]:
    """What the design file sets, as (label, value) rows."""
    d = design
    c = design_coefficients(d)
    return [
        ("design file", f"{repo_relative(d.source)} (sha256 {d.sha256[:16]}...)"),
        ("sample rate", f"{d.sampling.sample_rate_hz:g} Hz (dt = {d.sampling.dt_s:g} s)"),
        ("calibration batch", f"{d.sampling.calibration_samples} samples"),
        ("accelerometer", f"IIM-42652 +-{d.accel.full_scale_g} g, {d.accel.lsb_per_g:g} LSB/g"),
        ("gyroscope", f"IIM-42652 +-{d.gyro.full_scale_dps:g} dps, "
                      f"{d.gyro.lsb_per_dps:g} LSB/dps"),
        ("magnetometer MMC", f"MMC5633 {d.mmc5633.resolution_bits}-bit, "
                             f"{d.mmc5633.counts_per_gauss:g} counts/G, zero field "
                             f"{d.mmc5633.zero_field_count}"),
        ("magnetometer BM", f"BM1422 {d.bm1422.resolution_bits}-bit, "
                            f"{d.bm1422.lsb_per_ut:g} LSB/uT"),
        ("complementary filter", f"crossover {d.filter.crossover_hz:g} Hz "
                                 f"(tau = {d.filter.tau_s:.4g} s), {d.filter.discretisation}; "
                                 f"b0 = {c.b0:.6g}, b1 = {c.b1:.6g}, g0 = {c.g0:.6g} s, "
                                 f"g1 = {c.g1:.6g} s"),
        ("calibration methods", f"magnetometers: {d.calibration.magnetometer}; "
                                f"accelerometer: {d.calibration.accelerometer}"),
        ("azimuth convention", d.output.azimuth_convention),
        ("Earth field (simulation)", f"{d.earth_field.total_ut:g} uT, dip "
                                     f"{d.earth_field.inclination_deg:g} deg"),
    ]


# --- blocks -------------------------------------------------------------------------------


@dataclass(frozen=True)
class SignalDoc:
    name: str
    unit: str
    role: str  # "input" | "parameter" | "state" | "output"


@dataclass(frozen=True)
class Expression:
    output: str
    shared: tuple[str, ...]  # "@1 = ..." lines (CasADi's shared subexpressions)
    value: str


@dataclass(frozen=True)
class BlockDoc:
    name: str
    equations: tuple[str, ...]
    summary: str
    source: str
    runs: str
    signals: tuple[SignalDoc, ...]
    expressions: tuple[Expression, ...]
    instances: tuple[str, ...]


def _split_top(text: str) -> list[str]:
    """Split CasADi's ``@1=a, @2=b, expr`` at the commas outside parentheses."""
    parts, depth, cur = [], 0, []
    i = 0
    while i < len(text):
        ch = text[i]
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        if depth == 0 and text.startswith(", ", i):
            parts.append("".join(cur))
            cur = []
            i += 2
            continue
        cur.append(ch)
        i += 1
    parts.append("".join(cur))
    return parts


#: significant digits of the constants in the printed expressions (CasADi prints 6)
EXPRESSION_DIGITS = 10
CASADI_DEFAULT_DIGITS = 6


def expression_of(output: str, expr: ca.SX) -> Expression:
    """The CasADi expression of one output, its shared subexpressions on their own lines."""
    ca.SX.set_precision(EXPRESSION_DIGITS)
    try:
        text = str(expr)
    finally:
        ca.SX.set_precision(CASADI_DEFAULT_DIGITS)
    parts = _split_top(text)
    shared = tuple(p.replace("=", " = ", 1) for p in parts[:-1])
    return Expression(output, shared, parts[-1])


def block_docs(design: Design) -> list[BlockDoc]:
    """Every block of models/catalog.py with its equation numbers and expressions."""
    sources = block_sources(design)
    users: dict[str, list[str]] = {}
    for inst in system(design):
        users.setdefault(inst.block.name, []).append(inst.name)
    out = []
    for b in all_blocks(design):
        f = b.function
        syms = f.sx_in()
        values = f.call(syms)
        state_in = set(b.states.values())
        sigs = []
        for n in b.inputs:
            role = ("parameter" if n in b.parameters else "state" if n in state_in else "input")
            sigs.append(SignalDoc(n, b.units[n], role))
        sigs += [SignalDoc(n, b.units[n], "output") for n in b.outputs]
        exprs = tuple(expression_of(n, v) for n, v in zip(b.outputs, values, strict=True))
        out.append(BlockDoc(b.name, b.equations, b.summary, sources[b.name], b.runs,
                            tuple(sigs), exprs, tuple(users.get(b.name, ()))))
    return out


# --- the filter ------------------------------------------------------------------------


@dataclass
class StepResponse:
    time_s: FloatArray
    lowpass: FloatArray  # discrete path from the magnetometer angle
    highpass: FloatArray  # discrete path from the gyro angle
    total: FloatArray


@dataclass
class FilterDoc:
    coefficients: CfCoefficients
    minus3db_hz: float
    bode_discrete: BodeData
    bode_continuous: BodeData
    step: StepResponse
    noise_total_deg: float
    noise_gyro_deg: float
    noise_mag_deg: float
    mag_noise_per_sample_deg: float


def filter_doc(design: Design) -> FilterDoc:
    """Bode (continuous and as implemented), step responses and white-noise heading error."""
    fc, dt, method = design.filter.crossover_hz, design.sampling.dt_s, design.filter.discretisation
    c = design_coefficients(design)
    from_mag, from_rate = discrete_paths(fc, dt, method)
    z = control.tf([1.0, 0.0], [1.0], dt)
    from_angle = control.minreal(from_rate * (z - 1) / (z * dt), verbose=False)
    n = round(5.0 / (2.0 * math.pi * fc) / dt)  # five time constants
    t = np.arange(n) * dt
    lo = np.asarray(control.step_response(from_mag, t).outputs, dtype=float).ravel()
    hi = np.asarray(control.step_response(from_angle, t).outputs, dtype=float).ravel()
    mag_deg = mag_azimuth_noise_deg(MMC5633_NOISE_G_RMS, design.earth_field.horizontal_ut / 100.0)
    noise = heading_noise(fc, dt, method, IIM42652_GYRO_NOISE_DPS_RTHZ, mag_deg)
    return FilterDoc(
        c, minus3db_hz(from_mag), bode_data(fc, dt_s=dt, method=method),
        bode_data(fc, freq_hz=bode_data(fc, dt_s=dt, method=method).freq_hz),
        StepResponse(t, lo, hi, lo + hi), noise.total_deg, noise.from_gyro_deg,
        noise.from_mag_deg, mag_deg,
    )


# --- tuning data (inclino tune --json) ---------------------------------------------------

TUNE_LISTS = ("crossovers_hz", "analytic_rms_deg", "simulated_rms_deg")
TUNE_NUMBERS = ("analytic_optimum_hz", "analytic_optimum_rms_deg", "simulated_optimum_hz",
                "simulated_optimum_rms_deg", "casadi_optimum_hz", "casadi_optimum_rms_deg",
                "chosen_hz")
TUNE_KEYS = (*TUNE_LISTS, *TUNE_NUMBERS, "scenarios", "seeds", "disturbance")


@dataclass
class TuneData:
    source: str
    crossovers_hz: FloatArray
    analytic_rms_deg: FloatArray
    simulated_rms_deg: FloatArray
    numbers: dict[str, float]
    scenarios: list[str]
    seeds: list[Any]
    disturbance: dict[str, Any]


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def load_tune_json(path: Path) -> TuneData:
    """Read and check ``inclino tune --json`` output; a bad file names the key at fault."""
    where = str(path)
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ReportError(f"{where}: cannot read the tuning data: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ReportError(f"{where}: line {exc.lineno}: not JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise ReportError(f"{where}: expected a JSON object with keys {', '.join(TUNE_KEYS)}")
    missing = [k for k in TUNE_KEYS if k not in data]
    if missing:
        raise ReportError(f"{where}: tuning data lacks key(s) {', '.join(missing)} "
                          "(written by `inclino tune --json FILE`)")
    lists: dict[str, FloatArray] = {}
    for k in TUNE_LISTS:
        v = data[k]
        if not isinstance(v, list) or not v or not all(_finite(x) for x in v):
            raise ReportError(f"{where}: key {k!r}: expected a non-empty list of finite numbers")
        lists[k] = np.asarray(v, dtype=float)
    n = lists["crossovers_hz"].size
    for k in TUNE_LISTS[1:]:
        if lists[k].size != n:
            raise ReportError(f"{where}: key {k!r}: {lists[k].size} values, but crossovers_hz "
                              f"has {n}")
    if np.any(lists["crossovers_hz"] <= 0):
        raise ReportError(f"{where}: key 'crossovers_hz': every crossover must be > 0 Hz")
    nums: dict[str, float] = {}
    for k in TUNE_NUMBERS:
        if not _finite(data[k]):
            raise ReportError(f"{where}: key {k!r}: expected a finite number, got {data[k]!r}")
        nums[k] = float(data[k])
    if not isinstance(data["scenarios"], list) or not data["scenarios"]:
        raise ReportError(f"{where}: key 'scenarios': expected a non-empty list of names")
    if not isinstance(data["seeds"], list | int):
        raise ReportError(f"{where}: key 'seeds': expected a list of seeds or a count")
    if not isinstance(data["disturbance"], dict):
        raise ReportError(f"{where}: key 'disturbance': expected an object")
    seeds = data["seeds"] if isinstance(data["seeds"], list) else [data["seeds"]]
    return TuneData(repo_relative(path), lists["crossovers_hz"], lists["analytic_rms_deg"],
                    lists["simulated_rms_deg"], nums, [str(s) for s in data["scenarios"]],
                    seeds, dict(data["disturbance"]))


# --- calibration -----------------------------------------------------------------------


@dataclass
class MagCalDoc:
    part: str  # "mmc" | "bm"
    label: str
    method: str  # the design's (design.toml [calibration] magnetometer)
    raw_turn: FloatArray  # (N, 2) raw x, y over the calibration turn [counts]
    raw_check: FloatArray  # (N, 2) raw x, y over the check turn
    cal_check: FloatArray  # (N, 2) calibrated x, y over the check turn (the design's method)
    per_axis_offset: FloatArray  # (3,) (1.11)
    per_axis_scale: FloatArray  # (3,) (1.19)..(1.22)
    ellipse_centre: FloatArray  # (3,) c
    ellipse_matrix: FloatArray  # (3, 3) W
    truth_offset_xy: FloatArray  # (2,) the plant's hard iron in counts (+ zero field)
    radius_mean: float
    radius_rel_std: float  # std / mean of |cal| over the check turn
    centre_residual: FloatArray  # (2,) (max + min) / 2 of the calibrated x, y, check turn
    raw_radius_ratio: float  # max / min |raw - centre| (the ellipse's axis ratio)


@dataclass
class ImuCalDoc:
    accel_offset_cnt: FloatArray  # (3,) one position (1.4)
    accel_expected_cnt: FloatArray  # (3,) from the plant's errors
    gyro_offset_cnt: FloatArray  # (3,) (1.8)
    gyro_expected_cnt: FloatArray
    six_offset_cnt: FloatArray | None  # (3,) six-position fit (set_tilts faces)
    six_scale: FloatArray | None
    six_expected_offset_cnt: FloatArray | None
    six_expected_scale: FloatArray | None
    six_scenario: str


@dataclass
class CalibrationDoc:
    scenario: str
    samples: int
    mags: list[MagCalDoc]
    imu: ImuCalDoc


def _xy(frun: FloatRun, part: str, idx: NDArray[np.int64]) -> FloatArray:
    s = frun.signals
    return np.column_stack([s[f"{part}_cal_x_cnt"][idx], s[f"{part}_cal_y_cnt"][idx]])


def calibration_doc(design: Design, scenario: str = "calibration_turn",
                    six_scenario: str = "set_tilts") -> CalibrationDoc:
    """The device's calibrations on the plant, beside what the plant's errors imply."""
    plant = run_plant(load_scenario(scenario), design)
    frun = run_float_model(design, plant)
    phase = plant.trace.phase
    turn = np.flatnonzero(phase == "cal_turn")
    check = np.flatnonzero(phase == "check_turn")
    if turn.size == 0 or check.size == 0:
        raise ReportError(f"scenario {scenario}: needs 'cal_turn' and 'check_turn' segments")
    mags = []
    for part, raw, mc in (("mmc", plant.mmc_raw, frun.calibration.mmc),
                          ("bm", plant.bm_raw, frun.calibration.bm)):
        ell = fits.ellipse(raw, phase)
        centre = np.array([ell[f"c_{a}_cnt"] for a in "xyz"])
        w = np.array([[ell[f"w_{i}{j}"] for j in range(3)] for i in range(3)])
        if part == "mmc":
            truth = (np.asarray(plant.mmc_errors.hard_iron_g[:2]) * design.mmc5633.counts_per_gauss
                     + design.mmc5633.zero_field_count)
            label = "MMC5633"
        else:
            truth = np.asarray(plant.bm_errors.hard_iron_ut[:2]) * design.bm1422.lsb_per_ut
            label = "BM1422"
        cal = _xy(frun, part, check)
        r = np.hypot(cal[:, 0], cal[:, 1])
        rawc = raw[check, :2].astype(float) - centre[:2]
        rr = np.hypot(rawc[:, 0], rawc[:, 1])
        mags.append(MagCalDoc(
            part, label, design.calibration.magnetometer, raw[turn, :2].astype(float),
            raw[check, :2].astype(float), cal, mc.offset_cnt, mc.scale, centre, w, truth,
            float(r.mean()), float(r.std() / r.mean()),
            (cal.max(axis=0) + cal.min(axis=0)) / 2.0,
            float(rr.max() / rr.min()),
        ))
    imu = imu_calibration(design, plant, frun, six_scenario)
    return CalibrationDoc(scenario, plant.trace.n, mags, imu)


def imu_calibration(design: Design, plant: PlantRun, frun: FloatRun, six_scenario: str
                    ) -> ImuCalDoc:
    """Accel/gyro offsets (1.4)(1.8) at rest, flat, and the six-position fit, with the
    values the plant's own error parameters imply (constant parts; noise and the bias
    random walk make the difference)."""
    e = plant.imu_errors
    lsb_g, lsb_dps = design.accel.lsb_per_g, design.gyro.lsb_per_dps
    scale = 1.0 + np.asarray(e.accel_scale_error)
    mis = np.asarray(e.accel_misalignment)
    g_axis = "xyz".index(design.accel.gravity_axis)
    up = np.zeros(3)
    up[g_axis] = 1.0
    # flat at rest: reading = (1 + e) * (M @ up) + bias [g]; (1.4) removes 1 g on the axis
    acc_exp = (scale * (mis @ up) + np.asarray(e.accel_bias_g)) * lsb_g - up * lsb_g
    gyr_exp = np.asarray(e.gyro_bias_dps) * lsb_dps * (1.0 + np.asarray(e.gyro_scale_error))
    six_plant = run_plant(load_scenario(six_scenario), design)
    six_off = six_sc = six_eo = six_es = None
    if fits.has_faces(six_plant.trace.phase):
        p = fits.six_position(design, six_plant.accel_raw, six_plant.trace.phase)
        six_off = np.array([p[f"offset_{a}_cnt"] for a in "xyz"])
        six_sc = np.array([p[f"scale_{a}"] for a in "xyz"])
        e6 = six_plant.imu_errors
        # face up/down: (1 + e_i) M_ii (+-1 g) + b_i: the mean is b_i,
        # the half span (1 + e_i) M_ii
        six_eo = np.asarray(e6.accel_bias_g) * lsb_g
        six_es = 1.0 / ((1.0 + np.asarray(e6.accel_scale_error))
                        * np.diag(np.asarray(e6.accel_misalignment)))
    return ImuCalDoc(frun.calibration.accel_offset_cnt, acc_exp, frun.calibration.gyro_offset_cnt,
                     gyr_exp, six_off, six_sc, six_eo, six_es, six_scenario)


# --- fixed point (manifest.json) -----------------------------------------------------------


@dataclass(frozen=True)
class SignalFormat:
    instance: str
    role: str  # input | parameter | state | output
    name: str
    unit: str
    fmt: str
    lo: float
    hi: float
    error_bound: float | None  # outputs only
    note: str  # source of an input/parameter, simulation range of an output


@dataclass
class FixedPointDoc:
    source: str
    design_matches: bool  # manifest's design hash = the design's
    design_sha256: str
    inputs_sha256: str
    rows: list[SignalFormat]
    blocks: list[dict[str, Any]]  # instance, block, equations, runs, ops, operating
    kernels: dict[str, Any]
    error_targets: dict[str, float]
    warnings: list[str]


def load_manifest(path: Path, design: Design) -> FixedPointDoc:
    """Every signal's format, range and error bound from generated/manifest.json."""
    try:
        m = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ReportError(f"{path}: cannot read the manifest: {exc.strerror or exc} "
                          "(run `inclino generate`)") from None
    except json.JSONDecodeError as exc:
        raise ReportError(f"{path}: line {exc.lineno}: not JSON: {exc.msg}") from None
    for k in ("blocks", "design_sha256", "inputs_sha256", "kernels", "error_targets"):
        if k not in m:
            raise ReportError(f"{path}: manifest lacks key {k!r} (regenerate: inclino generate)")
    rows: list[SignalFormat] = []
    blocks = []
    for i, b in enumerate(m["blocks"]):
        try:
            inst = b["instance"]
            blocks.append({k: b[k] for k in ("instance", "block", "equations", "runs", "ops",
                                             "operating")})
            for role, key in (("input", "inputs"), ("parameter", "params"), ("state", "states"),
                              ("output", "outputs")):
                for s in b[key]:
                    note = ""
                    if role in ("input", "parameter"):
                        note = str(s.get("source", ""))
                    elif role == "output" and "simulation_range" in s:
                        lo, hi = s["simulation_range"]
                        note = f"simulated {lo:.6g} .. {hi:.6g}"
                    eb = s.get("error_bound") if role == "output" else None
                    rows.append(SignalFormat(inst, role, s["name"], s["unit"], s["format"]["text"],
                                             float(s["range"][0]), float(s["range"][1]),
                                             None if eb is None else float(eb), note))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ReportError(f"{path}: blocks[{i}]: missing or bad field ({exc})") from None
    return FixedPointDoc(repo_relative(path), m["design_sha256"] == design.sha256,
                         m["design_sha256"], m["inputs_sha256"], rows, blocks, dict(m["kernels"]),
                         dict(m["error_targets"]), list(m.get("warnings", [])))


# --- verification (inclino verify --json) -------------------------------------------------

VERIFY_KEYS = ("scenario", "instance", "block", "samples", "l1_l2", "l2_l3", "max_error",
               "worst_output", "failures", "ok")


@dataclass(frozen=True)
class VerifyInstance:
    instance: str
    block: str
    scenarios: int
    samples: int
    l1_l2: str  # "yes" | "NO" | "not run"
    l2_l3: str
    worst_ratio: float  # max over scenarios of |L0 - L2| / bound
    worst_output: str
    worst_scenario: str
    bound: float | None  # the manifest's bound of that output
    ok: bool

    @property
    def worst_abs(self) -> float | None:
        return None if self.bound is None else self.worst_ratio * self.bound


@dataclass
class VerifyDoc:
    source: str
    scenarios: list[str]
    rows: int
    failing: int
    instances: list[VerifyInstance]
    failures: list[str]
    l3_run: bool
    l1_l2_agree: int = 0  # rows where L1 = L2 bit for bit
    l3_rows: int = 0  # rows with an L3 run
    l2_l3_agree: int = 0  # rows where L2 = L3 bit for bit


def load_verify_json(path: Path, fixed: FixedPointDoc | None = None) -> VerifyDoc:
    """Per instance: do the levels agree, and the largest |L0 - L2| against its bound."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ReportError(f"{path}: cannot read the verification results: "
                          f"{exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ReportError(f"{path}: line {exc.lineno}: not JSON: {exc.msg}") from None
    if not isinstance(data, list) or not data:
        raise ReportError(f"{path}: expected a non-empty list of rows (inclino verify --json)")
    for i, r in enumerate(data):
        if not isinstance(r, dict):
            raise ReportError(f"{path}: row {i}: expected an object")
        missing = [k for k in VERIFY_KEYS if k not in r]
        if missing:
            raise ReportError(f"{path}: row {i}: lacks key(s) {', '.join(missing)}")
        if not _finite(r["max_error"]) and r["max_error"] != float("inf"):
            raise ReportError(f"{path}: row {i}: key 'max_error': expected a number")
    bounds = {}
    if fixed is not None:
        bounds = {(s.instance, s.name): s.error_bound for s in fixed.rows if s.role == "output"}

    def agree(vals: list[bool | None]) -> str:
        if all(v is None for v in vals):
            return "not run"
        return "yes" if all(v is True for v in vals if v is not None) else "NO"

    insts: dict[str, list[dict[str, Any]]] = {}
    for r in data:
        insts.setdefault(r["instance"], []).append(r)
    out = []
    for name, rs in insts.items():
        worst = max(rs, key=lambda r: float(r["max_error"]))
        out.append(VerifyInstance(
            name, rs[0]["block"], len(rs), sum(int(r["samples"]) for r in rs),
            agree([r["l1_l2"] for r in rs]), agree([r["l2_l3"] for r in rs]),
            float(worst["max_error"]), worst["worst_output"], worst["scenario"],
            bounds.get((name, worst["worst_output"])), all(r["ok"] for r in rs)))
    fails = [f for r in data for f in r["failures"]]
    return VerifyDoc(repo_relative(path), sorted({r["scenario"] for r in data}), len(data),
                     sum(not r["ok"] for r in data), out, fails,
                     any(r["l2_l3"] is not None for r in data),
                     sum(r["l1_l2"] is True for r in data),
                     sum(r["l2_l3"] is not None for r in data),
                     sum(r["l2_l3"] is True for r in data))


# --- everything ---------------------------------------------------------------------------


@dataclass
class ReportData:
    design: Design
    revision: str
    quick: bool
    facts: list[tuple[str, str]]
    graph: SystemGraph
    sensors: dict[str, str]
    blocks: list[BlockDoc]
    filter: FilterDoc
    tune: TuneData | None
    tune_note: str
    calibration: CalibrationDoc
    accuracy: Any  # verification.accuracy.Report
    peers: Any  # verification.peers.PeerReport
    runs: dict[str, Any]  # test -> accuracy.ScenarioRun
    fixed: FixedPointDoc
    cost: Any  # verification.code_cost.AvrCost
    verify: VerifyDoc
    notes: list[str] = field(default_factory=list)
    # build/coverage/coverage.json (make coverage) and build/prove/prove.json
    # (make prove) when they exist, else None
    coverage: Any = None
    prove: Any = None


def raw_channel_summary(design: Design) -> dict[str, str]:
    """Sensor -> its raw channels' register types and count ranges."""
    out = {}
    for part in SENSOR_LABELS:
        s = raw_sources(design)[f"raw.{part}_x"]
        out[part] = f"raw.{part}_x/y/z: {s.ctype}, {s.lo} .. {s.hi} counts"
    return out
