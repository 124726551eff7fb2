"""The guided calibration of a board from the host (``inclino device calibrate``).

1. Magnetometers: the user turns the board slowly through a full circle, flat.
   The raw counts come from the device's check commands (``c`` for the MMC5633,
   ``h`` for the BM1422: raw and hard-iron corrected, nothing stored), one
   500-sample batch after the other until the circle is covered. Coverage is the
   share of the 36 sectors of 10 deg holding a sample, seen about the centre the
   samples' own min/max give; under ``MIN_COVERAGE`` after ``max_batches``
   batches the calibration is refused.
2. Accelerometer: six positions (models/fits.py FACES). For each, the device's
   ``l`` (raw IMU counts, 500 samples, nothing stored); the batch must be still
   (spread of every raw axis within the generated thresholds, codegen/checks.py,
   the same the device's ``k`` applies) and the face's axis must read about +-1 g.
3. Fit on the host with models/fits.py: ``ellipse`` (centre and 2x2 soft-iron
   matrix) for each magnetometer, ``six_position`` (offsets and scales) for the
   accelerometer; the gyro offsets (1.8) are the means over the six still faces.
4. Residuals before (the generated defaults) and after, the expected heading
   error, and a plot of raw against calibrated points.
5. Unless dry-run: the parameters as raw integers (verification/params.py),
   ``w``, then ``s`` compared bit for bit.

The user's part (turning, placing the board) goes through a :class:`Guide`: the
command line asks on the terminal; the tests move the virtual device.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from inclino.codegen.checks import still_thresholds
from inclino.models import fits
from inclino.models.design import Design
from numpy.typing import NDArray

from . import params as P
from .terminal_client import Reply, TerminalClient

SECTORS = 36
MIN_COVERAGE = 35 / 36  # a full circle, less one 10 deg sector
FACE_AXIS_MIN_G = 0.8  # the face's axis must read at least this (and the others under 0.5 g)
#: the groups a host calibration writes, and the fit that sets each
GROUPS = {"accel_calibrate": "six_position.accel", "mmc_calibrate_matrix": "ellipse.mmc",
          "bm_calibrate_matrix": "ellipse.bm", "gyro_offset_apply": "rest mean (1.8)"}


class CalibrationError(RuntimeError):
    """The data cannot give a calibration (too little coverage, board moving, wrong face)."""


class Guide(Protocol):
    def ask(self, step: str, text: str) -> None:
        """Tell the user what to do next and wait until they are ready."""

    def say(self, text: str) -> None: ...

    def coverage(self, part: str, share: float) -> None:
        """The live coverage indicator (0..1) during a turn."""


@dataclass
class MagTurn:
    part: str  # "mmc" or "bm"
    raw: NDArray[np.int64]  # (n, 3)
    coverage: float
    batches: int


@dataclass
class Face:
    face: str
    accel: NDArray[np.int64]  # (n, 3)
    gyro: NDArray[np.int64]
    tries: int


@dataclass
class HostCalibration:
    turns: dict[str, MagTurn]
    faces: list[Face]
    values: dict[str, float]  # "instance.param" -> real value
    residuals: dict[str, dict[str, float]] = field(default_factory=dict)
    raw: dict[str, int] = field(default_factory=dict)
    readback: P.ReadBack | None = None
    generation: str | None = None


def coverage(xy: NDArray[np.float64], centre: NDArray[np.float64] | None = None) -> float:
    """Share of the SECTORS sectors holding a point, about ``centre`` (default: the
    midpoint of the points' min/max, (1.11))."""
    if len(xy) < 2:
        return 0.0
    c = (xy.max(axis=0) + xy.min(axis=0)) / 2.0 if centre is None else centre
    ang = np.arctan2(xy[:, 1] - c[1], xy[:, 0] - c[0])
    sec = np.floor((ang + math.pi) / (2 * math.pi) * SECTORS).astype(int) % SECTORS
    return len(np.unique(sec)) / SECTORS


def _cols(reply: Reply, names: list[str]) -> NDArray[np.int64]:
    return np.array([[int(float(v)) for v in vals]
                     for vals in zip(*(reply.column(n) for n in names), strict=True)],
                    dtype=np.int64).reshape(-1, len(names))


def record_turn(client: TerminalClient, guide: Guide, part: str, max_batches: int = 4) -> MagTurn:
    letter = {"mmc": "c", "bm": "h"}[part]
    name = {"mmc": "MMC5633", "bm": "BM1422"}[part]
    guide.ask(f"turn_{part}", f"{name}: keep the board flat and turn it slowly through a full "
              f"circle (or more), {max_batches * 5} s at most")
    pts: list[NDArray[np.int64]] = []
    share = 0.0
    def on_line(reply: Reply, ln: str) -> None:
        """The live indicator: every 25 rows, the coverage of all rows so far."""
        if reply.header and reply.rows and ln[:1].isdigit() and len(reply.rows) % 25 == 0:
            live = np.array([(float(r[1]), float(r[2])) for r in reply.rows])
            guide.coverage(part, coverage(np.vstack([*(p[:, :2] for p in pts), live])
                                          .astype(float)))

    for b in range(1, max_batches + 1):
        reply = client.command(letter, on_line=on_line)
        pts.append(_cols(reply, ["mx_raw", "my_raw", "mz_raw"]))
        share = coverage(np.vstack(pts)[:, :2].astype(float))
        guide.coverage(part, share)
        if share >= MIN_COVERAGE:
            return MagTurn(part, np.vstack(pts), share, b)
    raise CalibrationError(
        f"{name}: the turn covers {share:.0%} of the circle ({round(share * SECTORS)} of "
        f"{SECTORS} sectors of 10 deg) in {max_batches} batches, at least "
        f"{MIN_COVERAGE:.0%} is needed; turn the board through a full circle and run again")


def record_face(client: TerminalClient, guide: Guide, design: Design, face: str,
                tries: int = 3) -> Face:
    axis = "xyz".index(face[0])
    sign = 1 if face[1] == "+" else -1
    th = still_thresholds(design)
    lsb = design.accel.lsb_per_g
    msg = ""
    for t in range(1, tries + 1):
        guide.ask(f"face_{face}", f"{msg}place the board with its {face[0]} axis pointing "
                  f"{'up' if sign > 0 else 'down'} (face {face}) and keep it still")
        reply = client.command("l")
        acc = _cols(reply, ["ax_raw", "ay_raw", "az_raw"])
        gyr = _cols(reply, ["gx_raw", "gy_raw", "gz_raw"])
        sa = acc.max(axis=0) - acc.min(axis=0)
        sg = gyr.max(axis=0) - gyr.min(axis=0)
        mean_g = acc.mean(axis=0) / lsb
        if sg.max() > th.gyro_spread_max_cnt or sa.max() > th.accel_spread_max_cnt:
            which = ("gyro", int(np.argmax(sg)), int(sg.max()), th.gyro_spread_max_cnt) \
                if sg.max() > th.gyro_spread_max_cnt else \
                ("accel", int(np.argmax(sa)), int(sa.max()), th.accel_spread_max_cnt)
            msg = (f"the board moved ({which[0]}_{'xyz'[which[1]]} spread {which[2]} counts > "
                   f"{which[3]}); ")
            guide.say(f"face {face}: {msg}again")
            continue
        others = [abs(mean_g[i]) for i in range(3) if i != axis]
        if sign * mean_g[axis] < FACE_AXIS_MIN_G or max(others) > 0.5:
            msg = (f"the board is not on face {face} (reads x={mean_g[0]:+.2f} "
                   f"y={mean_g[1]:+.2f} z={mean_g[2]:+.2f} g); ")
            guide.say(f"face {face}: {msg}again")
            continue
        return Face(face, acc, gyr, t)
    raise CalibrationError(f"face {face}: no still batch on the face in {tries} tries ({msg}"
                           "nothing was written)")


def fit(design: Design, turns: dict[str, MagTurn], faces: list[Face]) -> dict[str, float]:
    values: dict[str, float] = {}
    for part, turn in turns.items():
        ph = np.full(len(turn.raw), "cal_turn")
        for k, v in fits.ellipse(turn.raw, ph).items():
            values[f"{part}_calibrate_matrix.{k}"] = v
    acc = np.vstack([f.accel for f in faces])
    ph = np.concatenate([np.full(len(f.accel), f"face_{f.face}") for f in faces])
    for k, v in fits.six_position(design, acc, ph).items():
        values[f"accel_calibrate.{k}"] = v
    gyr = np.vstack([f.gyro for f in faces]).astype(float)
    for i, a in enumerate("xyz"):
        values[f"gyro_offset_apply.g{a}_offset_cnt"] = float(gyr[:, i].mean())  # (1.8)
    return values


def _matrix(values: dict[str, float], part: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    c = np.array([values[f"{part}_calibrate_matrix.c_{a}_cnt"] for a in "xyz"])
    w = np.array([[values[f"{part}_calibrate_matrix.w_{i}{j}"] for j in range(3)]
                  for i in range(3)])
    return c, w


def default_values(design: Design) -> dict[str, float]:
    """The generated defaults of the groups a host calibration writes (models/system.py)."""
    from inclino.models.system import FreeParameter, system

    out: dict[str, float] = {}
    for inst in system(design):
        if inst.name not in GROUPS:
            continue
        free = {p: v.default for p, v in inst.parameters.items() if isinstance(v, FreeParameter)}
        for k, v in {**inst.defaults, **free}.items():
            out[f"{inst.name}.{k}"] = float(v)
    return out


def residuals(design: Design, turns: dict[str, MagTurn], faces: list[Face],
              before: dict[str, float], after: dict[str, float]) -> dict[str, dict[str, float]]:
    """Radius residuals of the turns (RMS of |W (m - c)| about its mean, % of the
    mean) and the heading error they imply (RMS, deg: an ellipse whose radius
    varies by r RMS on a circle of radius R turns the heading by about r / R rad
    RMS): per sample (noise included) and the calibration's own (the radius
    averaged per 10 deg sector first); and the accelerometer's |a| - 1 g over
    the six faces (RMS, mg)."""
    out: dict[str, dict[str, float]] = {}
    for part, turn in turns.items():
        row: dict[str, float] = {}
        for tag, vals in (("before", before), ("after", after)):
            c, w = _matrix(vals, part)
            m = (turn.raw.astype(float) - c) @ w.T
            r = np.hypot(m[:, 0], m[:, 1])
            row[f"radius_rms_pct_{tag}"] = float(100 * np.std(r) / np.mean(r))
            row[f"heading_rms_deg_{tag}"] = float(np.degrees(np.std(r) / np.mean(r)))
            # the calibration's own part: the radius averaged in each 10 deg sector
            # (the noise averages out), its spread over the sectors
            sec = np.floor((np.arctan2(m[:, 1], m[:, 0]) + math.pi) / (2 * math.pi) * SECTORS)
            means = np.array([r[sec == k].mean() for k in np.unique(sec)])
            row[f"heading_sys_deg_{tag}"] = float(np.degrees(np.std(means) / np.mean(r)))
        out[part] = row
    lsb = design.accel.lsb_per_g
    acc = np.vstack([f.accel for f in faces]).astype(float)
    row = {}
    for tag, vals in (("before", before), ("after", after)):
        off = np.array([vals[f"accel_calibrate.offset_{a}_cnt"] for a in "xyz"])
        sc = np.array([vals[f"accel_calibrate.scale_{a}"] for a in "xyz"])
        g = np.linalg.norm((acc - off) * sc, axis=1) / lsb
        row[f"g_rms_mg_{tag}"] = float(1000 * np.sqrt(np.mean((g - 1.0) ** 2)))
    out["accel"] = row
    return out


def plot(turns: dict[str, MagTurn], faces: list[Face], values: dict[str, float],
         design: Design, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(turns) + 1, figsize=(5 * (len(turns) + 1), 4.6))
    for ax, (part, turn) in zip(axes, turns.items(), strict=False):
        c, w = _matrix(values, part)
        raw = turn.raw.astype(float)
        cal = (raw - c) @ w.T
        ax.plot(raw[:, 0] - raw[:, 0].mean(), raw[:, 1] - raw[:, 1].mean(), ".", ms=2,
                label="raw (about its mean)")
        ax.plot(cal[:, 0], cal[:, 1], ".", ms=2, label="calibrated")
        ax.set_aspect("equal")
        ax.set_title(f"{part}: {len(raw)} samples, coverage {turn.coverage:.0%}")
        ax.set_xlabel("x [counts]")
        ax.set_ylabel("y [counts]")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    ax = axes[-1]
    lsb = design.accel.lsb_per_g
    off = np.array([values[f"accel_calibrate.offset_{a}_cnt"] for a in "xyz"])
    sc = np.array([values[f"accel_calibrate.scale_{a}"] for a in "xyz"])
    for f in faces:
        raw = f.accel.astype(float)
        ax.plot(np.linalg.norm(raw, axis=1) / lsb, ".", ms=1, color="C0")
        ax.plot(np.linalg.norm((raw - off) * sc, axis=1) / lsb, ".", ms=1, color="C1")
    ax.axhline(1.0, color="k", lw=0.5)
    ax.set_title("accelerometer |a|, six faces: raw (blue), calibrated (orange)", fontsize=9)
    ax.set_ylabel("|a| [g]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def calibrate(client: TerminalClient, guide: Guide, design: Design, *, dry_run: bool = False,
              plot_path: Path | None = None, max_batches: int = 4,
              formats: dict[str, P.ParamFormat] | None = None) -> HostCalibration:
    """The whole guided host calibration (module docstring)."""
    turns = {part: record_turn(client, guide, part, max_batches) for part in ("mmc", "bm")}
    faces = [record_face(client, guide, design, f) for f in fits.FACES]
    values = fit(design, turns, faces)
    before = default_values(design)
    cal = HostCalibration(turns, faces, values, residuals(design, turns, faces, before, values))
    if plot_path is not None:
        plot(turns, faces, values, design, plot_path)
    cal.raw = P.to_raw_params(values, formats)  # refuses an out-of-range fit before writing
    if dry_run:
        return cal
    reply = P.write_params(client, cal.raw)
    cal.generation = reply.values.get("generation")
    cal.readback = P.read_back(client, cal.raw)
    return cal


DEVICE_STEPS: list[tuple[str, str]] = [
    ("k", "lay the board flat and keep it still"),
    ("a", "MMC5633 hard iron: turn the board flat through more than a full circle in 5 s"),
    ("b", "MMC5633 soft iron: turn it again through more than a full circle"),
    ("f", "BM1422 hard iron: turn it again through more than a full circle"),
    ("g", "BM1422 soft iron: turn it again through more than a full circle"),
]


def calibrate_on_device(client: TerminalClient, guide: Guide,
                        steps: list[tuple[str, str]] | None = None) -> dict[str, Reply]:
    """The board's own per-axis methods (k, a, b, f, g), each stored by the device."""
    out: dict[str, Reply] = {}
    for letter, text in steps or DEVICE_STEPS:
        guide.ask(f"device_{letter}", text)
        out[letter] = client.command(letter)
    out["s"] = client.command("s")
    return out

