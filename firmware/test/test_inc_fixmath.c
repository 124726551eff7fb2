/*
 * test_inc_fixmath.c - pins down the semantics of inc_fixmath.h (rendered
 * into generated/ from templates/c/inc_fixmath.h.j2).
 *
 * Hand-derived vectors for the boundary cases, then sweeps comparing each
 * helper with a reference written in plain int64_t arithmetic, where
 * floor division and saturation can be stated directly.
 */
#include <stdint.h>

#include "inc_fixmath.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

/* ---- int64_t references ------------------------------------------------ */

/* floor(x / 2^n) without shifting a negative value. */
static int64_t ref_floor_div_pow2(int64_t x, unsigned n)
{
    const int64_t d = (int64_t)1 << n; /* n <= 62 */
    int64_t q = x / d;                 /* C99: truncates towards zero */
    if ((x % d) != 0 && x < 0) {
        q -= 1;
    }
    return q;
}

static int64_t ref_clamp(int64_t x, int64_t lo, int64_t hi)
{
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}

/* Values spread over the whole int32_t range, dense near 0 and the ends. */
static int32_t sweep_value(uint32_t i)
{
    /* i in [0, 4 * 4096): four bands of 4096 values */
    const uint32_t band = i / 4096u;
    const int64_t j = (int64_t)(i % 4096u);
    switch (band) {
    case 0u:
        return (int32_t)(j - 2048);                     /* around 0 */
    case 1u:
        return (int32_t)(INT32_MIN + j);                /* bottom end */
    case 2u:
        return (int32_t)(INT32_MAX - j);                /* top end */
    default:
        /* a coarse stride across the whole range */
        return (int32_t)((int64_t)INT32_MIN + j * 1048573 + 12345);
    }
}

#define SWEEP_COUNT (4u * 4096u)

/* ---- inc_asr32 --------------------------------------------------------- */

void test_asr32_rounds_negative_values_towards_minus_infinity(void)
{
    TEST_ASSERT_EQUAL_INT32(-1, inc_asr32(-1, 1));
    TEST_ASSERT_EQUAL_INT32(-2, inc_asr32(-3, 1));
    TEST_ASSERT_EQUAL_INT32(-1, inc_asr32(INT32_MIN, 31));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN / 2, inc_asr32(INT32_MIN, 1));
    TEST_ASSERT_EQUAL_INT32(1, inc_asr32(3, 1));
    TEST_ASSERT_EQUAL_INT32(0, inc_asr32(INT32_MAX, 31));
    TEST_ASSERT_EQUAL_INT32(-5, inc_asr32(-5, 0));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_asr32(INT32_MIN, 0));
}

void test_asr32_shift_counts_above_31_give_floor(void)
{
    TEST_ASSERT_EQUAL_INT32(-1, inc_asr32(-1, 32));
    TEST_ASSERT_EQUAL_INT32(-1, inc_asr32(INT32_MIN, 255));
    TEST_ASSERT_EQUAL_INT32(0, inc_asr32(INT32_MAX, 40));
    TEST_ASSERT_EQUAL_INT32(0, inc_asr32(0, 200));
}

void test_asr32_matches_int64_floor_for_every_shift_count(void)
{
    uint32_t i;
    unsigned n;
    int32_t x;
    for (n = 0u; n <= 40u; n++) {
        for (x = -70000; x <= 70000; x++) { /* every value around 0 */
            const int64_t want = ref_floor_div_pow2(x, n);
            if ((int64_t)inc_asr32(x, (uint8_t)n) != want) {
                TEST_ASSERT_EQUAL_INT32_MESSAGE((int32_t)want, inc_asr32(x, (uint8_t)n),
                                                "inc_asr32 differs from floor(x / 2^n)");
            }
        }
        for (i = 0u; i < SWEEP_COUNT; i++) {
            const int32_t x = sweep_value(i);
            const int64_t want = ref_floor_div_pow2(x, n);
            if ((int64_t)inc_asr32(x, (uint8_t)n) != want) {
                TEST_ASSERT_EQUAL_INT32_MESSAGE((int32_t)want, inc_asr32(x, (uint8_t)n),
                                                "inc_asr32 differs from floor(x / 2^n)");
            }
        }
    }
}

/* ---- inc_rshift_round32 ------------------------------------------------ */

void test_rshift_round32_rounds_half_up(void)
{
    TEST_ASSERT_EQUAL_INT32(2, inc_rshift_round32(3, 1));   /* 1.5 -> 2 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_rshift_round32(-3, 1)); /* -1.5 -> -1 */
    TEST_ASSERT_EQUAL_INT32(1, inc_rshift_round32(1, 1));   /* 0.5 -> 1 */
    TEST_ASSERT_EQUAL_INT32(0, inc_rshift_round32(-1, 1));  /* -0.5 -> 0 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_rshift_round32(-5, 2)); /* -1.25 -> -1 */
    TEST_ASSERT_EQUAL_INT32(-2, inc_rshift_round32(-7, 2)); /* -1.75 -> -2 */
    TEST_ASSERT_EQUAL_INT32(2, inc_rshift_round32(7, 2));   /* 1.75 -> 2 */
    TEST_ASSERT_EQUAL_INT32(-7, inc_rshift_round32(-7, 0));
}

void test_rshift_round32_is_exact_at_the_int32_ends(void)
{
    /* (2^31 - 1 + 1) / 2 = 2^30: the sum would overflow int32 */
    TEST_ASSERT_EQUAL_INT32(1073741824, inc_rshift_round32(INT32_MAX, 1));
    TEST_ASSERT_EQUAL_INT32(1, inc_rshift_round32(INT32_MAX, 31));
    TEST_ASSERT_EQUAL_INT32(-1073741824, inc_rshift_round32(INT32_MIN, 1));
    TEST_ASSERT_EQUAL_INT32(-1, inc_rshift_round32(INT32_MIN, 31));
    TEST_ASSERT_EQUAL_INT32(0, inc_rshift_round32(INT32_MIN, 32));
    TEST_ASSERT_EQUAL_INT32(0, inc_rshift_round32(INT32_MAX, 32));
    TEST_ASSERT_EQUAL_INT32(0, inc_rshift_round32(INT32_MIN, 255));
}

void test_rshift_round32_matches_int64_reference_for_every_shift_count(void)
{
    uint32_t i;
    unsigned n;
    for (n = 0u; n <= 40u; n++) {
        for (i = 0u; i < SWEEP_COUNT; i++) {
            const int32_t x = sweep_value(i);
            const int64_t half = (n == 0u) ? 0 : ((int64_t)1 << (n - 1u));
            const int64_t want = ref_floor_div_pow2((int64_t)x + half, n);
            if ((int64_t)inc_rshift_round32(x, (uint8_t)n) != want) {
                TEST_ASSERT_EQUAL_INT32_MESSAGE((int32_t)want, inc_rshift_round32(x, (uint8_t)n),
                                                "inc_rshift_round32 differs from the reference");
            }
        }
    }
}

/* ---- inc_sat16 --------------------------------------------------------- */

void test_sat16_clamps_at_the_int16_boundaries(void)
{
    TEST_ASSERT_EQUAL_INT16(32767, inc_sat16(32767));
    TEST_ASSERT_EQUAL_INT16(32767, inc_sat16(32768));
    TEST_ASSERT_EQUAL_INT16(32767, inc_sat16(INT32_MAX));
    TEST_ASSERT_EQUAL_INT16(32766, inc_sat16(32766));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_sat16(-32768));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_sat16(-32769));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_sat16(INT32_MIN));
    TEST_ASSERT_EQUAL_INT16(-32767, inc_sat16(-32767));
    TEST_ASSERT_EQUAL_INT16(0, inc_sat16(0));
}

void test_sat16_matches_clamp_over_a_sweep(void)
{
    int32_t x;
    uint32_t i;
    for (x = -70000; x <= 70000; x++) {
        if ((int64_t)inc_sat16(x) != ref_clamp(x, INT16_MIN, INT16_MAX)) {
            TEST_ASSERT_EQUAL_INT32((int32_t)ref_clamp(x, INT16_MIN, INT16_MAX), inc_sat16(x));
        }
    }
    for (i = 0u; i < SWEEP_COUNT; i++) {
        x = sweep_value(i);
        if ((int64_t)inc_sat16(x) != ref_clamp(x, INT16_MIN, INT16_MAX)) {
            TEST_ASSERT_EQUAL_INT32((int32_t)ref_clamp(x, INT16_MIN, INT16_MAX), inc_sat16(x));
        }
    }
}

/* ---- inc_sat32_add / inc_sat32_sub ------------------------------------- */

void test_sat32_add_saturates_instead_of_wrapping(void)
{
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_add(INT32_MAX, 1));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_add(INT32_MAX, INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_add(INT32_MAX - 1, 1));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_add(INT32_MIN, -1));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_add(INT32_MIN, INT32_MIN));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_add(INT32_MIN + 1, -1));
    TEST_ASSERT_EQUAL_INT32(-1, inc_sat32_add(INT32_MIN, INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(5, inc_sat32_add(2, 3));
}

void test_sat32_sub_saturates_instead_of_wrapping(void)
{
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_sub(INT32_MAX, -1));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_sub(0, INT32_MIN));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_sub(-1, INT32_MIN));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_sub(INT32_MIN, 1));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_sub(-2, INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN + 1, inc_sat32_sub(0, INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(-1, inc_sat32_sub(2, 3));
}

void test_sat32_add_and_sub_match_int64_clamp_over_a_sweep(void)
{
    uint32_t i;
    uint32_t k;
    for (i = 0u; i < SWEEP_COUNT; i += 7u) {
        for (k = 0u; k < SWEEP_COUNT; k += 61u) {
            const int32_t a = sweep_value(i);
            const int32_t b = sweep_value(k);
            const int64_t sum = ref_clamp((int64_t)a + b, INT32_MIN, INT32_MAX);
            const int64_t diff = ref_clamp((int64_t)a - b, INT32_MIN, INT32_MAX);
            if ((int64_t)inc_sat32_add(a, b) != sum) {
                TEST_ASSERT_EQUAL_INT32((int32_t)sum, inc_sat32_add(a, b));
            }
            if ((int64_t)inc_sat32_sub(a, b) != diff) {
                TEST_ASSERT_EQUAL_INT32((int32_t)diff, inc_sat32_sub(a, b));
            }
        }
    }
}

/* ---- inc_mul16x16 ------------------------------------------------------ */

void test_mul16x16_is_exact_at_the_extremes(void)
{
    TEST_ASSERT_EQUAL_INT32(1073741824, inc_mul16x16(-32768, -32768));
    TEST_ASSERT_EQUAL_INT32(-1073709056, inc_mul16x16(-32768, 32767));
    TEST_ASSERT_EQUAL_INT32(1073676289, inc_mul16x16(32767, 32767));
    TEST_ASSERT_EQUAL_INT32(-32768, inc_mul16x16(-32768, 1));
    TEST_ASSERT_EQUAL_INT32(32768, inc_mul16x16(-32768, -1));
    TEST_ASSERT_EQUAL_INT32(0, inc_mul16x16(0, -32768));
}

void test_mul16x16_matches_int64_product_over_a_grid(void)
{
    int32_t a;
    int32_t b;
    for (a = -32768; a <= 32767; a += 251) {
        for (b = -32768; b <= 32767; b += 127) {
            const int64_t want = (int64_t)a * b;
            const int32_t got = inc_mul16x16((int16_t)a, (int16_t)b);
            if ((int64_t)got != want) {
                TEST_ASSERT_EQUAL_INT32((int32_t)want, got);
            }
        }
    }
}

/* ---- inc_bam_diff / inc_bam_add ---------------------------------------- */

void test_bam_diff_wraps_across_zero_and_half_turn(void)
{
    TEST_ASSERT_EQUAL_INT16(2, inc_bam_diff(1, 65535));
    TEST_ASSERT_EQUAL_INT16(-2, inc_bam_diff(65535, 1));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_bam_diff(0, 32768));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_bam_diff(32768, 0));
    TEST_ASSERT_EQUAL_INT16(32767, inc_bam_diff(32767, 0));
    TEST_ASSERT_EQUAL_INT16(-32767, inc_bam_diff(0, 32767));
    TEST_ASSERT_EQUAL_INT16(0, inc_bam_diff(12345, 12345));
}

void test_bam_diff_matches_int64_reference_and_bam_add_inverts_it(void)
{
    uint32_t a;
    uint32_t b;
    for (a = 0u; a <= 65535u; a += 17u) {
        for (b = 0u; b <= 65535u; b += 257u) {
            int64_t want = ((int64_t)a - (int64_t)b) % 65536;
            int16_t got;
            if (want < 0) {
                want += 65536;
            }
            if (want >= 32768) {
                want -= 65536;
            }
            got = inc_bam_diff((uint16_t)a, (uint16_t)b);
            if ((int64_t)got != want) {
                TEST_ASSERT_EQUAL_INT32((int32_t)want, got);
            }
            if (inc_bam_add((uint16_t)b, got) != (uint16_t)a) {
                TEST_ASSERT_EQUAL_UINT16(a, inc_bam_add((uint16_t)b, got));
            }
        }
    }
}

void test_bam_add_wraps_at_360_deg(void)
{
    TEST_ASSERT_EQUAL_UINT16(1, inc_bam_add(65535, 2));
    TEST_ASSERT_EQUAL_UINT16(65534, inc_bam_add(0, -2));
    TEST_ASSERT_EQUAL_UINT16(32768, inc_bam_add(0, -32768));
    TEST_ASSERT_EQUAL_UINT16(65535, inc_bam_add(32768, 32767));
}

/* ---- inc_wrap_s32 / inc_lsl32 / inc_shift_round32 / inc_sat32_from64 --- */

void test_wrap_s32_reinterprets_the_32_bits(void)
{
    TEST_ASSERT_EQUAL_INT32(0, inc_wrap_s32(0u));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_wrap_s32(0x7FFFFFFFu));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_wrap_s32(0x80000000u));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN + 1, inc_wrap_s32(0x80000001u));
    TEST_ASSERT_EQUAL_INT32(-1, inc_wrap_s32(0xFFFFFFFFu));
    TEST_ASSERT_EQUAL_INT32(-65536, inc_wrap_s32(0xFFFF0000u));
}

void test_lsl32_multiplies_by_a_power_of_two(void)
{
    TEST_ASSERT_EQUAL_INT32(1, inc_lsl32(1, 0));
    TEST_ASSERT_EQUAL_INT32(1073741824, inc_lsl32(1, 30));
    TEST_ASSERT_EQUAL_INT32(-48, inc_lsl32(-3, 4));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_lsl32(-1, 31));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_lsl32(-32768, 16));
    TEST_ASSERT_EQUAL_INT32(0x7FFF0000, inc_lsl32(32767, 16));
    TEST_ASSERT_EQUAL_INT32(-65536, inc_lsl32(-1, 16));
    TEST_ASSERT_EQUAL_INT32(0, inc_lsl32(0, 31));
    TEST_ASSERT_EQUAL_INT32(0, inc_lsl32(0, 200));
    /* outside the precondition: defined, x * 2^n modulo 2^32 */
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_lsl32(1, 31));
    TEST_ASSERT_EQUAL_INT32(0, inc_lsl32(5, 32));
}

void test_shift_round32_right_for_positive_left_for_negative_counts(void)
{
    TEST_ASSERT_EQUAL_INT32(2, inc_shift_round32(3, 1));    /* 1.5 -> 2 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_shift_round32(-3, 1));  /* -1.5 -> -1 */
    TEST_ASSERT_EQUAL_INT32(1, inc_shift_round32(INT32_MAX, 31));
    TEST_ASSERT_EQUAL_INT32(0, inc_shift_round32(INT32_MIN, 127));
    TEST_ASSERT_EQUAL_INT32(-12, inc_shift_round32(-3, -2));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_shift_round32(-1, -31));
    TEST_ASSERT_EQUAL_INT32(0, inc_shift_round32(0, -128));
    TEST_ASSERT_EQUAL_INT32(-7, inc_shift_round32(-7, 0));
}

void test_sat32_from64_clamps_to_int32(void)
{
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_from64((int64_t)INT32_MAX + 1));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_from64(INT64_MAX));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_sat32_from64((int64_t)INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_from64((int64_t)INT32_MIN));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_from64((int64_t)INT32_MIN - 1));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_sat32_from64(INT64_MIN));
    TEST_ASSERT_EQUAL_INT32(-5, inc_sat32_from64(-5));
}

/* ---- inc_mul32x16_rshift_round / inc_mul32x32_rshift_round -------------- */

void test_mul32x16_rshift_round_hand_derived(void)
{
    /* INT32_MIN * INT16_MIN = 2^46 */
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_mul32x16_rshift_round(INT32_MIN, INT16_MIN, 15));
    TEST_ASSERT_EQUAL_INT32(1073741824, inc_mul32x16_rshift_round(INT32_MIN, INT16_MIN, 16));
    TEST_ASSERT_EQUAL_INT32(1, inc_mul32x16_rshift_round(INT32_MIN, INT16_MIN, 47)); /* 0.5 */
    TEST_ASSERT_EQUAL_INT32(0, inc_mul32x16_rshift_round(INT32_MIN, INT16_MIN, 48)); /* 0.25 */
    /* -2^31 * 32767 / 2^47 = -0.49998 -> 0 */
    TEST_ASSERT_EQUAL_INT32(0, inc_mul32x16_rshift_round(INT32_MIN, INT16_MAX, 47));
    /* (2^31 - 1)(2^15 - 1) / 2^15 = 2^31 - 2^16 - 1 + 2^-15 */
    TEST_ASSERT_EQUAL_INT32(2147418111, inc_mul32x16_rshift_round(INT32_MAX, INT16_MAX, 15));
    /* n = 0: the plain product, saturated */
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_mul32x16_rshift_round(INT32_MIN, 1, 0));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_mul32x16_rshift_round(INT32_MIN, -1, 0));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_mul32x16_rshift_round(65536, -32768, 0));
    TEST_ASSERT_EQUAL_INT32(2147418112, inc_mul32x16_rshift_round(65536, 32767, 0)); /* fits */
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_mul32x16_rshift_round(131072, 16384, 0)); /* 2^31 */
    TEST_ASSERT_EQUAL_INT32(-65535, inc_mul32x16_rshift_round(65535, -1, 0));
    /* rounding half up, and the carry of the low half into the high half */
    TEST_ASSERT_EQUAL_INT32(2, inc_mul32x16_rshift_round(3, 1, 1));     /* 1.5 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_mul32x16_rshift_round(-3, 1, 1));   /* -1.5 */
    TEST_ASSERT_EQUAL_INT32(0, inc_mul32x16_rshift_round(-1, 1, 1));    /* -0.5 */
    TEST_ASSERT_EQUAL_INT32(-4, inc_mul32x16_rshift_round(-5, 3, 2));   /* -3.75 */
    TEST_ASSERT_EQUAL_INT32(65536, inc_mul32x16_rshift_round(131071, 1, 1)); /* 65535.5 */
    TEST_ASSERT_EQUAL_INT32(1, inc_mul32x16_rshift_round(-1, -32768, 15));
    TEST_ASSERT_EQUAL_INT32(65536, inc_mul32x16_rshift_round(65536, 16384, 14));
    /* 100000 * 30000 / 2^16 = 45776.367 */
    TEST_ASSERT_EQUAL_INT32(45776, inc_mul32x16_rshift_round(100000, 30000, 16));
    /* -100000 * 30000 / 2^17 = -22888.18 */
    TEST_ASSERT_EQUAL_INT32(-22888, inc_mul32x16_rshift_round(-100000, 30000, 17));
}

void test_mul32x32_rshift_round_hand_derived(void)
{
    /* INT32_MIN * INT32_MIN = 2^62 */
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_mul32x32_rshift_round(INT32_MIN, INT32_MIN, 31));
    TEST_ASSERT_EQUAL_INT32(1073741824, inc_mul32x32_rshift_round(INT32_MIN, INT32_MIN, 32));
    TEST_ASSERT_EQUAL_INT32(1, inc_mul32x32_rshift_round(INT32_MIN, INT32_MIN, 62));
    TEST_ASSERT_EQUAL_INT32(1, inc_mul32x32_rshift_round(INT32_MIN, INT32_MIN, 63)); /* 0.5 */
    TEST_ASSERT_EQUAL_INT32(0, inc_mul32x32_rshift_round(INT32_MIN, INT32_MIN, 64));
    /* -(2^62 - 2^31) / 2^62 = -1 + 2^-31 -> -1 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_mul32x32_rshift_round(INT32_MIN, INT32_MAX, 62));
    /* -(2^62 - 2^31) / 2^31 = -2^31 + 1 */
    TEST_ASSERT_EQUAL_INT32(INT32_MIN + 1, inc_mul32x32_rshift_round(INT32_MIN, INT32_MAX, 31));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_mul32x32_rshift_round(INT32_MAX, INT32_MAX, 0));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_mul32x32_rshift_round(65536, 65536, 1)); /* 2^31 */
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_mul32x32_rshift_round(-65536, 65536, 1));
    TEST_ASSERT_EQUAL_INT32(-1, inc_mul32x32_rshift_round(-3, 1, 1));  /* -1.5 */
    TEST_ASSERT_EQUAL_INT32(2, inc_mul32x32_rshift_round(3, 1, 1));    /* 1.5 */
    TEST_ASSERT_EQUAL_INT32(-6, inc_mul32x32_rshift_round(-3, 2, 0));
}

/* clamp(floor((a * b + 2^(n-1)) / 2^n)), |a * b| <= 2^62, n <= 62 */
static int32_t ref_mul_rshift_round(int64_t p, unsigned n)
{
    const int64_t half = (n == 0u) ? 0 : ((int64_t)1 << (n - 1u));
    return (int32_t)ref_clamp(ref_floor_div_pow2(p + half, n), INT32_MIN, INT32_MAX);
}

void test_mul32x16_rshift_round_matches_int64_reference(void)
{
    static const int16_t bs[] = {INT16_MIN, -32767, -12345, -2, -1, 0, 1, 2, 3,
                                 255, 256, 12345, 32766, INT16_MAX};
    uint32_t i;
    unsigned k;
    unsigned n;
    for (n = 0u; n <= 47u; n++) {
        for (k = 0u; k < sizeof bs / sizeof bs[0]; k++) {
            for (i = 0u; i < SWEEP_COUNT; i += 3u) {
                const int32_t a = sweep_value(i);
                const int32_t want = ref_mul_rshift_round((int64_t)a * bs[k], n);
                const int32_t got = inc_mul32x16_rshift_round(a, bs[k], (uint8_t)n);
                if (got != want) {
                    TEST_ASSERT_EQUAL_INT32_MESSAGE(want, got, "inc_mul32x16_rshift_round");
                }
            }
        }
    }
}

void test_mul32x32_rshift_round_matches_int64_reference(void)
{
    uint32_t i;
    uint32_t k;
    unsigned n;
    for (n = 0u; n <= 62u; n++) {
        for (i = 0u; i < SWEEP_COUNT; i += 61u) {
            for (k = 0u; k < SWEEP_COUNT; k += 127u) {
                const int32_t a = sweep_value(i);
                const int32_t b = sweep_value(k);
                const int32_t want = ref_mul_rshift_round((int64_t)a * b, n);
                const int32_t got = inc_mul32x32_rshift_round(a, b, (uint8_t)n);
                if (got != want) {
                    TEST_ASSERT_EQUAL_INT32_MESSAGE(want, got, "inc_mul32x32_rshift_round");
                }
            }
        }
    }
}

/* ---- inc_div_round32 --------------------------------------------------- */

void test_div_round32_rounds_ties_away_from_zero(void)
{
    TEST_ASSERT_EQUAL_INT32(4, inc_div_round32(7, 2));
    TEST_ASSERT_EQUAL_INT32(-4, inc_div_round32(-7, 2));
    TEST_ASSERT_EQUAL_INT32(2, inc_div_round32(5, 3));   /* 1.67 */
    TEST_ASSERT_EQUAL_INT32(-2, inc_div_round32(-5, 3));
    TEST_ASSERT_EQUAL_INT32(1, inc_div_round32(4, 3));   /* 1.33 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_div_round32(-4, 3));
    TEST_ASSERT_EQUAL_INT32(0, inc_div_round32(-1, 3));
    TEST_ASSERT_EQUAL_INT32(0, inc_div_round32(0, 7));
}

void test_div_round32_is_exact_at_the_int32_ends(void)
{
    TEST_ASSERT_EQUAL_INT32(1073741824, inc_div_round32(INT32_MAX, 2)); /* 2^30 - 0.5 */
    TEST_ASSERT_EQUAL_INT32(-1073741824, inc_div_round32(INT32_MIN, 2));
    TEST_ASSERT_EQUAL_INT32(-1, inc_div_round32(INT32_MIN, INT32_MAX)); /* -1.0000000005 */
    TEST_ASSERT_EQUAL_INT32(1, inc_div_round32(INT32_MAX, INT32_MAX));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_div_round32(INT32_MIN, 1));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_div_round32(INT32_MAX, 1));
    TEST_ASSERT_EQUAL_INT32(1, inc_div_round32(1073741824, INT32_MAX));  /* 0.5000000002 */
    TEST_ASSERT_EQUAL_INT32(0, inc_div_round32(1073741823, INT32_MAX));  /* 0.4999999998 */
    TEST_ASSERT_EQUAL_INT32(-1, inc_div_round32(-1073741824, INT32_MAX));
    /* outside the precondition (den <= 0): defined, 0 */
    TEST_ASSERT_EQUAL_INT32(0, inc_div_round32(5, 0));
    TEST_ASSERT_EQUAL_INT32(0, inc_div_round32(INT32_MIN, -1));
}

void test_div_round32_matches_int64_reference(void)
{
    uint32_t i;
    uint32_t k;
    for (i = 0u; i < SWEEP_COUNT; i += 7u) {
        for (k = 0u; k < SWEEP_COUNT; k += 53u) {
            const int32_t num = sweep_value(i);
            const int32_t den = sweep_value(k);
            if (den > 0) {
                /* nearest, ties away: sign(num) * floor((2|num| + den) / (2 den)) */
                const int64_t m = (num < 0) ? -(int64_t)num : (int64_t)num;
                const int64_t q = (2 * m + den) / (2 * (int64_t)den);
                const int32_t want = (int32_t)((num < 0) ? -q : q);
                if (inc_div_round32(num, den) != want) {
                    TEST_ASSERT_EQUAL_INT32(want, inc_div_round32(num, den));
                }
            }
        }
    }
}

/* ---- BAM16 / BAM32 ------------------------------------------------------- */

void test_bam16_add_and_diff(void)
{
    TEST_ASSERT_EQUAL_UINT16(0, inc_bam16_add(65535, 65537));      /* a turn and 2 LSB */
    TEST_ASSERT_EQUAL_UINT16(65535, inc_bam16_add(0, -1));
    TEST_ASSERT_EQUAL_UINT16(100, inc_bam16_add(100, -3 * 65536)); /* whole turns vanish */
    TEST_ASSERT_EQUAL_UINT16(0, inc_bam16_add(0, INT32_MIN)); /* -2^31: 32768 turns */
    TEST_ASSERT_EQUAL_UINT16(32768, inc_bam16_add(0, INT32_MIN + 32768));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_bam16_diff(32768, 0));
    TEST_ASSERT_EQUAL_INT16(2, inc_bam16_diff(1, 65535));
}

void test_bam32_add_and_diff_wrap(void)
{
    TEST_ASSERT_EQUAL_UINT32(0u, inc_bam32_add(0xFFFFFFFFu, 1));
    TEST_ASSERT_EQUAL_UINT32(0x80000000u, inc_bam32_add(0u, INT32_MIN));
    TEST_ASSERT_EQUAL_UINT32(0xFFFFFFFFu, inc_bam32_add(5u, -6));
    TEST_ASSERT_EQUAL_UINT32(0x7FFFFFFFu, inc_bam32_add(0xFFFFFFFFu, INT32_MIN));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_bam32_diff(0u, 0x80000000u));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_bam32_diff(0x80000000u, 0u));
    TEST_ASSERT_EQUAL_INT32(2, inc_bam32_diff(1u, 0xFFFFFFFFu));
    TEST_ASSERT_EQUAL_INT32(-2, inc_bam32_diff(0xFFFFFFFFu, 1u));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_bam32_diff(0x7FFFFFFFu, 0u));
    TEST_ASSERT_EQUAL_INT32(INT32_MIN + 1, inc_bam32_diff(0u, 0x7FFFFFFFu));
}

void test_bam32_diff_is_inverted_by_bam32_add(void)
{
    uint32_t i;
    uint32_t k;
    for (i = 0u; i < SWEEP_COUNT; i += 13u) {
        for (k = 0u; k < SWEEP_COUNT; k += 131u) {
            const uint32_t a = (uint32_t)sweep_value(i);
            const uint32_t b = (uint32_t)sweep_value(k) * 2654435761u;
            if (inc_bam32_add(b, inc_bam32_diff(a, b)) != a) {
                TEST_ASSERT_EQUAL_UINT32(a, inc_bam32_add(b, inc_bam32_diff(a, b)));
            }
        }
    }
}

void test_bam_to_signed_reinterprets(void)
{
    TEST_ASSERT_EQUAL_INT32(INT32_MIN, inc_bam32_to_signed(0x80000000u));
    TEST_ASSERT_EQUAL_INT32(-1, inc_bam32_to_signed(0xFFFFFFFFu));
    TEST_ASSERT_EQUAL_INT32(INT32_MAX, inc_bam32_to_signed(0x7FFFFFFFu));
    TEST_ASSERT_EQUAL_INT16(-32768, inc_bam16_to_signed(0x8000u));
    TEST_ASSERT_EQUAL_INT16(-1, inc_bam16_to_signed(0xFFFFu));
    TEST_ASSERT_EQUAL_INT16(32767, inc_bam16_to_signed(0x7FFFu));
    TEST_ASSERT_EQUAL_INT16(0, inc_bam16_to_signed(0u));
}

void test_bam32_to_bam16_rounds_to_nearest_and_wraps(void)
{
    TEST_ASSERT_EQUAL_UINT16(0u, inc_bam32_to_bam16(0x00007FFFu));
    TEST_ASSERT_EQUAL_UINT16(1u, inc_bam32_to_bam16(0x00008000u)); /* tie: up */
    TEST_ASSERT_EQUAL_UINT16(0x1234u, inc_bam32_to_bam16(0x12345678u));
    TEST_ASSERT_EQUAL_UINT16(0x1235u, inc_bam32_to_bam16(0x1234C000u));
    TEST_ASSERT_EQUAL_UINT16(0xFFFFu, inc_bam32_to_bam16(0xFFFF7FFFu));
    TEST_ASSERT_EQUAL_UINT16(0u, inc_bam32_to_bam16(0xFFFF8000u)); /* 360 deg = 0 */
    TEST_ASSERT_EQUAL_UINT16(0u, inc_bam32_to_bam16(0xFFFFFFFFu));
    TEST_ASSERT_EQUAL_UINT32(0xFFFF0000u, inc_bam16_to_bam32(0xFFFFu));
    TEST_ASSERT_EQUAL_UINT32(0x00010000u, inc_bam16_to_bam32(1u));
    TEST_ASSERT_EQUAL_UINT16(0xABCDu, inc_bam32_to_bam16(inc_bam16_to_bam32(0xABCDu)));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_asr32_rounds_negative_values_towards_minus_infinity);
    RUN_TEST(test_asr32_shift_counts_above_31_give_floor);
    RUN_TEST(test_asr32_matches_int64_floor_for_every_shift_count);
    RUN_TEST(test_rshift_round32_rounds_half_up);
    RUN_TEST(test_rshift_round32_is_exact_at_the_int32_ends);
    RUN_TEST(test_rshift_round32_matches_int64_reference_for_every_shift_count);
    RUN_TEST(test_sat16_clamps_at_the_int16_boundaries);
    RUN_TEST(test_sat16_matches_clamp_over_a_sweep);
    RUN_TEST(test_sat32_add_saturates_instead_of_wrapping);
    RUN_TEST(test_sat32_sub_saturates_instead_of_wrapping);
    RUN_TEST(test_sat32_add_and_sub_match_int64_clamp_over_a_sweep);
    RUN_TEST(test_mul16x16_is_exact_at_the_extremes);
    RUN_TEST(test_mul16x16_matches_int64_product_over_a_grid);
    RUN_TEST(test_bam_diff_wraps_across_zero_and_half_turn);
    RUN_TEST(test_bam_diff_matches_int64_reference_and_bam_add_inverts_it);
    RUN_TEST(test_bam_add_wraps_at_360_deg);
    RUN_TEST(test_wrap_s32_reinterprets_the_32_bits);
    RUN_TEST(test_lsl32_multiplies_by_a_power_of_two);
    RUN_TEST(test_shift_round32_right_for_positive_left_for_negative_counts);
    RUN_TEST(test_sat32_from64_clamps_to_int32);
    RUN_TEST(test_mul32x16_rshift_round_hand_derived);
    RUN_TEST(test_mul32x32_rshift_round_hand_derived);
    RUN_TEST(test_mul32x16_rshift_round_matches_int64_reference);
    RUN_TEST(test_mul32x32_rshift_round_matches_int64_reference);
    RUN_TEST(test_div_round32_rounds_ties_away_from_zero);
    RUN_TEST(test_div_round32_is_exact_at_the_int32_ends);
    RUN_TEST(test_div_round32_matches_int64_reference);
    RUN_TEST(test_bam16_add_and_diff);
    RUN_TEST(test_bam32_add_and_diff_wrap);
    RUN_TEST(test_bam32_diff_is_inverted_by_bam32_add);
    RUN_TEST(test_bam_to_signed_reinterprets);
    RUN_TEST(test_bam32_to_bam16_rounds_to_nearest_and_wraps);
    return UNITY_END();
}
