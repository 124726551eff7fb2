"""Level L5 and processor-in-the-loop: the firmware itself against the chain at L2.

Both run the real application (the virtual device, build/firmware/inclino-device)
over its own terminal. L5 feeds a scenario's raw streams through the host HAL
and checks every value every chain command printed; PIL sends the raw samples
over the terminal (command t) and checks every output of the chain `device`.
The expectation is independent of the firmware's own composition: the chain is
composed here from the L2 block steps (verification/chain_run.py) on the raw
counts the device reported and the parameters it printed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import export
from inclino.models.design import load_design
from inclino.models.plant.scenario import load_scenario, run_plant
from inclino.models.system_run import raw_signals
from inclino.verification import cosim
from inclino.verification.firmware_level import (
    CHAIN_COMMANDS,
    build_device,
    load_manifest,
    run_firmware_level,
    write_raw_csv,
)
from inclino.verification.pil import SAMPLE_PERIOD_US, format_table, run_pil
from inclino.verification.terminal_client import open_port
from inclino.verification.vdevice import VirtualDevice, build

import inclino

DESIGN = load_design()
GEN = inclino.REPO_ROOT / "generated"


@pytest.fixture(scope="module")
def l2(tmp_path_factory: pytest.TempPathFactory):
    exp = export(DESIGN)
    lib = build_library(GEN, tmp_path_factory.mktemp("l2"))
    blocks = {ir.instance: CBlock(lib, ir) for ir in exp.irs}
    return exp, blocks


def _steps(blocks, corrupt: str | None = None, delta: int = 1):
    def step_for(ir):
        step = blocks[ir.instance].step
        if ir.instance != corrupt:
            return step

        def wrong(inputs, params, state):  # `delta` LSBs off on every output
            outs, st = step(inputs, params, state)
            return {k: v + delta for k, v in outs.items()}, st
        return wrong

    return step_for, (lambda ir: blocks[ir.instance].initial_state())


def _l5(l2, scenario: str, corrupt: str | None = None):
    exp, blocks = l2
    step_for, initial_for = _steps(blocks, corrupt)
    plant = run_plant(load_scenario(scenario), DESIGN)
    flat = cosim.calibration_keys(DESIGN, exp.irs, plant, _steps(blocks)[0])
    return run_firmware_level(DESIGN, scenario, plant, load_manifest(GEN), exp.irs, step_for,
                              initial_for, flat)


def test_every_chain_command_prints_the_chain_at_l2_bit_for_bit(l2):
    checks = _l5(l2, "smoke")
    assert [c.command for c in checks] == list(CHAIN_COMMANDS)
    for c in checks:
        assert c.ok, c.failures
        assert c.samples >= 200, c
    # the batches ran their 500 samples and printed their results
    assert {c.command: c.samples for c in checks}["k"] == 500


def test_a_difference_is_found_and_named(l2):
    """The same level against a chain with one block one LSB off: the commands that
    run the filter fail, naming the command, the output and the first sample."""
    checks = {c.command: c for c in _l5(l2, "smoke", corrupt="comp_filter")}
    assert not checks["n"].ok
    assert "command n (chain azimuth): output cf_azimuth_deg differs first at sample 0" in (
        checks["n"].failures[0])
    assert checks["k"].ok and checks["e"].ok  # no filter in them


@pytest.fixture()
def device(tmp_path: Path):
    exe = build()
    plant = run_plant(load_scenario("smoke"), DESIGN)
    csv = write_raw_csv(plant, tmp_path / "smoke.csv", 1.0 / DESIGN.sampling.sample_rate_hz)
    with VirtualDevice(csv, tmp_path / "e.bin", tmp_path / "pty", "--speed", "20",
                       exe=exe) as dev:
        yield dev


def test_pil_reports_the_chain_at_l2_and_its_time(l2, device):
    exp, blocks = l2
    step_for, initial_for = _steps(blocks)
    raw = {k[4:]: v for k, v in raw_signals(run_plant(load_scenario("gyro_1p5_turns"), DESIGN),
                                             np.int64).items()}
    raw = {k: v[:400] for k, v in raw.items()}
    with open_port(device.port, timeout=20.0) as client:
        client.drain(quiet_s=0.3, limit_s=3.0)
        run = run_pil(client, DESIGN, "gyro_1p5_turns", raw, load_manifest(GEN),
                      {ir.instance: ir for ir in exp.irs}, step_for, initial_for)
        # a wrong expectation is reported, not hidden
        bad = run_pil(client, DESIGN, "gyro_1p5_turns", raw, load_manifest(GEN),
                      {ir.instance: ir for ir in exp.irs}, _steps(blocks, "attitude")[0],
                      initial_for)
    assert run.ok, format_table([run])
    assert run.samples == 400 and run.equal == run.outputs
    assert 0 <= run.worst_us < SAMPLE_PERIOD_US
    assert not bad.ok and any("attitude_tilt_deg" in f for f in bad.failures)
    assert "400" in format_table([run]) and "pass" in format_table([run])


def test_pil_refuses_a_bad_line_by_field_and_goes_on(device):
    with open_port(device.port, timeout=20.0) as client:
        client.drain(quiet_s=0.3, limit_s=3.0)
        client.send_line("t")
        while not client.read_line().startswith("BEGIN t "):
            pass
        client.send_line("1,2,3,4,5,6,32768,32768,x,0,0,0")
        assert client.read_line() == "ERR t field mmc_z (position 9): not an integer"
        client.send_line("1,2,3,4,5,6,32768,32768,32768,0,0,99999")
        assert client.read_line().startswith("ERR t field bm_z (position 12): outside")
        client.send_line("1,2,3")
        assert client.read_line() == "ERR t field gyro_x (position 4): missing"
        client.send_line("0,0,16384,0,0,0,32768,32868,32768,0,100,0")  # a good one
        first = client.read_line()
        assert first.startswith("0,0,")
        while not client.read_line().startswith("0,us,"):
            pass
        client.send_line("t")
        lines = []
        while not (ln := client.read_line()).startswith("END t"):
            lines.append(ln)
        assert "samples=1" in lines and "refused=3" in lines


def test_inclino_pil_on_the_virtual_device(device, capsys):
    from inclino.cli import main

    code = main(["pil", "--port", device.port, "smoke", "still", "--samples", "150",
                 "--quiet"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "2 scenarios, 0 failing" in out


def test_switching_the_calibration_path_changes_what_the_device_runs(tmp_path: Path):
    """design.toml [calibration] per_axis / one_position, regenerated into a folder of
    its own and the unchanged firmware/app built against it: the device's compass
    and tilt now run the device's own calibration (mag_calibrate_apply (1.22),
    accel_offset_apply (1.5)), and L5 finds its printed values equal to that
    design's chain at L2."""
    from inclino.models.design import load_design as load

    text = (inclino.REPO_ROOT / "models" / "design.toml").read_text()
    text = text.replace('magnetometer = "ellipse"', 'magnetometer = "per_axis"')
    text = text.replace('accelerometer = "six_position"', 'accelerometer = "one_position"')
    toml = tmp_path / "design.toml"
    toml.write_text(text)
    d = load(toml)
    gen = tmp_path / "generated"
    from inclino.codegen.generate import write

    exp = export(d)
    write(exp, gen)
    man = load_manifest(gen)
    chains = {c["name"]: c for c in man["chains"]["chains"]}
    assert "mmc_calibrate" in chains["mmc_compass"]["instances"]
    assert "mmc_calibrate_matrix" not in chains["mmc_compass"]["instances"]
    assert "accel_offset_apply" in chains["tilt"]["instances"]
    # the firmware, unchanged, against this generated folder
    exe = build_device(gen, tmp_path / "fw")
    lib = build_library(gen, tmp_path / "l2")
    blocks = {ir.instance: CBlock(lib, ir) for ir in exp.irs}
    step_for, initial_for = _steps(blocks)
    plant = run_plant(load_scenario("smoke"), d)
    flat = cosim.calibration_keys(d, exp.irs, plant, step_for)
    checks = run_firmware_level(d, "smoke", plant, man, exp.irs, step_for, initial_for, flat,
                                exe=exe, commands="kabemd")
    for c in checks:
        assert c.ok, c.failures
    assert {c.command: c.chain for c in checks}["e"] == "mmc_compass"


def test_the_battery_modes_log_their_chain_at_l2(l2):
    from inclino.verification.firmware_level import run_battery_level

    exp, blocks = l2
    plant = run_plant(load_scenario("slow_two_turns"), DESIGN)
    flat = cosim.calibration_keys(DESIGN, exp.irs, plant, _steps(blocks)[0])
    checks = run_battery_level(DESIGN, "slow_two_turns", plant, load_manifest(GEN), exp.irs,
                               *_steps(blocks), flat)
    assert [c.chain for c in checks] == ["compass", "gyro_azimuth", "tilt_mode"]
    for c in checks:
        assert c.ok and c.samples >= 30, (c.samples, c.failures)
    # the same log against a wrong filter: the compass fails by name
    bad = run_battery_level(DESIGN, "slow_two_turns", plant, load_manifest(GEN), exp.irs,
                            *_steps(blocks, corrupt="comp_filter", delta=1 << 16), flat)
    assert not bad[0].ok and "command battery compass (chain compass)" in bad[0].failures[0]
    assert bad[2].ok  # the tilt has no filter
