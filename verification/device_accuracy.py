"""Azimuth and tilt errors of a calibrated board against known poses (the accuracy table
of ``inclino device calibrate``'s host fit against the board's own methods).

Each pose is a scenario at rest (verification/vdevice.py): flat at headings 0, 45,
.. 315 deg for the compass (``e``: the MMC azimuth (2.12) on the calibration in use),
and tipped by 15, 30, 45 deg for the tilt (``m``, (2.7)). The device convention of
the azimuth is north = 180 (SYSTEM.md 4.7). Errors are the means over ``rows``
samples of each pose, wrapped to +-180 deg."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .terminal_client import TerminalClient
from .vdevice import STRONG_ERRORS, scenario_csv

HEADINGS = tuple(range(0, 360, 45))
TILTS = (15, 30, 45)


@dataclass
class Accuracy:
    method: str
    azimuth_err_deg: list[float]  # per heading, mean over the rows
    tilt_err_deg: list[float]

    @property
    def azimuth_mean_abs(self) -> float:
        return float(np.mean(np.abs(self.azimuth_err_deg)))

    @property
    def azimuth_max_abs(self) -> float:
        return float(np.max(np.abs(self.azimuth_err_deg)))

    @property
    def tilt_mean_abs(self) -> float:
        return float(np.mean(np.abs(self.tilt_err_deg)))

    @property
    def tilt_max_abs(self) -> float:
        return float(np.max(np.abs(self.tilt_err_deg)))


def pose_scenarios(out_dir: Path, sensors: str = STRONG_ERRORS) -> dict[str, Path]:
    out = {}
    for h in HEADINGS:
        out[f"az{h}"] = scenario_csv(out_dir, f"az{h}", f'kind = "pose"\nheading_deg = {h}\n'
                                     'dwell_s = 8\nlabel = "hold"', sensors)
    for t in TILTS:
        out[f"tilt{t}"] = scenario_csv(out_dir, f"tilt{t}", f'kind = "pose"\nheading_deg = 0\n'
                                       f'tip_a_deg = {t}\ndwell_s = 8\nlabel = "hold"', sensors)
    return out


def measure(client: TerminalClient, set_pose: Callable[[str], None], method: str,
            rows: int = 100) -> Accuracy:
    az, tl = [], []
    for h in HEADINGS:
        set_pose(f"az{h}")
        r = client.command("e", stop_after_rows=rows)
        a = np.array([float(x) for x in r.column("azimuth_deg")][:rows])
        want = (h + 180.0) % 360.0
        d = (a - want + 180.0) % 360.0 - 180.0
        az.append(float(np.mean(d)))
    for t in TILTS:
        set_pose(f"tilt{t}")
        r = client.command("m", stop_after_rows=rows)
        tilt = np.array([float(x) for x in r.column("tilt_deg")][:rows])
        tl.append(float(np.mean(tilt) - t))
    return Accuracy(method, az, tl)


def table(results: list[Accuracy]) -> str:
    lines = [f"{'method':<28} {'azimuth |err| mean':>18} {'max':>7} {'tilt |err| mean':>16} "
             f"{'max':>7}"]
    for r in results:
        lines.append(f"{r.method:<28} {r.azimuth_mean_abs:>16.2f} d {r.azimuth_max_abs:>5.2f} d "
                     f"{r.tilt_mean_abs:>14.3f} d {r.tilt_max_abs:>5.3f} d")
    return "\n".join(lines)
