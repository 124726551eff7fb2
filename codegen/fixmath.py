"""Bit-exact Python twin of the fixed-point helpers in ``inc_fixmath.h``.

Every ``inc_<name>`` helper of ``codegen/runtime/inc_fixmath.h`` has a twin
``<name>`` here that returns the same integer for every argument the C
accepts (ARCHITECTURE.md, "Fixed-point rules"). The twins are written from
the mathematical definition stated in the C comment (floor, round half up,
clamp, modulo), not by retracing the C's 16-bit pieces: the C is tested
against them, bit for bit, in ``codegen/tests/test_fixmath.py``.

Arguments are checked against the C parameter types; a value outside them,
or a call outside a helper's stated precondition (``lsl32`` that overflows,
``div_round32`` with ``den <= 0``), raises :class:`FixmathError`: the
generated code must never do that, so the twin refuses to guess.
"""

from __future__ import annotations

from .errors import CodegenError

INT16_MIN = -(1 << 15)
INT16_MAX = (1 << 15) - 1
INT32_MIN = -(1 << 31)
INT32_MAX = (1 << 31) - 1
INT64_MIN = -(1 << 63)
INT64_MAX = (1 << 63) - 1
UINT16_MAX = (1 << 16) - 1
UINT32_MAX = (1 << 32) - 1

_MASK16 = UINT16_MAX
_MASK32 = UINT32_MAX


class FixmathError(CodegenError):
    """A twin was called with an argument the C helper does not accept."""


def check_range(name: str, arg: str, value: int, lo: int, hi: int) -> None:
    if not lo <= value <= hi:
        raise FixmathError(f"{name}: {arg}={value} outside [{lo}, {hi}]")


def check_int32(name: str, arg: str, value: int) -> None:
    check_range(name, arg, value, INT32_MIN, INT32_MAX)


def _shift(name: str, n: int) -> None:
    check_range(name, "n", n, 0, 255)


def _clamp32(v: int) -> int:
    return INT32_MIN if v < INT32_MIN else INT32_MAX if v > INT32_MAX else v


def _round_half_up_pow2(v: int, n: int) -> int:
    """floor((v + 2^(n-1)) / 2^n) for n >= 1, v for n = 0 (exact)."""
    if n == 0:
        return v
    return (v + (1 << (n - 1))) >> n


# ---- existing helpers ------------------------------------------------------


def asr32(x: int, n: int) -> int:
    """``inc_asr32``: floor(x / 2^n)."""
    check_int32("asr32", "x", x)
    _shift("asr32", n)
    return x >> n


def rshift_round32(x: int, n: int) -> int:
    """``inc_rshift_round32``: floor((x + 2^(n-1)) / 2^n), x for n = 0."""
    check_int32("rshift_round32", "x", x)
    _shift("rshift_round32", n)
    return _round_half_up_pow2(x, n)


def sat16(x: int) -> int:
    """``inc_sat16``: x clamped to [-32768, 32767]."""
    check_int32("sat16", "x", x)
    return INT16_MIN if x < INT16_MIN else INT16_MAX if x > INT16_MAX else x


def sat32_add(a: int, b: int) -> int:
    """``inc_sat32_add``: a + b clamped to int32."""
    check_int32("sat32_add", "a", a)
    check_int32("sat32_add", "b", b)
    return _clamp32(a + b)


def sat32_sub(a: int, b: int) -> int:
    """``inc_sat32_sub``: a - b clamped to int32."""
    check_int32("sat32_sub", "a", a)
    check_int32("sat32_sub", "b", b)
    return _clamp32(a - b)


def mul16x16(a: int, b: int) -> int:
    """``inc_mul16x16``: the exact product a * b of two int16."""
    check_range("mul16x16", "a", a, INT16_MIN, INT16_MAX)
    check_range("mul16x16", "b", b, INT16_MIN, INT16_MAX)
    return a * b


def bam_diff(a: int, b: int) -> int:
    """``inc_bam_diff``: (a - b) mod 2^16 as a signed value in [-32768, 32767]."""
    check_range("bam_diff", "a", a, 0, UINT16_MAX)
    check_range("bam_diff", "b", b, 0, UINT16_MAX)
    d = (a - b) & _MASK16
    return d - 0x10000 if d >= 0x8000 else d


def bam_add(a: int, d: int) -> int:
    """``inc_bam_add``: (a + d) mod 2^16, d an int16."""
    check_range("bam_add", "a", a, 0, UINT16_MAX)
    check_range("bam_add", "d", d, INT16_MIN, INT16_MAX)
    return (a + d) & _MASK16


# ---- reinterpretation, left shift, requantisation ---------------------------


def wrap_s32(u: int) -> int:
    """``inc_wrap_s32``: the int32 congruent to the uint32 u modulo 2^32."""
    check_range("wrap_s32", "u", u, 0, UINT32_MAX)
    return u - (1 << 32) if u > INT32_MAX else u


def shr32u(u: int, n: int) -> int:
    """``inc_shr32u``: u >> n of a uint32 (0 for n >= 32)."""
    check_range("shr32u", "u", u, 0, UINT32_MAX)
    _shift("shr32u", n)
    return u >> n


def shl32u(u: int, n: int) -> int:
    """``inc_shl32u``: u << n modulo 2^32 of a uint32 (0 for n >= 32)."""
    check_range("shl32u", "u", u, 0, UINT32_MAX)
    _shift("shl32u", n)
    return (u << n) & UINT32_MAX


def lsl32(x: int, n: int) -> int:
    """``inc_lsl32``: x * 2^n; raises when it does not fit in int32 (precondition)."""
    check_int32("lsl32", "x", x)
    _shift("lsl32", n)
    v = x << n
    if not INT32_MIN <= v <= INT32_MAX:
        raise FixmathError(f"lsl32: x={x} * 2^{n} = {v} does not fit in int32 (precondition)")
    return v


def mul32_fit(a: int, b: int) -> int:
    """``inc_mul32_fit``: a * b; raises when it does not fit in int32 (precondition)."""
    check_int32("mul32_fit", "a", a)
    check_int32("mul32_fit", "b", b)
    v = a * b
    if not INT32_MIN <= v <= INT32_MAX:
        raise FixmathError(f"mul32_fit: {a} * {b} = {v} does not fit in int32 (precondition)")
    return v


def shift_round32(x: int, n: int) -> int:
    """``inc_shift_round32``: rshift_round32(x, n) for n > 0, lsl32(x, -n) for n < 0."""
    check_int32("shift_round32", "x", x)
    check_range("shift_round32", "n", n, -128, 127)
    if n > 0:
        return rshift_round32(x, n)
    if n < 0:
        return lsl32(x, -n)
    return x


def sat32_from64(x: int) -> int:
    """``inc_sat32_from64``: the int64 x clamped to int32."""
    check_range("sat32_from64", "x", x, INT64_MIN, INT64_MAX)
    return _clamp32(x)


# ---- multiplication with rounding, division ---------------------------------


def combine48_rshift_round(t: int, u: int, n: int) -> int:
    """``inc_combine48_rshift_round``: clamp(floor((t*2^16 + u + 2^(n-1)) / 2^n))."""
    check_int32("combine48_rshift_round", "t", t)
    if t == INT32_MAX:
        raise FixmathError("combine48_rshift_round: t must be < INT32_MAX (precondition)")
    check_range("combine48_rshift_round", "u", u, 0, UINT16_MAX)
    _shift("combine48_rshift_round", n)
    return _clamp32(_round_half_up_pow2(t * 65536 + u, n))


def mul32x16_rshift_round(a: int, b: int, n: int) -> int:
    """``inc_mul32x16_rshift_round``: clamp(floor((a*b + 2^(n-1)) / 2^n)), b an int16."""
    check_int32("mul32x16_rshift_round", "a", a)
    check_range("mul32x16_rshift_round", "b", b, INT16_MIN, INT16_MAX)
    _shift("mul32x16_rshift_round", n)
    return _clamp32(_round_half_up_pow2(a * b, n))


def mul32xu16_rshift_round(a: int, b: int, n: int) -> int:
    """``inc_mul32xu16_rshift_round``: clamp(floor((a*b + 2^(n-1)) / 2^n)), b a uint16."""
    check_int32("mul32xu16_rshift_round", "a", a)
    check_range("mul32xu16_rshift_round", "b", b, 0, UINT16_MAX)
    _shift("mul32xu16_rshift_round", n)
    return _clamp32(_round_half_up_pow2(a * b, n))


def mul32x32_rshift_round(a: int, b: int, n: int) -> int:
    """``inc_mul32x32_rshift_round``: clamp(floor((a*b + 2^(n-1)) / 2^n))."""
    check_int32("mul32x32_rshift_round", "a", a)
    check_int32("mul32x32_rshift_round", "b", b)
    _shift("mul32x32_rshift_round", n)
    return _clamp32(_round_half_up_pow2(a * b, n))


def div_round32(num: int, den: int) -> int:
    """``inc_div_round32``: num / den to nearest, ties away from zero; den > 0."""
    check_int32("div_round32", "num", num)
    check_int32("div_round32", "den", den)
    if den <= 0:
        raise FixmathError(f"div_round32: den={den} must be > 0 (precondition)")
    q, r = divmod(abs(num), den)  # both non-negative
    if 2 * r >= den:
        q += 1
    return q if num >= 0 else -q


# ---- binary angles ----------------------------------------------------------


def bam16_diff(a: int, b: int) -> int:
    """``inc_bam16_diff``: same as :func:`bam_diff`."""
    return bam_diff(a, b)


def bam16_add(a: int, d: int) -> int:
    """``inc_bam16_add``: (a + d) mod 2^16, d an int32."""
    check_range("bam16_add", "a", a, 0, UINT16_MAX)
    check_int32("bam16_add", "d", d)
    return (a + d) & _MASK16


def bam32_add(a: int, d: int) -> int:
    """``inc_bam32_add``: (a + d) mod 2^32."""
    check_range("bam32_add", "a", a, 0, UINT32_MAX)
    check_int32("bam32_add", "d", d)
    return (a + d) & _MASK32


def bam32_diff(a: int, b: int) -> int:
    """``inc_bam32_diff``: (a - b) mod 2^32 as a signed value in [-2^31, 2^31 - 1]."""
    check_range("bam32_diff", "a", a, 0, UINT32_MAX)
    check_range("bam32_diff", "b", b, 0, UINT32_MAX)
    d = (a - b) & _MASK32
    return d - (1 << 32) if d > INT32_MAX else d


def bam32_to_signed(a: int) -> int:
    """``inc_bam32_to_signed``: a reinterpreted as int32."""
    check_range("bam32_to_signed", "a", a, 0, UINT32_MAX)
    return a - (1 << 32) if a > INT32_MAX else a


def bam16_to_signed(a: int) -> int:
    """``inc_bam16_to_signed``: a reinterpreted as int16."""
    check_range("bam16_to_signed", "a", a, 0, UINT16_MAX)
    return a - 0x10000 if a > INT16_MAX else a


def bam32_to_bam16(a: int) -> int:
    """``inc_bam32_to_bam16``: ((a + 2^15) >> 16) mod 2^16 (nearest, ties up)."""
    check_range("bam32_to_bam16", "a", a, 0, UINT32_MAX)
    return ((a + 0x8000) >> 16) & _MASK16


def bam16_to_bam32(a: int) -> int:
    """``inc_bam16_to_bam32``: a * 2^16."""
    check_range("bam16_to_bam32", "a", a, 0, UINT16_MAX)
    return a << 16
