/*
 * app_terminal.h - terminal input: bytes -> lines -> one-letter commands.
 *
 * Input rules (USB CDC, any terminal program or pyserial):
 *   - A command is one letter on a line of its own; a line ends at CR or LF
 *     (CRLF, LFCR and empty lines are ignored). Spaces and tabs around the
 *     letter are ignored and do not count toward the line limit (blanks
 *     inside a line do, as one space each).
 *   - Input is read one byte at a time and not at all while a command that
 *     has started has not printed its BEGIN yet: an answer to what follows
 *     (ERR busy, a stop) always comes after that BEGIN.
 *   - Commands: a..p as SYSTEM.md 3.2, plus s, r, w, t, x and ? (app_cmd.h).
 *   - While `t` or `w` runs, every line (up to APP_TERM_DATA_LINE_MAX bytes)
 *     goes to that command as data (app_cmd_line), not as a command.
 *   - Character input: a single command letter with nothing after it for
 *     APP_TERM_CHAR_IDLE_MS runs as if its line had ended (a terminal
 *     program sends each key press at once); the CR/LF that may follow
 *     ends an empty line and is ignored.
 *   - Streaming commands e, j, m, n stop when their own letter arrives as the
 *     first byte of a line: at once, without waiting for the line end (so a
 *     single key press stops them); the CR/LF that may follow is ignored.
 *   - Errors, one line each, the command (if any) is not run:
 *       ERR unknown command 'x'                 one character that is no command
 *       ERR malformed command 'ab': one letter per line
 *       ERR non-printable byte 0xNN in line     any byte outside 0x20..0x7E (tab allowed)
 *       ERR line too long (max 32 bytes)        the rest of that line is discarded
 *       ERR busy: 'x' ignored while 'y' runs    a command while another one runs
 *   The line buffer is APP_TERM_LINE_MAX bytes; no input can overflow it.
 */
#ifndef APP_TERMINAL_H
#define APP_TERMINAL_H

#include <stdbool.h>
#include <stdint.h>

#define APP_TERM_LINE_MAX 32u /* a command line */
#define APP_TERM_DATA_LINE_MAX 96u /* a line of `t` or `w` (APP_CMD_DATA_LINE_MAX) */
#define APP_TERM_CHAR_IDLE_MS 250u

typedef enum {
    APP_TERM_NONE = 0, /* nothing complete yet */
    APP_TERM_COMMAND, /* `letter` holds a command letter */
    APP_TERM_UNKNOWN, /* `letter` holds the unknown character */
    APP_TERM_MALFORMED, /* more than one character; `text` holds the line */
    APP_TERM_NONPRINTABLE, /* `bad_byte` holds the first offending byte */
    APP_TERM_TOO_LONG /* the line passed APP_TERM_LINE_MAX bytes */
} app_term_event_t;

typedef struct {
    char text[APP_TERM_DATA_LINE_MAX + 1u]; /* the trimmed line, NUL-terminated */
    uint8_t len;
    uint8_t max; /* the longest line taken now: APP_TERM_LINE_MAX, or the data limit */
    bool too_long;
    bool nonprintable;
    uint8_t bad_byte;
    bool prev_was_eol;
    uint8_t blanks; /* blanks after the text, held back (saturates at 255) */
} app_term_parser_t;

void app_term_parser_init(app_term_parser_t *p);
/* True when the parser holds no byte of an unfinished line. */
bool app_term_parser_at_line_start(const app_term_parser_t *p);
/* Feed one byte; returns what completed (APP_TERM_NONE most of the time).
 * On APP_TERM_COMMAND / UNKNOWN, *letter is set. */
app_term_event_t app_term_parser_feed(app_term_parser_t *p, uint8_t byte, char *letter);
/* A single pending command letter counts as a complete line: returns
 * APP_TERM_COMMAND (and *letter) or APP_TERM_NONE. */
app_term_event_t app_term_parser_flush_single(app_term_parser_t *p, char *letter);
/* A command letter of this firmware (app_cmd.h)? */
bool app_term_is_command(char c);

/* The terminal itself: parser + dispatch to app_cmd + error lines. */
void app_terminal_init(void);
/* Read what the USB side has (bounded per call) and act on it. */
void app_terminal_poll(void);
/* One byte as if it came from USB (used by app_terminal_poll and tests). */
void app_terminal_byte(uint8_t byte);

#endif /* APP_TERMINAL_H */
