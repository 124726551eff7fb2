/* app_terminal.c - terminal input and dispatch (see app_terminal.h). */
#include "app_terminal.h"

#include "app_cmd.h"
#include "app_fmt.h"
#include "app_out.h"
#include "hal.h"

#define APP_TERM_READ_CHUNK 16u /* bytes taken from USB per poll */

void app_term_parser_init(app_term_parser_t *p)
{
    p->len = 0u;
    p->max = APP_TERM_LINE_MAX;
    p->text[0] = '\0';
    p->too_long = false;
    p->nonprintable = false;
    p->bad_byte = 0u;
    p->prev_was_eol = false;
    p->blanks = 0u;
}

bool app_term_parser_at_line_start(const app_term_parser_t *p)
{
    return p->len == 0u && !p->too_long && !p->nonprintable;
}

bool app_term_is_command(char c)
{
    return app_cmd_exists(c);
}

static bool is_space(uint8_t b)
{
    return b == (uint8_t)' ' || b == (uint8_t)'\t';
}

/* The end of a line: classify what was collected. */
static app_term_event_t finish_line(app_term_parser_t *p, char *letter)
{
    app_term_event_t ev = APP_TERM_NONE;
    p->blanks = 0u; /* trailing blanks: never stored, never counted */
    if (p->too_long) {
        ev = APP_TERM_TOO_LONG;
    } else if (p->nonprintable) {
        ev = APP_TERM_NONPRINTABLE;
    } else if (p->len == 0u) {
        ev = APP_TERM_NONE; /* empty line */
    } else if (p->len == 1u) {
        *letter = p->text[0];
        ev = app_term_is_command(p->text[0]) ? APP_TERM_COMMAND : APP_TERM_UNKNOWN;
    } else {
        ev = APP_TERM_MALFORMED;
    }
    if (ev != APP_TERM_MALFORMED) {
        p->len = 0u;
        p->text[0] = '\0';
    }
    p->too_long = false;
    p->nonprintable = false;
    return ev;
}

app_term_event_t app_term_parser_feed(app_term_parser_t *p, uint8_t byte, char *letter)
{
    if (byte == (uint8_t)'\r' || byte == (uint8_t)'\n') {
        p->prev_was_eol = true;
        return finish_line(p, letter);
    }
    p->prev_was_eol = false;
    if (p->too_long) {
        return APP_TERM_NONE; /* discard the rest of an overlong line */
    }
    if (!is_space(byte) && (byte < 0x20u || byte > 0x7Eu)) {
        if (!p->nonprintable) {
            p->nonprintable = true;
            p->bad_byte = byte;
        }
    }
    if (is_space(byte)) {
        /* leading blanks are dropped; later ones are held back and count
         * only when something other than a blank follows them (trailing
         * blanks count as little as leading ones) */
        if (p->len > 0u && p->blanks < 0xFFu) {
            p->blanks = (uint8_t)(p->blanks + 1u);
        }
        return APP_TERM_NONE;
    }
    if ((uint16_t)p->len + (uint16_t)p->blanks >= (uint16_t)p->max ||
        (uint16_t)p->len + (uint16_t)p->blanks >= (uint16_t)APP_TERM_DATA_LINE_MAX) {
        p->too_long = true;
        p->len = 0u;
        p->blanks = 0u;
        p->text[0] = '\0';
        return APP_TERM_NONE;
    }
    while (p->blanks > 0u) {
        p->text[p->len] = ' ';
        p->len = (uint8_t)(p->len + 1u);
        p->blanks = (uint8_t)(p->blanks - 1u);
    }
    /* a byte past 0x7F would make an implementation-defined char: such a line is
     * reported as non-printable (bad_byte keeps the byte), its text is not shown */
    p->text[p->len] = (char)(byte & 0x7Fu);
    p->len = (uint8_t)(p->len + 1u);
    p->text[p->len] = '\0';
    return APP_TERM_NONE;
}

app_term_event_t app_term_parser_flush_single(app_term_parser_t *p, char *letter)
{
    if (p->len == 1u && !p->too_long && !p->nonprintable && app_term_is_command(p->text[0])) {
        return finish_line(p, letter);
    }
    return APP_TERM_NONE;
}

/* ------------------------------------------------------------------------ */

static app_term_parser_t s_parser;
static uint32_t s_last_byte_ms;

void app_terminal_init(void)
{
    app_term_parser_init(&s_parser);
    s_last_byte_ms = hal_millis();
}

static void err_letter(const char *what, char c, const char *tail)
{
    app_line_t line;
    app_line_begin(&line);
    app_line_str(&line, what);
    app_line_char(&line, '\'');
    app_line_char(&line, c);
    app_line_char(&line, '\'');
    app_line_str(&line, tail);
    (void)app_out_line(&line);
}

static void on_command(char c)
{
    if (app_cmd_running() != '\0') {
        app_line_t line;
        app_line_begin(&line);
        app_line_str(&line, "ERR busy: '");
        app_line_char(&line, c);
        app_line_str(&line, "' ignored while '");
        app_line_char(&line, app_cmd_running());
        app_line_str(&line, "' runs");
        (void)app_out_line(&line);
        return;
    }
    app_cmd_start(c);
}

void app_terminal_byte(uint8_t byte)
{
    char letter = '\0';
    app_term_event_t ev;
    app_line_t line;
    const char running = app_cmd_running();

    /* a streaming command stops on its own letter at the start of a line */
    if (running != '\0' && app_cmd_is_stream(running) && byte == (uint8_t)running &&
        app_term_parser_at_line_start(&s_parser)) {
        app_cmd_stop();
        return;
    }
    s_parser.max = app_cmd_takes_lines() ? APP_TERM_DATA_LINE_MAX : APP_TERM_LINE_MAX;
    ev = app_term_parser_feed(&s_parser, byte, &letter);
    if (app_cmd_takes_lines() && (ev == APP_TERM_COMMAND || ev == APP_TERM_UNKNOWN ||
                                  ev == APP_TERM_MALFORMED)) {
        char one[2];
        one[0] = letter;
        one[1] = '\0';
        app_cmd_line((ev == APP_TERM_MALFORMED) ? s_parser.text : one);
        s_parser.len = 0u;
        s_parser.text[0] = '\0';
        return;
    }
    switch (ev) {
    case APP_TERM_COMMAND:
        on_command(letter);
        break;
    case APP_TERM_UNKNOWN:
        err_letter("ERR unknown command ", letter, "");
        break;
    case APP_TERM_MALFORMED:
        app_line_begin(&line);
        app_line_str(&line, "ERR malformed command '");
        app_line_str(&line, s_parser.text);
        app_line_str(&line, "': one letter per line");
        (void)app_out_line(&line);
        s_parser.len = 0u;
        s_parser.text[0] = '\0';
        break;
    case APP_TERM_NONPRINTABLE:
        app_line_begin(&line);
        app_line_str(&line, "ERR non-printable byte ");
        app_line_hex8(&line, s_parser.bad_byte);
        app_line_str(&line, " in line");
        (void)app_out_line(&line);
        break;
    case APP_TERM_TOO_LONG:
        app_line_begin(&line);
        app_line_str(&line, "ERR line too long (max ");
        app_line_u32(&line, s_parser.max);
        app_line_str(&line, " bytes)");
        (void)app_out_line(&line);
        break;
    case APP_TERM_NONE:
    default:
        break;
    }
}

void app_terminal_poll(void)
{
    const uint32_t now = hal_millis();
    uint16_t n = 0u;
    char letter = '\0';
    /* One byte at a time, and none while a started command has not yet
     * printed its BEGIN: what follows it (a pasted second command, a stop
     * letter) waits in the USB buffer, so its answer (the busy error, the
     * stop) comes after BEGIN. */
    while (n < APP_TERM_READ_CHUNK && !app_cmd_begin_pending()) {
        uint8_t byte;
        if (hal_usb_cdc_read(&byte, 1u) != 1u) {
            break;
        }
        n++;
        app_terminal_byte(byte);
    }
    if (n > 0u) {
        s_last_byte_ms = now;
    } else if (!app_cmd_takes_lines() &&
               (uint32_t)(now - s_last_byte_ms) >= APP_TERM_CHAR_IDLE_MS &&
               app_term_parser_flush_single(&s_parser, &letter) == APP_TERM_COMMAND) {
        on_command(letter); /* one key press, no line end */
    } else {
        /* nothing new */
    }
}
