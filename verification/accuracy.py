"""Accuracy of the device's outputs on its own tests (SYSTEM.md 5), at L0 and L1.

For each of the original's turntable tests, simulated by a bundled scenario, the
outputs the original looked at are compared with the plant's truth over the test
segments (every segment but the calibration batches: ``still``, ``cal_turn`` and the six faces):

* L0, the float model (:func:`inclino.models.pipeline.run_float_model`);
* L1, the generated fixed-point code, run as its Python twin through the device's
  signal flow (:func:`inclino.verification.levels.run_chain`); the C is identical
  to the twin by the codegen tests.

Errors are in degrees: the wrap-aware ``measured - truth`` for azimuths, the plain
difference for the tilt. Azimuths are in the device convention (SYSTEM.md 4.7,
north = 180, clockwise; ``design.output.azimuth_convention``) on both sides.

Beside them, the original's metric (SYSTEM.md 5): the relative deviation
``(measured - set) / set * 100 %`` at each set angle, the dwell samples averaged
per set angle. Set headings are expressed in the device convention, as the
original's turntable marks were read against its own output: compass 0 (north) is
set 180, compass 180 (south) is set 0. The metric is undefined at set 0 (a division
by zero, and "large near 0 by construction"): that set angle is skipped and listed.

The report also computes what would meet the targets the code misses: a sweep of
the complementary filter's crossover and discretisation with the device's per-axis
magnetometer calibration and with the ellipse fit (models/ellipsoid.py, applied on
the device by ``mag_calibrate_matrix_apply``), and the tilt error with the
accelerometer's scale and misalignment errors switched off in the plant (what a
multi-position accelerometer calibration would remove).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np
from inclino.codegen.generate import lower_system
from inclino.codegen.ir import BlockIR
from inclino.codegen.twin import Twin
from inclino.models import calibration
from inclino.models.angles import angle_error
from inclino.models.azimuth import compass_to_convention, mag_azimuth_deg
from inclino.models.blocks import ModelError
from inclino.models.design import Design, load_design
from inclino.models.ellipsoid import fit_ellipse
from inclino.models.evaluate import evaluate_block
from inclino.models.pipeline import CAL_TURN_LABEL, FloatRun, run_float_model
from inclino.models.plant.scenario import PlantRun, load_scenario, run_plant
from inclino.models.plant.sensors import IDENTITY3, ZERO3
from inclino.models.system import instance, start_state, system
from inclino.verification.levels import ChainRun, StepFn, run_chain, to_real
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: the original's turntable tests about z (SYSTEM.md 5), as bundled scenarios
AZIMUTH_TESTS = ("slow_two_turns", "set_angles", "gyro_1p5_turns", "fast_turn")
#: the turntable stood on edge: azimuths are undefined there (the flat-board
#: compass (2.12) needs the board in the x-y plane, SYSTEM.md 4.7)
TILT_TESTS = ("tilt_edge_turn", "set_tilts")
ALL_TESTS = AZIMUTH_TESTS + TILT_TESTS

LEVELS = ("L0", "L1")


@dataclass(frozen=True)
class OutputSource:
    """Where one output is found at each level, and how the report treats it
    (from ``Instance.reported`` and ``Instance.float_names``, models/system.py)."""

    label: str
    float_signal: str  # key of FloatRun.signals
    instance: str  # chain instance (L1)
    chain_output: str
    angular: bool  # wrap-aware error (an azimuth)
    rezero: bool = False  # also the error minus its first value (no north of its own)
    original_pct: tuple[float, float] | None = None  # the original's (max %, mean %)
    relative_test: str = ""  # the set-angle test the relative deviation is taken on
    targets: tuple[tuple[str, float], ...] = ()  # (metric, limit deg)


@dataclass(frozen=True)
class Target:
    """A simulation target: ``metric`` of ``output`` at most ``limit_deg`` on ``tests``."""

    output: str
    metric: str  # "max" | "mean"
    limit_deg: float
    tests: tuple[str, ...]


def output_sources(design: Design) -> dict[str, OutputSource]:
    """The reported outputs of the system, keyed as in the report, in table order."""
    found: list[tuple[int, str, OutputSource]] = []
    for inst in system(design):
        for r in inst.reported:
            if r.output not in inst.float_names:
                raise ModelError(f"instance {inst.name}: reported output {r.output} has no "
                                 "float name (Instance.float_names)")
            found.append((r.rank, r.key, OutputSource(
                r.label, inst.float_names[r.output], inst.name, r.output, r.truth == "azimuth",
                r.rezero, r.original_pct, r.relative_test, r.targets)))
    keys = [k for _, k, _ in found]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise ModelError(f"reported output key(s) {dup} used twice (Instance.reported)")
    return {k: src for _, k, src in sorted(found, key=lambda t: t[0])}


def test_outputs(outputs: Mapping[str, OutputSource]) -> dict[str, tuple[str, ...]]:
    """Outputs reported per test: every azimuth on the flat tests, the tilts everywhere."""
    az = tuple(k for k, s in outputs.items() if s.angular)
    tilt = tuple(k for k, s in outputs.items() if not s.angular)
    return {**{t: (*az, *tilt) for t in AZIMUTH_TESTS}, **{t: tilt for t in TILT_TESTS}}


def targets_of(outputs: Mapping[str, OutputSource]) -> tuple[Target, ...]:
    """The simulation targets: an azimuth's on the azimuth tests, a tilt's on all."""
    return tuple(Target(k, metric, limit, AZIMUTH_TESTS if s.angular else ALL_TESTS)
                 for k, s in outputs.items() for metric, limit in s.targets)


#: the default design's reported outputs (models/system.py Instance.reported)
OUTPUTS: dict[str, OutputSource] = output_sources(load_design())
AZIMUTH_OUTPUTS = tuple(k for k, s in OUTPUTS.items() if s.angular)
GYRO_OUTPUTS = tuple(k for k, s in OUTPUTS.items() if s.rezero)
TEST_OUTPUTS: dict[str, tuple[str, ...]] = test_outputs(OUTPUTS)
#: the original's relative deviations (SYSTEM.md 5): output -> (max %, mean %)
ORIGINAL_RELATIVE_PCT: dict[str, tuple[float, float]] = {
    k: s.original_pct for k, s in OUTPUTS.items() if s.original_pct is not None}
#: which set-angle test each relative deviation is taken on
RELATIVE_TESTS: dict[str, str] = {k: s.relative_test for k, s in OUTPUTS.items()
                                  if s.original_pct is not None}
TARGETS = targets_of(OUTPUTS)


# --- metrics ------------------------------------------------------------------------


@dataclass(frozen=True)
class ErrorStats:
    """Max and mean absolute error over a set of samples [deg]."""

    max_deg: float
    mean_deg: float
    samples: int
    worst_index: int  # sample index into the run of the max

    def metric(self, name: str) -> float:
        return self.max_deg if name == "max" else self.mean_deg


def signed_error(measured: FloatArray, truth: FloatArray, angular: bool) -> FloatArray:
    """``measured - truth`` [deg], wrapped to -180..180 for angles on a circle."""
    if angular:
        return np.asarray(angle_error(measured, truth), dtype=float)
    return np.asarray(measured, dtype=float) - np.asarray(truth, dtype=float)


def error_stats(
    measured: FloatArray, truth: FloatArray, mask: NDArray[np.bool_], angular: bool
) -> ErrorStats:
    """Max / mean |error| over the samples of ``mask``."""
    idx = np.flatnonzero(mask)
    err = np.abs(signed_error(measured[idx], truth[idx], angular))
    if err.size == 0:
        return ErrorStats(math.nan, math.nan, 0, -1)
    k = int(np.argmax(err))
    return ErrorStats(float(err.max()), float(err.mean()), int(err.size), int(idx[k]))


@dataclass(frozen=True)
class RelativeDeviation:
    """The original's metric at each set angle of one test (SYSTEM.md 5).

    ``max_pct`` is the signed deviation of largest magnitude (the original's
    table keeps the sign: BM -85 %), ``mean_pct`` the signed mean,
    ``mean_abs_pct`` the mean magnitude.
    """

    set_deg: FloatArray  # set angles used, in the output's convention
    deviation_deg: FloatArray  # mean (measured - set) per set angle
    relative_pct: FloatArray  # deviation / set * 100
    skipped_deg: tuple[float, ...]  # set angles without a value (set 0: undefined)

    @property
    def max_pct(self) -> float:
        if self.relative_pct.size == 0:
            return math.nan
        return float(self.relative_pct[int(np.argmax(np.abs(self.relative_pct)))])

    @property
    def mean_pct(self) -> float:
        return float(self.relative_pct.mean()) if self.relative_pct.size else math.nan

    @property
    def mean_abs_pct(self) -> float:
        return float(np.abs(self.relative_pct).mean()) if self.relative_pct.size else math.nan


def dwells(set_value_deg: FloatArray, mask: NDArray[np.bool_]) -> list[NDArray[np.int64]]:
    """Sample indices of each dwell: consecutive samples in ``mask`` with one set value."""
    sv = np.asarray(set_value_deg, dtype=float)
    ok = np.asarray(mask, dtype=bool) & np.isfinite(sv)
    out: list[NDArray[np.int64]] = []
    start = None
    for k in range(sv.size + 1):
        inside = k < sv.size and ok[k] and (start is None or sv[k] == sv[start])
        if start is not None and not inside:
            out.append(np.arange(start, k, dtype=np.int64))
            start = None
        if k < sv.size and ok[k] and start is None:
            start = k
    return out


def relative_deviation(
    measured: FloatArray,
    set_value_deg: FloatArray,
    mask: NDArray[np.bool_],
    angular: bool,
) -> RelativeDeviation:
    """(measured - set) / set * 100 % per dwell, the dwell's samples averaged.

    ``set_value_deg`` is the set angle per sample, in the same convention as
    ``measured`` (NaN while moving). The difference is wrap-aware for azimuths
    (set 350, measured 0.5 is +10.5 deg, not -349.5). Set 0 gives no value.
    """
    sets: list[float] = []
    devs: list[float] = []
    skipped: list[float] = []
    for idx in dwells(set_value_deg, mask):
        s = float(set_value_deg[idx[0]])
        if s == 0.0:
            skipped.append(s)
            continue
        d = signed_error(measured[idx], np.full(idx.size, s), angular)
        sets.append(s)
        devs.append(float(d.mean()))
    set_arr, dev_arr = np.asarray(sets), np.asarray(devs)
    rel = dev_arr / set_arr * 100.0 if set_arr.size else np.zeros(0)
    return RelativeDeviation(set_arr, dev_arr, rel, tuple(skipped))


# --- running the tests --------------------------------------------------------------


@dataclass
class ScenarioRun:
    """One test's plant run and what each level made of it."""

    name: str
    plant: PlantRun
    floats: FloatRun
    chain: ChainRun | None = None
    outputs: dict[str, OutputSource] = field(default_factory=lambda: dict(OUTPUTS))

    @property
    def mask(self) -> NDArray[np.bool_]:
        return self.floats.test_mask()

    def truth(self, output: str) -> FloatArray:
        s = self.floats.signals
        return s["truth_azimuth_deg"] if self.outputs[output].angular else s["truth_tilt_deg"]

    def series(self, output: str, level: str) -> FloatArray:
        """The output over the whole run at ``level`` [deg]."""
        src = self.outputs[output]
        if level == "L0":
            return self.floats.signals[src.float_signal]
        if self.chain is None:
            raise ValueError(f"{self.name}: no fixed-point chain run for L1")
        run = self.chain.runs[src.instance]
        sig = next(s for s in run.ir.outputs if s.name == src.chain_output)
        real = to_real(sig, run.outputs[src.chain_output])
        full = np.full(self.plant.trace.n, np.nan)
        full[run.samples] = real
        return np.mod(full, 360.0) if src.angular else full

    def set_values(self, output: str, convention: str) -> FloatArray:
        """Set angles per sample in the output's convention (NaN while moving)."""
        sv = self.plant.trace.set_value_deg
        if not self.outputs[output].angular:
            return sv
        out = np.full(sv.shape, np.nan)
        ok = np.isfinite(sv)
        out[ok] = compass_to_convention(sv[ok], convention)
        return out


def twin_steps(irs: list[BlockIR]) -> Callable[[BlockIR], StepFn]:
    """L1's step per instance: the Python twin of the generated code."""
    twins = {ir.instance: Twin(ir) for ir in irs}
    return lambda ir: twins[ir.instance].step


def run_tests(
    design: Design, names: Iterable[str] = ALL_TESTS, fixed_point: bool = True
) -> dict[str, ScenarioRun]:
    """Plant, L0 and (with ``fixed_point``) L1 runs of the named tests."""
    irs = lower_system(design) if fixed_point else []
    step_for = twin_steps(irs) if fixed_point else None
    runs: dict[str, ScenarioRun] = {}
    outputs = output_sources(design)
    for name in names:
        plant = run_plant(load_scenario(name), design)
        floats = run_float_model(design, plant)
        chain = run_chain(design, irs, plant, step_for=step_for) if fixed_point else None
        runs[name] = ScenarioRun(name, plant, floats, chain, outputs)
    return runs


# --- the report ---------------------------------------------------------------------


@dataclass(frozen=True)
class OutputAccuracy:
    test: str
    output: str
    level: str
    stats: ErrorStats
    #: gyro azimuths only: the error minus its value at the test's first sample.
    #: The gyro has no north of its own (it starts from the first MMC azimuth), so
    #: this is what rectangle vs trapezoid (and the drift) change.
    rezeroed: ErrorStats | None = None


@dataclass(frozen=True)
class RelativeRow:
    output: str
    level: str
    test: str
    deviation: RelativeDeviation
    original_max_pct: float
    original_mean_pct: float


@dataclass(frozen=True)
class TargetCheck:
    target: Target
    level: str
    test: str
    value_deg: float

    @property
    def ok(self) -> bool:
        return self.value_deg <= self.target.limit_deg

    @property
    def name(self) -> str:
        t = self.target
        return f"{t.output} {t.metric} <= {t.limit_deg:g} deg"


@dataclass(frozen=True)
class FilterVariant:
    """One point of the filter study (float model, the four azimuth tests)."""

    crossover_hz: float
    discretisation: str
    mag_calibration: str  # "per-axis" (the device, (1.19)..(1.22)) | "ellipse"
    max_deg: dict[str, float]  # test -> max |error|
    mean_deg: dict[str, float]

    @property
    def worst_max_deg(self) -> float:
        return max(self.max_deg.values())

    @property
    def worst_mean_deg(self) -> float:
        return max(self.mean_deg.values())

    def meets(self, max_limit: float, mean_limit: float) -> bool:
        return self.worst_max_deg <= max_limit and self.worst_mean_deg <= mean_limit


@dataclass(frozen=True)
class TiltBudgetRow:
    """Tilt error of one test with some plant accelerometer errors switched off."""

    test: str
    variant: str
    stats: ErrorStats


@dataclass
class Report:
    design_crossover_hz: float
    design_discretisation: str
    convention: str
    tests: tuple[str, ...]
    rows: list[OutputAccuracy] = field(default_factory=list)
    relative: list[RelativeRow] = field(default_factory=list)
    targets: list[TargetCheck] = field(default_factory=list)
    filter_study: list[FilterVariant] = field(default_factory=list)
    tilt_budget: list[TiltBudgetRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    outputs: dict[str, OutputSource] = field(default_factory=lambda: dict(OUTPUTS))
    target_defs: tuple[Target, ...] = TARGETS

    @property
    def test_outputs(self) -> dict[str, tuple[str, ...]]:
        return test_outputs(self.outputs)

    def row(self, test: str, output: str, level: str) -> OutputAccuracy:
        return next(
            r for r in self.rows if (r.test, r.output, r.level) == (test, output, level)
        )

    @property
    def levels(self) -> tuple[str, ...]:
        return tuple(lv for lv in LEVELS if any(r.level == lv for r in self.rows))

    @property
    def targets_ok(self) -> bool:
        return all(c.ok for c in self.targets)


def _accuracy_rows(run: ScenarioRun, levels: tuple[str, ...]) -> list[OutputAccuracy]:
    rows = []
    mask = run.mask
    first = int(np.flatnonzero(mask)[0])
    for output in test_outputs(run.outputs)[run.name]:
        truth = run.truth(output)
        angular = run.outputs[output].angular
        for level in levels:
            meas = run.series(output, level)
            stats = error_stats(meas, truth, mask, angular)
            rez = None
            if run.outputs[output].rezero:
                err = signed_error(meas, truth, angular)
                rez_err = np.asarray(angle_error(err, np.full(err.shape, err[first])))
                rez = error_stats(rez_err, np.zeros_like(rez_err), mask, False)
            rows.append(OutputAccuracy(run.name, output, level, stats, rez))
    return rows


def _relative_rows(
    runs: Mapping[str, ScenarioRun], levels: tuple[str, ...], convention: str,
    outputs: Mapping[str, OutputSource],
) -> list[RelativeRow]:
    rows = []
    for output, src in outputs.items():
        test = src.relative_test
        if src.original_pct is None or test not in runs:
            continue
        run = runs[test]
        sv = run.set_values(output, convention)
        for level in levels:
            dev = relative_deviation(run.series(output, level), sv, run.mask, src.angular)
            omax, omean = src.original_pct
            rows.append(RelativeRow(output, level, test, dev, omax, omean))
    return rows


def ellipse_mmc_azimuth_deg(run: ScenarioRun, convention: str) -> FloatArray:
    """MMC azimuth with the 2-D ellipse fit on the cal_turn instead of (1.19)..(1.22)."""
    xy = run.plant.mmc_raw[:, :2].astype(float)
    turn = run.plant.trace.phase == CAL_TURN_LABEL
    fit = fit_ellipse(xy[turn])
    return mag_azimuth_deg(fit.apply(xy), convention)


def per_axis_mmc_azimuth_deg(run: ScenarioRun, convention: str) -> FloatArray:
    """MMC azimuth with the device's per-axis calibration (1.11), (1.19)..(1.22), whatever
    design.toml [calibration] selects (the float model follows the design's method)."""
    raw = run.plant.mmc_raw
    m = evaluate_block(calibration.mag_calibrate_apply(),
                       {f"m{a}_cnt": raw[:, i].astype(float) for i, a in enumerate("xyz")},
                       run.floats.calibration.mmc.parameters())
    return mag_azimuth_deg(np.column_stack([m["mx_cal_cnt"], m["my_cal_cnt"]]), convention)


def filter_study(
    design: Design,
    runs: Mapping[str, ScenarioRun],
    crossovers_hz: Iterable[float] = (0.01, 0.02, 0.03, 0.05, 0.1),
    discretisations: Iterable[str] = ("backward_diff", "bilinear", "zoh"),
) -> list[FilterVariant]:
    """Float-model filter errors per crossover, discretisation and MMC calibration."""
    conv = design.output.azimuth_convention
    tests = [t for t in AZIMUTH_TESTS if t in runs]
    mags = {
        t: {"per-axis": per_axis_mmc_azimuth_deg(runs[t], conv),
            "ellipse": ellipse_mmc_azimuth_deg(runs[t], conv)}
        for t in tests
    }
    fcs = sorted({*crossovers_hz, design.filter.crossover_hz})
    out = []
    for disc in discretisations:
        for fc in fcs:
            d = dataclasses.replace(
                design,
                filter=dataclasses.replace(design.filter, crossover_hz=fc, discretisation=disc),
            )
            cf = instance(d, output_sources(d)["filter"].instance)
            for cal in ("per-axis", "ellipse"):
                mx: dict[str, float] = {}
                mn: dict[str, float] = {}
                for t in tests:
                    run = runs[t]
                    gz = run.floats.signals["gyro_z_dps"]
                    mag = mags[t][cal]
                    ins = {"gz_dps": gz, "mag_azimuth_deg": mag}
                    st = start_state(cf, {cf.inputs[k]: float(v[0]) for k, v in ins.items()})
                    az = evaluate_block(cf.block, ins, {}, st)
                    s = error_stats(az["azimuth_deg"], run.truth("filter"), run.mask, True)
                    mx[t], mn[t] = s.max_deg, s.mean_deg
                out.append(FilterVariant(fc, disc, cal, mx, mn))
    return out


#: plant counterfactuals for the tilt: which accelerometer error terms are switched off
TILT_BUDGET_VARIANTS: dict[str, dict[str, object]] = {
    "default plant": {},
    "no accel scale error": {"accel_scale_error": ZERO3},
    "no accel misalignment": {"accel_misalignment": IDENTITY3},
    "neither": {"accel_scale_error": ZERO3, "accel_misalignment": IDENTITY3},
}


def tilt_budget(design: Design, tests: Iterable[str] = TILT_TESTS) -> list[TiltBudgetRow]:
    """Float-model tilt error with accelerometer error terms removed from the plant.

    The device calibrates the accelerometer at one position (flat, (1.4)): offsets
    only. A per-axis scale error and the misalignment stay in the tilt; removing
    them from the plant shows what a multi-position calibration would gain.
    """
    rows = []
    for test in tests:
        sc = load_scenario(test)
        for variant, changes in TILT_BUDGET_VARIANTS.items():
            imu = dataclasses.replace(sc.imu, **changes)  # type: ignore[arg-type]
            plant = run_plant(dataclasses.replace(sc, imu=imu), design)
            fr = run_float_model(design, plant)
            s = fr.signals
            rows.append(TiltBudgetRow(
                test, variant,
                error_stats(s["tilt_deg"], s["truth_tilt_deg"], fr.test_mask(), False),
            ))
    return rows


def accuracy_report(
    design: Design,
    runs: Mapping[str, ScenarioRun] | None = None,
    fixed_point: bool = True,
    study: bool = True,
) -> Report:
    """Errors per test and output at L0 (and L1), the original's metric, the targets.

    ``runs`` reuses earlier :func:`run_tests` results (L1 is reported when they
    carry a chain run). ``study`` adds the filter sweep and the tilt budget.
    """
    if runs is None:
        runs = run_tests(design, fixed_point=fixed_point)
    conv = design.output.azimuth_convention
    levels = ("L0", "L1") if all(r.chain is not None for r in runs.values()) else ("L0",)
    outputs = output_sources(design)
    rep = Report(design.filter.crossover_hz, design.filter.discretisation, conv, tuple(runs),
                 outputs=outputs, target_defs=targets_of(outputs))
    for run in runs.values():
        rep.rows += _accuracy_rows(run, levels)
    rep.relative = _relative_rows(runs, levels, conv, outputs)
    for tgt in rep.target_defs:
        for test in tgt.tests:
            if test not in runs:
                continue
            for level in levels:
                val = rep.row(test, tgt.output, level).stats.metric(tgt.metric)
                rep.targets.append(TargetCheck(tgt, level, test, val))
    rep.notes.append(
        f"azimuths in the {conv!r} convention (SYSTEM.md 4.7: north = 180, east = 270, "
        "clockwise); set headings converted to it (compass 0 -> set 180)"
    )
    skipped = sorted({s for r in rep.relative for s in r.deviation.skipped_deg})
    if skipped:
        rep.notes.append(
            "relative deviation: set angle(s) "
            + ", ".join(f"{s:g}" for s in skipped)
            + " deg skipped: (measured - set) / set is undefined at set 0"
        )
    if study:
        rep.filter_study = filter_study(design, runs)
        rep.tilt_budget = tilt_budget(design, [t for t in TILT_TESTS if t in runs])
    return rep


# --- text ---------------------------------------------------------------------------


def _f(x: float, nd: int = 2) -> str:
    return "-" if not math.isfinite(x) else f"{x:.{nd}f}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(header)]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(header), sep, *(line(r) for r in rows)])


def _study_lines(rep: Report) -> list[str]:
    if not rep.filter_study:
        return []
    defs = rep.target_defs
    fmax = next(t.limit_deg for t in defs if (t.output, t.metric) == ("filter", "max"))
    fmean = next(t.limit_deg for t in defs if (t.output, t.metric) == ("filter", "mean"))
    lines = ["", f"Filter study (float model; worst of {', '.join(AZIMUTH_TESTS)}; "
             f"targets max <= {fmax:g}, mean <= {fmean:g} deg):"]
    rows = []
    for v in rep.filter_study:
        rows.append([
            f"{v.crossover_hz:g}", v.discretisation, v.mag_calibration,
            _f(v.worst_max_deg), max(v.max_deg, key=v.max_deg.__getitem__),
            _f(v.worst_mean_deg), max(v.mean_deg, key=v.mean_deg.__getitem__),
            "yes" if v.meets(fmax, fmean) else "no",
        ])
    lines.append(_table(["crossover Hz", "discretisation", "MMC calibration", "worst max",
                         "on", "worst mean", "on", "meets"], rows))
    dev = [v for v in rep.filter_study if v.mag_calibration == "per-axis"
           and v.discretisation == rep.design_discretisation]
    ok = [v for v in rep.filter_study if v.meets(fmax, fmean)]
    best_dev = min(dev, key=lambda v: max(v.worst_max_deg / fmax, v.worst_mean_deg / fmean))
    lines.append(
        f"With the device's per-axis MMC calibration and {rep.design_discretisation}, the "
        f"closest crossover is {best_dev.crossover_hz:g} Hz (worst max "
        f"{_f(best_dev.worst_max_deg)}, worst mean {_f(best_dev.worst_mean_deg)} deg)"
        + ("" if best_dev.meets(fmax, fmean) else ": no crossover meets the targets")
        + "."
    )
    if ok:
        pick = min(ok, key=lambda v: (v.worst_max_deg / fmax + v.worst_mean_deg / fmean))
        lines.append(
            f"Meets the targets: {len(ok)} variant(s); best {pick.crossover_hz:g} Hz, "
            f"{pick.discretisation}, {pick.mag_calibration} MMC calibration (worst max "
            f"{_f(pick.worst_max_deg)}, worst mean {_f(pick.worst_mean_deg)} deg). Variants "
            "meeting them at the design's crossover: "
            + (", ".join(f"{v.discretisation}/{v.mag_calibration}" for v in ok
                         if v.crossover_hz == rep.design_crossover_hz) or "none")
            + "."
        )
    return lines


def _tilt_budget_lines(rep: Report) -> list[str]:
    if not rep.tilt_budget:
        return []
    rows = [[r.test, r.variant, _f(r.stats.max_deg, 3), _f(r.stats.mean_deg, 3)]
            for r in rep.tilt_budget]
    return ["", "Tilt error budget (float model, plant accelerometer errors switched off):",
            _table(["test", "plant", "max deg", "mean deg"], rows)]


def format_table(report: Report) -> str:
    """The accuracy tables as plain text (Markdown-style)."""
    lv = report.levels
    header = ["test", "output"]
    for level in lv:
        header += [f"{level} max", f"{level} mean"]
    if any(r.rezeroed is not None for r in report.rows):
        header += [f"{level} re-zeroed max" for level in lv]
    rows = []
    for test in report.tests:
        for output in report.test_outputs[test]:
            cells = [test, report.outputs[output].label]
            rs = [report.row(test, output, level) for level in lv]
            for r in rs:
                cells += [_f(r.stats.max_deg), _f(r.stats.mean_deg)]
            if len(header) > 2 + 2 * len(lv):
                cells += [_f(r.rezeroed.max_deg) if r.rezeroed else "" for r in rs]
            rows.append(cells)
    out = [
        f"Accuracy on the device's tests (SYSTEM.md 5); |error| in deg against the truth "
        f"over the test segments (calibration segments excluded); filter crossover "
        f"{report.design_crossover_hz:g} Hz, {report.design_discretisation}. "
        "L0 = float model, L1 = generated fixed-point code (twin = C).",
        _table(header, rows),
        "",
        "Relative deviation (measured - set) / set * 100 % at the set angles, dwell samples "
        "averaged (max = signed value of largest magnitude, mean = signed mean):",
    ]
    rel_rows = []
    for r in report.relative:
        d = r.deviation
        rel_rows.append([
            report.outputs[r.output].label, r.level, r.test, str(d.set_deg.size),
            f"{d.max_pct:+.2f}", f"{d.mean_pct:+.3f}", f"{d.mean_abs_pct:.3f}",
            f"{r.original_max_pct:+g}", f"{r.original_mean_pct:+g}",
        ])
    out.append(_table(["measurement", "level", "test", "sets", "max %", "mean %", "mean |.| %",
                       "original max %", "original mean %"], rel_rows))
    out += ["", "Targets (simulation):"]
    t_rows = [[c.name, c.level, c.test, _f(c.value_deg), "pass" if c.ok else "FAIL"]
              for c in report.targets]
    out.append(_table(["target", "level", "test", "value deg", "result"], t_rows))
    n_fail = sum(not c.ok for c in report.targets)
    out.append(f"{len(report.targets) - n_fail} of {len(report.targets)} target checks pass.")
    out += _study_lines(report) + _tilt_budget_lines(report)
    out += ["", *(f"Note: {n}" for n in report.notes)]
    return "\n".join(out)


def main_report(design: Design) -> str:
    """Both tables (ours, then the peers'), for the ``inclino accuracy`` command."""
    # imported here: peers builds on this module's runs and metrics
    from inclino.verification.peers import format_peer_table, peer_report

    runs = run_tests(design, fixed_point=True)
    ours = accuracy_report(design, runs)
    peers = peer_report(design, runs, ours)
    return format_table(ours) + "\n\n" + format_peer_table(peers)
