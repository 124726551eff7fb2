"""Generated signal chains: models/chains.py + the lowered blocks -> chain C data.

A chain's instances are the closure of its outputs over the wiring of
models/system.py, in data-flow order: per-sample instances go into
``inc_chain_<name>_step``, per-batch ones into ``_finish``. Everything the C
needs (input expressions, the start rule at the first sample, which parameters
a finish writes, the printable descriptors of outputs and results) is decided
here once, as plain data for templates/c/chain.*.j2, inc_chains.*.j2; the
firmware, the controller FMU and processor-in-the-loop all call the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from inclino.models.chains import Chain, Output, chains
from inclino.models.design import Design
from inclino.models.system import Instance, Source, raw_sources, system

from .emit import c_literal
from .errors import CodegenError
from .fmt import CTYPE_BITS, container_range
from .ir import BlockIR, Signal

#: sensor bit of each raw channel prefix (the parts a chain must read)
SENSOR_BITS = {"accel": 1, "gyro": 1, "mmc": 2, "bm": 4}
CTYPE_CODES = {"int16_t": 0, "uint16_t": 1, "int32_t": 2, "uint32_t": 3}


@dataclass
class Plan:
    """Which instances a chain runs, and where."""

    chain: Chain
    step: list[str] = field(default_factory=list)  # per-sample instances, data-flow order
    finish: list[str] = field(default_factory=list)  # per-batch instances
    keep: list[str] = field(default_factory=list)  # step instances finish/results read


def instance_closure(insts: dict[str, Instance], signals: list[str]) -> set[str]:
    """Every instance the signals need, over the signal inputs (not the parameters)."""
    need: set[str] = set()
    todo = [s.split(".", 1)[0] for s in signals if not s.startswith("raw.")]
    while todo:
        name = todo.pop()
        if name in need:
            continue
        if name not in insts:
            raise CodegenError(f"chain signal of unknown instance {name!r}")
        need.add(name)
        todo += [r.split(".", 1)[0] for r in insts[name].inputs.values()
                 if not r.startswith("raw.")]
    return need


def plan(chain: Chain, order: list[Instance]) -> Plan:
    """The chain's instances split into step and finish, in data-flow order."""
    insts = {i.name: i for i in order}
    need = instance_closure(insts, chain.signals())
    p = Plan(chain)
    for inst in order:
        if inst.name not in need:
            continue
        (p.finish if inst.phase == "batch" else p.step).append(inst.name)
    if chain.kind == "sample" and p.finish:
        raise CodegenError(f"chain {chain.name}: a sample chain needs per-batch instance(s) "
                           f"{', '.join(p.finish)}")
    if chain.kind == "batch" and not p.finish:
        raise CodegenError(f"chain {chain.name}: a batch chain without a per-batch instance")
    read_by_finish = {r.split(".", 1)[0] for f in p.finish for r in insts[f].inputs.values()}
    read_by_results = {o.signal.split(".", 1)[0] for o in chain.results}
    p.keep = [s for s in p.step if s in read_by_finish | read_by_results]
    return p


def sensors_of(chain: Chain, p: Plan, insts: dict[str, Instance]) -> int:
    """Bit set of the parts (INC_SENSOR_*) whose raw channels the chain reads."""
    refs = [o.signal for o in chain.outputs]
    for name in p.step:
        refs += list(insts[name].inputs.values())
    bits = 0
    for r in refs:
        if r.startswith("raw."):
            bits |= SENSOR_BITS[r[4:].split("_", 1)[0]]
    return bits


class Signals:
    """Every lowered signal by "instance.name", and the raw channels."""

    def __init__(self, irs: list[BlockIR], raw: dict[str, Source]) -> None:
        self.irs = {ir.instance: ir for ir in irs}
        self.raw = raw

    def output(self, ref: str) -> Signal:
        inst, name = ref.split(".", 1)
        return next(s for s in self.irs[inst].outputs if s.name == name)

    def ctype(self, ref: str) -> str:
        return self.raw[ref].ctype if ref.startswith("raw.") else self.output(ref).ctype


def field_desc(name: str, ref: str, sig: Signals, bam16: bool) -> dict[str, Any]:
    """How the firmware prints one value: C type, fraction bits, binary-angle bits."""
    if ref.startswith("raw."):
        ctype, frac, angle = sig.raw[ref].ctype, 0, 0
    else:
        s = sig.output(ref)
        ctype = s.ctype
        angle = s.fmt.bits if is_binary_angle(s) else 0
        frac = 255 if angle or s.fmt.base != 1.0 or s.fmt.exp > 0 else -s.fmt.exp
        if bam16:
            if not angle:
                raise CodegenError(f"chain output {name}: bam16 of {ref}, not a binary angle")
            ctype, angle = "uint16_t", 16
    return {"name": name, "ctype": ctype, "code": CTYPE_CODES[ctype], "frac": frac,
            "angle": angle, "signal": ref, "bam16": bam16}


def is_binary_angle(s: Signal) -> bool:
    """A wrapping angle, or an unsigned one in binary-angle units (the tilt, 0..180 deg)."""
    turn = math.ldexp(360.0, -s.fmt.bits)
    return s.modular or (not s.fmt.signed and abs(s.fmt.scale - turn) < 1e-12 * turn)


def value_expr(ref: str, where: dict[str, str], bam16: bool, sig: Signals) -> str:
    """C expression of a signal: the raw sample or an instance's output."""
    if ref.startswith("raw."):
        return f"raw->{ref[4:]}"
    inst, name = ref.split(".", 1)
    expr = f"{where[inst]}.{name}"
    if bam16 and sig.output(ref).fmt.bits == 32:
        # BAM32 -> BAM16 rounded (ties up); the wrap at 360 deg is free
        return f"(uint16_t)((uint32_t)({expr} + UINT32_C(0x8000)) >> 16u)"
    return expr


def start_expr(dst: Signal, src: Signal, expr: str, what: str) -> str:
    """The start rule's conversion of a first value into a state's format (exact)."""
    ratio = src.fmt.scale / dst.fmt.scale
    k = round(math.log2(ratio)) if ratio > 0 else -1
    if ratio != math.ldexp(1.0, k) or k < 0 or dst.modular != src.modular:
        raise CodegenError(f"{what}: no exact conversion from {src.fmt.describe()} to "
                           f"{dst.fmt.describe()}")
    if k == 0:
        return f"({dst.ctype}){expr}"
    if not dst.modular:
        raise CodegenError(f"{what}: a scaled start of a non-angle")
    mask = c_literal((1 << dst.fmt.bits) - 1, dst.ctype)
    # the same angle in finer units: modulo a turn, exact
    return f"({dst.ctype})((({dst.ctype}){expr} << {k}u) & {mask})"


def _inputs(inst: Instance, where: dict[str, str], sig: Signals) -> list[tuple[str, str]]:
    ir = sig.irs[inst.name]
    out = []
    for s in ir.inputs:
        ref = inst.inputs[s.name]
        if sig.ctype(ref) != s.ctype:
            raise CodegenError(f"{inst.name}.{s.name}: {s.ctype} fed by {ref} "
                               f"({sig.ctype(ref)})")
        out.append((s.name, f"({s.ctype}){value_expr(ref, where, False, sig)}"))
    return out


def _starts(inst: Instance, members: set[str], sig: Signals) -> list[tuple[str, str]]:
    """(state field, expression) of the states that start from a signal of the chain."""
    ir = sig.irs[inst.name]
    out = []
    for out_name, state_in in inst.block.states.items():
        src = inst.initial_from.get(out_name)
        if src is None or src.split(".", 1)[0] not in members:
            continue
        dst = next(s for s in ir.states if s.name == state_in)
        expr = value_expr(src, {src.split(".", 1)[0]: "o_" + src.split(".", 1)[0]}, False, sig)
        out.append((out_name, start_expr(dst, sig.output(src), expr,
                                         f"{inst.name}.{out_name} starts from {src}")))
    return out


def _call(inst: str, ir: BlockIR, state: str) -> str:
    args = []
    if ir.states:
        args.append(f"&{state}s_{inst}")
    if ir.params:
        args.append(f"&p->{inst}")
    return f"inc_{inst}_step({', '.join([*args, f'&in_{inst}', f'&o_{inst}'])});"


def step_data(p: Plan, insts: dict[str, Instance], sig: Signals) -> list[dict[str, Any]]:
    """The per-sample instances as template rows."""
    members = set(p.step)
    where = {n: f"o_{n}" for n in p.step}
    rows = []
    for name in p.step:
        inst, ir = insts[name], sig.irs[name]
        rows.append({"name": name, "block": ir.block, "equations": " ".join(ir.equations),
                     "has_state": bool(ir.states), "inputs": _inputs(inst, where, sig),
                     "starts": _starts(inst, members, sig), "call": _call(name, ir, "s->"),
                     "keep": name in p.keep})
    return rows


def finish_data(p: Plan, insts: dict[str, Instance], sig: Signals) -> list[dict[str, Any]]:
    """The per-batch instances as template rows (inputs from the kept last outputs)."""
    where = {n: f"s->last_{n}" for n in p.keep} | {n: f"o_{n}" for n in p.finish}
    rows = []
    for name in p.finish:
        inst, ir = insts[name], sig.irs[name]
        if ir.states or ir.params:
            raise CodegenError(f"chain {p.chain.name}: per-batch instance {name} has a state "
                               "or parameters; a finish runs stateless blocks only")
        rows.append({"name": name, "block": ir.block, "equations": " ".join(ir.equations),
                     "inputs": _inputs(inst, where, sig), "call": _call(name, ir, "")})
    return rows


def param_writes(p: Plan, order: list[Instance], sig: Signals) -> list[dict[str, str]]:
    """Every parameter of the system wired to an output of the chain's finish."""
    made = set(p.finish)
    out = []
    for inst in order:
        for pname, ref in inst.parameters.items():
            if not isinstance(ref, str) or ref.split(".", 1)[0] not in made:
                continue
            dst = next(s for s in sig.irs[inst.name].params if s.name == pname)
            src = sig.output(ref)
            if dst.fmt != src.fmt:
                raise CodegenError(f"{inst.name}.{pname} <- {ref}: formats differ "
                                   f"({dst.fmt.describe()} vs {src.fmt.describe()})")
            out.append({"dst": f"p->{inst.name}.{pname}", "src": value_expr(
                ref, {ref.split(".", 1)[0]: "o_" + ref.split(".", 1)[0]}, False, sig),
                "key": f"{inst.name}.{pname}", "group": inst.name})
    return out


def _outputs(outs: tuple[Output, ...], where: dict[str, str], sig: Signals
             ) -> list[dict[str, Any]]:
    return [field_desc(o.name, o.signal, sig, o.bam16)
            | {"expr": value_expr(o.signal, where, o.bam16, sig)} for o in outs]


def chain_data(c: Chain, order: list[Instance], sig: Signals) -> dict[str, Any]:
    """Template data of one chain."""
    insts = {i.name: i for i in order}
    p = plan(c, order)
    where = {n: f"o_{n}" for n in p.step}
    res_where = {n: f"s->last_{n}" for n in p.keep} | {n: f"o_{n}" for n in p.finish}
    writes = param_writes(p, order, sig) if c.kind == "batch" else []
    return {
        "name": c.name, "prefix": f"inc_chain_{c.name}", "guard": f"INC_CHAIN_{c.name.upper()}",
        "purpose": c.purpose, "kind": c.kind, "sensors": sensors_of(c, p, insts),
        "step": step_data(p, insts, sig), "finish": finish_data(p, insts, sig),
        "keep": [{"name": n} for n in p.keep],
        "outputs": _outputs(c.outputs, where, sig),
        "results": _outputs(c.results, res_where, sig),
        "writes": writes, "groups": sorted({w["group"] for w in writes}),
        "instances": [*p.step, *p.finish],
    }


def params_data(order: list[Instance], sig: Signals) -> dict[str, Any]:
    """The parameter set (inc_params_t): every parameter of every instance that has one."""
    groups, params = [], []
    for inst in order:
        ir = sig.irs[inst.name]
        if not ir.params or inst.phase == "batch":
            continue
        fits = sorted({r.fit for r in inst.parameters.values() if not isinstance(r, str)
                       and r.fit})
        groups.append({"name": inst.name, "index": len(groups),
                       "fit": fits[0] if fits else "", "has_default": True})
        for s in ir.params:
            bits, signed = CTYPE_BITS[s.ctype]
            lo, hi = _raw_range(s)
            params.append({"key": f"{inst.name}.{s.name}", "group": len(groups) - 1,
                           "inst": inst.name, "field": s.name, "ctype": s.ctype,
                           "code": CTYPE_CODES[s.ctype],
                           "frac": -s.fmt.exp if s.fmt.base == 1.0 and s.fmt.exp <= 0 else 255,
                           "lo": lo % (1 << 32), "hi": hi % (1 << 32), "bytes": bits // 8,
                           "signed": signed})
    return {"groups": groups, "params": params, "layout": layout_id(params)}


def _raw_range(s: Signal) -> tuple[int, int]:
    """A parameter's declared range in raw units, inside its container."""
    lo = max(s.fmt.raw_min, math.ceil(s.lo / s.fmt.scale - 1e-9))
    hi = min(s.fmt.raw_max, math.floor(s.hi / s.fmt.scale + 1e-9))
    return lo, hi


def layout_id(params: list[dict[str, Any]]) -> int:
    """CRC-16/CCITT-FALSE of the parameter keys and types: a stored parameter block of
    another layout (another design's path or formats) is refused, never misread."""
    crc = 0xFFFF
    for b in "".join(f"{p['key']}:{p['ctype']}:{p['frac']};" for p in params).encode():
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def raw_data(design: Design) -> list[dict[str, Any]]:
    """The raw sample struct's fields (inc_raw_t), with their ranges."""
    src = raw_sources(design)
    names = [f"raw.{part}_{a}" for part in SENSOR_BITS for a in "xyz"]
    return [{"name": n[4:], "ctype": src[n].ctype, "lo": src[n].lo, "hi": src[n].hi,
             "sensor": SENSOR_BITS[n[4:].split("_", 1)[0]],
             "lo_lit": c_literal(src[n].lo, src[n].ctype),
             "hi_lit": c_literal(src[n].hi, src[n].ctype)} for n in names]


def _range_check(r: dict[str, Any]) -> str:
    """C condition of a raw channel outside its range (only the sides its type can pass)."""
    tlo, thi = container_range(*CTYPE_BITS[r["ctype"]])
    conds = []
    if r["lo"] > tlo:
        conds.append(f"raw->{r['name']} < {r['lo_lit']}")
    if r["hi"] < thi:
        conds.append(f"raw->{r['name']} > {r['hi_lit']}")
    return " || ".join(conds)


def all_chain_data(design: Design, irs: list[BlockIR]) -> dict[str, Any]:
    """Everything the chain templates render, for the design."""
    order = system(design)
    sig = Signals(irs, raw_sources(design))
    data = {"chains": [chain_data(c, order, sig) for c in chains(design)],
            "raw": raw_data(design), **params_data(order, sig)}
    used = {i for c in data["chains"] for i in c["instances"]}
    index = {g["name"]: g["index"] for g in data["groups"]}
    for g in data["groups"]:
        g["in_use"] = g["name"] in used
    for c in data["chains"]:
        c["group_index"] = [index[g] for g in c["groups"]]
        c["use_index"] = [index[n] for n in c["instances"] if n in index]
    for r in data["raw"]:
        r["range_check"] = _range_check(r)
        r["lo_i32"], r["hi_i32"] = (c_literal(r["lo"], "int32_t"), c_literal(r["hi"], "int32_t"))
    return data


def render_chains(design: Design, irs: list[BlockIR], env: Any, common: dict[str, Any]
                  ) -> tuple[dict[str, str], dict[str, Any]]:
    """The chain files of generated/ and the manifest's "chains" section."""
    data = all_chain_data(design, irs)
    files = {}
    ctx = {**common, **data}
    for name in ("inc_chain_types.h", "inc_chains.h", "inc_chains.c"):
        files[name] = env.get_template(f"c/{name}.j2").render(**ctx)
    for c in data["chains"]:
        for ext in ("h", "c"):
            files[f"{c['prefix']}.{ext}"] = env.get_template(f"c/chain.{ext}.j2").render(
                c=c, **common)
    section = {
        "params_layout": f"0x{data['layout']:04X}",
        "raw": [r["name"] for r in data["raw"]],
        "params": [{k: p[k] for k in ("key", "ctype", "frac")} for p in data["params"]],
        "chains": [{"name": c["name"], "purpose": c["purpose"], "kind": c["kind"],
                    "instances": c["instances"],
                    "outputs": [{k: o[k] for k in ("name", "signal", "ctype", "bam16")}
                                for o in c["outputs"]],
                    "results": [{"name": o["name"], "signal": o["signal"]}
                                for o in c["results"]],
                    "writes": [w["key"] for w in c["writes"]]}
                   for c in data["chains"]],
    }
    return files, section
