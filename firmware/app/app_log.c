/* app_log.c - EEPROM measurement log (see app_log.h). */
#include "app_log.h"

#include "app_crc16.h"
#include "drv_cat24m01.h"

static uint16_t s_used;
static uint32_t s_next_seq;
static app_log_status_t s_status = APP_LOG_OK;
static bool s_marker_pending;

static void put16(uint8_t *b, uint8_t at, uint16_t v)
{
    b[at] = (uint8_t)(v & 0xFFu);
    b[at + 1u] = (uint8_t)(v >> 8u);
}

static void put32(uint8_t *b, uint8_t at, uint32_t v)
{
    put16(b, at, (uint16_t)(v & 0xFFFFu));
    put16(b, (uint8_t)(at + 2u), (uint16_t)(v >> 16u));
}

static uint16_t get16(const uint8_t *b, uint8_t at)
{
    return (uint16_t)((uint16_t)b[at] | (uint16_t)((uint16_t)b[at + 1u] << 8u));
}

static uint32_t get32(const uint8_t *b, uint8_t at)
{
    return (uint32_t)get16(b, at) | ((uint32_t)get16(b, (uint8_t)(at + 2u)) << 16u);
}

void app_log_encode(const app_log_record_t *rec, uint8_t out[APP_LOG_RECORD_BYTES])
{
    out[0] = rec->type;
    out[1] = (uint8_t)APP_LOG_FORMAT;
    put16(out, 2u, rec->index);
    put16(out, 4u, rec->value_bam);
    put32(out, 6u, rec->seq);
    put32(out, 10u, rec->time_ms);
    put16(out, 14u, app_crc16(out, 14u));
}

static bool valid_type(uint8_t t)
{
    return t == APP_LOG_TYPE_COMPASS || t == APP_LOG_TYPE_GYRO_AZIMUTH || t == APP_LOG_TYPE_TILT ||
           t == APP_LOG_TYPE_POWER_UP;
}

app_log_slot_t app_log_decode(const uint8_t in[APP_LOG_RECORD_BYTES], app_log_record_t *rec)
{
    uint8_t i;
    bool erased = true;
    for (i = 0u; i < APP_LOG_RECORD_BYTES; i++) {
        if (in[i] != 0xFFu) {
            erased = false;
        }
    }
    if (erased) {
        return APP_LOG_SLOT_ERASED;
    }
    if (in[1] != (uint8_t)APP_LOG_FORMAT || !valid_type(in[0]) ||
        app_crc16(in, 14u) != get16(in, 14u)) {
        return APP_LOG_SLOT_TORN;
    }
    rec->type = in[0];
    rec->index = get16(in, 2u);
    rec->value_bam = get16(in, 4u);
    rec->seq = get32(in, 6u);
    rec->time_ms = get32(in, 10u);
    return APP_LOG_SLOT_VALID;
}

static uint32_t slot_addr(uint16_t slot)
{
    return APP_LOG_START_ADDR + (uint32_t)slot * APP_LOG_RECORD_BYTES;
}

app_log_slot_t app_log_read_slot(uint16_t slot, app_log_record_t *rec)
{
    uint8_t buf[APP_LOG_RECORD_BYTES];
    if (slot >= APP_LOG_SLOTS) {
        return APP_LOG_SLOT_READ_ERROR;
    }
    if (drv_cat24m01_read(slot_addr(slot), buf, (uint16_t)APP_LOG_RECORD_BYTES) != DRV_OK) {
        return APP_LOG_SLOT_READ_ERROR;
    }
    return app_log_decode(buf, rec);
}

/* The first slot of [lo, hi) whose slot is erased while the one before it
 * is written (or lo), by bisection on single slots (13 reads at most):
 * exact for a log without gaps. */
static app_log_slot_t bisect(uint16_t lo, uint16_t hi, uint16_t *end)
{
    app_log_record_t rec;
    while (lo < hi) {
        const uint16_t mid = (uint16_t)(lo + (uint16_t)((uint16_t)(hi - lo) / 2u));
        const app_log_slot_t st = app_log_read_slot(mid, &rec);
        if (st == APP_LOG_SLOT_READ_ERROR) {
            return st;
        }
        if (st == APP_LOG_SLOT_ERASED) {
            hi = mid;
        } else {
            lo = (uint16_t)(mid + 1u);
        }
    }
    *end = lo;
    return APP_LOG_SLOT_VALID;
}

/* The first written slot of [slot, slot + APP_LOG_GAP_WINDOW), or slot +
 * the window (clipped to the area) when all are erased. */
static app_log_slot_t next_written(uint16_t slot, uint16_t *found)
{
    app_log_record_t rec;
    uint16_t k;
    for (k = 0u; k < APP_LOG_GAP_WINDOW && (uint16_t)(slot + k) < APP_LOG_SLOTS; k++) {
        const app_log_slot_t st = app_log_read_slot((uint16_t)(slot + k), &rec);
        if (st == APP_LOG_SLOT_READ_ERROR) {
            return st;
        }
        if (st != APP_LOG_SLOT_ERASED) {
            break;
        }
    }
    *found = (uint16_t)(slot + k);
    return APP_LOG_SLOT_VALID;
}

drv_status_t app_log_open(void)
{
    uint16_t lo = 0u;
    uint16_t end = 0u;
    uint16_t tries;
    app_log_record_t rec;
    uint16_t slot;

    s_next_seq = 0u;
    s_used = 0u;
    /* The end: bisection, then a look at the APP_LOG_GAP_WINDOW slots from
     * there. Written slots among them mean the erased run found is a gap
     * (an image written otherwise): the search goes on above it, for up to
     * APP_LOG_GAP_SEARCHES gaps. A log without gaps costs 13 + 16 slot
     * reads; any image at most APP_LOG_GAP_SEARCHES times that. */
    for (tries = 0u; tries <= APP_LOG_GAP_SEARCHES; tries++) {
        uint16_t found = 0u;
        if (bisect(lo, APP_LOG_SLOTS, &end) == APP_LOG_SLOT_READ_ERROR) {
            s_status = APP_LOG_EEPROM_ERROR;
            return DRV_ERR_BUS;
        }
        if (tries == APP_LOG_GAP_SEARCHES) {
            break; /* gaps enough: the end is this erased slot */
        }
        if (next_written(end, &found) == APP_LOG_SLOT_READ_ERROR) {
            s_status = APP_LOG_EEPROM_ERROR;
            return DRV_ERR_BUS;
        }
        if (found >= APP_LOG_SLOTS || found >= (uint16_t)(end + APP_LOG_GAP_WINDOW)) {
            break; /* erased from end on, as far as the window sees: the end */
        }
        lo = (uint16_t)(found + 1u); /* a gap [end, found): the log goes on */
    }
    s_used = end;
    /* the next sequence number follows the newest valid record (the search
     * for it stops after one window of torn or erased slots: bounded work) */
    for (slot = s_used; slot > 0u && (uint16_t)(s_used - slot) < APP_LOG_SEQ_LOOKBACK; slot--) {
        const app_log_slot_t st = app_log_read_slot((uint16_t)(slot - 1u), &rec);
        if (st == APP_LOG_SLOT_VALID) {
            s_next_seq = rec.seq + 1u;
            break;
        }
        if (st == APP_LOG_SLOT_READ_ERROR) {
            s_status = APP_LOG_EEPROM_ERROR;
            return DRV_ERR_BUS;
        }
    }
    if (s_next_seq < (uint32_t)s_used) {
        s_next_seq = s_used; /* no valid record near the end: every record's seq >= its slot */
    }
    s_status = (s_used >= APP_LOG_SLOTS) ? APP_LOG_FULL : APP_LOG_OK;
    return DRV_OK;
}

app_log_status_t app_log_append(uint8_t type, uint16_t index, uint16_t value_bam, uint32_t time_ms)
{
    uint8_t buf[APP_LOG_RECORD_BYTES];
    app_log_record_t rec;
    drv_status_t st;
    if (s_used >= APP_LOG_SLOTS) {
        s_status = APP_LOG_FULL;
        return s_status;
    }
    rec.type = type;
    rec.index = index;
    rec.value_bam = value_bam;
    rec.seq = s_next_seq;
    rec.time_ms = time_ms;
    app_log_encode(&rec, buf);
    st = drv_cat24m01_write(slot_addr(s_used), buf, (uint16_t)APP_LOG_RECORD_BYTES);
    /* the sequence number is spent either way: a gap in seq marks a record
     * that was not stored */
    s_next_seq++;
    if (st != DRV_OK) {
        /* Not acknowledged: the slot is not counted, the next append writes
         * the same slot again (over whatever torn bytes this one left), so
         * no erased slot is ever left below a written one. */
        s_status = APP_LOG_EEPROM_ERROR;
        return s_status;
    }
    s_used = (uint16_t)(s_used + 1u);
    s_status = (s_used >= APP_LOG_SLOTS) ? APP_LOG_FULL : APP_LOG_OK;
    return APP_LOG_OK;
}

void app_log_power_up(void)
{
    s_marker_pending = true;
}

bool app_log_marker_pending(void)
{
    return s_marker_pending;
}

app_log_status_t app_log_append_marker(uint32_t time_ms)
{
    const app_log_status_t st = app_log_append(APP_LOG_TYPE_POWER_UP, 0u, 0u, time_ms);
    if (st == APP_LOG_OK) {
        s_marker_pending = false;
    }
    return st;
}

uint16_t app_log_used(void)
{
    return s_used;
}

app_log_status_t app_log_status(void)
{
    return s_status;
}

drv_status_t app_log_erase(void)
{
    const drv_status_t st = drv_cat24m01_erase_all();
    if (st != DRV_OK) {
        s_status = APP_LOG_EEPROM_ERROR;
        return st;
    }
    return app_log_open();
}

drv_status_t app_log_erase_step(uint16_t step)
{
    drv_status_t st;
    if (step >= APP_LOG_ERASE_STEPS) {
        return DRV_ERR_RANGE;
    }
    st = drv_cat24m01_erase(APP_LOG_START_ADDR + (uint32_t)(APP_LOG_ERASE_STEPS - 1u - step) *
                                                     APP_LOG_ERASE_STEP_BYTES,
                            (uint16_t)APP_LOG_ERASE_STEP_BYTES);
    if (st != DRV_OK) {
        s_status = APP_LOG_EEPROM_ERROR;
        return st;
    }
    if (step == APP_LOG_ERASE_STEPS - 1u) {
        /* every step acknowledged: the log is empty. Not app_log_open: its
         * slot reads after this step's write cycle would pass the sample
         * period. */
        s_used = 0u;
        s_next_seq = 0u;
        s_status = APP_LOG_OK;
    }
    return DRV_OK;
}

const char *app_log_type_name(uint8_t type)
{
    switch (type) {
    case APP_LOG_TYPE_COMPASS:
        return "compass";
    case APP_LOG_TYPE_GYRO_AZIMUTH:
        return "gyro_azimuth";
    case APP_LOG_TYPE_TILT:
        return "tilt";
    case APP_LOG_TYPE_POWER_UP:
        return "power_up";
    default:
        return "unknown";
    }
}

const char *app_log_status_name(app_log_status_t st)
{
    switch (st) {
    case APP_LOG_OK:
        return "ok";
    case APP_LOG_FULL:
        return "full";
    case APP_LOG_EEPROM_ERROR:
        return "eeprom_error";
    default:
        return "unknown";
    }
}
