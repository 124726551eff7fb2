"""The fixed-point intermediate representation: what the Python twin and the C share.

A block lowers to a straight-line list of :class:`Op` in SSA form. Each op names its
result variable, the C type of the result and its integer operands; the semantics
of each kind are defined once, here, and implemented twice: by
:mod:`inclino.codegen.twin` (Python integers) and by the C templates
(``templates/c/ops.c.j2``) through the helpers of ``inc_fixmath.h``. Every
intermediate fits its C type by construction (the range analysis proves it); the
twin checks that it does, so an analysis mistake cannot pass silently.

Kinds (``x``, ``y`` operands; ``n`` shift counts; results narrowed to ``ctype``):

=========  ============================  ==============================================
kind       operands / immediates         result
=========  ============================  ==============================================
load       src ("in.a", "p.b", "s.c")    the named input, parameter or state
const      imm (raw,)                    the literal
conv       x; imm (n, sat)               shift_round(x, n): n > 0 right with rounding
                                         half up, n < 0 left; saturate if sat
mulc       x; imm (c, cbits, n, sat)     round(x * c / 2**n) (c a cbits-bit constant)
mul        x, y; imm (n, sat)            round(x * y / 2**n)
add, sub   x, y                          x + y, x - y (exact, or modulo 2**bits when
                                         ctype is unsigned and ``modular``)
neg        x                             -x
min, max   x, y                          the smaller / larger
div        x, y; imm (n, sat)            round(x * 2**n / y), ties away from zero, y > 0
isqrt      x (uint32)                    floor(sqrt(x))
atan2      y, x (int32)                  binary angle of atan2(y, x), 2**bits per turn
wrap       x; imm (n,)                   round(x / 2**n) modulo 2**bits as ctype, in
                                         unsigned 32-bit arithmetic (n = 0: reinterpret)
sat        x; imm (lo, hi)               x clamped to [lo, hi]
store      x; dst ("out.a", "s.c")       writes the value
=========  ============================  ==============================================
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .fmt import Fmt

KINDS = (
    "load",
    "const",
    "conv",
    "mulc",
    "mul",
    "add",
    "sub",
    "neg",
    "min",
    "max",
    "div",
    "isqrt",
    "atan2",
    "wrap",
    "sat",
    "store",
)


@dataclass(frozen=True)
class Op:
    kind: str
    dst: str
    ctype: str
    args: tuple[str, ...] = ()
    imm: tuple[int, ...] = ()
    modular: bool = False
    note: str = ""  # what the op computes, in model terms (for the C comment)
    const: str = ""  # mulc: the name of its constant (BlockIR.constants)


@dataclass(frozen=True)
class Constant:
    """The integer constant of a ``mulc``: raw value, format, the real value it stands
    for and where that comes from (the block's coefficients and the LSBs it joins)."""

    name: str  # "b0", "k1": the C name is INC_<MODULE>_<NAME>
    raw: int
    bits: int  # 16 or 32 (int16_t / int32_t)
    frac: int  # raw / 2**frac is the real value
    exact: float  # the value the raw one rounds
    formula: str  # exact as model constants times the LSB ratio it joins
    origin: str  # the op's purpose and the coefficients' origins


@dataclass(frozen=True)
class Signal:
    """A signal at a block boundary: its format, real range and error bound."""

    name: str
    role: str  # "input" | "param" | "state" | "output"
    fmt: Fmt
    lo: float
    hi: float
    unit: str
    error: float = 0.0  # bound of |fixed - float model| (outputs, states)
    modular: bool = False  # a binary angle (wraps at 360 deg)
    saturated: bool = False  # saturated to its design range
    design_range: tuple[float, float] | None = None
    derived_range: tuple[float, float] | None = None
    sim_range: tuple[float, float] | None = None  # seen on the scenarios (float model)
    default: float | None = None  # free parameters: value in the defaults header

    @property
    def ctype(self) -> str:
        return self.fmt.ctype


@dataclass
class BlockIR:
    """The lowered form of one instance."""

    instance: str
    block: str
    equations: tuple[str, ...]
    summary: str
    runs: str
    inputs: list[Signal]
    params: list[Signal]
    states: list[Signal]  # state signals (previous values); outputs hold the new ones
    state_pairs: dict[str, str]  # output name -> state name
    outputs: list[Signal]
    ops: list[Op] = field(default_factory=list)
    kernels: set[str] = field(default_factory=set)
    notes: list[str] = field(default_factory=list)
    operating: str = ""
    warnings: list[str] = field(default_factory=list)
    constants: list[Constant] = field(default_factory=list)

    def signal(self, name: str) -> Signal:
        for s in (*self.inputs, *self.params, *self.states, *self.outputs):
            if s.name == name:
                return s
        raise KeyError(name)
