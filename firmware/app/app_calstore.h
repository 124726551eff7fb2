/*
 * app_calstore.h - the calibrations computed on the device, kept in the EEPROM.
 *
 * EEPROM layout (CAT24M01, 131,072 bytes, 512 pages of 256 bytes):
 *   0x00000..0x000FF  page 0: calibration slot A
 *   0x00100..0x001FF  page 1: calibration slot B
 *   0x00200..0x1FFFF  pages 2..511: the measurement log (app_log.h)
 * Two slots: a save goes to the slot not holding the newest valid block,
 * with generation + 1, so a power loss while saving leaves the previous
 * calibration readable. Load takes the valid slot of the newer generation.
 * A slot is never erased or invalidated while it holds the only copy of the
 * calibration in use (reset and `p`'s steps below keep that order).
 *
 * Calibration block (APP_CAL_BLOCK_BYTES, little-endian): the whole parameter
 * set of the generated chains (inc_params_t, generated/inc_chain_types.h) and
 * where each instance's parameters came from.
 *   0..3   magic "INCC"
 *   4      layout version (APP_CAL_VERSION)
 *   5      0 (reserved)
 *   6..7   generation, uint16, wraps (newer = (int16)(a - b) > 0)
 *   8..9   INC_PARAMS_LAYOUT: the generated parameter layout (keys, types,
 *          formats); a block of another layout (another design) is refused
 *   10..11 APP_CAL_PAYLOAD_BYTES
 *   12..   origin of each parameter group (INC_PARAM_GROUPS order): 0 the
 *          generated defaults, else the command letter that set it ('a', 'b',
 *          'f', 'g', 'k' computed on the device, 'w' written by the host)
 *   ..     every parameter in INC_PARAMS order, little-endian, its C type's size
 *   last 2 CRC-16/CCITT-FALSE (app_crc16.h) over everything before it
 */
#ifndef APP_CALSTORE_H
#define APP_CALSTORE_H

#include <stdint.h>

#include "drv_status.h"
#include "inc_chains.h"

#define APP_CAL_SLOT_A_ADDR 0x00000UL
#define APP_CAL_SLOT_B_ADDR 0x00100UL
#define APP_CAL_AREA_END 0x00200UL /* the log starts here */
#define APP_CAL_VERSION 2u
#define APP_CAL_HEADER_BYTES 12u
#define APP_CAL_PAYLOAD_BYTES (INC_PARAM_GROUP_COUNT + INC_PARAMS_BYTES)
#define APP_CAL_BLOCK_BYTES (APP_CAL_HEADER_BYTES + APP_CAL_PAYLOAD_BYTES + 2u)

/* where a parameter group's values came from */
#define APP_CAL_ORIGIN_DEFAULT 0u /* the generated defaults */
#define APP_CAL_ORIGIN_HOST 'w' /* written by the host (inclino device calibrate) */

typedef struct {
    inc_params_t params;
    uint8_t origin[INC_PARAM_GROUP_COUNT]; /* APP_CAL_ORIGIN_* or a command letter */
} app_cal_t;

typedef enum {
    APP_CAL_SRC_EEPROM = 0, /* a valid block was loaded */
    APP_CAL_SRC_NONE, /* no block stored: defaults */
    APP_CAL_SRC_CORRUPT, /* a block was there but its CRC/version failed: defaults */
    APP_CAL_SRC_OTHER_LAYOUT, /* a valid block of another design's parameters: defaults */
    APP_CAL_SRC_READ_ERROR /* the EEPROM did not answer: defaults */
} app_cal_source_t;

/* What a slot holds. */
typedef enum {
    APP_CAL_SLOT_VALID = 0,
    APP_CAL_SLOT_EMPTY, /* no magic (erased or reset) */
    APP_CAL_SLOT_BAD_CRC,
    APP_CAL_SLOT_BAD_VERSION,
    APP_CAL_SLOT_BAD_LAYOUT, /* valid, but of another parameter layout (design) */
    APP_CAL_SLOT_READ_ERROR
} app_cal_slot_state_t;

/* The generated defaults, every origin APP_CAL_ORIGIN_DEFAULT. */
void app_cal_defaults(app_cal_t *cal);
/* Block <-> struct (pure; used by load/save and the tests). */
void app_cal_encode(const app_cal_t *cal, uint16_t generation, uint8_t block[APP_CAL_BLOCK_BYTES]);
app_cal_slot_state_t app_cal_decode(const uint8_t block[APP_CAL_BLOCK_BYTES], app_cal_t *cal,
                                    uint16_t *generation);

/* Read both slots; fills *cal with the newest valid block or the defaults. */
app_cal_source_t app_calstore_load(app_cal_t *cal);
/* Write *cal to the other slot with the next generation (then it is the
 * newest); reads it back and checks it. */
drv_status_t app_calstore_save(const app_cal_t *cal);
/* The same in two passes, each inside a sample period: the write (one page,
 * up to the 5 ms write cycle) and the read-back that makes it the slot in use. */
drv_status_t app_calstore_save_start(const app_cal_t *cal);
drv_status_t app_calstore_save_finish(void);
/* Invalidate both slots (their magic overwritten with 0xFF) in
 * APP_CAL_RESET_STEPS steps of one write cycle each (`r` runs one per
 * app_poll): step 0 the slot not in use, step 1 the slot in use, so a power
 * loss between them leaves the calibration that was in use, never an older
 * one. app_calstore_reset runs both. */
#define APP_CAL_RESET_STEPS 2u
drv_status_t app_calstore_reset_step(uint8_t step);
drv_status_t app_calstore_reset(void);

/* `p`'s part: the two calibration pages in steps of one write cycle each
 * (app_calstore_erase_steps(keep) of them). keep = the calibration in use
 * when it came from the EEPROM: step 0 writes it into the slot not in use
 * (generation + 1, app_calstore_save_start), step 1 reads it back
 * (app_calstore_save_finish: then it is the one in use), steps 2..9 erase
 * the page of the slot that held it, in parts of 32 bytes from the magic on.
 * keep = NULL (nothing stored is in use): slot A's page, then B's. At every
 * point a power loss leaves the calibration in use loadable (the old block
 * until the new one is verified, the new one from then on); a failed step
 * leaves the old slot untouched. */
#define APP_CAL_ERASE_STEP_BYTES 32u
#define APP_CAL_PAGE_ERASE_STEPS 8u /* 256 / APP_CAL_ERASE_STEP_BYTES */
uint16_t app_calstore_erase_steps(const app_cal_t *keep);
drv_status_t app_calstore_erase_step(uint16_t step, const app_cal_t *keep);
/* After load/save: the slot index in use (0 = A, 1 = B, 0xFF none), its generation,
 * and the state of each slot seen by the last load. */
uint8_t app_calstore_slot(void);
uint16_t app_calstore_generation(void);
app_cal_slot_state_t app_calstore_slot_state(uint8_t slot);
const char *app_cal_source_name(app_cal_source_t src);
const char *app_cal_slot_state_name(app_cal_slot_state_t st);

#endif /* APP_CALSTORE_H */
