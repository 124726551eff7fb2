/* test_app_commands.c - the numbers the commands print, against expectations
 * worked out here from the fed samples (hard iron = (max + min) / 2 by hand,
 * soft-iron scales (1.19)..(1.21) in double, means at rest, atan2 for the
 * azimuth and the tilt), the stored calibration surviving a power cycle, the
 * log read-out and erase. */
#include <stdio.h>
#include <string.h>

#include "app.h"
#include "app_calstore.h"
#include "app_harness.h"
#include "app_crc16.h"
#include "app_log.h"
#include "app_params.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "ref_math.h"
#include "unity.h"

#define PI TM_PI
#define TURN 500u

/* --- fed samples ----------------------------------------------------------------- */

/* MMC: one turn per 500 samples, hard iron (+150, -80, +40), ellipse 200 x 120 */
static void mmc_turn(uint32_t i, drv_mmc5633_sample_t *s)
{
    const double th = 2.0 * PI * (double)(i % TURN) / (double)TURN;
    s->raw[0] = (uint16_t)(32768 + 150 + (int32_t)tm_round(200.0 * tm_cos(th)));
    s->raw[1] = (uint16_t)(32768 - 80 + (int32_t)tm_round(120.0 * tm_sin(th)));
    s->raw[2] = (uint16_t)(32768 + 40 + (int32_t)(i % 3u));
}

/* BM: hard iron (-300, +200, -1000), ellipse 450 x 400 */
static void bm_turn(uint32_t i, drv_bm1422_sample_t *s)
{
    const double th = 2.0 * PI * (double)(i % TURN) / (double)TURN;
    s->raw[0] = (int16_t)(-300 + (int32_t)tm_round(450.0 * tm_cos(th)));
    s->raw[1] = (int16_t)(200 + (int32_t)tm_round(400.0 * tm_sin(th)));
    s->raw[2] = (int16_t)(-1000 + (int32_t)(i % 5u));
}

/* IMU at rest: accel offsets (10, -20, 76 over 1 g), gyro (5, -7, 0), +-3 dither */
static int16_t g_gz_extra; /* added to gyro z after the rest phase */
static int16_t g_acc[3] = {10, -20, 16384 + 76};
static void imu_rest(uint32_t i, drv_iim42652_sample_t *s)
{
    const int16_t d = (i % 2u == 0u) ? 3 : -3;
    s->accel_raw[0] = (int16_t)(g_acc[0] + d);
    s->accel_raw[1] = (int16_t)(g_acc[1] - d);
    s->accel_raw[2] = (int16_t)(g_acc[2] + d);
    s->gyro_raw[0] = (int16_t)(5 + d);
    s->gyro_raw[1] = -7;
    s->gyro_raw[2] = (int16_t)(2 * d + g_gz_extra);
    s->temp_raw = 0;
}

typedef struct {
    int32_t min[3];
    int32_t max[3];
} span_t;

/* raw x, y, z of the fed sample i */
typedef void (*raw_gen_t)(uint32_t i, int32_t v[3]);

static void mmc_raw(uint32_t i, int32_t v[3])
{
    drv_mmc5633_sample_t s;
    mmc_turn(i, &s);
    v[0] = s.raw[0];
    v[1] = s.raw[1];
    v[2] = s.raw[2];
}

static void bm_raw(uint32_t i, int32_t v[3])
{
    drv_bm1422_sample_t s;
    bm_turn(i, &s);
    v[0] = s.raw[0];
    v[1] = s.raw[1];
    v[2] = s.raw[2];
}

/* per-axis min and max of one fed turn */
static span_t span_of(raw_gen_t gen)
{
    span_t sp;
    uint32_t i;
    uint8_t a;
    for (i = 0u; i < TURN; i++) {
        int32_t v[3];
        gen(i, v);
        for (a = 0u; a < 3u; a++) {
            if (i == 0u || v[a] < sp.min[a])
                sp.min[a] = v[a];
            if (i == 0u || v[a] > sp.max[a])
                sp.max[a] = v[a];
        }
    }
    return sp;
}

/* "(max + min) / 2" printed with `dec` decimals, by hand */
static void half_sum(int32_t mx, int32_t mn, uint8_t dec, char *buf, size_t size)
{
    const int32_t sum = mx + mn;
    const int32_t mag = (sum < 0) ? -sum : sum;
    const char *frac = (mag % 2 != 0) ? "5000" : "0000";
    (void)snprintf(buf, size, "%s%ld.%.*s", (sum < 0) ? "-" : "", (long)(mag / 2), (int)dec, frac);
}

/* decimals the firmware prints a parameter with: its fraction bits, at most 4 */
static uint8_t param_decimals(const char *key)
{
    const int16_t k = app_param_find(key, (uint8_t)strlen(key));
    TEST_ASSERT_TRUE_MESSAGE(k >= 0, key);
    return (uint8_t)(INC_PARAMS[k].frac < 4u ? INC_PARAMS[k].frac : 4u);
}

/* Is the parameter group (instance) on the design's path? */
static bool in_use(const char *group)
{
    uint8_t g;
    for (g = 0u; g < INC_PARAM_GROUP_COUNT; g++) {
        if (strcmp(INC_PARAM_GROUPS[g].name, group) == 0) {
            return INC_PARAM_GROUPS[g].in_use != 0u;
        }
    }
    TEST_FAIL_MESSAGE(group);
    return false;
}

/* `w` with "key=value" lines (values in their units, converted to the raw
 * integer of the parameter's format here) and their CRC; the output. */
static const char *write_params(const char *const *keys, const double *values, uint8_t n)
{
    static char text[2048];
    size_t len = 0u;
    uint16_t crc = APP_CRC16_INIT;
    uint8_t i;
    len += (size_t)snprintf(text + len, sizeof text - len, "w\n");
    for (i = 0u; i < n; i++) {
        const int16_t k = app_param_find(keys[i], (uint8_t)strlen(keys[i]));
        char line[64];
        int w;
        TEST_ASSERT_TRUE_MESSAGE(k >= 0, keys[i]);
        w = snprintf(line, sizeof line, "%s=%ld\n", keys[i],
                     (long)tm_round(values[i] * (double)(1UL << INC_PARAMS[k].frac)));
        crc = app_crc16_update(crc, (const uint8_t *)line, (uint16_t)w);
        len += (size_t)snprintf(text + len, sizeof text - len, "%s", line);
    }
    (void)snprintf(text + len, sizeof text - len, "crc=%04X\n", (unsigned)crc);
    return harness_command(text, 'w');
}

static void assert_value(const char *out, const char *key, const char *expect)
{
    char buf[48];
    TEST_ASSERT_TRUE_MESSAGE(harness_value(out, key, buf, sizeof buf), key);
    TEST_ASSERT_EQUAL_STRING_MESSAGE(expect, buf, key);
}

/* offset_x..z = (max + min) / 2 of the fed turn (1.11), exactly */
static void assert_hard_iron_offsets(const char *out, const span_t *sp, const char *part)
{
    const char *keys[3] = {"offset_x", "offset_y", "offset_z"};
    char expect[32];
    char key[48];
    uint8_t a;
    for (a = 0u; a < 3u; a++) {
        (void)snprintf(key, sizeof key, "%s_calibrate.offset_%c_cnt", part, (char)('x' + a));
        half_sum(sp->max[a], sp->min[a], param_decimals(key), expect, sizeof expect);
        assert_value(out, keys[a], expect);
    }
}

/* the azimuth column of a compass row against its printed calibrated x, y:
 * wrap360(180 - atan2(x, y)) (2.12) */
static void assert_compass_row(const char *out, uint32_t row)
{
    const double x = harness_field(out, row, 1u);
    const double y = harness_field(out, row, 2u);
    const double expect = tm_wrap360(180.0 - tm_atan2(x, y) * 180.0 / PI);
    H_NEAR(0.0, tm_angle_diff(harness_field(out, row, 3u), expect), 0.011);
}

void setUp(void)
{
    harness_boot(true, false);
    fake_drv.mmc_gen = mmc_turn;
    fake_drv.bm_gen = bm_turn;
    fake_drv.imu_gen = imu_rest;
    g_gz_extra = 0;
    g_acc[0] = 10;
    g_acc[1] = -20;
    g_acc[2] = 16384 + 76;
    harness_run(3u);
}

void tearDown(void) {}

static void test_the_reference_math_is_right(void)
{
    double x;
    for (x = -7.0; x < 7.0; x += 0.37) {
        H_NEAR(1.0, tm_sin(x) * tm_sin(x) + tm_cos(x) * tm_cos(x), 1e-12);
        H_NEAR(x * x + 1.0, tm_sqrt(x * x + 1.0) * tm_sqrt(x * x + 1.0), 1e-9);
        /* atan2 inverts (cos, sin) on (-pi, pi] */
        H_NEAR(0.0, tm_atan2(tm_sin(x), tm_cos(x)) - (x - 2.0 * TM_PI * (double)tm_round(x / (2.0 * TM_PI))), 1e-12);
    }
    H_NEAR(TM_PI / 4.0, tm_atan2(1.0, 1.0), 1e-15);
    H_NEAR(-3.0 * TM_PI / 4.0, tm_atan2(-1.0, -1.0), 1e-15);
    H_NEAR(TM_PI / 2.0, tm_atan2(1.0, 0.0), 1e-15);
    /* the shared angle helpers: wrap into [0, 360), differences into [-180, 180] */
    H_NEAR(350.0, tm_wrap360(-10.0), 0.0);
    H_NEAR(10.0, tm_wrap360(370.0), 0.0);
    H_NEAR(0.0, tm_wrap360(360.0), 0.0);
    H_NEAR(-20.0, tm_angle_diff(350.0, 10.0), 0.0);
    H_NEAR(20.0, tm_angle_diff(10.0, 350.0), 0.0);
    H_NEAR(0.5, tm_sin(TM_PI / 6.0), 1e-15);
}

/* The matrix path (1.12) (1.18) (1.22) written by `w` with the per-axis result of
 * the fed turn: centre = (max + min) / 2, W = diag(scale_x, scale_y, 1). Then d,
 * e, i, j expect the same numbers whichever calibration design.toml selects. */
static void calibrate_path_like_per_axis(const char *part, const span_t *sp)
{
    char keys[12][48];
    const char *kp[12];
    double vals[12];
    const double dx = (sp->max[0] - sp->min[0]) / 2.0;
    const double dy = (sp->max[1] - sp->min[1]) / 2.0;
    const double avg = (dx + dy) / 2.0;
    const char *out;
    uint8_t a;
    uint8_t n = 0u;
    for (a = 0u; a < 3u; a++) {
        (void)snprintf(keys[n], sizeof keys[n], "%s_calibrate_matrix.c_%c_cnt", part, (char)('x' + a));
        vals[n++] = (sp->max[a] + sp->min[a]) / 2.0;
    }
    for (a = 0u; a < 9u; a++) {
        const uint8_t i = (uint8_t)(a / 3u);
        const uint8_t j = (uint8_t)(a % 3u);
        (void)snprintf(keys[n], sizeof keys[n], "%s_calibrate_matrix.w_%u%u", part, i, j);
        vals[n++] = (i != j) ? 0.0 : ((i == 0u) ? avg / dx : ((i == 1u) ? avg / dy : 1.0));
    }
    for (a = 0u; a < n; a++) {
        kp[a] = keys[a];
    }
    out = write_params(kp, vals, n);
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "stored", "yes");
}

/* --- MMC ---------------------------------------------------------------------------- */

static void test_a_prints_min_max_and_hard_iron_offsets_of_the_fed_turn(void)
{
    const span_t sp = span_of(mmc_raw);
    const char *out = harness_command("a\n", 'a');
    TEST_ASSERT_NOT_NULL(out);
    assert_hard_iron_offsets(out, &sp, "mmc");
    H_NEAR(sp.max[0], harness_number(out, "max_x"), 0.0);
    H_NEAR(sp.min[1], harness_number(out, "min_y"), 0.0);
    H_NEAR(32768 + 150, harness_number(out, "offset_x"), 1.0); /* the fed hard iron */
    H_NEAR(32768 - 80, harness_number(out, "offset_y"), 1.0);
    assert_value(out, "stored", "yes");
    /* the first row is the first fed sample, raw */
    {
        drv_mmc5633_sample_t s;
        mmc_turn(0u, &s);
        H_NEAR(s.raw[0], harness_field(out, 0u, 1u), 0.0);
        H_NEAR(s.raw[2], harness_field(out, 0u, 3u), 0.0);
    }
}

static void test_b_prints_corrected_samples_deltas_and_per_axis_scales(void)
{
    const span_t sp = span_of(mmc_raw);
    const double off[2] = {(sp.max[0] + sp.min[0]) / 2.0, (sp.max[1] + sp.min[1]) / 2.0};
    const double dx = (sp.max[0] - sp.min[0]) / 2.0;
    const double dy = (sp.max[1] - sp.min[1]) / 2.0;
    const double avg = (dx + dy) / 2.0; /* (1.20), x and y */
    const char *out;
    uint32_t r;
    TEST_ASSERT_NOT_NULL(harness_command("a\n", 'a'));
    out = harness_command("b\n", 'b');
    TEST_ASSERT_NOT_NULL(out);
    H_NEAR(avg / dx, harness_number(out, "scale_x"), 0.0002); /* (1.21) */
    H_NEAR(avg / dy, harness_number(out, "scale_y"), 0.0002);
    /* the extremes of the turn (their spans are 2 delta (1.19)) */
    H_NEAR(sp.max[0], harness_number(out, "max_x"), 0.0);
    H_NEAR(sp.min[0], harness_number(out, "min_x"), 0.0);
    H_NEAR(2.0 * dy, harness_number(out, "max_y") - harness_number(out, "min_y"), 0.0);
    assert_value(out, "mmc_calibrate.written", in_use("mmc_calibrate") ? "in_use" : "not_on_design_path");
    for (r = 0u; r < TURN; r += 50u) { /* rows: raw - offset (1.12) */
        drv_mmc5633_sample_t s;
        mmc_turn(r, &s);
        H_NEAR(s.raw[0] - off[0], harness_field(out, r, 1u), 0.0);
        H_NEAR(s.raw[1] - off[1], harness_field(out, r, 2u), 0.0);
    }
    assert_value(out, "stored", "yes");
}

static void test_c_d_e_apply_the_calibration(void)
{
    const span_t sp = span_of(mmc_raw);
    const double off[2] = {(sp.max[0] + sp.min[0]) / 2.0, (sp.max[1] + sp.min[1]) / 2.0};
    const double dx = (sp.max[0] - sp.min[0]) / 2.0;
    const double dy = (sp.max[1] - sp.min[1]) / 2.0;
    const double scale[2] = {(dx + dy) / 2.0 / dx, (dx + dy) / 2.0 / dy};
    const char *out;
    uint32_t r;
    TEST_ASSERT_NOT_NULL(harness_command("a\n", 'a'));
    TEST_ASSERT_NOT_NULL(harness_command("b\n", 'b'));
    calibrate_path_like_per_axis("mmc", &sp);
    out = harness_command("c\n", 'c');
    TEST_ASSERT_NOT_NULL(out);
    for (r = 0u; r < TURN; r += 61u) {
        drv_mmc5633_sample_t s;
        mmc_turn(r, &s);
        H_NEAR(s.raw[0], harness_field(out, r, 1u), 0.0);
        H_NEAR(s.raw[0] - off[0], harness_field(out, r, 4u), 0.0);
    }
    out = harness_command("d\n", 'd');
    TEST_ASSERT_NOT_NULL(out);
    for (r = 0u; r < TURN; r += 61u) { /* (1.22): error bound 0.125 count + printing */
        drv_mmc5633_sample_t s;
        mmc_turn(r, &s);
        H_NEAR((s.raw[0] - off[0]) * scale[0], harness_field(out, r, 1u), 0.13);
        H_NEAR((s.raw[1] - off[1]) * scale[1], harness_field(out, r, 2u), 0.13);
    }
    /* e: azimuth of the printed calibrated x, y: tm_wrap360(180 - tm_atan2(x, y)) (2.12) */
    out = harness_stream('e', 130u);
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_TRUE(harness_count_rows(out) >= 120u);
    for (r = 0u; r < 120u; r += 7u) {
        assert_compass_row(out, r);
    }
}

static void test_a_sensor_failure_ends_the_batch_with_an_error_and_stores_nothing(void)
{
    const char *out;
    fake_drv.mmc_fail_at = fake_drv.mmc_reads + 100u;
    out = harness_command("a\n", 'a');
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_NOT_NULL(strstr(out, "ERR mmc5633 DRV_ERR_TIMEOUT at sample 100\r\n"));
    TEST_ASSERT_NULL(strstr(out, "stored="));
    TEST_ASSERT_NULL(strstr(out, "offset_x="));
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_RED]);
    TEST_ASSERT_EQUAL_UINT32(100u, harness_count_rows(out));
}

/* --- BM ------------------------------------------------------------------------------- */

static void test_f_and_g_for_the_bm_magnetometer(void)
{
    const span_t sp = span_of(bm_raw);
    const double dx = (sp.max[0] - sp.min[0]) / 2.0;
    const double dy = (sp.max[1] - sp.min[1]) / 2.0;
    const char *out = harness_command("f\n", 'f');
    TEST_ASSERT_NOT_NULL(out);
    assert_hard_iron_offsets(out, &sp, "bm");
    H_NEAR(-300, harness_number(out, "offset_x"), 1.0);
    out = harness_command("g\n", 'g');
    TEST_ASSERT_NOT_NULL(out);
    H_NEAR((dx + dy) / 2.0 / dx, harness_number(out, "scale_x"), 0.0002);
    H_NEAR((dx + dy) / 2.0 / dy, harness_number(out, "scale_y"), 0.0002);
    H_NEAR(2.0 * dx, harness_number(out, "max_x") - harness_number(out, "min_x"), 0.0);
    assert_value(out, "stored", "yes");
    calibrate_path_like_per_axis("bm", &sp);
    /* j: BM azimuth of its printed calibrated x, y */
    out = harness_stream('j', 60u);
    TEST_ASSERT_NOT_NULL(out);
    assert_compass_row(out, 10u);
}

/* --- IMU ------------------------------------------------------------------------------ */

/* The six-position path written by `w` with k's offsets of the fed board
 * (10, -20, 76) and unit scales: l and m then expect the same numbers on
 * either accelerometer calibration. */
static void calibrate_accel_like_k(void)
{
    const char *keys[6] = {"accel_calibrate.offset_x_cnt", "accel_calibrate.offset_y_cnt",
                           "accel_calibrate.offset_z_cnt", "accel_calibrate.scale_x",
                           "accel_calibrate.scale_y", "accel_calibrate.scale_z"};
    const double vals[6] = {10.0, -20.0, 76.0, 1.0, 1.0, 1.0};
    const char *out = write_params(keys, vals, 6u);
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "stored", "yes");
}

static void test_k_prints_the_means_at_rest_with_1_g_taken_off_z(void)
{
    const char *out = harness_command("k\n", 'k');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "accel_offset_x", "10.00");
    assert_value(out, "accel_offset_y", "-20.00");
    assert_value(out, "accel_offset_z", "76.00");
    assert_value(out, "gyro_offset_x", "5.0000");
    assert_value(out, "gyro_offset_y", "-7.0000");
    assert_value(out, "gyro_offset_z", "0.0000");
    assert_value(out, "stored", "yes");
    H_NEAR(16384 + 76 + 3, harness_field(out, 0u, 3u), 0.0); /* raw az, first sample */
}

static void test_the_widest_rows_are_not_cut(void)
{
    const char *out;
    uint8_t a;
    fake_drv.imu_gen = NULL;
    for (a = 0u; a < 3u; a++) {
        fake_drv.imu_fixed.accel_raw[a] = INT16_MIN;
        fake_drv.imu_fixed.gyro_raw[a] = INT16_MIN;
    }
    out = harness_command("l\n", 'l');
    TEST_ASSERT_NOT_NULL(out);
    /* every column of the widest values there, the last one whole */
    H_NEAR(499, harness_field(out, 499u, 0u), 0.0);
    H_NEAR(-32768, harness_field(out, 499u, 7u), 0.0);
    H_NEAR(-32768, harness_field(out, 499u, 12u), 0.0);
    {
        const char *row = strstr(out, "\r\n499,");
        uint32_t commas = 0u;
        TEST_ASSERT_NOT_NULL(row);
        row += 2;
        while (*row != '\r' && *row != '\0') {
            commas += (*row == ',') ? 1u : 0u;
            row++;
        }
        TEST_ASSERT_EQUAL_UINT32(12u, commas); /* i + 12 values */
        TEST_ASSERT_TRUE(strlen("499,-32768,-32768,-32768,-32768.00,-32768.00,-32768.00,"
                                "-32768,-32768,-32768,-32768.0000,-32768.0000,-32768.0000") <
                         APP_LINE_MAX);
    }
}

static void test_l_prints_raw_and_offset_corrected_values(void)
{
    const char *out;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    calibrate_accel_like_k();
    out = harness_command("l\n", 'l');
    TEST_ASSERT_NOT_NULL(out);
    /* row 0 is read 500 (even): dither +3 */
    H_NEAR(13, harness_field(out, 0u, 1u), 0.0); /* ax raw */
    H_NEAR(3, harness_field(out, 0u, 4u), 0.0); /* ax cal = 13 - 10 */
    H_NEAR(16384 + 3, harness_field(out, 0u, 6u), 0.0); /* az cal = raw - 76 */
    H_NEAR(8, harness_field(out, 0u, 7u), 0.0); /* gx raw */
    H_NEAR(3, harness_field(out, 0u, 10u), 0.0005); /* gx cal = 8 - 5 */
    H_NEAR(-3, harness_field(out, 1u, 10u), 0.0005);
    assert_value(out, "gyro_offset_apply.gx_offset_cnt", "5.0000");
}

static void test_m_tilt_of_known_attitudes(void)
{
    const double tilts[3] = {0.0, 30.0, 180.0};
    uint8_t k;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    calibrate_accel_like_k();
    for (k = 0u; k < 3u; k++) {
        const double t = tilts[k] * PI / 180.0;
        const char *out;
        const int32_t ax = (int32_t)tm_round(16384.0 * tm_sin(t));
        const int32_t az = (int32_t)tm_round(16384.0 * tm_cos(t));
        g_acc[0] = (int16_t)(ax + 10);
        g_acc[1] = -20;
        g_acc[2] = (int16_t)(az + 76);
        out = harness_stream('m', 20u);
        TEST_ASSERT_NOT_NULL(out);
        /* (2.7) on the calibrated counts of row 2 (dither of +-3 included) */
        {
            const double cx = harness_field(out, 2u, 1u);
            const double cy = harness_field(out, 2u, 2u);
            const double cz = harness_field(out, 2u, 3u);
            const double expect = tm_atan2(tm_sqrt(cx * cx + cy * cy), cz) * 180.0 / PI;
            H_NEAR(expect, harness_field(out, 2u, 4u), 0.018);
            H_NEAR(tilts[k], harness_field(out, 2u, 4u), 0.05);
        }
    }
}

static void test_n_azimuths_agree_at_rest_and_the_gyro_integrates_its_rate(void)
{
    const char *out;
    double mag0;
    fake_drv.mmc_gen = NULL;
    fake_drv.mmc_fixed.raw[0] = (uint16_t)(32768 + 100); /* x east-ish, y north-ish */
    fake_drv.mmc_fixed.raw[1] = (uint16_t)(32768 + 173);
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    out = harness_stream('n', 105u);
    TEST_ASSERT_NOT_NULL(out);
    mag0 = tm_wrap360(180.0 - tm_atan2(100.0, 173.0) * 180.0 / PI);
    H_NEAR(0.0, tm_angle_diff(harness_field(out, 0u, 2u), mag0), 0.011);
    /* at rest (gyro = its offsets) all four agree with the magnetometer */
    H_NEAR(0.0, tm_angle_diff(harness_field(out, 100u, 1u), mag0), 0.02);
    H_NEAR(0.0, tm_angle_diff(harness_field(out, 100u, 3u), mag0), 0.02);
    H_NEAR(0.0, tm_angle_diff(harness_field(out, 100u, 4u), mag0), 0.02);

    /* 10 deg/s on z (655 counts at 65.5 LSB/dps): 0.1 deg per 0.01 s sample (2.8);
     * the azimuth increases clockwise, a positive z rate (body z up) is
     * anticlockwise, so the azimuth falls (models/integrators.py) */
    g_gz_extra = 655;
    out = harness_stream('n', 105u);
    TEST_ASSERT_NOT_NULL(out);
    H_NEAR(-10.0, tm_angle_diff(harness_field(out, 100u, 3u), harness_field(out, 0u, 3u)), 0.02);
    H_NEAR(-10.0, tm_angle_diff(harness_field(out, 100u, 4u), harness_field(out, 0u, 4u)), 0.02);
    /* the filter follows the gyro on this time scale, less than fully */
    {
        const double cf = -tm_angle_diff(harness_field(out, 100u, 1u), harness_field(out, 0u, 1u));
        TEST_ASSERT_TRUE_MESSAGE(cf > 5.0 && cf < 10.05, "complementary filter step response");
    }
}

/* --- stored calibration ---------------------------------------------------------------- */

static void test_calibrations_survive_a_power_cycle_and_s_prints_them(void)
{
    const char *out;
    static char before[8192];
    const char *p;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    TEST_ASSERT_NOT_NULL(harness_command("a\n", 'a'));
    TEST_ASSERT_NOT_NULL(harness_command("f\n", 'f'));
    out = harness_command("s\n", 's');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "calibration_source", "eeprom");
    assert_value(out, "accel_offset_apply.az_offset_cnt", "76.00");
    assert_value(out, "accel_offset_apply.origin", "command_k");
    assert_value(out, "mmc_calibrate.origin", "command_a");
    assert_value(out, "bm_calibrate.origin", "command_f");
    assert_value(out, "mmc_calibrate_matrix.origin", "default");
    p = strstr(out, "params_layout=");
    TEST_ASSERT_NOT_NULL(p);
    (void)snprintf(before, sizeof before, "%s", p);

    harness_power_cycle(true);
    TEST_ASSERT_TRUE(harness_run_until("INFO calibration loaded from eeprom slot", 5u));
    out = harness_command("s\n", 's');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "calibration_source", "eeprom");
    assert_value(out, "generation", "3");
    p = strstr(out, "params_layout=");
    TEST_ASSERT_NOT_NULL(p);
    TEST_ASSERT_EQUAL_STRING(before, p); /* every value and origin the same */
}

static void test_a_corrupt_block_falls_back_to_defaults_and_says_so(void)
{
    const char *out;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    fake_drv.eeprom[30] ^= 0xFFu; /* slot A, a parameter byte */
    harness_power_cycle(true);
    TEST_ASSERT_TRUE(harness_run_until(
        "WARN calibration: defaults_stored_block_corrupt, using the generated defaults", 5u));
    out = harness_command("s\n", 's');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "slot_a", "bad_crc");
    assert_value(out, "accel_offset_apply.az_offset_cnt", "0.00");
    assert_value(out, "mmc_calibrate.offset_x_cnt", "32768.0000");
    assert_value(out, "accel_offset_apply.origin", "default");
}

static void test_r_resets_to_the_defaults(void)
{
    const char *out;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    out = harness_command("r\n", 'r');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "reset", "ok");
    assert_value(out, "calibration_source", "defaults_none_stored");
    out = harness_command("s\n", 's');
    assert_value(out, "accel_offset_apply.az_offset_cnt", "0.00");
    assert_value(out, "gyro_offset_apply.gx_offset_cnt", "0.0000");
    assert_value(out, "mmc_calibrate.scale_x", "1.0000");
    harness_power_cycle(true);
    TEST_ASSERT_TRUE(harness_run_until("WARN calibration: defaults_none_stored", 5u));
}

/* --- w: parameters from the host ---------------------------------------------------------- */

/* The stored block (both slots) as bytes, to show that a refused write leaves it. */
static void eeprom_slots(uint8_t out[512])
{
    memcpy(out, fake_drv.eeprom, 512u);
}

static void test_w_stores_the_parameters_it_was_sent_and_s_reads_them_back(void)
{
    const char *keys[2] = {"accel_calibrate.offset_x_cnt", "gyro_offset_apply.gz_offset_cnt"};
    const double vals[2] = {12.25, -3.5};
    const char *out = write_params(keys, vals, 2u);
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "stored", "yes");
    assert_value(out, "lines", "3");
    out = harness_command("s\n", 's');
    assert_value(out, "accel_calibrate.offset_x_cnt", "12.25");
    assert_value(out, "gyro_offset_apply.gz_offset_cnt", "-3.5000");
    assert_value(out, "accel_calibrate.origin", "host");
    assert_value(out, "gyro_offset_apply.origin", "host");
    assert_value(out, "mmc_calibrate.origin", "default"); /* not written */
}

/* One refused write: the error named, nothing stored, the calibration in use kept. */
static void assert_refused(const char *text, const char *err)
{
    uint8_t before[512];
    uint8_t after[512];
    const char *out;
    const char *keys[1] = {"accel_calibrate.offset_y_cnt"};
    const double vals[1] = {7.0};
    TEST_ASSERT_NOT_NULL(write_params(keys, vals, 1u)); /* something stored to keep */
    eeprom_slots(before);
    out = harness_command(text, 'w');
    TEST_ASSERT_NOT_NULL_MESSAGE(out, text);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(out, err), out);
    assert_value(out, "stored", "no: the calibration in use is unchanged");
    eeprom_slots(after);
    TEST_ASSERT_EQUAL_MEMORY(before, after, 512u);
    out = harness_command("s\n", 's');
    assert_value(out, "accel_calibrate.offset_y_cnt", "7.00");
}

static void test_w_refuses_an_unknown_key_by_name(void)
{
    assert_refused("w\nmmc_calibrate_matrix.w_33=1\ncrc=0000\n",
                   "ERR w line 1: unknown key (generated/manifest.json chains.params) "
                   "'mmc_calibrate_matrix.w_33'");
}

static void test_w_refuses_a_value_outside_the_format_range(void)
{
    /* accel_calibrate.scale_x is declared 0.9..1.1: 2.0 in uQ1.15 is outside */
    char text[96];
    const int16_t k = app_param_find("accel_calibrate.scale_x", 23u);
    TEST_ASSERT_TRUE(k >= 0);
    (void)snprintf(text, sizeof text, "w\naccel_calibrate.scale_x=%lu\ncrc=0000\n",
                   (unsigned long)(2UL << INC_PARAMS[k].frac));
    assert_refused(text, "ERR w line 1: value outside the format range of "
                         "'accel_calibrate.scale_x'");
}

static void test_w_refuses_a_crc_mismatch(void)
{
    assert_refused("w\naccel_calibrate.offset_y_cnt=400\ncrc=BEEF\n",
                   "ERR w line 2: crc mismatch over the key=value lines, sent 'BEEF'");
}

static void test_w_refuses_a_line_that_is_no_key_value(void)
{
    assert_refused("w\nhello\ncrc=0000\n", "ERR w line 1: expected key=value, got 'hello'");
}

static void test_a_write_cut_off_halfway_stores_nothing(void)
{
    uint8_t before[512];
    uint8_t after[512];
    const char *out;
    const char *keys[1] = {"accel_calibrate.offset_y_cnt"};
    const double vals[1] = {7.0};
    TEST_ASSERT_NOT_NULL(write_params(keys, vals, 1u));
    eeprom_slots(before);
    fake_hal_clear_output();
    fake_hal_send("w\naccel_calibrate.offset_y_cnt=400\n"); /* no crc line: the host is gone */
    TEST_ASSERT_TRUE(harness_run_until("END w\r\n", 1200u)); /* 10 s without a line */
    out = fake_hal_output();
    TEST_ASSERT_NOT_NULL(strstr(out, "no line for 10 s: the write is abandoned"));
    assert_value(out, "stored", "no: the calibration in use is unchanged");
    eeprom_slots(after);
    TEST_ASSERT_EQUAL_MEMORY(before, after, 512u);
}

/* --- log --------------------------------------------------------------------------------- */

static void test_o_prints_every_record_and_skips_a_torn_one(void)
{
    const char *out;
    uint16_t i;
    for (i = 0u; i < 20u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, (uint16_t)(i * 10u),
                                                     (uint16_t)(i * 1024u), 1000u + i));
    }
    fake_drv.tear_after = 5; /* power lost during the 21st record */
    (void)app_log_append(APP_LOG_TYPE_TILT, 200u, 0u, 0u);
    harness_power_cycle(true);
    harness_run(3u);
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, 0u, 32768u, 7u));
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_POWER_UP, 0u, 0u, 9u));
    out = harness_command("o\n", 'o');
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_NOT_NULL(strstr(out, "BEGIN o log_read slots_used=23\r\nslot,seq,type,index,value_deg,time_ms\r\n"));
    TEST_ASSERT_EQUAL_UINT32(22u, harness_count_rows(out));
    assert_value(out, "records", "22");
    assert_value(out, "torn_skipped", "1");
    assert_value(out, "gaps_skipped", "0");
    assert_value(out, "log_status", "ok");
    /* record 3: 3 * 1024 / 65536 * 360 = 16.875 deg -> 16.88 */
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n3,3,tilt,30,16.88,1003\r\n"));
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n21,21,compass,0,180.00,7\r\n"));
    /* the torn record spent a sequence number (seq >= slot after a restart);
     * a power-up marker has no index, no value */
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n22,22,power_up,,,9\r\n"));
}

static void test_o_skips_and_counts_a_gap_and_the_next_record_goes_after_it(void)
{
    /* an image with slot 15 erased between records (a failed write of an
     * earlier firmware): the start-up search must not stop there */
    const char *out;
    uint16_t i;
    for (i = 0u; i < 21u; i++) {
        const app_log_record_t rec = {APP_LOG_TYPE_TILT, i, 0u, i, i};
        if (i != 15u) {
            app_log_encode(&rec, &fake_drv.eeprom[APP_LOG_START_ADDR + (uint32_t)i * APP_LOG_RECORD_BYTES]);
        }
    }
    harness_power_cycle(true);
    TEST_ASSERT_TRUE(harness_run_until("INFO log slots_used=21 status=ok", 5u));
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, 0u, 0u, 0u));
    out = harness_command("o\n", 'o');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "records", "21");
    assert_value(out, "gaps_skipped", "1");
    assert_value(out, "torn_skipped", "0");
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n16,16,tilt,16,0.00,16\r\n"));
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n20,20,tilt,20,0.00,20\r\n"));
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n21,21,compass,0,0.00,0\r\n"));
}

/* run until the output holds needle, counting the passes with the red LED on */
static bool run_counting_red(const char *needle, uint32_t max_polls, uint32_t *red_polls)
{
    uint32_t n;
    for (n = 0u; n < max_polls; n++) {
        if (strstr(fake_hal_output(), needle) != NULL) {
            return true;
        }
        harness_run(1u);
        if (fake_hal.led[HAL_LED_RED]) {
            (*red_polls)++;
        }
    }
    return strstr(fake_hal_output(), needle) != NULL;
}

static void test_p_erases_everything_step_by_step_and_writes_the_calibration_back(void)
{
    const char *out;
    uint16_t i;
    uint32_t red = 0u;
    uint32_t k;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    for (i = 0u; i < 5u; i++) {
        (void)app_log_append(APP_LOG_TYPE_TILT, i, i, i);
    }
    /* garbage everywhere outside the log's 5 records and the calibration
     * slots: the erase must reach every byte, not just the used slots */
    memset(&fake_drv.eeprom[APP_LOG_START_ADDR + 5u * APP_LOG_RECORD_BYTES], 0x00,
           DRV_CAT24M01_SIZE_BYTES - APP_LOG_START_ADDR - 5u * APP_LOG_RECORD_BYTES);
    fake_hal_clear_output();
    fake_hal_send("p\n");
    TEST_ASSERT_TRUE(run_counting_red("BEGIN p eeprom_erase pages=512\r\n", 5u, &red));
    /* one write cycle per pass: the first pass erased the last 32 bytes */
    harness_run(1u);
    TEST_ASSERT_TRUE(fake_hal.led[HAL_LED_RED]);
    TEST_ASSERT_EQUAL_UINT32(1u, fake_drv.eeprom_erase_calls);
    TEST_ASSERT_EACH_EQUAL_HEX8(0xFFu, &fake_drv.eeprom[DRV_CAT24M01_SIZE_BYTES - 32u], 32);
    TEST_ASSERT_EQUAL_HEX8(0x00u, fake_drv.eeprom[DRV_CAT24M01_SIZE_BYTES - 33u]);
    /* other input meanwhile: the busy error, nothing else runs */
    fake_hal_send("s\n");
    TEST_ASSERT_TRUE(run_counting_red("ERR busy: 's' ignored while 'p' runs\r\n", 5u, &red));
    TEST_ASSERT_TRUE(run_counting_red("END p\r\n", 5000u, &red));
    out = fake_hal_output();
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_RED]);
    TEST_ASSERT_NULL(strstr(out, "BEGIN s"));
    /* 4080 log steps of 32 bytes, the calibration written into slot B and
     * read back, slot A's page in 8 steps: each in a pass of its own with
     * the LED on */
    TEST_ASSERT_EQUAL_UINT32(APP_LOG_ERASE_STEPS + 8u, fake_drv.eeprom_erase_calls);
    TEST_ASSERT_TRUE(red >= APP_LOG_ERASE_STEPS + 10u - 1u);
    TEST_ASSERT_EQUAL_UINT32(0u, fake_drv.eeprom_erases); /* not the blocking erase_all */
    /* progress every 64 pages, then the results */
    for (k = 64u; k < 512u; k += 64u) {
        char line[32];
        (void)snprintf(line, sizeof line, "\r\nerased_pages=%u\r\n", (unsigned)k);
        TEST_ASSERT_NOT_NULL_MESSAGE(strstr(out, line), line);
    }
    assert_value(out, "erase", "ok");
    TEST_ASSERT_NOT_NULL(strstr(out, "erase=ok\r\nerased_pages=512\r\ncalibration_rewritten=yes\r\nEND p\r\n"));
    /* everything but the calibration block written back (slot B) is erased */
    TEST_ASSERT_EACH_EQUAL_HEX8(0xFFu, &fake_drv.eeprom[0x200], DRV_CAT24M01_SIZE_BYTES - 0x200u);
    TEST_ASSERT_EACH_EQUAL_HEX8(0xFFu, &fake_drv.eeprom[0x000], 0x100u);
    TEST_ASSERT_EACH_EQUAL_HEX8(0xFFu, &fake_drv.eeprom[0x100u + APP_CAL_BLOCK_BYTES],
                                0x100u - APP_CAL_BLOCK_BYTES);
    out = harness_command("o\n", 'o');
    assert_value(out, "records", "0");
    assert_value(out, "slots_used", "0");
    harness_power_cycle(true);
    out = harness_command("s\n", 's');
    assert_value(out, "calibration_source", "eeprom");
    assert_value(out, "accel_offset_apply.az_offset_cnt", "76.00");
}

static void test_a_failed_erase_step_ends_p_with_the_error(void)
{
    const char *out;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    fake_drv.eeprom_erase_fail_at = 1000u; /* steps 0..999 succeed */
    fake_hal_clear_output();
    fake_hal_send("p\n");
    TEST_ASSERT_TRUE(harness_run_until("END p\r\n", 5000u));
    out = fake_hal_output();
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_RED]);
    /* 1000 steps of 32 bytes = 125 pages */
    TEST_ASSERT_NOT_NULL(strstr(
        out, "erase=DRV_ERR_TIMEOUT\r\nerased_pages=125\r\ncalibration_rewritten=no\r\nEND p\r\n"));
    TEST_ASSERT_EQUAL_UINT32(1001u, fake_drv.eeprom_erase_calls);
    /* the calibration slots (erased last) are untouched */
    harness_power_cycle(true);
    out = harness_command("s\n", 's');
    assert_value(out, "calibration_source", "eeprom");
}

static void test_usb_gone_during_p_leaves_a_shorter_valid_log(void)
{
    /* 40 records in slots 0..39; erase step k clears 0x200 + [(4079 - k) * 32, +32),
     * so after 4070 steps (k = 0..4069) slots 20..39 are gone, 0..19 kept */
    uint16_t i;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    for (i = 0u; i < 40u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, i, i, i));
    }
    fake_hal_clear_output();
    fake_hal_send("p\n");
    for (i = 0u; i < 6000u && fake_drv.eeprom_erase_calls < 4070u; i++) {
        harness_run(1u);
    }
    TEST_ASSERT_EQUAL_UINT32(4070u, fake_drv.eeprom_erase_calls);
    TEST_ASSERT_TRUE(fake_hal.led[HAL_LED_RED]);
    fake_hal.usb_attached = false;
    harness_run(1u);
    TEST_ASSERT_EQUAL_UINT32(4070u, fake_drv.eeprom_erase_calls); /* the erase stopped */
    TEST_ASSERT_EQUAL_UINT16(20u, app_log_used());
    /* the calibration slots were not reached: it is still stored */
    harness_power_cycle(true);
    TEST_ASSERT_TRUE(harness_run_until("INFO calibration loaded from eeprom", 5u));
}

/* Two stored generations with different accel z offsets: slot A gen 1
 * (76, older), slot B gen 2 (50, in use). */
static void store_two_generations(void)
{
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    g_acc[2] = 16384 + 50;
    TEST_ASSERT_NOT_NULL(harness_command("k\n", 'k'));
    g_acc[2] = 16384 + 76;
}

static uint32_t eeprom_ops(void)
{
    return fake_drv.eeprom_erase_calls + fake_drv.eeprom_writes;
}

/* After a restart: the calibration in use before (accel z 50), from the EEPROM. */
static void assert_calibration_in_use_loaded(uint32_t cut)
{
    char msg[64];
    const char *out;
    (void)snprintf(msg, sizeof msg, "cut after %lu write cycles of p", (unsigned long)cut);
    TEST_ASSERT_TRUE_MESSAGE(harness_run_until("INFO calibration loaded from eeprom", 5u), msg);
    out = harness_command("s\n", 's');
    TEST_ASSERT_NOT_NULL_MESSAGE(out, msg);
    TEST_ASSERT_NOT_NULL_MESSAGE(strstr(out, "\r\naccel_offset_apply.az_offset_cnt=50.00\r\n"), msg);
}

static void test_a_cut_at_any_pass_of_p_keeps_the_calibration_in_use(void)
{
    /* power lost after each pass of the last ones of `p` (the calibration
     * part: log erased, calibration written and read back, the old slot's
     * page erased): a restart loads the calibration in use, never the older
     * generation nor the defaults */
    uint32_t extra;
    for (extra = 0u; extra < 16u; extra++) {
        uint32_t ops0;
        uint32_t i;
        setUp(); /* fresh EEPROM and fakes */
        store_two_generations();
        ops0 = eeprom_ops();
        fake_hal_clear_output();
        fake_hal_send("p\n");
        for (i = 0u; i < 6000u && eeprom_ops() - ops0 < APP_LOG_ERASE_STEPS - 4u; i++) {
            harness_run(1u);
        }
        for (i = 0u; i < extra; i++) {
            harness_run(1u);
        }
        ops0 = eeprom_ops() - ops0;
        harness_power_cycle(true);
        assert_calibration_in_use_loaded(ops0);
    }
}

static void test_r_writes_one_slot_per_pass_the_older_first(void)
{
    uint32_t w;
    uint32_t n;
    uint32_t most = 0u;
    store_two_generations();
    fake_hal_clear_output();
    fake_hal_send("r\n");
    for (n = 0u; n < 10u && strstr(fake_hal_output(), "END r") == NULL; n++) {
        w = fake_drv.eeprom_writes;
        harness_run(1u);
        if (fake_drv.eeprom_writes - w > most) {
            most = fake_drv.eeprom_writes - w;
        }
    }
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "reset=ok\r\ncalibration_source=defaults_none_stored\r\nEND r\r\n"));
    TEST_ASSERT_EQUAL_UINT32(1u, most); /* one write cycle per app_poll */
    /* a cut after r's first write: the calibration in use, not the older one */
    store_two_generations();
    fake_hal_clear_output();
    fake_hal_send("r\n");
    w = fake_drv.eeprom_writes;
    for (n = 0u; n < 10u && fake_drv.eeprom_writes == w; n++) {
        harness_run(1u);
    }
    TEST_ASSERT_EQUAL_UINT32(w + 1u, fake_drv.eeprom_writes);
    harness_power_cycle(true);
    assert_calibration_in_use_loaded(1u);
}

static void test_a_failed_reset_keeps_the_calibration_in_use(void)
{
    const char *out;
    store_two_generations();
    fake_drv.eeprom_fail_writes = true;
    out = harness_command("r\n", 'r');
    TEST_ASSERT_NOT_NULL(out);
    assert_value(out, "reset", "DRV_ERR_BUS");
    assert_value(out, "calibration_source", "eeprom");
    fake_drv.eeprom_fail_writes = false;
    out = harness_command("s\n", 's');
    assert_value(out, "accel_offset_apply.az_offset_cnt", "50.00");
}

static void test_pasted_commands_get_the_busy_error_after_the_begin(void)
{
    const char *out;
    const char *begin;
    const char *busy;
    fake_hal_clear_output();
    fake_hal_send("k\nl\n");
    TEST_ASSERT_TRUE(harness_run_until("END k\r\n", 2000u));
    out = fake_hal_output();
    begin = strstr(out, "BEGIN k");
    busy = strstr(out, "ERR busy: 'l' ignored while 'k' runs");
    TEST_ASSERT_NOT_NULL(begin);
    TEST_ASSERT_NOT_NULL(busy);
    TEST_ASSERT_TRUE(begin < busy);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_the_reference_math_is_right);
    RUN_TEST(test_a_prints_min_max_and_hard_iron_offsets_of_the_fed_turn);
    RUN_TEST(test_b_prints_corrected_samples_deltas_and_per_axis_scales);
    RUN_TEST(test_c_d_e_apply_the_calibration);
    RUN_TEST(test_a_sensor_failure_ends_the_batch_with_an_error_and_stores_nothing);
    RUN_TEST(test_f_and_g_for_the_bm_magnetometer);
    RUN_TEST(test_k_prints_the_means_at_rest_with_1_g_taken_off_z);
    RUN_TEST(test_the_widest_rows_are_not_cut);
    RUN_TEST(test_l_prints_raw_and_offset_corrected_values);
    RUN_TEST(test_m_tilt_of_known_attitudes);
    RUN_TEST(test_n_azimuths_agree_at_rest_and_the_gyro_integrates_its_rate);
    RUN_TEST(test_calibrations_survive_a_power_cycle_and_s_prints_them);
    RUN_TEST(test_w_stores_the_parameters_it_was_sent_and_s_reads_them_back);
    RUN_TEST(test_w_refuses_an_unknown_key_by_name);
    RUN_TEST(test_w_refuses_a_value_outside_the_format_range);
    RUN_TEST(test_w_refuses_a_crc_mismatch);
    RUN_TEST(test_w_refuses_a_line_that_is_no_key_value);
    RUN_TEST(test_a_write_cut_off_halfway_stores_nothing);
    RUN_TEST(test_a_corrupt_block_falls_back_to_defaults_and_says_so);
    RUN_TEST(test_r_resets_to_the_defaults);
    RUN_TEST(test_o_prints_every_record_and_skips_a_torn_one);
    RUN_TEST(test_p_erases_everything_step_by_step_and_writes_the_calibration_back);
    RUN_TEST(test_a_failed_erase_step_ends_p_with_the_error);
    RUN_TEST(test_o_skips_and_counts_a_gap_and_the_next_record_goes_after_it);
    RUN_TEST(test_a_cut_at_any_pass_of_p_keeps_the_calibration_in_use);
    RUN_TEST(test_r_writes_one_slot_per_pass_the_older_first);
    RUN_TEST(test_a_failed_reset_keeps_the_calibration_in_use);
    RUN_TEST(test_pasted_commands_get_the_busy_error_after_the_begin);
    RUN_TEST(test_usb_gone_during_p_leaves_a_shorter_valid_log);
    return UNITY_END();
}
