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

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .design import Design
from .evaluate import evaluate_block
from .fits import fit_parameters
from .plant.scenario import PlantRun
from .system import FreeParameter, Instance, start_state, system

PHASE_LABELS = {"still": "still", "cal_turn": "cal_turn"}


@dataclass
class SystemRun:
    """Every signal "instance.name" (inputs, parameters, outputs) as a float series."""

    signals: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def raw_signals(plant: PlantRun, dtype: type = np.float64) -> dict[str, NDArray[Any]]:
    """The raw channels "raw.<part>_<axis>" as series of ``dtype`` (float for L0,
    int64 for the fixed-point levels)."""
    arrays = {
        "accel": plant.accel_raw,
        "gyro": plant.gyro_raw,
        "mmc": plant.mmc_raw,
        "bm": plant.bm_raw,
    }
    return {
        f"raw.{p}_{a}": arrays[p][:, i].astype(dtype) for p in arrays for i, a in enumerate("xyz")
    }


def phase_samples(design: Design, plant: PlantRun, phase: str) -> NDArray[np.int64]:
    """Indices of the samples an instance of this phase runs on."""
    if phase == "sample":
        return np.arange(plant.trace.n)
    idx = np.flatnonzero(plant.trace.phase == PHASE_LABELS[phase])
    if phase == "still":
        idx = idx[: design.sampling.calibration_samples]
    return idx.astype(np.int64)


def phase_inputs(
    design: Design,
    plant: PlantRun,
    inst: Instance,
    signals: Mapping[str, NDArray[Any]],
) -> tuple[NDArray[np.int64] | None, dict[str, NDArray[Any]]] | None:
    """The samples an instance runs on and its signal inputs, or None: none for its phase.

    A batch instance (samples None) takes the last value of what feeds it; a phase's
    instance takes its samples of a raw channel and the whole series of an upstream
    output (which ran on the same samples). Any level's signals (float or raw).
    """
    idx = None if inst.phase == "batch" else phase_samples(design, plant, inst.phase)
    if idx is not None and idx.size == 0:
        return None
    inputs: dict[str, NDArray[Any]] = {}
    for name in inst.block.signal_inputs:
        ref = inst.inputs[name]
        series = signals.get(ref)
        if series is None or series.size == 0:
            return None
        if idx is None:
            inputs[name] = series[-1:]
        elif ref.startswith("raw."):
            inputs[name] = series[idx]
        else:
            inputs[name] = series
    return idx, inputs


def parameter_source(
    design: Design,
    plant: PlantRun,
    inst: Instance,
    name: str,
    signals: Mapping[str, NDArray[Any]],
    fits: dict[str, dict[str, float] | None],
) -> tuple[str, Any]:
    """Where parameter ``name`` of ``inst`` comes from, and its value.

    ("signal", last value of the calibration result feeding it, in the level's own
    representation), ("free", a host-side fit's value or the declared default, real) or
    ("default", the instance's default when no calibration ran, real). ``fits`` caches
    the host-side fits (models/fits.py) over one run.
    """
    ref = inst.parameters[name]
    if isinstance(ref, FreeParameter):
        if ref.fit and ref.fit not in fits:
            fits[ref.fit] = fit_parameters(design, plant, ref.fit)
        got = fits.get(ref.fit) if ref.fit else None
        return "free", (got[name] if got else ref.default)
    if ref in signals:
        return "signal", signals[ref][-1]
    return "default", inst.defaults.get(name, 0.0)


def run_system(
    design: Design, plant: PlantRun, instances: list[Instance] | None = None
) -> SystemRun:
    """Evaluate every instance's block in float, in data-flow order."""
    out = SystemRun(raw_signals(plant))
    sig = out.signals
    fitted: dict[str, dict[str, float] | None] = {}
    for inst in instances or system(design):
        blk = inst.block
        found = phase_inputs(design, plant, inst, sig)
        if found is None:
            out.notes.append(f"{inst.name}: no samples for its phase ({inst.phase})")
            continue
        _, inputs = found
        params = {
            p: float(parameter_source(design, plant, inst, p, sig, fitted)[1])
            for p in blk.parameters
        }
        state = start_state(inst, {k: v[0] for k, v in sig.items() if v.size})
        res = evaluate_block(blk, inputs, params, state)
        for k, v in inputs.items():
            sig[f"{inst.name}.{k}"] = v
        for k, v in params.items():
            sig[f"{inst.name}.{k}"] = np.array([v])
        for k, v in res.items():
            sig[f"{inst.name}.{k}"] = v
    return out
