/* app_measure.c - battery operation: rest calibration, modes, logging. */
#include "app_measure.h"

#include "drv_iim42652.h"
#include "drv_mmc5633.h"
#include "hal.h"
#include "inc_blocks.h"

#include "app_cmd.h"
#include "app_imu.h"

static app_cal_t s_cal;
static app_measure_phase_t s_phase;
static app_modes_t s_modes;
static uint16_t s_n; /* samples in this phase / mode run */
static bool s_fresh; /* the first sample of a mode run seeds the angles */
static uint32_t s_blink_ms;
static bool s_blink_on;
static uint16_t s_last_value;
static app_log_status_t s_log_status;
static uint16_t s_read_errors;
static inc_gyro_offset_accumulate_state_t s_gyr_acc;
static inc_comp_filter_state_t s_cf;
static inc_gyro_rect_state_t s_rect;

static void leds_off(void)
{
    hal_led_set(HAL_LED_GREEN, false);
    hal_led_set(HAL_LED_RED, false);
    hal_led_set(HAL_LED_BLUE, false);
}

static void mode_leds(void)
{
    leds_off();
    hal_led_set(app_modes_led(s_modes.mode), true);
}

static void begin_mode_run(void)
{
    s_n = 0u;
    s_fresh = true;
    inc_comp_filter_init(&s_cf);
    inc_gyro_rect_init(&s_rect);
    mode_leds();
}

void app_measure_start(const app_cal_t *cal, uint32_t now_ms)
{
    s_cal = *cal;
    s_phase = APP_MEASURE_REST_CAL;
    s_n = 0u;
    s_read_errors = 0u;
    s_last_value = 0u;
    s_log_status = app_log_status();
    inc_gyro_offset_accumulate_init(&s_gyr_acc);
    app_modes_init(&s_modes, hal_button_down(), now_ms);
    s_blink_ms = now_ms;
    s_blink_on = true;
    leds_off();
    hal_led_set(HAL_LED_GREEN, true);
}

void app_measure_stop(void)
{
    leds_off();
}

static void rest_sample(uint32_t now_ms)
{
    drv_iim42652_sample_t s;
    if (drv_iim42652_read(&s) != DRV_OK) {
        s_read_errors++;
        return;
    }
    if (app_log_marker_pending() && s_log_status != APP_LOG_FULL) {
        /* the power-up marker (app_log.h) before the first measurement
         * record: one write cycle after the IMU's SPI read, tried once per
         * rest sample until it is stored */
        s_log_status = app_log_append_marker(now_ms);
    }
    app_imu_gyro_accumulate(&s_gyr_acc, &s); /* (1.8) */
    s_n++;
    if (s_n >= APP_CMD_BATCH_SAMPLES) {
        app_imu_gyro_offsets(&s_gyr_acc, &s_cal.gyro); /* (1.8) */
        s_phase = APP_MEASURE_RUN;
        begin_mode_run();
    }
}

static void gyro_dps(const drv_iim42652_sample_t *s, int32_t *gz_dps)
{
    inc_gyro_offset_apply_out_t g;
    app_imu_gyro_cal(&s_cal.gyro, s, &g); /* (1.9) */
    *gz_dps = app_imu_gz_dps(&g);
}

static bool compass_value(const drv_iim42652_sample_t *s, uint16_t *value)
{
    drv_mmc5633_sample_t m;
    inc_mmc_calibrate_in_t min;
    inc_mmc_calibrate_out_t mout;
    inc_mmc_azimuth_in_t ain;
    inc_mmc_azimuth_out_t aout;
    inc_comp_filter_in_t cin;
    inc_comp_filter_out_t cout;
    int32_t gz;
    if (drv_mmc5633_measure(&m) != DRV_OK) {
        return false;
    }
    gyro_dps(s, &gz);
    min.mx_cnt = m.raw[0];
    min.my_cnt = m.raw[1];
    min.mz_cnt = m.raw[2];
    inc_mmc_calibrate_step(&s_cal.mmc, &min, &mout); /* (1.12) (1.22) */
    ain.mx_cnt = mout.mx_cal_cnt;
    ain.my_cnt = mout.my_cal_cnt;
    inc_mmc_azimuth_step(&ain, &aout); /* (2.12) */
    if (s_fresh) {
        /* start at the magnetometer azimuth (models/system.py initial_from) */
        s_cf.azimuth_deg = (uint32_t)aout.azimuth_deg << 16u;
        s_cf.mag_hold_deg = aout.azimuth_deg;
        s_cf.gz_hold_dps = gz;
    }
    cin.gz_dps = gz;
    cin.mag_azimuth_deg = aout.azimuth_deg;
    inc_comp_filter_step(&s_cf, &cin, &cout); /* (4.8) */
    /* BAM32 -> BAM16 rounded; the wrap at 360 deg is free */
    *value = (uint16_t)((uint32_t)(cout.azimuth_deg + 0x8000UL) >> 16u);
    return true;
}

static void gyro_value(const drv_iim42652_sample_t *s, uint16_t *value)
{
    inc_gyro_rect_in_t rin;
    inc_gyro_rect_out_t rout;
    gyro_dps(s, &rin.gz_dps);
    inc_gyro_rect_step(&s_rect, &rin, &rout); /* (2.8) (2.9), from 0 on entry */
    *value = (uint16_t)((uint32_t)(rout.azimuth_deg + 0x8000UL) >> 16u);
}

static void tilt_value(const drv_iim42652_sample_t *s, uint16_t *value)
{
    inc_accel_offset_apply_out_t a;
    app_imu_accel_cal(&s_cal.accel, s, &a); /* (1.5) */
    *value = app_imu_tilt(&a); /* (2.7) */
}

static void run_sample(uint32_t now_ms)
{
    drv_iim42652_sample_t s;
    uint16_t value = 0u;
    bool ok = true;
    if (drv_iim42652_read(&s) != DRV_OK) {
        s_read_errors++;
        return;
    }
    switch (s_modes.mode) {
    case APP_MODE_COMPASS:
        ok = compass_value(&s, &value);
        break;
    case APP_MODE_GYRO_AZIMUTH:
        gyro_value(&s, &value);
        break;
    case APP_MODE_TILT:
    default:
        tilt_value(&s, &value);
        break;
    }
    if (!ok) {
        s_read_errors++;
        return;
    }
    s_fresh = false;
    s_last_value = value;
    if ((uint16_t)(s_n % APP_LOG_DECIMATION) == 0u && s_log_status != APP_LOG_FULL) {
        s_log_status = app_log_append((uint8_t)s_modes.mode, s_n, value, now_ms);
    }
    s_n++;
}

void app_measure_poll(bool sample_due, uint32_t now_ms)
{
    if (s_phase == APP_MEASURE_REST_CAL) {
        if ((uint32_t)(now_ms - s_blink_ms) >= APP_MEASURE_BLINK_MS) {
            s_blink_ms = now_ms;
            s_blink_on = !s_blink_on;
            hal_led_set(HAL_LED_GREEN, s_blink_on);
        }
        /* keep the debouncer current; presses during calibration do nothing */
        (void)app_modes_update(&s_modes, hal_button_down(), now_ms);
        s_modes.mode = APP_MODE_COMPASS;
        if (sample_due) {
            rest_sample(now_ms);
        }
        return;
    }
    if (app_modes_update(&s_modes, hal_button_down(), now_ms)) {
        begin_mode_run();
    }
    if (sample_due) {
        run_sample(now_ms);
    }
}

app_measure_phase_t app_measure_phase(void)
{
    return s_phase;
}

app_mode_t app_measure_mode(void)
{
    return s_modes.mode;
}

uint16_t app_measure_last_value(void)
{
    return s_last_value;
}

app_log_status_t app_measure_log_status(void)
{
    return s_log_status;
}

const inc_gyro_offset_apply_params_t *app_measure_gyro_offsets(void)
{
    return &s_cal.gyro;
}

uint16_t app_measure_read_errors(void)
{
    return s_read_errors;
}
