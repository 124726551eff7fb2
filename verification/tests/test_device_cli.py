"""``inclino device ports|run|record|log|erase-log|reset-calibration`` on the virtual device.

Each test starts its own virtual device (build/firmware/inclino-device, running
as fast as the host allows) on a scenario at rest with its EEPROM image, and
runs the command through ``inclino.cli.main`` like a user would."""

from __future__ import annotations

import os
import pty
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from inclino.verification import terminal_client as tc
from inclino.verification.vdevice import VirtualDevice, build

from inclino.cli import main

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def still_csv(tmp_path_factory) -> Path:
    from inclino.models.design import load_design
    from inclino.models.simulate import simulate, write_csv

    build()
    d = tmp_path_factory.mktemp("devcli")
    toml = d / "still.toml"
    toml.write_text('name = "devcli_still"\ndescription = "device cli test"\nseed = 5\n'
                    '[[segment]]\nkind = "still"\nduration_s = 8\nlabel = "still"\n')
    return write_csv(simulate(toml, load_design()), d / "still.csv")


@pytest.fixture
def vdev(still_csv, tmp_path):
    dev = VirtualDevice(still_csv, tmp_path / "eeprom.bin", tmp_path / "tty")
    yield dev
    dev.kill()


def inclino(*argv: str) -> int:
    return main(list(argv))


def test_ports_finds_the_virtual_device_and_tells_a_stranger(vdev, capsys):
    master, slave = pty.openpty()  # a port nobody answers on
    stranger = os.ttyname(slave)
    try:
        assert inclino("device", "ports", "--also", vdev.port, "--also", stranger,
                       "--timeout", "1") == 0
    finally:
        os.close(master)
        os.close(slave)
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.startswith(vdev.port))
    assert line.split()[1] == "inclino" and "calibration_source=" in line
    line = next(ln for ln in out.splitlines() if ln.startswith(stranger))
    assert line.split()[1] == "-" and "no inclino reply" in line


def test_run_writes_json_and_csv(vdev, tmp_path, capsys):
    s_json = str(tmp_path / "s.json")
    assert inclino("device", "run", "s", "--port", vdev.port, "--out", s_json) == 0
    import json

    j = json.loads((tmp_path / "s.json").read_text())
    assert j["complete"] and j["name"] == "calibration_print"
    keys = [r["key"] for r in j["results"]]
    assert "mmc_calibrate_matrix.c_x_cnt" in keys and "generation" in keys
    assert inclino("device", "run", "k", "--port", vdev.port, "--out", str(tmp_path / "k.csv"),
                   "--quiet") == 0
    lines = (tmp_path / "k.csv").read_text().splitlines()
    assert lines[0] == "i,ax_raw,ay_raw,az_raw,gx_raw,gy_raw,gz_raw" and len(lines) == 501
    assert "stored=yes" in capsys.readouterr().out


def test_run_stream_stops_after_the_samples_asked(vdev, tmp_path, capsys):
    assert inclino("device", "run", "m", "--port", vdev.port, "--samples", "40",
                   "--out", str(tmp_path / "m.csv"), "--quiet") == 0
    rows = (tmp_path / "m.csv").read_text().splitlines()[1:]
    assert len(rows) >= 40
    assert int(rows[-1].split(",")[0]) == len(rows) - 1  # nothing dropped, nothing out of order


def test_run_err_is_exit_1_with_the_device_message(vdev, capsys):
    assert inclino("device", "run", "q", "--port", vdev.port) == 1
    assert "unknown command 'q'" in capsys.readouterr().err


def test_run_help_lists_every_command(vdev, capsys):
    assert inclino("device", "run", "?", "--port", vdev.port) == 0
    out = capsys.readouterr().out
    for letter in "abcdefghijklmnopsrwtx?":
        assert any(ln.startswith(f"{letter},") for ln in out.splitlines()), letter


def test_wrong_port_is_exit_2_naming_it(tmp_path, capsys):
    bad = str(tmp_path / "ttyNOPE")
    assert inclino("device", "run", "s", "--port", bad, "--timeout", "1") == 2
    assert f"cannot open serial port {bad}" in capsys.readouterr().err


def test_not_an_inclino_board_is_a_timeout_naming_the_command(capsys):
    master, slave = pty.openpty()
    try:
        assert inclino("device", "run", "s", "--port", os.ttyname(slave), "--timeout", "0.5") == 2
    finally:
        os.close(master)
        os.close(slave)
    err = capsys.readouterr().err
    assert "no complete line within 0.5 s" in err and "command 's': no BEGIN" in err


def test_device_killed_mid_transfer_keeps_the_rows_received(still_csv, tmp_path):
    """The device at 1x speed (a 500-sample batch takes 5 s), killed 1 s into `l`."""
    dev = VirtualDevice(still_csv, tmp_path / "eeprom.bin", tmp_path / "tty", "--speed", "1")
    out = tmp_path / "l.csv"
    cli = subprocess.Popen([sys.executable, "-m", "inclino", "device", "run", "l", "--port",
                            dev.port, "--out", str(out), "--timeout", "2", "--quiet"],
                           stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60.0
    while "led_red=1" not in dev.control("status"):  # the batch has begun
        assert time.monotonic() < deadline and cli.poll() is None, "l never started"
        time.sleep(0.05)
    time.sleep(1.0)  # about 100 samples at 1x
    dev.kill()
    _, err = cli.communicate(timeout=30)
    assert cli.returncode == 2, err
    assert "went away" in err or "no complete line" in err, err
    rows = out.read_text().splitlines()
    assert rows[0].startswith("i,ax_raw") and 10 < len(rows) - 1 < 500, len(rows)
    assert "complete=False" in err


# --- log ------------------------------------------------------------------------------


def _record(type_: int, index: int, bam: int, seq: int, t_ms: int) -> bytes:
    body = struct.pack("<BBHHII", type_, 0xA1, index, bam, seq, t_ms)
    return body + struct.pack("<H", tc.crc16_ccitt_false(body))


def test_log_reads_typed_columns_counts_torn_and_splits_power_ups(still_csv, tmp_path, capsys):
    """An EEPROM image written here as app_log.h lays it out: 5 compass records,
    a torn one (its CRC broken), then 3 tilt records whose time restarts (a
    second power-up)."""
    img = bytearray(b"\xff" * 131072)
    recs = [_record(1, i, (16384 * i) % 65536, i, 100 * i) for i in range(5)]
    torn = bytearray(_record(1, 5, 0, 5, 500))
    torn[15] ^= 0x5A
    recs.append(bytes(torn))
    recs += [_record(3, i, 5461, 6 + i, 20 + 100 * i) for i in range(3)]
    for k, r in enumerate(recs):
        img[0x200 + 16 * k: 0x200 + 16 * (k + 1)] = r
    eeprom = tmp_path / "eeprom.bin"
    eeprom.write_bytes(bytes(img))
    with VirtualDevice(still_csv, eeprom, tmp_path / "tty") as dev:
        assert inclino("device", "log", "--port", dev.port, "--out", str(tmp_path / "log.csv"),
                       "--plot", str(tmp_path / "log.png"), "--quiet") == 0
    out = capsys.readouterr().out
    assert "records=8 torn_skipped=1 slots_used=9 slots_total=8160" in out
    assert "power_ups=2" in out
    rows = (tmp_path / "log.csv").read_text().splitlines()
    assert rows[0] == "slot,seq,type,index,value_deg,time_ms,run"
    assert rows[1:4] == ["0,0,compass,0,0.00,0,1", "1,1,compass,1,90.00,100,1",
                         "2,2,compass,2,180.00,200,1"]
    assert rows[-1] == "8,8,tilt,2,30.00,220,2"  # 5461 / 65536 * 360 = 29.998
    assert (tmp_path / "log.png").stat().st_size > 5000


# --- erase-log, reset-calibration ------------------------------------------------------


def test_erase_and_reset_ask_first_and_do_nothing_unconfirmed(vdev, capsys, monkeypatch):
    import io

    monkeypatch.setattr(sys, "stdin", io.StringIO("yes\n"))  # not a terminal: never asked
    assert inclino("device", "reset-calibration", "--port", vdev.port) == 1
    assert inclino("device", "erase-log", "--port", vdev.port) == 1
    assert "not confirmed" in capsys.readouterr().err
    assert inclino("device", "run", "k", "--port", vdev.port, "--quiet") == 0
    capsys.readouterr()
    with tc.open_port(vdev.port) as c:
        assert c.command("s").value("calibration_source") == "eeprom"
    assert inclino("device", "erase-log", "--port", vdev.port, "--yes", "--quiet") == 0
    assert "erase=ok erased_pages=512 calibration_rewritten=yes" in capsys.readouterr().out
    assert inclino("device", "reset-calibration", "--port", vdev.port, "--yes") == 0
    assert "reset=ok" in capsys.readouterr().out
    with tc.open_port(vdev.port) as c:
        assert c.command("s").value("calibration_source").startswith("defaults")


# --- record and replay ------------------------------------------------------------


@pytest.fixture(scope="module")
def turn_csv(tmp_path_factory) -> Path:
    from inclino.verification.vdevice import SEGMENTS, scenario_csv

    return scenario_csv(tmp_path_factory.mktemp("rec"), "turn", SEGMENTS["turn"])


@pytest.mark.parametrize("mode", ["e", "j", "m", "n"])
def test_record_then_replay_is_bit_exact(turn_csv, tmp_path, capsys, mode):
    """A turning board (e, j: every azimuth; m: the tilt of a flat board; n: the
    filter, the gyro integrals, the compass) recorded for 2 s in exact output,
    replayed: the chain at L1 on the recorded raw counts gives every output the
    device printed, on every row; e, j, m also through their block's L0."""
    with VirtualDevice(turn_csv, tmp_path / "eeprom.bin", tmp_path / "tty") as dev:
        assert inclino("device", "record", "--port", dev.port, "--mode", mode, "--seconds", "2",
                       "--out", str(tmp_path / "run.csv"), "--quiet") == 0
    text = (tmp_path / "run.csv").read_text()
    assert text.startswith(f"# mode={mode}\n") and "# s.calibration_source=" in text
    assert "# exact=on" in text
    rows = [ln for ln in text.splitlines() if ln[:1].isdigit()]
    assert len(rows) >= 200
    args = ["replay", str(tmp_path / "run.csv")]
    if mode != "n":
        args += ["--plot", str(tmp_path / "r.png")]
    assert inclino(*args) == 0
    out = capsys.readouterr().out
    outputs = {"e": 3, "j": 3, "m": 4, "n": 5}[mode]  # the chain's columns
    assert out.count(f"equal to the device on {len(rows)} of {len(rows)} samples") \
        == outputs + (mode != "n")
    if mode != "n":
        assert (tmp_path / "r.png").exists()


def test_replay_refuses_n_and_names_a_torn_row(tmp_path, capsys):
    p = tmp_path / "n.csv"
    p.write_text("# mode=n\ni,cf_azimuth_deg,mmc_azimuth_deg,gyro_rect_deg,gyro_trap_deg\n"
                 "0,1.00,1.00,1.00,1.00\n")
    assert inclino("replay", str(p)) == 2
    assert "needs a recording in exact output" in capsys.readouterr().err
    p.write_text("# mode=e\ni,mx_cal,my_cal,azimuth_deg\n0,1.25,2.00,10.00\n1,1.25\n")
    assert inclino("replay", str(p)) == 2
    assert f"{p}:4: 2 fields, the header has 4" in capsys.readouterr().err


def test_replay_finds_a_changed_value(turn_csv, tmp_path, capsys):
    with VirtualDevice(turn_csv, tmp_path / "eeprom.bin", tmp_path / "tty") as dev:
        assert inclino("device", "record", "--port", dev.port, "--mode", "e", "--seconds", "1",
                       "--out", str(tmp_path / "run.csv"), "--quiet") == 0
    lines = (tmp_path / "run.csv").read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("10,"))
    f = lines[k].split(",")
    f[3] = str((int(f[3]) + 1) % 65536)  # one binary-angle step off on row 10
    lines[k] = ",".join(f)
    (tmp_path / "run.csv").write_text("\n".join(lines) + "\n")
    assert inclino("replay", str(tmp_path / "run.csv")) == 1
    assert "first difference at row 10" in capsys.readouterr().out
