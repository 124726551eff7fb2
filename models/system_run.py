"""The float model (L0) of the whole signal flow of models/system.py on a plant run.

Every instance of :func:`inclino.models.system.system` is evaluated with its own
CasADi block (:func:`inclino.models.evaluate.evaluate_block`) in data-flow order,
in the device's phases: the IMU accumulators over the first
``sampling.calibration_samples`` samples of the ``still`` segment, the
magnetometer min/max over the ``cal_turn`` segment, the finalize blocks once on
their accumulators' last values, whose outputs then are the apply blocks'
parameters (the instance's defaults when the run lacks the segment), and every
per-sample instance over the whole run.

The code generator uses it for the simulation ranges of every signal.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .design import Design
from .evaluate import evaluate_block
from .fits import fit_parameters
from .plant.scenario import PlantRun
from .system import FreeParameter, Instance, system

PHASE_LABELS = {"still": "still", "cal_turn": "cal_turn"}


@dataclass
class SystemRun:
    """Every signal "instance.name" (inputs, parameters, outputs) as a float series."""

    signals: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def raw_signals(plant: PlantRun) -> dict[str, NDArray[np.float64]]:
    arrays = {
        "accel": plant.accel_raw,
        "gyro": plant.gyro_raw,
        "mmc": plant.mmc_raw,
        "bm": plant.bm_raw,
    }
    return {
        f"raw.{p}_{a}": arrays[p][:, i].astype(float) for p in arrays for i, a in enumerate("xyz")
    }


def phase_samples(design: Design, plant: PlantRun, phase: str) -> NDArray[np.int64]:
    """Indices of the samples an instance of this phase runs on."""
    if phase == "sample":
        return np.arange(plant.trace.n)
    idx = np.flatnonzero(plant.trace.phase == PHASE_LABELS[phase])
    if phase == "still":
        idx = idx[: design.sampling.calibration_samples]
    return idx.astype(np.int64)


def run_system(
    design: Design, plant: PlantRun, instances: list[Instance] | None = None
) -> SystemRun:
    """Evaluate every instance's block in float, in data-flow order."""
    out = SystemRun(raw_signals(plant))
    sig = out.signals
    fitted: dict[str, dict[str, float] | None] = {}
    for inst in instances or system(design):
        blk = inst.block
        idx = None if inst.phase == "batch" else phase_samples(design, plant, inst.phase)
        inputs: dict[str, NDArray[np.float64]] = {}
        for name in blk.signal_inputs:
            series = sig.get(inst.inputs[name])
            if series is None or series.size == 0:
                break
            if idx is None:
                inputs[name] = series[-1:]
            elif inst.inputs[name].startswith("raw."):
                inputs[name] = series[idx]
            else:
                inputs[name] = series
        if len(inputs) != len(blk.signal_inputs) or (idx is not None and idx.size == 0):
            out.notes.append(f"{inst.name}: no samples for its phase ({inst.phase})")
            continue
        params: dict[str, float] = {}
        for p in blk.parameters:
            ref = inst.parameters[p]
            if isinstance(ref, FreeParameter):
                if ref.fit and ref.fit not in fitted:
                    fitted[ref.fit] = fit_parameters(design, plant, ref.fit)
                got = fitted.get(ref.fit) if ref.fit else None
                params[p] = got[p] if got else ref.default
            elif ref in sig:
                params[p] = float(sig[ref][-1])
            else:
                params[p] = inst.defaults.get(p, 0.0)
        state = {}
        for o in blk.states:
            src = inst.initial_from.get(o)
            state[o] = float(sig[src][0]) if src in sig else inst.initial_state.get(o, 0.0)
        res = evaluate_block(blk, inputs, params, state)
        for k, v in inputs.items():
            sig[f"{inst.name}.{k}"] = v
        for k, v in params.items():
            sig[f"{inst.name}.{k}"] = np.array([v])
        for k, v in res.items():
            sig[f"{inst.name}.{k}"] = v
    return out
