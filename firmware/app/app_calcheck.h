/*
 * app_calcheck.h - is a calibration batch fit to be stored?
 *
 * Pure functions over the samples of one batch (no I/O, no float):
 *   - stillness of `k` (1.4) (1.8): the spread (max - min) of each raw axis of
 *     the accelerometer and the gyro; the batch is refused when any axis
 *     passes INC_CHECK_ACCEL_SPREAD_MAX_CNT / INC_CHECK_GYRO_SPREAD_MAX_CNT,
 *     thresholds derived from the noise model (generated/inc_checks.h,
 *     codegen/checks.py);
 *   - coverage of a, b, f, g (1.11) (1.19): the angle span of the horizontal
 *     field over the batch, measured about the centre the batch's own
 *     min/max give (1.11); refused under one full turn. Every
 *     APP_CALCHECK_TURN_DECIMATION-th sample's x, y is kept
 *     (APP_CALCHECK_TURN_POINTS of them) and the batch's last one; the
 *     angles of the kept points about the centre are unwrapped (each step
 *     less than half a turn for any turn slower than 5 turns per batch) and
 *     the span is max - min of the unwrapped angle. One turn measured so
 *     misses at most the angle between two kept points, so the limit is one
 *     turn less 1/APP_CALCHECK_TURN_POINTS of a turn (352.8 deg): exactly
 *     one turn per batch passes, 0.98 turns do not.
 */
#ifndef APP_CALCHECK_H
#define APP_CALCHECK_H

#include <stdbool.h>
#include <stdint.h>

#include "app_fmt.h"
#include "inc_chain_types.h"
#include "inc_checks.h"

#define APP_CALCHECK_TURN_DECIMATION 10u
#define APP_CALCHECK_TURN_POINTS 50u /* APP_CMD_BATCH_SAMPLES / DECIMATION */
#define APP_CALCHECK_TURN_MIN_BAM16 (65536UL - 65536UL / APP_CALCHECK_TURN_POINTS)

typedef struct {
    int32_t min[3];
    int32_t max[3];
    uint16_t n;
} app_spread3_t;

void app_spread3_init(app_spread3_t *s);
void app_spread3_add(app_spread3_t *s, const int16_t v[3]);
/* max - min of the worst axis (0 before any sample); *axis = its index */
uint32_t app_spread3_worst(const app_spread3_t *s, uint8_t *axis);

typedef struct {
    int32_t x[APP_CALCHECK_TURN_POINTS + 1u]; /* + the last sample */
    int32_t y[APP_CALCHECK_TURN_POINTS + 1u];
    int32_t min_x, max_x, min_y, max_y; /* of every sample: the centre (1.11) */
    uint16_t n; /* samples offered */
    uint8_t kept; /* points stored */
    bool extra; /* the latest sample is in x[kept], y[kept] */
} app_turn_t;

void app_turn_init(app_turn_t *t);
/* One sample's raw x, y (every sample of the batch; decimated inside). */
void app_turn_add(app_turn_t *t, int32_t x, int32_t y);
/* Span of the kept points' angle about the batch's own centre ((max + min) / 2
 * of x and y over every sample, (1.11), kept to the half count), in BAM16
 * steps (65536 = one turn; more than one turn is more than 65536). Fewer than
 * 2 points give 0. */
uint32_t app_turn_span_bam16(const app_turn_t *t);

/* "stillness" / "coverage" verdicts for the ERR line (app_cmd.c). */
typedef struct {
    bool ok;
    uint32_t measured; /* spread counts, or span BAM16 */
    uint32_t limit;
    uint8_t axis; /* stillness: worst axis */
    bool gyro; /* stillness: the worst is the gyro (else the accelerometer) */
} app_calcheck_t;

app_calcheck_t app_calcheck_still(const app_spread3_t *accel, const app_spread3_t *gyro);
app_calcheck_t app_calcheck_turn(const app_turn_t *t);

/* The check of one batch command, chosen by its letter: k stillness, a b the
 * MMC5633's turn, f g the BM1422's, any other none (always ok). */
typedef enum {
    APP_CHECK_NONE = 0,
    APP_CHECK_STILL,
    APP_CHECK_TURN_MMC,
    APP_CHECK_TURN_BM
} app_check_kind_t;

typedef struct {
    uint8_t kind; /* app_check_kind_t */
    app_spread3_t acc;
    app_spread3_t gyr;
    app_turn_t turn;
} app_calcheck_batch_t;

void app_calcheck_begin(app_calcheck_batch_t *b, char letter);
/* One sample: the IMU's raw accel and gyro (stillness), or one magnetometer's
 * raw x, y (turn); what the batch's kind does not check is ignored. */
void app_calcheck_imu(app_calcheck_batch_t *b, const int16_t accel[3], const int16_t gyro[3]);
void app_calcheck_mag(app_calcheck_batch_t *b, int32_t x, int32_t y);
/* The same from a whole raw sample (generated/inc_chain_types.h). */
void app_calcheck_raw(app_calcheck_batch_t *b, const inc_raw_t *raw);
/* May the batch's result be stored? */
app_calcheck_t app_calcheck_verdict(const app_calcheck_batch_t *b);

/* The refusal line of command `cmd` for a verdict that is not ok, e.g.
 *   ERR k: board moved: gyro_z spread 5895 counts > 19 (stillness limit); calibration kept
 *   ERR a: coverage 183.40 deg < 352.80 deg (one full turn); calibration kept */
void app_calcheck_line(app_line_t *l, char cmd, const app_calcheck_t *r);

#endif /* APP_CALCHECK_H */
