/*
 * app_params.h - values of the generated structs by their descriptors.
 *
 * The generated chains (generated/inc_chains.h) describe every value the
 * firmware prints or stores: a CSV column or result (inc_field_t: offset, C
 * type, fraction bits, binary-angle bits) and every parameter of the
 * parameter set inc_params_t (inc_param_t: key, offset, type, range). This
 * module reads, prints, parses and stores values through those descriptors,
 * so the application never names a block's struct or field.
 *
 * Printing: exact = the raw integer of the value's C type (the Q integer or
 * binary angle, as generated/manifest.json states its format); otherwise a
 * binary angle in degrees with 2 decimals, a binary-point value with
 * min(frac, 4) decimals (exact for up to 4 fraction bits), any other scale as
 * its integer.
 */
#ifndef APP_PARAMS_H
#define APP_PARAMS_H

#include <stdbool.h>
#include <stdint.h>

#include "app_fmt.h"
#include "inc_chains.h"

/* The bits of a value of C type ctype at base + offset (signed types: two's
 * complement in 32 bits, sign-extended). */
uint32_t app_value_bits(const void *base, uint16_t offset, uint8_t ctype);
/* Writes the low bits of v as C type ctype at base + offset. */
void app_value_set_bits(void *base, uint16_t offset, uint8_t ctype, uint32_t v);
/* True for the signed C types. */
bool app_ctype_signed(uint8_t ctype);
/* Bytes of C type ctype (2 or 4). */
uint8_t app_ctype_bytes(uint8_t ctype);

/* One field of the struct at base, as described. */
void app_line_field(app_line_t *l, const void *base, const inc_field_t *f, bool exact);
/* A value's bits as the exact integer of its C type. */
void app_line_bits(app_line_t *l, uint32_t bits, uint8_t ctype);

/* Parameter k (k < INC_PARAM_COUNT). */
uint32_t app_param_bits(const inc_params_t *p, uint8_t k);
void app_param_set_bits(inc_params_t *p, uint8_t k, uint32_t bits);
/* Is the integer v (already in the range of the parameter's C type) inside the
 * parameter's declared range? */
bool app_param_in_range(uint8_t k, uint32_t bits);
/* The parameter whose key is the first len bytes of key, or -1. */
int16_t app_param_find(const char *key, uint8_t len);
/* Parameter k's value printed in its format (see above). */
void app_line_param(app_line_t *l, const inc_params_t *p, uint8_t k, bool exact);

/* Bytes of every parameter, little-endian, in INC_PARAMS order. */
uint16_t app_params_bytes(void);
/* Little-endian packing of every parameter into buf / out of buf. */
void app_params_pack(const inc_params_t *p, uint8_t *buf);
void app_params_unpack(inc_params_t *p, const uint8_t *buf);

/* A decimal integer (optional '-') of the first len bytes of s into *v, and
 * whether it fits C type ctype: 0, or -1 (not a number), -2 (outside the type). */
int8_t app_parse_int(const char *s, uint8_t len, uint8_t ctype, uint32_t *bits);

#endif /* APP_PARAMS_H */
