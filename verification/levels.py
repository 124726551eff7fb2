"""Run the device's signal flow (models/system.py) over a plant run at one level.

The same runner drives every level of docs/architecture.md, "Levels and what each
proves": L1 (the Python twin) and L2 (the generated C through ctypes) step each
instance on raw integers; L0 (the CasADi float model) is evaluated block by block on
the *same* inputs as L1, converted to real values, so each block's quantisation error
is measured on its own, against the bound generated/manifest.json states.

The device's order is kept: the IMU accumulators run over the first
``sampling.calibration_samples`` samples of the run's ``still`` segment, the
magnetometer min/max over its ``cal_turn`` segment, the finalize blocks once after
them; their outputs are the apply blocks' parameters (defaults when a run lacks
the segment). Every per-sample instance then runs over the whole run.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from inclino.codegen.ir import BlockIR, Signal
from inclino.models.angles import wrap180
from inclino.models.design import Design
from inclino.models.evaluate import evaluate_block
from inclino.models.plant.scenario import PlantRun
from inclino.models.system import Instance, system
from inclino.models.system_run import parameter_source, phase_inputs, raw_signals
from numpy.typing import NDArray

#: a level's step: (inputs, params, state) -> (outputs, new state), raw integers
StepFn = Callable[
    [Mapping[str, int], Mapping[str, int], Mapping[str, int]],
    tuple[dict[str, int], dict[str, int]],
]
#: a level's whole-series run: (inputs {name: int64 array}, params, initial state)
#: -> outputs {name: int64 array}, the state threaded through the samples
SeriesFn = Callable[
    [Mapping[str, NDArray[np.int64]], Mapping[str, int], Mapping[str, int]],
    dict[str, NDArray[np.int64]],
]


def series_from_step(step: StepFn, outputs: list[str]) -> SeriesFn:
    """A whole-series run made of one step per sample."""

    def run(inputs: Mapping[str, NDArray[np.int64]], params: Mapping[str, int],
            state: Mapping[str, int]) -> dict[str, NDArray[np.int64]]:
        names = list(inputs)
        cols = [np.asarray(inputs[k]).tolist() for k in names]
        n = len(cols[0]) if cols else 0
        outs: dict[str, list[int]] = {o: [] for o in outputs}
        st = dict(state)
        for k in range(n):
            o, st = step({nm: col[k] for nm, col in zip(names, cols, strict=True)}, params, st)
            for key, v in o.items():
                outs[key].append(v)
        return {k: np.asarray(v, dtype=np.int64) for k, v in outs.items()}

    return run



def to_raw(s: Signal, value: float) -> int:
    """A real value in signal ``s``'s format (nearest; angles modulo a turn)."""
    r = round(value / s.fmt.scale)
    if s.modular:
        return r % (1 << s.fmt.bits)
    return max(s.fmt.raw_min, min(s.fmt.raw_max, r))


def to_real(s: Signal, raw: NDArray[np.int64] | int) -> NDArray[np.float64]:
    return np.asarray(raw, dtype=float) * s.fmt.scale


@dataclass
class InstanceRun:
    """What one instance saw and produced during a chain run (raw integers)."""

    ir: BlockIR
    inputs: dict[str, NDArray[np.int64]]
    params: dict[str, int]
    initial_state: dict[str, int]
    outputs: dict[str, NDArray[np.int64]]
    samples: NDArray[np.int64]  # indices into the plant run


@dataclass
class ChainRun:
    design: Design
    plant: PlantRun
    runs: dict[str, InstanceRun] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def run_chain(
    design: Design,
    irs: list[BlockIR],
    plant: PlantRun,
    step_for: Callable[[BlockIR], StepFn] | None = None,
    instances: list[Instance] | None = None,
    series_for: Callable[[BlockIR], SeriesFn] | None = None,
) -> ChainRun:
    """Run every instance in data-flow order with the level's step (or series) functions."""
    insts = {i.name: i for i in (instances or system(design))}
    signals: dict[str, NDArray[np.int64]] = raw_signals(plant, np.int64)
    chain = ChainRun(design, plant)
    fits: dict[str, dict[str, float] | None] = {}
    for ir in irs:
        inst = insts[ir.instance]
        # a batch instance runs once, on the last value of what feeds it
        found = phase_inputs(design, plant, inst, signals)
        if found is None:
            chain.notes.append(f"{ir.instance}: no samples for its phase ({inst.phase})")
            continue
        src_idx, found_inputs = found
        inputs = {s.name: found_inputs[s.name] for s in ir.inputs}
        params = resolve_params(design, plant, inst, ir, signals, fits, chain.notes)
        state: dict[str, int] = {}
        for out, sig in zip(ir.state_pairs, ir.states, strict=True):
            src = inst.initial_from.get(out)
            if src is not None and src in signals:
                up_sig = next(x for x in _all_outputs(irs) if f"{x[0]}.{x[1].name}" == src)[1]
                state[out] = to_raw(sig, float(to_real(up_sig, int(signals[src][0]))))
            else:
                state[out] = to_raw(sig, inst.initial_state.get(out, 0.0))
        if series_for is not None:
            run = series_for(ir)
        elif step_for is not None:
            run = series_from_step(step_for(ir), [o.name for o in ir.outputs])
        else:
            raise ValueError("run_chain: give step_for or series_for")
        out_arr = run(inputs, params, state)
        n = next(iter(inputs.values())).size
        chain.runs[ir.instance] = InstanceRun(
            ir,
            inputs,
            params,
            state,
            out_arr,
            np.arange(n) if src_idx is None else src_idx,
        )
        for k, v in out_arr.items():
            signals[f"{ir.instance}.{k}"] = v
    return chain


def resolve_params(
    design: Design,
    plant: PlantRun,
    inst: Instance,
    ir: BlockIR,
    signals: Mapping[str, NDArray[np.int64]],
    fits: dict[str, dict[str, float] | None],
    notes: list[str],
) -> dict[str, int]:
    """An instance's parameters (raw): a host-side fit, a calibration result or a default."""
    params: dict[str, int] = {}
    for s in ir.params:
        kind, value = parameter_source(design, plant, inst, s.name, signals, fits)
        if kind == "signal":
            params[s.name] = int(value)
        else:
            params[s.name] = to_raw(s, value)
        if kind == "default":
            notes.append(f"{ir.instance}.{s.name}: default (no calibration)")
    return params


def _all_outputs(irs: list[BlockIR]) -> list[tuple[str, Signal]]:
    return [(ir.instance, s) for ir in irs for s in ir.outputs]


@dataclass(frozen=True)
class BoundCheck:
    instance: str
    output: str
    samples: int
    max_error: float
    bound: float
    worst_sample: int

    @property
    def ok(self) -> bool:
        return self.max_error <= self.bound * (1 + 1e-9) + 1e-12


def float_model_errors(
    chain: ChainRun, instances: list[Instance] | None = None
) -> list[BoundCheck]:
    """L0 on each instance's L1 inputs vs L1's outputs: the per-block quantisation error."""
    insts = {i.name: i for i in (instances or system(chain.design))}
    checks = []
    for name, run in chain.runs.items():
        ir = run.ir
        blk = insts[name].block
        sig = {s.name: s for s in (*ir.inputs, *ir.params, *ir.outputs)}
        real_in = {k: to_real(sig[k], v) for k, v in run.inputs.items()}
        real_par = {k: float(to_real(sig[k], v)) for k, v in run.params.items()}
        outs = {s.name: s for s in ir.outputs}
        init = {o: float(to_real(outs[o], run.initial_state[o])) for o in ir.state_pairs}
        l0 = evaluate_block(blk, real_in, real_par, init)
        for s in ir.outputs:
            fixed = to_real(s, run.outputs[s.name])
            ref = l0[s.name]
            diff = np.abs(wrap180(fixed - ref)) if s.modular else np.abs(fixed - ref)
            worst = int(np.argmax(diff)) if diff.size else -1
            checks.append(
                BoundCheck(
                    name,
                    s.name,
                    int(diff.size),
                    float(diff.max()) if diff.size else 0.0,
                    s.error,
                    worst,
                )
            )
    return checks
