"""End to end on the virtual device: the host calibration written with ``w``, read back
bit for bit with ``s``, kept over a power cycle; the refused writes (CRC mismatch,
unknown key, value out of range, a write cut off halfway, the device killed
mid-write) leave the stored calibration as it was; and the accuracy table of the
host fit against the board's own a/b/k on the strong-error scenario
(verification/vdevice.py STRONG_ERRORS)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from inclino.models.design import load_design
from inclino.verification import calibrate as C
from inclino.verification import device_accuracy as A
from inclino.verification import params as P
from inclino.verification import terminal_client as tc
from inclino.verification.vdevice import VirtualDevice, build

#: the device's clock paced at 5 simulated seconds per wall second: `w` gives up
#: after 10 s (simulated) without a line, and a host on a loaded machine may take
#: a wall second or more between BEGIN w and its lines
PACED = ("--speed", "5")


@pytest.fixture(scope="module")
def csvs(tmp_path_factory) -> dict[str, Path]:
    build()
    return A.calibration_scenarios(tmp_path_factory.mktemp("e2e"))


class Guide:
    def __init__(self, dev: VirtualDevice, csvs: dict[str, Path]) -> None:
        self.dev, self.csvs = dev, csvs

    def ask(self, step: str, text: str) -> None:
        key = {"device_k": "flat"}.get(step, "turn" if step.startswith(("turn", "device_"))
                                       else step)
        self.dev.control(f"scenario {self.csvs[key]}")

    def say(self, text: str) -> None:
        pass

    def coverage(self, part: str, share: float) -> None:
        pass


def stored(c: tc.TerminalClient) -> dict[str, str]:
    """Every parameter and the generation, in exact output."""
    before = c.set_exact(True)
    try:
        return c.command("s").values
    finally:
        if before is False:
            c.set_exact(False)


def test_write_read_back_power_cycle(csvs, tmp_path):
    eeprom = tmp_path / "eeprom.bin"
    dev = VirtualDevice(csvs["flat"], eeprom, tmp_path / "tty", *PACED)
    try:
        with tc.open_port(dev.port) as c:
            cal = C.calibrate(c, Guide(dev, csvs), load_design())
            assert cal.readback is not None and cal.readback.equal, cal.readback.mismatches
            assert cal.generation is not None
            kept = stored(c)
    finally:
        dev.kill()  # power cut
    dev = VirtualDevice(csvs["flat"], eeprom, tmp_path / "tty", *PACED)
    try:
        with tc.open_port(dev.port) as c:
            after = stored(c)
    finally:
        dev.kill()
    for k, v in cal.raw.items():
        assert after[k] == str(v), k
    assert after["generation"] == kept["generation"]
    assert after["calibration_source"] == "eeprom"


def _write_raw(c: tc.TerminalClient, lines: list[str]) -> tc.Reply:
    return c.command("w", extra_lines=lines)


def test_refused_writes_keep_the_stored_calibration(csvs, tmp_path):
    fm = P.param_formats()
    good = {"accel_calibrate.scale_x": fm["accel_calibrate.scale_x"].to_raw(1.01),
            "gyro_offset_apply.gz_offset_cnt": fm["gyro_offset_apply.gz_offset_cnt"].to_raw(3.5)}
    dev = VirtualDevice(csvs["flat"], tmp_path / "eeprom.bin", tmp_path / "tty", *PACED)
    try:
        with tc.open_port(dev.port) as c:
            P.write_params(c, good)
            base = stored(c)
            assert base["accel_calibrate.scale_x"] == str(good["accel_calibrate.scale_x"])
            lines = P.write_lines({**good, "accel_calibrate.scale_x": good[
                "accel_calibrate.scale_x"] + 1})
            # CRC mismatch: the CRC of the good block under changed lines
            bad_crc = [*lines[:-1], P.write_lines(good)[-1]]
            with pytest.raises(tc.DeviceError, match="crc"):
                _write_raw(c, bad_crc)
            assert stored(c) == base
            # unknown key
            with pytest.raises(tc.DeviceError, match=r"no_such\.key"):
                _write_raw(c, P.write_lines({"no_such.key": 1, **good}))
            assert stored(c) == base
            # value outside the format range (scale_x: 0.9 .. 1.1 in uQ1.15)
            hi = fm["accel_calibrate.scale_x"].hi
            with pytest.raises(tc.DeviceError, match=r"accel_calibrate\.scale_x"):
                _write_raw(c, P.write_lines({"accel_calibrate.scale_x": hi + 1}))
            assert stored(c) == base
            # garbage bytes inside the block: that line is refused, nothing stored
            with pytest.raises(tc.DeviceError) as e:
                c.command("w", extra_lines=[b"accel_calibrate.scale_x=\x01\xff33000\n",
                                            lines[-1]])
            assert e.value.reply is not None and "stored=no" in " ".join(e.value.reply.lines)
            assert stored(c) == base
            # a write cut off halfway: the host stops sending; the device gives up
            with pytest.raises(tc.DeviceError) as e:
                c.command("w", extra_lines=[lines[0]], timeout=30.0)
            assert e.value.reply is not None and "stored=no" in " ".join(e.value.reply.lines)
            assert stored(c) == base
    finally:
        dev.kill()


def test_device_killed_mid_write_keeps_the_old_calibration(csvs, tmp_path):
    fm = P.param_formats()
    eeprom = tmp_path / "eeprom.bin"
    dev = VirtualDevice(csvs["flat"], eeprom, tmp_path / "tty", *PACED)
    try:
        with tc.open_port(dev.port) as c:
            sy = fm["accel_calibrate.scale_y"]
            P.write_params(c, {"accel_calibrate.scale_y": sy.to_raw(0.99)})
            base = stored(c)
            lines = P.write_lines({"accel_calibrate.scale_y": fm["accel_calibrate.scale_y"]
                                   .to_raw(1.05)})
            c.send_line("w")
            c.send_line(lines[0])
            time.sleep(0.2)
    finally:
        dev.kill()  # before the crc line: nothing may be stored
    dev = VirtualDevice(csvs["flat"], eeprom, tmp_path / "tty", *PACED)
    try:
        with tc.open_port(dev.port) as c:
            assert stored(c)["accel_calibrate.scale_y"] == base["accel_calibrate.scale_y"]
    finally:
        dev.kill()


def test_host_fit_against_the_boards_own_method(csvs, tmp_path, capsys):
    """The accuracy table: azimuth (e) on 8 headings and tilt (m) on 3 tilts after the
    board's own k, a, b, f, g and after the host fit written by calibrate, beside what
    the float model predicts for both methods (device_accuracy.predict).

    The host fit on the device equals its prediction (the fixed-point path adds the
    0.25-count calibrated counts, 0.07 deg at 208 counts; 100-row means keep 0.06 deg
    of noise; the fit's own samples differ, below). The board's own method is
    measured as the firmware runs it: the design's path (design.toml
    [calibration]: ellipse, six_position) reads the matrix and six-position groups,
    which a, b, f, g, k do not write (their
    results go to the per-axis groups, `not_on_design_path`), so the compass and
    the tilt keep the generated defaults. Its float prediction on the per-axis path
    is the fair figure for that method; the host fit beats both, the prediction by
    the predicted margin. The tilt: the six-position fit removes offsets and scales
    but not the misalignment, which the per-axis k would fold into its offsets near
    flat: the model predicts 0.34 deg against 0.23 deg for k on these small tilts."""
    dev = VirtualDevice(csvs["flat"], tmp_path / "eeprom.bin", tmp_path / "tty", *PACED)
    try:
        with tc.open_port(dev.port) as c:
            def pose(p: str) -> None:
                dev.control(f"scenario {csvs[p]}")

            C.calibrate_on_device(c, Guide(dev, csvs))
            device = A.measure(c, pose, "board's own k,a,b,f,g")
            cal = C.calibrate(c, Guide(dev, csvs), load_design())
            assert cal.readback is not None and cal.readback.equal
            host = A.measure(c, pose, "host fit (calibrate)")
    finally:
        dev.kill()
    want_dev, want_host = A.predict(load_design(), csvs)
    with capsys.disabled():
        print("\n" + A.table([want_dev, device, want_host, host]))
    # the device's turn batches start anywhere in the looped turn, the prediction's
    # at its first row: other noise in the fit, about 0.1 deg of azimuth
    for g, w in zip(host.azimuth_err_deg, want_host.azimuth_err_deg, strict=True):
        assert abs(g - w) < 0.4, (host.azimuth_err_deg, want_host.azimuth_err_deg)
    assert abs(host.azimuth_mean_abs - want_host.azimuth_mean_abs) < 0.15
    for g, w in zip(host.tilt_err_deg, want_host.tilt_err_deg, strict=True):
        assert abs(g - w) < 0.03, (host.tilt_err_deg, want_host.tilt_err_deg)
    margin = want_dev.azimuth_mean_abs - want_host.azimuth_mean_abs
    assert want_dev.azimuth_mean_abs - host.azimuth_mean_abs > 0.8 * margin
    assert host.azimuth_mean_abs < device.azimuth_mean_abs / 10
    assert host.tilt_mean_abs < device.tilt_mean_abs / 2
