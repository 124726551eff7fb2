"""The controller FMU (level L4): the generated fixed-point C behind an FMI 2.0 CS wrapper.

What goes in is read from ``generated/manifest.json`` (every instance, its signals,
formats, parameters and defaults) and from the signal flow of models/system.py
(which instances run on every sample, what feeds each input, which states start
from another instance's first output). Nothing in the wrapper is written by
hand: ``templates/fmu/controller.c.j2`` and ``controller_md.xml.j2`` render it
from :func:`controller_data`.

Each sample period runs one sample of the device's per-sample chain, the same
chain :func:`inclino.verification.levels.run_chain` runs at L2: every instance of
phase ``"sample"`` in data-flow order, each input wired as in models/system.py.
The step reads the raw counts set before it and its outputs (visible after it)
are that sample's results, so the result at ``t_(k+1)`` belongs to the inputs
of ``t_k``. A communication step of n sample periods runs n samples, the
inputs held (as Reference-FMUs do with a fixed internal step); a step that is
not a multiple of the period, or a NaN or infinite time or step, is refused
with ``fmi2Error`` and a logged message.

Each .c file of generated/ is compiled through a source of its own
(``inclino_c2_<file>``, ``templates/fmu/prefixed.c.j2``) with every external name
prefixed (:data:`NAME_PREFIX`, ``templates/fmu/names.h.j2``) and hidden, so the
binary exports the ``fmi2*`` functions only and the FMI 2.0 and FMI 3.0
controllers link into one program.

Variables:

* inputs (Integer): the twelve raw channels ``raw.<part>_<axis>`` in counts;
* outputs (Real): every output of every per-sample instance,
  ``<instance>.<output>``, in its unit (the raw value times its LSB, exact in
  a double, so equal doubles mean equal raw values); angle outputs also as a
  16-bit binary angle (Integer ``<instance>.<output>_bam16``, 65536 = 360 deg);
* parameters (Real, tunable): every parameter of a per-sample instance (the
  calibration values) in its unit; the wrapper converts a value to the
  parameter's format as the harness does (nearest, ties to even, saturated to
  the container);
* constants: the sample period, the sample rate and the filter crossover (fixed
  by generation); every variable's fixed-point format
  is in its description and in the ``inclino`` vendor annotation.
"""

from __future__ import annotations

import json
import math
import uuid
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from inclino.codegen.fmt import CTYPE_BITS, container_range
from inclino.models.azimuth import convention_offset_deg
from inclino.models.chains import device_chain
from inclino.models.design import Design
from inclino.models.system import FreeParameter, Instance, raw_sources, system

import inclino

from .fmu_build import (
    MAX_SAMPLES_PER_STEP,
    FmuError,
    c_double,
    compile_binary,
    names_header,
    pack,
    prefixed_sources,
    render,
    write_unpacked,
)

MODEL_IDENTIFIER = "inclino_controller"
#: generated/'s external names in this FMU: prefixed (templates/fmu/names.h.j2), so the
#: FMI 2.0 and FMI 3.0 controllers link into one program
NAME_PREFIX = "inclino_c2_"
NAMES_HEADER = "inclino_fmu_controller_names.h"
#: the DefaultExperiment's stop time: a run of 1000 samples (with an input file, give
#: its end: fmpy simulate --stop-time)
DEFAULT_STOP_TIME_S = 10.0
RAW_CHANNELS = tuple(f"raw.{p}_{a}" for p in ("accel", "gyro", "mmc", "bm") for a in "xyz")
#: units FMI knows by name in this model description (UnitDefinitions)
UNITS = ("count", "deg", "deg/s", "s", "Hz")


@dataclass
class Var:
    """One ScalarVariable of the model description."""

    name: str
    vr: int
    type: str  # "Real" | "Integer"
    causality: str
    variability: str
    description: str
    unit: str = ""
    start: str | None = None
    initial: str | None = None
    min: str | None = None
    max: str | None = None
    fmt: str = ""  # fixed-point format text (vendor annotation)
    index: int = 0  # 1-based position in ModelVariables


@dataclass
class CInstance:
    """One instance of the chain: the wrapper keeps a copy of its outputs."""

    name: str
    has_params: bool


@dataclass
class ControllerData:
    guid: str
    sample_period_s: float
    variables: list[Var] = field(default_factory=list)
    instances: list[CInstance] = field(default_factory=list)
    raw: list[dict[str, Any]] = field(default_factory=list)
    params: list[dict[str, Any]] = field(default_factory=list)
    real_outputs: list[dict[str, Any]] = field(default_factory=list)
    int_outputs: list[dict[str, Any]] = field(default_factory=list)
    constants: list[dict[str, Any]] = field(default_factory=list)
    manifest: dict[str, Any] = field(default_factory=dict)
    sources: list[str] = field(default_factory=list)  # the .c files the build compiles

    @property
    def outputs(self) -> list[Var]:
        return [v for v in self.variables if v.causality == "output"]


def convention_text(convention: str) -> str:
    """The azimuth convention in words (models/azimuth.py CONVENTION_OFFSET_DEG)."""
    north = round(convention_offset_deg(convention))
    return (f"{convention} convention (design.toml [output] azimuth_convention: 0..360 deg, "
            f"clockwise, north = {north}, east = {(north + 90) % 360})")


def load_manifest(gen_dir: Path) -> dict[str, Any]:
    path = gen_dir / "manifest.json"
    try:
        data: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FmuError(f"{path}: cannot read the manifest: {exc}") from exc
    return data


def _scale(sig: dict[str, Any]) -> float:
    f = sig["format"]
    return math.ldexp(float(f["base"]), int(f["exp"]))


def _unit(unit: str) -> str:
    return unit if unit in UNITS else ""


def _fmt_text(sig: dict[str, Any]) -> str:
    f = sig["format"]
    return f"{f['text']}, LSB {_scale(sig)!r}"


def _to_raw(sig: dict[str, Any], value: float) -> int:
    """As :func:`inclino.verification.levels.to_raw` (nearest, saturated; angles wrapped)."""
    bits, signed = CTYPE_BITS[sig["format"]["ctype"]]
    r = round(value / _scale(sig))
    if sig["binary_angle"]:
        return r % (1 << bits)
    lo, hi = container_range(bits, signed)
    return max(lo, min(hi, r))


def _start_of(inst: Instance, name: str) -> float:
    ref = inst.parameters[name]
    if isinstance(ref, FreeParameter):
        return ref.default
    return inst.defaults.get(name, 0.0)


def per_sample_instances(design: Design) -> list[Instance]:
    """The instances of the generated chain `device` (models/chains.py), in data-flow
    order: what the controller runs, as the firmware does in processor-in-the-loop."""
    names = {o.signal.split(".", 1)[0] for o in device_chain(design).outputs}
    return [i for i in system(design) if i.name in names]


def controller_data(design: Design, manifest: dict[str, Any]) -> ControllerData:
    """Everything the controller templates need, from the manifest and models/system.py."""
    if manifest.get("sample_rate_hz") != design.sampling.sample_rate_hz:
        raise FmuError(
            f"generated/manifest.json: sample_rate_hz = {manifest.get('sample_rate_hz')!r} but "
            f"{design.source}: sampling.sample_rate_hz = {design.sampling.sample_rate_hz!r}; "
            "run `make generate`"
        )
    blocks = {b["instance"]: b for b in manifest["blocks"]}
    insts = per_sample_instances(design)
    missing = [i.name for i in insts if i.name not in blocks]
    if missing:
        raise FmuError(f"generated/manifest.json: no block for instance(s) {', '.join(missing)}; "
                       "run `make generate`")
    period = 1.0 / design.sampling.sample_rate_hz
    d = ControllerData(guid="", sample_period_s=period, manifest=manifest)
    sources = raw_sources(design)
    vr_real = 0
    vr_int = 0

    def add(v: Var) -> Var:
        d.variables.append(v)
        v.index = len(d.variables)
        return v

    for k, name in enumerate(RAW_CHANNELS):
        src = sources[name]
        start = max(src.lo, min(src.hi, 0))
        if name.startswith("raw.mmc"):
            start = design.mmc5633.zero_field_count
        add(Var(name, vr_int, "Integer", "input", "discrete",
                f"raw {name[4:]} counts ({src.ctype}, {src.lo}..{src.hi})", start=str(start),
                min=str(src.lo), max=str(src.hi), fmt=src.ctype))
        d.raw.append({"index": k, "vr": vr_int, "name": name, "ctype": src.ctype,
                      "lo": src.lo, "hi": src.hi, "start": start})
        vr_int += 1

    for inst in insts:
        d.instances.append(CInstance(inst.name, bool(blocks[inst.name]["params"])))

    for inst in insts:
        b = blocks[inst.name]
        for s in b["params"]:
            if s["binary_angle"]:
                raise FmuError(f"{inst.name}.{s['name']}: angle parameters are not supported")
            ctype = s["format"]["ctype"]
            bits, signed = CTYPE_BITS[ctype]
            lo, hi = container_range(bits, signed)
            scale = _scale(s)
            raw0 = _to_raw(s, _start_of(inst, s["name"]))
            start = raw0 * scale
            name = f"{inst.name}.{s['name']}"
            ref = inst.parameters[s["name"]]
            if isinstance(ref, FreeParameter):
                where = (f"set by the host-side calibration fit {ref.fit}" if ref.fit
                         else "a free setting")
            else:
                where = f"set by calibration from {ref}"
            add(Var(name, vr_real, "Real", "parameter", "tunable",
                    f"{s['unit']}; {s['format']['text']}, LSB {scale!r}; {where}",
                    unit=_unit(s["unit"]), start=repr(start), initial="exact",
                    min=repr(lo * scale), max=repr(hi * scale), fmt=_fmt_text(s)))
            d.params.append({"vr": vr_real, "slot": len(d.params), "inst": inst.name,
                             "field": s["name"], "ctype": ctype, "scale": c_double(scale),
                             "lo": c_double(float(lo)), "hi": c_double(float(hi)),
                             "min": c_double(lo * scale), "max": c_double(hi * scale),
                             "format": s["format"]["text"],
                             "start": c_double(start), "name": name})
            vr_real += 1

    for inst in insts:
        b = blocks[inst.name]
        for s in b["outputs"]:
            name = f"{inst.name}.{s['name']}"
            scale = _scale(s)
            wrap = ", binary angle (wraps at 360 deg)" if s["binary_angle"] else ""
            if s["name"].startswith("azimuth"):
                wrap += "; " + convention_text(design.output.azimuth_convention)
            add(Var(name, vr_real, "Real", "output", "discrete",
                    f"{s['unit']}; {s['format']['text']}, LSB {scale!r}{wrap}; "
                    f"error <= {s['error_bound']:.6g} {s['unit']} vs the float model",
                    unit=_unit(s["unit"]), initial="exact", start="0.0", fmt=_fmt_text(s)))
            d.real_outputs.append({"vr": vr_real, "slot": len(d.real_outputs), "inst": inst.name,
                                   "field": s["name"], "scale": c_double(scale)})
            vr_real += 1
            if s["binary_angle"]:
                bits = CTYPE_BITS[s["format"]["ctype"]][0]
                add(Var(f"{name}_bam16", vr_int, "Integer", "output", "discrete",
                        f"{name} as a 16-bit binary angle (65536 = 360 deg), the top 16 of "
                        f"its {bits} bits", initial="exact", start="0", fmt="uint16_t BAM16"))
                d.int_outputs.append({"vr": vr_int, "slot": len(d.int_outputs),
                                      "inst": inst.name, "field": s["name"],
                                      "shift": bits - 16})
                vr_int += 1

    consts = [
        ("sample_period_s", period, "s", "one sample (design.toml [sampling] "
         "sample_rate_hz): a communication step of n sample periods runs n samples; a step "
         "that is not a multiple of it is refused"),
        ("sample_rate_hz", design.sampling.sample_rate_hz, "Hz",
         "design.toml [sampling] sample_rate_hz, fixed by generation"),
        ("crossover_hz", float(manifest["crossover_hz"]), "Hz",
         f"complementary-filter crossover, {manifest['discretisation']} discretisation "
         "(design.toml [filter]), fixed by generation"),
    ]
    for name, value, unit, text in consts:
        add(Var(name, vr_real, "Real", "local", "constant", text, unit=unit, start=repr(value)))
        d.constants.append({"vr": vr_real, "value": c_double(value), "name": name})
        vr_real += 1
    # the GUID names what the FMU is made of: same manifest and wiring, same GUID
    key = json.dumps([manifest.get("inputs_sha256"), [asdict(v) for v in d.variables]],
                     sort_keys=True)
    d.guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "inclino-controller:" + key)) + "}"
    return d


def model_description(d: ControllerData) -> str:
    return render("controller_md.xml.j2", {
        "d": d, "model_identifier": MODEL_IDENTIFIER, "units": UNITS,
        "version": inclino.__version__, "stop_time": DEFAULT_STOP_TIME_S,
    })


def wrapper_data(d: ControllerData, prefix: str, header: str) -> dict[str, Any]:
    """What the wrapper templates share: the chain, the unity build, the step bound."""
    return {"d": d, "version": inclino.__version__, "names_header": header, "prefix": prefix,
            "max_samples_per_step": MAX_SAMPLES_PER_STEP}


def wrapper_source(d: ControllerData) -> str:
    return render("controller.c.j2", wrapper_data(d, NAME_PREFIX, NAMES_HEADER)
                  | {"model_identifier": MODEL_IDENTIFIER})


def build_controller(
    design: Design, out_dir: Path, gen_dir: Path | None = None, compile_it: bool = True
) -> Path:
    """``out_dir/controller.fmu``: sources (wrapper + generated/) and a binary for this host."""
    gen = gen_dir or inclino.REPO_ROOT / "generated"
    d = controller_data(design, load_manifest(gen))
    prefixed = prefixed_sources(NAME_PREFIX, NAMES_HEADER, gen)
    d.sources = ["inclino_fmu_controller.c", *prefixed]
    unpacked = out_dir / "controller"
    write_unpacked(
        unpacked,
        model_description(d),
        {"inclino_fmu_controller.c": wrapper_source(d),
         NAMES_HEADER: names_header(NAMES_HEADER, NAME_PREFIX, gen), **prefixed},
        copied_sources=sorted([*gen.glob("*.c"), *gen.glob("*.h")]),
    )
    if compile_it:
        compile_binary(unpacked, out_dir / "cmake-controller")
    return pack(unpacked, out_dir / "controller.fmu")
