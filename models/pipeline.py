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
from .system import FreeParameter, Instance, system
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


def _fit_keys(inst: Instance) -> set[str]:
    return {p.fit for p in inst.parameters.values() if isinstance(p, FreeParameter) and p.fit}


def _calibrated_by(design: Design, run: PlantRun, insts: list[Instance]) -> dict[str, str]:
    """Part -> the instance whose calibrated counts feed the per-sample blocks.

    The one the design wires (models/system.py, ``Instance.calibrates``); when it
    needs a host-side fit the run cannot make (no faces, no turn), the part's
    calibration without one, the device's own: the offsets of the ``still`` segment
    for the accelerometer, the per-axis min/max for a magnetometer.
    """
    used = {ref.split(".", 1)[0] for i in insts for ref in i.inputs.values()}
    by: dict[str, str] = {}
    for part in dict.fromkeys(i.calibrates for i in insts if i.calibrates):
        cands = [i for i in insts if i.calibrates == part]
        wired = next((i for i in cands if i.name in used), cands[0])
        if all(fits.fit_parameters(design, run, f) is not None for f in _fit_keys(wired)):
            by[part] = wired.name
        else:
            by[part] = next(i.name for i in cands if not _fit_keys(i))
    return by


def _own_calibration(insts: list[Instance]) -> dict[str, Instance]:
    """Part -> the device's own calibration of it (no host-side fit)."""
    return {i.calibrates: i for i in insts if i.calibrates and not _fit_keys(i)}


def _rewired(inst: Instance, by: dict[str, str], part_of: dict[str, str]) -> Instance:
    """``inst`` with inputs from any calibration instance taken from ``by``'s instead."""

    def src(ref: str) -> str:
        head, _, out = ref.partition(".")
        return f"{by[part_of[head]]}.{out}" if head in part_of else ref

    return replace(inst, inputs={k: src(v) for k, v in inst.inputs.items()})


def _last(sig: dict[str, FloatArray], inst: Instance, prefix: str = "") -> FloatArray:
    """The final values of ``inst``'s parameters (those starting with ``prefix``)."""
    return np.array([float(sig[f"{inst.name}.{p}"][-1]) for p in inst.block.parameters
                     if p.startswith(prefix)])


def calibrate(design: Design, run: PlantRun, sig: dict[str, FloatArray] | None = None
              ) -> Calibration:
    """Calibration from the run's ``still`` and ``cal_turn`` segments (module docstring).

    ``sig``: the signals of :func:`inclino.models.system_run.run_system` on the run
    (computed here when not given); the values are the parameters of the device's
    own calibration of each part.
    """
    own = _own_calibration(system(design))
    if sig is None:
        refs = [f"{i.name}.{i.block.parameters[0]}" for i in own.values()]
        sig = run_system(design, run, _needed(system(design), refs)).signals
    notes: list[str] = []
    n_still = int(phase_samples(design, run, STILL_LABEL).size)
    n_turn = int(phase_samples(design, run, CAL_TURN_LABEL).size)
    if not n_still:
        notes.append("no 'still' segment: IMU offsets are zero")
    if not n_turn:
        notes.append("no 'cal_turn' segment: magnetometers use zero field and unit scale")

    def mag(part: str) -> MagCal:
        return MagCal(_last(sig, own[part], "offset_"), _last(sig, own[part], "scale_"), n_turn)

    return Calibration(_last(sig, own["accel"]), _last(sig, own["gyro"]),
                       mag("mmc"), mag("bm"), n_still, tuple(notes))


def run_float_model(design: Design, run: PlantRun) -> FloatRun:
    """Calibrate on the run, then run every per-sample block over it (L0).

    One walk of the signal flow (:func:`inclino.models.system_run.run_system`) over
    the instances the results need; the signals are renamed to the float run's.
    """
    system_insts = system(design)
    by = _calibrated_by(design, run, system_insts)
    part_of = {i.name: i.calibrates for i in system_insts if i.calibrates}
    names: dict[str, str] = {}
    for inst in system_insts:
        if inst.name in part_of and by[part_of[inst.name]] != inst.name:
            continue  # a calibration the run does not use
        names |= {fname: f"{inst.name}.{out}" for out, fname in inst.float_names.items()}
    cal_refs = [f"{i.name}.{p}" for i in _own_calibration(system_insts).values()
                for p in i.block.parameters]
    insts = [_rewired(i, by, part_of) for i in system_insts]
    insts = _needed(insts, [*names.values(), *cal_refs])
    sig = run_system(design, run, insts).signals
    s = {k: sig[v] for k, v in names.items()}
    s["truth_azimuth_deg"] = compass_to_convention(run.trace.azimuth_deg,
                                                    design.output.azimuth_convention)
    s["truth_tilt_deg"] = run.trace.tilt_deg
    return FloatRun(run, calibrate(design, run, sig), s)


