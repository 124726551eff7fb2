/*
 * eva_terminal.c - Frama-C Eva driver of the terminal's line handling
 * (firmware/app/app_terminal.c with app_out.c and app_fmt.c), run by
 * `inclino prove` (verification/prove.py) with the sources eva_terminal.deps lists.
 *
 * The USB side gives fully unknown bytes (any count up to what was asked, any
 * value), the clock any time, the command layer any running letter: 4 polls
 * of up to 16 bytes (longer than a line, so the too-long path is reached),
 * then the parser alone fed 40 bytes of any value. An alarm counts unless
 * eva_terminal.explained gives the reason it cannot occur.
 * eva-option: -eva-slevel=40
 */
#include "__fc_builtin.h"
#include <stdbool.h>
#include <stdint.h>

#include "app_cmd.h"
#include "app_out.h"
#include "app_terminal.h"
#include "hal.h"

/* --- the HAL and the command layer: any behaviour they may have ----------- */
uint32_t hal_millis(void)
{
    return (uint32_t)Frama_C_unsigned_long_long_interval(0ULL, 4294967295ULL);
}

uint16_t hal_usb_cdc_read(uint8_t *buf, uint16_t max)
{
    /* the whole buffer: Eva does not relate the count to the bytes written */
    Frama_C_make_unknown((char *)buf, max);
    return (uint16_t)Frama_C_unsigned_long_long_interval(0ULL, max);
}

uint16_t hal_usb_cdc_write(const uint8_t *buf, uint16_t len)
{
    (void)buf;
    return (uint16_t)Frama_C_unsigned_long_long_interval(0ULL, len);
}

char app_cmd_running(void)
{
    return (char)Frama_C_long_long_interval(-128LL, 127LL);
}

bool app_cmd_is_stream(char c)
{
    return c == 'e' || c == 'j' || c == 'm' || c == 'n';
}

void app_cmd_start(char c)
{
    (void)c;
}

void app_cmd_stop(void) {}

bool app_cmd_exists(char c)
{
    return (c >= 'a' && c <= 'z') || c == '?';
}

bool app_cmd_takes_lines(void)
{
    return Frama_C_interval(0, 1) != 0;
}

void app_cmd_line(const char *text)
{
    (void)text;
}

bool app_cmd_begin_pending(void)
{
    return Frama_C_interval(0, 1) != 0;
}

int main(void)
{
    app_term_parser_t p;
    char letter = '\0';
    uint16_t k;

    app_out_init();
    app_terminal_init();
    for (k = 0u; k < 4u; k++) {
        app_terminal_poll();
        app_out_drain();
    }
    app_term_parser_init(&p);
    for (k = 0u; k < 40u; k++) {
        const uint8_t b = (uint8_t)Frama_C_unsigned_long_long_interval(0ULL, 255ULL);
        (void)app_term_parser_feed(&p, b, &letter);
        /*@ assert range_len: p.len <= APP_TERM_DATA_LINE_MAX; */
        if (Frama_C_interval(0, 1) != 0) {
            (void)app_term_parser_flush_single(&p, &letter);
        }
    }
    return 0;
}
