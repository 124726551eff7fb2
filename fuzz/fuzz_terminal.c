/*
 * fuzz_terminal.c - the USB terminal: any bytes in, well-formed lines out.
 * fuzz-args: -max_len=512
 *
 * Input: byte 0 = polls run after the bytes are read (0..63, so a lone
 * command letter can time out into a command, APP_TERM_CHAR_IDLE_MS), byte 1
 * = how the host reads (everything / nothing / 5 / 64 bytes per write: the
 * output ring full, lines dropped), then the bytes the host sends, taken 16
 * per app_poll as the firmware does. Commands start, run (busy: further
 * letters answered by the busy error) and streams stop on their own letter.
 * Checked: no memory error or undefined behaviour (ASan/UBSan); every output
 * line is printable ASCII ended by CRLF and at most APP_LINE_MAX long; no
 * END without its BEGIN.
 */
#include <stddef.h>
#include <stdint.h>

#include "app_fmt.h"
#include "fake_hal.h"
#include "fuzz_support.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint16_t k_accept[4] = {0xFFFFu, 0u, 5u, 64u};
    uint32_t tail;
    uint32_t polls = 0u;
    if (size < 2u) {
        return 0;
    }
    tail = data[0] & 63u;
    fuzz_boot(NULL, 0u, 0u, 1);
    fake_hal_clear_output();
    fake_hal.tx_accept_per_call = k_accept[data[1] & 3u];
    fake_hal_send_bytes(data + 2, (uint32_t)(size - 2u));
    while (fake_hal.rx_pos < fake_hal.rx_len && polls < 4096u) {
        fuzz_run(1u);
        polls++;
    }
    fuzz_run(tail);
    fake_hal.tx_accept_per_call = 0xFFFFu;
    fuzz_run(2u); /* let the host take what the ring still holds */
    (void)fuzz_check_lines(APP_LINE_MAX);
    FUZZ_CHECK(fuzz_count_prefix("END ") <= fuzz_count_prefix("BEGIN "), "END without BEGIN");
    return 0;
}
