/*
 * inc_fixmath.h - the fixed-point helpers shared by the generated code.
 *
 * Copied verbatim by inclino generate from codegen/runtime/inc_fixmath.h (its
 * sha256 is in manifest.json); do not edit. The Python twin of every helper
 * is inclino.codegen.fixmath (same names without the inc_ prefix).
 *
 * These are the "small set of inline helpers with defined semantics" of
 * docs/architecture.md, "Fixed-point rules": every right shift of a possibly
 * negative value, every rounding and every narrowing in generated code goes
 * through them, and the Python bit-exact twin mirrors each one exactly.
 *
 * Rules kept here:
 *   - C99, <stdint.h> fixed-width types only. int may be 16 bits (PIC24, the
 *     AVR proxy), so each operand is cast to its final width before any
 *     operation that could need more than 16 bits.
 *   - No implementation-defined or undefined behaviour for any argument
 *     value: no right shift of a negative value, no signed overflow, no
 *     conversion of an out-of-range value to a signed type, no shift count
 *     of 32 or more. int16_t/int32_t are two's complement by definition
 *     (C99 7.18.1.1).
 *   - No floating point. No division except in inc_div_round32, which is
 *     there for the stated exceptions of docs/architecture.md, "Fixed-point
 *     rules" (per-sample code divides by constants folded at generation time
 *     instead).
 *   - int64_t only in inc_sat32_from64 (not used by the generated code);
 *     everything else is done in 16- and 32-bit pieces, as the PIC24 does
 *     it.
 *
 * Shift counts are uint8_t; every count 0..255 is accepted and gives the
 * stated mathematical result (inc_lsl32: when the result fits, its
 * precondition).
 *
 * Formats are written Qm.n (m integer bits including the sign, n fraction
 * bits); a helper that only shifts leaves the fraction-bit bookkeeping to
 * the caller and says how the count changes it.
 */
#ifndef INC_FIXMATH_H
#define INC_FIXMATH_H

#include <stdint.h>

/*
 * INC_INLINE: static inline, and forced on GCC-based compilers (avr-gcc, the
 * XC16 compiler of the PIC24, host gcc): at -Os they keep larger helpers out of
 * line (a call, a dozen saved registers, and shift counts run in loops),
 * while inlined with the constant shift counts of the generated code they
 * fold to byte moves and short shifts. Other compilers get plain static inline.
 */
#if defined(__GNUC__)
#define INC_INLINE static inline __attribute__((always_inline))
#else
#define INC_INLINE static inline
#endif

/*
 * INC_KEEP(v): an empty statement the compiler must assume reads and writes v
 * (GCC-based compilers: an empty asm with v in registers; elsewhere nothing).
 * It keeps a shift by whole bytes from being merged with the rest of the
 * shift into one shift by the sum, which avr-gcc at -Os runs as a loop of
 * one bit per step: split, the bytes are register moves.
 * Under Frama-C (__FRAMAC__) it is nothing too: the asm leaves v as it is,
 * but Eva would take it as writing any value to v.
 */
#if defined(__GNUC__) && !defined(__FRAMAC__)
/* clang-format off */
#define INC_KEEP(v) __asm__("" : "+r"(v))
/* clang-format on */
#else
#define INC_KEEP(v) ((void)0)
#endif

/*
 * Logical shifts of a uint32_t: u >> n and u << n modulo 2^32, for every
 * n 0..255 (n >= 32 gives 0). Format: the bits only (the caller keeps the
 * fraction-bit bookkeeping). Whole bytes of the count are moved as bytes
 * (INC_KEEP), only the last n mod 8 bits are shifted bit by bit.
 */
INC_INLINE uint32_t inc_shr32u(uint32_t u, uint8_t n)
{
    if (n > 31u) {
        return 0u;
    }
    if (n >= 16u) {
        u >>= 16;
        INC_KEEP(u);
        n = (uint8_t)(n - 16u);
    }
    if (n >= 8u) {
        u >>= 8;
        INC_KEEP(u);
        n = (uint8_t)(n - 8u);
    }
    return u >> n;
}

INC_INLINE uint32_t inc_shl32u(uint32_t u, uint8_t n)
{
    if (n > 31u) {
        return 0u;
    }
    if (n >= 16u) {
        u <<= 16;
        INC_KEEP(u);
        n = (uint8_t)(n - 16u);
    }
    if (n >= 8u) {
        u <<= 8;
        INC_KEEP(u);
        n = (uint8_t)(n - 8u);
    }
    return u << n;
}

/*
 * Arithmetic shift right: floor(x / 2^n), for every x, including negative x
 * (rounds towards minus infinity, like Python's x >> n).
 * Format: the result has the format of x with n fewer fraction bits.
 * Rounding: floor. Saturation: none needed (|result| <= |x|).
 * n >= 31 gives 0 for x >= 0 and -1 for x < 0, which is floor(x / 2^n).
 *
 * For x < 0, floor(x / 2^n) = -1 - floor((-1 - x) / 2^n), and -1 - x is in
 * [0, INT32_MAX] for every negative int32_t, so only a non-negative value is
 * ever shifted.
 */
INC_INLINE int32_t inc_asr32(int32_t x, uint8_t n)
{
    const uint8_t k = (n > 31u) ? (uint8_t)31u : n;
    if (x >= 0) {
        return (int32_t)inc_shr32u((uint32_t)x, k);
    }
    return (int32_t)(-1 - (int32_t)inc_shr32u((uint32_t)(-1 - x), k));
}

/*
 * Shift right with rounding half up: floor((x + 2^(n-1)) / 2^n), evaluated
 * exactly (as if in unbounded integers) for every x; n = 0 returns x.
 * Ties go towards plus infinity: 3/2 -> 2, -3/2 -> -1 (Python twin:
 * (x + (1 << (n - 1))) >> n).
 * Format: the result has the format of x with n fewer fraction bits.
 * Saturation: never reached. The addition x + 2^(n-1) is not formed, so it
 * cannot overflow; the exact result is at most 2^(31-n) <= 2^30 for n >= 1,
 * so it always fits (n >= 32 gives 0).
 *
 * With q2 = floor(x / 2^(n-1)) (one arithmetic shift), the result is
 * floor((q2 + 1) / 2) = floor(q2 / 2) + (q2 mod 2) (nested floors of
 * divisions by integers), formed without the overflowing q2 + 1.
 */
INC_INLINE int32_t inc_rshift_round32(int32_t x, uint8_t n)
{
    if (n == 0u) {
        return x;
    }
    if (n > 32u) {
        return 0;
    }
    {
        const int32_t q2 = inc_asr32(x, (uint8_t)(n - 1u)); /* n = 32: 0 or -1 */
        /* signed -> unsigned conversion is defined (modulo 2^32) */
        return (int32_t)(inc_asr32(q2, 1u) + (int32_t)((uint32_t)q2 & 1u));
    }
}

/*
 * Saturate a 32-bit value to int16_t: x clamped to [-32768, 32767].
 * Format: unchanged (same fraction bits). Rounding: none.
 */
INC_INLINE int16_t inc_sat16(int32_t x)
{
    if (x > (int32_t)INT16_MAX) {
        return INT16_MAX;
    }
    if (x < (int32_t)INT16_MIN) {
        return INT16_MIN;
    }
    return (int16_t)x;
}

/*
 * Saturating addition: a + b clamped to [INT32_MIN, INT32_MAX].
 * Format: a and b must share one format; the result has it too.
 * The overflow test is done before adding, so no signed overflow occurs.
 */
INC_INLINE int32_t inc_sat32_add(int32_t a, int32_t b)
{
    if ((b > 0) && (a > (int32_t)(INT32_MAX - b))) {
        return INT32_MAX;
    }
    if ((b < 0) && (a < (int32_t)(INT32_MIN - b))) {
        return INT32_MIN;
    }
    return (int32_t)(a + b);
}

/*
 * Saturating subtraction: a - b clamped to [INT32_MIN, INT32_MAX].
 * Format: a and b must share one format; the result has it too.
 */
INC_INLINE int32_t inc_sat32_sub(int32_t a, int32_t b)
{
    if ((b < 0) && (a > (int32_t)(INT32_MAX + b))) {
        return INT32_MAX;
    }
    if ((b > 0) && (a < (int32_t)(INT32_MIN + b))) {
        return INT32_MIN;
    }
    return (int32_t)(a - b);
}

/*
 * Exact 16 x 16 -> 32-bit product (one MUL.SS on the PIC24).
 * Format: Qa.m * Qb.n -> Q(a+b).(m+n) in 32 bits. Rounding: none (exact).
 * Saturation: none needed: |a * b| <= 2^30 for all int16_t a, b.
 * Both operands are widened before multiplying: with a 16-bit int,
 * a * b would be a 16-bit multiplication.
 */
INC_INLINE int32_t inc_mul16x16(int16_t a, int16_t b)
{
    return (int32_t)a * (int32_t)b;
}

/*
 * Wrapped difference of two binary angles (uint16_t, 65536 = 360 deg):
 * the d in [-32768, 32767] with d = a - b (mod 65536), i.e. the shortest
 * signed turn from b to a; exactly half a turn gives -32768.
 * Format: BAM16 in, signed BAM16 out (1 LSB = 360/65536 deg).
 * The conversion to int16_t is done only for values in range, so it is
 * defined (a plain (int16_t) cast of 32768..65535 is implementation-defined).
 */
INC_INLINE int16_t inc_bam_diff(uint16_t a, uint16_t b)
{
    const uint16_t d = (uint16_t)((uint32_t)a - (uint32_t)b); /* mod 2^16 */
    if (d >= 32768u) {
        return (int16_t)((int32_t)d - 65536);
    }
    return (int16_t)d;
}

/*
 * Binary angle plus a signed turn, wrapping at 360 deg:
 * (a + d) mod 65536. Format: BAM16 + signed BAM16 -> BAM16.
 * inc_bam_add(b, inc_bam_diff(a, b)) == a for all a, b.
 */
INC_INLINE uint16_t inc_bam_add(uint16_t a, int16_t d)
{
    /* int -> unsigned conversion is defined (modulo 2^32) */
    return (uint16_t)((uint32_t)a + (uint32_t)(int32_t)d);
}

/* ======================================================================== */
/* Reinterpretation, left shift, generic requantisation                     */
/* ======================================================================== */

/*
 * The int32_t congruent to u modulo 2^32 (two's complement reinterpretation
 * of the 32 bits of u): u for u <= INT32_MAX, u - 2^32 otherwise.
 * A plain (int32_t) cast of a value above INT32_MAX is implementation-
 * defined (C99 6.3.1.3); here only in-range values are converted:
 * u - 2^31 is in [0, INT32_MAX] and adding INT32_MIN to it cannot overflow.
 */
INC_INLINE int32_t inc_wrap_s32(uint32_t u)
{
    if (u <= (uint32_t)INT32_MAX) {
        return (int32_t)u;
    }
    return (int32_t)(u - (uint32_t)0x80000000u) + INT32_MIN;
}

/*
 * Shift left: x * 2^n, the format of x with n more fraction bits (or the
 * value scaled up by 2^n). Rounding: none (exact).
 * PRECONDITION: x * 2^n fits in int32_t (so n <= 30, except x = 0 for any n
 * and x = -1 for n = 31). The Python twin raises when it does not hold; the
 * C then still has no undefined behaviour (a left shift of a negative value
 * is undefined in C99, so the bits are shifted as uint32_t) and returns
 * x * 2^n modulo 2^32, reinterpreted (0 for n >= 32). Use inc_sat32_from64
 * or the saturating multiplies where the value may not fit.
 */
INC_INLINE int32_t inc_lsl32(int32_t x, uint8_t n)
{
    /*@ split x < 0; */ /* Frama-C Eva: each sign on its own (the unsigned bits
                           of a negative x are then one interval), no code */
    return inc_wrap_s32(inc_shl32u((uint32_t)x, n));
}

/*
 * Generic requantisation by a signed shift count, as the IR uses it:
 * n > 0: inc_rshift_round32(x, n) (n fewer fraction bits, round half up,
 *        never saturates);
 * n < 0: inc_lsl32(x, -n) (-n more fraction bits, exact, with the
 *        precondition of inc_lsl32: x * 2^-n fits in int32_t);
 * n = 0: x.
 */
INC_INLINE int32_t inc_shift_round32(int32_t x, int8_t n)
{
    if (n > 0) {
        return inc_rshift_round32(x, (uint8_t)n);
    }
    if (n < 0) {
        return inc_lsl32(x, (uint8_t)(-(int16_t)n)); /* -n in 1..128 */
    }
    return x;
}

/*
 * Saturate a 64-bit value to int32_t: x clamped to [INT32_MIN, INT32_MAX].
 * Format: unchanged. Rounding: none.
 */
INC_INLINE int32_t inc_sat32_from64(int64_t x)
{
    if (x > (int64_t)INT32_MAX) {
        return INT32_MAX;
    }
    if (x < (int64_t)INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)x;
}

/* ======================================================================== */
/* Multiplication with rounding, division                                   */
/* ======================================================================== */

/*
 * The rounding and saturation shared by the 32 x 16-bit products: for the exact
 * product p = t * 2^16 + u (t = floor(p / 2^16) with |t| < 2^31, u in [0, 65535]),
 *   clamp(floor((p + 2^(n-1)) / 2^n), INT32_MIN, INT32_MAX)
 * (n = 0: clamp(p)), for every n 0..255, without forming the 48-bit p.
 * Precondition: t < INT32_MAX (the rounding carry into t must fit); the callers
 * give |t| <= 2^30 + 2^15 (signed factor) and t < 2^31 - 2^15 (unsigned factor).
 */
INC_INLINE int32_t inc_combine48_rshift_round(int32_t t, uint16_t u, uint8_t n)
{
    if (n == 0u) {
        /* p = t * 2^16 + u fits iff -2^15 <= t < 2^15 */
        if (t >= (int32_t)32768) {
            return INT32_MAX;
        }
        if (t < (int32_t)-32768) {
            return INT32_MIN;
        }
        return inc_lsl32(t, 16u) + (int32_t)u;
    }
    if (n <= 16u) {
        /* p + 2^(n-1) = t1 * 2^16 + u1 (carry of the low half into t) */
        const uint32_t s = (uint32_t)u + ((uint32_t)1u << (uint8_t)(n - 1u)); /* < 2^17 */
        const int32_t t1 = t + (int32_t)(s >> 16);
        const uint32_t u1 = s & 0xFFFFu;
        if (n <= 15u) {
            /* floor((t1 * 2^16 + u1) / 2^n) >= 2^31 iff t1 >= 2^(15+n),
             * < -2^31 iff t1 < -2^(15+n) */
            const int32_t lim = (int32_t)1 << (uint8_t)(15u + n); /* <= 2^30 */
            if (t1 >= lim) {
                return INT32_MAX;
            }
            if (t1 < -lim) {
                return INT32_MIN;
            }
        }
        /* t1 * 2^(16-n) is in [-2^31, 2^31 - 2^(16-n)], u1 >> n < 2^(16-n); u1 < 2^16
         * is shifted as a 16-bit word (the count below 16: defined for a 16-bit int) */
        return inc_lsl32(t1, (uint8_t)(16u - n)) +
               ((n >= 16u) ? (int32_t)0 : (int32_t)(uint16_t)((uint16_t)u1 >> n));
    }
    /* n >= 17: the rounding bit (n - 1 >= 16) lies in t; u cannot matter */
    return inc_rshift_round32(t, (uint8_t)(n - 16u));
}

/*
 * 32 x 16-bit product, shifted right with rounding and saturated:
 *   clamp(floor((a * b + 2^(n-1)) / 2^n), INT32_MIN, INT32_MAX)
 * (n = 0: clamp(a * b)). Exact for every a, b and every n 0..255 (the
 * generator uses 0..47; from n = 48 on the result is 0).
 * Format: Qa.m * Qb.k -> Q.(m + k - n). Rounding: half up (ties towards
 * plus infinity), as inc_rshift_round32.
 * Saturation: |a * b| <= 2^46, so it can saturate only for n <= 15 (for
 * n = 15 only at a = INT32_MIN, b = INT16_MIN, where the exact result is
 * 2^31).
 *
 * No 64-bit arithmetic: a = a_hi * 2^16 + a_lo with a signed high half
 * a_hi in [-32768, 32767] and an unsigned low half a_lo in [0, 65535];
 * the two partial products a_hi * b (MUL.SS on the PIC24) and a_lo * b
 * (MUL.US) each fit in int32_t. They are combined into the exact 48-bit
 * product a * b = t * 2^16 + u, t = floor(a * b / 2^16), u in [0, 65535].
 */
INC_INLINE int32_t inc_mul32x16_rshift_round(int32_t a, int16_t b, uint8_t n)
{
    /* floor(a / 2^16) from the high word w: w - 2^16 [w >= 2^15], formed as
     * (w XOR 2^15) - 2^15 (in range for int16_t, no branch, no shift) */
    int16_t a_hi = (int16_t)((int32_t)(uint16_t)(((uint32_t)a >> 16) ^ 0x8000u) - 32768);
    uint16_t a_lo = (uint16_t)((uint32_t)a & 0xFFFFu); /* [0, 2^16) */
    INC_KEEP(a_hi); /* 16-bit words: the products stay 16 x 16 -> 32 */
    INC_KEEP(a_lo);
    const int32_t p_hi = (int32_t)a_hi * (int32_t)b; /* |p_hi| <= 2^30 */
    const int32_t p_lo = (int32_t)a_lo * (int32_t)b; /* |p_lo| < 2^31 */
    /* |t| <= 2^30 + 2^15; floor(p_lo / 2^16) from its high word as for a_hi */
    const int32_t t = p_hi + ((int32_t)(uint16_t)(((uint32_t)p_lo >> 16) ^ 0x8000u) - 32768);
    const uint16_t u = (uint16_t)((uint32_t)p_lo & 0xFFFFu);
    return inc_combine48_rshift_round(t, u, n);
}

/*
 * 32 x unsigned 16-bit product, shifted right with rounding and saturated:
 *   clamp(floor((a * b + 2^(n-1)) / 2^n), INT32_MIN, INT32_MAX), b in [0, 65535]
 * (n = 0: clamp(a * b)). Exact for every a, b and n 0..255.
 * Format and rounding as inc_mul32x16_rshift_round; for a factor in uQ.16 such
 * as a calibration scale, which a signed 16-bit factor cannot hold.
 * Saturation: |a * b| < 2^47, so it can saturate only for n <= 16.
 *
 * No 64-bit arithmetic: a = a_hi * 2^16 + a_lo as in inc_mul32x16_rshift_round;
 * a_hi * b is an int16 x uint16 product (|.| <= 2^15 (2^16 - 1) < 2^31, MUL.SU on
 * the PIC24) and a_lo * b a uint16 x uint16 one (< 2^32, MUL.UU). Then
 * a * b = t * 2^16 + u with t = a_hi * b + floor(a_lo * b / 2^16), which stays
 * below 2^31 in magnitude, and u in [0, 65535].
 */
INC_INLINE int32_t inc_mul32xu16_rshift_round(int32_t a, uint16_t b, uint8_t n)
{
    int16_t a_hi = (int16_t)((int32_t)(uint16_t)(((uint32_t)a >> 16) ^ 0x8000u) - 32768);
    uint16_t a_lo = (uint16_t)((uint32_t)a & 0xFFFFu);
    INC_KEEP(a_hi); /* 16-bit words: the products stay 16 x 16 -> 32 */
    INC_KEEP(a_lo);
    const int32_t p_hi = (int32_t)a_hi * (int32_t)b;
    const uint32_t p_lo = (uint32_t)a_lo * (uint32_t)b;
    const int32_t t = p_hi + (int32_t)(p_lo >> 16);
    const uint16_t u = (uint16_t)(p_lo & 0xFFFFu);
    return inc_combine48_rshift_round(t, u, n);
}

/*
 * Exact product of two int32_t that fits int32_t: a * b, no shift, no rounding.
 * PRECONDITION: a * b fits in int32_t (the generated code uses it only for an
 * unshifted, unsaturated product whose range the analysis proved to fit, as
 * mul32x16 / mul32xu16 with n = 0; the Python twin raises otherwise). The C
 * has no undefined behaviour for any argument: the product is formed modulo
 * 2^32 in uint32_t and reinterpreted (inc_wrap_s32), which is a * b exactly
 * when it fits. Format: Qa.m * Qb.k -> Q.(m + k). One 32 x 32 -> 32 multiply
 * (a few MULs on the AVR; on the PIC24 two MUL instructions when one factor
 * is 16-bit), instead of the 48-bit product and its saturation.
 */
INC_INLINE int32_t inc_mul32_fit(int32_t a, int32_t b)
{
    return inc_wrap_s32((uint32_t)a * (uint32_t)b);
}

/*
 * 32 x 32-bit product, shifted right with rounding and saturated:
 *   clamp(floor((a * b + 2^(n-1)) / 2^n), INT32_MIN, INT32_MAX)
 * (n = 0: clamp(a * b)). Exact for every a, b and every n 0..255 (the
 * generator uses 0..62; n = 63 can still give 1, from n = 64 on 0).
 * Format: Qa.m * Qb.k -> Q.(m + k - n). Rounding: half up.
 * Saturation: |a * b| <= 2^62, so it can saturate only for n <= 31 (for
 * n = 31 only at a = b = INT32_MIN, exact result 2^31).
 *
 * No 64-bit arithmetic: the product modulo 2^64 as two words hi:lo, from the
 * four 16 x 16 -> 32 unsigned partial products of the two's complement words
 * (MUL.UU on the PIC24, a few MULs on the AVR; shifts by 16 are word moves),
 * then the signed correction hi -= b [a < 0] + a [b < 0] (mod 2^32), which
 * turns the unsigned product into the signed one. Rounding adds 2^(n-1)
 * with its carry for n <= 32 (|p| + 2^31 < 2^63: no overflow); the shift
 * takes the high word alone for n >= 32 (the result then always fits) and
 * joins the two words for n < 32, saturating when the high part is not the
 * sign extension of the low word. For n > 32 the rounding bit is read
 * instead (p + 2^(n-1) reaches 2^63 at p = 2^62, n = 63).
 */
INC_INLINE int32_t inc_mul32x32_rshift_round(int32_t a, int32_t b, uint8_t n)
{
    const uint32_t au = (uint32_t)a; /* two's complement words: defined */
    const uint32_t bu = (uint32_t)b;
    uint16_t a0 = (uint16_t)(au & 0xFFFFu);
    uint16_t a1 = (uint16_t)(au >> 16);
    uint16_t b0 = (uint16_t)(bu & 0xFFFFu);
    uint16_t b1 = (uint16_t)(bu >> 16);
    INC_KEEP(a0); /* 16-bit words: the products stay 16 x 16 -> 32 */
    INC_KEEP(a1);
    INC_KEEP(b0);
    INC_KEEP(b1);
    const uint32_t ll = (uint32_t)a0 * (uint32_t)b0;
    const uint32_t lh = (uint32_t)a0 * (uint32_t)b1;
    const uint32_t hl = (uint32_t)a1 * (uint32_t)b0;
    const uint32_t mid = (ll >> 16) + (lh & 0xFFFFu) + (hl & 0xFFFFu); /* < 3 * 2^16 */
    uint32_t lo = (mid << 16) | (ll & 0xFFFFu);
    uint32_t hi = (uint32_t)a1 * (uint32_t)b1 + (lh >> 16) + (hl >> 16) + (mid >> 16);
    int32_t q_hi;
    uint32_t q_lo;
    if (a < 0) {
        hi -= bu;
    }
    if (b < 0) {
        hi -= au;
    }
    /* hi:lo = a * b modulo 2^64, two's complement */
    if (n > 63u) {
        return 0;
    }
    if (n == 0u) {
        q_hi = inc_wrap_s32(hi);
        q_lo = lo;
    } else if (n <= 32u) {
        const uint32_t s = lo + ((uint32_t)1u << (uint8_t)(n - 1u));
        hi += (s < lo) ? 1u : 0u; /* the carry */
        lo = s;
        if (n == 32u) {
            return inc_wrap_s32(hi);
        }
        q_hi = inc_asr32(inc_wrap_s32(hi), n);
        q_lo = (lo >> n) | (hi << (uint8_t)(32u - n));
    } else {
        /* floor(p / 2^n) from hi alone, + 1 when bit n - 1 of p (bit n - 33 of hi) is set */
        return inc_asr32(inc_wrap_s32(hi), (uint8_t)(n - 32u)) +
               (int32_t)((hi >> (uint8_t)(n - 33u)) & 1u); /* |result| <= 2^30 */
    }
    /* q_hi:q_lo fits int32_t iff q_hi is the sign extension of q_lo */
    if (q_hi == 0 && q_lo <= (uint32_t)INT32_MAX) {
        return (int32_t)q_lo;
    }
    if (q_hi == -1 && q_lo > (uint32_t)INT32_MAX) {
        return inc_wrap_s32(q_lo);
    }
    return (q_hi < 0) ? INT32_MIN : INT32_MAX;
}

/*
 * Rounded division: num / den to the nearest integer, ties away from zero
 * (7/2 -> 4, -7/2 -> -4, 5/3 -> 2). Exact for every num, including
 * INT32_MIN and INT32_MAX; never saturates (|result| <= |num|).
 * Format: Qa.m / Qb.k -> Q.(m - k).
 * PRECONDITION: den > 0. The Python twin raises otherwise; the C returns 0
 * for den <= 0 (no division by zero, no INT32_MIN / -1 overflow).
 * This is a division: per-sample code uses it only as a stated exception.
 *
 * C99 division truncates towards zero and num % den has the sign of num,
 * |num % den| < den; the tie test 2|r| >= den is written |r| >= den - |r|
 * so it cannot overflow, and q +- 1 cannot overflow (|q| = 2^31 - 1 or
 * 2^31 needs den = 1, where r = 0).
 */
INC_INLINE int32_t inc_div_round32(int32_t num, int32_t den)
{
    int32_t q;
    int32_t r;
    if (den <= 0) {
        return 0;
    }
    q = num / den;
    r = num % den;
    if (r >= 0) {
        if (r >= den - r) {
            q = q + 1;
        }
    } else {
        if (-r >= den + r) {
            q = q - 1;
        }
    }
    return q;
}

/* ======================================================================== */
/* Binary angles: BAM16 (uint16_t, 65536 = 360 deg) and                     */
/* BAM32 (uint32_t, 2^32 = 360 deg); 0 on the +x axis, counter-clockwise.   */
/* Wrap at 360 deg is their meaning: arithmetic on them is modulo 2^bits.   */
/* ======================================================================== */

/* inc_bam_diff under its BAM16 name: the wrapped difference a - b in
 * [-32768, 32767] (signed BAM16). */
INC_INLINE int16_t inc_bam16_diff(uint16_t a, uint16_t b)
{
    return inc_bam_diff(a, b);
}

/*
 * BAM16 plus a signed turn of any size: (a + d) mod 65536.
 * Format: BAM16 + signed BAM16 (in 32 bits) -> BAM16. Whole turns in d
 * vanish, as they should.
 */
INC_INLINE uint16_t inc_bam16_add(uint16_t a, int32_t d)
{
    return (uint16_t)((uint32_t)a + (uint32_t)d); /* mod 2^32, then mod 2^16 */
}

/*
 * BAM32 plus a signed turn: (a + d) mod 2^32.
 * Format: BAM32 + signed BAM32 -> BAM32.
 */
INC_INLINE uint32_t inc_bam32_add(uint32_t a, int32_t d)
{
    return a + (uint32_t)d; /* unsigned arithmetic wraps, defined */
}

/*
 * Wrapped difference of two BAM32 angles: the d in [-2^31, 2^31 - 1] with
 * d = a - b (mod 2^32), the shortest signed turn from b to a; exactly half a
 * turn gives -2^31. Format: BAM32 in, signed BAM32 out.
 * inc_bam32_add(b, inc_bam32_diff(a, b)) == a for all a, b.
 */
INC_INLINE int32_t inc_bam32_diff(uint32_t a, uint32_t b)
{
    return inc_wrap_s32(a - b);
}

/*
 * A BAM32 angle as a signed angle in [-180, 180) deg: the int32_t congruent
 * to a modulo 2^32 (a for a < 2^31, a - 2^32 otherwise). Signed BAM32.
 */
INC_INLINE int32_t inc_bam32_to_signed(uint32_t a)
{
    return inc_wrap_s32(a);
}

/*
 * A BAM16 angle as a signed angle in [-180, 180) deg: the int16_t congruent
 * to a modulo 2^16 (a for a < 32768, a - 65536 otherwise). Signed BAM16.
 */
INC_INLINE int16_t inc_bam16_to_signed(uint16_t a)
{
    if (a >= 32768u) {
        return (int16_t)((int32_t)a - (int32_t)65536);
    }
    return (int16_t)a;
}

/*
 * BAM32 -> BAM16 rounded to the nearest BAM16 step, ties up (counter-
 * clockwise): ((a + 2^15) >> 16) mod 2^16. Error <= 0.5 LSB16
 * (0.00275 deg); angles within half a step below 360 deg round to 0.
 */
INC_INLINE uint16_t inc_bam32_to_bam16(uint32_t a)
{
    return (uint16_t)((uint32_t)(a + (uint32_t)0x8000u) >> 16);
}

/*
 * BAM16 -> BAM32, exact: a * 2^16.
 */
INC_INLINE uint32_t inc_bam16_to_bam32(uint16_t a)
{
    return (uint32_t)a << 16;
}

#endif /* INC_FIXMATH_H */
