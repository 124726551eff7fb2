/*
 * app_fmt.h - one output line built with integer arithmetic only.
 *
 * No printf, no float: fixed-point values are printed from their Q format
 * (value = raw / 2^frac_bits) with a chosen number of decimals, rounded to
 * nearest (halves away from zero); binary angles (BAM, 65536 = 360 deg) are
 * printed in degrees with 2 decimals by integer scaling:
 *   cdeg = round(bam16 * 36000 / 65536).
 * A line never grows past APP_LINE_MAX characters: what does not fit is cut
 * and `truncated` is set (the callers' lines are sized to fit).
 */
#ifndef APP_FMT_H
#define APP_FMT_H

#include <stdbool.h>
#include <stdint.h>

#define APP_LINE_MAX 200u /* the widest line: the header of `l` in exact output (raw columns), 160 */

typedef struct {
    char text[APP_LINE_MAX + 1u]; /* always NUL-terminated */
    uint8_t len;
    bool truncated;
} app_line_t;

void app_line_begin(app_line_t *line);
void app_line_char(app_line_t *line, char c);
void app_line_str(app_line_t *line, const char *s);
void app_line_u32(app_line_t *line, uint32_t value);
void app_line_i32(app_line_t *line, int32_t value);
/* "0x" and two hex digits. */
void app_line_hex8(app_line_t *line, uint8_t value);
/* Unsigned fixed point raw / 2^frac_bits (frac_bits <= 24), decimals <= 4. */
void app_line_ufix(app_line_t *line, uint32_t raw, uint8_t frac_bits, uint8_t decimals);
/* Signed fixed point; never prints "-0.00". */
void app_line_sfix(app_line_t *line, int32_t raw, uint8_t frac_bits, uint8_t decimals);
/* Binary angle 0..65535 -> "0.00".."359.99" deg (360.00 rounds to 0.00). */
void app_line_bam16_deg(app_line_t *line, uint16_t bam);
/* 32-bit binary angle (2^32 = 360 deg) -> "0.00".."359.99". */
void app_line_bam32_deg(app_line_t *line, uint32_t bam);
/* Signed binary angle (-32768 = -180 deg) -> "-180.00".."179.99". */
void app_line_sbam16_deg(app_line_t *line, int16_t bam);
/* key=value helpers for result lines: "key=" then the value. */
void app_line_key(app_line_t *line, const char *key);

#endif /* APP_FMT_H */
