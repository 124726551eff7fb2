"""A generated chain (models/chains.py) run at a level on given raw samples.

The levels of verification/levels.py run the whole signal flow over a plant run
with its calibration phases. A *chain* is what the firmware runs for one command
or mode: the instances its outputs need, stepped on the raw samples it reads, with
the parameter set the device holds, and (a batch) its per-batch instances once at
the end. This module runs one chain the way the generated ``inc_chain_<name>``
does, from the same data (generated/manifest.json's "chains" section and
models/system.py's wiring and start rule), but composed here from the level's own
block steps: so comparing it with what the firmware printed checks the generated
chain and the application around it, not the blocks alone.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from inclino.codegen.ir import BlockIR, Signal
from inclino.models.design import Design
from inclino.models.system import Instance, system
from numpy.typing import NDArray

from .levels import StepFn, to_raw, to_real


@dataclass
class ChainResult:
    """Per-sample outputs (by the chain's output names) and the batch's results."""

    outputs: dict[str, NDArray[np.int64]] = field(default_factory=dict)
    results: dict[str, int] = field(default_factory=dict)


def manifest_chain(manifest: Mapping[str, Any], name: str) -> dict[str, Any]:
    """The chain ``name`` of generated/manifest.json; an unknown name lists the known."""
    chains = {c["name"]: c for c in manifest["chains"]["chains"]}
    if name not in chains:
        raise KeyError(f"generated/manifest.json: no chain {name!r}; known: {', '.join(chains)}")
    return dict(chains[name])


def _output(irs: Mapping[str, BlockIR], ref: str) -> Signal:
    inst, name = ref.split(".", 1)
    return next(s for s in irs[inst].outputs if s.name == name)


def _bam16(v: int, sig: Signal) -> int:
    if sig.fmt.bits == 32:
        return ((v + 0x8000) & 0xFFFFFFFF) >> 16
    return v


def _start(inst: Instance, ir: BlockIR, members: set[str], first: Mapping[str, int],
           irs: Mapping[str, BlockIR], init: Mapping[str, int]) -> dict[str, int]:
    """The start rule (models/system.py initial_from) in raw units, inside a chain."""
    state = dict(init)
    for out, st in zip(ir.state_pairs, ir.states, strict=True):
        src = inst.initial_from.get(out)
        if src is not None and src.split(".", 1)[0] in members:
            state[out] = to_raw(st, float(to_real(_output(irs, src), first[src])))
    return state


def run_chain_on(
    design: Design,
    chain: Mapping[str, Any],
    irs: Mapping[str, BlockIR],
    step_for: Callable[[BlockIR], StepFn],
    initial_for: Callable[[BlockIR], dict[str, int]],
    raw: Mapping[str, NDArray[np.int64]],
    params: Mapping[str, int],
) -> ChainResult:
    """Run ``chain`` (a manifest entry) on ``raw`` ("accel_x" ... per sample) with the
    parameter set ``params`` ("instance.param" -> raw integer)."""
    insts = {i.name: i for i in system(design)}
    members = set(chain["instances"])
    n = len(next(iter(raw.values()))) if raw else 0
    sig: dict[str, list[int]] = {f"raw.{k}": [int(x) for x in v] for k, v in raw.items()}
    steps = [m for m in chain["instances"] if insts[m].phase != "batch"]
    states = {m: initial_for(irs[m]) for m in steps}
    for k in range(n):
        for m in steps:
            inst, ir = insts[m], irs[m]
            ins = {s.name: sig[inst.inputs[s.name]][k] for s in ir.inputs}
            par = {s.name: params[f"{m}.{s.name}"] for s in ir.params}
            if k == 0:
                first = {key: v[0] for key, v in sig.items() if v}
                states[m] = _start(inst, ir, members, first, irs, states[m])
            outs, states[m] = step_for(ir)(ins, par, states[m])
            for o, v in outs.items():
                sig.setdefault(f"{m}.{o}", []).append(v)
    res = ChainResult()
    for o in chain["outputs"]:
        vals = sig.get(o["signal"], [])
        if o.get("bam16"):
            s = _output(irs, o["signal"])
            vals = [_bam16(v, s) for v in vals]
        res.outputs[o["name"]] = np.asarray(vals, dtype=np.int64)
    last = {key: v[-1] for key, v in sig.items() if v}
    for m in (x for x in chain["instances"] if insts[x].phase == "batch"):
        inst, ir = insts[m], irs[m]
        outs, _ = step_for(ir)({s.name: last[inst.inputs[s.name]] for s in ir.inputs}, {}, {})
        last |= {f"{m}.{o}": v for o, v in outs.items()}
    for r in chain.get("results", []):
        res.results[r["name"]] = int(last[r["signal"]])
    return res

