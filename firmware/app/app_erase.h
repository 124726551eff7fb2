/*
 * app_erase.h - `p`: the whole CAT24M01 erased in steps of one write cycle,
 * without ever losing the calibration in use.
 *
 * Steps 0 .. APP_LOG_ERASE_STEPS - 1: the log area from its end down
 * (app_log_erase_step: what is left is always a valid, shorter log). Then
 * the calibration pages (app_calstore_erase_step): with keep (the
 * calibration in use, when it came from the EEPROM) it is first written
 * into the slot not in use and read back, and only then is the page of the
 * slot that held it erased; without keep both pages are erased. A power
 * loss at any byte of any step leaves the calibration in use loadable
 * (firmware/test/test_powerloss.c cuts after every byte).
 */
#ifndef APP_ERASE_H
#define APP_ERASE_H

#include <stdbool.h>
#include <stdint.h>

#include "app_calstore.h"
#include "drv_status.h"

/* The number of steps for this keep (NULL or the calibration to keep). */
uint16_t app_erase_steps(const app_cal_t *keep);
/* Step `step` (0 .. app_erase_steps(keep) - 1): one EEPROM write cycle. */
drv_status_t app_erase_step(uint16_t step, const app_cal_t *keep);
/* True for the steps of the calibration part (the first one of them writes
 * the calibration in use into its new slot). */
bool app_erase_step_is_calibration(uint16_t step);

#endif /* APP_ERASE_H */
