"""The float reference (level L0): the device's processing chain on a plant run.

What the firmware does, in the same order, with the CasADi blocks themselves: one
walk of the signal flow of models/system.py by
:func:`inclino.models.system_run.run_system`, whose signals are renamed here:

1. calibration, as on the device, from the run's own labelled segments:
   ``still`` (board flat, at rest): accel and gyro offsets by the streaming
   accumulator (1.4)(1.8); ``cal_turn`` (a 360 deg turn): running min/max of each
   magnetometer, hard iron (1.11) and the 2-D per-axis soft iron (1.19)..(1.22)
   (x and y: the axes in use for a flat compass; z keeps scale 1);
2. per sample: offsets applied (1.5)(1.9); roll, pitch, tilt (2.5)..(2.7);
   magnetometer azimuth (2.12) of each part in the configured convention and the
   tilt-compensated heading; gyro azimuth by rectangle (2.9) and trapezoid (2.10);
   the complementary filter on the gyro z rate and the MMC azimuth (4.8).

A run without a ``still`` segment uses zero IMU offsets, one
without ``cal_turn`` uses the zero-field count and unit scales; the result says so.
The gyro azimuths and the filter start from the first MMC azimuth, so that all
azimuths share the magnetometer's north (the device's gyro azimuth has no north of
its own; starting it there makes its error against the truth readable).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from . import fits
from .azimuth import compass_to_convention
from .design import Design
from .plant.scenario import PlantRun
from .system import Instance, system
from .system_run import phase_samples, run_system

FloatArray = NDArray[np.float64]

STILL_LABEL = "still"
CAL_TURN_LABEL = "cal_turn"
CALIBRATION_LABELS = (STILL_LABEL, CAL_TURN_LABEL)


@dataclass(frozen=True)
class MagCal:
    """Hard- and soft-iron parameters of one magnetometer, in its raw counts."""

    offset_cnt: FloatArray  # (3,) (1.11)
    scale: FloatArray  # (3,) (1.19)..(1.22); z = 1 for the 2-D method
    samples: int

    def parameters(self) -> dict[str, float]:
        p = {f"offset_{a}_cnt": float(v) for a, v in zip("xyz", self.offset_cnt, strict=True)}
        p |= {f"scale_{a}": float(v) for a, v in zip("xyz", self.scale, strict=True)}
        return p


@dataclass(frozen=True)
class Calibration:
    accel_offset_cnt: FloatArray  # (3,)
    gyro_offset_cnt: FloatArray  # (3,)
    mmc: MagCal
    bm: MagCal
    imu_samples: int
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class FloatRun:
    """Outputs of the float model on one plant run; arrays have N rows."""

    plant: PlantRun
    calibration: Calibration
    signals: dict[str, FloatArray] = field(default_factory=dict)

    def test_mask(self) -> NDArray[np.bool_]:
        """Samples outside the calibration segments (still, cal_turn, the six faces)."""
        phase = self.plant.trace.phase
        faces = np.char.startswith(phase.astype(str), "face_") | (phase == "level")
        return ~(np.isin(phase, CALIBRATION_LABELS) | faces)


def _needed(instances: list[Instance], signals: list[str]) -> list[Instance]:
    """The instances the given "instance.output" signals depend on, in data-flow order."""
    by_name = {i.name: i for i in instances}
    want = {s.split(".", 1)[0] for s in signals}
    for inst in reversed(instances):
        if inst.name not in want:
            continue
        refs = [*inst.inputs.values(), *inst.initial_from.values()]
        refs += [r for r in inst.parameters.values() if isinstance(r, str)]
        want |= {r.split(".", 1)[0] for r in refs if r.split(".", 1)[0] in by_name}
    return [i for i in instances if i.name in want]


def _calibrated_by(design: Design, run: PlantRun) -> dict[str, str]:
    """Part -> the instance whose calibrated counts feed the per-sample blocks.

    The design's method; a host-side fit the run cannot make (no faces, no turn)
    falls back to the device's own: the offsets of the ``still`` segment for the
    accelerometer, the per-axis min/max for a magnetometer.
    """
    meth = design.calibration
    six = meth.accelerometer == "six_position" and (
        fits.fit_parameters(design, run, "six_position.accel") is not None)
    by = {"accel": "accel_calibrate" if six else "accel_offset_apply"}
    for part in ("mmc", "bm"):
        ell = meth.magnetometer == "ellipse" and (
            fits.fit_parameters(design, run, f"ellipse.{part}") is not None)
        by[part] = f"{part}_calibrate_matrix" if ell else f"{part}_calibrate"
    return by


def _rewired(inst: Instance, by: dict[str, str]) -> Instance:
    """``inst`` with inputs from any calibration instance taken from ``by``'s instead."""
    cal = {"accel_offset_apply": "accel", "accel_calibrate": "accel"}
    cal |= {f"{p}{k}": p for p in ("mmc", "bm") for k in ("_calibrate", "_calibrate_matrix")}

    def src(ref: str) -> str:
        head, _, out = ref.partition(".")
        return f"{by[cal[head]]}.{out}" if head in cal else ref

    return replace(inst, inputs={k: src(v) for k, v in inst.inputs.items()})


def _x3(sig: dict[str, FloatArray], fmt: str) -> FloatArray:
    return np.array([float(sig[fmt.format(a=a)][-1]) for a in "xyz"])


def calibrate(design: Design, run: PlantRun, sig: dict[str, FloatArray] | None = None
              ) -> Calibration:
    """Calibration from the run's ``still`` and ``cal_turn`` segments (module docstring).

    ``sig``: the signals of :func:`inclino.models.system_run.run_system` on the run
    (computed here when not given); the values are the apply blocks' parameters.
    """
    if sig is None:
        sig = run_system(design, run, _needed(system(design), [
            "accel_offset_apply.ax_offset_cnt", "gyro_offset_apply.gx_offset_cnt",
            "mmc_calibrate.offset_x_cnt", "bm_calibrate.offset_x_cnt"])).signals
    notes: list[str] = []
    n_still = int(phase_samples(design, run, STILL_LABEL).size)
    n_turn = int(phase_samples(design, run, CAL_TURN_LABEL).size)
    if not n_still:
        notes.append("no 'still' segment: IMU offsets are zero")
    if not n_turn:
        notes.append("no 'cal_turn' segment: magnetometers use zero field and unit scale")

    def mag(part: str) -> MagCal:
        return MagCal(_x3(sig, part + "_calibrate.offset_{a}_cnt"),
                      _x3(sig, part + "_calibrate.scale_{a}"), n_turn)

    return Calibration(_x3(sig, "accel_offset_apply.a{a}_offset_cnt"),
                       _x3(sig, "gyro_offset_apply.g{a}_offset_cnt"),
                       mag("mmc"), mag("bm"), n_still, tuple(notes))


def run_float_model(design: Design, run: PlantRun) -> FloatRun:
    """Calibrate on the run, then run every per-sample block over it (L0).

    One walk of the signal flow (:func:`inclino.models.system_run.run_system`) over
    the instances the results need; the signals are renamed to the float run's.
    """
    by = _calibrated_by(design, run)
    names: dict[str, str] = {}
    names |= {f"accel_cal_{a}_cnt": f"{by['accel']}.a{a}_cal_cnt" for a in "xyz"}
    names |= {f"gyro_cal_{a}_cnt": f"gyro_offset_apply.g{a}_cal_cnt" for a in "xyz"}
    names |= {f"gyro_{a}_dps": f"gyro_to_dps.g{a}_dps" for a in "xyz"}
    names |= {f"{k}_deg": f"attitude.{k}_deg" for k in ("roll", "pitch", "tilt")}
    for part in ("mmc", "bm"):
        names |= {f"{part}_cal_{a}_cnt": f"{by[part]}.m{a}_cal_cnt" for a in "xyz"}
        names[f"azimuth_{part}_deg"] = f"{part}_azimuth.azimuth_deg"
    names["azimuth_tilt_comp_deg"] = "tilt_heading.azimuth_deg"
    names["azimuth_gyro_rect_deg"] = "gyro_rect.azimuth_deg"
    names["azimuth_gyro_trap_deg"] = "gyro_trap.azimuth_deg"
    names["azimuth_filter_deg"] = "comp_filter.azimuth_deg"
    cal_refs = ["accel_offset_apply.ax_offset_cnt", "gyro_offset_apply.gx_offset_cnt",
                "mmc_calibrate.offset_x_cnt", "bm_calibrate.offset_x_cnt"]
    insts = [_rewired(i, by) for i in system(design)]
    insts = _needed(insts, [*names.values(), *cal_refs])
    sig = run_system(design, run, insts).signals
    s = {k: sig[v] for k, v in names.items()}
    s["truth_azimuth_deg"] = compass_to_convention(run.trace.azimuth_deg,
                                                    design.output.azimuth_convention)
    s["truth_tilt_deg"] = run.trace.tilt_deg
    return FloatRun(run, calibrate(design, run, sig), s)


