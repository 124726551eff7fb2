/* fuzz_support.c - see fuzz_support.h. */
#include "fuzz_support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app.h"
#include "fake_drivers.h"
#include "fake_hal.h"

void fuzz_boot(const uint8_t *image, size_t len, uint32_t at, int usb)
{
    fake_hal_reset();
    fake_drivers_reset();
    if (at < DRV_CAT24M01_SIZE_BYTES && image != NULL) {
        const size_t room = (size_t)(DRV_CAT24M01_SIZE_BYTES - at);
        memcpy(&fake_drv.eeprom[at], image, len < room ? len : room);
    }
    fake_hal.usb_attached = usb != 0;
    fake_hal.millis = 5u;
    app_init();
}

void fuzz_run(uint32_t polls)
{
    uint32_t i;
    for (i = 0u; i < polls; i++) {
        fake_hal.millis += 10u;
        fake_hal.ticks_pending++;
        app_poll();
    }
}

uint32_t fuzz_check_lines(uint32_t max_line)
{
    uint32_t i;
    uint32_t lines = 0u;
    uint32_t col = 0u;
    for (i = 0u; i < fake_hal.tx_len; i++) {
        const uint8_t c = (uint8_t)fake_hal.tx[i];
        if (c == (uint8_t)'\r') {
            FUZZ_CHECK(i + 1u < fake_hal.tx_len && fake_hal.tx[i + 1u] == '\n',
                       "CR not followed by LF in the output");
            i++;
            lines++;
            col = 0u;
            continue;
        }
        /* a tab the host typed may come back in an error line (a malformed command) */
        FUZZ_CHECK((c >= 0x20u && c <= 0x7Eu) || c == (uint8_t)'\t',
                   "non-printable byte in the output");
        col++;
        FUZZ_CHECK(col <= max_line, "output line longer than the line limit");
    }
    /* the capture may stop mid-line only when the double's buffer is full */
    FUZZ_CHECK(col == 0u || fake_hal.tx_len >= FAKE_HAL_TX_BYTES, "output ends inside a line");
    return lines;
}

uint32_t fuzz_count_prefix(const char *prefix)
{
    const size_t n = strlen(prefix);
    uint32_t count = 0u;
    uint32_t i = 0u;
    (void)fake_hal_output(); /* NUL-terminated at tx_len */
    while (i < fake_hal.tx_len) {
        if (strncmp(&fake_hal.tx[i], prefix, n) == 0) {
            count++;
        }
        while (i < fake_hal.tx_len && fake_hal.tx[i] != '\n') {
            i++;
        }
        i++;
    }
    return count;
}
