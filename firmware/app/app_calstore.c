/* app_calstore.c - calibration block in the EEPROM (see app_calstore.h). */
#include "app_calstore.h"

#include <stdbool.h>
#include <stddef.h>

#include "app_crc16.h"
#include "drv_cat24m01.h"
#include "app_params.h"

#define APP_CAL_NO_SLOT 0xFFu

static const uint8_t k_magic[4] = {0x49u, 0x4Eu, 0x43u, 0x43u}; /* "INCC" */
static const uint32_t k_slot_addr[2] = {APP_CAL_SLOT_A_ADDR, APP_CAL_SLOT_B_ADDR};

static uint8_t s_slot = APP_CAL_NO_SLOT;
static uint16_t s_generation;
static app_cal_slot_state_t s_slot_state[2] = {APP_CAL_SLOT_EMPTY, APP_CAL_SLOT_EMPTY};

/* the block must fit the page of its slot */
typedef char app_cal_block_fits_a_page[(APP_CAL_BLOCK_BYTES <= DRV_CAT24M01_PAGE_BYTES) ? 1 : -1];

void app_cal_defaults(app_cal_t *cal)
{
    uint8_t g;
    inc_params_defaults(&cal->params);
    for (g = 0u; g < INC_PARAM_GROUP_COUNT; g++) {
        cal->origin[g] = APP_CAL_ORIGIN_DEFAULT;
    }
}

static void put16(uint8_t *b, uint16_t pos, uint16_t v)
{
    b[pos] = (uint8_t)(v & 0xFFu);
    b[pos + 1u] = (uint8_t)(v >> 8u);
}

static uint16_t get16(const uint8_t *b, uint16_t pos)
{
    return (uint16_t)((uint16_t)b[pos] | (uint16_t)((uint16_t)b[pos + 1u] << 8u));
}

void app_cal_encode(const app_cal_t *cal, uint16_t generation, uint8_t block[APP_CAL_BLOCK_BYTES])
{
    uint8_t i;
    for (i = 0u; i < 4u; i++) {
        block[i] = k_magic[i];
    }
    block[4] = (uint8_t)APP_CAL_VERSION;
    block[5] = 0u;
    put16(block, 6u, generation);
    put16(block, 8u, INC_PARAMS_LAYOUT);
    put16(block, 10u, (uint16_t)APP_CAL_PAYLOAD_BYTES);
    for (i = 0u; i < INC_PARAM_GROUP_COUNT; i++) {
        block[APP_CAL_HEADER_BYTES + i] = cal->origin[i];
    }
    app_params_pack(&cal->params, &block[APP_CAL_HEADER_BYTES + INC_PARAM_GROUP_COUNT]);
    put16(block, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u),
          app_crc16(block, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u)));
}

app_cal_slot_state_t app_cal_decode(const uint8_t block[APP_CAL_BLOCK_BYTES], app_cal_t *cal,
                                    uint16_t *generation)
{
    uint8_t i;
    for (i = 0u; i < 4u; i++) {
        if (block[i] != k_magic[i]) {
            return APP_CAL_SLOT_EMPTY;
        }
    }
    if (block[4] != (uint8_t)APP_CAL_VERSION ||
        get16(block, 10u) != (uint16_t)APP_CAL_PAYLOAD_BYTES) {
        return APP_CAL_SLOT_BAD_VERSION; /* another version: its CRC is elsewhere */
    }
    if (app_crc16(block, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u)) !=
        get16(block, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u))) {
        return APP_CAL_SLOT_BAD_CRC;
    }
    if (get16(block, 8u) != INC_PARAMS_LAYOUT) {
        return APP_CAL_SLOT_BAD_LAYOUT;
    }
    *generation = get16(block, 6u);
    for (i = 0u; i < INC_PARAM_GROUP_COUNT; i++) {
        cal->origin[i] = block[APP_CAL_HEADER_BYTES + i];
    }
    app_params_unpack(&cal->params, &block[APP_CAL_HEADER_BYTES + INC_PARAM_GROUP_COUNT]);
    return APP_CAL_SLOT_VALID;
}

static bool newer(uint16_t a, uint16_t b)
{
    const uint16_t d = (uint16_t)(a - b);
    return d != 0u && d < 0x8000u;
}

app_cal_source_t app_calstore_load(app_cal_t *cal)
{
    uint8_t block[APP_CAL_BLOCK_BYTES];
    app_cal_t cand[2];
    uint16_t gen[2] = {0u, 0u};
    uint8_t i;
    bool any_corrupt = false;
    bool any_read_error = false;
    bool any_other_layout = false;

    app_cal_defaults(cal);
    s_slot = APP_CAL_NO_SLOT;
    s_generation = 0u;
    for (i = 0u; i < 2u; i++) {
        if (drv_cat24m01_read(k_slot_addr[i], block, (uint16_t)APP_CAL_BLOCK_BYTES) != DRV_OK) {
            s_slot_state[i] = APP_CAL_SLOT_READ_ERROR;
            any_read_error = true;
            continue;
        }
        s_slot_state[i] = app_cal_decode(block, &cand[i], &gen[i]);
        if (s_slot_state[i] == APP_CAL_SLOT_BAD_CRC || s_slot_state[i] == APP_CAL_SLOT_BAD_VERSION) {
            any_corrupt = true;
        }
        if (s_slot_state[i] == APP_CAL_SLOT_BAD_LAYOUT) {
            any_other_layout = true;
        }
    }
    for (i = 0u; i < 2u; i++) {
        if (s_slot_state[i] != APP_CAL_SLOT_VALID) {
            continue;
        }
        if (s_slot == APP_CAL_NO_SLOT || newer(gen[i], s_generation)) {
            s_slot = i;
            s_generation = gen[i];
        }
    }
    if (s_slot != APP_CAL_NO_SLOT) {
        *cal = cand[s_slot];
        return APP_CAL_SRC_EEPROM;
    }
    if (any_read_error) {
        return APP_CAL_SRC_READ_ERROR;
    }
    if (any_other_layout && !any_corrupt) {
        return APP_CAL_SRC_OTHER_LAYOUT;
    }
    return any_corrupt ? APP_CAL_SRC_CORRUPT : APP_CAL_SRC_NONE;
}

/* the save in progress: written, not yet read back */
static uint8_t s_pending[APP_CAL_BLOCK_BYTES];
static uint8_t s_pending_slot = APP_CAL_NO_SLOT;
static uint16_t s_pending_gen;

/* The slot a save goes to: not the one holding the newest block. */
static uint8_t save_target(void)
{
    return (s_slot == 0u) ? 1u : 0u;
}

drv_status_t app_calstore_save_start(const app_cal_t *cal)
{
    const uint8_t target = save_target();
    const uint16_t gen = (s_slot == APP_CAL_NO_SLOT) ? 1u : (uint16_t)(s_generation + 1u);
    drv_status_t st;

    app_cal_encode(cal, gen, s_pending);
    s_pending_slot = APP_CAL_NO_SLOT;
    st = drv_cat24m01_write(k_slot_addr[target], s_pending, (uint16_t)APP_CAL_BLOCK_BYTES);
    if (st != DRV_OK) {
        s_slot_state[target] = APP_CAL_SLOT_READ_ERROR;
        return st;
    }
    s_pending_slot = target;
    s_pending_gen = gen;
    return DRV_OK;
}

drv_status_t app_calstore_save_finish(void)
{
    uint8_t check[APP_CAL_BLOCK_BYTES];
    const uint8_t target = s_pending_slot;
    drv_status_t st;
    uint16_t i;

    if (target == APP_CAL_NO_SLOT) {
        return DRV_ERR_BUS; /* nothing written to finish */
    }
    s_pending_slot = APP_CAL_NO_SLOT;
    st = drv_cat24m01_read(k_slot_addr[target], check, (uint16_t)APP_CAL_BLOCK_BYTES);
    if (st != DRV_OK) {
        return st;
    }
    for (i = 0u; i < APP_CAL_BLOCK_BYTES; i++) {
        if (check[i] != s_pending[i]) {
            s_slot_state[target] = APP_CAL_SLOT_BAD_CRC;
            return DRV_ERR_BUS; /* read back differs from what was written */
        }
    }
    s_slot = target;
    s_generation = s_pending_gen;
    s_slot_state[target] = APP_CAL_SLOT_VALID;
    return DRV_OK;
}

drv_status_t app_calstore_save(const app_cal_t *cal)
{
    const drv_status_t st = app_calstore_save_start(cal);
    return (st == DRV_OK) ? app_calstore_save_finish() : st;
}

/* Slot i's magic overwritten with 0xFF: one write cycle of 4 bytes. */
static drv_status_t invalidate(uint8_t i)
{
    static const uint8_t erased[4] = {0xFFu, 0xFFu, 0xFFu, 0xFFu};
    const drv_status_t st = drv_cat24m01_write(k_slot_addr[i], erased, 4u);
    if (st == DRV_OK) {
        s_slot_state[i] = APP_CAL_SLOT_EMPTY;
    }
    return st;
}

drv_status_t app_calstore_reset_step(uint8_t step)
{
    drv_status_t st;
    if (step >= APP_CAL_RESET_STEPS) {
        return DRV_ERR_RANGE;
    }
    if (step == 0u) {
        /* the slot not in use (older or empty) first: a cut before step 1
         * leaves the calibration in use, never an older one */
        return invalidate(save_target());
    }
    st = invalidate((s_slot == APP_CAL_NO_SLOT) ? 1u : s_slot);
    if (st == DRV_OK) {
        s_slot = APP_CAL_NO_SLOT;
        s_generation = 0u;
    }
    return st;
}

drv_status_t app_calstore_reset(void)
{
    uint8_t step;
    for (step = 0u; step < APP_CAL_RESET_STEPS; step++) {
        const drv_status_t st = app_calstore_reset_step(step);
        if (st != DRV_OK) {
            return st;
        }
    }
    return DRV_OK;
}

uint16_t app_calstore_erase_steps(const app_cal_t *keep)
{
    return (keep != NULL) ? (uint16_t)(2u + APP_CAL_PAGE_ERASE_STEPS)
                          : (uint16_t)(2u * APP_CAL_PAGE_ERASE_STEPS);
}

/* Part `part` (0..7, from the page start, magic first) of slot i's page. */
static drv_status_t erase_part(uint8_t i, uint16_t part)
{
    const drv_status_t st =
        drv_cat24m01_erase(k_slot_addr[i] + (uint32_t)part * APP_CAL_ERASE_STEP_BYTES,
                           (uint16_t)APP_CAL_ERASE_STEP_BYTES);
    if (st == DRV_OK) {
        s_slot_state[i] = APP_CAL_SLOT_EMPTY;
        if (s_slot == i) {
            s_slot = APP_CAL_NO_SLOT;
            s_generation = 0u;
        }
    }
    return st;
}

drv_status_t app_calstore_erase_step(uint16_t step, const app_cal_t *keep)
{
    if (step >= app_calstore_erase_steps(keep)) {
        return DRV_ERR_RANGE;
    }
    if (keep == NULL) {
        /* nothing stored is in use: slot A's page, then slot B's */
        return erase_part((uint8_t)(step / APP_CAL_PAGE_ERASE_STEPS),
                          (uint16_t)(step % APP_CAL_PAGE_ERASE_STEPS));
    }
    if (step == 0u) {
        return app_calstore_save_start(keep); /* into the slot not in use */
    }
    if (step == 1u) {
        return app_calstore_save_finish(); /* read back: now the newest, in use */
    }
    /* the slot that held it before, only now */
    return erase_part(save_target(), (uint16_t)(step - 2u));
}

uint8_t app_calstore_slot(void)
{
    return s_slot;
}

uint16_t app_calstore_generation(void)
{
    return s_generation;
}

app_cal_slot_state_t app_calstore_slot_state(uint8_t slot)
{
    return (slot < 2u) ? s_slot_state[slot] : APP_CAL_SLOT_EMPTY;
}

const char *app_cal_source_name(app_cal_source_t src)
{
    switch (src) {
    case APP_CAL_SRC_EEPROM:
        return "eeprom";
    case APP_CAL_SRC_NONE:
        return "defaults_none_stored";
    case APP_CAL_SRC_CORRUPT:
        return "defaults_stored_block_corrupt";
    case APP_CAL_SRC_READ_ERROR:
        return "defaults_eeprom_read_error";
    case APP_CAL_SRC_OTHER_LAYOUT:
        return "defaults_stored_block_of_another_design";
    default:
        return "unknown";
    }
}

const char *app_cal_slot_state_name(app_cal_slot_state_t st)
{
    switch (st) {
    case APP_CAL_SLOT_VALID:
        return "valid";
    case APP_CAL_SLOT_EMPTY:
        return "empty";
    case APP_CAL_SLOT_BAD_CRC:
        return "bad_crc";
    case APP_CAL_SLOT_BAD_VERSION:
        return "bad_version";
    case APP_CAL_SLOT_BAD_LAYOUT:
        return "other_layout";
    case APP_CAL_SLOT_READ_ERROR:
        return "read_error";
    default:
        return "unknown";
    }
}
