/*
 * inc_fixmath.h - the fixed-point helpers shared by the generated code.
 *
 * These are the "small set of inline helpers with defined semantics" of
 * ARCHITECTURE.md, "Fixed-point rules": every right shift of a possibly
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
 *   - No floating point, no division.
 *
 * Shift counts are uint8_t; every count 0..255 is accepted and gives the
 * stated mathematical result.
 */
#ifndef INC_FIXMATH_H
#define INC_FIXMATH_H

#include <stdint.h>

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
static inline int32_t inc_asr32(int32_t x, uint8_t n)
{
    const uint8_t k = (n > 31u) ? (uint8_t)31u : n;
    if (x >= 0) {
        return x >> k;
    }
    return (int32_t)(-1 - ((-1 - x) >> k));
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
 * Write x = q * 2^n + r with q = floor(x / 2^n), 0 <= r < 2^n: the result is
 * q + 1 exactly when r >= 2^(n-1), i.e. when bit n-1 of x is set.
 */
static inline int32_t inc_rshift_round32(int32_t x, uint8_t n)
{
    if (n == 0u) {
        return x;
    }
    if (n > 32u) {
        return 0;
    }
    {
        /* signed -> unsigned conversion is defined (modulo 2^32) */
        const uint32_t half_bit = ((uint32_t)x >> (uint8_t)(n - 1u)) & 1u;
        const int32_t q = inc_asr32(x, n);  /* n = 32: q is 0 or -1 */
        return (int32_t)(q + (int32_t)half_bit);
    }
}

/*
 * Saturate a 32-bit value to int16_t: x clamped to [-32768, 32767].
 * Format: unchanged (same fraction bits). Rounding: none.
 */
static inline int16_t inc_sat16(int32_t x)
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
static inline int32_t inc_sat32_add(int32_t a, int32_t b)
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
static inline int32_t inc_sat32_sub(int32_t a, int32_t b)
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
static inline int32_t inc_mul16x16(int16_t a, int16_t b)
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
static inline int16_t inc_bam_diff(uint16_t a, uint16_t b)
{
    const uint16_t d = (uint16_t)((uint32_t)a - (uint32_t)b);  /* mod 2^16 */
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
static inline uint16_t inc_bam_add(uint16_t a, int16_t d)
{
    /* int -> unsigned conversion is defined (modulo 2^32) */
    return (uint16_t)((uint32_t)a + (uint32_t)(int32_t)d);
}

#endif /* INC_FIXMATH_H */
