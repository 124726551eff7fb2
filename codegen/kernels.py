"""Fixed-point non-linear kernels: tables, error bounds, bit-exact twins, rendering.

The C kernels live in ``templates/c/inc_kernels.{h,c}.j2``; this module
computes the data they are rendered with (the CORDIC arctangent table, the
iteration count, the stated error bounds), holds a bit-exact Python twin of
each kernel, and renders the runtime (``inc_fixmath.h`` and the kernels).

Kernels (ARCHITECTURE.md, "Fixed-point rules": owned by the codegen, each
with a stated error bound and a bit-exact twin):

``atan2_bam32(y, x)`` / ``atan2_bam16(y, x)``
    Four-quadrant arctangent of two int32 as a binary angle (0 on +x,
    counter-clockwise). Octant reduction on unsigned magnitudes, exact
    normalisation of the larger magnitude into [2^30, 2^31), then
    :data:`ATAN2_ITERATIONS` CORDIC vectoring iterations (shift-add, no
    multiply, no division) accumulating the table of atan(2^-i), i >= 1,
    in BAM32 units. BAM16 is the BAM32 result rounded to nearest.
    Error bounds: :data:`ATAN2_BAM32_ERROR_BOUND_DEG`,
    :data:`ATAN2_BAM16_ERROR_BOUND_DEG` (against the exact angle).
``isqrt32(x)`` / ``isqrt32_round(x)``
    floor(sqrt(x)) and nearest(sqrt(x)) of a uint32, bitwise shift-subtract
    (exact; the rounded one saturates at 65535 for x >= 4294901761 where
    the exact 65536 does not fit in uint16).
``hypot16(a, b)``
    nearest(sqrt(a^2 + b^2)) of two int16 (exact; at most 46341).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import jinja2

import inclino

from . import fixmath

# ---------------------------------------------------------------------------
# Binary-angle constants
# ---------------------------------------------------------------------------

BAM32_TURN = 1 << 32
BAM32_45_DEG = 1 << 29
BAM32_90_DEG = 1 << 30
BAM32_180_DEG = 1 << 31
_MASK32 = BAM32_TURN - 1

#: one BAM32 step in degrees (360 / 2^32)
BAM32_LSB_DEG = 360.0 / BAM32_TURN
#: one BAM16 step in degrees (360 / 2^16)
BAM16_LSB_DEG = 360.0 / 65536.0

#: design target for the BAM32 arctangent, deg: the iteration count is the
#: smallest whose proven bound meets it (BAM16 then carries ~0.5 LSB16 only)
ATAN2_BAM32_TARGET_DEG = 1e-5
#: requirement on both arctangent kernels, deg, over every int32 input pair
ATAN2_REQUIRED_DEG = 0.01

#: the larger magnitude is normalised into [2^NORM_BITS, 2^(NORM_BITS+1))
_NORM_BITS = 30
#: fixed-point scale of the table computation (bits)
_TABLE_PREC_BITS = 160


# ---------------------------------------------------------------------------
# Arctangent table, computed in exact integer arithmetic (no float rounding)
# ---------------------------------------------------------------------------


def _atan_inv_fixed(n: int, scale_bits: int) -> int:
    """atan(1/n) * 2^scale_bits for an integer n >= 2, by its Taylor series.

    Each term is truncated, so the result is within (number of terms) units
    of the exact value; the guard bits of ``_TABLE_PREC_BITS`` make that
    irrelevant at BAM32 resolution.
    """
    one = 1 << scale_bits
    total = 0
    power = one // n  # 1/n^(2k+1), k = 0
    k = 0
    n2 = n * n
    while power:
        term = power // (2 * k + 1)
        total = total - term if k % 2 else total + term
        power //= n2
        k += 1
    return total


def _pi_fixed(scale_bits: int) -> int:
    """pi * 2^scale_bits by Machin's formula 16 atan(1/5) - 4 atan(1/239)."""
    return 16 * _atan_inv_fixed(5, scale_bits) - 4 * _atan_inv_fixed(239, scale_bits)


def _atan_pow2_fraction_of_turn(i: int) -> Fraction:
    """atan(2^-i) / (2 pi), to ~2^-150 (i >= 1)."""
    bits = _TABLE_PREC_BITS
    return Fraction(_atan_inv_fixed(1 << i, bits), 2 * _pi_fixed(bits))


def atan_table_bam32(iterations: int) -> list[int]:
    """round(atan(2^-i) / (2 pi) * 2^32) for i = 1..iterations."""
    table = []
    for i in range(1, iterations + 1):
        exact = _atan_pow2_fraction_of_turn(i) * BAM32_TURN
        table.append(math.floor(exact + Fraction(1, 2)))
    return table


def _table_quantisation_lsb32(iterations: int) -> float:
    """sum over the table of |rounded - exact|, in BAM32 steps."""
    total = Fraction(0)
    for i, q in enumerate(atan_table_bam32(iterations), start=1):
        total += abs(q - _atan_pow2_fraction_of_turn(i) * BAM32_TURN)
    return float(total)


# ---------------------------------------------------------------------------
# Error bound of the CORDIC arctangent
# ---------------------------------------------------------------------------


def atan2_bam32_error_bound_deg(iterations: int) -> float:
    """Proven bound on |atan2_bam32(y, x) - atan2(y, x)| in degrees.

    With phi_i the angle of the datapath vector before iteration i (i >= 1),
    a_i = atan(2^-i) and S_i = sum_{j >= i} a_j, the vectoring rule keeps
    |phi_i| <= S_i + E_i (a_i <= S_{i+1}), where E_i sums the angle
    perturbations of the truncating shifts: each iteration perturbs the
    vector by less than sqrt(2) LSB (one floor in x, one in y), and the
    vector is at least 2^30 - 2N long, so each perturbs the angle by at
    most delta = asin(sqrt(2) / (2^30 - 2N)). The accumulated z differs from
    the input angle by the residual phi_(N+1) (<= S_(N+1) + N delta), the
    perturbations themselves (<= N delta) and the table quantisation; the
    one input with a magnitude of 2^31 (an INT32_MIN component) is halved
    first, which moves its angle by at most 2^-31 rad.
    """
    n = iterations
    residual_rad = sum(math.atan(2.0**-j) for j in range(n + 1, n + 64))
    delta_rad = math.asin(math.sqrt(2.0) / (2.0**_NORM_BITS - 2.0 * n))
    halving_rad = 2.0**-31
    table_deg = _table_quantisation_lsb32(n) * BAM32_LSB_DEG
    return math.degrees(residual_rad + 2 * n * delta_rad + halving_rad) + table_deg


def _iterations_for(target_deg: float) -> int:
    n = 1
    while atan2_bam32_error_bound_deg(n) > target_deg:
        n += 1
    return n


#: CORDIC iterations (shifts 1..N) of the arctangent: the fewest meeting the target
ATAN2_ITERATIONS = _iterations_for(ATAN2_BAM32_TARGET_DEG)
#: the table of atan(2^-i), i = 1..ATAN2_ITERATIONS, in BAM32 steps
ATAN_TABLE_BAM32: tuple[int, ...] = tuple(atan_table_bam32(ATAN2_ITERATIONS))
#: stated error bound of atan2_bam32, deg (against the exact angle, every input)
ATAN2_BAM32_ERROR_BOUND_DEG = atan2_bam32_error_bound_deg(ATAN2_ITERATIONS)
#: stated error bound of atan2_bam16, deg: half a BAM16 step plus the BAM32 bound
ATAN2_BAM16_ERROR_BOUND_DEG = 0.5 * BAM16_LSB_DEG + ATAN2_BAM32_ERROR_BOUND_DEG

#: stated error bound of isqrt32 (floor), in LSB: exact
ISQRT32_ERROR_BOUND_LSB = 0.0
#: stated error bound of isqrt32_round against sqrt(x), in LSB (below 4294901761)
ISQRT32_ROUND_ERROR_BOUND_LSB = 0.5
#: isqrt32_round saturates (exact value 65536) from this input on
ISQRT32_ROUND_SATURATION_INPUT = 65535 * 65535 + 65535 + 1
#: stated error bound of hypot16 against the exact magnitude, in LSB
HYPOT16_ERROR_BOUND_LSB = 0.5


# ---------------------------------------------------------------------------
# Twins
# ---------------------------------------------------------------------------


def _atan_octant_bam32(a: int, b: int) -> int:
    """Twin of the C's CORDIC core: atan(b / a) in BAM32 (mod 2^32), 0 < b < a <= 2^31."""
    if a >= 1 << 31:  # only a = 2^31 (an INT32_MIN component): halve both
        a >>= 1
        b >>= 1
    s = _NORM_BITS - (a.bit_length() - 1)  # the C's 16/8/4/2/1 steps give the same s
    x = a << s
    y = b << s
    z = 0
    for k, step in enumerate(ATAN_TABLE_BAM32, start=1):
        xs = x >> k
        if y >= 0:
            x += y >> k
            y -= xs
            z += step
        else:
            x += (-y) >> k
            y += xs
            z -= step
    if x > _MASK32:  # x only grows: the C's uint32 x never wrapped iff this holds
        raise AssertionError(f"atan2 CORDIC: x overflowed uint32 for a={a}, b={b}")
    return z & _MASK32


def atan2_bam32(y: int, x: int) -> int:
    """Twin of ``inc_atan2_bam32``: atan2(y, x) as BAM32 (2^32 = 360 deg); (0, 0) -> 0."""
    fixmath.check_int32("atan2_bam32", "y", y)
    fixmath.check_int32("atan2_bam32", "x", x)
    ux = abs(x)
    uy = abs(y)
    swapped = uy > ux
    big, small = (uy, ux) if swapped else (ux, uy)
    if big == 0:
        return 0
    if small == 0:
        octant = 0
    elif small == big:
        octant = BAM32_45_DEG
    else:
        octant = _atan_octant_bam32(big, small)
    angle = BAM32_90_DEG - octant if swapped else octant
    if x < 0:
        angle = BAM32_180_DEG - angle
    if y < 0:
        angle = -angle
    return angle & _MASK32


def atan2_bam16(y: int, x: int) -> int:
    """Twin of ``inc_atan2_bam16``: the BAM32 result rounded to BAM16 (65536 = 360 deg)."""
    return fixmath.bam32_to_bam16(atan2_bam32(y, x))


def isqrt32(x: int) -> int:
    """Twin of ``inc_isqrt32``: floor(sqrt(x)) for a uint32 x (the C is exact)."""
    fixmath.check_range("isqrt32", "x", x, 0, fixmath.UINT32_MAX)
    return math.isqrt(x)


def isqrt32_round(x: int) -> int:
    """Twin of ``inc_isqrt32_round``: nearest(sqrt(x)), saturated to 65535."""
    fixmath.check_range("isqrt32_round", "x", x, 0, fixmath.UINT32_MAX)
    r = math.isqrt(x)
    # sqrt(x) >= r + 1/2 iff x >= r^2 + r + 1/4 iff x - r^2 > r (integers: no ties)
    if x - r * r > r:
        r += 1
    return min(r, fixmath.UINT16_MAX)


def hypot16(a: int, b: int) -> int:
    """Twin of ``inc_hypot16``: nearest(sqrt(a^2 + b^2)) of two int16."""
    fixmath.check_range("hypot16", "a", a, fixmath.INT16_MIN, fixmath.INT16_MAX)
    fixmath.check_range("hypot16", "b", b, fixmath.INT16_MIN, fixmath.INT16_MAX)
    return isqrt32_round(a * a + b * b)


# ---------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------

RUNTIME_TEMPLATES = {
    "inc_fixmath.h": "c/inc_fixmath.h.j2",
    "inc_kernels.h": "c/inc_kernels.h.j2",
    "inc_kernels.c": "c/inc_kernels.c.j2",
}


def _fmt_deg(value: float) -> str:
    return f"{value:.3g}"


def runtime_context() -> dict[str, Any]:
    """Template variables of the kernels (plain data; no decisions left to the template)."""
    table = [
        {
            "shift": i,
            "bam32": f"0x{q:08X}u",
            "deg": f"{math.degrees(math.atan(2.0**-i)):.12f}",
        }
        for i, q in enumerate(ATAN_TABLE_BAM32, start=1)
    ]
    return {
        "atan2_iterations": ATAN2_ITERATIONS,
        "atan_table": table,
        "atan2_bam32_bound_deg": _fmt_deg(ATAN2_BAM32_ERROR_BOUND_DEG),
        "atan2_bam32_bound_lsb32": f"{ATAN2_BAM32_ERROR_BOUND_DEG / BAM32_LSB_DEG:.0f}",
        "atan2_bam32_target_deg": _fmt_deg(ATAN2_BAM32_TARGET_DEG),
        "atan2_bam16_bound_deg": f"{ATAN2_BAM16_ERROR_BOUND_DEG:.5f}",
        "atan2_required_deg": _fmt_deg(ATAN2_REQUIRED_DEG),
    }


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def render_runtime(generator_version: str) -> dict[str, str]:
    """The rendered runtime: file name -> text of inc_fixmath.h, inc_kernels.h, inc_kernels.c."""
    env = _environment()
    context = {**runtime_context(), "generator_version": generator_version}
    return {
        name: env.get_template(template).render(**context)
        for name, template in RUNTIME_TEMPLATES.items()
    }
