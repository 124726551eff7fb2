/* test_app_calcheck.c - stillness and coverage of a calibration batch. */
#include <string.h>

#include "app_calcheck.h"
#include "ref_math.h"
#include "unity.h"

void setUp(void) {}
void tearDown(void) {}

#define PI_D TM_PI

/* x, y of a circle of radius r about (cx, cy) at angle a (rad), rounded */
static int32_t circ(double c, double r, double a, int use_sin)
{
    const double v = c + r * (use_sin ? tm_sin(a) : tm_cos(a));
    return tm_round(v);
}

/* 500 samples through `turns` of a circle starting at a0, centre and radius
 * in counts; returns the span the check measures, in degrees */
static double span_deg(double turns, double a0, double cx, double cy, double r, double rx)
{
    app_turn_t t;
    uint16_t k;
    app_turn_init(&t);
    for (k = 0u; k < 500u; k++) {
        const double a = a0 + 2.0 * PI_D * turns * (double)k / 499.0;
        const int32_t x = circ(cx, r * rx, a, 0);
        const int32_t y = circ(cy, r, a, 1);
        app_turn_add(&t, x, y);
    }
    return (double)app_turn_span_bam16(&t) * 360.0 / 65536.0;
}

static void test_more_than_a_turn_is_covered(void)
{
    /* 1.25 turns over 500 samples (first to last sample): the points span
     * all of it, to the atan2 and rounding errors (0.5 deg) */
    const double s = span_deg(1.25, 0.3, 32768.0, 32000.0, 208.0, 1.0);
    TEST_ASSERT_TRUE(s > 450.0 - 0.5 && s <= 450.0 + 0.5);
    {
        app_turn_t none;
        app_turn_init(&none);
        TEST_ASSERT_EQUAL_UINT32(0u, app_calcheck_turn(&none).measured);
    }
}

static void test_half_a_turn_is_about_180_deg_whatever_the_offset(void)
{
    /* the centre the batch's min/max give is off for half a circle, so the
     * angles about it are not the true ones; the span stays well under a turn */
    double s = span_deg(0.5, 1.0, 33000.0, 32100.0, 208.0, 1.0);
    TEST_ASSERT_TRUE(s > 150.0 && s < 260.0);
    s = span_deg(0.5, 0.0, -1200.0, 800.0, 480.0, 1.06); /* BM-like: signed, soft iron */
    TEST_ASSERT_TRUE(s > 150.0 && s < 260.0);
}

static void test_one_turn_passes_and_less_does_not_on_an_ellipse(void)
{
    /* one turn per batch at 500 samples: sample 499 is one step (0.72 deg)
     * short of the start */
    double s = span_deg(499.0 / 500.0, 2.0, 30000.0, 34000.0, 300.0, 0.8); /* ellipse 0.8 : 1 */
    TEST_ASSERT_TRUE(s > 359.0 && s < 360.0);
    TEST_ASSERT_TRUE(s * 65536.0 / 360.0 >= (double)APP_CALCHECK_TURN_MIN_BAM16);
    s = span_deg(0.97, 2.0, 30000.0, 34000.0, 300.0, 0.8);
    TEST_ASSERT_TRUE(s * 65536.0 / 360.0 < (double)APP_CALCHECK_TURN_MIN_BAM16);
}

static void test_the_verdict_refuses_under_one_turn_and_names_it(void)
{
    app_turn_t t;
    app_calcheck_t r;
    app_line_t l;
    uint16_t k;
    app_turn_init(&t);
    /* a quarter turn about (0, 0): the points at angles 0..90 deg */
    for (k = 0u; k < 500u; k++) {
        const double a = 0.5 * PI_D * (double)k / 499.0;
        app_turn_add(&t, circ(0.0, 1000.0, a, 0), circ(0.0, 1000.0, a, 1));
    }
    r = app_calcheck_turn(&t);
    TEST_ASSERT_FALSE(r.ok);
    /* the arc from (1000, 0) to (0, 1000) about its own box centre (500, 500):
     * from -45 to 135 deg, half a turn, to the atan2 bound */
    TEST_ASSERT_INT_WITHIN(3, 32768, (int32_t)r.measured);
    app_calcheck_line(&l, 'a', &r);
    TEST_ASSERT_EQUAL_STRING("ERR a: coverage 180.00 deg < 352.80 deg (one full turn); "
                             "calibration kept", l.text);
}

static void test_spread_is_max_minus_min_of_the_worst_axis(void)
{
    app_spread3_t s;
    uint8_t axis = 9u;
    const int16_t a[3] = {-32768, 5, 100};
    const int16_t b[3] = {32767, 7, 90};
    app_spread3_init(&s);
    TEST_ASSERT_EQUAL_UINT32(0u, app_spread3_worst(&s, &axis));
    app_spread3_add(&s, a);
    TEST_ASSERT_EQUAL_UINT32(0u, app_spread3_worst(&s, &axis));
    app_spread3_add(&s, b);
    TEST_ASSERT_EQUAL_UINT32(65535u, app_spread3_worst(&s, &axis)); /* no overflow */
    TEST_ASSERT_EQUAL_UINT8(0u, axis);
}

static void spread_of(app_spread3_t *s, int16_t base, int16_t span, uint8_t axis)
{
    int16_t v[3];
    uint8_t i;
    app_spread3_init(s);
    for (i = 0u; i < 3u; i++) {
        v[i] = base;
    }
    app_spread3_add(s, v);
    v[axis] = (int16_t)(base + span);
    app_spread3_add(s, v);
}

static void test_stillness_limits_are_inclusive_and_name_the_axis(void)
{
    app_spread3_t acc;
    app_spread3_t gyr;
    app_calcheck_t r;
    app_line_t l;
    spread_of(&acc, 16384, (int16_t)INC_CHECK_ACCEL_SPREAD_MAX_CNT, 2u);
    spread_of(&gyr, -20, (int16_t)INC_CHECK_GYRO_SPREAD_MAX_CNT, 1u);
    TEST_ASSERT_TRUE(app_calcheck_still(&acc, &gyr).ok);
    spread_of(&gyr, -20, (int16_t)(INC_CHECK_GYRO_SPREAD_MAX_CNT + 1u), 2u);
    r = app_calcheck_still(&acc, &gyr);
    TEST_ASSERT_FALSE(r.ok);
    TEST_ASSERT_TRUE(r.gyro);
    TEST_ASSERT_EQUAL_UINT8(2u, r.axis);
    app_calcheck_line(&l, 'k', &r);
    TEST_ASSERT_NOT_NULL(strstr(l.text, "ERR k: board moved: gyro_z spread "));
    TEST_ASSERT_NOT_NULL(strstr(l.text, "(stillness limit); calibration kept"));
    spread_of(&gyr, 0, 1, 0u);
    spread_of(&acc, 100, (int16_t)(INC_CHECK_ACCEL_SPREAD_MAX_CNT + 1u), 0u);
    r = app_calcheck_still(&acc, &gyr);
    TEST_ASSERT_FALSE(r.ok);
    TEST_ASSERT_FALSE(r.gyro);
    app_calcheck_line(&l, 'k', &r);
    TEST_ASSERT_NOT_NULL(strstr(l.text, "accel_x spread "));
}

static void test_the_batch_check_follows_the_letter_and_the_raw_sample(void)
{
    app_calcheck_batch_t b;
    inc_raw_t raw;
    uint16_t k;
    (void)memset(&raw, 0, sizeof raw);
    /* k: the gyro z of the raw sample moves by 100 counts: refused */
    app_calcheck_begin(&b, 'k');
    for (k = 0u; k < 10u; k++) {
        raw.gyro_z = (int16_t)(k * 10u);
        raw.mmc_x = (uint16_t)(k * 1000u); /* not looked at by k */
        app_calcheck_raw(&b, &raw);
    }
    TEST_ASSERT_FALSE(app_calcheck_verdict(&b).ok);
    TEST_ASSERT_EQUAL_UINT32(90u, app_calcheck_verdict(&b).measured);
    /* a: the MMC x, y of the raw sample through 1.25 turns: ok; the BM not looked at */
    app_calcheck_begin(&b, 'a');
    for (k = 0u; k < 500u; k++) {
        const double a = 2.5 * TM_PI * (double)k / 499.0;
        raw.mmc_x = (uint16_t)(32768 + tm_round(200.0 * tm_cos(a)));
        raw.mmc_y = (uint16_t)(30000 + tm_round(200.0 * tm_sin(a)));
        raw.bm_x = 5;
        app_calcheck_raw(&b, &raw);
    }
    TEST_ASSERT_TRUE(app_calcheck_verdict(&b).ok);
    /* f on the same samples looks at the BM, which stood still: refused */
    app_calcheck_begin(&b, 'f');
    for (k = 0u; k < 500u; k++) {
        app_calcheck_raw(&b, &raw);
    }
    TEST_ASSERT_FALSE(app_calcheck_verdict(&b).ok);
    /* l: no check */
    app_calcheck_begin(&b, 'l');
    app_calcheck_raw(&b, &raw);
    TEST_ASSERT_TRUE(app_calcheck_verdict(&b).ok);
}

static void test_thresholds_follow_the_noise_model(void)
{
    /* generated/inc_checks.h: 10 sigma + 1 count, sigma = density * sqrt(50 Hz) * LSB:
     * accel 70e-6 * 7.071 * 16384 = 8.11 -> 83; gyro 0.0038 * 7.071 * 65.5 = 1.76 -> 19 */
    TEST_ASSERT_EQUAL_UINT32(83u, INC_CHECK_ACCEL_SPREAD_MAX_CNT);
    TEST_ASSERT_EQUAL_UINT32(19u, INC_CHECK_GYRO_SPREAD_MAX_CNT);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_more_than_a_turn_is_covered);
    RUN_TEST(test_half_a_turn_is_about_180_deg_whatever_the_offset);
    RUN_TEST(test_one_turn_passes_and_less_does_not_on_an_ellipse);
    RUN_TEST(test_the_verdict_refuses_under_one_turn_and_names_it);
    RUN_TEST(test_spread_is_max_minus_min_of_the_worst_axis);
    RUN_TEST(test_stillness_limits_are_inclusive_and_name_the_axis);
    RUN_TEST(test_the_batch_check_follows_the_letter_and_the_raw_sample);
    RUN_TEST(test_thresholds_follow_the_noise_model);
    return UNITY_END();
}
