/*
 * fuzz_log.c - the log reader: start-up (app_log_open) and `o` over any image.
 * fuzz-args: -max_len=1024
 *
 * Input: the first 64 slots of the log area (the rest of the part erased, so
 * `o` reads at most 64 slots: one exec stays well under 0.1 ms; app_log_open's
 * binary search still probes the erased part). The calibration slots are
 * erased. Boot, then `o`. Checked, besides ASan/UBSan: `o` ends (END o),
 * its lines are well-formed, it prints one row per valid record below
 * slots_used, and the next append writes into an erased slot.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "app_fmt.h"
#include "app_log.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "fuzz_support.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint16_t used;
    uint16_t slot;
    uint32_t valid = 0u;
    uint32_t polls = 0u;
    uint32_t rows;
    app_log_record_t rec;
    size_t i;
    int erased = 1;

    fuzz_boot(data, size, APP_LOG_START_ADDR, 1);
    used = app_log_used();
    for (slot = 0u; slot < used; slot++) {
        if (app_log_read_slot(slot, &rec) == APP_LOG_SLOT_VALID) {
            valid++;
        }
    }
    fake_hal_clear_output();
    fake_hal_send("o\n");
    while (strstr(fake_hal_output(), "END o\r\n") == NULL && polls < 64u + used) {
        fuzz_run(1u);
        polls++;
    }
    FUZZ_CHECK(strstr(fake_hal_output(), "END o\r\n") != NULL, "o did not end");
    (void)fuzz_check_lines(APP_LINE_MAX);
    rows = 0u;
    {
        /* CSV rows of o start with a digit (the slot) */
        const char *p = fake_hal_output();
        while (p != NULL && *p != '\0') {
            if (*p >= '0' && *p <= '9') {
                rows++;
            }
            p = strchr(p, '\n');
            p = (p != NULL) ? p + 1 : NULL;
        }
    }
    FUZZ_CHECK(rows == valid, "o printed a row count other than the valid records");
    if (used < APP_LOG_SLOTS) {
        const uint8_t *next = &fake_drv.eeprom[APP_LOG_START_ADDR + (uint32_t)used * 16u];
        for (i = 0u; i < APP_LOG_RECORD_BYTES; i++) {
            erased = erased && next[i] == 0xFFu;
        }
        FUZZ_CHECK(erased, "the next append would write over a written slot");
    }
    return 0;
}
