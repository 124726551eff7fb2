"""Benchmark of the virtual device: the firmware's time budget and the simulation's speed.

Prints, without asserting anything:

- per terminal command (k, l, a, b, c, d, e, m, n, s, p, then k and r: r
  with both calibration slots holding a block), the longest
  ``app_poll()`` in simulated microseconds (the device's ``status``
  ``max_poll_us``), against the 10 ms sample period of app.h's contract; the
  drivers' waits and bus times are the simulated parts' (MMC 3.5 ms per
  measurement, I2C at 400 kHz, EEPROM write cycle 5 ms finished by
  acknowledge polling);
- the same for battery operation (compass with EEPROM logging);
- how fast simulated time runs against the wall clock at full speed, idle
  in the terminal and while a batch command runs.

Run: ``make firmware-host && .venv/bin/python bench/virtual_device.py``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import serial
from inclino.models.design import load_design
from inclino.models.simulate import simulate, write_csv

REPO = Path(__file__).resolve().parents[1]
DEVICE = REPO / "build" / "firmware" / "inclino-device"

FLAT = 'kind = "still"\nduration_s = 20\nlabel = "still"'
TURN = 'kind = "turn_z"\nturns = 1\nramp_s = 0.5\nduration_s = 4\nlabel = "cal_turn"'
COMMANDS = [("k", "flat"), ("l", "flat"), ("a", "turn"), ("b", "turn"), ("c", "turn"),
            ("d", "turn"), ("e", "turn"), ("m", "flat"), ("n", "turn"), ("s", "flat"),
            ("p", "flat"), ("k", "flat"), ("r", "flat")]
STREAM_LINES = 300


class Device:
    def __init__(self, scenario: Path, eeprom: Path, *extra: str) -> None:
        self.proc = subprocess.Popen(
            [str(DEVICE), "--scenario", str(scenario), "--eeprom", str(eeprom), *extra],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        )
        assert self.proc.stdout is not None
        self.tty = serial.Serial(self.proc.stdout.readline().split(" on ", 1)[1].strip(),
                                 timeout=20)

    def control(self, line: str) -> dict[str, str]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        reply = self.proc.stdout.readline().split()
        return dict(f.split("=", 1) for f in reply[2:] if "=" in f)

    def command(self, letter: str) -> int:
        self.tty.reset_input_buffer()
        self.tty.write(f"{letter}\n".encode())
        n = 0
        while True:
            ln = self.tty.readline().decode(errors="replace").strip()
            if not ln:
                raise RuntimeError(f"{letter}: no output")
            n += 1
            if n == STREAM_LINES and letter in "ejmn":
                self.tty.write(letter.encode())
            if ln == f"END {letter}":
                return n

    def close(self) -> None:
        self.tty.close()
        self.proc.kill()
        self.proc.wait()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_args()
    if not DEVICE.exists():
        print(f"{DEVICE} missing: run `make firmware-host`", file=sys.stderr)
        return 1
    design = load_design()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        csv = {}
        for name, seg in (("flat", FLAT), ("turn", TURN)):
            (d / f"{name}.toml").write_text(
                f'name = "bench_{name}"\ndescription = "bench"\nseed = 3\n[[segment]]\n{seg}\n')
            csv[name] = write_csv(simulate(d / f"{name}.toml", design), d / f"{name}.csv")
        dev = Device(csv["flat"], d / "e.bin")
        try:
            t0, s0 = time.monotonic(), int(dev.control("status")["t_ms"])
            time.sleep(1.0)
            t1, s1 = time.monotonic(), int(dev.control("status")["t_ms"])
            idle = (s1 - s0) / 1000.0 / (t1 - t0)
            print("longest app_poll per command (simulated us; the sample period is 10000 us)")
            busy = []
            for letter, scn in COMMANDS:
                dev.control(f"scenario {csv[scn]}")
                dev.control("status_reset")
                w0, m0 = time.monotonic(), int(dev.control("status")["t_ms"])
                lines = dev.command(letter)
                w1, st = time.monotonic(), dev.control("status")
                if letter not in "sr":  # s and r are over at once: no simulated time to speak of
                    busy.append((int(st["t_ms"]) - m0) / 1000.0 / (w1 - w0))
                mark = "  OVER" if int(st["max_poll_us"]) > 10000 else ""
                print(f"  {letter}  {int(st['max_poll_us']):6d} us  ({lines} lines){mark}")
        finally:
            dev.close()
        dev = Device(csv["flat"], d / "e2.bin", "--usb", "0", "--speed", "50")
        try:
            time.sleep(1.0)  # rest calibration (5 s simulated), then the compass logs
            dev.control("status_reset")
            time.sleep(1.0)
            st = dev.control("status")
            print(f"  battery compass with logging  {int(st['max_poll_us']):6d} us"
                  f"  ({st['eeprom_write_cycles']} EEPROM write cycles so far)")
        finally:
            dev.close()
    print(f"simulated seconds per wall second: idle terminal {idle:.0f}, "
          f"during the sampling commands {min(busy):.0f}..{max(busy):.0f} "
          "(full speed, this machine)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
