/*
 * eva_calstore.c - Frama-C Eva driver of the calibration store reader
 * (firmware/app/app_calstore.c: app_cal_decode, app_calstore_load), run by
 * `inclino prove` with the sources eva_calstore.deps lists.
 *
 * The EEPROM gives fully unknown bytes for every read and any status; a
 * block of unknown bytes is decoded alone too. An alarm counts unless
 * eva_calstore.explained gives the reason it cannot occur (unrolling the
 * unpacking loops proves it too, -eva-min-loop-unroll=160, in 10x the time).
 */
#include "__fc_builtin.h"
#include <stdint.h>

#include "app_calstore.h"
#include "drv_cat24m01.h"

drv_status_t drv_cat24m01_read(uint32_t addr, uint8_t *buf, uint16_t len)
{
    (void)addr;
    Frama_C_make_unknown((char *)buf, len);
    return (drv_status_t)Frama_C_interval((int)DRV_OK, (int)DRV_ERR_SATURATED);
}

int main(void)
{
    uint8_t block[APP_CAL_BLOCK_BYTES];
    app_cal_t cal;
    uint16_t gen = 0u;
    app_cal_source_t src;
    uint8_t slot;

    Frama_C_make_unknown((char *)block, sizeof block);
    (void)app_cal_decode(block, &cal, &gen);
    src = app_calstore_load(&cal);
    slot = app_calstore_slot();
    /*@ assert range_source: APP_CAL_SRC_EEPROM <= src <= APP_CAL_SRC_READ_ERROR; */
    /*@ assert range_slot: slot <= 1 || slot == 0xFF; */
    (void)app_cal_source_name(src);
    (void)app_cal_slot_state_name(app_calstore_slot_state(0u));
    (void)app_cal_slot_state_name(app_calstore_slot_state(1u));
    return 0;
}
