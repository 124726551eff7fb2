"""Lowering: a block's graph, its input formats and ranges -> fixed-point IR.

One pass over the graph (models as written, walked by :mod:`.graph`) computes for
every node, together:

* the real interval of its exact value (derived range, interval arithmetic),
* its fixed-point format (:class:`.fmt.Fmt`) and the exact integer interval of its
  raw value, which proves the C type holds it,
* a worst-case bound on |fixed - exact| (error propagation), and
* the IR ops that compute it.

The few choices left open (16- or 32-bit operands of a multiplication, of an
atan2 result, of an output) are *knobs*; :mod:`.formats` picks them so that every
output meets its error target with the narrowest types (the PIC24 multiplies
16 x 16 -> 32 in one instruction). Everything here is deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from . import kernels
from .errors import CodegenError
from .fmt import Fmt, best_exp, container_range, fits, normalise_scale, smallest_container
from .graph import Graph, Node, live_nodes
from .ir import Constant, Op, Signal

TWO_PI = 2.0 * math.pi


def shift_round(x: int, n: int) -> int:
    """The IR's requantisation: n > 0 right shift rounding half up, n < 0 exact left shift."""
    if n > 0:
        return (x + (1 << (n - 1))) >> n
    return x << (-n)


def div_round(num: int, den: int) -> int:
    """num / den rounded to nearest, ties away from zero (den > 0)."""
    q, r = divmod(abs(num), den)
    if 2 * r >= den:
        q += 1
    return q if num >= 0 else -q


@dataclass
class Val:
    """A node's value during lowering."""

    var: str | None  # IR variable (None for a constant)
    fmt: Fmt | None
    raw_lo: int = 0
    raw_hi: int = 0
    lo: float = 0.0  # real interval of the exact value
    hi: float = 0.0
    err: float = 0.0  # |raw * scale - exact| <= err + rel * |exact|
    const: float | None = None
    modular: bool = False  # raw meaningful only modulo 2**bits
    rel: float = 0.0  # relative part of the error bound (see err)
    period: float = 0.0  # an angle: the real period it wraps at (0: not an angle)

    @property
    def is_const(self) -> bool:
        return self.const is not None

    @property
    def mag(self) -> float:
        return max(abs(self.lo), abs(self.hi))

    @property
    def total(self) -> float:
        """The whole error bound as an absolute value over the range."""
        return self.err + self.rel * self.mag

    def absolute(self) -> Val:
        """The same value with its relative error folded into the absolute one."""
        return replace(self, err=self.total, rel=0.0)


@dataclass
class Knobs:
    """Word-length choices the format search sets (node id / output name -> bits)."""

    operand_bits: dict[tuple[int, int], int] = field(default_factory=dict)  # (mul node, arg)
    atan2_bits: dict[int, int] = field(default_factory=dict)
    output_bits: dict[str, int] = field(default_factory=dict)
    const_bits: dict[int, int] = field(default_factory=dict)  # rescale constants, by node


@dataclass
class Lowered:
    ops: list[Op]
    outputs: dict[str, Val]
    kernels: set[str]
    notes: list[str]
    constants: list[Constant] = field(default_factory=list)


@dataclass(frozen=True)
class LowererFactory:
    """What every lowering of one instance shares: its graph and operating bounds.

    :meth:`make` gives a :class:`Lowerer` for one boundary and set of knobs.
    """

    instance: str
    graph: Graph
    atan2_radius: tuple[float, ...]
    allow_division: bool
    sqrt_min: tuple[float, ...] = ()
    #: the block's named constants: (name, value, origin)
    coefficients: tuple[tuple[str, float, str], ...] = ()

    def make(
        self,
        boundary: dict[str, Signal],
        knobs: Knobs,
        out_specs: dict[str, Signal] | None = None,
        boundary_err: dict[str, float] | None = None,
    ) -> Lowerer:
        return Lowerer(self.instance, self.graph, boundary, boundary_err or {}, out_specs or {},
                       knobs, self.atan2_radius, self.allow_division, self.sqrt_min,
                       self.coefficients)


class Lowerer:
    """Lower one instance's graph for given boundary signals and knobs."""

    def __init__(
        self,
        instance: str,
        graph: Graph,
        boundary: dict[str, Signal],
        boundary_err: dict[str, float],
        out_specs: dict[str, Signal],
        knobs: Knobs,
        atan2_radius: tuple[float, ...],
        allow_division: bool,
        sqrt_min: tuple[float, ...] = (),
        coefficients: tuple[tuple[str, float, str], ...] = (),
    ) -> None:
        self.inst = instance
        self.g = graph
        self.boundary = boundary
        self.boundary_err = boundary_err
        self.out_specs = out_specs
        self.knobs = knobs
        self.radius = atan2_radius
        self.allow_division = allow_division
        self.ops: list[Op] = []
        self.vals: dict[int, Val] = {}
        self.kernels: set[str] = set()
        self.notes: list[str] = []
        self._n = 0
        self._atan2_seen = 0
        self._sqrt_seen = 0
        self.sqrt_min = sqrt_min
        self.wide_constants: set[int] = set()
        #: conv result -> the product it requantises, where one rounded shift may replace
        #: both (see :func:`fuse_requantisations`)
        self.fusable: dict[str, str] = {}
        self.coefficients = coefficients
        #: base -> (the base it came from, the model constant multiplied into it)
        self.base_from: dict[float, tuple[float, float]] = {}
        self.constants: list[Constant] = []

    # --- helpers ------------------------------------------------------------
    def where(self, node: Node) -> str:
        return f"instance {self.inst} (block {self.g.block}), node {node.id} ({node.op})"

    def emit(
        self,
        kind: str,
        fmt: Fmt,
        args: tuple[str, ...] = (),
        imm: tuple[int, ...] = (),
        modular: bool = False,
        note: str = "",
        dst: str | None = None,
    ) -> str:
        if dst is None:
            dst = f"t{self._n}"
            self._n += 1
        self.ops.append(Op(kind, dst, fmt.ctype, args, imm, modular, note))
        return dst

    def fixed(self, v: Val, like: Val, node: Node) -> Val:
        """Materialise constant ``v`` in the format of ``like``."""
        assert v.const is not None and like.fmt is not None
        fmt = like.fmt
        raw = round(v.const / fmt.scale)
        bits, signed = fmt.bits, fmt.signed
        if not fits(raw, raw, bits, signed):
            bits, signed = smallest_container(min(raw, 0), max(raw, 0), 16)
        f = fmt.with_exp(fmt.exp, bits, signed)
        var = self.emit("const", f, imm=(raw,), note=f"{v.const:.12g}")
        err = abs(raw * fmt.scale - v.const)
        return Val(var, f, raw, raw, v.const, v.const, err)

    def conv(self, v: Val, fmt: Fmt, note: str = "", sat: bool = False) -> Val:
        """Requantise ``v`` to ``fmt`` (same base): shift with rounding, narrow."""
        assert v.fmt is not None
        if not v.fmt.same_base(fmt):
            return self.rescale(v, fmt, note, sat)
        n = fmt.exp - v.fmt.exp
        lo, hi = shift_round(v.raw_lo, n), shift_round(v.raw_hi, n)
        if v.modular:
            if n > 0:
                raise CodegenError(f"instance {self.inst}: right shift of a modular angle")
            lo, hi = container_range(fmt.bits, fmt.signed)
        cmin, cmax = container_range(fmt.bits, fmt.signed)
        saturate = sat and (lo < cmin or hi > cmax)
        if saturate and n < 0 and not v.modular:
            # a left shift cannot saturate after the fact (the 32-bit work value would
            # overflow first): clamp the source to what the shift keeps in range
            k = -n
            plo, phi = -((-cmin) >> k), cmax >> k  # ceil(cmin / 2^k), floor(cmax / 2^k)
            var = self.emit(
                "sat",
                v.fmt,
                (v.var or "",),
                (max(plo, v.raw_lo), min(phi, v.raw_hi)),
                note=f"saturate before the shift to {fmt.describe()}",
            )
            v = replace(v, var=var, raw_lo=max(plo, v.raw_lo), raw_hi=min(phi, v.raw_hi))
            lo, hi = shift_round(v.raw_lo, n), shift_round(v.raw_hi, n)
            saturate = False
        if not v.modular and not saturate and not (cmin <= lo and hi <= cmax):
            raise CodegenError(
                f"instance {self.inst}: {note or 'value'}: raw range [{lo}, {hi}] does not "
                f"fit {fmt.ctype}"
            )
        if saturate:
            lo, hi = max(lo, cmin), min(hi, cmax)
        err = v.err + (0.5 * fmt.scale if n > 0 else 0.0)
        if n == 0 and fmt.bits == v.fmt.bits and fmt.signed == v.fmt.signed:
            return replace(v, fmt=fmt)
        # a rounded shift of an unsaturated product: the product's own rounding and this
        # one may become one (fuse_requantisations). One rounding of the exact product
        # is never above the two (floor((p + 2^(N-1)) / 2^N) vs floor((p + 2^(N-1) +
        # 2^(n1-1)) / 2^N)) and at most one LSB below, and no less accurate: the range
        # keeps that LSB whether or not the fusion happens.
        src_op = next((o for o in reversed(self.ops) if o.dst == v.var), None)
        fusable = (
            n > 0
            and not v.modular
            and src_op is not None
            and src_op.kind in ("mul", "mulc")
            and src_op.ctype == "int32_t"
            and src_op.imm[-1] == 0
            and (saturate or lo - 1 >= cmin)
        )
        if fusable:
            lo = max(lo - 1, cmin)
        var = self.emit(
            "conv",
            fmt,
            (v.var or "",),
            (n, int(saturate)),
            v.modular,
            note or f"requantise to {fmt.describe()}",
        )
        if fusable and src_op is not None:
            self.fusable[var] = src_op.dst
        return Val(var, fmt, lo, hi, v.lo, v.hi, err, modular=v.modular, rel=v.rel)

    def rescale(self, v: Val, fmt: Fmt, note: str = "", sat: bool = False, key: int = -1) -> Val:
        """``v`` to a format of another base: one rounded constant multiplication.

        The constant is 16 bits when that keeps its rounding under a quarter LSB of
        the result, else 32 bits; the format search may force 16 bits (knob
        ``const_bits[key]``) where the error targets allow it.
        """
        assert v.fmt is not None
        if v.modular:
            raise CodegenError(
                f"instance {self.inst}: an angle cannot be rescaled by a non-power-of-two"
            )
        c = v.fmt.scale / fmt.scale
        mag = max(abs(v.raw_lo), abs(v.raw_hi), 1)
        forced = self.knobs.const_bits.get(key)
        for cbits in (16, 32) if forced is None else (forced, 32):
            k = best_exp(-abs(c), abs(c), 1.0, cbits, True)
            c_raw = round(c / math.ldexp(1.0, k))
            c_err = abs(c - c_raw * math.ldexp(1.0, k))
            if k > 0 and cbits == 16:
                continue  # |c| >= 2^15: a 16-bit constant would need a left shift
            if forced is not None or mag * c_err <= 0.25 or cbits == 32:
                break
        if cbits == 32 and key >= 0:
            self.wide_constants.add(key)
        # raw' = round(raw * c_raw * 2**k) = round(raw * c_raw / 2**(-k))
        n = -k
        prods = [v.raw_lo * c_raw, v.raw_hi * c_raw]
        lo, hi = shift_round(min(prods), n), shift_round(max(prods), n)
        cmin, cmax = container_range(fmt.bits, fmt.signed)
        saturate = sat and (lo < cmin or hi > cmax)
        if not saturate and not (cmin <= lo and hi <= cmax):
            raise CodegenError(
                f"instance {self.inst}: {note or 'rescale'}: raw range [{lo}, {hi}] does not "
                f"fit {fmt.ctype}"
            )
        if saturate:
            lo, hi = max(lo, cmin), min(hi, cmax)
        # the rounded constant is a relative error c_err / c of the value
        err = v.err + 0.5 * fmt.scale
        rel = v.rel + c_err / abs(c)
        const = self.name_constant(v.fmt, fmt, c, c_raw, cbits, n, note)
        var = self.emit(
            "mulc",
            fmt,
            (v.var or "",),
            (c_raw, cbits, n, int(saturate)),
            note=note or f"x {c:.9g} to {fmt.describe()}",
        )
        self.ops[-1] = replace(self.ops[-1], const=const.name)
        return Val(var, fmt, lo, hi, v.lo, v.hi, err, rel=rel)

    def _factors(self, base: float) -> tuple[list[float], float]:
        """The model constants multiplied into ``base``, and the base before them."""
        factors: list[float] = []
        while base in self.base_from and len(factors) < 16:
            base, c = self.base_from[base]
            factors.insert(0, c)
        return factors, base

    def _coefficient(self, value: float, taken: set[str]) -> tuple[str, str] | None:
        """The block's coefficient of this value (the first one not yet named)."""
        hits = [(n, o) for n, v, o in self.coefficients if math.isclose(v, value, rel_tol=1e-9)]
        free = [h for h in hits if h[0] not in taken]
        return (free or hits or [None])[0]

    def name_constant(self, src: Fmt, dst: Fmt, c: float, c_raw: int, cbits: int, n: int,
                      note: str) -> Constant:
        """The constant of a rescale from ``src`` to ``dst`` (c = src.scale / dst.scale),
        named after the block coefficient it carries, with its origin in words."""
        taken = {k.name for k in self.constants}
        num, _ = self._factors(src.base)
        den, _ = self._factors(dst.base)
        found = [self._coefficient(f, taken) for f in num]
        spelled = [f[0] if f else f"{v:.9g}" for f, v in zip(found, num, strict=True)]
        dspelled = [(self._coefficient(f, set()) or (f"{f:.9g}",))[0] for f in den]
        formula = " x ".join([*spelled, f"{src.scale / math.prod(num):.9g}"])
        formula += " / (" + " x ".join([*dspelled, f"{dst.scale / math.prod(den):.9g}"]) + ")"
        names = [f[0] for f in found if f is not None]
        name = "_".join(names) if names else f"k{len(self.constants)}"
        if name in taken:
            name = f"{name}_{len(self.constants)}"
        words = [f"{f[0]} = {v:.9g}, {f[1]}" for f, v in zip(found, num, strict=True) if f]
        origin = "; ".join([note or "rescale", *words])
        const = Constant(name, c_raw, cbits, n, c, formula, origin)
        self.constants.append(const)
        return const

    def to_bits(self, v: Val, bits: int, note: str) -> Val:
        """Narrow ``v`` to a ``bits`` container at the finest exp its range allows."""
        assert v.fmt is not None
        if v.fmt.bits <= bits:
            return v
        signed = v.raw_lo < 0
        lo_r = v.raw_lo * v.fmt.scale
        hi_r = v.raw_hi * v.fmt.scale
        e = best_exp(lo_r, hi_r, v.fmt.base, bits, signed)
        # never finer than the value already is
        e = max(e, v.fmt.exp)
        return self.conv(v, Fmt(bits, signed, v.fmt.base, e), note)

    def operand(self, v: Val, bits: int, node: Node) -> Val:
        """A multiplication operand: int16 (16 x 16 -> 32 multiply) or a value in int32."""
        assert v.fmt is not None
        note = f"node {node.id}: operand to {bits} bits"
        if bits == 16:
            if v.fmt.bits == 16 and v.fmt.signed:
                return v
            lo_r, hi_r = v.raw_lo * v.fmt.scale, v.raw_hi * v.fmt.scale
            e = max(best_exp(min(lo_r, 0.0), max(hi_r, 0.0), v.fmt.base, 16, True), v.fmt.exp)
            return self.conv(v, Fmt(16, True, v.fmt.base, e), note)
        if v.fmt.bits == 32 and not v.fmt.signed and not fits(v.raw_lo, v.raw_hi, 32, True):
            lo_r, hi_r = v.raw_lo * v.fmt.scale, v.raw_hi * v.fmt.scale
            e = max(best_exp(min(lo_r, 0.0), max(hi_r, 0.0), v.fmt.base, 32, True), v.fmt.exp)
            return self.conv(v, Fmt(32, True, v.fmt.base, e), note)
        return v

    def _result_container(self, lo: int, hi: int, a: Val, b: Val | None = None) -> tuple[int, bool]:
        prefer = (
            16
            if (a.fmt and a.fmt.bits == 16 and (b is None or (b.fmt and b.fmt.bits == 16)))
            else 32
        )
        return smallest_container(lo, hi, prefer)

    # --- ops ----------------------------------------------------------------
    def lower(self) -> Lowered:
        for node in live_nodes(self.g):
            self.vals[node.id] = self.node(node)
        outs: dict[str, Val] = {}
        for name, nid in self.g.outputs.items():
            outs[name] = self.store(name, self.vals[nid])
        return Lowered(fuse_requantisations(self.ops, self.fusable), outs, self.kernels,
                       self.notes, self.constants)

    def node(self, node: Node) -> Val:
        op = node.op
        if op == "input":
            return self.load(node)
        if op == "const":
            return Val(None, None, lo=node.value, hi=node.value, const=node.value)
        a = self.vals[node.args[0]]
        b = self.vals[node.args[1]] if len(node.args) > 1 else None
        if op in ("add", "sub"):
            assert b is not None
            return self.add(node, a, b, op == "sub")
        if op == "mul":
            assert b is not None
            return self.mul(node, a, b)
        if op == "sq":
            return self.mul(node, a, a, square=True)
        if op == "twice":
            return self.mul(node, a, Val(None, None, lo=2.0, hi=2.0, const=2.0))
        if op == "neg":
            return self.neg(node, a)
        if op == "div":
            assert b is not None
            return self.div(node, a, b)
        if op == "sqrt":
            return self.sqrt(node, a)
        if op == "atan2":
            assert b is not None
            return self.atan2(node, a, b)
        if op in ("fmin", "fmax"):
            assert b is not None
            return self.minmax(node, a, b, op == "fmin")
        if op == "wrap":
            return self.wrap(node, a)
        raise CodegenError(f"{self.where(node)}: no lowering for op {op!r}")

    def load(self, node: Node) -> Val:
        sig = self.boundary.get(node.name)
        if sig is None:
            raise CodegenError(f"instance {self.inst}: no format for input {node.name}")
        prefix = {"input": "in", "param": "p", "state": "s"}[sig.role]
        f = sig.fmt
        if sig.modular:
            lo, hi = container_range(f.bits, f.signed)
        else:
            lo = max(math.floor(sig.lo / f.scale), f.raw_min)
            hi = min(math.ceil(sig.hi / f.scale), f.raw_max)
        var = self.emit("load", f, (f"{prefix}.{node.name}",), note=node.name)
        err = self.boundary_err.get(node.name, 0.0)
        period = 360.0 if sig.modular else 0.0
        return Val(var, f, lo, hi, sig.lo, sig.hi, err, modular=False, period=period)

    def add(self, node: Node, a: Val, b: Val, sub: bool) -> Val:
        sign = -1.0 if sub else 1.0
        if a.is_const and b.is_const:
            v = a.const + sign * b.const  # type: ignore[operator]
            return Val(None, None, lo=v, hi=v, const=v)
        if b.is_const:
            b = self.fixed(b, a, node)
        elif a.is_const:
            a = self.fixed(a, b, node)
        a, b = a.absolute(), b.absolute()
        assert a.fmt is not None and b.fmt is not None
        # align bases: the operand with the smaller real range moves onto the other's
        if not a.fmt.same_base(b.fmt):
            if a.mag + a.err >= b.mag + b.err or b.modular:
                b = self._onto(b, a, node)
            else:
                a = self._onto(a, b, node)
        a, b = a.absolute(), b.absolute()  # the rescale's constant is a relative error
        assert a.fmt is not None and b.fmt is not None
        lo_r = a.lo - b.hi if sub else a.lo + b.lo
        hi_r = a.hi - b.lo if sub else a.hi + b.hi
        period = self._wrap_period(node)
        if period is not None and any(
            v.period and math.isclose(v.period, period, rel_tol=1e-9) for v in (a, b)
        ):
            return self._modular_add(node, a, b, sub, period, lo_r, hi_r)
        if a.modular or b.modular:
            raise CodegenError(f"{self.where(node)}: an angle sum that is not wrapped")
        e = min(a.fmt.exp, b.fmt.exp)
        while True:
            ra = (shift_round(a.raw_lo, e - a.fmt.exp), shift_round(a.raw_hi, e - a.fmt.exp))
            rb = (shift_round(b.raw_lo, e - b.fmt.exp), shift_round(b.raw_hi, e - b.fmt.exp))
            lo = ra[0] - rb[1] if sub else ra[0] + rb[0]
            hi = ra[1] - rb[0] if sub else ra[1] + rb[1]
            signed_ok = all(fits(r[0], r[1], 32, True) for r in (ra, rb, (lo, hi)))
            unsigned_ok = (
                lo >= 0
                and fits(lo, hi, 32, False)
                and all(fits(r[0], r[1], 32, True) or fits(r[0], r[1], 32, False) for r in (ra, rb))
            )
            if signed_ok or unsigned_ok:
                break
            e += 1
        bits, signed = self._result_container(lo, hi, a, b)
        fmt = Fmt(bits, signed, a.fmt.base, e)
        a2 = self._align(a, e, fmt, False, node)
        b2 = self._align(b, e, fmt, False, node)
        var = self.emit(
            "sub" if sub else "add",
            fmt,
            (a2.var or "", b2.var or ""),
            note=f"{'-' if sub else '+'}",
        )
        return Val(var, fmt, lo, hi, lo_r, hi_r, a2.err + b2.err)

    def _wrap_period(self, node: Node) -> float | None:
        """The period P when every use of ``node`` ends in wraps of period P (through
        further sums and negations): then the sum may be taken modulo 2**32."""
        periods: set[float] = set()

        def walk(n: Node) -> bool:
            for u in self.g.users.get(n.id, []):
                if u < 0:
                    return False
                un = self.g.node(u)
                if un.op == "wrap":
                    periods.add(un.wrap_period)
                elif un.op in ("add", "sub", "neg"):
                    if not walk(un):
                        return False
                else:
                    return False
            return True

        if walk(node) and len(periods) == 1:
            return periods.pop()
        return None

    def _modular_add(
        self, node: Node, a: Val, b: Val, sub: bool, period: float, lo_r: float, hi_r: float
    ) -> Val:
        """a +- b modulo 2**32 at a binary point where the period is at most 2**32 LSB."""
        assert a.fmt is not None and b.fmt is not None
        base = a.fmt.base
        # the finest exp at which one period spans at most 2**32 LSB
        e_min = math.ceil(math.log2(period / (base * 2.0**32)) - 1e-12)
        e = max(min(a.fmt.exp, b.fmt.exp), e_min)
        ops = []
        for v in (a, b):
            assert v.fmt is not None
            if v.fmt.exp == e and v.fmt.bits == 32:
                ops.append(v)
            elif v.fmt.exp >= e:
                ops.append(
                    self.conv(
                        replace(v, modular=True),
                        Fmt(32, False, base, e),
                        f"node {node.id}: angle to the common binary point",
                    )
                )
            else:
                if v.modular:
                    raise CodegenError(f"{self.where(node)}: angle finer than the sum")
                ops.append(
                    self.conv(
                        v,
                        Fmt(32, v.fmt.signed, base, e),
                        f"node {node.id}: to the common binary point",
                    )
                )
        fmt = Fmt(32, False, base, e)
        x, y = ops
        var = self.emit(
            "sub" if sub else "add",
            fmt,
            (x.var or "", y.var or ""),
            modular=True,
            note=f"{'-' if sub else '+'} (modulo 2^32: wrapped below)",
        )
        lo, hi = container_range(32, False)
        return Val(var, fmt, lo, hi, lo_r, hi_r, x.err + y.err, modular=True, period=period)

    def _onto(self, v: Val, ref: Val, node: Node) -> Val:
        """Rescale ``v`` onto ``ref``'s base, at the finest exp its range allows in 32 bits."""
        assert ref.fmt is not None
        lo, hi = v.lo - v.err, v.hi + v.err
        e = best_exp(min(lo, 0.0), max(hi, 0.0), ref.fmt.base, 32, True)
        return self.rescale(
            v, Fmt(32, True, ref.fmt.base, e), f"node {node.id}: align scales", key=node.id
        )

    def _align(self, v: Val, e: int, fmt: Fmt, modular: bool, node: Node) -> Val:
        assert v.fmt is not None
        if v.fmt.exp == e:
            return v
        target = Fmt(
            max(fmt.bits, v.fmt.bits) if not modular else fmt.bits,
            v.fmt.signed if not modular else False,
            v.fmt.base,
            e,
        )
        if not modular:
            n = e - v.fmt.exp
            lo, hi = shift_round(v.raw_lo, n), shift_round(v.raw_hi, n)
            bits, signed = smallest_container(lo, hi, 16 if fmt.bits == 16 else 32)
            target = Fmt(bits, signed, v.fmt.base, e)
        else:
            vv = replace(v, modular=True)
            return self.conv(vv, target, f"node {node.id}: align binary point")
        return self.conv(v, target, f"node {node.id}: align binary point")

    def neg(self, node: Node, a: Val) -> Val:
        if a.is_const:
            return Val(None, None, lo=-a.const, hi=-a.const, const=-a.const)  # type: ignore[operator]
        assert a.fmt is not None
        if not a.modular and a.raw_lo < -(1 << 31) + 1:
            # -INT32_MIN does not exist: give up the last bit first
            a = self.conv(a, a.fmt.with_exp(a.fmt.exp + 1), f"node {node.id}: room to negate")
            assert a.fmt is not None
        lo, hi = -a.raw_hi, -a.raw_lo
        if a.modular:
            fmt = a.fmt
            lo, hi = container_range(fmt.bits, fmt.signed)
        else:
            bits, signed = smallest_container(lo, hi, a.fmt.bits)
            fmt = a.fmt.with_exp(a.fmt.exp, bits, True if lo < 0 else signed)
        var = self.emit("neg", fmt, (a.var or "",), modular=a.modular, note="-")
        return Val(
            var, fmt, lo, hi, -a.hi, -a.lo, a.err, modular=a.modular, rel=a.rel, period=a.period
        )

    def mul(self, node: Node, a: Val, b: Val, square: bool = False) -> Val:
        if a.is_const and b.is_const:
            v = a.const * b.const  # type: ignore[operator]
            return Val(None, None, lo=v, hi=v, const=v)
        if a.is_const or b.is_const:
            c, x = (a.const, b) if a.is_const else (b.const, a)
            assert c is not None and x.fmt is not None
            if c == 0.0:
                return Val(None, None, lo=0.0, hi=0.0, const=0.0)
            if c < 0:
                x = self.neg(node, x)
                c = -c
            assert x.fmt is not None
            base, dexp = normalise_scale(x.fmt.base * c)
            if base != x.fmt.base:
                self.base_from.setdefault(base, (x.fmt.base, c))
            fmt = Fmt(x.fmt.bits, x.fmt.signed, base, x.fmt.exp + dexp)
            return Val(
                x.var,
                fmt,
                x.raw_lo,
                x.raw_hi,
                x.lo * c,
                x.hi * c,
                x.err * c,
                modular=x.modular,
                rel=x.rel,
                period=x.period * c,
            )
        if a.modular or b.modular:
            raise CodegenError(f"{self.where(node)}: product of an angle (not a scale change)")
        bits_a = self.knobs.operand_bits.get((node.id, 0), 32)
        bits_b = self.knobs.operand_bits.get((node.id, 1), 32)
        a = self.operand(a, bits_a, node)
        b = a if square else self.operand(b, bits_b, node)
        assert a.fmt is not None and b.fmt is not None
        if square:
            cands = [a.raw_lo * a.raw_lo, a.raw_hi * a.raw_hi]
            plo = 0 if a.raw_lo <= 0 <= a.raw_hi else min(cands)
            phi = max(cands)
            rlo = 0.0 if a.lo <= 0 <= a.hi else min(a.lo**2, a.hi**2)
            rhi = max(a.lo**2, a.hi**2)
        else:
            cands = [x * y for x in (a.raw_lo, a.raw_hi) for y in (b.raw_lo, b.raw_hi)]
            plo, phi = min(cands), max(cands)
            rc = [x * y for x in (a.lo, a.hi) for y in (b.lo, b.hi)]
            rlo, rhi = min(rc), max(rc)
        base, dexp = normalise_scale(a.fmt.base * b.fmt.base)
        e0 = a.fmt.exp + b.fmt.exp + dexp
        # the product helpers return int32: shift the exact product until it fits
        n = 0
        while not fits(shift_round(plo, n), shift_round(phi, n), 32, True):
            n += 1
        lo, hi = shift_round(plo, n), shift_round(phi, n)
        fmt = Fmt(32, True, base, e0 + n)
        # (x + ex)(y + ey) - xy with |ex| <= ax + rx|x|, |ey| <= ay + ry|y|
        ax, rx, ay, ry = a.err, a.rel, b.err, b.rel
        err = (
            a.mag * ay
            + b.mag * ax
            + ax * ay
            + ax * ry * b.mag
            + rx * a.mag * ay
            + (0.5 * fmt.scale if n else 0.0)
        )
        rel = rx + ry + rx * ry
        var = self.emit("mul", fmt, (a.var or "", b.var or ""), (n, 0), note="*")
        return Val(var, fmt, lo, hi, rlo, rhi, err, rel=rel)

    def div(self, node: Node, a: Val, b: Val) -> Val:
        if b.is_const:
            if b.const == 0:
                raise CodegenError(f"{self.where(node)}: division by the constant 0")
            return self.mul(
                node, a, Val(None, None, lo=1 / b.const, hi=1 / b.const, const=1.0 / b.const)
            )  # type: ignore[operator]
        if not self.allow_division:
            raise CodegenError(
                f"{self.where(node)}: division by a non-constant in a per-sample block"
            )
        if a.is_const:
            a = self.fixed(a, b, node)
        a, b = a.absolute(), b.absolute()
        assert a.fmt is not None and b.fmt is not None
        if b.raw_hi <= 0:
            raise CodegenError(f"{self.where(node)}: denominator is never positive")
        if b.raw_lo <= 0:
            one = self.emit("const", b.fmt, imm=(1,), note="1 LSB")
            var = self.emit(
                "max", b.fmt, (b.var or "", one), note="denominator at least 1 LSB (division guard)"
            )
            self.notes.append(f"node {node.id}: denominator clamped to >= 1 LSB")
            b = Val(var, b.fmt, 1, b.raw_hi, max(b.lo, b.fmt.scale), b.hi, b.err)
        a = self.to_bits(a, 32, "numerator")
        assert a.fmt is not None
        mag = max(abs(a.raw_lo), abs(a.raw_hi), 1)
        n = max(0, 30 - mag.bit_length())
        cands = [div_round(x << n, y) for x in (a.raw_lo, a.raw_hi) for y in (b.raw_lo, b.raw_hi)]
        lo, hi = min([*cands, 0]) if a.raw_lo <= 0 else min(cands), max(cands)
        base, dexp = normalise_scale(a.fmt.base / b.fmt.base)
        fmt = Fmt(32, True, base, a.fmt.exp - b.fmt.exp + dexp - n)
        bmin = max(b.lo, b.raw_lo * b.fmt.scale) - b.err
        qmax = max(abs(a.lo), abs(a.hi)) / max(bmin, 1e-300)
        if bmin <= 0:
            err = math.inf if (a.err or b.err) else 0.5 * fmt.scale
        else:
            err = (a.err + qmax * b.err) / bmin + 0.5 * fmt.scale
        var = self.emit("div", fmt, (a.var or "", b.var or ""), (n, 0), note="/")
        rlo = min(a.lo / b.hi, a.lo / max(b.lo, 1e-300)) if b.hi > 0 else 0.0
        rhi = max(a.hi / max(b.lo, 1e-300), a.hi / b.hi)
        return Val(var, fmt, lo, hi, min(rlo, 0.0) if a.lo < 0 else rlo, rhi, err)

    def sqrt(self, node: Node, a: Val) -> Val:
        if a.is_const:
            v = math.sqrt(a.const)  # type: ignore[arg-type]
            return Val(None, None, lo=v, hi=v, const=v)
        assert a.fmt is not None
        if a.raw_lo < 0 or a.lo < 0:
            raise CodegenError(f"{self.where(node)}: sqrt of a possibly negative value")
        # use the whole uint32 range: shift left by an even count, keep exp even
        k = 0
        while (a.raw_hi << (k + 2)) <= 0xFFFFFFFF:
            k += 2
        e = a.fmt.exp - k
        if e % 2:
            if (a.raw_hi << (k + 1)) <= 0xFFFFFFFF:
                k += 1
            else:
                k -= 1
            e = a.fmt.exp - k
        x = self.conv(a, Fmt(32, False, a.fmt.base, e), "sqrt argument to uint32")
        self.kernels.add("isqrt32")
        base = math.sqrt(a.fmt.base)
        fbase, dexp = normalise_scale(base)
        fmt = Fmt(16, False, fbase, e // 2 + dexp)
        var = self.emit("isqrt", fmt, (x.var or "",), note="sqrt (floor)")
        lo, hi = math.isqrt(x.raw_lo), math.isqrt(x.raw_hi)
        rlo, rhi = math.sqrt(a.lo), math.sqrt(a.hi)
        idx = self._sqrt_seen
        self._sqrt_seen += 1
        m = self.sqrt_min[idx] if idx < len(self.sqrt_min) else 0.0
        rlo = max(rlo, m)
        e_in = x.err
        e_prop = math.sqrt(e_in) if rlo <= 0 else min(math.sqrt(e_in), e_in / (2 * rlo))
        err = e_prop + fmt.scale * 1.0  # floor(sqrt): below 1 LSB under the exact root
        rel = x.rel / 2.0
        if m > 0.0:
            # an operating minimum turns the absolute error into a relative one
            return Val(var, fmt, lo, hi, rlo, rhi, 0.0, rel=rel + err / m)
        return Val(var, fmt, lo, hi, rlo, rhi, err, rel=rel)

    def atan2(self, node: Node, y: Val, x: Val) -> Val:
        idx = self._atan2_seen
        self._atan2_seen += 1
        if y.is_const and x.is_const:
            v = math.atan2(y.const, x.const)  # type: ignore[arg-type]
            return Val(None, None, lo=v, hi=v, const=v)
        if y.is_const:
            y = self.fixed(y, x, node)
        if x.is_const:
            x = self.fixed(x, y, node)
        assert y.fmt is not None and x.fmt is not None
        if y.modular or x.modular:
            raise CodegenError(f"{self.where(node)}: atan2 of an angle")
        if not y.fmt.same_base(x.fmt):
            if y.mag >= x.mag:
                x = self._onto(x, y, node)
            else:
                y = self._onto(y, x, node)
        assert y.fmt is not None and x.fmt is not None
        e = min(y.fmt.exp, x.fmt.exp)
        for _ in range(40):
            ok = all(
                fits(
                    shift_round(v.raw_lo, e - v.fmt.exp),
                    shift_round(v.raw_hi, e - v.fmt.exp),
                    32,
                    True,
                )
                for v in (y, x)
            )  # type: ignore[union-attr]
            if ok:
                break
            e += 1
        f32 = Fmt(32, True, y.fmt.base, e)
        y2 = self.conv(y, f32, "atan2 y to int32")
        x2 = self.conv(x, f32, "atan2 x to int32")
        bits = self.knobs.atan2_bits.get(node.id, 16)
        self.kernels.add(f"atan2_bam{bits}")
        if idx >= len(self.radius):
            raise CodegenError(
                f"{self.where(node)}: no operating radius for atan2 #{idx}; declare it in "
                "models/system.py (Instance.atan2_min_radius)"
            )
        r_min = self.radius[idx]
        scale = TWO_PI / (1 << bits)
        if y2.raw_lo >= 0:
            fmt, modular, rlo, rhi = Fmt.of(bits, False, scale), False, 0.0, math.pi
        elif x2.raw_lo >= 0:
            fmt, modular, rlo, rhi = Fmt.of(bits, True, scale), False, -math.pi / 2, math.pi / 2
        else:
            fmt, modular, rlo, rhi = Fmt.of(bits, False, scale), True, -math.pi, math.pi
        kfmt = Fmt.of(bits, False, scale)
        var = self.emit("atan2", kfmt, (y2.var or "", x2.var or ""), note="atan2 -> binary angle")
        if fmt.signed:
            var = self.emit("wrap", fmt, (var,), (0,), note="as a signed angle")
        lo, hi = container_range(fmt.bits, fmt.signed)
        if fmt.signed:
            lo, hi = -(1 << (bits - 2)), 1 << (bits - 2)
        elif not modular:
            lo, hi = 0, 1 << (bits - 1)
        k_err = (
            kernels.ATAN2_BAM16_ERROR_BOUND_DEG
            if bits == 16
            else kernels.ATAN2_BAM32_ERROR_BOUND_DEG
        )
        # absolute errors move the angle by at most |e| / r; relative errors
        # (y (1 + e1), x (1 + e2)) by |e1 - e2| |xy| / r^2 <= (|e1| + |e2|) / 2
        err = math.radians(k_err) + (y2.err + x2.err) / r_min + (y2.rel + x2.rel) / 2.0
        return Val(var, fmt, lo, hi, rlo, rhi, err, modular=modular, period=TWO_PI)

    def minmax(self, node: Node, a: Val, b: Val, is_min: bool) -> Val:
        if a.is_const and b.is_const:
            v = min(a.const, b.const) if is_min else max(a.const, b.const)  # type: ignore[type-var]
            return Val(None, None, lo=v, hi=v, const=v)
        if b.is_const:
            b = self.fixed(b, a, node)
        if a.is_const:
            a = self.fixed(a, b, node)
        a, b = a.absolute(), b.absolute()
        assert a.fmt is not None and b.fmt is not None
        if not a.fmt.same_base(b.fmt):
            b = self._onto(b, a, node).absolute()
        assert a.fmt is not None and b.fmt is not None
        e = min(a.fmt.exp, b.fmt.exp)
        lo = min(shift_round(a.raw_lo, e - a.fmt.exp), shift_round(b.raw_lo, e - b.fmt.exp))
        hi = max(shift_round(a.raw_hi, e - a.fmt.exp), shift_round(b.raw_hi, e - b.fmt.exp))
        bits, signed = self._result_container(lo, hi, a, b)
        fmt = Fmt(bits, signed, a.fmt.base, e)
        a2 = self._align(a, e, fmt, False, node)
        b2 = self._align(b, e, fmt, False, node)
        f = min if is_min else max
        var = self.emit(
            "min" if is_min else "max",
            fmt,
            (a2.var or "", b2.var or ""),
            note="fmin" if is_min else "fmax",
        )
        return Val(
            var,
            fmt,
            f(a2.raw_lo, b2.raw_lo),
            f(a2.raw_hi, b2.raw_hi),
            f(a.lo, b.lo),
            f(a.hi, b.hi),
            max(a2.err, b2.err),
        )

    def wrap(self, node: Node, a: Val) -> Val:
        period, lo_w = node.wrap_period, node.wrap_lo
        if a.is_const:
            v = a.const - period * math.floor((a.const - lo_w) / period)  # type: ignore[operator]
            return Val(None, None, lo=v, hi=v, const=v)
        a = a.absolute()
        assert a.fmt is not None
        if lo_w == 0.0:
            signed = False
        elif math.isclose(lo_w, -period / 2, rel_tol=1e-12):
            signed = True
        else:
            raise CodegenError(
                f"{self.where(node)}: wrap to [{lo_w}, {lo_w + period}) "
                "is not supported (only [0, P) and [-P/2, P/2))"
            )
        ratio = period / a.fmt.scale
        k = round(math.log2(ratio))
        if not math.isclose(ratio, math.ldexp(1.0, k), rel_tol=1e-9):
            raise CodegenError(
                f"{self.where(node)}: the wrap period {period:g} is not a power of two of "
                f"the value's LSB ({a.fmt.scale:.9g}); scale the angle by a constant first"
            )
        bits = self._wrap_bits(node, a)
        n = k - bits  # > 0: the value is finer than the binary angle: round it off
        if n < 0:
            a = self.conv(
                replace(a, modular=True),
                Fmt(max(bits, a.fmt.bits), False, a.fmt.base, a.fmt.exp + n),
                "angle to its binary-angle resolution",
            )
            n = 0
        assert a.fmt is not None
        fmt = Fmt(bits, signed, a.fmt.base, a.fmt.exp + n)
        var = self.emit(
            "wrap", fmt, (a.var or "",), (n,), note=f"wrap to [{lo_w:g}, {lo_w + period:g})"
        )
        lo, hi = container_range(bits, signed)
        err = a.err + (0.5 * fmt.scale if n > 0 else 0.0)
        return Val(var, fmt, lo, hi, lo_w, lo_w + period, err, period=period)

    def _wrap_bits(self, node: Node, a: Val) -> int:
        for name, nid in self.g.outputs.items():
            if nid == node.id and name in self.out_specs:
                return self.out_specs[name].fmt.bits
        return 32 if (a.fmt is not None and a.fmt.bits == 32) else 16

    def store(self, name: str, v: Val) -> Val:
        spec = self.out_specs[name]
        if v.is_const:
            raise CodegenError(f"instance {self.inst}: output {name} is a constant")
        v = v.absolute()
        assert v.fmt is not None
        target = spec.fmt
        if spec.modular:
            exact = v.fmt.same_base(target) and v.fmt.exp == target.exp
            if (
                v.fmt.same_base(target)
                and v.period
                and not exact
                and target.exp <= v.fmt.exp
                and v.lo >= 0.0
                and v.hi <= 360.0
            ):
                # an angle held in [0, 360) at a coarser binary angle: widen it
                v = self.conv(
                    replace(v, modular=True), target, f"output {name} to {target.describe()}"
                )
                exact = True
            if not (exact and v.fmt.bits == target.bits):
                raise CodegenError(
                    f"instance {self.inst}: angle output {name} is not a wrap to [0, 360) "
                    f"in {target.describe()} (got {v.fmt.describe()})"
                )
        else:
            v = self.conv(v, target, f"output {name} to {target.describe()}", sat=True)
        if spec.design_range is not None and not spec.modular:
            dlo = math.ceil(spec.design_range[0] / target.scale - 1e-9)
            dhi = math.floor(spec.design_range[1] / target.scale + 1e-9)
            if v.raw_lo < dlo or v.raw_hi > dhi:
                var = self.emit(
                    "sat",
                    target,
                    (v.var or "",),
                    (dlo, dhi),
                    note=f"saturate to the design range of {name}",
                )
                v = Val(var, target, max(v.raw_lo, dlo), min(v.raw_hi, dhi), v.lo, v.hi, v.err)
        self.emit("store", target, (v.var or "",), dst=f"out.{name}", note=name)
        return v


def fuse_requantisations(ops: list[Op], fusable: dict[str, str]) -> list[Op]:
    """One rounded shift for a product and the requantisation that is its only use.

    ``mul``/``mulc`` ``p = round(x y / 2^n1)`` followed by ``conv`` ``round(p / 2^n2)``
    (``fusable``: conv result -> product, recorded by :meth:`Lowerer.conv` where the
    range allows it) become one ``mul``/``mulc`` ``round(x y / 2^(n1 + n2))`` into the
    conv's variable, type and saturation: one rounding instead of two (the error
    bounds, computed for two, still hold) and one shift fewer (a shift by n costs n
    steps on a core without a barrel shifter). A product used elsewhere too is kept.
    """
    uses: dict[str, int] = {}
    for op in ops:
        if op.kind != "load":
            for a in op.args:
                uses[a] = uses.get(a, 0) + 1
    by_dst = {op.dst: op for op in ops}
    drop: set[str] = set()
    out: list[Op] = []
    for op in ops:
        src = by_dst.get(fusable.get(op.dst, ""))
        if op.kind == "conv" and src is not None and uses.get(src.dst) == 1:
            n2, sat2 = op.imm
            *head, n1, _sat1 = src.imm
            op = Op(src.kind, op.dst, op.ctype, src.args, (*head, n1 + n2, sat2),
                    note=f"{src.note}, {op.note}", const=src.const)
            drop.add(src.dst)
        out.append(op)
    return [op for op in out if op.dst not in drop]
