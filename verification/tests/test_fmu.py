"""The FMUs (level L4): validation, bit-exact agreement with L2 and with the plant,
the step-size contract, and the controller run alone by ``fmpy simulate``.

Short scenarios only (make test); every scenario: ``make fmu-verify``.
"""

from __future__ import annotations

import csv
import dataclasses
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
    assert "sources/inc_comp_filter.c" in names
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


def test_a_step_other_than_the_sample_period_is_refused(controller):
    with Slave(controller) as s:
        s.start()
        with pytest.raises(FmuError, match=r"communicationStepSize = 0.02 s refused.*0.01"):
            s.step(0.0, 0.02)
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
            assert RealPort(s, ["accel_calibrate.scale_x"]).get() == [scale_x]
            return RealPort(s, ["accel_calibrate.ax_cal_cnt"]).get()[0]

    one = round(1.0 / lsb)
    assert c_block(one + 1) != c_block(one + 2)  # one LSB of scale shows at full scale
    assert fmu(1.0 + 1.4 * lsb) == c_block(one + 1)  # nearest
    assert fmu(1.0 + 1.5 * lsb) == c_block(one + 2)  # a tie goes to the even raw value
    assert fmu(1.0 + 2.5 * lsb) == c_block(one + 2)
    assert fmu(5.0) == c_block(65535)  # saturated to the uint16_t container


def test_a_nan_parameter_is_refused_by_name(controller):
    with Slave(controller) as s, pytest.raises(FmuError, match=r"accel_calibrate\.scale_x: NaN"):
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


def test_cosim_command_writes_the_run_and_both_checks_pass(tmp_path):
    out = tmp_path / "run.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "inclino", "cosim", "smoke", "--out", str(out), "--fmu-dir",
         str(tmp_path / "fmu"), "--quiet"],
        capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "plant FMU = inclino simulate (raw counts): equal, bit for bit" in proc.stdout
    assert "controller FMU = L2 (every output): equal, bit for bit" in proc.stdout
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 300
    assert "controller.comp_filter.azimuth_deg" in rows[0]
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(tmp_path / "fmu" / "cosim_smoke.ssp"))  # fmpy checks the SSP schema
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


def test_fmi3_controller_refuses_another_step(controller3):
    from inclino.verification.fmu_controller3 import run_controller3

    raw = {c: np.zeros(2, dtype=np.int64) for c in RAW_CHANNELS}
    with pytest.raises(FmuError, match="refused"):
        # a 50 Hz step on the 100 Hz controller: through fmpy's FMU3Slave with h = 0.02
        run_controller3(controller3, raw, {}, step_s=0.02)
