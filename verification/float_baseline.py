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
from inclino.models.design import Design
from inclino.models.system import system

#: the instances of the per-sample update, in data-flow order
UPDATE = (
    "accel_offset_apply",
    "gyro_offset_apply",
    "gyro_to_dps",
    "attitude",
    "mmc_calibrate",
    "mmc_azimuth",
    "tilt_heading",
    "gyro_rect",
    "gyro_trap",
    "comp_filter",
)


def update_function(design: Design) -> ca.Function:
    """One SX Function: raw counts, calibration parameters and state -> the outputs."""
    insts = {i.name: i for i in system(design)}
    env: dict[str, ca.SX] = {}
    ins: dict[str, ca.SX] = {}
    outs: dict[str, ca.SX] = {}
    for name in UPDATE:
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
            if name in ("attitude", "mmc_azimuth", "tilt_heading", "gyro_rect", "gyro_trap",
                        "comp_filter") or k in blk.states:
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
