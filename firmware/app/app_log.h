/*
 * app_log.h - typed measurement records in the EEPROM log area.
 *
 * Log area: APP_LOG_START_ADDR (0x00200, after the two calibration slots of
 * app_calstore.h) to the end of the CAT24M01 (0x1FFFF): 8160 slots of 16
 * bytes, 16 to a page, so a record never crosses a page boundary.
 *
 * Record (16 bytes, little-endian):
 *   0      type: the battery-mode measurement (APP_LOG_TYPE_*), 0xFF = erased
 *   1      format marker APP_LOG_FORMAT (0xA1)
 *   2..3   sample index within the measurement run (uint16, wraps)
 *   4..5   value: a 16-bit binary angle, 65536 = 360 deg (azimuth 0..360,
 *          device convention north = 180; tilt 0..180)
 *   6..9   sequence number (uint32), +1 per record, continued across restarts
 *   10..13 time, ms since start-up (hal_millis)
 *   14..15 CRC-16/CCITT-FALSE over bytes 0..13
 *
 * Records are appended in slot order from the start of the area. An append
 * counts its slot only once the EEPROM acknowledged the write; a failed
 * append leaves the slot to the next append, which writes it again, so the
 * firmware never leaves an erased slot below a written one. The end of the
 * log is found by a binary search for the first erased slot, checked by a
 * look at the APP_LOG_GAP_WINDOW slots from there: written slots among them
 * make that erased run a gap (an image written otherwise), and the search
 * goes on above it (up to APP_LOG_GAP_SEARCHES gaps). A gap shorter than the
 * window thus lies inside the used range and is counted by the readers
 * (`o`: gaps_skipped), and the next append goes after the last written
 * slot, never over one.
 * A record torn by a power loss during its write is not all 0xFF and fails
 * its CRC: app_log_read_slot says APP_LOG_SLOT_TORN, readers skip it, the
 * log goes on after it and every earlier record stays readable. When the
 * area is full, appends return APP_LOG_FULL and nothing is overwritten; `p`
 * (app_log_erase_step) empties it.
 *
 * Power-up marker: a record of type APP_LOG_TYPE_POWER_UP (index 0, value 0,
 * time_ms = hal_millis when written) precedes the first measurement record
 * after each power-up, so that time_ms, which restarts at 0 on each
 * power-up, can be told apart between runs.
 */
#ifndef APP_LOG_H
#define APP_LOG_H

#include <stdbool.h>
#include <stdint.h>

#include "drv_status.h"

#define APP_LOG_START_ADDR 0x00200UL
#define APP_LOG_END_ADDR 0x20000UL /* DRV_CAT24M01_SIZE_BYTES */
#define APP_LOG_RECORD_BYTES 16u
#define APP_LOG_SLOTS 8160u /* (END - START) / RECORD_BYTES */
#define APP_LOG_FORMAT 0xA1u

#define APP_LOG_TYPE_COMPASS 1u /* complementary-filter azimuth */
#define APP_LOG_TYPE_GYRO_AZIMUTH 2u /* gyro rectangle integration */
#define APP_LOG_TYPE_TILT 3u /* tilt from the vertical (2.7) */
#define APP_LOG_TYPE_POWER_UP 4u /* marker: the device was powered up (time_ms from 0 again) */

/* Slots the end-of-log search looks at after an erased slot (gaps shorter
 * than this are stepped over), the gaps it steps over at most, and the slots
 * looked back for the newest sequence number. */
#define APP_LOG_GAP_WINDOW 16u
#define APP_LOG_GAP_SEARCHES 8u
#define APP_LOG_SEQ_LOOKBACK 32u

typedef struct {
    uint8_t type;
    uint16_t index;
    uint16_t value_bam;
    uint32_t seq;
    uint32_t time_ms;
} app_log_record_t;

typedef enum {
    APP_LOG_OK = 0,
    APP_LOG_FULL, /* no free slot: logging stopped, nothing overwritten */
    APP_LOG_EEPROM_ERROR /* the EEPROM failed (the record may be torn) */
} app_log_status_t;

typedef enum {
    APP_LOG_SLOT_VALID = 0,
    APP_LOG_SLOT_ERASED,
    APP_LOG_SLOT_TORN, /* not erased, CRC, marker or type wrong */
    APP_LOG_SLOT_READ_ERROR
} app_log_slot_t;

/* Pure encode/decode (the tests use them too). */
void app_log_encode(const app_log_record_t *rec, uint8_t out[APP_LOG_RECORD_BYTES]);
app_log_slot_t app_log_decode(const uint8_t in[APP_LOG_RECORD_BYTES], app_log_record_t *rec);

/* Find the end of the log (see above: 13 + APP_LOG_GAP_WINDOW slot reads
 * for a log without gaps, at most APP_LOG_GAP_SEARCHES times that) and the
 * next sequence number (at most APP_LOG_SEQ_LOOKBACK more reads). */
drv_status_t app_log_open(void);
/* Write one record at the end; APP_LOG_OK only when the EEPROM acknowledged
 * it (then it counts), APP_LOG_EEPROM_ERROR leaves the slot for the next
 * append, APP_LOG_FULL writes nothing. */
app_log_status_t app_log_append(uint8_t type, uint16_t index, uint16_t value_bam, uint32_t time_ms);
/* A power-up happened (app_init): a marker is pending until
 * app_log_append_marker stores it. */
void app_log_power_up(void);
bool app_log_marker_pending(void);
app_log_status_t app_log_append_marker(uint32_t time_ms);
/* Slots in use (valid + torn + gaps); the next append goes to this slot. */
uint16_t app_log_used(void);
app_log_status_t app_log_status(void);
app_log_slot_t app_log_read_slot(uint16_t slot, app_log_record_t *rec);
/* Erase the whole memory, calibration slots included (drv_cat24m01_erase_all,
 * acknowledge polling), reopen. Blocks for all 512 page write cycles: not
 * for app_poll (`p` uses the steps below and app_calstore_erase_step). */
drv_status_t app_log_erase(void);

/* The log area erased in APP_LOG_ERASE_STEPS steps of APP_LOG_ERASE_STEP_BYTES,
 * one write cycle each, for `p` to run one step per app_poll. A step's bus
 * time: (1 + 2 + 32) bytes * 9 bits = 315 bits, 0.8 ms at the host's
 * 400 kHz and 3.2 ms at the PIC24's 100 kHz, plus the write cycle of up to
 * 5 ms finished by acknowledge polling: under the 10 ms sample period on
 * both (a whole page, 259 bytes, takes 5.8 ms on the bus at 400 kHz alone).
 * Step k erases the k-th part of the log area counted from its END, so the
 * log shrinks from its end (what is left is always a valid log: written
 * slots, then erased ones). The calibration slots are not part of it
 * (app_calstore_erase_step). After the last step the log is empty (next
 * sequence number 0, as app_log_open would find; app_log_open after an
 * interrupted erase finds the shorter log). */
#define APP_LOG_ERASE_STEP_BYTES 32u
#define APP_LOG_ERASE_STEPS 4080u /* (END - START) / STEP_BYTES */
drv_status_t app_log_erase_step(uint16_t step);
const char *app_log_type_name(uint8_t type);
const char *app_log_status_name(app_log_status_t st);

#endif /* APP_LOG_H */
