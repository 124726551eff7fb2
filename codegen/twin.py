"""The bit-exact Python twin (level L1): the IR executed on Python integers.

Each op kind follows the semantics stated in :mod:`.ir`, with the helpers of
:mod:`.fixmath` and the kernels of :mod:`.kernels` (themselves tested bit for bit
against the C). Every intermediate is checked against the C type the op writes and
the 32-bit work type it is computed in: a value that would overflow in C stops the
twin with :class:`TwinError` naming the instance, op and value, so a flaw in the
range analysis cannot go unnoticed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from . import fixmath, kernels
from .fmt import CTYPE_BITS, container_range
from .ir import BlockIR, Op

I32 = container_range(32, True)
U32 = container_range(32, False)


class TwinError(ArithmeticError):
    """An op produced a value its C type cannot hold."""


def _in(ctype: str, v: int, where: str) -> int:
    bits, signed = CTYPE_BITS[ctype]
    lo, hi = container_range(bits, signed)
    if not lo <= v <= hi:
        raise TwinError(f"{where}: {v} does not fit {ctype}")
    return v


def _mod(ctype: str, v: int) -> int:
    bits, signed = CTYPE_BITS[ctype]
    v &= (1 << bits) - 1
    if signed and v >= 1 << (bits - 1):
        v -= 1 << bits
    return v


def _clamp(ctype: str, v: int) -> int:
    bits, signed = CTYPE_BITS[ctype]
    lo, hi = container_range(bits, signed)
    return lo if v < lo else hi if v > hi else v


def _unsigned_src(ctype: str) -> bool:
    return ctype == "uint32_t"


def conv(op: Op, x: int, src: str, where: str) -> int:
    n, sat = op.imm
    if op.modular:
        u = x & 0xFFFFFFFF
        if n > 0:
            raise TwinError(f"{where}: right shift of a modular value")
        return _mod(op.ctype, (u << -n) & 0xFFFFFFFF)
    if _unsigned_src(src) or (op.ctype == "uint32_t" and n < 0):
        if n > 0:
            w = ((x >> (n - 1)) + 1) >> 1
        else:
            w = x << -n
        _in("uint32_t", w, where)
    else:
        w = fixmath.shift_round32(_in("int32_t", x, where), n)
    return _clamp(op.ctype, w) if sat else _in(op.ctype, w, where)


def mulc(op: Op, x: int, src: str, where: str) -> int:
    c, cbits, n, sat = op.imm
    xs = _in("int32_t", x, where)
    if cbits == 16 and CTYPE_BITS[src] == (16, True):
        p = fixmath.mul16x16(xs, c)
        w = fixmath.rshift_round32(p, n) if n else p
    elif cbits == 16:
        w = fixmath.mul32x16_rshift_round(xs, c, n)
    else:
        w = fixmath.mul32x32_rshift_round(xs, c, n)
    exact = x * c
    want = (exact + (1 << (n - 1))) >> n if n else exact
    if w != want:  # the helpers clamp at int32: the analysis promised they would not
        raise TwinError(f"{where}: product {exact} >> {n} saturated")
    return _clamp(op.ctype, w) if sat else _in(op.ctype, w, where)


def mul(op: Op, x: int, y: int, tx: str, ty: str, where: str) -> int:
    n, sat = op.imm
    sx = CTYPE_BITS[tx] == (16, True)
    sy = CTYPE_BITS[ty] == (16, True)
    exact = x * y
    if sx and sy:
        w = fixmath.rshift_round32(fixmath.mul16x16(x, y), n) if n else fixmath.mul16x16(x, y)
    elif sy:
        w = fixmath.mul32x16_rshift_round(_in("int32_t", x, where), y, n)
    elif sx:
        w = fixmath.mul32x16_rshift_round(_in("int32_t", y, where), x, n)
    elif ty == "uint16_t":
        w = fixmath.mul32xu16_rshift_round(_in("int32_t", x, where), y, n)
    elif tx == "uint16_t":
        w = fixmath.mul32xu16_rshift_round(_in("int32_t", y, where), x, n)
    else:
        w = fixmath.mul32x32_rshift_round(_in("int32_t", x, where), _in("int32_t", y, where), n)
    # the helpers saturate at int32; the analysis promised no saturation
    want = (exact + (1 << (n - 1))) >> n if n else exact
    if w != want and not sat:
        raise TwinError(f"{where}: product {exact} >> {n} saturated")
    return _clamp(op.ctype, w) if sat else _in(op.ctype, w, where)


def addsub(op: Op, x: int, y: int, where: str) -> int:
    v = x - y if op.kind == "sub" else x + y
    if op.modular:
        return _mod(op.ctype, v)
    if CTYPE_BITS[op.ctype][1]:
        _in("int32_t", x, where)
        _in("int32_t", y, where)
    return _in(op.ctype, v, where)


def wrap(op: Op, x: int) -> int:
    (n,) = op.imm
    u = x & 0xFFFFFFFF
    if n > 0:
        u = ((u >> (n - 1)) + 1) >> 1
    return _mod(op.ctype, u)


def _value(op: Op, x: list[int], t: list[str], where: str) -> int:
    """The result of one op, from its operand values ``x`` of C types ``t``."""
    k = op.kind
    if k in ("load", "store"):
        return _in(op.ctype, x[0], where)
    if k == "const":
        return _in(op.ctype, op.imm[0], where)
    if k == "conv":
        return conv(op, x[0], t[0], where)
    if k == "mulc":
        return mulc(op, x[0], t[0], where)
    if k == "mul":
        return mul(op, x[0], x[1], t[0], t[1], where)
    if k in ("add", "sub"):
        return addsub(op, x[0], x[1], where)
    if k == "neg":
        return _mod(op.ctype, -x[0]) if op.modular else _in(op.ctype, -x[0], where)
    if k == "min":
        return _in(op.ctype, min(x), where)
    if k == "max":
        return _in(op.ctype, max(x), where)
    if k == "div":
        num = fixmath.lsl32(_in("int32_t", x[0], where), op.imm[0])
        return _in(op.ctype, fixmath.div_round32(num, _in("int32_t", x[1], where)), where)
    if k == "isqrt":
        return kernels.isqrt32(_in("uint32_t", x[0], where))
    if k == "atan2":
        y0, x0 = _in("int32_t", x[0], where), _in("int32_t", x[1], where)
        return (
            kernels.atan2_bam16(y0, x0) if op.ctype == "uint16_t" else kernels.atan2_bam32(y0, x0)
        )
    if k == "wrap":
        return wrap(op, x[0])
    if k == "sat":
        lo, hi = op.imm
        return lo if x[0] < lo else hi if x[0] > hi else x[0]
    raise TwinError(f"{where}: unknown op kind {k!r}")


_Step = tuple[Op, str, tuple[str, ...], list[str], str]


def _compile(ir: BlockIR) -> list[_Step]:
    """Each op with its read places, operand C types and a location for messages."""
    types: dict[str, str] = {}
    steps: list[_Step] = []
    for k, op in enumerate(ir.ops):
        where = f"instance {ir.instance} op {k} ({op.kind} -> {op.dst}, {op.note})"
        reads = op.args
        argtypes = [] if op.kind == "load" else [types[a] for a in op.args]
        steps.append((op, op.dst, reads, argtypes, where))
        types[op.dst] = op.ctype
    return steps


class Twin:
    """A callable twin of one instance: ``step(inputs, params, state) -> (outputs, state)``."""

    def __init__(self, ir: BlockIR) -> None:
        self.ir = ir
        self._steps = _compile(ir)

    def step(
        self,
        inputs: Mapping[str, int],
        params: Mapping[str, int] | None = None,
        state: Mapping[str, int] | None = None,
    ) -> tuple[dict[str, int], dict[str, int]]:
        """One call of ``<instance>_step``; ``state`` is keyed by state output name."""
        env: dict[str, int] = {f"in.{k}": int(v) for k, v in inputs.items()}
        env.update({f"p.{k}": int(v) for k, v in (params or {}).items()})
        prev_of = self.ir.state_pairs
        for out, prev in prev_of.items():
            env[f"s.{prev}"] = int((state or {})[out])
        for op, dst, reads, argtypes, where in self._steps:
            env[dst] = _value(op, [env[r] for r in reads], argtypes, where)
        outs = {s.name: env[f"out.{s.name}"] for s in self.ir.outputs}
        new_state = {o: outs[o] for o in prev_of}
        return outs, new_state

    def run(
        self,
        inputs: Mapping[str, list[int]],
        params: Mapping[str, int] | None = None,
        state: Mapping[str, int] | None = None,
    ) -> dict[str, list[int]]:
        """Run over whole series (lists of raw inputs of equal length)."""
        return run_steps(self.step, [s.name for s in self.ir.outputs], inputs, params, state)


StepCall = Callable[
    [Mapping[str, int], Mapping[str, int] | None, Mapping[str, int] | None],
    tuple[dict[str, int], dict[str, int]],
]


def run_steps(
    step: StepCall,
    outputs: list[str],
    inputs: Mapping[str, list[int]],
    params: Mapping[str, int] | None = None,
    state: Mapping[str, int] | None = None,
) -> dict[str, list[int]]:
    """One step per sample, the state threaded through: the whole-series run of a level."""
    names = list(inputs)
    n = len(inputs[names[0]]) if names else 0
    series: dict[str, list[int]] = {o: [] for o in outputs}
    st = dict(state or {})
    for k in range(n):
        outs, st = step({nm: inputs[nm][k] for nm in names}, params, st)
        for key, v in outs.items():
            series[key].append(v)
    return series
