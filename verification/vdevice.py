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


#: sensor errors of the calibration tests: strong hard iron, soft iron that
#: couples x and y (which the per-axis method (1.19)..(1.22) cannot represent),
#: a misaligned accelerometer with scale errors and offsets
STRONG_ERRORS = """
[sensors.imu]
accel_bias_g = [0.020, -0.015, 0.030]
accel_scale_error = [0.020, -0.015, 0.010]
accel_misalignment = [[1.0, 0.010, -0.008], [-0.010, 1.0, 0.006], [0.008, -0.006, 1.0]]
gyro_bias_dps = [0.35, -0.42, 0.18]
accel_bias_rw_g_rts = 0.0
gyro_bias_rw_dps_rts = 0.0
[sensors.mmc]
hard_iron_g = [0.150, -0.200, 0.080]
soft_iron = [[1.10, 0.08, 0.0], [0.08, 0.90, 0.0], [0.0, 0.0, 1.0]]
[sensors.bm]
hard_iron_ut = [15.0, -10.0, 8.0]
soft_iron = [[1.08, -0.06, 0.0], [-0.06, 0.93, 0.0], [0.0, 0.0, 1.0]]
"""

#: one segment per step of a calibration: the turn loops seamlessly (one turn in
#: 4 s, 1.25 turns per 500-sample batch); the poses keep only the rows at rest
#: at their final attitude, so any 500 rows of them serve
SEGMENTS = {
    "turn": 'kind = "turn_z"\nturns = 1\nramp_s = 0.5\nduration_s = 4\nlabel = "cal_turn"',
    "flat": 'kind = "still"\nduration_s = 12\nlabel = "still"',
    "face_z+": 'kind = "pose"\ntip_a_deg = 0\ntip_b_deg = 0\ndwell_s = 12\nlabel = "face"',
    "face_z-": 'kind = "pose"\ntip_a_deg = 180\ntip_b_deg = 0\ndwell_s = 12\nlabel = "face"',
    "face_y+": 'kind = "pose"\ntip_a_deg = 90\ntip_b_deg = 0\ndwell_s = 12\nlabel = "face"',
    "face_y-": 'kind = "pose"\ntip_a_deg = -90\ntip_b_deg = 0\ndwell_s = 12\nlabel = "face"',
    "face_x+": 'kind = "pose"\ntip_a_deg = 0\ntip_b_deg = -90\ndwell_s = 12\nlabel = "face"',
    "face_x-": 'kind = "pose"\ntip_a_deg = 0\ntip_b_deg = 90\ndwell_s = 12\nlabel = "face"',
}


def scenario_csv(out_dir: Path, name: str, segment: str, sensors: str = STRONG_ERRORS,
                 seed: int = 11) -> Path:
    """Simulate one segment (inclino simulate's code) into out_dir/name.csv; a pose
    keeps only its rows at rest at the final attitude."""
    from inclino.models.design import load_design
    from inclino.models.simulate import simulate, write_csv

    out_dir.mkdir(parents=True, exist_ok=True)
    safe = name.replace("+", "p").replace("-", "m")
    toml = out_dir / f"{safe}.toml"
    toml.write_text(f'name = "vd_{safe}"\ndescription = "host tool test"\nseed = {seed}\n'
                    f"[[segment]]\n{segment}\n{sensors}")
    csv = write_csv(simulate(toml, load_design()), out_dir / f"{safe}.csv")
    if 'kind = "pose"' in segment:
        lines = csv.read_text().splitlines()
        head = lines[0].split(",")
        cols = [head.index(c) for c in head if c.startswith("truth_")]
        last = lines[-1].split(",")
        keep = [ln for ln in lines[1:]
                if all(abs(float(ln.split(",")[i]) - float(last[i])) < 1e-9 for i in cols)]
        csv.write_text("\n".join([lines[0], *keep]) + "\n")
    return csv


def build() -> Path:
    """``make firmware-host`` (up to date: no work); the executable, or an error
    with make's output."""
    import shutil

    if shutil.which("make") is None:
        raise RuntimeError("make is needed to build build/firmware/inclino-device")
    r = subprocess.run(["make", "-s", "firmware-host"], cwd=REPO, capture_output=True, text=True)
    if r.returncode != 0 or not EXE.exists():
        raise RuntimeError(f"make firmware-host failed:\n{r.stdout}\n{r.stderr}")
    return EXE
