/* app_measure.c - battery operation: rest calibration, modes, logging.
 * Every value comes from a generated chain (models/chains.py). */
#include "app_measure.h"

#include "app_params.h"
#include "app_sample.h"
#include "hal.h"

#include "app_cmd.h"

static app_cal_t s_cal;
static app_measure_phase_t s_phase;
static app_modes_t s_modes;
static uint16_t s_n; /* samples in this phase / mode run */
static uint32_t s_blink_ms;
static bool s_blink_on;
static uint16_t s_last_value;
static app_log_status_t s_log_status;
static uint16_t s_read_errors;
static inc_raw_t s_raw;
static inc_chain_state_any_t s_state;
static inc_chain_out_any_t s_out;

/* the chain of each mode; its one output `value` is logged */
static const inc_chain_t *mode_chain(app_mode_t mode)
{
    switch (mode) {
    case APP_MODE_COMPASS:
        return &INC_CHAIN_COMPASS;
    case APP_MODE_GYRO_AZIMUTH:
        return &INC_CHAIN_GYRO_AZIMUTH;
    case APP_MODE_TILT:
    default:
        return &INC_CHAIN_TILT_MODE;
    }
}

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
    inc_chain_init(mode_chain(s_modes.mode)->id, &s_state); /* started by the start rule */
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
    inc_chain_init(INC_CHAIN_GYRO_OFFSETS.id, &s_state);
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

static bool read_sample(const inc_chain_t *c)
{
    const char *part = "";
    if (app_sample_read(c->sensors, &s_raw, &part) != DRV_OK) {
        s_read_errors++;
        return false;
    }
    return true;
}

static void rest_sample(uint32_t now_ms)
{
    const inc_chain_t *c = &INC_CHAIN_GYRO_OFFSETS;
    inc_chain_result_any_t res;
    if (!read_sample(c)) {
        return;
    }
    if (app_log_marker_pending() && s_log_status != APP_LOG_FULL) {
        /* the power-up marker (app_log.h) before the first measurement
         * record: one write cycle after the IMU's SPI read, tried once per
         * rest sample until it is stored */
        s_log_status = app_log_append_marker(now_ms);
    }
    inc_chain_step(c->id, &s_state, &s_cal.params, &s_raw, &s_out); /* (1.8) */
    s_n++;
    if (s_n >= APP_CMD_BATCH_SAMPLES) {
        /* the offsets into this run's parameters (RAM only, not stored) */
        inc_chain_finish(c->id, &s_state, &s_cal.params, &res); /* (1.8) */
        s_phase = APP_MEASURE_RUN;
        begin_mode_run();
    }
}

static void run_sample(uint32_t now_ms)
{
    const inc_chain_t *c = mode_chain(s_modes.mode);
    uint16_t value;
    if (!read_sample(c)) {
        return;
    }
    inc_chain_step(c->id, &s_state, &s_cal.params, &s_raw, &s_out);
    value = (uint16_t)(app_value_bits(&s_out, c->outputs[0].offset, c->outputs[0].ctype) &
                       0xFFFFu);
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

const app_cal_t *app_measure_cal(void)
{
    return &s_cal;
}

uint16_t app_measure_read_errors(void)
{
    return s_read_errors;
}
