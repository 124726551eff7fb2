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
from inclino.models import fits
from inclino.models.design import Design
from numpy.typing import NDArray

from .terminal_client import TerminalClient
from .vdevice import SEGMENTS, STRONG_ERRORS, scenario_csv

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
    lines = [f"{'method':<30} {'azimuth |err| mean':>18} {'max':>7} {'tilt |err| mean':>16} "
             f"{'max':>7}"]
    for r in results:
        lines.append(f"{r.method:<30} {r.azimuth_mean_abs:>16.2f} d {r.azimuth_max_abs:>5.2f} d "
                     f"{r.tilt_mean_abs:>14.3f} d {r.tilt_max_abs:>5.3f} d")
    return "\n".join(lines)


def _raw(csv: Path, cols: list[str], n: int | None = None) -> NDArray[np.float64]:
    lines = csv.read_text().splitlines()
    head = lines[0].split(",")
    idx = [head.index(c) for c in cols]
    rows = [ln.split(",") for ln in lines[1:]][:n]
    return np.array([[float(r[i]) for i in idx] for r in rows])


def _truth(csv: Path, col: str) -> float:
    return float(_raw(csv, [col], 1)[0, 0])


def _azimuth(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    """(2.12) in the device convention (north = 180), as models/azimuth.py."""
    return (180.0 - np.degrees(np.arctan2(x, y))) % 360.0


def predict(design: Design, csvs: dict[str, Path], batch: int = 500) -> list[Accuracy]:
    """What the float model predicts for both methods on the same scenario files:
    the board's own (1.11) (1.19)..(1.22) on a 500-sample turn and (1.4) flat at rest,
    against the host's ellipse and six-position fits (models/fits.py); the MMC
    azimuth and the tilt (2.7) on the same poses, in floating point."""
    turn = _raw(csvs["turn"], ["mmc_x_raw", "mmc_y_raw", "mmc_z_raw"], batch)
    lo, hi = turn.min(axis=0), turn.max(axis=0)
    off = (hi + lo) / 2.0  # (1.11)
    delta = (hi - lo) / 2.0  # (1.19)
    scale = np.mean(delta[:2]) / delta[:2]  # (1.20) (1.21)
    ell = fits.ellipse(turn.astype(np.int64), np.full(len(turn), "cal_turn"))
    c = np.array([ell["c_x_cnt"], ell["c_y_cnt"]])
    w = np.array([[ell["w_00"], ell["w_01"]], [ell["w_10"], ell["w_11"]]])
    acc_cols = ["accel_x_raw", "accel_y_raw", "accel_z_raw"]
    flat = _raw(csvs["flat"], acc_cols, batch)
    lsb = design.accel.lsb_per_g
    k_off = flat.mean(axis=0) - np.array([0.0, 0.0, lsb])  # (1.4), z less 1 g
    faces = [(f, _raw(csvs[f"face_{f}"], acc_cols, batch)) for f in fits.FACES]
    acc = np.vstack([a for _, a in faces]).astype(np.int64)
    ph = np.concatenate([np.full(len(a), f"face_{f}") for f, a in faces])
    six = fits.six_position(design, acc, ph)
    s_off = np.array([six[f"offset_{a}_cnt"] for a in "xyz"])
    s_sc = np.array([six[f"scale_{a}"] for a in "xyz"])
    out = []
    for method in ("board's own k, a, b (float)", "host fit (float)"):
        az_err, tilt_err = [], []
        for h in HEADINGS:
            csv = csvs[f"az{h}"]
            m = _raw(csv, ["mmc_x_raw", "mmc_y_raw"], 100)
            xy = (m - off[:2]) * scale if method.startswith("board") else (m - c) @ w.T
            d = (_azimuth(xy[:, 0], xy[:, 1]) - _truth(csv, "truth_azimuth_deg") + 180) % 360 - 180
            az_err.append(float(np.mean(d)))
        for t in TILTS:
            csv = csvs[f"tilt{t}"]
            a = _raw(csv, acc_cols, 100)
            cal = a - k_off if method.startswith("board") else (a - s_off) * s_sc
            tilt = np.degrees(np.arccos(cal[:, 2] / np.linalg.norm(cal, axis=1)))
            tilt_err.append(float(np.mean(tilt) - _truth(csv, "truth_tilt_deg")))
        out.append(Accuracy(method, az_err, tilt_err))
    return out


def calibration_scenarios(out_dir: Path, sensors: str = STRONG_ERRORS) -> dict[str, Path]:
    """Every scenario a calibration and its accuracy table need: the steps of
    verification/vdevice.py SEGMENTS and the poses above."""
    out = {k: scenario_csv(out_dir, k, v, sensors) for k, v in SEGMENTS.items()}
    out.update(pose_scenarios(out_dir, sensors))
    return out
