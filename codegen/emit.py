"""The C emitter: lowered blocks -> plain template data -> C files (templates/c/).

The emitter prepares names, C literals and the per-op facts a template needs
(which helper serves which C types); every line of C is written by a Jinja2
template (``StrictUndefined``). No format or arithmetic decision is taken here:
those were taken by :mod:`.formats` and are in the IR.
"""

from __future__ import annotations

import textwrap
from dataclasses import replace
from typing import Any

import jinja2

import inclino

from .fmt import CTYPE_BITS, container_range
from .ir import BlockIR, Op, Signal
from .share import SharedStep


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )


def c_literal(value: int, ctype: str) -> str:
    """An integer constant of the given C type, free of implementation-defined forms."""
    bits, signed = CTYPE_BITS[ctype]
    lo, hi = container_range(bits, signed)
    if not lo <= value <= hi:
        raise ValueError(f"{value} does not fit {ctype}")
    if ctype == "int16_t":
        return "INT16_MIN" if value == lo else f"(int16_t){value}"
    if ctype == "uint16_t":
        return f"(uint16_t){value}u"
    if ctype == "int32_t":
        return "INT32_MIN" if value == lo else f"INT32_C({value})"
    return f"UINT32_C({value})"


def _g(x: float) -> str:
    return f"{x:.9g}"


class _Names:
    """C spellings of the IR's load and store places and constants for one module."""

    def __init__(self, ir: BlockIR, prefix: str = "") -> None:
        self.prev_to_out = {prev: out for out, prev in ir.state_pairs.items()}
        self.macro = prefix.upper()

    def const(self, name: str) -> str:
        return f"{self.macro}_{name.upper()}"

    def src(self, place: str) -> str:
        kind, name = place.split(".", 1)
        if kind == "in":
            return f"in->{name}"
        if kind == "p":
            return f"params->{name}"
        if kind == "s":
            return f"state->{self.prev_to_out[name]}"
        raise ValueError(place)

    def dst(self, place: str) -> str:
        kind, name = place.split(".", 1)
        if kind == "out":
            return f"out->{name}"
        raise ValueError(place)


def op_data(op: Op, types: dict[str, str], names: _Names) -> dict[str, Any]:
    """The template variables of one op."""
    d: dict[str, Any] = {
        "kind": op.kind,
        "dst": op.dst,
        "ctype": op.ctype,
        "note": comment(op).replace("*/", "* /"),
        "args": [] if op.kind == "load" else [{"name": a, "ctype": types[a]} for a in op.args],
        "modular": op.modular,
        "sat": False,
    }
    bits, signed = CTYPE_BITS[op.ctype]
    tlo, thi = container_range(bits, signed)
    if op.kind == "load":
        d["src"] = names.src(op.args[0])
    elif op.kind == "const":
        d["literal"] = c_literal(op.imm[0], op.ctype)
    elif op.kind == "conv":
        n, sat = op.imm
        src = types[op.args[0]]
        d["rshift"] = max(n, 0)
        d["lshift"] = max(-n, 0)
        d["unsigned_work"] = src == "uint32_t" or (op.ctype == "uint32_t" and n < 0)
        _clamp(d, bool(sat), "uint32_t" if d["unsigned_work"] else "int32_t", tlo, thi)
    elif op.kind == "mulc":
        c, cbits, n, sat = op.imm
        src = types[op.args[0]]
        if n < 0:
            raise ValueError(f"mulc with a left shift ({op})")
        d["helper"] = (
            "mul16x16"
            if cbits == 16 and src == "int16_t"
            else "mul32x16"
            if cbits == 16
            else "mul32x32"
        )
        d["c_literal"] = (names.const(op.const) if op.const
                          else c_literal(c, "int16_t" if cbits == 16 else "int32_t"))
        d["shift"] = n
        _clamp(d, bool(sat), "int32_t", tlo, thi)
    elif op.kind == "mul":
        n, sat = op.imm
        ta, tb = types[op.args[0]], types[op.args[1]]
        if ta == "int16_t" and tb == "int16_t":
            d["helper"] = "mul16x16"
        elif tb == "int16_t":
            d["helper"], d["wide"], d["narrow16"] = "mul32x16", op.args[0], op.args[1]
        elif ta == "int16_t":
            d["helper"], d["wide"], d["narrow16"] = "mul32x16", op.args[1], op.args[0]
        elif tb == "uint16_t":
            d["helper"], d["wide"], d["narrow16"] = "mul32xu16", op.args[0], op.args[1]
        elif ta == "uint16_t":
            d["helper"], d["wide"], d["narrow16"] = "mul32xu16", op.args[1], op.args[0]
        else:
            d["helper"] = "mul32x32"
        d["shift"] = n
        _clamp(d, bool(sat), "int32_t", tlo, thi)
    elif op.kind in ("add", "sub", "neg"):
        d["unsigned_work"] = op.modular or not signed
    elif op.kind == "div":
        n, sat = op.imm
        d["shift"] = n
        _clamp(d, bool(sat), "int32_t", tlo, thi)
    elif op.kind == "atan2":
        d["bits"] = bits
    elif op.kind == "wrap":
        d["rshift"] = op.imm[0]
    elif op.kind == "sat":
        lo, hi = op.imm
        d["lo"], d["hi"] = c_literal(lo, op.ctype), c_literal(hi, op.ctype)
    elif op.kind == "store":
        d["target"] = names.dst(op.dst)
    return d


#: op notes that only name the operator the statement shows
_OPERATOR_NOTES = frozenset({"+", "-", "*", "/", "fmin", "fmax"})


def comment(op: Op) -> str:
    """The C comment of an op: what the statement does not already say, or ""."""
    note = op.note
    if op.kind in ("load", "store") and note in (op.args[0].split(".", 1)[-1],
                                                 op.dst.split(".", 1)[-1]):
        return ""
    if op.kind == "wrap" and op.imm == (0,) and op.ctype == "uint32_t":
        return "wrap to [0, 360): 2^32 LSB = 360 deg, so the uint32 value already is"
    parts = []
    for part in note.split(", "):
        head, _, rest = part.partition(" (")
        if head in _OPERATOR_NOTES:
            part = rest.rstrip(")")  # "- (modulo 2^32: ...)": the parenthesis only
        if part and part not in parts:
            parts.append(part)
    # "node 15: align scales, node 15: align binary point": the node once
    out: list[str] = []
    for part in parts:
        node, sep, what = part.partition(": ")
        if sep and out and out[-1].startswith(node + ": "):
            out[-1] += f", {what}"
        else:
            out.append(part)
    return ", ".join(out)


def _constants(ir: BlockIR, names: _Names) -> list[dict[str, Any]]:
    """The named constants of a module's mulc ops: #define and its comment."""
    out = []
    for k in ir.constants:
        ctype = "int16_t" if k.bits == 16 else "int32_t"
        value = k.raw / 2.0**k.frac
        out.append({
            "name": names.const(k.name),
            "literal": f"({c_literal(k.raw, ctype)})",
            "doc": textwrap.wrap(
                f"{names.const(k.name)} = {k.raw} / 2^{k.frac} = {value:.9g} ({ctype}, {k.frac} "
                f"fractional bits), for {k.formula} = {k.exact:.9g}: {k.origin}.", 88),
        })
    return out


def _clamp(d: dict[str, Any], sat: bool, work: str, tlo: int, thi: int) -> None:
    """Saturation bounds in the work type; a side the work type cannot pass is left out."""
    d["sat"] = sat
    if sat:
        wlo, whi = container_range(*CTYPE_BITS[work])
        d["lo"] = c_literal(tlo, work) if wlo < tlo else ""
        d["hi"] = c_literal(thi, work) if thi < whi else ""


def _signal_row(s: Signal) -> dict[str, str]:
    extra = []
    if s.modular:
        extra.append("binary angle: wraps at 360 deg")
    if s.saturated:
        extra.append("saturated to its design range")
    if s.design_range is not None and s.derived_range is not None:
        extra.append(f"derived range [{_g(s.derived_range[0])}, {_g(s.derived_range[1])}]")
    if s.default is not None:
        extra.append(f"default {_g(s.default)}")
    rng = "wraps at 360 deg" if s.modular else f"range [{_g(s.lo)}, {_g(s.hi)}]"
    return {
        "role": {"input": "in", "param": "param", "state": "state", "output": "out"}[s.role],
        "name": s.name,
        "ctype": s.ctype,
        "lsb": _g(s.fmt.scale),
        "unit": s.unit,
        "range": rng,
        "error": _g(s.error) if s.role == "output" else "",
        "extra": "; ".join(extra),
    }


def _field(s: Signal) -> dict[str, str]:
    unit = "" if s.unit == "1" else f" {s.unit}"
    if s.modular:
        doc = f"binary angle, 1 LSB = {_g(s.fmt.scale)}{unit}"
    elif s.fmt.base == 1.0:
        doc = f"{s.fmt.describe().split(' ', 1)[1]}, 1 LSB = {_g(s.fmt.scale)}{unit}"
    else:
        doc = f"1 LSB = {_g(s.fmt.scale)}{unit}"
    if s.role == "output" and s.error:
        doc += f", error <= {_g(s.error)}{unit}"
    return {"ctype": s.ctype, "name": s.name, "doc": doc}


def _ops_data(ir: BlockIR, prefix: str) -> list[dict[str, Any]]:
    names = _Names(ir, prefix)
    types: dict[str, str] = {}
    ops: list[dict[str, Any]] = []
    for op in ir.ops:
        ops.append(op_data(op, types, names))
        types[op.dst] = op.ctype
    return ops


def _state_fields(ir: BlockIR) -> list[Signal]:
    return [replace(next(s for s in ir.outputs if s.name == out), role="state")
            for out in ir.state_pairs]


def _struct_groups(ir: BlockIR) -> list[tuple[str, str, list[Signal]]]:
    """(type suffix, doc, signals) of each struct of the block's interface."""
    groups = [("in_t", "inputs", ir.inputs)]
    if ir.params:
        groups.append(("params_t", "parameters (calibration data)", ir.params))
    if ir.state_pairs:
        groups.append(("state_t", "state, kept between steps", _state_fields(ir)))
    groups.append(("out_t", "outputs", ir.outputs))
    return groups


def _structs(prefix: str, irs: list[BlockIR]) -> list[dict[str, Any]]:
    """The interface structs; fields of several instances (one shared step) are
    documented per instance where their formats differ."""
    per_ir = [_struct_groups(ir) for ir in irs]
    out = []
    for k, (suffix, doc, sigs) in enumerate(per_ir[0]):
        fields = []
        for j, s in enumerate(sigs):
            docs = [_field(g[k][2][j])["doc"] for g in per_ir]
            f = _field(s)
            if len(set(docs)) > 1:
                f["doc"] = "; ".join(f"{ir.instance}: {d}" for ir, d in zip(irs, docs, strict=True))
            fields.append(f)
        out.append({"name": f"{prefix}_{suffix}", "suffix": suffix, "doc": doc, "fields": fields})
    return out


def _signature(prefix: str, ir: BlockIR) -> tuple[str, str]:
    """The step's parameter list and the argument list that forwards it."""
    sig, args = [], []
    if ir.state_pairs:
        sig.append(f"{prefix}_state_t *state")
        args.append("state")
    if ir.params:
        sig.append(f"const {prefix}_params_t *params")
        args.append("params")
    sig += [f"const {prefix}_in_t *in", f"{prefix}_out_t *out"]
    args += ["in", "out"]
    return ", ".join(sig), ", ".join(args)


def _init_data(ir: BlockIR, initial: dict[str, float]) -> list[dict[str, str]]:
    init = []
    for s in _state_fields(ir):
        v = initial.get(s.name, 0.0)
        raw = round(v / s.fmt.scale) % (1 << s.fmt.bits) if s.modular else round(v / s.fmt.scale)
        init.append(
            {"name": s.name, "literal": c_literal(raw, s.ctype), "doc": f"{_g(v)} {s.unit}"}
        )
    return init


def _frac_macros(ir: BlockIR) -> list[dict[str, Any]]:
    return [
        {"name": f"INC_{ir.instance.upper()}_{role}_{s.name.upper()}_FRAC", "value": -s.fmt.exp}
        for role, sigs in (("IN", ir.inputs), ("PARAM", ir.params), ("OUT", ir.outputs))
        for s in sigs
        if s.fmt.base == 1.0 and not s.modular
    ]


def _step_doc(ir: BlockIR) -> list[str]:
    has_state = bool(ir.state_pairs)
    doc = [
        f"Reads in{', params' if ir.params else ''}"
        f"{', state' if has_state else ''}; writes out"
        f"{' and the new state' if has_state else ''}."
    ]
    return doc + [f"Note: {n}." for n in ir.notes]


def _module_data(stem: str, ir: BlockIR, source: str) -> dict[str, Any]:
    """What the header and the source of a module with a step share."""
    prefix = f"inc_{stem}"
    signature, call_args = _signature(prefix, ir)
    return {
        "guard": stem.upper(),
        "prefix": prefix,
        "block": ir.block,
        "source": source,
        "summary": ir.summary,
        "equations": " ".join(ir.equations) or "(no equation number)",
        "runs": ir.runs,
        "has_state": bool(ir.state_pairs),
        "signature": signature,
        "call_args": call_args,
        "step_doc": _step_doc(ir),
        "ops": _ops_data(ir, prefix),
        "constants": _constants(ir, _Names(ir, prefix)),
        "state_updates": list(ir.state_pairs),
        "uses_kernels": bool(ir.kernels),
    }


def block_data(ir: BlockIR, source: str, initial: dict[str, float],
               shared: SharedStep | None = None) -> dict[str, Any]:
    """The template variables of one block (header and source).

    With ``shared``, the block's step is the shared step of its IR: the header
    names that step's types, the source forwards to it.
    """
    init = _init_data(ir, initial)
    data = _module_data(ir.instance, ir, source)
    data |= {
        "instance": ir.instance,
        "operating": ir.operating,
        "table": [_signal_row(s) for s in (*ir.inputs, *ir.params, *ir.outputs)],
        "frac_macros": _frac_macros(ir),
        "structs": _structs(data["prefix"], [ir]),
        "init": init,
        "init_doc": ", ".join(f"{i['name']} = {i['doc']}" for i in init),
        "shared": None,
    }
    if shared is not None:
        own = [w for w, has in (("state", ir.state_pairs), ("parameters", ir.params)) if has]
        data["shared"] = {
            "prefix": f"inc_{shared.name}",
            "others": [i for i in shared.instances if i != ir.instance],
            "own": " and ".join(own) or "inputs and outputs",
        }
    return data


def shared_data(step: SharedStep, irs: list[BlockIR], source: str) -> dict[str, Any]:
    """The template variables of a shared step's module (c/shared.h.j2, c/shared.c.j2)."""
    data = _module_data(step.name, irs[0], source)
    data |= {"name": step.name, "instances": list(step.instances),
             "structs": _structs(data["prefix"], irs)}
    return data


def defaults_data(ir: BlockIR, defaults: dict[str, float]) -> dict[str, Any] | None:
    """The default parameter struct of one block, or None when it has no parameters."""
    if not ir.params:
        return None
    fields = []
    for s in ir.params:
        v = s.default if s.default is not None else defaults.get(s.name, 0.0)
        raw = round(v / s.fmt.scale)
        fields.append({"name": s.name, "value": _g(v), "literal": c_literal(raw, s.ctype)})
    return {
        "type": f"inc_{ir.instance}_params_t",
        "name": f"INC_{ir.instance.upper()}_DEFAULT_PARAMS",
        "fields": fields,
    }
