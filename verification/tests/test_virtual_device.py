"""The virtual device: the firmware on the host, driven through its terminal.

``build/firmware/inclino-device`` (``make firmware-host``) runs the whole
firmware (firmware/app + drivers + generated/) against the register-level
simulated parts of firmware/hal/host/, fed with a scenario CSV from the
simulator, and serves its USB terminal on a pseudo-terminal. This test talks
to it with pyserial like any serial client, runs k, l, a, b, e, m, n (and f,
g for the BM magnetometer), checks the numbers against the scenario's truth
(the sensor errors the scenario states and the truth pose), power-cycles it
(kills it, starts it again on the same EEPROM image) and checks that the
stored calibration survived.

Scenarios (written here, simulated by ``inclino simulate``'s own code): the
IMU has only its constant biases and white noise (no scale error,
misalignment or bias walk), so the true offsets are the biases; the MMC has
the default hard iron and a diagonal soft iron (1.05, 0.95, 1.00), no
misalignment, so the true (1.11) offsets and (1.19)..(1.22) scales follow by
hand; the BM likewise (hard iron (12, -9, 6) uT, soft iron (1.06, 0.95,
1.02)). The device's clock runs as fast as the host allows; between commands
the test swaps the scenario (control channel ``scenario CSV``), and each
scenario is one where any 500 consecutive rows serve: at rest, or one full
turn per 4 s looped seamlessly.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from inclino.models.design import load_design
from inclino.models.simulate import simulate, write_csv

serial = pytest.importorskip("serial")

REPO = Path(__file__).resolve().parents[2]
DEVICE = REPO / "build" / "firmware" / "inclino-device"
READ_TIMEOUT_S = 20.0

# Scenario sensor parameters (the truth the device's results are checked against).
ACCEL_BIAS_G = (0.0031, -0.0024, 0.0046)
GYRO_BIAS_DPS = (0.35, -0.42, 0.18)
MMC_HARD_IRON_G = (0.080, -0.120, 0.050)
MMC_SOFT_DIAG = (1.05, 0.95, 1.00)
BM_HARD_IRON_UT = (12.0, -9.0, 6.0)
BM_SOFT_DIAG = (1.06, 0.95, 1.02)
AZ_HEADING_DEG = 60.0  # compass heading of the flat pose for e and n
TILT_DEG = 30.0  # tip about body x for m

_SENSORS = f"""
[sensors.imu]
accel_bias_g = {list(ACCEL_BIAS_G)}
gyro_bias_dps = {list(GYRO_BIAS_DPS)}
accel_bias_rw_g_rts = 0.0
gyro_bias_rw_dps_rts = 0.0
accel_scale_error = [0.0, 0.0, 0.0]
gyro_scale_error = [0.0, 0.0, 0.0]
accel_misalignment = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
gyro_misalignment = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[sensors.bm]
hard_iron_ut = {list(BM_HARD_IRON_UT)}
soft_iron = [[{BM_SOFT_DIAG[0]}, 0.0, 0.0], [0.0, {BM_SOFT_DIAG[1]}, 0.0],
             [0.0, 0.0, {BM_SOFT_DIAG[2]}]]
misalignment = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[sensors.mmc]
hard_iron_g = {list(MMC_HARD_IRON_G)}
soft_iron = [[{MMC_SOFT_DIAG[0]}, 0.0, 0.0], [0.0, {MMC_SOFT_DIAG[1]}, 0.0],
             [0.0, 0.0, {MMC_SOFT_DIAG[2]}]]
misalignment = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
"""

_SEGMENTS = {
    # flat, pointing north, at rest: k and l
    "flat": 'kind = "still"\nduration_s = 20\nlabel = "still"',
    # one turn about z in 4 s with short ramps, looped by the device: a and b
    "turn": 'kind = "turn_z"\nturns = 1\nramp_s = 0.5\nduration_s = 4\nlabel = "cal_turn"',
    # flat at a heading: e and n (the 1 s move there is cut off below)
    "az": f'kind = "pose"\nheading_deg = {AZ_HEADING_DEG}\ndwell_s = 20\nlabel = "hold"',
    # tipped about x: m
    "tilt": f'kind = "pose"\nheading_deg = 0\ntip_a_deg = {TILT_DEG}\ndwell_s = 20\nlabel = "hold"',
}


@pytest.fixture(scope="module")
def device() -> Path:
    """The executable, built (or found up to date) by make."""
    if shutil.which("make") is None:
        pytest.fail("make is needed to build build/firmware/inclino-device")
    r = subprocess.run(["make", "-s", "firmware-host"], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, f"make firmware-host failed:\n{r.stdout}\n{r.stderr}"
    assert DEVICE.exists()
    return DEVICE


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """CSV per scenario; for the poses only the rows at rest at the final pose."""
    d = tmp_path_factory.mktemp("vd")
    design = load_design()
    out = {}
    for name, seg in _SEGMENTS.items():
        toml = d / f"{name}.toml"
        toml.write_text(
            f'name = "vd_{name}"\ndescription = "virtual device test"\nseed = 21\n'
            f"[[segment]]\n{seg}\n{_SENSORS}"
        )
        csv = write_csv(simulate(toml, design), d / f"{name}.csv")
        if name in ("az", "tilt"):
            lines = csv.read_text().splitlines()
            head = lines[0].split(",")
            ia, it = head.index("truth_azimuth_deg"), head.index("truth_tilt_deg")
            last = lines[-1].split(",")
            keep = [
                ln for ln in lines[1:]
                if abs(float(ln.split(",")[ia]) - float(last[ia])) < 1e-6
                and abs(float(ln.split(",")[it]) - float(last[it])) < 1e-6
            ]
            assert len(keep) >= 1500
            csv.write_text("\n".join([lines[0], *keep]) + "\n")
        out[name] = csv
    return out


class Device:
    """One run of inclino-device: its control channel and its terminal."""

    def __init__(self, exe: Path, scenario: Path, eeprom: Path, *extra: str) -> None:
        # --start-paused: the board powers on at `start`, once the terminal is
        # open, so that the start-up banner is not lost to the port's opening
        self.proc = subprocess.Popen(
            [str(exe), "--scenario", str(scenario), "--eeprom", str(eeprom), "--start-paused",
             *extra],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        )
        assert self.proc.stdout is not None
        first = self.proc.stdout.readline().strip()
        assert first.startswith("inclino-device: terminal on /dev/"), first
        self.tty = serial.Serial(first.split(" on ", 1)[1], timeout=READ_TIMEOUT_S)
        self.control("start")

    def control(self, line: str) -> str:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        reply = self.proc.stdout.readline().strip()
        assert reply.startswith("ok "), f"control {line!r}: {reply}"
        return reply

    def line(self) -> str:
        raw = self.tty.readline()
        assert raw.endswith(b"\n"), f"no line from the device within {READ_TIMEOUT_S} s: {raw!r}"
        return raw.decode("ascii").rstrip("\r\n")

    def command(self, letter: str, stop_after: int | None = None) -> list[str]:
        """Send one command; for a stream, stop it after stop_after sample lines.

        Returns the lines from BEGIN to END; lines before BEGIN (the banner)
        are skipped."""
        self.tty.write(f"{letter}\n".encode())
        lines: list[str] = []
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            ln = self.line()
            if not lines and not ln.startswith(f"BEGIN {letter}"):
                continue
            lines.append(ln)
            if stop_after is not None and len(lines) == stop_after + 2:
                self.tty.write(letter.encode())  # one key press stops a stream
            if ln == f"END {letter}":
                return lines
        raise AssertionError(f"command {letter}: no END within 120 s")

    def banner(self) -> list[str]:
        """Lines up to the log status line that ends the start-up banner."""
        lines = []
        while True:
            ln = self.line()
            lines.append(ln)
            if ln.startswith("INFO log "):
                return lines

    def power_off(self) -> None:
        """Pull the power: no shutdown, the process dies at once."""
        self.tty.close()
        self.proc.kill()
        self.proc.wait(10)


def results(lines: list[str]) -> dict[str, float]:
    """The key=value result lines."""
    out = {}
    for ln in lines:
        if "=" in ln and "," not in ln and not ln.startswith(("BEGIN", "END")):
            k, v = ln.split("=", 1)
            try:
                out[k] = float(v)
            except ValueError:
                pass
    return out


def table(lines: list[str]) -> dict[str, np.ndarray]:
    """The CSV block: header line after BEGIN, then the sample lines."""
    head = lines[1].split(",")
    rows = [ln.split(",") for ln in lines[2:] if ln[:1].isdigit() and "," in ln]
    data = np.array(rows, dtype=float)
    return {h: data[:, i] for i, h in enumerate(head)}


def _manifest_params() -> dict[str, dict]:
    import json

    man = json.loads((REPO / "generated" / "manifest.json").read_text())
    return {p["key"]: p for p in man["chains"]["params"]}


def write_params(dev: Device, values: dict[str, float]) -> list[str]:
    """`w`: each parameter (in its unit) as the raw integer of its format, then the
    CRC-16/CCITT-FALSE of the lines (firmware/app/README.md, command w)."""
    from inclino.verification.terminal_client import crc16_ccitt_false

    fmt = _manifest_params()
    lines = [f"{k}={round(v * 2 ** fmt[k]['frac'])}" for k, v in values.items()]
    crc = crc16_ccitt_false("".join(ln + "\n" for ln in lines).encode())
    dev.tty.write(("w\n" + "".join(ln + "\n" for ln in lines) + f"crc={crc:04X}\n").encode())
    out: list[str] = []
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        ln = dev.line()
        if not out and not ln.startswith("BEGIN w"):
            continue
        out.append(ln)
        if ln == "END w":
            return out
    raise AssertionError("w: no END within 60 s")


def path_like_device(k: dict[str, float], a: dict[str, float], b: dict[str, float],
                     f: dict[str, float], g: dict[str, float]) -> dict[str, float]:
    """The design's host-fit path (six positions, ellipse: models/fits.py) set to
    what the device's own k, a, b, f, g found: offsets and centres from (1.4)
    (1.11), unit accelerometer scales, W = diag(scale_x, scale_y, 1) (1.22). Then
    e, n and m measure the device's own method on whichever path design.toml
    selects."""
    vals: dict[str, float] = {}
    for ax in "xyz":
        vals[f"accel_calibrate.offset_{ax}_cnt"] = k[f"accel_offset_{ax}"]
        vals[f"accel_calibrate.scale_{ax}"] = 1.0
    for part, hi, si in (("mmc", a, b), ("bm", f, g)):
        for i, ax in enumerate("xyz"):
            vals[f"{part}_calibrate_matrix.c_{ax}_cnt"] = hi[f"offset_{ax}"]
            for j in range(3):
                w = (si[f"scale_{ax}"] if ax in "xy" else 1.0) if i == j else 0.0
                vals[f"{part}_calibrate_matrix.w_{i}{j}"] = w
    return vals


@pytest.fixture(scope="module")
def session(device: Path, scenarios: dict[str, Path], tmp_path_factory: pytest.TempPathFactory):
    """One device run through k, l, a, b, e, n, m, then a power cycle."""
    eeprom = tmp_path_factory.mktemp("vd_eeprom") / "eeprom.bin"
    dev = Device(device, scenarios["flat"], eeprom)
    out: dict[str, object] = {}
    try:
        out["banner"] = dev.banner()
        dev.control("status_reset")  # max_poll_us from here on
        out["k"] = dev.command("k")
        out["l"] = dev.command("l")
        dev.control(f"scenario {scenarios['turn']}")
        out["a"] = dev.command("a")
        out["b"] = dev.command("b")
        out["f"] = dev.command("f")
        out["g"] = dev.command("g")
        out["w"] = write_params(dev, path_like_device(
            *(results(out[c]) for c in "kabfg")))  # type: ignore[arg-type]
        dev.control(f"scenario {scenarios['az']}")
        out["e"] = dev.command("e", stop_after=300)
        out["n"] = dev.command("n", stop_after=300)
        dev.control(f"scenario {scenarios['tilt']}")
        out["m"] = dev.command("m", stop_after=300)
        out["s_before"] = dev.command("s")
        out["status"] = dev.control("status")
    finally:
        dev.power_off()
    dev = Device(device, scenarios["flat"], eeprom)
    try:
        out["banner_after"] = dev.banner()
        out["s_after"] = dev.command("s")
        out["l_after"] = dev.command("l")
        dev.control("quit")
        dev.proc.wait(10)
    finally:
        if dev.proc.poll() is None:
            dev.power_off()
    return out


def _max_poll_us(status_reply: str) -> int:
    return int(status_reply.rsplit("max_poll_us=", 1)[1].split()[0])


def test_no_poll_is_longer_than_a_sample_period(session):
    """app.h: app_poll never blocks longer than one sample period (10 ms at
    100 Hz), measured in simulated time with the drivers' real waits and bus
    times (MMC 3.5 ms per measurement, EEPROM writes finished by polling, the
    write cycle at its 5 ms maximum). The longest are the calibration stores
    of k, a and b (write, 5 ms write cycle, read-back: 7.9 ms), which is why
    they run in a pass of their own, not with the last sample (3.9 ms for
    the MMC)."""
    assert 0 < _max_poll_us(session["status"]) <= 10000, session["status"]


def test_start_up_finds_every_part_and_no_stored_calibration(session):
    banner = session["banner"]
    for part in ("iim42652", "mmc5633", "bm1422", "cat24m01"):
        assert f"INFO {part}=DRV_OK" in banner, banner
    assert any(ln.startswith("WARN calibration:") for ln in banner), banner


def test_k_offsets_are_the_scenario_biases(session):
    """(1.4), (1.8): the offsets are the means of 500 samples at rest; the true
    values are the biases in counts (16384 LSB/g, 65.5 LSB/dps). White noise per
    sample: accel 70 ug/sqrt(Hz) * sqrt(50 Hz) = 0.50 mg = 8.1 counts, so the
    mean of 500 has sigma 0.36 counts; gyro 0.0038 dps/sqrt(Hz) * sqrt(50 Hz) =
    1.76 counts, mean sigma 0.079. Tolerance: 4 sigma plus the offsets'
    resolution (accel 1/2 count, gyro 1/64): 2.0 and 0.4 counts."""
    d = load_design()
    r = results(session["k"])
    assert "stored=yes" in session["k"]
    for i, ax in enumerate("xyz"):
        assert abs(r[f"accel_offset_{ax}"] - ACCEL_BIAS_G[i] * d.accel.lsb_per_g) <= 2.0, ax
        assert abs(r[f"gyro_offset_{ax}"] - GYRO_BIAS_DPS[i] * d.gyro.lsb_per_dps) <= 0.4, ax
    # the 500 raw lines are the accelerometer at rest: +1 g on z plus the bias
    t = table(session["k"])
    assert len(t["i"]) == 500
    z_rest = d.accel.lsb_per_g * (1.0 + ACCEL_BIAS_G[2])
    assert abs(np.mean(t["az_raw"]) - z_rest) <= 2.0


def test_l_calibrated_values_are_raw_minus_offsets_and_read_1_g(session):
    """(1.5) cal = raw - offset on every line (printing rounds to whole accel
    counts and 1/1000 gyro counts); at rest the calibrated means are (0, 0, 1 g)
    and (0, 0, 0): tolerance 4 sigma of the difference of two 500-sample means
    (sqrt 2 * 0.36 counts) plus the offset resolution, 2.5 counts; gyro 0.5."""
    d = load_design()
    k = results(session["k"])
    t = table(session["l"])
    assert len(t["i"]) == 500
    for ax in "xyz":
        # the accelerometer of l is the design's path, before w: at its defaults
        accel_err = t[f"a{ax}_cal"] - t[f"a{ax}_raw"]
        gyro_err = t[f"g{ax}_cal"] - (t[f"g{ax}_raw"] - k[f"gyro_offset_{ax}"])
        assert np.all(np.abs(accel_err) <= 0.5 + 1e-9), ax
        assert np.all(np.abs(gyro_err) <= 1e-3 + 1e-9), ax
    want = {"x": 0.0, "y": 0.0, "z": d.accel.lsb_per_g}
    for ax in "xyz":
        offset = k[f"accel_offset_{ax}"]
        assert abs(np.mean(t[f"a{ax}_cal"]) - offset - want[ax]) <= 2.5, ax
        assert abs(np.mean(t[f"g{ax}_cal"])) <= 0.5, ax
    assert results(session["l"])["gyro_offset_apply.gz_offset_cnt"] == k["gyro_offset_z"]


def _field_counts() -> tuple[float, float, float]:
    """The flat board's true MMC offsets (1.11) and horizontal field, in counts.

    Flat and turning about z the body sees (H cos, H sin, -V) with H = F cos(dip),
    V = F sin(dip); the soft iron scales each axis; the hard iron adds. So the
    mid-range of x, y is the hard iron and z is constant: hard_z - S_zz V."""
    d = load_design()
    cpg = d.mmc5633.counts_per_gauss
    f_g = d.earth_field.total_ut / 100.0
    h = f_g * math.cos(math.radians(d.earth_field.inclination_deg)) * cpg
    v = f_g * math.sin(math.radians(d.earth_field.inclination_deg)) * cpg
    zero = d.mmc5633.zero_field_count
    return (zero + MMC_HARD_IRON_G[0] * cpg, zero + MMC_HARD_IRON_G[1] * cpg,
            zero + MMC_HARD_IRON_G[2] * cpg - MMC_SOFT_DIAG[2] * v), h  # type: ignore[return-value]


def test_a_hard_iron_offsets_are_the_scenario_hard_iron(session):
    """(1.11) offset = (max + min) / 2 of 500 samples over at least one turn.
    Truth: the scenario's hard iron (1024 counts/G, zero field 32768). The noise
    (2 mG RMS = 2 counts) moves max and min by about a sigma each: tolerance
    3 counts, about 0.8 deg of azimuth at the 208-count horizontal field."""
    r = results(session["a"])
    truth, _h = _field_counts()
    for i, ax in enumerate("xyz"):
        assert r[f"offset_{ax}"] == (r[f"max_{ax}"] + r[f"min_{ax}"]) / 2  # (1.11) itself
        assert abs(r[f"offset_{ax}"] - truth[i]) <= 3.0, (ax, r[f"offset_{ax}"], truth[i])
    assert "stored=yes" in session["a"]


def test_b_soft_iron_scales_follow_the_scenario_soft_iron(session):
    """(1.19)..(1.22) on x and y (the 2-D set): delta = (max - min) / 2, avg the
    mean of the deltas, scale = avg / delta. With soft iron (1.05, 0.95):
    scale_x = 1 / 1.05 = 0.9524, scale_y = 1 / 0.95 = 1.0526. Each delta is
    stretched by the noise at its extremes, 0 .. 3 sigma = 0 .. 6 counts of
    about 208: tolerance 0.015."""
    r = results(session["b"])
    delta = {ax: (r[f"max_{ax}"] - r[f"min_{ax}"]) / 2 for ax in "xy"}  # (1.19)
    avg = (delta["x"] + delta["y"]) / 2
    for ax in "xy":
        assert r[f"scale_{ax}"] == pytest.approx(avg / delta[ax], abs=2e-4)
    mean_diag = (MMC_SOFT_DIAG[0] + MMC_SOFT_DIAG[1]) / 2
    assert abs(r["scale_x"] - mean_diag / MMC_SOFT_DIAG[0]) <= 0.015
    assert abs(r["scale_y"] - mean_diag / MMC_SOFT_DIAG[1]) <= 0.015
    assert "stored=yes" in session["b"]


def test_f_g_bm_calibration_follows_the_scenario_bm_errors(session):
    """The same (1.11) and (1.19)..(1.22) on the BM1422 (24 LSB/uT at 14 bits):
    true offsets 24 * hard iron, z: 24 * (hard_z - S_zz V); scales from the soft
    iron (1.06, 0.95). Its noise is 0.3 uT = 7.2 counts RMS, so the bounds are
    two sigmas of the extremes' shift: 15 counts for the offsets (0.6 uT, about
    1.8 deg at the 487-count horizontal field), and 14 counts of 487 = 0.03
    for the scales."""
    d = load_design()
    lsb = 24.0  # SENSORS.md: 14-bit 24 LSB/uT
    v_ut = d.earth_field.total_ut * math.sin(math.radians(d.earth_field.inclination_deg))
    truth = (BM_HARD_IRON_UT[0] * lsb, BM_HARD_IRON_UT[1] * lsb,
             (BM_HARD_IRON_UT[2] - BM_SOFT_DIAG[2] * v_ut) * lsb)
    f, g = results(session["f"]), results(session["g"])
    for i, ax in enumerate("xyz"):
        assert f[f"offset_{ax}"] == (f[f"max_{ax}"] + f[f"min_{ax}"]) / 2
        assert abs(f[f"offset_{ax}"] - truth[i]) <= 15.0, (ax, f[f"offset_{ax}"], truth[i])
    mean_diag = (BM_SOFT_DIAG[0] + BM_SOFT_DIAG[1]) / 2
    assert abs(g["scale_x"] - mean_diag / BM_SOFT_DIAG[0]) <= 0.03
    assert abs(g["scale_y"] - mean_diag / BM_SOFT_DIAG[1]) <= 0.03
    assert "stored=yes" in session["f"] and "stored=yes" in session["g"]


def _device_azimuth(heading_deg: float) -> float:
    """The device's convention (SYSTEM.md 4.7): north = 180, east = 270."""
    return (heading_deg + 180.0) % 360.0


def test_e_compass_reads_the_true_azimuth(session):
    """(2.12) on the calibrated x, y. Truth 240 deg (heading 60). Error budget of
    the mean: the offsets' 3 counts on the 208-count field (0.8 deg) plus the
    scales' 1.5 % (0.4 deg) plus the fixed-point bound (0.05 deg): 1.5 deg. Each
    sample adds noise 2 counts / 208 = 0.55 deg sigma: 5 sigma + 1.5 = 4.5 deg."""
    t = table(session["e"])
    assert len(t["i"]) >= 300
    want = _device_azimuth(AZ_HEADING_DEG)
    az = t["azimuth_deg"]
    assert abs(np.mean(az) - want) <= 1.5
    assert np.max(np.abs(az - want)) <= 4.5
    # (2.12) itself on the printed calibrated values, in the device's convention
    from_xy = (180.0 - np.degrees(np.arctan2(t["mx_cal"], t["my_cal"]))) % 360.0
    assert np.max(np.abs(from_xy - az)) <= 0.1


def test_n_filter_follows_the_compass_and_the_gyro_holds_still(session):
    """At rest the complementary filter (4.8) settles on the MMC azimuth: the same
    1.5 deg budget as e for its mean over the last half. The gyro azimuths
    (2.9)/(2.10) integrate the calibrated rate: the residual bias after k
    (<= 0.4 counts = 0.006 dps) and the noise's random walk (about 0.01 deg over
    these samples) keep them within 0.1 deg of where they started, and the two
    rules agree at rest within 0.05 deg."""
    t = table(session["n"])
    assert len(t["i"]) >= 300
    want = _device_azimuth(AZ_HEADING_DEG)
    half = len(t["i"]) // 2
    assert abs(np.mean(t["cf_azimuth_deg"][half:]) - want) <= 1.5
    assert abs(np.mean(t["mmc_azimuth_deg"]) - want) <= 1.5
    for col in ("gyro_rect_deg", "gyro_trap_deg"):
        assert np.ptp(t[col]) <= 0.1, col
    assert np.max(np.abs(t["gyro_rect_deg"] - t["gyro_trap_deg"])) <= 0.05


def test_m_tilt_reads_the_true_tilt(session):
    """(2.7) tilt = atan2(sqrt(x^2 + y^2), z) of the calibrated accelerometer.
    Truth 30 deg. Per sample the noise (8 counts of 16384) moves it by about
    0.03 deg, the offsets' error (2 counts) by 0.01, the fixed-point bound is
    0.05: the mean within 0.1 deg, every sample within 0.25 deg."""
    t = table(session["m"])
    assert len(t["i"]) >= 300
    assert abs(np.mean(t["tilt_deg"]) - TILT_DEG) <= 0.1
    assert np.max(np.abs(t["tilt_deg"] - TILT_DEG)) <= 0.25
    from_xyz = np.degrees(np.arctan2(np.hypot(t["ax_cal"], t["ay_cal"]), t["az_cal"]))
    assert np.max(np.abs(from_xyz - t["tilt_deg"])) <= 0.06


def test_the_stored_calibration_survives_a_power_cycle(session):
    """After the power is pulled the device starts from the EEPROM image: it
    says so, and prints the very values k, a, b, f and g stored."""
    after = session["banner_after"]
    assert any(ln.startswith("INFO calibration loaded from eeprom") for ln in after), after
    before, again = results(session["s_before"]), results(session["s_after"])
    k, a, b, fr, g = (results(session[c]) for c in "kabfg")
    for ax in "xyz":
        assert again[f"accel_offset_apply.a{ax}_offset_cnt"] == pytest.approx(
            k[f"accel_offset_{ax}"], abs=1e-4)
        assert again[f"gyro_offset_apply.g{ax}_offset_cnt"] == pytest.approx(
            k[f"gyro_offset_{ax}"], abs=1e-4)
        assert again[f"mmc_calibrate.offset_{ax}_cnt"] == pytest.approx(a[f"offset_{ax}"],
                                                                        abs=1e-2)
        assert again[f"bm_calibrate.offset_{ax}_cnt"] == pytest.approx(fr[f"offset_{ax}"],
                                                                       abs=1e-2)
    for ax in "xy":
        assert again[f"mmc_calibrate.scale_{ax}"] == pytest.approx(b[f"scale_{ax}"], abs=1e-4)
        assert again[f"bm_calibrate.scale_{ax}"] == pytest.approx(g[f"scale_{ax}"], abs=1e-4)
    assert "stored=yes" in session["w"]
    assert {key: before[key] for key in before if key != "generation"} == {
        key: again[key] for key in again if key != "generation"
    }
    # and the calibration in use after the restart is the stored one
    assert results(session["l_after"])["gyro_offset_apply.gz_offset_cnt"] == k["gyro_offset_z"]


def test_bad_control_input_is_named(device, scenarios, tmp_path):
    dev = Device(device, scenarios["flat"], tmp_path / "e.bin")
    try:
        assert dev.proc.stdin is not None and dev.proc.stdout is not None
        dev.proc.stdin.write("fault imu melted\n")
        dev.proc.stdin.flush()
        assert "unknown fault 'melted'" in dev.proc.stdout.readline()
        dev.control("fault mmc wrong_id")
        dev.control("quit")
        assert dev.proc.wait(10) == 0
    finally:
        if dev.proc.poll() is None:
            dev.power_off()
    bad = subprocess.run([str(device), "--scenario", str(tmp_path / "missing.csv")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "missing.csv: cannot open" in bad.stderr
    (tmp_path / "short.bin").write_bytes(b"\xff" * 100)
    bad = subprocess.run([str(device), "--eeprom", str(tmp_path / "short.bin")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "100 bytes" in bad.stderr


def test_a_fault_at_start_up_names_the_part(device, scenarios, tmp_path):
    """Wrong identity on the MMC: the banner reports that part and only it."""
    dev = Device(device, scenarios["flat"], tmp_path / "e.bin", "--fault", "mmc:wrong_id")
    try:
        banner = dev.banner()
        assert "ERR mmc5633=DRV_ERR_IDENTITY" in banner, banner
        assert "INFO iim42652=DRV_OK" in banner and "INFO bm1422=DRV_OK" in banner
    finally:
        dev.power_off()


def _status(dev: Device) -> dict[str, int]:
    reply = dev.control("status")
    return {k: int(v) for k, v in (f.split("=") for f in reply.split()[2:])}


def _until(dev: Device, what: str, pred, timeout_s: float = 15.0) -> dict[str, int]:
    deadline = time.monotonic() + timeout_s
    while True:
        st = _status(dev)
        if pred(st):
            return st
        assert time.monotonic() < deadline, f"{what}: not reached, last status {st}"
        time.sleep(0.05)


def _leds(st: dict[str, int]) -> tuple[int, int, int]:
    return st["led_green"], st["led_red"], st["led_blue"]


def test_battery_mode_button_low_battery_and_usb_wake(device, scenarios, tmp_path):
    """SYSTEM.md 3.1/3.3 through the host controls: on battery the device starts
    the compass (green); the button cycles gyro azimuth (red), tilt (blue),
    compass; under 3.0 V it turns the sensors off and sleeps; USB wakes it into
    the terminal, where `o` shows the records logged on battery. The tilt
    records of the flat board read the uncalibrated accelerometer (battery mode
    calibrates only the gyro): its bias (3.1, -2.4) mg tilts it by
    atan(3.9 mg / 1 g) = 0.22 deg, so they must lie within 0.5 deg of 0."""
    # paced at 50x real time: the log (8160 records, one per 0.1 s) must not
    # fill before the tilt mode has logged
    dev = Device(device, scenarios["flat"], tmp_path / "e.bin", "--usb", "0", "--speed", "50")
    try:
        # the rest calibration (500 samples, 5 s, green blinking) comes first
        st = _until(dev, "compass", lambda s: s["app_state"] == 1 and s["t_ms"] > 6000
                    and _leds(s) == (1, 0, 0))
        assert st["sensor_power"] == 1
        dev.control("press")
        _until(dev, "gyro azimuth", lambda s: _leds(s) == (0, 1, 0))
        dev.control("press")
        _until(dev, "tilt", lambda s: _leds(s) == (0, 0, 1))
        time.sleep(0.2)  # some tilt records
        # compass, gyro azimuth and tilt with logging all ran: one sample period at most
        assert 0 < _max_poll_us(dev.control("status")) <= 10000
        dev.control("battery_mv 2900")
        st = _until(dev, "low power", lambda s: s["low_power"] == 1)
        assert st["sensor_power"] == 0 and _leds(st) == (0, 0, 0) and st["app_state"] == 2
        dev.control("usb 1")
        st = _until(dev, "terminal after USB", lambda s: s["app_state"] == 0)
        assert st["sensor_power"] == 1 and st["low_power"] == 0
        log = dev.command("o")
    finally:
        dev.power_off()
    rows = [ln.split(",") for ln in log[2:] if ln[:1].isdigit()]
    types = {r[2] for r in rows}
    assert {"compass", "gyro_azimuth", "tilt"} <= types, types
    tilts = [float(r[4]) for r in rows if r[2] == "tilt"]
    assert tilts and max(abs(t) for t in tilts) <= 0.5
    assert "torn_skipped=0" in log


def test_a_failing_part_is_reported_by_the_command_and_recovers(device, scenarios, tmp_path):
    """The MMC stops answering (after start-up): `a` ends with an ERR line that
    names the part and the driver's result and stores nothing; with the fault
    cleared the same command runs to its result. (The fault is set before the
    command, not during it: at full speed a command's 5 simulated seconds may
    pass before a control line arrives.)"""
    dev = Device(device, scenarios["turn"], tmp_path / "e.bin")
    try:
        dev.banner()
        dev.control("fault mmc nack")
        lines = dev.command("a")
        errs = [ln for ln in lines if ln.startswith("ERR ")]
        assert errs and errs[0].startswith("ERR mmc5633 DRV_ERR_BUS"), lines
        assert "stored=yes" not in lines
        dev.control("clear mmc")
        again = dev.command("a")
        assert "stored=yes" in again and not [ln for ln in again if ln.startswith("ERR")]
    finally:
        dev.power_off()


def test_p_erases_step_by_step_within_a_sample_period(device, scenarios, tmp_path):
    """`p` erases the whole CAT24M01 one write cycle per app_poll (32 bytes:
    35 bytes on the bus at 400 kHz, 0.8 ms, plus the 5 ms write cycle ended by
    acknowledge polling), so no app_poll passes the 10 ms sample period (a
    whole 256-byte page would take 10.9 ms). Meanwhile the red LED is on and
    other input gets the busy error; progress every 64 pages; afterwards the
    log reads empty, also after a power cycle, and the calibration in use
    (from k) is back in the EEPROM."""
    eeprom = tmp_path / "e.bin"
    dev = Device(device, scenarios["flat"], eeprom, "--usb", "0", "--speed", "50")
    try:
        _until(dev, "logging", lambda s: s["t_ms"] > 6000 and s["eeprom_write_cycles"] >= 20)
        dev.control("usb 1")
        _until(dev, "terminal after USB", lambda s: s["app_state"] == 0)
        dev.control("speed max")
        k = dev.command("k")
        assert "stored=yes" in k
        before = results(dev.command("o"))
        assert before["records"] >= 19, before
        # paced so that the erase (about 28 s simulated) lasts about 1.4 s
        dev.control("speed 20")
        dev.control("status_reset")
        dev.tty.write(b"p\n")
        lines = []
        while not lines or not lines[-1].startswith("BEGIN p"):
            lines.append(dev.line())
        assert lines[-1] == "BEGIN p eeprom_erase pages=512", lines
        lines = lines[-1:]
        dev.tty.write(b"s\n")
        during = _status(dev)
        while lines[-1] != "END p":
            lines.append(dev.line())
        after = _status(dev)
        assert during["led_red"] == 1, during
        assert after["led_red"] == 0, after
        assert 0 < after["max_poll_us"] <= 10000, after
        assert "ERR busy: 's' ignored while 'p' runs" in lines, lines
        assert not [ln for ln in lines if ln.startswith("BEGIN s")]
        progress = [int(ln.split("=")[1]) for ln in lines if ln.startswith("erased_pages=")]
        assert progress == [64, 128, 192, 256, 320, 384, 448, 512], lines
        assert lines[-4:] == ["erase=ok", "erased_pages=512", "calibration_rewritten=yes", "END p"]
        dev.control("speed max")
        o = results(dev.command("o"))
        assert o["records"] == 0 and o["slots_used"] == 0 and o["torn_skipped"] == 0, o
        s_now = dev.command("s")
        assert "calibration_source=eeprom" in s_now, s_now
    finally:
        dev.power_off()
    dev = Device(device, scenarios["flat"], eeprom)
    try:
        banner = dev.banner()
        assert any(ln.startswith("INFO calibration loaded from eeprom") for ln in banner), banner
        again, kr = results(dev.command("s")), results(k)
        for ax in "xyz":
            assert again[f"accel_offset_apply.a{ax}_offset_cnt"] == pytest.approx(
                kr[f"accel_offset_{ax}"], abs=1e-4)
            assert again[f"gyro_offset_apply.g{ax}_offset_cnt"] == pytest.approx(
                kr[f"gyro_offset_{ax}"], abs=1e-4)
        o = results(dev.command("o"))
        assert o["records"] == 0 and o["slots_used"] == 0, o
    finally:
        dev.power_off()


def test_power_lost_during_a_log_write_leaves_the_earlier_records(device, scenarios, tmp_path):
    """Battery logging; the power fails in the middle of a record's page write
    (7 of its bytes reach the array) and the board dies. After the restart on
    the same EEPROM image `o` skips the torn record and every earlier one is
    there, their sequence numbers without a gap."""
    eeprom = tmp_path / "e.bin"
    dev = Device(device, scenarios["flat"], eeprom, "--usb", "0", "--speed", "50")
    try:
        _until(dev, "logging", lambda s: s["t_ms"] > 6000 and s["eeprom_write_cycles"] >= 20)
        dev.control("fault eeprom power_loss 7")
        time.sleep(0.3)  # 15 s simulated: the next record write tears
    finally:
        dev.power_off()
    dev = Device(device, scenarios["flat"], eeprom)
    try:
        log = dev.command("o")
    finally:
        dev.power_off()
    r = results(log)
    rows = [ln.split(",") for ln in log[2:] if ln[:1].isdigit()]
    assert r["torn_skipped"] == 1, log[-8:]
    assert len(rows) >= 19 and r["records"] == len(rows)
    seqs = [int(x[1]) for x in rows]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))


def test_realtime_paces_by_the_clock_while_control_commands_arrive(device, scenarios, tmp_path):
    """--realtime holds simulated time to the wall clock even while control
    commands arrive as fast as they are answered (here `status`, during a
    `p`): a wait that ended on any input ran the simulation unpaced (17 s
    simulated in 3 s of wall time)."""
    dev = Device(device, scenarios["flat"], tmp_path / "e.bin", "--realtime")
    try:
        dev.banner()
        dev.tty.write(b"p\n")
        t0, w0 = _status(dev)["t_ms"], time.monotonic()
        n = 0
        while time.monotonic() - w0 < 1.5:
            _status(dev)
            n += 1
        t1, w1 = _status(dev)["t_ms"], time.monotonic()
        sim_s, wall_s = (t1 - t0) / 1000.0, w1 - w0
        assert n > 100, n  # the control traffic really was there
        assert sim_s <= wall_s * 1.1 + 0.05, (sim_s, wall_s, n)
        assert sim_s >= wall_s * 0.5, (sim_s, wall_s, n)  # and time did go on
    finally:
        dev.power_off()


def test_r_resets_one_slot_per_pass_within_a_sample_period(device, scenarios, tmp_path):
    """`r` invalidates the two calibration slots in two passes (one write
    cycle each, the slot not in use first): no app_poll passes 10 ms (both in
    one pass took 10.39 ms). Stored twice first, so that both slots hold a
    block."""
    dev = Device(device, scenarios["flat"], tmp_path / "e.bin")
    try:
        dev.banner()
        for _ in range(2):
            k = dev.command("k")
            assert "stored=yes" in k, k[-6:]
        dev.control("status_reset")
        r = dev.command("r")
        assert r[-3:] == ["reset=ok", "calibration_source=defaults_none_stored", "END r"], r
        assert 0 < _max_poll_us(dev.control("status")) <= 10000
        s = results(dev.command("s"))
        assert s["generation"] == 0, s
    finally:
        dev.power_off()


def test_pasted_commands_answer_busy_after_the_begin(device, scenarios, tmp_path):
    """`k` and `l` pasted at once: BEGIN k comes first, then the busy error
    for `l` (the input waits until the running command's BEGIN is out); a
    letter with trailing blanks past the 32-byte limit still runs."""
    dev = Device(device, scenarios["flat"], tmp_path / "e.bin")
    try:
        dev.banner()
        dev.tty.write(b"k\nl\n")
        lines = []
        while not lines or lines[-1] != "END k":
            lines.append(dev.line())
        assert lines[0].startswith("BEGIN k"), lines[:3]
        assert "ERR busy: 'l' ignored while 'k' runs" in lines[1:], lines[:3]
        dev.tty.write(b"s" + b" " * 40 + b"\r\n")
        first = dev.line()
        assert first == "BEGIN s calibration_print", first
    finally:
        dev.power_off()


def test_a_failed_log_write_hides_no_record_after_a_restart(device, scenarios, tmp_path):
    """Battery logging with the EEPROM refusing every write for 120 ms after
    31 write cycles (one append fails): the appends after it go on, a
    restart finds every record `o` showed before it (none hidden, none
    overwritten), and each power-up starts with a power_up marker."""
    eeprom = tmp_path / "e.bin"
    dev = Device(device, scenarios["flat"], eeprom, "--usb", "0", "--speed", "5")
    try:
        _until(dev, "31 write cycles", lambda s: s["eeprom_write_cycles"] >= 31, 30.0)
        dev.control("fault eeprom nack")
        time.sleep(0.024)  # 120 ms simulated at speed 5
        dev.control("clear eeprom")
        _until(dev, "60 write cycles", lambda s: s["eeprom_write_cycles"] >= 60, 30.0)
        dev.control("usb 1")
        _until(dev, "terminal", lambda s: s["app_state"] == 0)
        dev.control("speed max")
        before = dev.command("o")
    finally:
        dev.power_off()
    rb = results(before)
    rows = [ln for ln in before if ln[:1].isdigit()]
    assert rb["records"] >= 55 and rb["gaps_skipped"] == 0, rb
    assert rows[0].split(",")[2] == "power_up", rows[:2]
    dev = Device(device, scenarios["flat"], eeprom)
    try:
        dev.banner()
        after = dev.command("o")
    finally:
        dev.power_off()
    ra = results(after)
    assert ra["slots_used"] == rb["slots_used"] and ra["records"] == rb["records"], (ra, rb)
    assert [ln for ln in after if ln[:1].isdigit()] == rows
    seqs = [int(ln.split(",")[1]) for ln in rows]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    lost = seqs[-1] - seqs[0] + 1 - len(seqs)  # sequence numbers spent by failed appends
    assert 1 <= lost <= 2, seqs
