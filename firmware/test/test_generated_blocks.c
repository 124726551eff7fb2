/*
 * test_generated_blocks.c - hand-derived cases for the generated blocks.
 *
 * Formats are those documented in each generated header (generated/inc_*.h):
 * calibrated accelerometer counts sQ15.0, calibrated magnetometer counts sQ13.2
 * (raw = 4 x counts), angles BAM16 (65536 = 360 deg) or BAM32 (2^32 = 360 deg).
 */
#include "inc_blocks.h"
#include "unity.h"

#define BAM16_DEG(d) ((uint16_t)((d) * 65536.0 / 360.0 + 0.5))

void setUp(void) {}
void tearDown(void) {}

static inc_attitude_out_t attitude(int16_t ax, int16_t ay, int16_t az)
{
    const inc_attitude_in_t in = {ax, ay, az};
    inc_attitude_out_t out;
    inc_attitude_step(&in, &out);
    return out;
}

/* (2.7): z along +1 g is 0 deg from the vertical, along -1 g is 180 deg */
static void test_tilt_of_plus_and_minus_1g(void)
{
    TEST_ASSERT_EQUAL_UINT16(0u, (uint16_t)attitude(0, 0, 16384).tilt_deg);
    TEST_ASSERT_EQUAL_UINT16(32768u, (uint16_t)attitude(0, 0, -16384).tilt_deg);
    /* on its side: 90 deg, and the x axis 90 deg above the horizon (2.5) */
    TEST_ASSERT_EQUAL_UINT16(16384u, (uint16_t)attitude(16384, 0, 0).tilt_deg);
    TEST_ASSERT_EQUAL_INT16(16384, (int16_t)attitude(16384, 0, 0).roll_deg);
    TEST_ASSERT_EQUAL_INT16(-16384, (int16_t)attitude(0, -16384, 0).pitch_deg);
}

static uint16_t mmc_azimuth(int16_t mx_counts, int16_t my_counts)
{
    const inc_mmc_azimuth_in_t in = {(int16_t)(4 * mx_counts), (int16_t)(4 * my_counts)};
    inc_mmc_azimuth_out_t out;
    inc_mmc_azimuth_step(&in, &out);
    return out.azimuth_deg;
}

/* (2.12) in the device convention: north 180, east 270, south 0, west 90.
 * Board flat, y pointing north: the horizontal field is along +y; y east: the
 * field points along -x (x is 90 deg clockwise from y, i.e. south). */
static void test_azimuth_of_the_four_cardinal_directions(void)
{
    TEST_ASSERT_EQUAL_UINT16(BAM16_DEG(180.0), mmc_azimuth(0, 200));
    TEST_ASSERT_EQUAL_UINT16(BAM16_DEG(270.0), mmc_azimuth(-200, 0));
    TEST_ASSERT_EQUAL_UINT16(0u, mmc_azimuth(0, -200));
    TEST_ASSERT_EQUAL_UINT16(BAM16_DEG(90.0), mmc_azimuth(200, 0));
}

/* The filter started at 359 deg with the magnetometer at 1 deg and no rotation
 * turns up through 360 = 0 to 1 deg: every step a small positive turn, never a
 * jump back through 180. */
static void test_filter_crosses_359_to_1_without_a_jump(void)
{
    inc_comp_filter_state_t s;
    const inc_comp_filter_in_t in = {0, BAM16_DEG(1.0)};
    inc_comp_filter_out_t out;
    uint32_t prev;
    unsigned k;
    int wrapped = 0;
    inc_comp_filter_init(&s);
    s.azimuth_deg = (uint32_t)(359.0 / 360.0 * 4294967296.0);
    prev = s.azimuth_deg;
    for (k = 0u; k < 30000u; k++) {
        uint32_t step;
        inc_comp_filter_step(&s, &in, &out);
        step = out.azimuth_deg - prev; /* modulo 2^32 */
        TEST_ASSERT_TRUE(step > 0u || out.azimuth_deg == prev);
        TEST_ASSERT_TRUE(step < (uint32_t)(0.1 / 360.0 * 4294967296.0));
        if (out.azimuth_deg < prev) {
            wrapped = 1;
        }
        prev = out.azimuth_deg;
    }
    TEST_ASSERT_TRUE(wrapped);
    /* settled at the magnetometer's 1 deg (BAM16 182 = 0.99976 deg) within 0.01 deg */
    TEST_ASSERT_UINT32_WITHIN((uint32_t)(0.01 / 360.0 * 4294967296.0),
                              (uint32_t)BAM16_DEG(1.0) << 16, out.azimuth_deg);
}

/* (1.4): four samples at rest; the mean of z minus 1 g (16384 counts) */
static void test_accel_offset_of_a_known_set(void)
{
    static const int16_t xs[4] = {1, 2, 3, 4};
    inc_accel_offset_accumulate_state_t acc;
    inc_accel_offset_accumulate_out_t sums;
    inc_accel_offset_finalize_in_t fin;
    inc_accel_offset_finalize_out_t off;
    unsigned k;
    inc_accel_offset_accumulate_init(&acc);
    for (k = 0u; k < 4u; k++) {
        const inc_accel_offset_accumulate_in_t in = {xs[k], -5, 16484};
        inc_accel_offset_accumulate_step(&acc, &in, &sums);
    }
    TEST_ASSERT_EQUAL_INT32(10, sums.sum_x_cnt);
    TEST_ASSERT_EQUAL_INT32(-20, sums.sum_y_cnt);
    TEST_ASSERT_EQUAL_INT32(4 * 16484, sums.sum_z_cnt);
    TEST_ASSERT_EQUAL_UINT16(4u, sums.n);
    fin.sum_x_cnt = sums.sum_x_cnt;
    fin.sum_y_cnt = sums.sum_y_cnt;
    fin.sum_z_cnt = sums.sum_z_cnt;
    fin.n = sums.n;
    inc_accel_offset_finalize_step(&fin, &off);
    /* raw = value * 2^FRAC (the binary point the generator chose, from the header) */
    TEST_ASSERT_EQUAL_INT32(5 * ((int32_t)1 << (INC_ACCEL_OFFSET_FINALIZE_OUT_AX_OFFSET_CNT_FRAC - 1)),
                            (int32_t)off.ax_offset_cnt); /* 2.5 */
    TEST_ASSERT_EQUAL_INT32(-5 * ((int32_t)1 << INC_ACCEL_OFFSET_FINALIZE_OUT_AY_OFFSET_CNT_FRAC),
                            (int32_t)off.ay_offset_cnt); /* -5 */
    TEST_ASSERT_EQUAL_INT32(100 * ((int32_t)1 << INC_ACCEL_OFFSET_FINALIZE_OUT_AZ_OFFSET_CNT_FRAC),
                            (int32_t)off.az_offset_cnt); /* 16484 - 16384 = 100 */
}

/* (1.11): the centre of the extremes of a turn */
static void test_hard_iron_of_a_known_set(void)
{
    static const uint16_t mx[4] = {32868u, 32668u, 32768u, 32768u};
    static const uint16_t my[4] = {32768u, 32768u, 33018u, 32618u};
    inc_mmc_minmax_state_t mm;
    inc_mmc_minmax_out_t ext;
    inc_mmc_hard_iron_in_t hi;
    inc_mmc_hard_iron_out_t off;
    unsigned k;
    inc_mmc_minmax_init(&mm);
    for (k = 0u; k < 4u; k++) {
        const inc_mmc_minmax_in_t in = {mx[k], my[k], 30000u};
        inc_mmc_minmax_step(&mm, &in, &ext);
    }
    TEST_ASSERT_EQUAL_UINT16(32668u, ext.min_x_cnt);
    TEST_ASSERT_EQUAL_UINT16(33018u, ext.max_y_cnt);
    hi.min_x_cnt = ext.min_x_cnt;
    hi.min_y_cnt = ext.min_y_cnt;
    hi.min_z_cnt = ext.min_z_cnt;
    hi.max_x_cnt = ext.max_x_cnt;
    hi.max_y_cnt = ext.max_y_cnt;
    hi.max_z_cnt = ext.max_z_cnt;
    inc_mmc_hard_iron_step(&hi, &off);
    /* (max + min) / 2: x (32868 + 32668) / 2, y (33018 + 32618) / 2, z constant */
    TEST_ASSERT_EQUAL_UINT32((uint32_t)32768u << INC_MMC_HARD_IRON_OUT_OFFSET_X_CNT_FRAC,
                             (uint32_t)off.offset_x_cnt);
    TEST_ASSERT_EQUAL_UINT32((uint32_t)32818u << INC_MMC_HARD_IRON_OUT_OFFSET_Y_CNT_FRAC,
                             (uint32_t)off.offset_y_cnt);
    TEST_ASSERT_EQUAL_UINT32((uint32_t)30000u << INC_MMC_HARD_IRON_OUT_OFFSET_Z_CNT_FRAC,
                             (uint32_t)off.offset_z_cnt);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_tilt_of_plus_and_minus_1g);
    RUN_TEST(test_azimuth_of_the_four_cardinal_directions);
    RUN_TEST(test_filter_crosses_359_to_1_without_a_jump);
    RUN_TEST(test_accel_offset_of_a_known_set);
    RUN_TEST(test_hard_iron_of_a_known_set);
    return UNITY_END();
}
