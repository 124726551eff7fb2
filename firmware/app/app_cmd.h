/*
 * app_cmd.h - the terminal commands (SYSTEM.md 3.2), run a sample at a time.
 *
 * Output of every command (lines end "\r\n"):
 *   BEGIN <letter> <name> samples=500        (streams: "stream stop=<letter>")
 *   <CSV header naming the columns>          (sampling commands and `o`)
 *   <one CSV line per sample>                first column i = sample index
 *   <key=value result lines>
 *   dropped_lines=N                          sample lines lost to a full ring
 *   END <letter>
 * A sensor failure ends the command early with
 *   ERR <part> <DRV_ERR_...> at sample i     before END (nothing is stored).
 *
 * Units and formats of the columns: raw = the sensor's counts; *_hi, *_cal
 * = counts after calibration, printed exactly from their Q format
 * (MMC sQ13.2 with 2 decimals, BM sQ14.1 with 1, accel whole counts,
 * gyro sQ15.16 with 3); *_deg = degrees with 2 decimals from the binary
 * angle (azimuths 0..360 device convention north = 180, tilt 0..180).
 *
 * The batch commands (a b c d f g h i k l) take APP_CMD_BATCH_SAMPLES
 * samples, one per sample-timer tick, with the red LED on from just before
 * the first sample to the last. a, b, f, g, k store their result in the
 * calibration block (app_calstore.h) and say `stored=yes` (or the error).
 * e, j, m, n stream until their letter comes again (app_terminal.h).
 * o prints the log (gaps and torn records skipped and counted), p erases
 * the whole EEPROM one write cycle per pass (app_erase.h: the log from its
 * end down, then the calibration in use written into the slot not in use
 * and read back before the other slot is erased; red LED on,
 * erased_pages=N progress lines), s prints the calibration in use, r resets
 * the stored calibration to the generated defaults (one slot per pass, the
 * slot not in use first).
 */
#ifndef APP_CMD_H
#define APP_CMD_H

#include <stdbool.h>
#include <stdint.h>

#include "app_calstore.h"

#define APP_CMD_BATCH_SAMPLES 500u /* design.toml [sampling] calibration_samples */

/* The calibration in use (owned by the caller) and where it came from. */
void app_cmd_init(app_cal_t *cal, app_cal_source_t source);
app_cal_source_t app_cmd_cal_source(void);
/* Start command c (a command letter, nothing running). */
void app_cmd_start(char c);
/* The running command's letter, '\0' when idle. */
char app_cmd_running(void);
/* True while a started command has not printed its BEGIN yet. */
bool app_cmd_begin_pending(void);
bool app_cmd_is_stream(char c);
/* Ask the running stream to finish (its END follows). */
void app_cmd_stop(void);
/* Advance the running command; sample_due = one sample-timer tick. */
void app_cmd_poll(bool sample_due);
/* Abandon whatever runs (USB gone): LED off, nothing printed. */
void app_cmd_abort(void);

#endif /* APP_CMD_H */
