"""The float baseline of the cost comparison: the L0 model's own C (CasADi codegen).

The per-sample update the firmware runs (calibrate, tilt, azimuth, gyro
integration, filter) is composed from the same CasADi blocks the fixed-point code
comes from, then emitted by CasADi's ``Function.generate`` in single precision
(``casadi_real = float``): an independent, fair float C of the L0 model, which on
the AVR (and the PIC24) runs on the soft-float library.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
from inclino.models.design import Design, load_design
from inclino.models.system import system


def update_outputs(design: Design) -> tuple[str, ...]:
    """What the per-sample update computes: the device's outputs (the instances
    models/system.py marks ``update_output``)."""
    return tuple(i.name for i in system(design) if i.update_output)


#: the device's outputs of the default design
UPDATE_OUTPUTS = update_outputs(load_design())


def update_instances(design: Design) -> tuple[str, ...]:
    """The per-sample instances the outputs depend on, in data-flow order (they follow
    design.toml [calibration]: e.g. accel_calibrate or accel_offset_apply)."""
    insts = system(design)
    by_name = {i.name: i for i in insts}
    need: set[str] = set()
    stack = list(update_outputs(design))
    while stack:
        name = stack.pop()
        if name in need:
            continue
        need.add(name)
        for ref in by_name[name].inputs.values():
            up = ref.split(".", 1)[0]
            if up != "raw" and by_name[up].phase == "sample":
                stack.append(up)
    return tuple(i.name for i in insts if i.name in need)


#: the per-sample update of the default design
UPDATE = update_instances(load_design())


def update_function(design: Design) -> ca.Function:
    """One SX Function: raw counts, calibration parameters and state -> the outputs."""
    insts = {i.name: i for i in system(design)}
    update = update_instances(design)
    shown = set(update_outputs(design))
    env: dict[str, ca.SX] = {}
    ins: dict[str, ca.SX] = {}
    outs: dict[str, ca.SX] = {}
    for name in update:
        inst = insts[name]
        blk = inst.block
        args: dict[str, ca.SX] = {}
        for s in blk.signal_inputs:
            ref = inst.inputs[s]
            if ref not in env:
                sym = ca.SX.sym(ref.replace(".", "_"))
                env[ref] = sym
                ins[ref.replace(".", "_")] = sym
            args[s] = env[ref]
        for p in blk.parameters:
            key = f"{name}_{p}"
            sym = ca.SX.sym(key)
            ins[key] = sym
            args[p] = sym
        for out, prev in blk.states.items():
            key = f"{name}_{out}_prev"
            sym = ca.SX.sym(key)
            ins[key] = sym
            args[prev] = sym
        res = blk.function(**args)
        for k, v in res.items():
            env[f"{name}.{k}"] = v
            if name in shown or k in blk.states:
                outs[f"{name}_{k}"] = v
    return ca.Function("inc_float_update", list(ins.values()), list(outs.values()),
                       list(ins), list(outs))


def generate_c(design: Design, out_dir: Path) -> Path:
    """Write ``inc_float_update.c`` (CasADi codegen, single precision) into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    fn = update_function(design)
    cg = ca.CodeGenerator("inc_float_update.c", {"casadi_real": "float", "with_header": True,
                                                 "casadi_int": "long"})
    cg.add(fn)
    cg.generate(str(out_dir) + "/")
    return out_dir / "inc_float_update.c"
