/* app.c - start-up and the main loop (see app.h). */
#include "app.h"

#include <stdbool.h>
#include <stdint.h>

#include "app_battery.h"
#include "app_calstore.h"
#include "app_cmd.h"
#include "app_fmt.h"
#include "app_log.h"
#include "app_measure.h"
#include "app_out.h"
#include "app_sensors.h"
#include "app_terminal.h"
#include "drv_status.h"
#include "hal.h"

static app_cal_t s_cal;
static app_cal_source_t s_cal_source;
static app_state_t s_state;
static app_battery_t s_battery;
static uint32_t s_battery_check_ms;

static void leds_off(void)
{
    hal_led_set(HAL_LED_GREEN, false);
    hal_led_set(HAL_LED_RED, false);
    hal_led_set(HAL_LED_BLUE, false);
}

static void banner_part(const char *part, drv_status_t st)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_str(&l, (st == DRV_OK) ? "INFO " : "ERR ");
    app_line_str(&l, part);
    app_line_char(&l, '=');
    app_line_str(&l, drv_status_name(st));
    (void)app_out_line(&l);
}

static void banner(void)
{
    const app_sensor_status_t *st = app_sensors_status();
    app_line_t l;
    (void)app_out_str("INFO inclino ready: commands a..p, s (print calibration), r (reset calibration), ? (help)");
    banner_part("iim42652", st->imu);
    banner_part("mmc5633", st->mmc);
    banner_part("bm1422", st->bm);
    banner_part("cat24m01", st->eeprom);
    app_line_begin(&l);
    if (s_cal_source == APP_CAL_SRC_EEPROM) {
        app_line_str(&l, "INFO calibration loaded from eeprom slot ");
        app_line_char(&l, (app_calstore_slot() == 0u) ? 'A' : 'B');
    } else {
        app_line_str(&l, "WARN calibration: ");
        app_line_str(&l, app_cal_source_name(s_cal_source));
        app_line_str(&l, ", using the generated defaults");
    }
    (void)app_out_line(&l);
    app_line_begin(&l);
    app_line_str(&l, "INFO battery_mv=");
    app_line_u32(&l, app_battery_mv_from_adc(hal_adc_battery()));
    app_line_str(&l, app_battery_charging() ? " charging=yes" : " charging=no");
    (void)app_out_line(&l);
    app_line_begin(&l);
    app_line_str(&l, "INFO log slots_used=");
    app_line_u32(&l, app_log_used());
    app_line_str(&l, " status=");
    app_line_str(&l, app_log_status_name(app_log_status()));
    (void)app_out_line(&l);
}

static void enter_terminal(void)
{
    app_measure_stop();
    leds_off();
    app_terminal_init();
    app_cmd_init(&s_cal, s_cal_source);
    s_state = APP_STATE_TERMINAL;
    banner();
}

static void enter_battery(void)
{
    app_cmd_abort();
    /* the calibration in use, with whatever the terminal changed */
    s_cal_source = app_cmd_cal_source();
    app_measure_start(&s_cal, hal_millis());
    app_battery_init(&s_battery);
    s_battery_check_ms = hal_millis();
    s_state = APP_STATE_BATTERY;
}

static void start_up(void)
{
    app_sensors_on();
    (void)app_log_open();
    s_cal_source = app_calstore_load(&s_cal);
    app_cmd_init(&s_cal, s_cal_source);
    if (hal_usb_attached()) {
        enter_terminal();
    } else {
        enter_battery();
    }
}

void app_init(void)
{
    app_out_init();
    hal_sample_timer_start(APP_SAMPLE_PERIOD_US);
    app_log_power_up(); /* hal_millis counts from 0 again: a marker goes before the next records */
    start_up();
}

static void low_power(void)
{
    app_measure_stop();
    leds_off();
    app_sensors_off();
    s_state = APP_STATE_LOW_POWER;
    hal_enter_low_power();
    /* woken by the button or USB */
    if (hal_usb_attached()) {
        start_up();
        return;
    }
    app_battery_init(&s_battery);
    if (!app_battery_check(&s_battery, app_battery_mv_from_adc(hal_adc_battery())) &&
        s_battery.last_mv >= APP_BATTERY_LOW_MV) {
        start_up();
    }
    /* still low: the next app_poll sleeps again */
}

void app_poll(void)
{
    const uint32_t now = hal_millis();
    bool due;
    hal_usb_cdc_task();
    due = hal_sample_due();
    switch (s_state) {
    case APP_STATE_TERMINAL:
        if (!hal_usb_attached()) {
            enter_battery();
            break;
        }
        app_terminal_poll();
        app_cmd_poll(due);
        break;
    case APP_STATE_BATTERY:
        if (hal_usb_attached()) {
            enter_terminal();
            break;
        }
        app_measure_poll(due, now);
        if ((uint32_t)(now - s_battery_check_ms) >= APP_BATTERY_CHECK_MS) {
            s_battery_check_ms = now;
            if (app_battery_check(&s_battery, app_battery_mv_from_adc(hal_adc_battery()))) {
                low_power();
            }
        }
        break;
    case APP_STATE_LOW_POWER:
    default:
        low_power();
        break;
    }
    app_out_drain();
}

app_state_t app_state(void)
{
    return s_state;
}
