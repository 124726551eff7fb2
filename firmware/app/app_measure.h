/*
 * app_measure.h - battery operation (SYSTEM.md 3.1, 3.3).
 *
 * Start: the gyro offsets are calibrated at rest over APP_CMD_BATCH_SAMPLES
 * samples (1.8) while the green LED blinks (APP_MEASURE_BLINK_MS); these
 * offsets replace the stored gyro offsets for this run (RAM only). Then
 * the compass runs (green LED solid) and the button cycles
 * compass (green) -> gyro azimuth (red) -> tilt (blue) -> compass.
 *   compass:      generated chain `compass` (the complementary filter (4.8))
 *   gyro azimuth: chain `gyro_azimuth` (rectangle integration (2.9); it has no
 *                 magnetometer, so by the start rule it starts at 0 deg)
 *   tilt:         chain `tilt_mode` (z axis from the vertical (2.7))
 * Each chain's output `value` (a 16-bit binary angle) is what is logged; the
 * rest calibration is chain `gyro_offsets` (models/chains.py).
 * Every APP_LOG_DECIMATION-th sample value is appended to the EEPROM log
 * (app_log.h); the record's index is the sample number within the run of
 * that mode. Rationale: an EEPROM page write takes up to ~5 ms of the 10 ms
 * sample period, and 8160 slots at 10 records/s last 13.6 minutes.
 * A full log stops logging (the measurement goes on); the status is kept.
 */
#ifndef APP_MEASURE_H
#define APP_MEASURE_H

#include <stdbool.h>
#include <stdint.h>

#include "app_calstore.h"
#include "app_log.h"
#include "app_modes.h"

#define APP_LOG_DECIMATION 10u
#define APP_MEASURE_BLINK_MS 250u

typedef enum {
    APP_MEASURE_REST_CAL = 0, /* gyro offsets at rest */
    APP_MEASURE_RUN /* the three modes */
} app_measure_phase_t;

/* Start battery operation with the calibration in use (gyro offsets are
 * replaced by the rest calibration in this copy). */
void app_measure_start(const app_cal_t *cal, uint32_t now_ms);
/* One main-loop pass: button, LEDs, one sample when due. */
void app_measure_poll(bool sample_due, uint32_t now_ms);
void app_measure_stop(void);
app_measure_phase_t app_measure_phase(void);
app_mode_t app_measure_mode(void);
/* The last value computed (binary angle) and the last log status. */
uint16_t app_measure_last_value(void);
app_log_status_t app_measure_log_status(void);
/* The calibration in use, with the gyro offsets found at rest (once RUN). */
const app_cal_t *app_measure_cal(void);
/* Sensor read failures counted while running (the sample is skipped). */
uint16_t app_measure_read_errors(void);

#endif /* APP_MEASURE_H */
