"""The controller FMU as FMI 3.0 Co-Simulation (beside the FMI 2.0 one).

The same per-sample chain (``templates/fmu/controller_chain.c.j2``) behind an
FMI 3.0 wrapper (``controller3.c.j2``, ``controller3_md.xml.j2``,
``build_description.xml.j2``). FMI 3 has the integer types the fixed-point
formats use, so the raw inputs are ``Int16``/``UInt16`` in their registers' types
and every binary angle is also an output in its own container type
(``UInt16``/``UInt32``, ``<instance>.<output>_bam``), the exact raw value. The
functions the wrapper does not implement are stubs written from the FMI 3.0
function types in fmpy's own header (``fmpy/c-code/fmi3FunctionTypes.h``):
each logs that it is not supported and returns ``fmi3Error`` (or NULL).

Value references: the raw inputs and the binary-angle outputs keep the FMI 2
Integer numbers; the Float64 variables are their FMI 2 Real numbers plus
:data:`FLOAT_VR_BASE` (FMI 3 value references are unique across types).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import fmpy
import numpy as np
from inclino.codegen.fmt import CTYPE_BITS
from inclino.models.design import Design
from numpy.typing import NDArray

import inclino

from .fmu_build import (
    FmuError,
    compile_binary,
    names_header,
    pack,
    prefixed_sources,
    render,
    write_unpacked,
)
from .fmu_controller import (
    DEFAULT_STOP_TIME_S,
    ControllerData,
    controller_data,
    load_manifest,
    wrapper_data,
)

MODEL_IDENTIFIER = "inclino_controller3"
NAME_PREFIX = "inclino_c3_"  # generated/'s external names in this FMU (fmu_controller.py)
NAMES_HEADER = "inclino_fmu_controller3_names.h"
FLOAT_VR_BASE = 1000
#: the FMI 3 functions the wrapper implements; every other one is a stub
IMPLEMENTED = frozenset({
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateCoSimulation", "fmi3FreeInstance",
    "fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset",
    "fmi3GetFloat64", "fmi3GetInt16", "fmi3GetUInt16", "fmi3GetUInt32", "fmi3SetFloat64",
    "fmi3SetInt16", "fmi3SetUInt16", "fmi3EnterStepMode", "fmi3DoStep",
    "fmi3GetNumberOfEventIndicators", "fmi3GetNumberOfContinuousStates",
})
_FMI3_TYPE = {"int16_t": "Int16", "uint16_t": "UInt16", "int32_t": "Int32",
              "uint32_t": "UInt32"}


@dataclass
class Stub:
    ret: str
    name: str
    params: str
    names: list[str]


def fmi3_stubs() -> list[Stub]:
    """Every FMI 3 function type of fmpy's header that the wrapper does not implement."""
    header = Path(fmpy.__file__).parent / "c-code" / "fmi3FunctionTypes.h"
    try:
        text = header.read_text(encoding="utf-8")
    except OSError as exc:
        raise FmuError(f"{header}: cannot read fmpy's FMI 3 header: {exc}") from exc
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    sigs = re.findall(r"typedef\s+([\w\s\*]+?)\s*(fmi3\w+)TYPE\s*\((.*?)\)\s*;", text,
                      flags=re.S)
    if len(sigs) < 60:
        raise FmuError(f"{header}: found {len(sigs)} FMI 3 function types, expected about 75")
    found = {n for _, n, _ in sigs}
    missing = IMPLEMENTED - found
    if missing:
        raise FmuError(f"{header}: no function type for {', '.join(sorted(missing))}")
    stubs = []
    for ret, name, params in sigs:
        if name in IMPLEMENTED:
            continue
        plist = [" ".join(p.split()) for p in params.split(",")]
        names = [] if plist == ["void"] else [
            re.sub(r"\[\]$", "", p).replace("*", " ").split()[-1] for p in plist]
        stubs.append(Stub(" ".join(ret.split()), name, ", ".join(plist), names))
    return stubs


def fmi3_variables(d: ControllerData) -> list[dict[str, Any]]:
    """The FMI 3 ModelVariables, in order, from the FMI 2 table."""
    out: list[dict[str, Any]] = []
    raw_types = {r["name"]: _FMI3_TYPE[r["ctype"]] for r in d.raw}
    bam = {f"{o['inst']}.{o['field']}_bam16": o for o in d.int_outputs}
    blocks = {b["instance"]: b for b in d.manifest["blocks"]}
    for v in d.variables:
        row: dict[str, Any] = {"name": v.name, "causality": v.causality,
                               "variability": v.variability, "description": v.description,
                               "unit": v.unit, "start": v.start, "initial": v.initial,
                               "min": v.min, "max": v.max}
        if v.type == "Integer" and v.causality == "input":
            row |= {"type": raw_types[v.name], "vr": v.vr}
        elif v.type == "Integer":
            o = bam[v.name]
            sig = next(s for s in blocks[o["inst"]]["outputs"] if s["name"] == o["field"])
            ctype = sig["format"]["ctype"]
            bits = CTYPE_BITS[ctype][0]
            row |= {"type": _FMI3_TYPE[ctype], "vr": v.vr, "name": v.name[: -len("16")],
                    "description": f"{o['inst']}.{o['field']} as a binary angle, its raw "
                    f"{ctype} (2**{bits} = 360 deg)", "ctype": ctype,
                    "inst": o["inst"], "field": o["field"]}
        else:
            row |= {"type": "Float64", "vr": v.vr + FLOAT_VR_BASE}
        out.append(row)
    return out


def build_controller3(design: Design, out_dir: Path, gen_dir: Path | None = None,
                      compile_it: bool = True) -> Path:
    """``out_dir/controller_fmi3.fmu``: FMI 3.0 CS, sources and a binary for this host."""
    gen = gen_dir or inclino.REPO_ROOT / "generated"
    d = controller_data(design, load_manifest(gen))
    prefixed = prefixed_sources(NAME_PREFIX, NAMES_HEADER, gen)
    vars3 = fmi3_variables(d)
    data = wrapper_data(d, NAME_PREFIX, NAMES_HEADER) | {
        "v3": vars3, "stubs": fmi3_stubs(), "model_identifier": MODEL_IDENTIFIER,
        "sources": ["inclino_fmu_controller3.c", *prefixed], "vr_base": FLOAT_VR_BASE,
        "stop_time": DEFAULT_STOP_TIME_S,
        "by_type": {t: [v for v in vars3 if v["type"] == t]
                    for t in ("Int16", "UInt16", "UInt32", "Float64")}}
    unpacked = out_dir / "controller_fmi3"
    write_unpacked(
        unpacked,
        render("controller3_md.xml.j2", data),
        {"inclino_fmu_controller3.c": render("controller3.c.j2", data),
         "buildDescription.xml": render("build_description.xml.j2", data),
         NAMES_HEADER: names_header(NAMES_HEADER, NAME_PREFIX, gen), **prefixed},
        copied_sources=sorted([*gen.glob("*.c"), *gen.glob("*.h")]),
    )
    if compile_it:
        compile_binary(unpacked, out_dir / "cmake-controller_fmi3")
    return pack(unpacked, out_dir / "controller_fmi3.fmu")


def run_controller3(
    fmu_path: Path, raw: Mapping[str, NDArray[np.int64]], params: Mapping[str, float],
    step_s: float | None = None,
) -> tuple[dict[str, NDArray[np.float64] | NDArray[np.int64]], list[str]]:
    """The FMI 3.0 controller alone on raw series, through fmpy's FMU3Slave.

    Returns every output (Float64 and the binary angles in their own types) per
    sample, and the FMU's log.
    """
    import shutil

    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu_path))
    by_name = {v.name: v for v in md.modelVariables}
    log: list[str] = []

    def logger(_env: object, status: int, _cat: bytes, msg: bytes) -> None:
        log.append(f"[{status}] {msg.decode('utf-8', 'replace')}")

    unzip = extract(str(fmu_path))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="controller3")
    n = len(next(iter(raw.values())))
    outs = [v for v in md.modelVariables if v.causality == "output"]
    kinds = {t: [v for v in outs if v.type == t] for t in ("Float64", "UInt16", "UInt32")}
    got: dict[str, list[float | int]] = {v.name: [] for v in outs}
    inputs = {t: [v for v in md.modelVariables if v.causality == "input" and v.type == t]
              for t in ("Int16", "UInt16")}
    h = float(by_name["sample_period_s"].start) if step_s is None else step_s
    try:
        fmu.instantiate(logMessage=logger)
        fmu.enterInitializationMode(startTime=0.0)
        names = list(params)
        if names:
            fmu.setFloat64([by_name[k].valueReference for k in names],
                           [float(params[k]) for k in names])
        fmu.exitInitializationMode()
        cols = {v.name: np.asarray(raw[v.name]).tolist() for t in inputs for v in inputs[t]}
        vin = {t: [v.valueReference for v in vs] for t, vs in inputs.items()}
        vr = {t: [v.valueReference for v in vs] for t, vs in kinds.items()}
        getters = {"Float64": fmu.getFloat64, "UInt16": fmu.getUInt16, "UInt32": fmu.getUInt32}
        for k in range(n):
            fmu.setInt16(vin["Int16"], [cols[v.name][k] for v in inputs["Int16"]])
            fmu.setUInt16(vin["UInt16"], [cols[v.name][k] for v in inputs["UInt16"]])
            fmu.doStep(k * h, h)
            for t, vs in kinds.items():
                if vs:
                    for v, x in zip(vs, getters[t](vr[t]), strict=True):
                        got[v.name].append(x)
        fmu.terminate()
        fmu.freeInstance()
    except Exception as exc:
        raise FmuError(f"{fmu_path.name}: {exc} {'; '.join(log)}") from exc
    finally:
        shutil.rmtree(unzip, ignore_errors=True)
    return {k: np.asarray(v) for k, v in got.items()}, log
