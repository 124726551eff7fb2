"""Fixed-point non-linear kernels: tables, error bounds, bit-exact twins, rendering.

The C kernels live in ``templates/c/inc_kernels.{h,c}.j2``; this module
computes the data they are rendered with (the arctangent's reciprocal tables
and arctangent table, the stated error bounds), holds a bit-exact
Python twin of each kernel, and renders the runtime (``inc_fixmath.h`` and the
kernels).

Kernels (ARCHITECTURE.md, "Fixed-point rules": owned by the codegen, each
with a stated error bound and a bit-exact twin):

``atan2_bam32(y, x)`` / ``atan2_bam16(y, x)``
    Four-quadrant arctangent of two int32 as a binary angle (0 on +x,
    counter-clockwise). Octant reduction on unsigned magnitudes, exact
    normalisation of the larger magnitude into [2^31, 2^32), the ratio of the
    top 16 bits of both through a division-free reciprocal (a minimax line per
    segment of the divisor), then the arctangent of the ratio by linear
    interpolation in a table (three 16 x 16 multiplications: no division, no
    loop, no variable shift, which the AVR proxy lacks a barrel shifter for).
    BAM16 is the BAM32 result rounded to nearest. Error bounds:
    :data:`ATAN2_BAM32_ERROR_BOUND_DEG`, :data:`ATAN2_BAM16_ERROR_BOUND_DEG`
    (against the exact angle), proven by :func:`atan2_bam32_error_bound_deg`
    from exhaustive measurements of the table (every ratio) and the reciprocal
    (every divisor).
``isqrt32(x)`` / ``isqrt32_round(x)``
    floor(sqrt(x)) and nearest(sqrt(x)) of a uint32: a table seed on the
    normalised argument and an exact correction from r^2 (exact; the rounded
    one saturates at 65535 for x >= 4294901761 where the exact 65536 does not
    fit in uint16).
``hypot16(a, b)``
    nearest(sqrt(a^2 + b^2)) of two int16 (exact; at most 46341).
"""

from __future__ import annotations

import hashlib
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import jinja2
import numpy as np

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

#: requirement on both arctangent kernels, deg, over every int32 input pair
ATAN2_REQUIRED_DEG = 0.01

# ---------------------------------------------------------------------------
# The arctangent: octant reduction, a division-free ratio, a table
# ---------------------------------------------------------------------------
#
# For 0 < b < a <= 2^31 (the octant of (a, b) after the reduction on
# magnitudes) the core computes atan(b / a) as BAM32 in four exact-integer
# steps, mirrored by the C of templates/c/inc_kernels.c.j2:
#
# 1. normalise: a, b shifted left together until a is in [2^31, 2^32) (exact);
#    A = a >> 16 in [2^15, 2^16), B = b >> 16 in [0, A] (the top 16 bits).
# 2. reciprocal: R ~ 2^32 / (2A + 1), i.e. 2^31 / (A + 1/2): the centre of the
#    interval a / 2^16 lies in. A minimax line per segment of 512 values of A
#    (two tables of 64 uint16), no refinement.
# 3. ratio: t = (B + 1/2) / (A + 1/2) = (2B + 1) R / 2^32, rounded to Q16
#    (T = round((B R + R / 2) / 2^15), at most 65535).
# 4. arctangent: T = i 2^10 + f; the chord from V[i] = round(atan(i / 64) / (2 pi)
#    2^32) (BAM32) with the slope D[i] = floor((V[i + 1] - V[i]) / 2^10) per step of
#    T: V[i] + D[i] f in BAM32 (one 16 x 16 product, no shift).
#
# No division, no loop, no variable shift: 3 multiplications of 16 x 16 bits.

#: refinement steps of the reciprocal (what the manifest's atan2_iterations counts)
ATAN2_ITERATIONS = 0
#: the reciprocal's segments: A >> _RECIP_SEG_BITS indexes the tables
_RECIP_SEG_BITS = 9
_RECIP_SEGMENTS = 64
#: the arctangent table: T >> ATAN_TABLE_SEG_BITS indexes it (ATAN_TABLE_SEGMENTS chords)
ATAN_TABLE_SEG_BITS = 10
ATAN_TABLE_SEGMENTS = 1 << (16 - ATAN_TABLE_SEG_BITS)
def _atan_table() -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The chords: V[i] = round(atan(i / 64) / (2 pi) 2^32) (BAM32, i = 0 .. 64) and the
    slope per step of T, D[i] = floor((V[i + 1] - V[i]) / 2^10) (i = 0 .. 63), so that
    V[i] + D[i] f never passes V[i + 1] (monotonic) and needs no shift."""
    v = tuple(
        round(math.atan(i / ATAN_TABLE_SEGMENTS) / (2.0 * math.pi) * BAM32_TURN)
        for i in range(ATAN_TABLE_SEGMENTS + 1)
    )
    d = tuple((v[i + 1] - v[i]) >> ATAN_TABLE_SEG_BITS for i in range(ATAN_TABLE_SEGMENTS))
    return v, d


#: the arctangent's chords: value at each segment start (BAM32), slope per step of T
ATAN_TABLE, ATAN_SLOPE = _atan_table()


def _recip_tables() -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Minimax lines of 2^32 / (2A + 1) per segment of A, exact rational arithmetic.

    Segment i holds A = (64 + i) 2^9 + f, f = 0..511; the line is
    T0[i] - floor(T1[i] f / 2^9): T1 the chord's slope (per 2^10 steps of A),
    T0 the chord moved down by half the deepest deviation of the convex curve
    below it (at the ends the deviation is 0), both rounded to integers.
    """
    width = 1 << _RECIP_SEG_BITS
    t0, t1 = [], []
    for i in range(_RECIP_SEGMENTS):
        a0 = (_RECIP_SEGMENTS + i) * width

        def y(f: int, a0: int = a0) -> Fraction:
            return Fraction(BAM32_TURN, 2 * (a0 + f) + 1)

        slope = (y(0) - y(width - 1)) / (width - 1)
        deepest = min(y(f) - (y(0) - slope * f) for f in range(width))
        t0.append(math.floor(y(0) + deepest / 2 + Fraction(1, 2)))
        t1.append(math.floor(slope * width + Fraction(1, 2)))
    return tuple(t0), tuple(t1)


#: the reciprocal's minimax lines: value at the segment start, slope per 2^9 of A
ATAN_RECIP_T0, ATAN_RECIP_T1 = _recip_tables()


def _recip(a16: int) -> int:
    """Twin of the C's reciprocal: ~2^32 / (2 a16 + 1) for a16 in [2^15, 2^16), <= 65535."""
    i = (a16 >> _RECIP_SEG_BITS) - _RECIP_SEGMENTS
    f = a16 & ((1 << _RECIP_SEG_BITS) - 1)
    return ATAN_RECIP_T0[i] - ((ATAN_RECIP_T1[i] * f) >> _RECIP_SEG_BITS)


def _table_bam32(tq: int) -> int:
    """Twin of the C's table: atan(tq / 2^16) in BAM32, tq in [0, 65535]."""
    i = tq >> ATAN_TABLE_SEG_BITS
    return ATAN_TABLE[i] + ATAN_SLOPE[i] * (tq & ((1 << ATAN_TABLE_SEG_BITS) - 1))


def _atan_octant_bam32(a: int, b: int) -> int:
    """Twin of the C's core: atan(b / a) in BAM32, 0 < b < a <= 2^31."""
    for limit, shift in ((1 << 16, 16), (1 << 24, 8), (1 << 28, 4), (1 << 30, 2), (1 << 31, 1)):
        if a < limit:
            a <<= shift
            b <<= shift
    a16 = a >> 16
    b16 = b >> 16
    r = _recip(a16)
    tq = min((b16 * r + (r >> 1) + (1 << 14)) >> 15, 0xFFFF)
    return _table_bam32(tq)


# ---------------------------------------------------------------------------
# Exhaustive parts of the error bound (numpy, every value of the discrete inputs)
# ---------------------------------------------------------------------------


def recip_all() -> tuple[np.ndarray, np.ndarray]:
    """(A, R(A)) for every A in [2^15, 2^16): the reciprocal, vectorised (= :func:`_recip`)."""
    a16 = np.arange(1 << 15, 1 << 16, dtype=np.int64)
    t0 = np.array(ATAN_RECIP_T0, dtype=np.int64)
    t1 = np.array(ATAN_RECIP_T1, dtype=np.int64)
    i = (a16 >> _RECIP_SEG_BITS) - _RECIP_SEGMENTS
    f = a16 & ((1 << _RECIP_SEG_BITS) - 1)
    return a16, t0[i] - ((t1[i] * f) >> _RECIP_SEG_BITS)


def table_all() -> tuple[np.ndarray, np.ndarray]:
    """(T, table(T)) for every T in [0, 65535], vectorised (= :func:`_table_bam32`)."""
    tq = np.arange(0, 1 << 16, dtype=np.int64)
    v = np.array(ATAN_TABLE, dtype=np.int64)
    d = np.array(ATAN_SLOPE, dtype=np.int64)
    i = tq >> ATAN_TABLE_SEG_BITS
    return tq, v[i] + d[i] * (tq & ((1 << ATAN_TABLE_SEG_BITS) - 1))


def recip_relative_error() -> float:
    """max over every A of |R (2A + 1) / 2^32 - 1| (exact in float64: products < 2^53)."""
    a16, r = recip_all()
    return float(np.abs((r * (2 * a16 + 1)).astype(np.float64) / 2.0**32 - 1.0).max())


def table_error_lsb32() -> float:
    """max over every T of |table(T) - atan(T / 2^16) / (2 pi) 2^32|, BAM32 steps."""
    tq, got = table_all()
    exact = np.arctan(tq / 65536.0) * (BAM32_TURN / (2.0 * math.pi))
    # float64 arctan is within a few ulp (~1e-7 BAM32 steps here): a margin of 1e-3
    return float(np.abs(got - exact).max()) + 1e-3


def ratio_error_rad(eps_r: float) -> float:
    """Bound on |atan(T / 2^16) - atan(b / a)| from the ratio, rad, every input.

    With a = 2^16 (A + alpha), b = 2^16 (B + beta), alpha, beta in [0, 1),
    A >= 2^15, B <= A (step 1, exact), t = b / a:
      (B + 1/2) / (A + 1/2) - t = t' (alpha - 1/2) / (A + alpha) + (1/2 - beta) / (A + alpha)
    with t' = (B + 1/2) / (A + 1/2) <= 1, so |t' - t| <= (1 + t') 2^-16 (and t' <= t + 2^-15);
    the reciprocal multiplies t' by R (2A + 1) / 2^32 = 1 + eps, |eps| <= eps_r; the
    rounding to Q16 adds at most 2^-17 + 2^-32 (R / 2 is floored); the clamp at 65535 never
    moves T further than max(that, 2^-16) from t < 1. So |T / 2^16 - t| <= D(t) =
    (1 + t') 2^-16 + t' eps_r + 2^-17 + 2^-32, and atan moves by at most
    D / (1 + m^2), m = max(0, t - D_max) the least of the two arguments. Maximised over
    t in [0, 1] on a grid, each cell bounded by the numerator at its right end over the
    denominator at its left end (both are increasing), so the result is an upper bound.
    """
    def d_of(tt: np.ndarray) -> np.ndarray:
        tp = np.minimum(1.0, tt + 2.0**-15)
        return (1.0 + tp) * 2.0**-16 + tp * eps_r + 2.0**-17 + 2.0**-32

    d_max = float(d_of(np.array([1.0]))[0])
    grid = np.linspace(0.0, 1.0, 100_001)
    num = d_of(grid[1:])
    den = 1.0 + np.maximum(0.0, grid[:-1] - d_max) ** 2
    return float((num / den).max())


def _round_up(x: float, digits: int = 3) -> float:
    """x rounded up to ``digits`` significant digits (a stated bound: never below x)."""
    e = math.floor(math.log10(x)) - digits + 1
    return math.ceil(x / 10.0**e) * 10.0**e


def atan2_bam32_error_bound_deg() -> float:
    """Proven bound on |atan2_bam32(y, x) - atan2(y, x)| in degrees, every int32 pair.

    The octant reduction and the reconstruction are exact (the axes and the
    diagonals too), so the error is that of the core: the table's, measured
    exhaustively over all 65536 values of T (:func:`table_error_lsb32`), plus the
    ratio's (:func:`ratio_error_rad`, with the reciprocal's relative error
    measured exhaustively over all 32768 values of A). Stated rounded up to three
    significant digits.
    """
    eps_r = recip_relative_error()
    total = table_error_lsb32() * BAM32_LSB_DEG + math.degrees(ratio_error_rad(eps_r))
    return _round_up(total)


#: stated error bound of atan2_bam32, deg (against the exact angle, every input)
ATAN2_BAM32_ERROR_BOUND_DEG = atan2_bam32_error_bound_deg()
#: stated error bound of atan2_bam16, deg: half a BAM16 step plus the BAM32 bound
ATAN2_BAM16_ERROR_BOUND_DEG = 0.5 * BAM16_LSB_DEG + ATAN2_BAM32_ERROR_BOUND_DEG

# ---------------------------------------------------------------------------
# The square root's seed (the C corrects it exactly: the twin is math.isqrt)
# ---------------------------------------------------------------------------

#: the first top byte j of a normalised n in [2^30, 2^32)
ISQRT_SEED_FIRST = 64
#: round(sqrt(j 2^24)) - 32768 + 1 for j = 64 .. 255 and 32768 for j = 256: the seed's
#: chord ends (uint16), raised by one LSB (the chord lies below the concave root: this
#: centres its error, fewer correction steps) except the last, which keeps the seed
#: at most 65535
ISQRT_SEED: tuple[int, ...] = tuple(
    math.isqrt(j << 26) // 2 + (1 if (math.isqrt(j << 26) & 1) else 0) - 32768
    + (1 if j < 256 else 0)
    for j in range(ISQRT_SEED_FIRST, 257)
)


def isqrt_seed_all() -> tuple[np.ndarray, np.ndarray]:
    """(top 16 bits n >> 16, seed s) for every normalised n: the C's chord, vectorised."""
    top = np.arange(ISQRT_SEED_FIRST << 8, 1 << 16, dtype=np.int64)
    u = np.array(ISQRT_SEED, dtype=np.int64)
    j, f = top >> 8, top & 0xFF
    u0 = u[j - ISQRT_SEED_FIRST]
    return top, 32768 + u0 + (((u[j - ISQRT_SEED_FIRST + 1] - u0) * f) >> 8)


def isqrt_seed_error() -> tuple[float, float]:
    """(min, max) over every normalised n of s - sqrt(n): its low 16 bits at both ends."""
    top, s = isqrt_seed_all()
    lo = np.sqrt((top << 16).astype(np.float64))
    hi = np.sqrt(((top << 16) + 0xFFFF).astype(np.float64))
    return float((s - hi).min()), float((s - lo).max())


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

#: the kernels' templates: their tables and bounds are computed here
RUNTIME_TEMPLATES = {
    "inc_kernels.h": "c/inc_kernels.h.j2",
    "inc_kernels.c": "c/inc_kernels.c.j2",
}
#: static runtime sources, copied into generated/ byte for byte
RUNTIME_DIR = Path(__file__).resolve().parent / "runtime"
RUNTIME_FILES = ("inc_fixmath.h",)


def _fmt_deg(value: float) -> str:
    return f"{value:.3g}"


def runtime_context() -> dict[str, Any]:
    """Template variables of the kernels (plain data; no decisions left to the template)."""
    return {
        "atan2_iterations": ATAN2_ITERATIONS,
        "recip_t0": [f"{v}u" for v in ATAN_RECIP_T0],
        "recip_t1": [f"{v}u" for v in ATAN_RECIP_T1],
        "recip_segments": _RECIP_SEGMENTS,
        "recip_seg_bits": _RECIP_SEG_BITS,
        "atan_table": [f"{v}u" for v in ATAN_TABLE],
        "atan_table_segments": ATAN_TABLE_SEGMENTS,
        "atan_table_seg_bits": ATAN_TABLE_SEG_BITS,
        "atan_slope": [f"{v}u" for v in ATAN_SLOPE],
        "atan_table_error_lsb16": f"{table_error_lsb32() / 65536.0:.4f}",
        "atan_recip_error": f"{recip_relative_error():.3g}",
        "atan2_bam32_bound_deg": _fmt_deg(ATAN2_BAM32_ERROR_BOUND_DEG),
        "atan2_bam32_bound_lsb16": f"{ATAN2_BAM32_ERROR_BOUND_DEG / BAM16_LSB_DEG:.2f}",
        "atan2_bam16_bound_deg": f"{ATAN2_BAM16_ERROR_BOUND_DEG:.5f}",
        "atan2_required_deg": _fmt_deg(ATAN2_REQUIRED_DEG),
        "isqrt_seed": [f"{v}u" for v in ISQRT_SEED],
        "isqrt_seed_first": ISQRT_SEED_FIRST,
        "isqrt_seed_segments": 256 - ISQRT_SEED_FIRST,
        "isqrt_seed_error_lo": f"{math.floor(isqrt_seed_error()[0] * 100) / 100:.2f}",
        "isqrt_seed_error_hi": f"{math.ceil(isqrt_seed_error()[1] * 100) / 100:+.2f}",
    }


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def static_runtime() -> dict[str, str]:
    """The verbatim runtime files (codegen/runtime/): file name -> text."""
    return {name: (RUNTIME_DIR / name).read_text(encoding="utf-8") for name in RUNTIME_FILES}


def runtime_hashes() -> dict[str, str]:
    """sha256 of every verbatim runtime file, for the manifest."""
    return {name: hashlib.sha256(text.encode()).hexdigest()
            for name, text in static_runtime().items()}


def render_runtime(generator_version: str) -> dict[str, str]:
    """The runtime: inc_fixmath.h copied, inc_kernels.h and inc_kernels.c rendered."""
    env = _environment()
    context = {**runtime_context(), "generator_version": generator_version}
    rendered = {
        name: env.get_template(template).render(**context)
        for name, template in RUNTIME_TEMPLATES.items()
    }
    return static_runtime() | rendered
