/*
 * fuzz_calstore.c - the calibration store reader over any EEPROM image.
 * fuzz-args: -max_len=131072
 *
 * Input: the first bytes of a 131,072-byte CAT24M01 image (the rest erased,
 * 0xFF). app_calstore_load reads both slots. Checked, besides ASan/UBSan:
 *   - the state it gives each slot is what app_cal_decode says of that slot;
 *   - a loaded calibration is a valid slot's, the newer one when both are
 *     valid, and encodes back to the stored block (byte 5, reserved, is
 *     written 0 and not read);
 *   - without a valid slot it is the generated defaults;
 *   - app_calstore_save of it, then a load, gives it back, one generation on.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "app_calstore.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "fuzz_support.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void encoded(const app_cal_t *cal, uint16_t gen, uint8_t out[APP_CAL_BLOCK_BYTES])
{
    app_cal_encode(cal, gen, out);
}

static int newer(uint16_t a, uint16_t b)
{
    const uint16_t d = (uint16_t)(a - b);
    return d != 0u && d < 0x8000u;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint32_t k_addr[2] = {APP_CAL_SLOT_A_ADDR, APP_CAL_SLOT_B_ADDR};
    app_cal_t cal;
    app_cal_t cand[2];
    app_cal_t def;
    uint16_t gen[2] = {0u, 0u};
    app_cal_slot_state_t st[2];
    uint8_t a[APP_CAL_BLOCK_BYTES];
    uint8_t b[APP_CAL_BLOCK_BYTES];
    app_cal_source_t src;
    uint8_t i;

    fake_hal_reset();
    fake_drivers_reset();
    memcpy(fake_drv.eeprom, data, size < sizeof fake_drv.eeprom ? size : sizeof fake_drv.eeprom);
    for (i = 0u; i < 2u; i++) {
        memset(&cand[i], 0, sizeof cand[i]);
        st[i] = app_cal_decode(&fake_drv.eeprom[k_addr[i]], &cand[i], &gen[i]);
    }
    src = app_calstore_load(&cal);
    for (i = 0u; i < 2u; i++) {
        FUZZ_CHECK(app_calstore_slot_state(i) == st[i], "slot state differs from app_cal_decode");
    }
    if (src == APP_CAL_SRC_EEPROM) {
        const uint8_t s = app_calstore_slot();
        FUZZ_CHECK(s < 2u && st[s] == APP_CAL_SLOT_VALID, "loaded from a slot that is not valid");
        FUZZ_CHECK(app_calstore_generation() == gen[s], "generation is not the slot's");
        FUZZ_CHECK(!(st[1u - s] == APP_CAL_SLOT_VALID && newer(gen[1u - s], gen[s])),
                   "the older of two valid slots was loaded");
        encoded(&cal, gen[s], a);
        memcpy(b, &fake_drv.eeprom[k_addr[s]], sizeof b);
        b[5] = 0u; /* reserved: written 0, not read */
        FUZZ_CHECK(memcmp(a, b, sizeof a) == 0, "loaded calibration does not encode back");
    } else {
        FUZZ_CHECK(st[0] != APP_CAL_SLOT_VALID && st[1] != APP_CAL_SLOT_VALID,
                   "defaults used although a slot is valid");
        app_cal_defaults(&def);
        encoded(&cal, 0u, a);
        encoded(&def, 0u, b);
        FUZZ_CHECK(memcmp(a, b, sizeof a) == 0, "not the defaults");
    }
    /* save what is in use and read it back */
    {
        const uint16_t g = (src == APP_CAL_SRC_EEPROM) ? (uint16_t)(app_calstore_generation() + 1u)
                                                       : 1u;
        app_cal_t again;
        FUZZ_CHECK(app_calstore_save(&cal) == DRV_OK, "save failed on a working EEPROM");
        FUZZ_CHECK(app_calstore_load(&again) == APP_CAL_SRC_EEPROM, "saved block not loaded");
        FUZZ_CHECK(app_calstore_generation() == g, "saved block is not one generation on");
        encoded(&cal, g, a);
        encoded(&again, g, b);
        FUZZ_CHECK(memcmp(a, b, sizeof a) == 0, "saved calibration reads back different");
    }
    return 0;
}
