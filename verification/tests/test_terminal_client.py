"""verification/terminal_client.py against a fake port and against the virtual device.

The fake port (``FakePort``) answers each written line from a script of byte
strings, so every protocol case (garbage bytes, truncated replies, ERR, a port
that vanishes, a stream stopped by its letter) is set up exactly; the virtual
device (``make firmware-host``) checks the same client against the firmware."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from inclino.verification import terminal_client as tc

REPO = Path(__file__).resolve().parents[2]


class FakePort:
    """read/write/close like pyserial; ``answer(line) -> bytes`` scripts the device."""

    def __init__(self, answer: Callable[[bytes], bytes], gone_when_empty: bool = False) -> None:
        self.answer = answer
        self.timeout: float | None = 1.0
        self.out = bytearray()  # what the device will send
        self.written = bytearray()
        self.gone_when_empty = gone_when_empty
        self.closed = False

    def write(self, data: bytes) -> int:
        self.written.extend(data)
        for ln in bytes(data).split(b"\n"):
            if ln:
                self.out.extend(self.answer(ln))
        return len(data)

    def read(self, size: int = 1) -> bytes:
        if not self.out:
            if self.gone_when_empty:
                raise OSError(5, "Input/output error")
            return b""
        chunk = bytes(self.out[:7])  # small chunks: lines arrive torn across reads
        del self.out[:7]
        return chunk

    def close(self) -> None:
        self.closed = True


def client(answer: Callable[[bytes], bytes], **kw) -> tc.TerminalClient:
    return tc.TerminalClient(FakePort(answer, **kw), timeout=0.3, name="fake")


K_REPLY = (b"BEGIN k imu_offsets samples=3\r\ni,ax_raw,ay_raw\r\n0,1,2\r\n1,3,4\r\n2,5,6\r\n"
           b"accel_offset_x=1.25\r\nstored=yes\r\ndropped_lines=0\r\nEND k\r\n")


def test_batch_reply_is_parsed_into_header_rows_results():
    c = client(lambda ln: K_REPLY if ln == b"k" else b"")
    r = c.command("k")
    assert r.complete and r.name == "imu_offsets" and r.attrs == {"samples": "3"}
    assert r.header == ["i", "ax_raw", "ay_raw"]
    assert r.rows == [["0", "1", "2"], ["1", "3", "4"], ["2", "5", "6"]]
    assert r.value("accel_offset_x") == "1.25" and r.value("stored") == "yes"
    assert r.dropped_lines == 0
    assert r.column("ay_raw") == ["2", "4", "6"]
    assert c.ser.written == b"k\n"


def test_banner_and_notices_are_kept_and_banner_err_is_not_a_refusal():
    banner = (b"INFO inclino ready: commands\r\nERR mmc5633=DRV_ERR_BUS\r\n"
              b"WARN calibration: empty, using the generated defaults\r\n")
    c = client(lambda ln: banner + b"BEGIN s calibration_print\r\nflags=0\r\nEND s\r\n")
    r = c.command("s")
    assert r.complete and r.value("flags") == "0"
    assert "ERR mmc5633=DRV_ERR_BUS" in r.notices and r.notices[0].startswith("INFO inclino")


def test_err_refusal_raises_device_error_with_the_device_message():
    c = client(lambda ln: b"ERR unknown command 'x'\r\n")
    with pytest.raises(tc.DeviceError) as e:
        c.command("x")
    assert e.value.device_message == "unknown command 'x'"
    assert "unknown command 'x'" in str(e.value)


def test_err_inside_a_reply_raises_after_end_and_keeps_the_rows():
    body = (b"BEGIN a mmc_hard_iron samples=500\r\ni,mx_raw,my_raw,mz_raw\r\n0,1,2,3\r\n"
            b"ERR mmc5633 DRV_ERR_TIMEOUT at sample 1\r\ndropped_lines=0\r\nEND a\r\n")
    c = client(lambda ln: body)
    with pytest.raises(tc.DeviceError) as e:
        c.command("a")
    assert e.value.device_message == "mmc5633 DRV_ERR_TIMEOUT at sample 1"
    assert e.value.reply is not None and e.value.reply.complete and len(e.value.reply.rows) == 1
    # and without raising
    r = client(lambda ln: body).command("a", raise_on_err=False)
    assert r.errors == ["mmc5633 DRV_ERR_TIMEOUT at sample 1"]


def test_truncated_reply_times_out_and_keeps_what_came():
    c = client(lambda ln: K_REPLY[:70])  # cut inside the rows
    with pytest.raises(tc.DeviceTimeout) as e:
        c.command("k")
    r = e.value.reply
    assert r is not None and not r.complete and r.header == ["i", "ax_raw", "ay_raw"]
    assert len(r.rows) >= 1
    assert "reply incomplete" in str(e.value) and "partial line" in str(e.value)


def test_nothing_at_all_is_a_timeout_saying_no_begin():
    with pytest.raises(tc.DeviceTimeout, match="no BEGIN"):
        client(lambda ln: b"").command("s")


def test_vanished_port_is_port_gone_and_keeps_what_came():
    c = client(lambda ln: K_REPLY[:60], gone_when_empty=True)
    with pytest.raises(tc.PortGone) as e:
        c.command("k")
    assert e.value.reply is not None and e.value.reply.name == "imu_offsets"
    assert "went away" in str(e.value)


def test_garbage_bytes_inside_a_reply_are_a_protocol_error_naming_them():
    body = K_REPLY.replace(b"1,3,4", b"1,\xff\x00,4")
    with pytest.raises(tc.ProtocolError) as e:
        client(lambda ln: body).command("k")
    assert "\\xff" in str(e.value)
    r = e.value.reply
    assert r is not None and r.complete and len(r.rows) == 2  # the good rows are kept


def test_garbage_before_begin_is_a_protocol_error():
    with pytest.raises(tc.ProtocolError, match="garbage"):
        client(lambda ln: b"\x1b[2J\x80\x81\r\n").command("s")


def test_a_row_with_the_wrong_number_of_fields_is_named():
    body = K_REPLY.replace(b"1,3,4\r\n", b"1,3\r\n")
    with pytest.raises(tc.ProtocolError, match="row '1,3' has 2 fields"):
        client(lambda ln: body).command("k")


def test_stream_is_stopped_with_its_letter_after_n_rows():
    state = {"stopped": False}

    def answer(ln: bytes) -> bytes:
        if ln == b"e":  # the stream: 50 rows are waiting; stop letter ends it
            rows = b"".join(b"%d,1.00,2.00,180.00\r\n" % i for i in range(50))
            return b"BEGIN e mmc_compass stream stop=e\r\ni,mx_cal,my_cal,azimuth_deg\r\n" + rows
        return b""

    port = FakePort(answer)
    orig_write = port.write

    def write(data: bytes) -> int:
        if data == b"e" and not state["stopped"]:  # the bare stop letter, no newline
            state["stopped"] = True
            cut = port.out.find(b"\n") + 1  # the line on the wire is finished
            del port.out[cut:]
            port.out.extend(b"50,1.00,2.00,180.00\r\nsamples=51\r\ndropped_lines=0\r\nEND e\r\n")
            port.written.extend(data)
            return 1
        return orig_write(data)

    port.write = write  # type: ignore[method-assign]
    c = tc.TerminalClient(port, timeout=0.3)
    r = c.command("e", stop_after_rows=10)
    assert r.complete and r.stopped and r.value("samples") == "51"
    assert port.written == b"e\ne"
    assert r.rows[-1][0] == "50"


def test_ctrl_c_during_a_stream_sends_the_stop_letter():
    port = FakePort(lambda ln: b"BEGIN n azimuth stream stop=n\r\ni,a,b,c,d\r\n")
    c = tc.TerminalClient(port, timeout=0.3)
    calls = {"n": 0}

    def on_line(reply: tc.Reply, ln: str) -> None:
        calls["n"] += 1
        if calls["n"] == 2:  # the header line: the user presses Ctrl-C
            port.out.extend(b"0,1,2,3,4\r\nsamples=1\r\ndropped_lines=0\r\nEND n\r\n")
            raise KeyboardInterrupt

    r = c.command("n", on_line=on_line)
    assert r.complete and r.stopped and port.written == b"n\nn"


def test_ctrl_c_during_a_batch_is_passed_on():
    port = FakePort(lambda ln: b"BEGIN k imu_offsets samples=500\r\n")

    def on_line(reply: tc.Reply, ln: str) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tc.TerminalClient(port, timeout=0.3).command("k", on_line=on_line)


def test_raw_exchange_is_one_line_out_one_line_in():
    c = client(lambda ln: b"OK " + ln + b"\r\n")
    assert c.exchange("1,2,3") == "OK 1,2,3"
    assert c.exchange("4") == "OK 4"


def test_reply_written_as_csv_and_json(tmp_path):
    r = client(lambda ln: K_REPLY).command("k")
    csv = r.write(tmp_path / "k.csv").read_text().splitlines()
    assert csv == ["i,ax_raw,ay_raw", "0,1,2", "1,3,4", "2,5,6"]
    import json

    j = json.loads(r.write(tmp_path / "k.json").read_text())
    assert j["command"] == "k" and j["rows"][2] == ["2", "5", "6"]
    assert {"key": "stored", "value": "yes"} in j["results"]


def test_probe_tells_an_inclino_from_another_device():
    ok = client(lambda ln: b"BEGIN s calibration_print\r\ncalibration_source=defaults\r\nEND s\r\n")
    p = ok.probe(timeout=0.3)
    assert p.inclino and "calibration_source=defaults" in p.detail
    other = client(lambda ln: b"AT OK\r\n")
    p = other.probe(timeout=0.3)
    assert not p.inclino


def test_crc16_ccitt_false_check_value():
    assert tc.crc16_ccitt_false(b"123456789") == 0x29B1  # firmware/app/app_crc16.h


def test_missing_port_is_a_port_error(tmp_path):
    with pytest.raises(tc.PortError, match="cannot open serial port"):
        tc.open_port(str(tmp_path / "no-such-tty"))


# --- against the virtual device -----------------------------------------------


@pytest.fixture(scope="module")
def vdev(tmp_path_factory):
    from inclino.models.design import load_design
    from inclino.models.simulate import simulate, write_csv
    from inclino.verification.vdevice import EXE, VirtualDevice, build

    build()
    d = tmp_path_factory.mktemp("tcvd")
    toml = d / "still.toml"
    toml.write_text('name = "tc_still"\ndescription = "client test"\nseed = 3\n'
                    '[[segment]]\nkind = "still"\nduration_s = 8\nlabel = "still"\n')
    csv = write_csv(simulate(toml, load_design()), d / "still.csv")
    dev = VirtualDevice(csv, d / "eeprom.bin", d / "tty", exe=EXE, paused=True)
    yield dev
    dev.kill()


def test_virtual_device_banner_probe_command_and_vanishing(vdev):
    c = tc.open_port(vdev.port, timeout=10.0)
    vdev.control("start")
    p = c.probe(timeout=5.0)
    assert p.inclino, p.detail
    assert any(b.startswith("INFO inclino ready") for b in p.banner), p.banner
    assert p.calibration["calibration_source"].startswith("defaults")
    r = c.command("k")
    assert r.complete and len(r.rows) == 500 and r.value("stored") == "yes"
    assert r.dropped_lines == 0
    r = c.command("m", stop_after_rows=20)
    assert r.complete and r.stopped and int(r.value("samples")) >= 20
    with pytest.raises(tc.DeviceError, match="unknown command 'q'"):
        c.command("q")
    # killed in the middle of a batch: PortGone (or silence), with the rows so far
    rows_seen: list[int] = []

    def kill_at_100(reply: tc.Reply, ln: str) -> None:
        rows_seen.append(len(reply.rows))
        if len(reply.rows) == 100:
            vdev.kill()

    with pytest.raises((tc.PortGone, tc.DeviceTimeout)) as e:
        c.command("l", on_line=kill_at_100, timeout=2.0)
    assert e.value.reply is not None and len(e.value.reply.rows) >= 100
    c.close()
