"""Start and stop the virtual device (build/firmware/inclino-device) for host-tool tests.

The executable (``make firmware-host``) runs the firmware on simulated parts and
serves the terminal on a pseudo-terminal; its stdin/stdout is a control channel
(firmware/hal/host/README.md): ``start``, ``scenario CSV``, ``speed X|max``,
``status``, ``quit``, each answered ``ok ...``. ``--link PATH`` makes PATH a
symlink to the pty, the name a client opens. Killing the process is a power cut.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EXE = REPO / "build" / "firmware" / "inclino-device"


class VirtualDevice:
    """One run of inclino-device; ``port`` is its terminal (the --link symlink)."""

    def __init__(self, scenario: Path, eeprom: Path, link: Path, *extra: str,
                 exe: Path = EXE, paused: bool = False) -> None:
        self.link = Path(link)
        self.scenario = scenario
        self.eeprom = eeprom
        args = [str(exe), "--scenario", str(scenario), "--eeprom", str(eeprom),
                "--link", str(self.link), *extra]
        if paused:
            args.append("--start-paused")
        self.proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert self.proc.stdout is not None
        first = self.proc.stdout.readline().strip()
        if not first.startswith("inclino-device: terminal on /dev/"):
            self.kill()
            raise RuntimeError(f"inclino-device did not start: {first!r}")
        self.pty = first.split(" on ", 1)[1]
        for _ in range(100):  # the link is made right after the line above
            if self.link.is_symlink():
                break
            time.sleep(0.01)

    @property
    def port(self) -> str:
        return str(self.link)

    def control(self, line: str) -> str:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        reply = self.proc.stdout.readline().strip()
        if not reply.startswith("ok"):
            raise RuntimeError(f"control {line!r}: {reply!r}")
        return reply

    def kill(self) -> None:
        """Power cut: the process dies at once (finished EEPROM writes stay)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(10)

    def quit(self) -> None:
        if self.proc.poll() is None:
            try:
                self.control("quit")
                self.proc.wait(10)
            except (RuntimeError, BrokenPipeError, subprocess.TimeoutExpired):
                self.kill()

    def __enter__(self) -> VirtualDevice:
        return self

    def __exit__(self, *exc: object) -> None:
        self.kill()
