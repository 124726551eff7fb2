/* app_calcheck.c - stillness and coverage of a calibration batch (see app_calcheck.h). */
#include "app_calcheck.h"

#include "inc_kernels.h"

void app_spread3_init(app_spread3_t *s)
{
    uint8_t i;
    for (i = 0u; i < 3u; i++) {
        s->min[i] = 0;
        s->max[i] = 0;
    }
    s->n = 0u;
}

void app_spread3_add(app_spread3_t *s, const int16_t v[3])
{
    uint8_t i;
    for (i = 0u; i < 3u; i++) {
        if (s->n == 0u || v[i] < s->min[i]) {
            s->min[i] = v[i];
        }
        if (s->n == 0u || v[i] > s->max[i]) {
            s->max[i] = v[i];
        }
    }
    if (s->n < UINT16_MAX) {
        s->n++;
    }
}

uint32_t app_spread3_worst(const app_spread3_t *s, uint8_t *axis)
{
    uint32_t worst = 0u;
    uint8_t i;
    *axis = 0u;
    if (s->n == 0u) {
        return 0u;
    }
    for (i = 0u; i < 3u; i++) {
        /* int16 inputs: max - min is 0..65535, no overflow in int32 */
        const uint32_t d = (uint32_t)(s->max[i] - s->min[i]);
        if (d > worst) {
            worst = d;
            *axis = i;
        }
    }
    return worst;
}

void app_turn_init(app_turn_t *t)
{
    t->n = 0u;
    t->kept = 0u;
    t->extra = false;
    t->min_x = 0;
    t->max_x = 0;
    t->min_y = 0;
    t->max_y = 0;
}

void app_turn_add(app_turn_t *t, int32_t x, int32_t y)
{
    if (t->n == 0u || x < t->min_x) {
        t->min_x = x;
    }
    if (t->n == 0u || x > t->max_x) {
        t->max_x = x;
    }
    if (t->n == 0u || y < t->min_y) {
        t->min_y = y;
    }
    if (t->n == 0u || y > t->max_y) {
        t->max_y = y;
    }
    if (t->n % APP_CALCHECK_TURN_DECIMATION == 0u && t->kept < APP_CALCHECK_TURN_POINTS) {
        t->x[t->kept] = x;
        t->y[t->kept] = y;
        t->kept++;
        t->extra = false;
    } else {
        /* the latest sample in the slot after the kept ones */
        t->x[t->kept] = x;
        t->y[t->kept] = y;
        t->extra = true;
    }
    if (t->n < UINT16_MAX) {
        t->n++;
    }
}

uint32_t app_turn_span_bam16(const app_turn_t *t)
{
    const int32_t cx2 = t->max_x + t->min_x; /* twice the centre (1.11) */
    const int32_t cy2 = t->max_y + t->min_y;
    int32_t acc = 0; /* unwrapped angle relative to the first point, BAM16 */
    int32_t lo = 0;
    int32_t hi = 0;
    uint16_t prev = 0u;
    uint8_t k;
    /* the kept points, then the last sample when it is not one of them */
    const uint8_t points = (uint8_t)(t->kept + (t->extra ? 1u : 0u));
    if (points < 2u) {
        return 0u;
    }
    for (k = 0u; k < points; k++) {
        /* doubled coordinates about the doubled centre: the same angle */
        const uint16_t a = inc_atan2_bam16(2 * t->y[k] - cy2, 2 * t->x[k] - cx2);
        if (k > 0u) {
            /* the step as a signed 16-bit angle: -half turn .. +half turn */
            const uint16_t du = (uint16_t)(a - prev);
            const int32_t d = (du >= 32768u) ? (int32_t)du - 65536 : (int32_t)du;
            acc += d;
            if (acc < lo) {
                lo = acc;
            }
            if (acc > hi) {
                hi = acc;
            }
        }
        prev = a;
    }
    return (uint32_t)(hi - lo);
}

app_calcheck_t app_calcheck_still(const app_spread3_t *accel, const app_spread3_t *gyro)
{
    app_calcheck_t r;
    uint8_t ax_a = 0u;
    uint8_t ax_g = 0u;
    const uint32_t sa = app_spread3_worst(accel, &ax_a);
    const uint32_t sg = app_spread3_worst(gyro, &ax_g);
    /* the gyro first: a turn shows there most clearly */
    if (sg > INC_CHECK_GYRO_SPREAD_MAX_CNT) {
        r.ok = false;
        r.gyro = true;
        r.measured = sg;
        r.limit = INC_CHECK_GYRO_SPREAD_MAX_CNT;
        r.axis = ax_g;
    } else if (sa > INC_CHECK_ACCEL_SPREAD_MAX_CNT) {
        r.ok = false;
        r.gyro = false;
        r.measured = sa;
        r.limit = INC_CHECK_ACCEL_SPREAD_MAX_CNT;
        r.axis = ax_a;
    } else {
        r.ok = true;
        r.gyro = true;
        r.measured = sg;
        r.limit = INC_CHECK_GYRO_SPREAD_MAX_CNT;
        r.axis = ax_g;
    }
    return r;
}

app_calcheck_t app_calcheck_turn(const app_turn_t *t)
{
    app_calcheck_t r;
    r.measured = app_turn_span_bam16(t);
    r.limit = APP_CALCHECK_TURN_MIN_BAM16;
    r.ok = r.measured >= r.limit;
    r.axis = 0u;
    r.gyro = false;
    return r;
}

void app_calcheck_line(app_line_t *l, char cmd, const app_calcheck_t *r)
{
    app_line_begin(l);
    app_line_str(l, "ERR ");
    app_line_char(l, cmd);
    if (cmd == 'k') {
        app_line_str(l, r->gyro ? ": board moved: gyro_" : ": board moved: accel_");
        app_line_char(l, (char)('x' + (char)r->axis));
        app_line_str(l, " spread ");
        app_line_u32(l, r->measured);
        app_line_str(l, " counts > ");
        app_line_u32(l, r->limit);
        app_line_str(l, " (stillness limit)");
    } else {
        /* degrees = BAM16 * 360 / 65536: the product fits 32 bits up to 182 turns */
        app_line_str(l, ": coverage ");
        app_line_ufix(l, r->measured * 360u, 16u, 2u);
        app_line_str(l, " deg < ");
        app_line_ufix(l, r->limit * 360u, 16u, 2u);
        app_line_str(l, " deg (one full turn)");
    }
    app_line_str(l, "; calibration kept");
}

void app_calcheck_begin(app_calcheck_batch_t *b, char letter)
{
    if (letter == 'k') {
        b->kind = (uint8_t)APP_CHECK_STILL;
    } else if (letter == 'a' || letter == 'b') {
        b->kind = (uint8_t)APP_CHECK_TURN_MMC;
    } else if (letter == 'f' || letter == 'g') {
        b->kind = (uint8_t)APP_CHECK_TURN_BM;
    } else {
        b->kind = (uint8_t)APP_CHECK_NONE;
    }
    app_spread3_init(&b->acc);
    app_spread3_init(&b->gyr);
    app_turn_init(&b->turn);
}

void app_calcheck_imu(app_calcheck_batch_t *b, const int16_t accel[3], const int16_t gyro[3])
{
    if (b->kind == (uint8_t)APP_CHECK_STILL) {
        app_spread3_add(&b->acc, accel);
        app_spread3_add(&b->gyr, gyro);
    }
}

void app_calcheck_mag(app_calcheck_batch_t *b, int32_t x, int32_t y)
{
    if (b->kind == (uint8_t)APP_CHECK_TURN_MMC || b->kind == (uint8_t)APP_CHECK_TURN_BM) {
        app_turn_add(&b->turn, x, y);
    }
}

void app_calcheck_raw(app_calcheck_batch_t *b, const inc_raw_t *raw)
{
    if (b->kind == (uint8_t)APP_CHECK_STILL) {
        const int16_t a[3] = {raw->accel_x, raw->accel_y, raw->accel_z};
        const int16_t g[3] = {raw->gyro_x, raw->gyro_y, raw->gyro_z};
        app_calcheck_imu(b, a, g);
    } else if (b->kind == (uint8_t)APP_CHECK_TURN_MMC) {
        app_calcheck_mag(b, raw->mmc_x, raw->mmc_y);
    } else if (b->kind == (uint8_t)APP_CHECK_TURN_BM) {
        app_calcheck_mag(b, raw->bm_x, raw->bm_y);
    } else {
        /* nothing checked */
    }
}

app_calcheck_t app_calcheck_verdict(const app_calcheck_batch_t *b)
{
    app_calcheck_t r;
    if (b->kind == (uint8_t)APP_CHECK_STILL) {
        return app_calcheck_still(&b->acc, &b->gyr);
    }
    if (b->kind == (uint8_t)APP_CHECK_TURN_MMC || b->kind == (uint8_t)APP_CHECK_TURN_BM) {
        return app_calcheck_turn(&b->turn);
    }
    r.ok = true;
    r.measured = 0u;
    r.limit = 0u;
    r.axis = 0u;
    r.gyro = false;
    return r;
}
