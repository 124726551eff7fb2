"""The serial client of the device's terminal (firmware/app/README.md, "Terminal protocol").

One module serves every host command that talks to a board or to the virtual
device (``inclino device ...``, ``inclino pil``). It knows the protocol:

    BEGIN <letter> <name> [samples=N | stream stop=<letter> | slots_used=N | pages=N]
    <CSV header>                 (commands that print sample rows)
    <CSV rows>                   (first column a number)
    key=value                    (results; repeated keys keep every value in order)
    dropped_lines=N              (rows the device's output ring lost)
    ERR ...                      (inside a reply: the command failed; outside: refused)
    END <letter>

``INFO`` / ``WARN`` lines (the start-up banner, notices) are kept wherever they
come. An ``ERR`` reply becomes :class:`DeviceError` carrying the device's
message; a timeout (:class:`DeviceTimeout`), a vanished port (:class:`PortGone`)
and bytes that are not the protocol (:class:`ProtocolError`) are errors of
their own, and each carries the :class:`Reply` received so far, so nothing the
device sent is lost.

The port is anything with pyserial's ``read(size)``, ``write(data)`` and
``close()`` and a settable ``timeout`` (the tests use a fake); :func:`open_port`
opens a real one.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

DEFAULT_TIMEOUT_S = 10.0  # the longest silence accepted inside a reply
POLL_S = 0.05  # granularity of reads (the port's own timeout)
BAUD = 115200  # USB CDC ignores it; a UART bridge would not
STREAM_LETTERS = frozenset("ejmn")

_BANNER_ERR = re.compile(r"^ERR [a-z0-9_]+=\S+$")  # "ERR mmc5633=DRV_ERR_BUS" in the banner
_IDENT = re.compile(r"^[a-z_][a-z0-9_.]*$")  # a CSV header's column name


class SerialLike(Protocol):
    timeout: float | None

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def close(self) -> None: ...


# --- errors ------------------------------------------------------------------


class TerminalError(Exception):
    """Base of every client error; ``reply`` holds what was received."""

    def __init__(self, message: str, reply: Reply | None = None) -> None:
        super().__init__(message)
        self.reply = reply


class PortError(TerminalError):
    """The port cannot be opened (missing, busy, no permission)."""


class PortGone(TerminalError):
    """The port vanished while in use (board unplugged, device process killed)."""


class DeviceTimeout(TerminalError):
    """The device went silent for longer than the timeout."""


class ProtocolError(TerminalError):
    """Bytes that are not the terminal protocol (garbage, truncated or torn lines)."""


class NotInclino(TerminalError):
    """The port answers, but not like an inclino board."""


class DeviceError(TerminalError):
    """The device answered ``ERR ...``; ``device_message`` is that line without "ERR "."""

    def __init__(self, device_message: str, command: str, reply: Reply | None = None) -> None:
        super().__init__(f"device refused {command!r}: {device_message}", reply)
        self.device_message = device_message
        self.command = command


# --- replies -----------------------------------------------------------------


@dataclass
class Reply:
    """One command's answer, parsed; partial while ``complete`` is False."""

    letter: str
    name: str = ""
    attrs: dict[str, str] = field(default_factory=dict)  # from the BEGIN line
    header: list[str] | None = None
    rows: list[list[str]] = field(default_factory=list)
    results: list[tuple[str, str]] = field(default_factory=list)
    text: list[str] = field(default_factory=list)  # lines of text without a header (`?`)
    dropped_lines: int | None = None
    errors: list[str] = field(default_factory=list)  # ERR messages (without "ERR ")
    notices: list[str] = field(default_factory=list)  # INFO / WARN lines
    lines: list[str] = field(default_factory=list)  # every line as received
    complete: bool = False
    stopped: bool = False  # a stream we stopped (stop letter sent)

    @property
    def values(self) -> dict[str, str]:
        """Results as a dict (the last value of a repeated key)."""
        return dict(self.results)

    def value(self, key: str) -> str:
        for k, v in reversed(self.results):
            if k == key:
                return v
        keys = [k for k, _ in self.results]
        raise KeyError(f"reply to {self.letter!r} has no {key}= line (got {keys})")

    def column(self, name: str) -> list[str]:
        if self.header is None or name not in self.header:
            raise KeyError(
                f"reply to {self.letter!r} has no column {name!r} (header {self.header})"
            )
        i = self.header.index(name)
        return [r[i] for r in self.rows]

    def float_columns(self) -> dict[str, list[float]]:
        """Every column as floats (a non-numeric column, e.g. the log's type, as NaN)."""
        out: dict[str, list[float]] = {}
        for i, h in enumerate(self.header or []):
            col = []
            for r in self.rows:
                try:
                    col.append(float(r[i]))
                except ValueError:
                    col.append(float("nan"))
            out[h] = col
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "command": self.letter, "name": self.name, "begin": self.attrs,
            "header": self.header, "rows": self.rows,
            "results": [{"key": k, "value": v} for k, v in self.results], "text": self.text,
            "dropped_lines": self.dropped_lines, "errors": self.errors,
            "notices": self.notices, "complete": self.complete, "stopped": self.stopped,
        }

    def write(self, path: Path) -> Path:
        """``.json``: everything; otherwise CSV: header + rows, or key,value when no rows."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix.lower() == ".json":
            path.write_text(json.dumps(self.to_json(), indent=1) + "\n")
            return path
        if self.header is not None:
            text = "\n".join([",".join(self.header), *(",".join(r) for r in self.rows)])
        elif self.text:
            text = "\n".join(self.text)
        else:
            text = "\n".join(["key,value", *(f"{k},{v}" for k, v in self.results)])
        path.write_text(text + "\n")
        return path


@dataclass
class ProbeResult:
    port: str
    inclino: bool
    detail: str  # what identified it, or why not
    banner: list[str] = field(default_factory=list)
    calibration: dict[str, str] = field(default_factory=dict)


# --- the client --------------------------------------------------------------


def open_port(port: str, timeout: float = DEFAULT_TIMEOUT_S) -> TerminalClient:
    """Open ``port`` (a device path or pyserial URL) as a :class:`TerminalClient`."""
    import serial  # pyserial

    try:
        ser = serial.serial_for_url(port, baudrate=BAUD, timeout=POLL_S, write_timeout=timeout)
    except (serial.SerialException, OSError, ValueError) as e:
        raise PortError(f"cannot open serial port {port}: {e}") from e
    return TerminalClient(ser, timeout=timeout, name=port)


class TerminalClient:
    """Lines and commands over one open port."""

    def __init__(self, ser: SerialLike, timeout: float = DEFAULT_TIMEOUT_S,
                 name: str = "port") -> None:
        self.ser = ser
        self.timeout = timeout
        self.name = name
        self._buf = bytearray()
        self.pending_notices: list[str] = []  # INFO/WARN/banner lines seen between commands
        try:
            self.ser.timeout = POLL_S
        except (AttributeError, ValueError):  # a port that will not take it keeps its own
            pass

    # -- context manager
    def __enter__(self) -> TerminalClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        try:
            self.ser.close()
        except OSError:
            pass

    # -- bytes and lines
    def _read_chunk(self) -> bytes:
        try:
            return self.ser.read(256)
        except Exception as e:  # pyserial's SerialException, OSError EIO when the pty closes
            if _is_serial_failure(e):
                raise PortGone(f"{self.name}: the port went away ({e})") from e
            raise

    def write_bytes(self, data: bytes) -> None:
        try:
            self.ser.write(data)
            flush = getattr(self.ser, "flush", None)
            if flush is not None:
                flush()
        except Exception as e:
            if _is_serial_failure(e):
                raise PortGone(f"{self.name}: the port went away while writing ({e})") from e
            raise

    def send_line(self, line: str) -> None:
        """One line, LF-terminated (the device accepts CR, LF or CRLF)."""
        if "\n" in line or "\r" in line:
            raise ValueError(f"one line at a time, got {line!r}")
        self.write_bytes(line.encode("ascii") + b"\n")

    def read_line(self, timeout: float | None = None) -> str:
        """The next line without its CR/LF; DeviceTimeout after ``timeout`` s of silence.

        A line holding bytes outside printable ASCII is a ProtocolError (the
        device sends nothing else); the bytes are named in the message."""
        limit = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + limit
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                raw = bytes(self._buf[:nl])
                del self._buf[: nl + 1]
                raw = raw.rstrip(b"\r")
                if any((b < 0x20 and b != 0x09) or b > 0x7E for b in raw):
                    raise ProtocolError(f"{self.name}: garbage bytes in a line: {raw!r}")
                return raw.decode("ascii")
            chunk = self._read_chunk()
            if chunk:
                self._buf.extend(chunk)
                deadline = time.monotonic() + limit
            elif time.monotonic() > deadline:
                part = bytes(self._buf)
                raise DeviceTimeout(
                    f"{self.name}: no complete line within {limit:g} s"
                    + (f" (partial line {part!r})" if part else "")
                )

    def drain(self, quiet_s: float = 0.2, limit_s: float = 2.0) -> list[str]:
        """Read and return whatever lines arrive until ``quiet_s`` of silence."""
        out: list[str] = []
        end = time.monotonic() + limit_s
        while time.monotonic() < end:
            try:
                ln = self.read_line(timeout=quiet_s)
            except DeviceTimeout:
                break
            except ProtocolError as e:
                out.append(f"(garbage: {e})")
                continue
            out.append(ln)
        self.pending_notices.extend(out)
        return out

    # -- commands
    def command(
        self,
        letter: str,
        *,
        timeout: float | None = None,
        on_line: Callable[[Reply, str], bool | None] | None = None,
        stop_after_rows: int | None = None,
        stop_after_s: float | None = None,
        raise_on_err: bool = True,
        extra_lines: Iterable[str | bytes] = (),
        send: bool = True,
    ) -> Reply:
        """Send ``letter`` (and ``extra_lines`` once its BEGIN came), read the reply to END.

        Streams stop when ``stop_after_rows`` rows or ``stop_after_s`` seconds
        have come, when ``on_line`` returns True, or on Ctrl-C: the stop letter
        is sent and the reply is read to its END. Ctrl-C during a batch
        command is passed on (the batch cannot be stopped). An ERR line raises
        DeviceError (after END when inside a reply) unless ``raise_on_err``
        is False."""
        if len(letter) != 1:
            raise ValueError(f"a command is one letter, got {letter!r}")
        reply = Reply(letter=letter)
        reply.notices.extend(self.pending_notices)
        self.pending_notices = []
        if send:  # (False: the caller sent the letter, read its reply)
            self.send_line(letter)
        # lines for the command itself (w's key=value block) go after its BEGIN:
        # before it, the firmware still reads lines as commands
        pending: list[str | bytes] = list(extra_lines)
        t0 = time.monotonic()
        stop_sent = False
        garbage: list[str] = []

        def stop() -> None:
            nonlocal stop_sent
            if not stop_sent and letter in STREAM_LETTERS:
                self.write_bytes(letter.encode("ascii"))
                stop_sent = True
                reply.stopped = True

        while True:
            try:
                try:
                    ln = self.read_line(timeout)
                except ProtocolError as e:
                    if reply.name:  # inside a reply: note it, keep reading to END
                        garbage.append(str(e))
                        reply.lines.append(f"(garbage) {e}")
                        continue
                    raise ProtocolError(f"reply to {letter!r}: {e}", reply) from e
                except (DeviceTimeout, PortGone) as e:
                    state = "reply incomplete" if reply.name else "no BEGIN"
                    raise type(e)(
                        f"{e}; command {letter!r}: {state}, {len(reply.rows)} rows and "
                        f"{len(reply.results)} results received", reply
                    ) from e
                done = self._take(reply, ln, garbage)
                if done:
                    break
                if pending and reply.name:
                    for extra in pending:
                        if isinstance(extra, bytes):
                            self.write_bytes(extra)  # as they are (tests: bad bytes)
                        else:
                            self.send_line(extra)
                    pending = []
                if on_line is not None and on_line(reply, ln):
                    stop()
                if stop_after_rows is not None and len(reply.rows) >= stop_after_rows:
                    stop()
                late = stop_after_s is not None and time.monotonic() - t0 >= stop_after_s
                if late and reply.name:
                    stop()
            except KeyboardInterrupt:
                if letter not in STREAM_LETTERS or stop_sent:
                    raise
                stop()
        if garbage:
            raise ProtocolError(
                f"reply to {letter!r}: {len(garbage)} line(s) not in the protocol: {garbage[0]}",
                reply,
            )
        if reply.errors and raise_on_err:
            raise DeviceError(reply.errors[0], letter, reply)
        return reply

    def _take(self, reply: Reply, ln: str, garbage: list[str]) -> bool:
        """File one line into reply; True when the reply is finished."""
        if not reply.name:
            if ln.startswith(f"BEGIN {reply.letter} "):
                parts = ln.split()
                reply.name = parts[2] if len(parts) > 2 else "?"
                rest = parts[3:]
                for p in rest:
                    if "=" in p:
                        k, v = p.split("=", 1)
                        reply.attrs[k] = v
                    else:
                        reply.attrs[p] = ""
                reply.lines.append(ln)
                return False
            if ln.startswith("ERR ") and not _BANNER_ERR.match(ln):
                reply.lines.append(ln)
                reply.errors.append(ln[4:])
                return True  # refused: nothing follows
            reply.notices.append(ln)  # banner, INFO/WARN, leftovers of earlier output
            return False
        reply.lines.append(ln)
        if ln == f"END {reply.letter}":
            reply.complete = True
            return True
        if ln.startswith("ERR "):
            reply.errors.append(ln[4:])
        elif ln.startswith(("INFO ", "WARN ")):
            reply.notices.append(ln)
        elif reply.header is None and not reply.rows and not reply.results and not reply.text \
                and all(_IDENT.match(f) for f in ln.split(",")) and "," in ln:
            reply.header = ln.split(",")
        elif reply.header is not None and "," in ln:
            row = ln.split(",")
            n = len(reply.header)
            if len(row) > n and not ln[:1].isdigit():  # a text last column (commas in it)
                row = [*row[: n - 1], ",".join(row[n - 1:])]
            if len(row) != n:
                garbage.append(f"row {ln!r} has {len(row)} fields, header has {n}")
            else:
                reply.rows.append(row)
        elif reply.header is None and "," in ln:
            reply.text.append(ln)  # lines of text, e.g. `?`: letter,name,purpose
        elif "=" in ln and "," not in ln:
            k, v = ln.split("=", 1)
            if k == "dropped_lines":
                try:
                    reply.dropped_lines = int(v)
                except ValueError:
                    garbage.append(f"dropped_lines={v!r} is not a number")
            reply.results.append((k, v))
        else:
            garbage.append(f"unexpected line {ln!r}")
        return False

    def set_exact(self, on: bool) -> bool | None:
        """Exact output (the firmware's ``x`` toggles it: every value as the integer
        of its C type) on or off. Returns the state before, or None when the
        firmware has no ``x`` (then nothing changed)."""
        try:
            state = self.command("x").value("exact") == "on"
        except DeviceError as e:
            if "unknown command" in e.device_message:
                return None
            raise
        if state != on:
            self.command("x")
        return not state

    def exchange(self, line: str, timeout: float | None = None) -> str:
        """Send one line, return the next line received (a sample-by-sample mode)."""
        self.send_line(line)
        return self.read_line(timeout)

    def probe(self, timeout: float = 3.0) -> ProbeResult:
        """Is this an inclino board? Harmless: reads what comes (the start-up
        banner if the board just powered on), then asks for ``s`` (print the
        calibration), which stores nothing."""
        banner = self.drain(quiet_s=0.3, limit_s=1.5)
        self.pending_notices = []
        saved = self.timeout
        self.timeout = timeout
        try:
            reply = self.command("s", raise_on_err=False)
        except (DeviceTimeout, ProtocolError) as e:
            return ProbeResult(self.name, False, f"no inclino reply to 's': {e}", banner)
        finally:
            self.timeout = saved
        banner_ok = any(b.startswith("INFO inclino ready") for b in banner)
        if reply.complete and reply.name == "calibration_print":
            src = reply.values.get("calibration_source", "?")
            return ProbeResult(self.name, True, f"answers 's' (calibration_source={src})",
                               banner, reply.values)
        if reply.errors and reply.errors[0].startswith("busy"):
            return ProbeResult(self.name, True, f"inclino, busy: {reply.errors[0]}", banner)
        if banner_ok:
            return ProbeResult(self.name, True, "start-up banner", banner)
        return ProbeResult(self.name, False, f"unexpected reply to 's': {reply.lines[:3]}", banner)


def _is_serial_failure(e: BaseException) -> bool:
    if isinstance(e, OSError):
        return True
    try:
        import serial

        return isinstance(e, serial.SerialException)
    except ImportError:  # pragma: no cover - pyserial is a dependency
        return False


def probe_port(port: str, timeout: float = 3.0) -> ProbeResult:
    """Open, probe and close one port; never raises for a port that is not a board."""
    try:
        client = open_port(port, timeout=timeout)
    except PortError as e:
        return ProbeResult(port, False, str(e))
    try:
        return client.probe(timeout=timeout)
    except TerminalError as e:
        return ProbeResult(port, False, str(e))
    finally:
        client.close()


def crc16_ccitt_false(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection), as firmware/app/app_crc16.c."""
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc
