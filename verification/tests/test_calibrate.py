"""The guided host calibration (verification/calibrate.py, ``inclino device calibrate``)
against the virtual device, on a scenario with strong hard and soft iron (x-y
coupled) and a misaligned accelerometer with offsets and scale errors
(verification/vdevice.py STRONG_ERRORS). The fitted values are checked against
those sensor errors; the refusals (too little coverage, a board that moves, the
wrong face) against scenarios that cause them."""

from __future__ import annotations

import binascii
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from inclino.models.design import load_design
from inclino.verification import calibrate as C
from inclino.verification import device_accuracy as A
from inclino.verification import params as P
from inclino.verification import terminal_client as tc
from inclino.verification.vdevice import VirtualDevice, build, scenario_csv

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def csvs(tmp_path_factory) -> dict[str, Path]:
    build()
    d = tmp_path_factory.mktemp("cal")
    out = A.calibration_scenarios(d)
    # a slow turn: an eighth of a turn per 500-sample batch
    out["slow_turn"] = scenario_csv(d, "slow_turn", 'kind = "turn_z"\nturns = 1\nramp_s = 0.5\n'
                                    'duration_s = 40\nlabel = "cal_turn"')
    return out


class ScenarioGuide:
    """The user's part, played by swapping the virtual device's scenario."""

    def __init__(self, dev: VirtualDevice, csvs: dict[str, Path],
                 override: dict[str, str] | None = None) -> None:
        self.dev, self.csvs, self.override = dev, csvs, override or {}
        self.asked: list[str] = []
        self.said: list[str] = []
        self.shares: list[float] = []

    def ask(self, step: str, text: str) -> None:
        self.asked.append(step)
        key = self.override.get(step, "turn" if step.startswith(("turn", "device_")) else step)
        self.dev.control(f"scenario {self.csvs[key]}")

    def say(self, text: str) -> None:
        self.said.append(text)

    def coverage(self, part: str, share: float) -> None:
        self.shares.append(share)


@pytest.fixture
def dev(csvs, tmp_path):
    d = VirtualDevice(csvs["flat"], tmp_path / "eeprom.bin", tmp_path / "tty")
    yield d
    d.kill()


def test_host_fit_recovers_the_scenario_errors(dev, csvs, tmp_path):
    design = load_design()
    guide = ScenarioGuide(dev, csvs)
    with tc.open_port(dev.port) as c:
        gen0 = c.command("s").value("generation")
        cal = C.calibrate(c, guide, design, dry_run=True, plot_path=tmp_path / "cal.png")
        assert c.command("s").value("generation") == gen0  # dry run: nothing stored
    assert guide.asked == ["turn_mmc", "turn_bm", "face_x+", "face_x-", "face_y+", "face_y-",
                           "face_z+", "face_z-"]
    assert guide.shares[-1] >= C.MIN_COVERAGE and min(guide.shares) < guide.shares[-1]
    v = cal.values
    # MMC: 1024 counts/G about the zero-field count 32768, hard iron (0.15, -0.20) G
    assert abs(v["mmc_calibrate_matrix.c_x_cnt"] - (32768 + 0.150 * 1024)) < 2.0
    assert abs(v["mmc_calibrate_matrix.c_y_cnt"] - (32768 - 0.200 * 1024)) < 2.0
    # W undoes the coupled soft iron: W S is a multiple of the identity
    for part, s in (("mmc", [[1.10, 0.08], [0.08, 0.90]]), ("bm", [[1.08, -0.06], [-0.06, 0.93]])):
        w = np.array([[v[f"{part}_calibrate_matrix.w_{i}{j}"] for j in range(2)] for i in range(2)])
        ws = w @ np.array(s)
        assert abs(ws[0, 1]) < 0.01 * ws[0, 0] and abs(ws[1, 0]) < 0.01 * ws[0, 0], ws
        assert abs(ws[1, 1] / ws[0, 0] - 1) < 0.01, ws
    # BM: 24 LSB/uT at 14 bits, hard iron (15, -10) uT
    assert abs(v["bm_calibrate_matrix.c_x_cnt"] - 15.0 * 24) < 6.0
    assert abs(v["bm_calibrate_matrix.c_y_cnt"] + 10.0 * 24) < 6.0
    # accelerometer: offsets = bias * 16384 LSB/g, scales = 1 / (1 + scale error)
    for i, a in enumerate("xyz"):
        assert abs(v[f"accel_calibrate.offset_{a}_cnt"] - [0.020, -0.015, 0.030][i] * 16384) < 3
        assert abs(v[f"accel_calibrate.scale_{a}"] - 1 / (1 + [0.020, -0.015, 0.010][i])) < 2e-3
        assert abs(v[f"gyro_offset_apply.g{a}_offset_cnt"] - [0.35, -0.42, 0.18][i] * 65.5) < 0.3
    r = cal.residuals
    for part in ("mmc", "bm"):
        assert r[part]["radius_rms_pct_after"] < r[part]["radius_rms_pct_before"] / 10
        assert r[part]["heading_rms_deg_after"] < 1.0
        assert r[part]["heading_sys_deg_after"] < 0.4 < r[part]["heading_sys_deg_before"]
    assert r["accel"]["g_rms_mg_after"] < r["accel"]["g_rms_mg_before"] / 10
    # raw values: nearest, ties to even, in the manifest's formats
    fm = P.param_formats()
    for k, x in v.items():
        assert cal.raw[k] == round(x * 2 ** fm[k].frac)
    assert (tmp_path / "cal.png").stat().st_size > 20000


def test_too_little_coverage_is_refused(dev, csvs):
    guide = ScenarioGuide(dev, csvs, {"turn_mmc": "slow_turn"})
    with tc.open_port(dev.port) as c, pytest.raises(C.CalibrationError) as e:
        C.calibrate(c, guide, load_design(), dry_run=True, max_batches=2)
    msg = str(e.value)
    assert msg.startswith("MMC5633: the turn covers ") and "in 2 batches" in msg
    share = int(re.search(r"covers (\d+)%", msg).group(1))  # type: ignore[union-attr]
    # 2 x 500 samples of one turn in 39 s (plus its ramp): 92 deg, 26 % of the circle;
    # about the centre of the arc's own min/max box the arc looks up to twice as wide
    assert 20 <= share <= 55, msg


def test_a_board_that_moves_on_a_face_is_asked_again_then_refused(dev, csvs):
    guide = ScenarioGuide(dev, csvs, {"face_y+": "turn"})
    with tc.open_port(dev.port) as c, pytest.raises(C.CalibrationError) as e:
        C.calibrate(c, guide, load_design(), dry_run=True)
    assert guide.asked.count("face_y+") == 3
    assert "face y+: no still batch on the face in 3 tries (the board moved (gyro_z spread" \
        in str(e.value)
    assert any("the board moved" in s for s in guide.said)


def test_the_wrong_face_is_named(dev, csvs):
    guide = ScenarioGuide(dev, csvs, {"face_x-": "face_z+"})
    with tc.open_port(dev.port) as c, pytest.raises(C.CalibrationError) as e:
        C.calibrate(c, guide, load_design(), dry_run=True)
    assert "the board is not on face x- (reads x=+0.0" in str(e.value)


def test_cli_dry_run_follows_the_prompts(csvs, tmp_path):
    """`inclino device calibrate` as a user runs it: each '>>>' prompt is answered by
    moving the virtual board (scenario swap) and pressing Enter."""
    dev = VirtualDevice(csvs["flat"], tmp_path / "eeprom.bin", tmp_path / "tty")
    try:
        cli = subprocess.Popen(
            [sys.executable, "-m", "inclino", "device", "calibrate", "--port", dev.port,
             "--dry-run", "--plot", str(tmp_path / "c.png"), "--json", str(tmp_path / "c.json")],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert cli.stdout is not None and cli.stdin is not None
        out = []
        for ln in cli.stdout:
            out.append(ln)
            m = re.search(r"\(face ([xyz][+-])\)", ln)
            if ln.startswith(">>> "):
                dev.control(f"scenario {csvs['face_' + m.group(1)] if m else csvs['turn']}")
                cli.stdin.write("\n")
                cli.stdin.flush()
        assert cli.wait(60) == 0, "".join(out) + cli.stderr.read()  # type: ignore[union-attr]
    finally:
        dev.kill()
    text = "".join(out)
    assert sum(ln.startswith(">>> ") for ln in out) == 8
    assert "mmc   turn: " in text and "expected heading error (RMS)" in text
    assert "dry run: nothing written to the board" in text
    assert (tmp_path / "c.png").exists()
    import json

    j = json.loads((tmp_path / "c.json").read_text())
    assert j["readback_equal"] is None and j["raw"]["accel_calibrate.scale_x"] > 0


# --- verification/params.py ---------------------------------------------------------


def test_param_formats_match_the_generated_c_table():
    """The host's raw ranges and fraction bits equal INC_PARAMS of generated/inc_chains.c
    (written by codegen from the IR, read here from the C text)."""
    fm = P.param_formats()
    c = (REPO / "generated" / "inc_chains.c").read_text()
    rows = re.findall(r'\{"([a-z_]+\.[a-z_0-9]+)", \(uint16_t\)offsetof\([^)]*\), (\d)u, (\d+)u, '
                      r'\d+u, UINT32_C\((\d+)\), UINT32_C\((\d+)\)\}', c)
    assert len(rows) == len(fm) > 40
    ctypes = ["int16_t", "uint16_t", "int32_t", "uint32_t"]
    for key, ct, frac, lo, hi in rows:
        f = fm[key]
        signed = not ctypes[int(ct)].startswith("u")

        def s(x: int, signed: bool = signed) -> int:  # uint32 bits, two's complement
            return x - (1 << 32) if signed and x >= 1 << 31 else x

        assert (f.ctype, f.frac, f.lo, f.hi) == (ctypes[int(ct)], int(frac), s(int(lo)),
                                                 s(int(hi))), key


def test_to_raw_is_nearest_ties_to_even_and_refuses_out_of_range():
    fm = P.param_formats()
    f = fm["accel_calibrate.offset_x_cnt"]  # sQ13.2: quarter counts
    assert f.to_raw(1.125) == 4 and f.to_raw(1.375) == 6 and f.to_raw(-1.125) == -4
    with pytest.raises(P.ParamError, match=r"accel_calibrate.scale_x: 1.2 is outside its range "
                                           r"\[0.900024, 1.09998\]"):
        fm["accel_calibrate.scale_x"].to_raw(1.2)
    with pytest.raises(P.ParamError, match=r"no\.such: no such parameter"):
        P.to_raw_params({"no.such": 1.0}, fm)


def test_write_lines_carry_the_crc_of_the_key_value_lines():
    lines = P.write_lines({"accel_calibrate.scale_x": 32768, "gyro_offset_apply.gz_offset_cnt": -5})
    body = b"accel_calibrate.scale_x=32768\ngyro_offset_apply.gz_offset_cnt=-5\n"
    assert lines[:2] == ["accel_calibrate.scale_x=32768", "gyro_offset_apply.gz_offset_cnt=-5"]
    assert lines[2] == f"crc={binascii.crc_hqx(body, 0xFFFF):04X}"  # CCITT-FALSE: init 0xFFFF


def test_read_back_names_every_difference():
    rb = P.ReadBack({"a.x": 1, "a.y": -2, "a.z": 3}, {"a.x": "1", "a.y": "-3"})
    assert not rb.equal and rb.mismatches == [("a.y", -2, "-3"), ("a.z", 3, None)]
    assert P.ReadBack({"a.x": 1}, {"a.x": "1", "b": "x"}).equal


def test_method_device_runs_the_boards_own_calibrations(dev, csvs):
    guide = ScenarioGuide(dev, csvs, {"device_k": "flat"})
    with tc.open_port(dev.port) as c:
        out = C.calibrate_on_device(c, guide)
    assert guide.asked == ["device_k", "device_a", "device_b", "device_f", "device_g"]
    for letter in "kabfg":
        assert out[letter].complete and out[letter].value("stored") == "yes", letter
    # the device's (1.11) on the strong hard iron: (max + min) / 2 near 32768 + 0.15 * 1024
    assert abs(float(out["a"].value("offset_x")) - (32768 + 0.150 * 1024)) < 15
    assert out["s"].value("calibration_source") == "eeprom"

