/* app_params.c - values of the generated structs by their descriptors (app_params.h). */
#include "app_params.h"

#include <stddef.h>
#include <string.h>

bool app_ctype_signed(uint8_t ctype)
{
    return ctype == INC_CT_INT16 || ctype == INC_CT_INT32;
}

uint8_t app_ctype_bytes(uint8_t ctype)
{
    return (ctype == INC_CT_INT16 || ctype == INC_CT_UINT16) ? 2u : 4u;
}

uint32_t app_value_bits(const void *base, uint16_t offset, uint8_t ctype)
{
    const uint8_t *at = (const uint8_t *)base + offset;
    switch (ctype) {
    case INC_CT_INT16: {
        int16_t v;
        (void)memcpy(&v, at, sizeof v);
        return (uint32_t)(int32_t)v; /* sign-extended, modulo 2^32 */
    }
    case INC_CT_UINT16: {
        uint16_t v;
        (void)memcpy(&v, at, sizeof v);
        return (uint32_t)v;
    }
    case INC_CT_INT32: {
        int32_t v;
        (void)memcpy(&v, at, sizeof v);
        return (uint32_t)v;
    }
    default: {
        uint32_t v;
        (void)memcpy(&v, at, sizeof v);
        return v;
    }
    }
}

/* bits -> int32_t without an implementation-defined conversion */
static int32_t as_i32(uint32_t v)
{
    if (v < 0x80000000UL) {
        return (int32_t)v;
    }
    return (int32_t)(-(int32_t)(0xFFFFFFFFUL - v) - 1);
}

void app_value_set_bits(void *base, uint16_t offset, uint8_t ctype, uint32_t v)
{
    uint8_t *at = (uint8_t *)base + offset;
    switch (ctype) {
    case INC_CT_INT16: {
        const int32_t s = as_i32(((v & 0x8000UL) != 0u) ? (v | 0xFFFF0000UL) : (v & 0xFFFFUL));
        const int16_t x = (int16_t)s;
        (void)memcpy(at, &x, sizeof x);
        break;
    }
    case INC_CT_UINT16: {
        const uint16_t x = (uint16_t)(v & 0xFFFFu);
        (void)memcpy(at, &x, sizeof x);
        break;
    }
    case INC_CT_INT32: {
        const int32_t x = as_i32(v);
        (void)memcpy(at, &x, sizeof x);
        break;
    }
    default:
        (void)memcpy(at, &v, sizeof v);
        break;
    }
}

void app_line_bits(app_line_t *l, uint32_t bits, uint8_t ctype)
{
    if (app_ctype_signed(ctype)) {
        app_line_i32(l, as_i32(bits));
    } else {
        app_line_u32(l, bits);
    }
}

static void line_value(app_line_t *l, uint32_t bits, uint8_t ctype, uint8_t frac, uint8_t angle,
                       bool exact)
{
    if (exact) {
        app_line_bits(l, bits, ctype);
    } else if (angle == 16u) {
        app_line_bam16_deg(l, (uint16_t)(bits & 0xFFFFu));
    } else if (angle == 32u) {
        app_line_bam32_deg(l, bits);
    } else if (frac == INC_FRAC_NONE || frac > 24u) {
        app_line_bits(l, bits, ctype);
    } else if (app_ctype_signed(ctype)) {
        app_line_sfix(l, as_i32(bits), frac, (uint8_t)(frac < 4u ? frac : 4u));
    } else {
        app_line_ufix(l, bits, frac, (uint8_t)(frac < 4u ? frac : 4u));
    }
}

void app_line_field(app_line_t *l, const void *base, const inc_field_t *f, bool exact)
{
    line_value(l, app_value_bits(base, f->offset, f->ctype), f->ctype, f->frac, f->angle_bits,
               exact);
}

uint32_t app_param_bits(const inc_params_t *p, uint8_t k)
{
    return app_value_bits(p, INC_PARAMS[k].offset, INC_PARAMS[k].ctype);
}

void app_param_set_bits(inc_params_t *p, uint8_t k, uint32_t bits)
{
    app_value_set_bits(p, INC_PARAMS[k].offset, INC_PARAMS[k].ctype, bits);
}

bool app_param_in_range(uint8_t k, uint32_t bits)
{
    const inc_param_t *d = &INC_PARAMS[k];
    if (app_ctype_signed(d->ctype)) {
        const int32_t v = as_i32(bits);
        return v >= as_i32(d->lo) && v <= as_i32(d->hi);
    }
    return bits >= d->lo && bits <= d->hi;
}

int16_t app_param_find(const char *key, uint8_t len)
{
    uint8_t k;
    for (k = 0u; k < INC_PARAM_COUNT; k++) {
        const char *name = INC_PARAMS[k].key;
        if (strlen(name) == (size_t)len && memcmp(name, key, len) == 0) {
            return (int16_t)k;
        }
    }
    return -1;
}

void app_line_param(app_line_t *l, const inc_params_t *p, uint8_t k, bool exact)
{
    const inc_param_t *d = &INC_PARAMS[k];
    line_value(l, app_param_bits(p, k), d->ctype, d->frac, 0u, exact);
}

uint16_t app_params_bytes(void)
{
    uint16_t n = 0u;
    uint8_t k;
    for (k = 0u; k < INC_PARAM_COUNT; k++) {
        n = (uint16_t)(n + app_ctype_bytes(INC_PARAMS[k].ctype));
    }
    return n;
}

void app_params_pack(const inc_params_t *p, uint8_t *buf)
{
    uint16_t pos = 0u;
    uint8_t k;
    for (k = 0u; k < INC_PARAM_COUNT; k++) {
        const uint32_t v = app_param_bits(p, k);
        uint8_t b;
        for (b = 0u; b < app_ctype_bytes(INC_PARAMS[k].ctype); b++) {
            buf[pos] = (uint8_t)((v >> (8u * b)) & 0xFFu);
            pos++;
        }
    }
}

void app_params_unpack(inc_params_t *p, const uint8_t *buf)
{
    uint16_t pos = 0u;
    uint8_t k;
    for (k = 0u; k < INC_PARAM_COUNT; k++) {
        uint32_t v = 0u;
        uint8_t b;
        for (b = 0u; b < app_ctype_bytes(INC_PARAMS[k].ctype); b++) {
            v |= (uint32_t)buf[pos] << (8u * b);
            pos++;
        }
        app_param_set_bits(p, k, v);
    }
}

int8_t app_parse_int(const char *s, uint8_t len, uint8_t ctype, uint32_t *bits)
{
    uint32_t mag = 0u;
    uint8_t i = 0u;
    bool neg = false;
    uint32_t limit;
    if (len > 0u && s[0] == '-') {
        neg = true;
        i = 1u;
    }
    if (i >= len) {
        return -1;
    }
    for (; i < len; i++) {
        const char c = s[i];
        if (c < '0' || c > '9') {
            return -1;
        }
        if (mag > 429496729UL) {
            return -2; /* the next digit would pass 2^32 */
        }
        mag = mag * 10u;
        if (mag > 0xFFFFFFFFUL - (uint32_t)(c - '0')) {
            return -2;
        }
        mag += (uint32_t)(c - '0');
    }
    switch (ctype) {
    case INC_CT_INT16:
        limit = neg ? 32768UL : 32767UL;
        break;
    case INC_CT_UINT16:
        limit = neg ? 0UL : 65535UL;
        break;
    case INC_CT_INT32:
        limit = neg ? 2147483648UL : 2147483647UL;
        break;
    default:
        limit = neg ? 0UL : 0xFFFFFFFFUL;
        break;
    }
    if (mag > limit) {
        return -2;
    }
    *bits = neg ? (uint32_t)(0u - mag) : mag;
    return 0;
}
