/*
 * app_cmd.h - the terminal commands (SYSTEM.md 3.2 and the additions below), run
 * a sample at a time.
 *
 * Every command that samples runs a generated chain (generated/inc_chains.h,
 * models/chains.py): a..n read the parts their chain needs, print one CSV row
 * per sample (columns = the chain's outputs) and, for a batch, its results.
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
 * Values are printed from their format (app_params.h): binary angles in
 * degrees with 2 decimals, binary-point counts with their fraction digits
 * (up to 4); after `x` (exact output) every value is the integer of its C type
 * (the Q integer or binary angle of generated/manifest.json), bit for bit what
 * the chain computed: the form the back-to-back tests read.
 *
 * The batch commands (a b c d f g h i k l) take APP_CMD_BATCH_SAMPLES
 * samples, one per sample-timer tick, with the red LED on from just before
 * the first sample to the last. a, b, f, g, k end with their chain's results
 * and store every parameter the chain writes (models/system.py wiring) in the
 * calibration block (app_calstore.h), saying which groups they wrote and
 * whether the design's path uses them; c, d, h, i, l print the parameters
 * they ran with and where each came from.
 * e, j, m, n stream until their letter comes again (app_terminal.h).
 * o prints the log (gaps and torn records skipped and counted), p erases
 * the whole EEPROM one write cycle per pass (app_erase.h: the log from its
 * end down, then the calibration in use written into the slot not in use
 * and read back before the other slot is erased; red LED on,
 * erased_pages=N progress lines), s prints the calibration (each parameter group's origin: default, command_<letter>,
 * host), r resets it to the generated defaults (one slot per pass, the
 * slot not in use first), ? lists the commands.
 * w takes "key=value" lines (key as in generated/manifest.json chains.params,
 * value the parameter's raw integer) and then "crc=XXXX" (CRC-16/CCITT-FALSE
 * over every key=value line with "\n"); any refused line or a CRC mismatch
 * stores nothing. t is processor-in-the-loop: each line is one raw sample
 * (the 12 channels of INC_RAW_NAMES, comma-separated), answered by lines
 * "<i>,<k>,<outputs from k>..." (exact integers) and "<i>,us,<chain time>";
 * a line "t" ends it.
 */
#ifndef APP_CMD_H
#define APP_CMD_H

#include <stdbool.h>
#include <stdint.h>

#include "app_calstore.h"

#define APP_CMD_BATCH_SAMPLES 500u /* design.toml [sampling] calibration_samples */
#define APP_CMD_DATA_LINE_MAX 96u /* the longest line `t` and `w` take */

/* The calibration in use (owned by the caller) and where it came from. */
void app_cmd_init(app_cal_t *cal, app_cal_source_t source);
app_cal_source_t app_cmd_cal_source(void);
/* Is c a command letter? */
bool app_cmd_exists(char c);
/* Does the running command take whole input lines (t, w)? Then every line
 * goes to app_cmd_line instead of being a command. */
bool app_cmd_takes_lines(void);
void app_cmd_line(const char *text);
/* Exact output (x) on? */
bool app_cmd_exact(void);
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
