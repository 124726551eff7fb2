/* test_app_measure.c - battery operation: gyro offsets at rest at start-up,
 * then compass -> gyro azimuth -> tilt on the button, each logged. */
#include <string.h>

#include "app.h"
#include "app_harness.h"
#include "app_log.h"
#include "app_measure.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "ref_math.h"
#include "unity.h"

static int16_t g_acc[3];
static void imu_rest(uint32_t i, drv_iim42652_sample_t *s)
{
    const int16_t d = (i % 2u == 0u) ? 3 : -3;
    s->accel_raw[0] = g_acc[0];
    s->accel_raw[1] = g_acc[1];
    s->accel_raw[2] = g_acc[2];
    s->gyro_raw[0] = (int16_t)(5 + d);
    s->gyro_raw[1] = -7;
    s->gyro_raw[2] = (int16_t)(20 + 2 * d);
    s->temp_raw = 0;
}

void setUp(void)
{
    g_acc[0] = 0;
    g_acc[1] = 0;
    g_acc[2] = 16384;
    harness_boot(false, false);
    fake_drv.imu_gen = imu_rest;
    fake_drv.mmc_fixed.raw[0] = (uint16_t)(32768 - 120); /* a west-ish field */
    fake_drv.mmc_fixed.raw[1] = (uint16_t)(32768 + 90);
}

void tearDown(void) {}

static void press(void)
{
    fake_hal.button_down = true;
    harness_run(6u);
    fake_hal.button_down = false;
    harness_run(6u);
}

/* the first record of a type */
static uint16_t first_of(uint8_t type)
{
    uint16_t k;
    app_log_record_t rec;
    for (k = 0u; k < app_log_used(); k++) {
        if (app_log_read_slot(k, &rec) == APP_LOG_SLOT_VALID && rec.type == type) {
            return k;
        }
    }
    TEST_FAIL_MESSAGE("no record of that type");
    return 0u;
}

static double bam_deg(uint16_t bam)
{
    return (double)bam * 360.0 / 65536.0;
}

static void test_start_up_calibrates_the_gyro_at_rest_with_a_blinking_green_led(void)
{
    const inc_gyro_offset_apply_params_t *g;
    TEST_ASSERT_EQUAL(APP_STATE_BATTERY, app_state());
    harness_run(499u);
    TEST_ASSERT_EQUAL(APP_MEASURE_REST_CAL, app_measure_phase());
    TEST_ASSERT_TRUE(fake_hal.led_on_count[HAL_LED_GREEN] >= 5u); /* blinks */
    TEST_ASSERT_EQUAL_UINT32(1u, app_log_used()); /* the power-up marker only */
    harness_run(1u);
    TEST_ASSERT_EQUAL(APP_MEASURE_RUN, app_measure_phase());
    g = &app_measure_cal()->params.gyro_offset_apply; /* written by chain gyro_offsets */
    TEST_ASSERT_EQUAL_INT32((int32_t)5 << 18, g->gx_offset_cnt); /* the means, sQ13.18 */
    TEST_ASSERT_EQUAL_INT32(-((int32_t)7 << 18), g->gy_offset_cnt);
    TEST_ASSERT_EQUAL_INT32((int32_t)20 << 18, g->gz_offset_cnt);
    TEST_ASSERT_TRUE(fake_hal.led[HAL_LED_GREEN]);
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_RED]);
    TEST_ASSERT_EQUAL(APP_MODE_COMPASS, app_measure_mode());
}

static void test_the_compass_logs_every_tenth_sample_value(void)
{
    app_log_record_t rec;
    const double expect = 180.0 - tm_atan2(-120.0, 90.0) * 180.0 / TM_PI; /* (2.12) device */
    uint16_t k;
    harness_run(500u); /* rest calibration */
    harness_run(100u);
    TEST_ASSERT_EQUAL_UINT16(11u, app_log_used()); /* the marker, then 10 records */
    for (k = 0u; k < 10u; k++) {
        TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot((uint16_t)(k + 1u), &rec));
        TEST_ASSERT_EQUAL(APP_LOG_TYPE_COMPASS, rec.type);
        TEST_ASSERT_EQUAL_UINT16((uint16_t)(k * APP_LOG_DECIMATION), rec.index);
        TEST_ASSERT_EQUAL_UINT32(k + 1u, rec.seq);
        /* gyro at its offsets: the filter sits on the magnetometer azimuth */
        H_NEAR(0.0, tm_angle_diff(bam_deg(rec.value_bam), expect), 0.05);
    }
}

static void test_the_button_cycles_the_modes_with_their_leds_and_record_types(void)
{
    app_log_record_t rec;
    uint16_t first;
    harness_run(520u);
    press();
    TEST_ASSERT_EQUAL(APP_MODE_GYRO_AZIMUTH, app_measure_mode());
    TEST_ASSERT_TRUE(fake_hal.led[HAL_LED_RED]);
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_GREEN]);
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_BLUE]);
    harness_run(50u);
    first = first_of(APP_LOG_TYPE_GYRO_AZIMUTH);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(first, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_GYRO_AZIMUTH, rec.type);
    TEST_ASSERT_EQUAL_UINT16(0u, rec.index); /* a new run of this mode */
    H_NEAR(0.0, tm_angle_diff(bam_deg(rec.value_bam), 0.0), 0.01); /* starts at 0, at rest */

    g_acc[0] = 8192; /* tilted 30 deg about y: (sin 30, 0, cos 30) g */
    g_acc[2] = 14189;
    press();
    TEST_ASSERT_EQUAL(APP_MODE_TILT, app_measure_mode());
    TEST_ASSERT_TRUE(fake_hal.led[HAL_LED_BLUE]);
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_RED]);
    harness_run(30u);
    first = first_of(APP_LOG_TYPE_TILT);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(first, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_TILT, rec.type);
    H_NEAR(tm_atan2(8192.0, 14189.0) * 180.0 / TM_PI, bam_deg(rec.value_bam), 0.02);

    press();
    TEST_ASSERT_EQUAL(APP_MODE_COMPASS, app_measure_mode());
    TEST_ASSERT_TRUE(fake_hal.led[HAL_LED_GREEN]);
    TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_BLUE]);
}

static void test_a_full_log_stops_logging_but_not_measuring(void)
{
    uint32_t writes;
    uint32_t reads;
    while (app_log_append(APP_LOG_TYPE_TILT, 0u, 0u, 0u) == APP_LOG_OK) {
    }
    TEST_ASSERT_EQUAL(APP_LOG_FULL, app_log_status());
    harness_run(500u);
    writes = fake_drv.eeprom_writes;
    reads = fake_drv.imu_reads;
    harness_run(100u);
    TEST_ASSERT_EQUAL_UINT32(writes, fake_drv.eeprom_writes);
    TEST_ASSERT_EQUAL_UINT32(reads + 100u, fake_drv.imu_reads);
    TEST_ASSERT_EQUAL(APP_LOG_FULL, app_measure_log_status());
}

static void test_records_logged_on_battery_are_printed_by_o_over_usb(void)
{
    const char *out;
    harness_run(600u); /* rest + 100 compass samples: the marker and 10 records */
    fake_hal.usb_attached = true;
    harness_run(3u);
    TEST_ASSERT_EQUAL(APP_STATE_TERMINAL, app_state());
    out = harness_command("o\n", 'o');
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_EQUAL_UINT32(11u, harness_count_rows(out));
    /* the marker: written at the first rest sample, 10 ms after app_init at 5 ms */
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n0,0,power_up,,,15\r\n"));
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n1,1,compass,0,"));
    TEST_ASSERT_NOT_NULL(strstr(out, "\r\n10,10,compass,90,"));
}

static void test_each_power_up_writes_one_marker_before_its_records(void)
{
    app_log_record_t rec;
    uint16_t k;
    uint16_t markers = 0u;
    harness_run(520u); /* marker + 2 records */
    harness_power_cycle(false); /* time_ms from 0 again */
    harness_run(520u); /* marker + 2 records */
    TEST_ASSERT_EQUAL_UINT16(6u, app_log_used());
    for (k = 0u; k < 6u; k++) {
        TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(k, &rec));
        TEST_ASSERT_EQUAL_UINT32(k, rec.seq);
        if (rec.type == APP_LOG_TYPE_POWER_UP) {
            markers++;
            TEST_ASSERT_TRUE(k == 0u || k == 3u);
        }
    }
    TEST_ASSERT_EQUAL_UINT16(2u, markers);
    /* a USB plug-in and out is no power-up: no second marker */
    fake_hal.usb_attached = true;
    harness_run(3u);
    fake_hal.usb_attached = false;
    harness_run(520u);
    TEST_ASSERT_EQUAL_UINT16(8u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(6u, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_COMPASS, rec.type);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_start_up_calibrates_the_gyro_at_rest_with_a_blinking_green_led);
    RUN_TEST(test_the_compass_logs_every_tenth_sample_value);
    RUN_TEST(test_the_button_cycles_the_modes_with_their_leds_and_record_types);
    RUN_TEST(test_a_full_log_stops_logging_but_not_measuring);
    RUN_TEST(test_records_logged_on_battery_are_printed_by_o_over_usb);
    RUN_TEST(test_each_power_up_writes_one_marker_before_its_records);
    return UNITY_END();
}
