/*
 * eva_log.c - Frama-C Eva driver of the log reader (firmware/app/app_log.c:
 * app_log_decode, app_log_open's search, app_log_read_slot of any slot, and
 * an append after it), run by `inclino prove` with the sources eva_log.deps
 * lists.
 *
 * The EEPROM gives fully unknown bytes for every read and any status, and
 * any status for a write. An alarm counts unless eva_log.explained gives the
 * reason it cannot occur.
 * eva-option: -eva-split-return=auto
 */
#include "__fc_builtin.h"
#include <stdint.h>

#include "app_log.h"
#include "drv_cat24m01.h"

static drv_status_t any_status(void)
{
    return (drv_status_t)Frama_C_interval((int)DRV_OK, (int)DRV_ERR_SATURATED);
}

drv_status_t drv_cat24m01_read(uint32_t addr, uint8_t *buf, uint16_t len)
{
    (void)addr;
    Frama_C_make_unknown((char *)buf, len);
    return any_status();
}

drv_status_t drv_cat24m01_write(uint32_t addr, const uint8_t *buf, uint16_t len)
{
    (void)addr;
    (void)buf;
    (void)len;
    return any_status();
}

int main(void)
{
    uint8_t raw[APP_LOG_RECORD_BYTES];
    app_log_record_t rec = {0u, 0u, 0u, 0u, 0u};
    uint16_t slot;

    Frama_C_make_unknown((char *)raw, sizeof raw);
    (void)app_log_decode(raw, &rec);
    (void)app_log_open();
    slot = (uint16_t)Frama_C_unsigned_long_long_interval(0ULL, 65535ULL);
    (void)app_log_read_slot(slot, &rec);
    (void)app_log_append((uint8_t)Frama_C_unsigned_long_long_interval(0ULL, 255ULL),
                         (uint16_t)Frama_C_unsigned_long_long_interval(0ULL, 65535ULL),
                         (uint16_t)Frama_C_unsigned_long_long_interval(0ULL, 65535ULL),
                         (uint32_t)Frama_C_unsigned_long_long_interval(0ULL, 4294967295ULL));
    (void)app_log_status_name(app_log_status());
    (void)app_log_type_name(rec.type);
    return 0;
}
