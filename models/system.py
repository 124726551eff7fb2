"""The device's signal flow: which block instances run and what feeds each input.

A block (models/catalog.py) is a CasADi Function; an *instance* is one use of it in
the firmware, with its inputs wired to a raw sensor channel or to another
instance's output, and its parameters to a calibration result or to a free,
declared value. The same block can run twice with different formats (the MMC and
the BM go through the same calibration blocks), so the code generator emits one
C module per instance, named after it.

The order of :func:`system` is the data-flow order: every input refers to a raw
source or to an instance listed before it. Ranges come from here: raw sources carry
their sensor's count range, accumulator states the bound that follows from
``sampling.calibration_samples``, free parameters a declared range; design.toml's
``[ranges]`` overrides any signal ("instance.signal").
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from .blocks import Block, ModelError
from .catalog import all_blocks
from .design import Design, DesignError


@dataclass(frozen=True)
class Source:
    """A raw sensor channel: integer counts in a register of ``ctype``."""

    name: str  # "raw.accel_x"
    ctype: str  # "int16_t" | "uint16_t" | "int32_t" | "uint32_t"
    lo: int
    hi: int
    unit: str = "count"


@dataclass(frozen=True)
class FreeParameter:
    """A parameter with no producer in the system: a declared range and default.

    ``fit`` names the host-side calibration that sets it from a run
    (models/fits.py, e.g. "six_position.accel"), or is empty: a plain setting.
    """

    lo: float
    hi: float
    default: float
    fit: str = ""


@dataclass(frozen=True)
class Reported:
    """An output of the device that the accuracy report compares with the truth.

    Attributes:
        output: the block output.
        key: its short name in the report ("filter", "tilt").
        label: its line in the tables and plots.
        truth: "azimuth" (wrap-aware error, on the flat-board azimuth tests) or
            "tilt" (plain difference, on every test).
        rank: its place in the tables (ascending).
        rezero: also report the error minus its value at the first test sample
            (a gyro azimuth has no north of its own).
        original_pct: the original device's relative deviation (max %, mean %),
            taken on ``relative_test`` (docs/device.md 5).
        targets: (metric "max" | "mean", limit deg) the simulation must meet.
    """

    output: str
    key: str
    label: str
    truth: str
    rank: int = 0
    rezero: bool = False
    original_pct: tuple[float, float] | None = None
    relative_test: str = ""
    targets: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if self.truth not in ("azimuth", "tilt"):
            raise ModelError(f"reported {self.key}: truth = {self.truth!r}")
        for metric, _ in self.targets:
            if metric not in ("max", "mean"):
                raise ModelError(f"reported {self.key}: target metric {metric!r}")


@dataclass(frozen=True)
class Instance:
    """One use of a block.

    Attributes:
        name: instance name (C module ``inc_<name>``).
        block: the model block.
        inputs: signal input -> "raw.<channel>" or "<instance>.<output>".
        parameters: parameter -> "<instance>.<output>" (a calibration result) or a
            :class:`FreeParameter`.
        state_ranges: non-angle state output -> (min, max) bound of the state.
        atan2_min_radius: for each atan2 of the block, in graph order, the least
            radius |(y, x)| of its arguments under design.toml's [operating]
            conditions (the error bound of an atan2 grows as 1 / radius).
        sqrt_min: for each sqrt of the block, in graph order, the least value of the
            root under the operating conditions, or 0 (none known); with it the
            root's rounding is a relative error, which an atan2 tolerates well.
        operating: the condition each radius assumes, in words (for the manifest).
        max_steps: the most steps after ``init`` the state ranges hold for (an
            accumulator's operating condition), or None when they hold for any
            number (the manifest's ``max_steps``; ``inclino prove`` analyses such
            a block as init followed by that many steps).
        initial_state: state output -> value before the first step (default 0).
        defaults: parameter -> value used when no calibration is stored (connected
            parameters; a free parameter carries its own default).
        phase: when the instance runs: "sample" (every sample), "still" (on the
            samples of a calibration at rest, docs/device.md 4.2), "cal_turn" (on the
            samples of a calibration turn, 4.3/4.4) or "batch" (once, after the
            accumulators that feed it).
        initial_from: state output -> "instance.output" whose first value starts the
            state (the gyro azimuths and the filter start at the magnetometer's).
        error_targets: output -> a tighter error target than design.toml [codegen]
            gives its unit, where the output's error is systematic downstream (an
            offset's rounding is a bias the gyro integrates, a hard-iron centre's
            rounding turns the azimuth).
        float_names: output -> its name among the float model's signals
            (models/pipeline.py ``FloatRun.signals``, e.g. "azimuth_mmc_deg").
        calibrates: the sensor part whose raw counts the instance calibrates
            ("accel", "gyro", "mmc", "bm"), or "": the float model picks one such
            instance per part (the design's, or the device's own when a host fit
            cannot be made on a run).
        reported: the outputs the accuracy report and the design report show.
        update_output: an output of the device's per-sample update (what the
            float baseline of verification/float_baseline.py computes).
        operating_model: how the inputs of its atan2s arise under the [operating]
            conditions: "gravity" (accelerometer counts of a board orientation),
            "flat_field" (a horizontal field in the board's x-y plane) or
            "tilted_field" (both, the board tilted up to pitch_max_deg); "" none.
    """

    name: str
    block: Block
    inputs: dict[str, str]
    parameters: dict[str, str | FreeParameter] = field(default_factory=dict)
    state_ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    atan2_min_radius: tuple[float, ...] = ()
    sqrt_min: tuple[float, ...] = ()
    operating: str = ""
    max_steps: int | None = None
    initial_state: dict[str, float] = field(default_factory=dict)
    defaults: dict[str, float] = field(default_factory=dict)
    phase: str = "sample"
    initial_from: dict[str, str] = field(default_factory=dict)
    error_targets: dict[str, float] = field(default_factory=dict)
    float_names: dict[str, str] = field(default_factory=dict)
    calibrates: str = ""
    reported: tuple[Reported, ...] = ()
    update_output: bool = False
    operating_model: str = ""


def raw_sources(design: Design) -> dict[str, Source]:
    """The raw channels with their register types and count ranges."""
    src: dict[str, Source] = {}
    for a in "xyz":
        src[f"raw.accel_{a}"] = Source(f"raw.accel_{a}", "int16_t", -32768, 32767)
        src[f"raw.gyro_{a}"] = Source(f"raw.gyro_{a}", "int16_t", -32768, 32767)
        mmc_type = "uint16_t" if design.mmc5633.resolution_bits <= 16 else "uint32_t"
        src[f"raw.mmc_{a}"] = Source(f"raw.mmc_{a}", mmc_type, 0, design.mmc5633.max_count)
        bm_max = design.bm1422.max_count
        src[f"raw.bm_{a}"] = Source(f"raw.bm_{a}", "int16_t", -bm_max, bm_max)
    return src


def _xyz(prefix: str, target: str, suffix: str = "_cnt") -> dict[str, str]:
    return {f"{prefix}{a}{suffix}": target.format(a=a) for a in "xyz"}


def system(design: Design) -> list[Instance]:
    """The device's instances in data-flow order."""
    b = {blk.name: blk for blk in all_blocks(design)}
    n_max = float(design.sampling.calibration_samples)
    op = design.operating
    acc_min = op.accel_min_g * design.accel.lsb_per_g
    mmc_h = op.mmc_horizontal_min_gauss * design.mmc5633.counts_per_gauss
    bm_h = op.bm_horizontal_min_ut * design.bm1422.lsb_per_ut
    cos_pitch = math.cos(math.radians(op.pitch_max_deg))
    out: list[Instance] = []

    def accumulate(name: str, part: str) -> Instance:
        rng = {f"sum_{a}_cnt": (-32768.0 * n_max, 32767.0 * n_max) for a in "xyz"}
        rng["n"] = (0.0, n_max)
        return Instance(
            name,
            b["imu_offset_accumulate"],
            {f"{a}_cnt": f"raw.{part}_{a}" for a in "xyz"},
            state_ranges=rng,
            phase="still",
            operating=f"it runs for at most {int(n_max)} samples per batch "
            "(sampling.calibration_samples; the state ranges assume it)",
            max_steps=int(n_max),
        )

    out.append(accumulate("accel_offset_accumulate", "accel"))
    out.append(accumulate("gyro_offset_accumulate", "gyro"))
    for part, blk in (("accel", "accel_offset_finalize"), ("gyro", "gyro_offset_finalize")):
        src = f"{part}_offset_accumulate"
        ins = {f"sum_{a}_cnt": f"{src}.sum_{a}_cnt" for a in "xyz"} | {"n": f"{src}.n"}
        # a gyro offset's rounding is a rate bias the integrators accumulate: keep it
        # under 1/100 count (0.00015 dps at 500 dps full scale)
        tight = {f"{part[0]}{a}_offset_cnt": 0.01 for a in "xyz"} if part == "gyro" else {}
        out.append(Instance(f"{part}_offset_finalize", b[blk], ins, phase="batch",
                            error_targets=tight))
    out.append(
        Instance(
            "accel_offset_apply",
            b["accel_offset_apply"],
            _xyz("a", "raw.accel_{a}"),
            {f"a{a}_offset_cnt": f"accel_offset_finalize.a{a}_offset_cnt" for a in "xyz"},
        )
    )
    # offsets and per-axis scales from the six faces (host-side fit, models/fits.py)
    acal: dict[str, str | FreeParameter] = {
        f"offset_{a}_cnt": FreeParameter(-4096.0, 4096.0, 0.0, fit="six_position.accel")
        for a in "xyz"
    }
    acal |= {f"scale_{a}": FreeParameter(0.9, 1.1, 1.0, fit="six_position.accel") for a in "xyz"}
    out.append(Instance("accel_calibrate", b["accel_calibrate_apply"], _xyz("a", "raw.accel_{a}"),
                        acal))
    accel_cal = accel_calibration(design)
    out.append(
        Instance(
            "gyro_offset_apply",
            b["gyro_offset_apply"],
            _xyz("g", "raw.gyro_{a}"),
            {f"g{a}_offset_cnt": f"gyro_offset_finalize.g{a}_offset_cnt" for a in "xyz"},
            error_targets={f"g{a}_cal_cnt": 0.01 for a in "xyz"},  # integrated: a bias
        )
    )
    out.append(
        Instance("gyro_to_dps", b["gyro_to_dps"], _xyz("g", "gyro_offset_apply.g{a}_cal_cnt"),
                 error_targets={f"g{a}_dps": 1e-4 for a in "xyz"})
    )
    out.append(
        Instance(
            "attitude",
            b["attitude"],
            _xyz("a", accel_cal + ".a{a}_cal_cnt"),
            atan2_min_radius=(acc_min, acc_min, acc_min),
            operating=f"|a| >= {op.accel_min_g:g} g ({acc_min:g} counts)",
        )
    )
    mag_cal = {p: mag_calibration(design, p) for p in ("mmc", "bm")}
    for part, h_min, unit in (("mmc", mmc_h, "gauss"), ("bm", bm_h, "uT")):
        raw_c = f"raw.{part}_{{a}}"
        minmax = f"{part}_minmax"
        src = raw_sources(design)[f"raw.{part}_x"]
        init = {f"min_{a}_cnt": float(src.hi) for a in "xyz"}
        init |= {f"max_{a}_cnt": float(src.lo) for a in "xyz"}
        out.append(
            Instance(minmax, b["mag_minmax_accumulate"], _xyz("m", raw_c), initial_state=init,
                     phase="cal_turn")
        )
        mm = {f"{k}_{a}_cnt": f"{minmax}.{k}_{a}_cnt" for k in ("min", "max") for a in "xyz"}
        # the centre's rounding turns every azimuth: 1/16 count (0.02 deg at 200 counts)
        out.append(Instance(f"{part}_hard_iron", b["mag_hard_iron_finalize"], mm, phase="batch",
                            error_targets={f"offset_{a}_cnt": 1 / 16 for a in "xyz"}))
        mm_xy = {k: v for k, v in mm.items() if not k.endswith("z_cnt")}
        out.append(
            Instance(f"{part}_soft_iron", b["mag_soft_iron_finalize_xy"], mm_xy, phase="batch")
        )
        zero_hi = float(design.mmc5633.zero_field_count) if part == "mmc" else 0.0
        out.append(
            Instance(
                f"{part}_hard_iron_apply",
                b["mag_hard_iron_apply"],
                _xyz("m", raw_c),
                {f"m{a}_offset_cnt": f"{part}_hard_iron.offset_{a}_cnt" for a in "xyz"},
                defaults={f"m{a}_offset_cnt": zero_hi for a in "xyz"},
            )
        )
        params: dict[str, str | FreeParameter] = {
            f"offset_{a}_cnt": f"{part}_hard_iron.offset_{a}_cnt" for a in "xyz"
        }
        params |= {f"scale_{a}": f"{part}_soft_iron.scale_{a}" for a in "xy"}
        params["scale_z"] = FreeParameter(0.25, 4.0, 1.0)
        zero_cnt = float(design.mmc5633.zero_field_count) if part == "mmc" else 0.0
        neutral = {f"offset_{a}_cnt": zero_cnt for a in "xyz"} | {"scale_x": 1.0, "scale_y": 1.0}
        cal = Instance(
            f"{part}_calibrate",
            b["mag_calibrate_apply"],
            _xyz("m", raw_c),
            params,
            defaults=neutral,
        )
        out.append(cal)
        zero = float(design.mmc5633.zero_field_count) if part == "mmc" else 0.0
        span = 4096.0 if part == "mmc" else 2048.0
        fit = f"ellipse.{part}"
        mparams: dict[str, str | FreeParameter] = {
            f"c_{a}_cnt": FreeParameter(zero - span, zero + span, zero, fit=fit) for a in "xyz"
        }
        mparams |= {
            f"w_{i}{j}": FreeParameter(-2.0, 2.0, 1.0 if i == j else 0.0, fit=fit)
            for i in range(3)
            for j in range(3)
        }
        out.append(
            Instance(
                f"{part}_calibrate_matrix",
                b["mag_calibrate_matrix_apply"],
                _xyz("m", raw_c),
                mparams,
            )
        )
        h_def = op.mmc_horizontal_min_gauss if part == "mmc" else op.bm_horizontal_min_ut
        out.append(
            Instance(
                f"{part}_azimuth",
                b["mag_azimuth"],
                {f"m{a}_cnt": f"{mag_cal[part]}.m{a}_cal_cnt" for a in "xy"},
                atan2_min_radius=(h_min,),
                operating=f"horizontal field >= {h_def:g} {unit} ({h_min:g} counts)",
            )
        )
    out.append(
        Instance(
            "tilt_heading",
            b["tilt_heading"],
            _xyz("a", accel_cal + ".a{a}_cal_cnt") | _xyz("m", mag_cal["mmc"] + ".m{a}_cal_cnt"),
            # |(east, north)| = |A|^2 cos(pitch) H_level (models/azimuth.py)
            atan2_min_radius=(acc_min * acc_min * cos_pitch * mmc_h,),
            sqrt_min=(acc_min,),  # the root is |A|
            operating=(
                f"|a| >= {op.accel_min_g:g} g, |pitch| <= {op.pitch_max_deg:g} deg, "
                f"horizontal field >= {op.mmc_horizontal_min_gauss:g} gauss"
            ),
        )
    )
    # The start rule (one piece of data, used by every level and the firmware's
    # generated chains): the gyro azimuths and the filter start at the first MMC
    # azimuth, and the held inputs of the trapezoid and of the bilinear filter at
    # the first inputs, so the first step sees no jump from 0 (the bilinear
    # filter's transient: models/tests/test_start_rule.py).
    start = {"azimuth_deg": "mmc_azimuth.azimuth_deg"}
    holds = {"gz_hold_dps": "gyro_to_dps.gz_dps", "mag_hold_deg": "mmc_azimuth.azimuth_deg"}
    cf_states = set(b["comp_filter"].states)
    out.append(Instance("gyro_rect", b["gyro_rect"], {"gz_dps": "gyro_to_dps.gz_dps"},
                        initial_from=start))
    out.append(Instance("gyro_trap", b["gyro_trap"], {"gz_dps": "gyro_to_dps.gz_dps"},
                        initial_from=start | {"gz_hold_dps": "gyro_to_dps.gz_dps"}))
    out.append(
        Instance(
            "comp_filter",
            b["comp_filter"],
            {"gz_dps": "gyro_to_dps.gz_dps", "mag_azimuth_deg": "mmc_azimuth.azimuth_deg"},
            initial_from=start | {k: v for k, v in holds.items() if k in cf_states},
        )
    )
    out = [_with_display(i) for i in out]
    _check(out, design)
    return out


def _xyz_names(fmt_out: str, fmt_float: str) -> dict[str, str]:
    return {fmt_out.format(a=a): fmt_float.format(a=a) for a in "xyz"}


#: the float model's names, the calibrated part and the reported outputs of each
#: instance (the display metadata downstream reads: nothing there names instances)
_DISPLAY: dict[str, dict[str, object]] = {
    "accel_offset_apply": {"calibrates": "accel",
                           "float_names": _xyz_names("a{a}_cal_cnt", "accel_cal_{a}_cnt")},
    "accel_calibrate": {"calibrates": "accel",
                        "float_names": _xyz_names("a{a}_cal_cnt", "accel_cal_{a}_cnt")},
    "gyro_offset_apply": {"calibrates": "gyro",
                          "float_names": _xyz_names("g{a}_cal_cnt", "gyro_cal_{a}_cnt")},
    "gyro_to_dps": {"float_names": _xyz_names("g{a}_dps", "gyro_{a}_dps")},
    "attitude": {
        "float_names": {f"{k}_deg": f"{k}_deg" for k in ("roll", "pitch", "tilt")},
        "reported": (Reported("tilt_deg", "tilt", "tilt, accelerometer (2.7)", "tilt", rank=6,
                              original_pct=(11.0, 0.15), relative_test="set_tilts",
                              targets=(("max", 0.5),)),),
        "update_output": True,
        "operating_model": "gravity",
    },
    **{f"{p}{k}": {"calibrates": p, "float_names": _xyz_names("m{a}_cal_cnt",
                                                              f"{p}_cal_{{a}}_cnt")}
       for p in ("mmc", "bm") for k in ("_calibrate", "_calibrate_matrix")},
    "mmc_azimuth": {
        "float_names": {"azimuth_deg": "azimuth_mmc_deg"},
        "reported": (Reported("azimuth_deg", "mmc", "azimuth, MMC alone", "azimuth", rank=1,
                              original_pct=(12.0, 2.6), relative_test="set_angles"),),
        "update_output": True,
        "operating_model": "flat_field",
    },
    "bm_azimuth": {
        "float_names": {"azimuth_deg": "azimuth_bm_deg"},
        "reported": (Reported("azimuth_deg", "bm", "azimuth, BM alone", "azimuth", rank=2,
                              original_pct=(-85.0, -5.5), relative_test="set_angles"),),
        "operating_model": "flat_field",
    },
    "tilt_heading": {"float_names": {"azimuth_deg": "azimuth_tilt_comp_deg"},
                     "update_output": True, "operating_model": "tilted_field"},
    "gyro_rect": {
        "float_names": {"azimuth_deg": "azimuth_gyro_rect_deg"},
        "reported": (Reported("azimuth_deg", "gyro_rect", "azimuth, gyro rectangle (2.9)",
                              "azimuth", rank=4, rezero=True),),
        "update_output": True,
    },
    "gyro_trap": {
        "float_names": {"azimuth_deg": "azimuth_gyro_trap_deg"},
        "reported": (Reported("azimuth_deg", "gyro_trap", "azimuth, gyro trapezoid (2.10)",
                              "azimuth", rank=5, rezero=True),),
        "update_output": True,
    },
    "comp_filter": {
        "float_names": {"azimuth_deg": "azimuth_filter_deg"},
        "reported": (Reported("azimuth_deg", "filter", "azimuth, complementary filter",
                              "azimuth", rank=3, original_pct=(-11.0, -1.8),
                              relative_test="set_angles",
                              targets=(("max", 1.0), ("mean", 0.3))),),
        "update_output": True,
    },
}


def _with_display(inst: Instance) -> Instance:
    extra = _DISPLAY.get(inst.name)
    return replace(inst, **extra) if extra else inst  # type: ignore[arg-type]


def start_state(inst: Instance, first: Mapping[str, float]) -> dict[str, float]:
    """The one start rule: each state of ``inst`` before its first step.

    A state starts at the first value of the signal ``Instance.initial_from`` names
    when ``first`` ("instance.output" -> first value) has it, else at its
    ``initial_state`` (0 by default). Every level and every generated chain
    (codegen/chains.py) applies this rule.
    """
    out = {}
    for o in inst.block.states:
        src = inst.initial_from.get(o)
        out[o] = float(first[src]) if src in first else inst.initial_state.get(o, 0.0)
    return out


def instance(design: Design, name: str) -> Instance:
    """One instance of the system by name; an unknown name lists the known ones."""
    found = {i.name: i for i in system(design)}
    if name not in found:
        raise ModelError(f"unknown instance {name!r}; known: {', '.join(found)}")
    return found[name]


def accel_calibration(design: Design) -> str:
    """The instance that calibrates the accelerometer on the design's path."""
    if design.calibration.accelerometer == "six_position":
        return "accel_calibrate"
    return "accel_offset_apply"


def mag_calibration(design: Design, part: str) -> str:
    """The instance that calibrates magnetometer ``part`` ("mmc", "bm") on the design's path."""
    if design.calibration.magnetometer == "ellipse":
        return f"{part}_calibrate_matrix"
    return f"{part}_calibrate"


def _check(instances: list[Instance], design: Design) -> None:
    known: set[str] = set(raw_sources(design))
    for inst in instances:
        blk = inst.block
        for name in blk.signal_inputs:
            ref = inst.inputs.get(name)
            if ref is None:
                raise ModelError(f"instance {inst.name}: input {name} is not connected")
            if ref not in known:
                raise ModelError(f"instance {inst.name}: input {name} <- {ref}: no such signal")
        for name in blk.parameters:
            ref = inst.parameters.get(name)
            if ref is None:
                raise ModelError(f"instance {inst.name}: parameter {name} is not connected")
            if isinstance(ref, str) and ref not in known:
                raise ModelError(f"instance {inst.name}: parameter {name} <- {ref}: no such signal")
        for o in [*inst.float_names, *(r.output for r in inst.reported)]:
            if o not in blk.outputs:
                raise ModelError(f"instance {inst.name}: display metadata names {o}, "
                                 "not an output of its block")
        known |= {f"{inst.name}.{o}" for o in blk.outputs}


def signal_names(design: Design) -> list[str]:
    """Every "instance.signal" of the system (inputs, parameters and outputs)."""
    names: list[str] = []
    for inst in system(design):
        names += [f"{inst.name}.{n}" for n in inst.block.inputs]
        names += [f"{inst.name}.{n}" for n in inst.block.outputs]
    return names


def design_range(design: Design, signal: str) -> tuple[float, float] | None:
    """The design range of "instance.signal" from design.toml [ranges] (last match wins)."""
    found = None
    for pattern, lo, hi in design.ranges:
        if fnmatch.fnmatchcase(signal, pattern):
            found = (lo, hi)
    return found


def check_design_ranges(design: Design) -> None:
    """Every [ranges] pattern must match at least one signal."""
    names = signal_names(design)
    for pattern, _, _ in design.ranges:
        if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
            raise DesignError(
                f"{design.source}: ranges.{pattern}: matches no signal of the system "
                "(see `inclino blocks -v` and models/system.py)"
            )
