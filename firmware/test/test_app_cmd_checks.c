/* test_app_cmd_checks.c - k refuses a board that moved, a/b/f/g refuse less
 * than a full turn, the calibration in use and stored stays. Fed samples are made here; the thresholds are generated/inc_checks.h
 * and app_calcheck.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "app_calcheck.h"
#include "app_harness.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "ref_math.h"
#include "unity.h"

static double g_turns_per_batch; /* magnetometer turn rate, turns per 500 samples */
static int16_t g_gz_step; /* gyro z added from sample 250 on (a turn starting) */
static uint32_t g_imu_i0; /* first sample index of the current command */

static void mmc_gen(uint32_t i, drv_mmc5633_sample_t *s)
{
    const double th = 2.0 * TM_PI * g_turns_per_batch * (double)i / 500.0;
    s->raw[0] = (uint16_t)(32768 + 150 + tm_round(200.0 * tm_cos(th)));
    s->raw[1] = (uint16_t)(32768 - 80 + tm_round(200.0 * tm_sin(th)));
    s->raw[2] = (uint16_t)(32768 + 40);
}

static void bm_gen(uint32_t i, drv_bm1422_sample_t *s)
{
    const double th = 2.0 * TM_PI * g_turns_per_batch * (double)i / 500.0;
    s->raw[0] = (int16_t)(-300 + tm_round(450.0 * tm_cos(th)));
    s->raw[1] = (int16_t)(200 + tm_round(450.0 * tm_sin(th)));
    s->raw[2] = -1000;
}

/* at rest with a dither of +-3 counts; gyro z steps by g_gz_step halfway */
static void imu_gen(uint32_t i, drv_iim42652_sample_t *s)
{
    const int16_t d = (i % 2u == 0u) ? 3 : -3;
    s->accel_raw[0] = (int16_t)(10 + d);
    s->accel_raw[1] = (int16_t)(-20 - d);
    s->accel_raw[2] = (int16_t)(16384 + 76 + d);
    s->gyro_raw[0] = (int16_t)(5 + d);
    s->gyro_raw[1] = -7;
    s->gyro_raw[2] = (int16_t)(d + ((i - g_imu_i0 >= 250u) ? g_gz_step : 0));
    s->temp_raw = 0;
}

void setUp(void)
{
    harness_boot(true, false);
    fake_drv.mmc_gen = mmc_gen;
    fake_drv.bm_gen = bm_gen;
    fake_drv.imu_gen = imu_gen;
    g_turns_per_batch = 1.25;
    g_gz_step = 0;
    g_imu_i0 = 0u;
    harness_run(3u);
}

void tearDown(void) {}

/* The span the check should measure on the next 500 MMC samples, in double:
 * every 10th sample and the last, angles about the min/max centre, unwrapped. */
static double expected_span_deg(void)
{
    const uint32_t i0 = fake_drv.mmc_reads;
    double px[51];
    double py[51];
    double mnx = 1e9, mxx = -1e9, mny = 1e9, mxy = -1e9, acc = 0.0, lo = 0.0, hi = 0.0, prev = 0.0;
    uint32_t k;
    uint32_t n = 0u;
    for (k = 0u; k < 500u; k++) {
        drv_mmc5633_sample_t s;
        mmc_gen(i0 + k, &s);
        mnx = (s.raw[0] < mnx) ? s.raw[0] : mnx;
        mxx = (s.raw[0] > mxx) ? s.raw[0] : mxx;
        mny = (s.raw[1] < mny) ? s.raw[1] : mny;
        mxy = (s.raw[1] > mxy) ? s.raw[1] : mxy;
        if (k % 10u == 0u || k == 499u) {
            px[n] = s.raw[0];
            py[n] = s.raw[1];
            n++;
        }
    }
    for (k = 0u; k < n; k++) {
        const double a = tm_atan2(py[k] - (mxy + mny) / 2.0, px[k] - (mxx + mnx) / 2.0);
        if (k > 0u) {
            double d = a - prev;
            d = (d > TM_PI) ? d - 2.0 * TM_PI : ((d < -TM_PI) ? d + 2.0 * TM_PI : d);
            acc += d;
            lo = (acc < lo) ? acc : lo;
            hi = (acc > hi) ? acc : hi;
        }
        prev = a;
    }
    return (hi - lo) * 180.0 / TM_PI;
}

static const char *value_of(const char *out, const char *key)
{
    static char buf[64];
    TEST_ASSERT_TRUE_MESSAGE(harness_value(out, key, buf, sizeof buf), key);
    return buf;
}

static void test_k_at_rest_stores(void)
{
    const char *out = harness_command("k\n", 'k');
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_EQUAL_STRING("yes", value_of(out, "stored"));
    TEST_ASSERT_NULL(strstr(out, "ERR"));
}

static void test_k_refuses_when_the_gyro_moves_and_keeps_the_calibration(void)
{
    char before[64];
    const char *out = harness_command("k\n", 'k'); /* a good one first: stored */
    TEST_ASSERT_NOT_NULL(out);
    out = harness_command("s\n", 's');
    (void)snprintf(before, sizeof before, "%s", value_of(out, "generation"));
    /* the board starts to turn halfway: gyro z +600 counts (9 dps) */
    g_gz_step = 600;
    g_imu_i0 = fake_drv.imu_reads;
    out = harness_command("k\n", 'k');
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_NOT_NULL(strstr(out, "ERR k: board moved: gyro_z spread 606 counts > 19 "
                                     "(stillness limit); calibration kept\r\n"));
    TEST_ASSERT_NULL(strstr(out, "stored="));
    TEST_ASSERT_NOT_NULL(strstr(out, "END k\r\n"));
    out = harness_command("s\n", 's');
    TEST_ASSERT_EQUAL_STRING(before, value_of(out, "generation"));
    TEST_ASSERT_EQUAL_STRING("0.0000", value_of(out, "gyro_offset_apply.gz_offset_cnt")); /* the still one */
}

static void test_k_just_under_the_limit_stores(void)
{
    /* dither spread 6 on z plus a step: spread = 3 + step - (-3) */
    g_gz_step = (int16_t)(INC_CHECK_GYRO_SPREAD_MAX_CNT - 6u);
    g_imu_i0 = fake_drv.imu_reads;
    TEST_ASSERT_EQUAL_STRING("yes", value_of(harness_command("k\n", 'k'), "stored"));
    g_gz_step = (int16_t)(INC_CHECK_GYRO_SPREAD_MAX_CNT - 5u);
    g_imu_i0 = fake_drv.imu_reads;
    TEST_ASSERT_NOT_NULL(strstr(harness_command("k\n", 'k'), "ERR k: board moved: gyro_z"));
}

static void test_a_and_b_refuse_half_a_turn_and_keep_the_calibration(void)
{
    const char *out;
    char off_before[32];
    g_turns_per_batch = 0.5;
    out = harness_command("s\n", 's');
    (void)snprintf(off_before, sizeof off_before, "%s", value_of(out, "mmc_hard_iron_apply.mx_offset_cnt"));
    {
        /* half a turn, about the centre its own min/max give (off the true one) */
        const double want = expected_span_deg();
        out = harness_command("a\n", 'a');
        TEST_ASSERT_NOT_NULL(out);
        TEST_ASSERT_NOT_NULL(strstr(out, "ERR a: coverage "));
        H_NEAR(want, strtod(strstr(out, "ERR a: coverage ") + 16, NULL), 0.02);
        TEST_ASSERT_TRUE(want > 180.0 && want < 300.0);
    }
    TEST_ASSERT_NOT_NULL(strstr(out, " deg < 352.80 deg (one full turn); calibration kept\r\n"));
    TEST_ASSERT_NULL(strstr(out, "stored="));
    out = harness_command("b\n", 'b');
    TEST_ASSERT_NOT_NULL(strstr(out, "ERR b: coverage "));
    out = harness_command("s\n", 's');
    TEST_ASSERT_EQUAL_STRING(off_before, value_of(out, "mmc_hard_iron_apply.mx_offset_cnt"));
    TEST_ASSERT_EQUAL_STRING(off_before, value_of(out, "mmc_calibrate.offset_x_cnt"));
    TEST_ASSERT_EQUAL_STRING("1.0000", value_of(out, "mmc_calibrate.scale_x"));
}

static void test_a_and_f_store_a_full_turn(void)
{
    TEST_ASSERT_EQUAL_STRING("yes", value_of(harness_command("a\n", 'a'), "stored"));
    TEST_ASSERT_EQUAL_STRING("yes", value_of(harness_command("f\n", 'f'), "stored"));
    g_turns_per_batch = 0.9;
    TEST_ASSERT_NOT_NULL(strstr(harness_command("f\n", 'f'), "ERR f: coverage 3"));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_k_at_rest_stores);
    RUN_TEST(test_k_refuses_when_the_gyro_moves_and_keeps_the_calibration);
    RUN_TEST(test_k_just_under_the_limit_stores);
    RUN_TEST(test_a_and_b_refuse_half_a_turn_and_keep_the_calibration);
    RUN_TEST(test_a_and_f_store_a_full_turn);
    return UNITY_END();
}
