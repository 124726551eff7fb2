"""``inclino simulate``: a scenario through the plant and the float model, to CSV.

The CSV has one row per sample and these column groups, in order:

* time and labels: ``t_s``, ``phase``;
* truth: ``truth_azimuth_deg`` (configured convention), ``truth_tilt_deg``,
  ``truth_rate_{x,y,z}_dps`` (body rates), ``truth_heading_rate_dps``
  (clockwise), ``set_value_deg`` (set angle during dwells, empty otherwise);
* raw counts: ``accel_{x,y,z}_raw``, ``gyro_{x,y,z}_raw``, ``mmc_{x,y,z}_raw``,
  ``bm_{x,y,z}_raw``;
* float model (L0): every signal of :func:`inclino.models.pipeline.run_float_model`.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .angles import angle_error
from .design import Design
from .pipeline import FloatRun, run_float_model
from .plant.scenario import load_scenario, run_plant

#: float-model outputs compared with the truth azimuth in the summary
AZIMUTH_OUTPUTS = (
    ("azimuth_mmc_deg", "MMC magnetometer (2.12)"),
    ("azimuth_bm_deg", "BM magnetometer (2.12)"),
    ("azimuth_tilt_comp_deg", "MMC tilt-compensated"),
    ("azimuth_gyro_rect_deg", "gyro rectangle (2.9)"),
    ("azimuth_gyro_trap_deg", "gyro trapezoid (2.10)"),
    ("azimuth_filter_deg", "complementary filter"),
)


def simulate(
    scenario: str | Path,
    design: Design,
    seed: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> FloatRun:
    """Load a scenario (name or path), simulate the plant, run the float model."""
    say = progress or (lambda _msg: None)
    sc = load_scenario(scenario)
    say(f"plant: {sc.name}, seed {sc.seed if seed is None else seed}")
    run = run_plant(sc, design, seed)
    say(f"float model: {run.trace.n} samples")
    return run_float_model(design, run)


def columns(frun: FloatRun) -> dict[str, np.ndarray]:
    """All CSV columns of a run, in order."""
    tr = frun.plant.trace
    cols: dict[str, np.ndarray] = {"t_s": tr.t_s, "phase": tr.phase}
    cols["truth_azimuth_deg"] = frun.signals["truth_azimuth_deg"]
    cols["truth_tilt_deg"] = tr.tilt_deg
    for i, a in enumerate("xyz"):
        cols[f"truth_rate_{a}_dps"] = tr.omega_b_dps[:, i]
    cols["truth_heading_rate_dps"] = tr.heading_rate_dps
    cols["set_value_deg"] = tr.set_value_deg
    for part, raw in (
        ("accel", frun.plant.accel_raw),
        ("gyro", frun.plant.gyro_raw),
        ("mmc", frun.plant.mmc_raw),
        ("bm", frun.plant.bm_raw),
    ):
        for i, a in enumerate("xyz"):
            cols[f"{part}_{a}_raw"] = raw[:, i]
    for k, v in frun.signals.items():
        if k not in cols:
            cols[k] = v
    return cols


def _fmt(v: object) -> str:
    if isinstance(v, np.integer | int):
        return str(int(v))
    if isinstance(v, np.floating | float):
        f = float(v)
        return "" if math.isnan(f) else f"{f:.10g}"
    return str(v)


def write_csv(frun: FloatRun, path: str | Path) -> Path:
    """Write the run to ``path`` (parent folders are created)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(frun)
    names = list(cols)
    n = frun.plant.trace.n
    with p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(names)
        for k in range(n):
            w.writerow([_fmt(cols[c][k]) for c in names])
    return p


def summary(frun: FloatRun) -> str:
    """A short text summary: calibration found and errors against the truth."""
    run = frun.plant
    cal = frun.calibration
    n = run.trace.n
    mask = frun.test_mask()
    lines = [
        f"scenario {run.scenario.name}: {n} samples, "
        f"{n / run.trace.sample_rate_hz:.1f} s, seed {run.seed}",
        f"  calibration: {cal.imu_samples} still samples, accel offset "
        + " ".join(f"{v:.1f}" for v in cal.accel_offset_cnt)
        + " cnt, gyro offset "
        + " ".join(f"{v:.1f}" for v in cal.gyro_offset_cnt)
        + " cnt",
        "  MMC hard iron "
        + " ".join(f"{v:.1f}" for v in cal.mmc.offset_cnt)
        + " cnt, scale "
        + " ".join(f"{v:.4f}" for v in cal.mmc.scale[:2])
        + "; BM hard iron "
        + " ".join(f"{v:.1f}" for v in cal.bm.offset_cnt)
        + " cnt, scale "
        + " ".join(f"{v:.4f}" for v in cal.bm.scale[:2]),
    ]
    lines += [f"  note: {note}" for note in cal.notes]
    if not mask.any():
        lines.append("  no test samples outside the calibration segments")
        return "\n".join(lines)
    truth = frun.signals["truth_azimuth_deg"][mask]
    lines.append(f"  errors on {int(mask.sum())} test samples (max / mean |error|, deg):")
    for key, label in AZIMUTH_OUTPUTS:
        e = np.abs(angle_error(frun.signals[key][mask], truth))
        lines.append(f"    azimuth {label:<26} {e.max():8.3f} / {e.mean():6.3f}")
    e = np.abs(frun.signals["tilt_deg"][mask] - run.trace.tilt_deg[mask])
    lines.append(f"    tilt (2.7){'':<24} {e.max():8.3f} / {e.mean():6.3f}")
    return "\n".join(lines)
