"""The FMUs (level L4): validation, bit-exact agreement with L2 and with the plant,
the step-size contract, and the controller run alone by ``fmpy simulate``.

Short scenarios only (make test); every scenario: ``make fmu-verify``.
"""

from __future__ import annotations

import csv
import ctypes
import dataclasses
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import export
from inclino.models.design import load_design
from inclino.models.plant.scenario import load_scenario, parse_scenario, run_plant
from inclino.models.system import FreeParameter, system
from inclino.verification import cosim
from inclino.verification.fmu_build import FmuError, validate
from inclino.verification.fmu_controller import (
    RAW_CHANNELS,
    build_controller,
    per_sample_instances,
)
from inclino.verification.fmu_plant import build_plant
from inclino.verification.fmu_slave import IntPort, RealPort, Slave
from inclino.verification.levels import run_chain

import inclino

pytestmark = pytest.mark.skipif(
    shutil.which("cmake") is None or shutil.which("gcc") is None,
    reason="fmpy builds the FMU binaries with cmake and a C compiler",
)

SHORT = ("smoke", "fast_turn")


@pytest.fixture(scope="module")
def design():
    return load_design()


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu")


@pytest.fixture(scope="module")
def controller(design, fmu_dir):
    return build_controller(design, fmu_dir)


@pytest.fixture(scope="module")
def plant_fmu(design, fmu_dir):
    """plant_fmu(scenario, seed=None): the plant FMU, built once per (scenario, seed)."""
    built = {}

    def get(scenario, seed=None):
        if (scenario, seed) not in built:
            built[scenario, seed] = build_plant(design, load_scenario(scenario), fmu_dir, seed)
        return built[scenario, seed]

    return get


@pytest.fixture(scope="module")
def l2(design, fmu_dir):
    irs = export(design).irs
    lib = build_library(inclino.REPO_ROOT / "generated", fmu_dir / "l2")
    blocks = {ir.instance: CBlock(lib, ir) for ir in irs}
    return irs, (lambda ir: blocks[ir.instance].step)


def _per_sample(design, chain):
    """The runs of the instances the controller FMU runs (the generated chain `device`)."""
    run_by_fmu = {i.name for i in per_sample_instances(design)}
    return {k: v for k, v in chain.runs.items() if k in run_by_fmu}


def test_controller_fmu_validates_clean(controller):
    assert validate(controller) == []


def test_plant_fmu_validates_clean(plant_fmu):
    assert validate(plant_fmu("smoke")) == []


def test_controller_fmu_is_a_source_fmu_with_a_binary(controller):
    import zipfile

    names = zipfile.ZipFile(controller).namelist()
    assert "sources/inclino_fmu_controller.c" in names
    assert "sources/inc_comp_filter.c" in names  # generated/, unchanged
    assert "sources/inclino_c2_inc_comp_filter.c" in names  # compiles it, names prefixed
    assert any(n.startswith("binaries/") and n.endswith(".so") for n in names)
    # the FMI headers are fmpy's, not shipped in the FMU nor kept in the repository
    assert not any(n.endswith("fmi2Functions.h") for n in names)
    assert not list((inclino.REPO_ROOT / "templates").rglob("fmi2*.h"))


@pytest.mark.parametrize("scenario", SHORT)
def test_controller_fmu_equals_l2_bit_for_bit(design, controller, l2, scenario):
    irs, step_for = l2
    plant = run_plant(load_scenario(scenario), design)
    chain = run_chain(design, irs, plant, step_for=step_for)
    runs = _per_sample(design, chain)
    params = cosim.physical_params(irs, {k: r.params for k, r in runs.items()})
    got = cosim.run_controller(controller, cosim.raw_inputs(plant), params)
    want = cosim.expected_outputs(runs, irs)
    assert len(want) > 30  # calibrated values, tilt, every azimuth in degrees and as BAM16
    assert "comp_filter.azimuth_deg_bam16" in want and "attitude.tilt_deg" in want
    assert cosim.first_mismatch(got, want) == []


def test_calibration_from_the_phases_equals_the_chains_parameters(design, l2):
    irs, step_for = l2
    plant = run_plant(load_scenario("smoke"), design)
    chain = run_chain(design, irs, plant, step_for=step_for)
    cal = cosim.calibration(design, irs, plant, step_for)
    assert cal == {k: r.params for k, r in _per_sample(design, chain).items()}
    # and the calibration is not the defaults: the run's fits moved them
    assert cal["mmc_calibrate_matrix"]["c_x_cnt"] != 32768


@pytest.mark.parametrize(("scenario", "seed"), [("smoke", None), ("fast_turn", None),
                                                ("smoke", 7)])
def test_plant_fmu_raw_streams_equal_simulate(design, plant_fmu, scenario, seed):
    got = cosim.run_plant_fmu(plant_fmu(scenario, seed))
    ref = run_plant(load_scenario(scenario), design, seed)
    assert cosim.first_mismatch(got, cosim.raw_inputs(ref)) == []
    assert np.array_equal(got["truth.tilt_deg"], ref.trace.tilt_deg)


def test_plant_fmu_parameters_are_the_sensor_model(design, plant_fmu):
    # the error terms are the FMU's parameters, not baked into its data: another
    # accelerometer bias and MMC hard iron give what models/plant gives with them
    sc = load_scenario("smoke")
    got = cosim.run_plant_fmu(plant_fmu("smoke"), {"accel.bias_x": 0.0123,
                                                   "mmc.bias_y": -0.2})
    other = dataclasses.replace(
        sc, imu=dataclasses.replace(sc.imu, accel_bias_g=(0.0123, *sc.imu.accel_bias_g[1:])),
        mmc=dataclasses.replace(sc.mmc, hard_iron_g=(sc.mmc.hard_iron_g[0], -0.2,
                                                     sc.mmc.hard_iron_g[2])))
    want = cosim.raw_inputs(run_plant(other, design))
    assert cosim.first_mismatch(got, want) == []
    assert not np.array_equal(want["raw.accel_x"], cosim.raw_inputs(run_plant(sc, design))[
        "raw.accel_x"])


def test_plant_fmu_holds_slower_conversions_as_the_plant_does(design, fmu_dir):
    # output data rates below the sample rate (no bundled scenario has one): each
    # conversion is held until the next, with its own draws and walk step
    text = Path(load_scenario("smoke").source).read_text(encoding="utf-8")
    text = text.replace('name = "smoke"', 'name = "smoke_slow_odr"') + (
        "\n[sensors.imu]\nodr_hz = 50.0\n[sensors.mmc]\nodr_hz = 20.0\n"
        "[sensors.bm]\nodr_hz = 33.3\n")
    sc = parse_scenario(text, "smoke_slow_odr.toml")
    got = cosim.run_plant_fmu(build_plant(design, sc, fmu_dir))
    want = cosim.raw_inputs(run_plant(sc, design))
    assert cosim.first_mismatch(got, want) == []
    assert np.array_equal(want["raw.mmc_x"][0:5], np.repeat(want["raw.mmc_x"][0], 5))


def test_a_different_seed_gives_different_counts(plant_fmu):
    a = cosim.run_plant_fmu(plant_fmu("smoke"))
    b = cosim.run_plant_fmu(plant_fmu("smoke", 7))
    assert not np.array_equal(a["raw.accel_x"], b["raw.accel_x"])


def test_a_step_that_is_not_a_multiple_of_the_sample_period_is_refused(controller):
    for h in (0.015, 0.005, 0.0, -0.01):
        with Slave(controller) as s:
            s.start()
            with pytest.raises(FmuError, match=rf"communicationStepSize = {h:.17g} s refused.*"
                               r"sample period 0.01 s.*n sample periods"):
                s.step(0.0, h)
    with Slave(controller) as s:
        s.start()
        s.step(0.0, 0.01)
        with pytest.raises(FmuError, match="currentCommunicationPoint"):
            s.step(0.05, 0.01)  # skipped samples


def test_a_raw_count_out_of_range_is_refused_by_name(controller):
    with Slave(controller) as s:
        s.start()
        port = IntPort(s, list(RAW_CHANNELS))
        values = [0] * 12
        values[RAW_CHANNELS.index("raw.mmc_x")] = -1
        port.set(values)
        with pytest.raises(FmuError, match=r"raw\.mmc_x = -1 outside its range 0\.\.65535"):
            s.step(0.0, 0.01)


def test_parameters_take_the_nearest_raw_value_ties_to_even(controller, l2):
    irs, step_for = l2
    ir = next(ir for ir in irs if ir.instance == "accel_calibrate")
    lsb = next(p for p in ir.params if p.name == "scale_x").fmt.scale  # uQ1.15: 2**-15
    base = {p.name: round(p.default / p.fmt.scale) for p in ir.params}
    inputs = {"ax_cnt": 30000, "ay_cnt": 0, "az_cnt": 16384}

    def c_block(scale_raw):
        return step_for(ir)(inputs, base | {"scale_x": scale_raw}, {})[0]["ax_cal_cnt"]

    def fmu(scale_x):
        with Slave(controller) as s:
            s.start({"accel_calibrate.scale_x": scale_x})
            values = [0] * 12
            values[0], values[2] = inputs["ax_cnt"], inputs["az_cnt"]
            values[6:9] = [32768] * 3
            IntPort(s, list(RAW_CHANNELS)).set(values)
            s.step(0.0, 0.01)
            # the value in effect: the raw value the rounding chose, times the LSB
            assert RealPort(s, ["accel_calibrate.scale_x"]).get() == [
                round(scale_x / lsb) * lsb if scale_x < 2.0 else 65535 * lsb]
            return RealPort(s, ["accel_calibrate.ax_cal_cnt"]).get()[0]

    one = round(1.0 / lsb)
    assert c_block(one + 1) != c_block(one + 2)  # one LSB of scale shows at full scale
    assert fmu(1.0 + 1.4 * lsb) == c_block(one + 1)  # nearest
    assert fmu(1.0 + 1.5 * lsb) == c_block(one + 2)  # a tie goes to the even raw value
    assert fmu(1.0 + 2.5 * lsb) == c_block(one + 2)
    assert fmu(5.0) == c_block(65535)  # saturated to the uint16_t container


def test_a_nan_parameter_is_refused_by_name(controller):
    with Slave(controller) as s, pytest.raises(FmuError,
                                               match=r"accel_calibrate\.scale_x = NaN refused"):
        s.start({"accel_calibrate.scale_x": float("nan")})


def test_fmpy_simulate_runs_the_controller_alone_from_a_csv(design, controller, l2, tmp_path):
    irs, step_for = l2
    plant = run_plant(load_scenario("smoke"), design)
    raw = cosim.raw_inputs(plant)
    n = plant.trace.n
    h = 1.0 / design.sampling.sample_rate_hz
    inp = tmp_path / "raw.csv"
    with inp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", *RAW_CHANNELS])
        for k in range(n):
            w.writerow([repr(k * h), *(int(raw[c][k]) for c in RAW_CHANNELS)])
    out = tmp_path / "out.csv"
    script = Path(sys.executable).parent / "fmpy"  # the fmpy command of this environment
    fmpy_cmd = [str(script)] if script.is_file() else [sys.executable, "-m", "fmpy"]
    cmd = [*fmpy_cmd, "simulate", str(controller), "--input-file", str(inp),
           "--stop-time", repr(n * h), "--output-file", str(out), "--output-variables",
           "gyro_trap.azimuth_deg", "comp_filter.azimuth_deg_bam16", "attitude.tilt_deg"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == n + 1  # t_0 (before any step) .. t_n
    # no parameters given: the FMU starts from the defaults; L2 with the same defaults
    want = _default_chain_outputs(design, irs, plant, step_for)
    for col in ("gyro_trap.azimuth_deg", "comp_filter.azimuth_deg_bam16", "attitude.tilt_deg"):
        got = np.array([float(r[col]) for r in rows[1:]])
        assert np.array_equal(got, want[col].astype(float)), col


def _default_chain_outputs(design, irs, plant, step_for):
    """L2 with every per-sample parameter at its default (what the FMU starts with)."""
    defaulted = []
    for inst in system(design):
        if inst.phase == "sample" and inst.parameters:
            params = {
                k: (dataclasses.replace(v, fit="") if isinstance(v, FreeParameter)
                    else FreeParameter(-1e9, 1e9, inst.defaults.get(k, 0.0)))
                for k, v in inst.parameters.items()
            }
            inst = dataclasses.replace(inst, parameters=params)
        defaulted.append(inst)
    chain = run_chain(design, irs, plant, step_for=step_for, instances=defaulted)
    return cosim.expected_outputs(_per_sample(design, chain), irs)


@pytest.fixture(scope="module")
def cosim_smoke(tmp_path_factory):
    """``inclino cosim smoke``: its output folder and stdout."""
    tmp = tmp_path_factory.mktemp("cosim")
    out = tmp / "run.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "inclino", "cosim", "smoke", "--out", str(out), "--fmu-dir",
         str(tmp / "fmu"), "--quiet"],
        capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return tmp, proc.stdout


def test_cosim_command_writes_the_run_and_both_checks_pass(cosim_smoke):
    tmp, stdout = cosim_smoke
    assert "plant FMU = inclino simulate (raw counts): equal, bit for bit" in stdout
    assert "controller FMU = L2 (every output): equal, bit for bit" in stdout
    rows = list(csv.DictReader((tmp / "run.csv").open()))
    assert len(rows) == 300
    assert "controller.comp_filter.azimuth_deg" in rows[0]
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(tmp / "fmu" / "cosim_smoke.ssp"))  # fmpy checks the SSP schema
    assert len(ssd.system.connections) == 12


# --- the FMI 3.0 variant of the controller ---


@pytest.fixture(scope="module")
def controller3(design, fmu_dir):
    from inclino.verification.fmu_controller3 import build_controller3

    return build_controller3(design, fmu_dir)


def test_fmi3_controller_validates_clean(controller3):
    assert validate(controller3) == []


def test_fmi3_controller_equals_l2_with_binary_angles_in_their_own_types(design, controller3, l2):
    from inclino.verification.fmu_controller3 import run_controller3

    irs, step_for = l2
    plant = run_plant(load_scenario("smoke"), design)
    chain = run_chain(design, irs, plant, step_for=step_for)
    runs = _per_sample(design, chain)
    params = cosim.physical_params(irs, {k: r.params for k, r in runs.items()})
    got, log = run_controller3(controller3, cosim.raw_inputs(plant), params)
    want = {k: v for k, v in cosim.expected_outputs(runs, irs).items()
            if not k.endswith("_bam16")}
    for ir in irs:
        if ir.instance in runs:
            for s in ir.outputs:
                if s.modular:  # the raw binary angle, UInt16 or UInt32, exactly
                    want[f"{ir.instance}.{s.name}_bam"] = runs[ir.instance].outputs[s.name]
    assert "gyro_trap.azimuth_deg_bam" in want
    assert cosim.first_mismatch(got, want) == []
    assert log == []


def test_fmi3_controller_refuses_a_step_that_is_not_a_multiple(controller3):
    from inclino.verification.fmu_controller3 import run_controller3

    raw = {c: np.zeros(2, dtype=np.int64) for c in RAW_CHANNELS}
    with pytest.raises(FmuError, match=r"communicationStepSize = 0.01499+ s refused"):
        # one and a half samples of the 100 Hz controller, through fmpy's FMU3Slave
        run_controller3(controller3, raw, {}, step_s=0.015)


# --- issue 13, section 4: the FMU defects found with fmpy, libcosimpy and fmutool ---

NAN, INF = float("nan"), float("inf")
BAD_TIMES = [(NAN, 0.01), (0.0, NAN), (INF, 0.01), (0.0, INF), (0.0, -INF)]


class Fmu3:
    """The FMI 3.0 controller through fmpy's FMU3Slave, its log kept (a context manager)."""

    def __init__(self, path, start=True):
        from fmpy import extract, read_model_description
        from fmpy.fmi3 import FMU3Slave

        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log = []
        self._unzip = extract(str(path))
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self._unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="controller3")

        def logger(_env, status, category, msg):
            self.log.append((int(status), category.decode(), msg.decode()))

        self.fmu.instantiate(logMessage=logger)
        if start:
            self.fmu.enterInitializationMode(startTime=0.0)

    def start(self):
        self.fmu.exitInitializationMode()
        return self

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self._unzip, ignore_errors=True)


def _fmi3_status(fmu3, fn, *args):
    """The fmi3Status of a raw call (fmpy raises above fmi3Warning)."""
    from fmpy.fmi1 import FMICallException

    try:
        getattr(fmu3.fmu, fn)(*args)
    except FMICallException as exc:
        return str(exc)
    return "ok"


@pytest.mark.parametrize(("t", "h"), BAD_TIMES)
def test_a_nan_or_infinite_time_or_step_is_refused_with_a_reason_fmi2(controller, plant_fmu,
                                                                        t, h):
    for fmu in (controller, plant_fmu("smoke")):
        with Slave(fmu) as s:
            s.start()
            what = "the time" if t != t or abs(t) == INF else "the step"
            with pytest.raises(FmuError, match=f"refused: {what} is not a finite number"):
                s.step(t, h)
            s.step(0.0, 0.01)  # nothing advanced: the first sample is still next


@pytest.mark.parametrize(("t", "h"), BAD_TIMES)
def test_a_nan_or_infinite_time_or_step_is_refused_with_a_reason_fmi3(controller3, t, h):
    with Fmu3(controller3) as f:
        f.start()
        assert "error" in _fmi3_status(f, "doStep", t, h)
        assert f.log[-1][:2] == (3, "logStatusError")
        assert "is not a finite number" in f.log[-1][2]
        f.fmu.doStep(0.0, 0.01)  # nothing advanced


@pytest.mark.parametrize("t0", [NAN, INF])
def test_a_nan_or_infinite_start_time_is_refused(controller, controller3, plant_fmu, t0):
    from fmpy.fmi1 import FMICallException

    for fmu in (controller, plant_fmu("smoke")):
        with Slave(fmu) as s, pytest.raises(FmuError, match="startTime refused: not a finite"):
            s.start(t0=t0)
    with Fmu3(controller3, start=False) as f:
        with pytest.raises(FMICallException):
            f.fmu.enterInitializationMode(startTime=t0)
        assert "startTime refused: not a finite number" in f.log[-1][2]
        f.fmu.enterInitializationMode(startTime=0.0)


def test_a_step_of_n_sample_periods_runs_n_samples(design, controller, controller3, l2):
    from inclino.verification.fmu_controller3 import run_controller3

    irs, step_for = l2
    plant = run_plant(load_scenario("smoke"), design)
    chain = run_chain(design, irs, plant, step_for=step_for)
    runs = _per_sample(design, chain)
    params = cosim.physical_params(irs, {k: r.params for k, r in runs.items()})
    n, h = 4, 0.04
    raw = {k: v[:100] for k, v in cosim.raw_inputs(plant).items()}  # 100 samples, 25 steps
    # expected: one sample per step (equal to L2, tested above) on the inputs held
    # for four samples; a step of four periods shows every fourth of those outputs
    held = {k: np.repeat(v[::n], n) for k, v in raw.items()}
    want = {k: v[n - 1 :: n] for k, v in cosim.run_controller(controller, held, params).items()}
    assert not np.array_equal(want["attitude.tilt_deg"],
                              cosim.run_controller(controller, raw, params)[
                                  "attitude.tilt_deg"][n - 1 :: n])  # holding shows
    with Slave(controller) as s:
        s.start(params)
        inp = IntPort(s, list(RAW_CHANNELS))
        reals, ints = cosim.output_names(s)
        rout, iout = RealPort(s, reals), IntPort(s, ints)
        got = {k: [] for k in reals + ints}
        for m in range(100 // n):
            inp.set([int(raw[c][m * n]) for c in RAW_CHANNELS])
            s.step(m * h, h)
            for k, v in zip(reals + ints, rout.get() + iout.get(), strict=True):
                got[k].append(v)
    assert cosim.first_mismatch({k: np.asarray(v) for k, v in got.items()}, want) == []
    # FMI 3.0: the same, through fmpy's FMU3Slave with h = four sample periods
    got3, log = run_controller3(controller3, {k: v[::n] for k, v in raw.items()}, params,
                                step_s=h)
    assert log == []
    assert cosim.first_mismatch({k: got3[k] for k in reals}, {k: want[k] for k in reals}) == []


def test_the_plant_steps_n_samples_and_refuses_a_step_past_its_end(design, plant_fmu):
    ref = cosim.raw_inputs(run_plant(load_scenario("smoke"), design))
    with Slave(plant_fmu("smoke")) as s:
        s.start()
        port = IntPort(s, list(RAW_CHANNELS))
        s.step(0.0, 0.07)  # seven samples in one step: sample 7
        assert port.get() == [int(ref[c][7]) for c in RAW_CHANNELS]
        with pytest.raises(FmuError, match=r"300 samples .* a step of 293 samples from "
                           r"sample 7 goes past its end"):
            s.step(0.07, 2.93)
        s.step(0.07, 2.92)  # to the last sample, 299
        assert port.get() == [int(ref[c][299]) for c in RAW_CHANNELS]


@pytest.mark.parametrize("bad", [NAN, INF, -INF])
def test_a_nan_or_infinite_plant_parameter_is_refused_and_the_value_kept(plant_fmu, bad):
    with Slave(plant_fmu("smoke")) as s:
        start = float(s.vars["accel.bias_x"].start)
        with pytest.raises(FmuError, match=r"accel\.bias_x = -?(nan|inf) refused: not a "
                           "finite number"):
            s.start({"accel.bias_x": bad})
        assert RealPort(s, ["accel.bias_x"]).get() == [start]


def test_finite_plant_parameters_that_overflow_to_nan_are_refused_by_sensor(plant_fmu):
    # 1e308 * 1e308 = inf; inf - inf = NaN: no parameter is NaN, the sensor value is
    with Slave(plant_fmu("smoke")) as s:
        s.call("fmi2SetupExperiment", s.fmu.setupExperiment, None, 0.0)
        s.call("fmi2SetReal", s.fmu.setReal,
               s.vrs(["accel.gain_00", "accel.gain_01", *(f"accel.misalignment_{i}{j}"
                                                          for i in (0, 1) for j in range(3))]),
               [1e308, -1e308, *[1e308] * 6])
        s.call("fmi2EnterInitializationMode", s.fmu.enterInitializationMode)
        from fmpy.fmi1 import FMICallException

        with pytest.raises(FMICallException, match="fmi2GetInteger failed with status 3"):
            IntPort(s, list(RAW_CHANNELS)).get()
        assert "accel x at sample 0: the sensor value is not a number" in s.log_text()
        with pytest.raises(FmuError, match="accel x at sample 0: the sensor value is not a"):
            s.call("fmi2ExitInitializationMode", s.fmu.exitInitializationMode)


def test_rounding_has_no_undefined_behaviour_for_any_double(tmp_path):
    # templates/fmu/round_even.c.j2 alone under UBSan, float-cast-overflow included
    # (not part of -fsanitize=undefined): NaN, infinities, huge and tie values
    from inclino.verification.fmu_build import render

    src = tmp_path / "t.c"
    src.write_text(
        "#include <stdint.h>\n#include <stdio.h>\n#include <math.h>\n"
        + render("round_even.c.j2", {}) +
        "int main(void) {\n"
        "    const double x[] = {NAN, -NAN, INFINITY, -INFINITY, 1e300, -1e300, 2.5, -2.5,\n"
        "                        3.5, 0.49999999999999994, -32768.5, 32767.5};\n"
        "    size_t i;\n"
        "    for (i = 0; i < sizeof x / sizeof x[0]; i++) {\n"
        "        printf(\"%lld\\n\", (long long)round_even_clamped(x[i], -32768.0, 32767.0));\n"
        "    }\n"
        "    return 0;\n}\n", encoding="utf-8")
    exe = tmp_path / "t"
    cc = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1",
                         "-fsanitize=undefined,float-cast-overflow",
                         "-fno-sanitize-recover=all", str(src), "-o", str(exe)],
                        capture_output=True, text=True, check=False)
    assert cc.returncode == 0, cc.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, check=False)
    assert run.returncode == 0 and run.stderr == "", run.stderr
    # NaN -> 0 (every caller refuses NaN before); saturated; ties to even
    assert run.stdout.split() == ["0", "0", "32767", "-32768", "32767", "-32768", "2", "-2",
                                  "4", "0", "-32768", "32767"]


def test_plant_outputs_are_sample_0_in_initialization_mode(design, plant_fmu):
    sc = load_scenario("smoke")
    other = dataclasses.replace(
        sc, imu=dataclasses.replace(sc.imu, accel_bias_g=(0.0123, *sc.imu.accel_bias_g[1:])),
        mmc=dataclasses.replace(sc.mmc, hard_iron_g=(sc.mmc.hard_iron_g[0], -0.2,
                                                     sc.mmc.hard_iron_g[2])))
    ref, ref_other = (cosim.raw_inputs(run_plant(x, design)) for x in (sc, other))
    with Slave(plant_fmu("smoke")) as s:
        s.call("fmi2SetupExperiment", s.fmu.setupExperiment, None, 0.0)
        s.call("fmi2EnterInitializationMode", s.fmu.enterInitializationMode)
        raw = IntPort(s, list(RAW_CHANNELS))
        truth = RealPort(s, ["truth.azimuth_deg", "truth.tilt_deg"])
        assert raw.get() == [int(ref[c][0]) for c in RAW_CHANNELS]
        # parameters set in Initialization Mode show at once
        s.call("fmi2SetReal", s.fmu.setReal, s.vrs(["accel.bias_x", "mmc.bias_y"]),
               [0.0123, -0.2])
        init = raw.get()
        assert init == [int(ref_other[c][0]) for c in RAW_CHANNELS]
        assert init != [int(ref[c][0]) for c in RAW_CHANNELS]
        t0 = truth.get()
        s.call("fmi2ExitInitializationMode", s.fmu.exitInitializationMode)
        assert raw.get() == init and truth.get() == t0  # the same sample 0 in step mode
        s.step(0.0, 0.01)
        assert raw.get() == [int(ref_other[c][1]) for c in RAW_CHANNELS]


def test_plant_initial_unknowns_name_the_parameters_they_depend_on(plant_fmu):
    # the declared dependencies hold every parameter whose change moves the output in
    # Initialization Mode (measured by changing each parameter in turn), and a raw
    # count never depends on another sensor's parameters nor the truth on any
    from fmpy import read_model_description

    path = plant_fmu("smoke")
    md = read_model_description(str(path))
    declared = {u.variable.name: {d.name for d in (u.dependencies or [])}
                for u in md.initialUnknowns}
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    outs = [*RAW_CHANNELS, "truth.azimuth_deg", "truth.tilt_deg"]
    assert set(declared) == set(outs)
    assert declared["truth.azimuth_deg"] == set() == declared["truth.tilt_deg"]
    moved = {o: set() for o in outs}
    with Slave(path) as s:
        s.call("fmi2SetupExperiment", s.fmu.setupExperiment, None, 0.0)
        s.call("fmi2EnterInitializationMode", s.fmu.enterInitializationMode)
        raw, truth = IntPort(s, list(RAW_CHANNELS)), RealPort(s, outs[12:])
        base = raw.get() + truth.get()
        for p in params:
            x = float(p.start)
            for trial in (x + 0.5 + 2.0 * abs(x), -x - 0.5):
                s.call("fmi2SetReal", s.fmu.setReal, [p.valueReference], [trial])
                for o, b, v in zip(outs, base, raw.get() + truth.get(), strict=True):
                    if v != b:
                        moved[o].add(p.name)
            s.call("fmi2SetReal", s.fmu.setReal, [p.valueReference], [x])
    for o in outs:
        assert moved[o] <= declared[o], o
        part = o.removeprefix("raw.").split("_")[0]
        assert all(n.startswith(part + ".") for n in declared[o]), o
    assert moved["raw.accel_z"] >= {"accel.counts_per_unit", "accel.bias_z", "accel.gain_22"}


def test_a_controller_parameter_outside_its_format_warns_and_reads_back_in_effect(controller):
    lsb = 2.0**-15  # accel_calibrate.scale_x: uQ1.15 in a uint16_t
    with Slave(controller) as s:
        md_max = float(s.vars["accel_calibrate.scale_x"].max)
        assert md_max == 65535 * lsb
        vr = s.vrs(["accel_calibrate.scale_x"])
        for v, effect in ((5.0, md_max), (INF, md_max), (-1.0, 0.0), (1.0 + 1.4 * lsb,
                                                                        1.0 + lsb)):
            s.messages.clear()
            st = s.fmu.fmi2SetReal(s.fmu.component, (ctypes.c_uint * 1)(*vr), 1,
                                   (ctypes.c_double * 1)(v))
            assert RealPort(s, ["accel_calibrate.scale_x"]).get() == [effect]
            if v == 1.0 + 1.4 * lsb:  # inside the range: rounded, no warning
                assert st == 0 and s.messages == []
                continue
            assert st == 1  # fmi2Warning
            assert len(s.messages) == 1
            assert re.match(rf"\[WARNING\] fmi2SetReal: accel_calibrate\.scale_x = "
                            r"-?(5|1|inf) is outside the range of its format uint16_t "
                            rf"uQ1\.15, 0 \.\. {md_max!r}: saturated, the value in effect is "
                            rf"{effect:.17g}$", s.messages[0]), s.messages[0]
        # several values in one call: all set, the call warns once per saturated value
        s.messages.clear()
        names = ["accel_calibrate.scale_x", "accel_calibrate.scale_y"]
        st = s.fmu.fmi2SetReal(s.fmu.component, (ctypes.c_uint * 2)(*s.vrs(names)), 2,
                               (ctypes.c_double * 2)(9.0, 0.5))
        assert st == 1 and len(s.messages) == 1
        assert RealPort(s, names).get() == [md_max, 0.5]


def test_fmi3_controller_parameter_outside_its_format_warns_and_reads_back(controller3):
    with Fmu3(controller3) as f:
        vr = f.vr["accel_calibrate.scale_x"]
        f.fmu.setFloat64([vr], [5.0])
        assert f.fmu.getFloat64([vr]) == [65535 * 2.0**-15]
        assert f.log[-1][:2] == (1, "logStatusWarning")
        assert "accel_calibrate.scale_x = 5 is outside the range" in f.log[-1][2]
        assert _fmi3_status(f, "setFloat64", [vr], [NAN]).endswith("(error).")
        assert f.fmu.getFloat64([vr]) == [65535 * 2.0**-15]  # NaN refused, value kept


def _debug_logging(s, on, cats):
    arr = (ctypes.c_char_p * max(1, len(cats)))(*[c.encode() if c else None for c in cats])
    return s.fmu.fmi2SetDebugLogging(s.fmu.component, int(on), len(cats), arr)


def test_log_categories_are_validated_and_switch_what_is_logged(controller):
    from fmpy.fmi1 import FMICallException

    with Slave(controller) as s:
        assert {c.name for c in s.md.logCategories} == {"logStatusWarning", "logStatusError"}
        for bad in (["logStatusWarning", "logAll"], [None]):
            s.messages.clear()
            with pytest.raises(FMICallException, match="status 3"):
                _debug_logging(s, True, bad)
            assert len(s.messages) == 1 and "is not a log category of this FMU" in s.messages[0]
        vr = (ctypes.c_uint * 1)(*s.vrs(["accel_calibrate.scale_x"]))
        assert _debug_logging(s, False, ["logStatusWarning"]) == 0
        s.messages.clear()
        assert s.fmu.fmi2SetReal(s.fmu.component, vr, 1, (ctypes.c_double * 1)(5.0)) == 1
        assert s.messages == []  # the warning's category is off; the status still says it
        with pytest.raises(FmuError, match="NaN refused"):  # errors still logged
            s.call("fmi2SetReal", s.fmu.setReal, list(vr), [NAN])
        assert _debug_logging(s, True, []) == 0  # no category named: all of them
        s.messages.clear()
        s.fmu.fmi2SetReal(s.fmu.component, vr, 1, (ctypes.c_double * 1)(5.0))
        assert len(s.messages) == 1 and s.messages[0].startswith("[WARNING]")


def test_fmi3_log_categories_are_validated(controller3):
    with Fmu3(controller3) as f:
        assert "error" in _fmi3_status(f, "setDebugLogging", True, ["logBogus"])
        assert "logBogus" in f.log[-1][2] and "not a log category" in f.log[-1][2]
        f.fmu.setDebugLogging(False, ["logStatusError"])
        n = len(f.log)
        assert "error" in _fmi3_status(f, "setFloat64", [f.vr["accel_calibrate.scale_x"]],
                                       [NAN])
        assert len(f.log) == n  # switched off: the status alone says it


def _exported(lib):
    """The names a shared library exports (defined, dynamic)."""
    out = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True,
                         text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def test_the_fmu_binaries_export_the_fmi_functions_only(controller, controller3, plant_fmu):
    import zipfile

    for fmu, prefix in ((controller, "fmi2"), (controller3, "fmi3"), (plant_fmu("smoke"),
                                                                       "fmi2")):
        with zipfile.ZipFile(fmu) as zf:
            so = next(n for n in zf.namelist() if n.endswith(".so"))
            lib = fmu.parent / f"{fmu.stem}_exported.so"
            lib.write_bytes(zf.read(so))
        names = _exported(lib)
        assert names and all(n.startswith(prefix) for n in names), sorted(names)[:10]
        assert f"{prefix}DoStep" in names


def test_fmi2_and_fmi3_controllers_link_into_one_library(controller, controller3, tmp_path):
    # each controller's source files (as its model or build description lists them)
    # compiled as an importer would: no visibility flag, fmpy's FMI headers; every
    # object of both in one shared library: no duplicate symbol, and it exports the
    # fmi2* and fmi3* functions only
    import fmpy
    from fmpy import read_model_description

    headers = Path(fmpy.__file__).parent / "c-code"
    objs = []
    for fmu in (controller, controller3):
        listed = [f for b in read_model_description(str(fmu)).buildConfigurations
                  for fs in b.sourceFileSets for f in fs.sourceFiles]
        assert len(listed) > 10 and listed[0].startswith("inclino_fmu_controller")
        sources = fmu.parent / fmu.stem / "sources"
        for src in listed:
            obj = tmp_path / f"{fmu.stem}_{src[:-2]}.o"
            cc = subprocess.run(["gcc", "-std=c99", "-c", "-fPIC", "-O1", "-I", str(headers),
                                 str(sources / src), "-o", str(obj)],
                                capture_output=True, text=True, check=False)
            assert cc.returncode == 0, cc.stderr
            objs.append(str(obj))
    lib = tmp_path / "both_controllers.so"
    ld = subprocess.run(["gcc", "-shared", *objs, "-o", str(lib)], capture_output=True,
                        text=True, check=False)
    assert ld.returncode == 0, ld.stderr
    names = _exported(lib)
    assert {"fmi2DoStep", "fmi3DoStep", "fmi2Instantiate", "fmi3InstantiateCoSimulation"} <= names
    assert all(n.startswith(("fmi2", "fmi3")) for n in names), sorted(names)[:10]
    both = ctypes.CDLL(str(lib))
    both.fmi2GetVersion.restype = both.fmi3GetVersion.restype = ctypes.c_char_p
    assert (both.fmi2GetVersion(), both.fmi3GetVersion()) == (b"2.0", b"3.0")


def test_every_fmu_has_a_default_experiment_with_a_stop_time(controller, controller3,
                                                             plant_fmu, tmp_path):
    from fmpy import read_model_description

    for fmu in (controller, controller3, plant_fmu("smoke")):
        ex = read_model_description(str(fmu)).defaultExperiment
        assert ex.stopTime is not None and float(ex.stepSize) == 0.01, fmu.name
    assert float(read_model_description(str(plant_fmu("smoke"))).defaultExperiment.stopTime
                 ) == pytest.approx(2.99)  # the run's last sample
    # fmpy simulate with nothing given runs the controller to that stop time
    out = tmp_path / "default.csv"
    proc = subprocess.run([*_fmpy(), "simulate", str(controller), "--output-file", str(out),
                           "--output-variables", "attitude.tilt_deg"],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = list(csv.DictReader(out.open()))
    stop = float(read_model_description(str(controller)).defaultExperiment.stopTime)
    assert float(rows[-1]["time"]) == pytest.approx(stop)


def _fmpy():
    script = Path(sys.executable).parent / "fmpy"  # the fmpy command of this environment
    return [str(script)] if script.is_file() else [sys.executable, "-m", "fmpy"]


def test_fmutool_check_finds_no_conformity_or_semantic_error(controller, controller3,
                                                              plant_fmu):
    script = Path(sys.executable).parent / "fmutool"  # fmu-manipulation-toolbox
    for fmu, version in ((controller, "2.0"), (controller3, "3.0"), (plant_fmu("smoke"), "2.0")):
        proc = subprocess.run([str(script), "-input", str(fmu), "-check"], capture_output=True,
                              text=True, check=False)
        text = proc.stdout + proc.stderr
        assert proc.returncode == 0, text
        assert f"This FMU seems to be compliant with FMI-{version}." in text, text
        assert f"No semantic error against the FMI-{version[0]} standard." in text, text
        assert "ERROR" not in text, text


def test_the_ssp_carries_the_calibration_and_libcosim_runs_it_calibrated(cosim_smoke,
                                                                          design, l2):
    # the SSP's parameter binding (resources/calibration.ssv) holds the calibration of
    # the run (the calibration chain on the plant's counts); libcosim, an independent
    # SSP importer, runs the package and its controller outputs equal inclino cosim's
    import zipfile

    from fmpy.ssp.ssd import read_ssd
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    tmp, _ = cosim_smoke
    ssp = tmp / "fmu" / "cosim_smoke.ssp"
    ssd = read_ssd(str(ssp))  # validates the .ssd and the bound .ssv against their schemas
    ctrl = next(c for c in ssd.system.elements if c.name == "controller")
    assert [b.source for b in ctrl.parameterBindings] == ["resources/calibration.ssv"]
    bound = {p.name: float(p.value) for p in ctrl.parameterBindings[0].parameterValues[0]
             .parameters}
    irs, step_for = l2
    plant = run_plant(load_scenario("smoke"), design)
    want = cosim.physical_params(irs, cosim.calibration(design, irs, plant, step_for))
    assert bound == want
    with Slave(tmp / "fmu" / "controller.fmu") as s:
        defaults = {k: float(s.vars[k].start) for k in want}
    assert bound != defaults
    with zipfile.ZipFile(ssp) as zf:
        assert "resources/calibration.ssv" in zf.namelist()
    rows = list(csv.DictReader((tmp / "run.csv").open()))
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=10_000_000)  # 0.01 s in ns
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    c = ex.slave_index_from_instance_name("controller")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(c)}
    names = ["comp_filter.azimuth_deg", "attitude.tilt_deg", "mmc_calibrate_matrix.c_x_cnt"]
    got = []
    for _ in range(len(rows) - 1):  # the plant has no sample after its last
        ex.step()
        got.append(obs.last_real_values(c, [refs[n] for n in names]))
    got_arr = np.asarray(got)
    for j, n in enumerate(names[:2]):
        assert np.array_equal(got_arr[:, j],
                              [float(r[f"controller.{n}"]) for r in rows[:-1]]), n
    assert set(got_arr[:, 2]) == {want["mmc_calibrate_matrix.c_x_cnt"]}


def test_fmpy_simulate_with_the_start_values_file_runs_the_controller_calibrated(cosim_smoke):
    tmp, stdout = cosim_smoke
    start = tmp / "fmu" / "cosim_smoke_start_values.txt"
    raw = tmp / "fmu" / "cosim_smoke_raw.csv"
    assert f"--start-values $(cat {start})" in stdout
    pairs = start.read_text(encoding="utf-8").split()
    out = tmp / "alone.csv"
    names = ["comp_filter.azimuth_deg", "tilt_heading.azimuth_deg", "attitude.tilt_deg"]
    proc = subprocess.run([*_fmpy(), "simulate", str(tmp / "fmu" / "controller.fmu"),
                           "--input-file", str(raw), "--stop-time", "3.0", "--start-values",
                           *pairs, "--output-file", str(out), "--output-variables", *names],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    alone = list(csv.DictReader(out.open()))
    rows = list(csv.DictReader((tmp / "run.csv").open()))
    assert len(alone) == len(rows) + 1  # t_0 before any step .. t_300
    for n in names:  # the result at t_(k+1) is sample k's, as in the co-simulation
        assert [float(r[n]) for r in alone[1:]] == [float(r[f"controller.{n}"])
                                                   for r in rows], n


def test_plant_truth_and_controller_azimuths_share_one_convention(design, cosim_smoke,
                                                                   plant_fmu):
    # the plant's truth azimuth is what inclino simulate writes as truth (the
    # configured convention, design.toml [output]), the controller's azimuths follow
    # it on the still segments, and both model descriptions name the convention
    from inclino.models.simulate import columns, simulate

    tmp, _ = cosim_smoke
    rows = list(csv.DictReader((tmp / "run.csv").open()))
    truth = np.array([float(r["plant.truth.azimuth_deg"]) for r in rows])
    sim = columns(simulate("smoke", design))
    assert np.array_equal(truth, sim["truth_azimuth_deg"])
    still = np.array([p == "still" or p == "after_turn" for p in sim["phase"]])
    for out in ("mmc_azimuth.azimuth_deg", "tilt_heading.azimuth_deg"):
        az = np.array([float(r[f"controller.{out}"]) for r in rows])
        err = (az - truth + 180.0) % 360.0 - 180.0
        assert np.abs(err[still]).max() < 5.0, out
    conv = design.output.azimuth_convention
    with Slave(plant_fmu("smoke")) as p, Slave(tmp / "fmu" / "controller.fmu") as c:
        assert f"{conv} convention" in p.vars["truth.azimuth_deg"].description
        for v in ("comp_filter.azimuth_deg", "mmc_azimuth.azimuth_deg"):
            assert f"{conv} convention" in c.vars[v].description
