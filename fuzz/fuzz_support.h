/*
 * fuzz_support.h - what the firmware's libFuzzer harnesses share (mk/fuzz.mk).
 *
 * The firmware runs against the app tests' doubles (firmware/test/fake_hal.c,
 * fake_drivers.c: a RAM EEPROM, USB bytes in and out). A harness is one file
 * fuzz/fuzz_<name>.c defining LLVMFuzzerTestOneInput; it links the sources
 * listed in fuzz/app.deps unless a fuzz/fuzz_<name>.deps lists others, and
 * its seed corpus is fuzz/corpus/<name>/. A line "fuzz-args: ..." in the
 * harness's first comment adds libFuzzer options (e.g. -max_len).
 */
#ifndef FUZZ_SUPPORT_H
#define FUZZ_SUPPORT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* A finding: print what and where, then abort (libFuzzer saves the input). */
#define FUZZ_CHECK(cond, what)                                                      \
    do {                                                                            \
        if (!(cond)) {                                                              \
            fuzz_fail(__FILE__, __LINE__, (what));                                  \
        }                                                                           \
    } while (0)

static inline void fuzz_fail(const char *file, int line, const char *what)
{
    (void)fprintf(stderr, "%s:%d: fuzz check failed: %s\n", file, line, what);
    abort();
}

/* Fresh doubles, EEPROM erased then image[0..len) copied to address at
 * (clipped to the part), USB attached or not, then app_init(). */
void fuzz_boot(const uint8_t *image, size_t len, uint32_t at, int usb);
/* polls passes of app_poll, each 10 ms later with one sample tick. */
void fuzz_run(uint32_t polls);
/* The USB output so far is lines of printable ASCII (0x20..0x7E, or a tab), each ended
 * by CRLF, none longer than max_line bytes; returns the number of lines. */
uint32_t fuzz_check_lines(uint32_t max_line);
/* Lines of the output starting with prefix. */
uint32_t fuzz_count_prefix(const char *prefix);

#endif /* FUZZ_SUPPORT_H */
