"""Level L5: the firmware application itself, fed each scenario's raw streams.

The virtual device (build/firmware/inclino-device: the application, the drivers
and the host HAL with its simulated parts) reads the scenario's raw counts as
the board reads its sensors. Over its own terminal, through the serial client
(verification/terminal_client.py), this level

1. switches the terminal to exact output (``x``: every value is the integer of
   its C type, and each CSV row carries the raw counts it was computed from);
2. writes the scenario's calibration (the same parameters L2 runs with, from
   the run's calibration phases and host-side fits) with ``w``, and reads the
   parameter set back with ``s``;
3. runs every command that runs a generated chain (a..n), and compares every
   value the firmware printed, row by row and every result, with the same chain
   composed at L2 from the generated blocks (verification/chain_run.py) on the
   raw counts of those rows and the parameters ``s`` printed before it;
4. powers the device up on battery with that calibration stored: the gyro
   offsets at rest, then the three modes (compass, gyro azimuth, tilt) one after
   the other by button presses, and compares every value they logged in the
   EEPROM (read back with ``o``) with the mode's chain at L2 on the scenario rows
   the device read.

Any difference is a failure naming the scenario, the command, the sample and the
output.
"""

from __future__ import annotations

import csv
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from inclino.codegen.ir import BlockIR
from inclino.models.design import Design
from inclino.models.plant.scenario import PlantRun
from numpy.typing import NDArray

from .calcheck import expected_refusal
from .chain_run import manifest_chain, run_chain_on
from .fmu_controller import load_manifest  # noqa: F401  (the one manifest reader)
from .levels import StepFn
from .terminal_client import DeviceError, TerminalClient, crc16_ccitt_false, open_port
from .vdevice import VirtualDevice, build

#: the commands that run a chain (models/chains.py), in the order the level runs them
CHAIN_COMMANDS = "kldcabhigfjemn"
STREAM_COMMANDS = "ejmn"
STREAM_ROWS = 200
RAW_CHANNELS = tuple(f"{p}_{a}" for p in ("accel", "gyro", "mmc", "bm") for a in "xyz")
SPEED = "20"  # simulated seconds per wall second: the host reads every line in time


@dataclass
class CommandCheck:
    """One command of one scenario at L5 against L2."""

    scenario: str
    command: str
    chain: str
    samples: int
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures


def build_device(gen_dir: Path, out_dir: Path) -> Path:
    """The virtual device built against ``gen_dir`` (the generated code being verified,
    which need not be the repository's generated/): firmware/app, drivers and the host
    HAL unchanged, the same strict flags as ``make firmware-host``."""
    import shutil
    import subprocess

    import inclino

    fw = inclino.REPO_ROOT / "firmware"
    cc = shutil.which("gcc")
    if cc is None:
        raise RuntimeError("gcc is needed to build the virtual device for L5")
    srcs = [*sorted((fw / "app").glob("*.c")), *sorted((fw / "drivers").glob("*.c")),
            *sorted((fw / "hal" / "host").glob("*.c")), *sorted(gen_dir.glob("*.c"))]
    inc = [gen_dir, fw / "hal", fw / "drivers", fw / "app", fw / "hal" / "host"]
    out_dir.mkdir(parents=True, exist_ok=True)
    exe = out_dir / "inclino-device"
    r = subprocess.run([cc, "-std=c99", "-O1", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion",
                        "-Wsign-conversion", "-Werror", *(f"-I{p}" for p in inc),
                        *map(str, srcs), "-o", str(exe)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"the virtual device does not build against {gen_dir}:\n"
                           f"{r.stderr[-4000:]}")
    return exe


def write_raw_csv(plant: PlantRun, path: Path, period_s: float) -> Path:
    """The scenario's raw counts in the file format the virtual device reads."""
    cols = {"accel": plant.accel_raw, "gyro": plant.gyro_raw, "mmc": plant.mmc_raw,
            "bm": plant.bm_raw}
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["t_s", *(f"{c}_raw" for c in RAW_CHANNELS), "temp_raw"])
        for k in range(plant.trace.n):
            vals = [int(cols[p][k, i]) for p in cols for i in range(3)]
            w.writerow([f"{k * period_s:.6f}", *vals, 0])
    return path


def write_params(client: TerminalClient, raw: Mapping[str, int]) -> None:
    """``w``: every parameter as its raw integer, then the CRC of the lines."""
    lines = [f"{k}={v}" for k, v in raw.items()]
    crc = crc16_ccitt_false("".join(ln + "\n" for ln in lines).encode("ascii"))
    reply = client.command("w", extra_lines=[*lines, f"crc={crc:04X}"])
    if reply.value("stored") != "yes":
        raise RuntimeError(f"w: the device did not store the calibration: {reply.results}")


def read_params(client: TerminalClient, keys: set[str]) -> dict[str, int]:
    """``s`` in exact output: every parameter's raw integer."""
    return {k: int(v) for k, v in client.command("s").results if k in keys}


def _columns(reply: Any, names: list[str]) -> dict[str, NDArray[np.int64]]:
    head = reply.header or []
    idx = {n: head.index(n) for n in names if n in head}
    return {n: np.asarray([int(r[i]) for r in reply.rows], dtype=np.int64)
            for n, i in idx.items()}


def compare(check: CommandCheck, name: str, got: NDArray[np.int64],
            want: NDArray[np.int64]) -> None:
    if got.shape != want.shape:
        check.failures.append(f"{check.scenario}: command {check.command} (chain "
                              f"{check.chain}): {name}: {got.size} values, L2 {want.size}")
        return
    bad = np.flatnonzero(got != want)
    if bad.size:
        k = int(bad[0])
        check.failures.append(
            f"{check.scenario}: command {check.command} (chain {check.chain}): output {name} "
            f"differs first at sample {k} of {got.size}: firmware {int(got[k])}, L2 "
            f"{int(want[k])} ({bad.size} samples differ)")


def check_command(
    client: TerminalClient, scenario: str, letter: str, design: Design,
    manifest: Mapping[str, Any], irs: Mapping[str, BlockIR],
    step_for: Callable[[BlockIR], StepFn], initial_for: Callable[[BlockIR], dict[str, int]],
) -> CommandCheck:
    keys = {p["key"] for p in manifest["chains"]["params"]}
    params = read_params(client, keys)
    rows = STREAM_ROWS if letter in STREAM_COMMANDS else None
    reply = client.command(letter, stop_after_rows=rows, raise_on_err=False)
    # a calibration batch the board refuses to store (app_calcheck.h: a board that
    # moved during k, less than a full turn during a b f g) prints one ERR and no
    # results; any other ERR is a failure of the command
    refusal = [e for e in reply.errors if e.startswith(f"{letter}: ")]
    if len(refusal) != len(reply.errors) or not reply.complete:
        raise DeviceError(reply.errors[0] if reply.errors else "no END", letter, reply)
    chain = manifest_chain(manifest, reply.name)
    check = CommandCheck(scenario, letter, reply.name, len(reply.rows))
    index = _columns(reply, ["i"]).get("i", np.zeros(0, dtype=np.int64))
    if reply.dropped_lines or not np.array_equal(index, np.arange(index.size)):
        check.failures.append(f"{scenario}: command {letter}: rows missing "
                              f"(dropped_lines={reply.dropped_lines}); the host read too slowly")
        return check
    raw_cols = _columns(reply, [f"raw_{c}" for c in RAW_CHANNELS])
    raw = {k[4:]: v for k, v in raw_cols.items()}
    want = run_chain_on(design, chain, irs, step_for, initial_for, raw, params)
    got = _columns(reply, [o["name"] for o in chain["outputs"]])
    for name, w in want.outputs.items():
        compare(check, name, got.get(name, np.zeros(0, dtype=np.int64)), w)
    should, why = expected_refusal(design, letter, raw)
    if should is not None and should != bool(refusal):
        check.failures.append(
            f"{scenario}: command {letter}: the firmware {'refused' if refusal else 'stored'}"
            f" ({refusal[0] if refusal else 'no ERR'}), its check on the raw counts says "
            f"{'refuse' if should else 'store'} ({why})")
    if refusal:
        return check  # nothing stored, no results to compare
    for name, w in want.results.items():
        compare(check, f"result {name}", np.asarray([int(reply.value(name))]), np.asarray([w]))
    return check


def run_firmware_level(
    design: Design, scenario: str, plant: PlantRun, manifest: Mapping[str, Any],
    irs: list[BlockIR], step_for: Callable[[BlockIR], StepFn],
    initial_for: Callable[[BlockIR], dict[str, int]], calibration: Mapping[str, int],
    work_dir: Path | None = None, progress: Callable[[str], None] | None = None,
    exe: Path | None = None, commands: str = CHAIN_COMMANDS,
) -> list[CommandCheck]:
    """Every chain command of one scenario on the virtual device, against L2;
    ``exe`` another build of the device (default: make firmware-host)."""
    say = progress or (lambda _m: None)
    exe = exe or build()
    by = {ir.instance: ir for ir in irs}
    with tempfile.TemporaryDirectory(prefix="inclino-l5-") as tmp:
        root = work_dir or Path(tmp)
        period = 1.0 / design.sampling.sample_rate_hz
        csv_path = write_raw_csv(plant, root / f"{scenario}.csv", period)
        with VirtualDevice(csv_path, root / f"{scenario}.eeprom", root / f"{scenario}.pty",
                           "--speed", SPEED, exe=exe, paused=True) as dev:
            client = open_port(dev.port, timeout=30.0)
            try:
                dev.control("start")
                client.drain(quiet_s=0.3, limit_s=3.0)
                client.set_exact(True)
                write_params(client, calibration)
                checks = []
                for letter in commands:
                    say(f"{scenario}: L5 command {letter}")
                    checks.append(check_command(client, scenario, letter, design, manifest,
                                                by, step_for, initial_for))
            finally:
                client.close()
    return checks



# --- the battery modes and their EEPROM log -------------------------------------------

#: log record type -> the chain of that battery mode (firmware/app/app_measure.c)
MODE_CHAINS = {"compass": "compass", "gyro_azimuth": "gyro_azimuth", "tilt": "tilt_mode"}
MODE_SECONDS = 4.0  # simulated seconds each mode runs
REST_SAMPLES = 500  # the gyro offsets at rest before the first mode (app_measure.h)
APP_LOG_EVERY = 10  # every 10th sample of a mode is logged (APP_LOG_DECIMATION)


def _wait_sim(dev: VirtualDevice, t_ms: float) -> None:
    import time

    while True:
        st = dev.control("status")
        now = int(st.split("t_ms=", 1)[1].split()[0])
        if now >= t_ms:
            return
        time.sleep(0.02)


def _log_records(client: TerminalClient) -> list[dict[str, int | str]]:
    """The measurement records of the log (the power_up markers, which carry
    no index and no value, left out)."""
    reply = client.command("o")
    head = reply.header or []
    records = [dict(zip(head, r, strict=True)) for r in reply.rows]
    return [{h: (v if h == "type" else int(v)) for h, v in rec.items()}
            for rec in records if rec.get("type") != "power_up"]


def _mode_samples(records: list[dict[str, int | str]], mode: str) -> list[dict[str, int | str]]:
    return [r for r in records if r["type"] == mode]


@dataclass
class BatteryReads:
    """The scenario rows the device read on battery, sample by sample (from the host
    HAL's read trace: each part's read names the row it got)."""

    rest: list[int]  # IMU rows of the 500 samples at rest
    compass: list[tuple[int, int]]  # (IMU row, MMC row) per compass sample
    after: list[int]  # IMU rows of the gyro-azimuth samples, then the tilt samples


def parse_trace(path: Path) -> BatteryReads:
    tail = [(ln[0], int(ln[2:])) for ln in path.read_text().splitlines() if ln[1:2] == ","]
    rest = [r for p, r in tail if p == "i"][:REST_SAMPLES]
    k = 0
    seen = 0
    while k < len(tail) and seen < REST_SAMPLES:  # past the reads of the rest samples
        seen += tail[k][0] == "i"
        k += 1
    compass: list[tuple[int, int]] = []
    while k + 1 < len(tail) and tail[k][0] == "i" and tail[k + 1][0] == "m":
        compass.append((tail[k][1], tail[k + 1][1]))
        k += 2
    after = [r for p, r in tail[k:] if p == "i"]
    return BatteryReads(rest, compass, after)


def _rows_of(rows: Mapping[str, NDArray], imu: list[int], mmc: list[int] | None
             ) -> dict[str, NDArray]:
    """The raw channels of the given rows: IMU channels from the IMU's rows, the
    magnetometer's from its own (the same sample can straddle a row boundary)."""
    out: dict[str, NDArray] = {}
    for k, v in rows.items():
        src = mmc if (k.startswith("mmc") and mmc is not None) else imu
        out[k] = v[np.asarray(src, dtype=np.int64)]
    return out


def check_mode(
    scenario: str, mode: str, records: list[dict[str, int | str]], raw: Mapping[str, NDArray],
    design: Design, manifest: Mapping[str, Any], irs: Mapping[str, BlockIR],
    step_for: Callable[[BlockIR], StepFn], initial_for: Callable[[BlockIR], dict[str, int]],
    params: Mapping[str, int],
) -> CommandCheck:
    """One battery mode's logged values against its chain at L2 on the raw counts
    the device read in that mode."""
    chain = manifest_chain(manifest, MODE_CHAINS[mode])
    check = CommandCheck(scenario, f"battery {mode}", chain["name"], len(records))
    if not records or records[0]["index"] != 0:
        check.failures.append(f"{scenario}: battery mode {mode}: no record of sample 0 logged")
        return check
    want = run_chain_on(design, chain, irs, step_for, initial_for, raw, params)
    idx = np.asarray([int(r["index"]) for r in records], dtype=np.int64)
    got = np.asarray([int(r["value_deg"]) for r in records], dtype=np.int64)
    if idx[-1] >= want.outputs["value"].size:
        check.failures.append(f"{scenario}: battery mode {mode}: record of sample {idx[-1]} "
                              f"but {want.outputs['value'].size} samples read")
        return check
    compare(check, f"logged value (sample {idx[0]}.. every {APP_LOG_EVERY})", got,
            want.outputs["value"][idx])
    return check


def run_battery_level(
    design: Design, scenario: str, plant: PlantRun, manifest: Mapping[str, Any],
    irs: list[BlockIR], step_for: Callable[[BlockIR], StepFn],
    initial_for: Callable[[BlockIR], dict[str, int]], calibration: Mapping[str, int],
    exe: Path | None = None, progress: Callable[[str], None] | None = None,
) -> list[CommandCheck]:
    """The three battery modes (compass, gyro azimuth, tilt) with their EEPROM log."""
    say = progress or (lambda _m: None)
    exe = exe or build()
    by = {ir.instance: ir for ir in irs}
    period_ms = 1000.0 / design.sampling.sample_rate_hz
    keys = {p["key"] for p in manifest["chains"]["params"]}
    rows = {k[4:]: v for k, v in _raw(plant).items()}
    with tempfile.TemporaryDirectory(prefix="inclino-l5b-") as tmp:
        root = Path(tmp)
        csv_path = write_raw_csv(plant, root / f"{scenario}.csv", period_ms / 1000.0)
        eeprom = root / "e.bin"
        with VirtualDevice(csv_path, eeprom, root / "a.pty", "--speed", SPEED, exe=exe,
                           paused=True) as dev, open_port(dev.port, timeout=30.0) as client:
            dev.control("start")  # the calibration, stored over USB
            client.drain(quiet_s=0.3, limit_s=3.0)
            client.set_exact(True)
            write_params(client, calibration)
            stored = read_params(client, keys)
        say(f"{scenario}: L5 battery modes")
        trace = root / "reads.txt"
        with VirtualDevice(csv_path, eeprom, root / "b.pty", "--speed", SPEED, "--usb", "0",
                           "--trace-reads", str(trace), exe=exe, paused=True) as dev:
            dev.control("start")
            t = REST_SAMPLES * period_ms + 500.0
            for _ in range(2):
                t += MODE_SECONDS * 1000.0
                _wait_sim(dev, t)
                dev.control("press")
            _wait_sim(dev, t + MODE_SECONDS * 1000.0)
            dev.control("usb 1")
            with open_port(dev.port, timeout=30.0) as client:
                client.drain(quiet_s=0.5, limit_s=3.0)
                client.set_exact(True)
                records = _log_records(client)
        reads = parse_trace(trace)
    gyro_chain = manifest_chain(manifest, "gyro_offsets")
    rest = run_chain_on(design, gyro_chain, by, step_for, initial_for,
                        _rows_of(rows, reads.rest, None), stored)
    params = dict(stored) | {f"gyro_offset_apply.g{a}_offset_cnt": rest.results[f"gyro_offset_{a}"]
                             for a in "xyz"}
    imu, mmc = [r[0] for r in reads.compass], [r[1] for r in reads.compass]
    args = (design, manifest, by, step_for, initial_for, params)
    checks = [check_mode(scenario, "compass", _mode_samples(records, "compass"),
                         _rows_of(rows, imu, mmc), *args)]
    gyro_rec = _mode_samples(records, "gyro_azimuth")
    n_gyro_min = int(gyro_rec[-1]["index"]) + 1 if gyro_rec else 0
    checks.append(check_mode(scenario, "gyro_azimuth", gyro_rec,
                             _rows_of(rows, reads.after, None), *args))
    # the tilt mode starts where the gyro-azimuth run ended: within the 10 samples
    # after its last logged one (the tilt chain has no state: each candidate start is
    # checked on every tilt record, exactly one must hold)
    tilt_rec = _mode_samples(records, "tilt")
    found = None
    for start in range(n_gyro_min, n_gyro_min + APP_LOG_EVERY):
        c = check_mode(scenario, "tilt", tilt_rec, _rows_of(rows, reads.after[start:], None),
                       *args)
        if c.ok:
            found = c
            break
    checks.append(found or c)
    return checks


def _raw(plant: PlantRun) -> dict[str, NDArray[np.int64]]:
    from inclino.models.system_run import raw_signals

    return raw_signals(plant, np.int64)
