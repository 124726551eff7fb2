/* app_cmd.c - terminal commands a..p, s, r (see app_cmd.h). */
#include "app_cmd.h"

#include <stddef.h>

#include "app_erase.h"
#include "app_fmt.h"
#include "app_imu.h"
#include "app_log.h"
#include "app_out.h"
#include "drv_bm1422.h"
#include "drv_cat24m01.h"
#include "drv_iim42652.h"
#include "drv_mmc5633.h"
#include "hal.h"
#include "inc_blocks.h"

/* unity scale factor of the magnetometer calibrate blocks (uQ3.13) */
#define APP_MAG_SCALE_ONE 8192u
/* slots `o` reads per poll while the ring has room for a line each */
#define APP_CMD_DUMP_PER_POLL 8u
/* `p`: an erased_pages=N progress line every this many erase steps (64 pages) */
#define APP_CMD_ERASE_PROGRESS_STEPS 512u
#define APP_CMD_ERASE_STEPS_PER_PAGE (DRV_CAT24M01_PAGE_BYTES / APP_LOG_ERASE_STEP_BYTES)
/* bytes a result block may need; BEGIN and results wait for this much room */
#define APP_CMD_RESULT_ROOM 768u

typedef enum { PH_IDLE = 0,
               PH_BEGIN,
               PH_RUN,
               PH_FINISH } phase_t;

typedef enum {
    K_BATCH = 0, /* APP_CMD_BATCH_SAMPLES samples, red LED */
    K_STREAM, /* until stopped */
    K_DUMP, /* o */
    K_ERASE, /* p: one erase step per pass, red LED */
    K_RESET, /* r: one slot invalidated per pass */
    K_INSTANT /* s: results only */
} kind_t;

/* what a magnetometer command does (a..e, f..j in the same order) */
typedef enum {
    MAG_HARD = 0, /* a f: min/max of the raw counts -> hard-iron offsets (1.11) */
    MAG_SOFT, /* b g: min/max -> per-axis soft-iron scales (1.19)..(1.21) */
    MAG_CHECK, /* c h: raw and hard-iron corrected (1.12) */
    MAG_CAL, /* d i: calibrated (1.12) (1.22) */
    MAG_COMPASS /* e j: calibrated x, y and the azimuth (2.12) */
} mag_op_t;

/* A magnetometer's calibrate-block parameters in one format-neutral view:
 * offsets hold the block's own raw value (off.u when its offset format is
 * unsigned, off.s when signed; see mag_desc_t.offset_signed). */
typedef struct {
    union {
        uint32_t u[3];
        int32_t s[3];
    } off;
    uint16_t scale[3]; /* uQ3.13 */
} mag_params_t;

/* One magnetometer: its names, formats and the bridges to its driver and its
 * generated blocks (written by APP_MAG_BLOCKS below). */
typedef struct {
    const char *part; /* part name in ERR lines */
    const char *key; /* key prefix in `s` */
    uint8_t cal_frac; /* fraction bits of the calibrate block's output */
    uint8_t offset_frac; /* fraction bits of the offsets */
    bool offset_signed;
    uint8_t flag_hard; /* app_cal_t.flags bits a / b set */
    uint8_t flag_soft;
    drv_status_t (*measure)(int32_t raw[3]);
    void (*minmax_init)(void);
    void (*minmax)(const int32_t raw[3]);
    int32_t (*extreme)(uint8_t axis, bool max); /* of the min/max block's state */
    void (*hard_iron)(mag_params_t *p); /* offsets from the min/max */
    void (*soft_iron)(mag_params_t *p); /* scale x, y from the min/max */
    void (*load)(mag_params_t *p); /* from the calibration in use */
    void (*save)(const mag_params_t *p); /* into the calibration in use */
    void (*calibrate)(const mag_params_t *p, const int32_t raw[3], int16_t cal[3]);
    uint16_t (*azimuth)(int16_t mx, int16_t my);
} mag_desc_t;

static const mag_desc_t k_mag_mmc;
static const mag_desc_t k_mag_bm;

typedef struct {
    char letter;
    kind_t kind;
    const char *name;
    const char *header; /* CSV header, NULL when none */
    const mag_desc_t *mag; /* magnetometer commands only */
    uint8_t mag_op; /* mag_op_t */
} cmd_info_t;

#define HDR_MAG_RAW "i,mx_raw,my_raw,mz_raw"
#define HDR_MAG_HI "i,mx_hi,my_hi,mz_hi"
#define HDR_MAG_CHECK "i,mx_raw,my_raw,mz_raw,mx_hi,my_hi,mz_hi"
#define HDR_MAG_CAL "i,mx_cal,my_cal,mz_cal"
#define HDR_MAG_COMPASS "i,mx_cal,my_cal,azimuth_deg"

static const cmd_info_t k_cmds[] = {
    {'a', K_BATCH, "mmc_hard_iron", HDR_MAG_RAW, &k_mag_mmc, MAG_HARD},
    {'b', K_BATCH, "mmc_soft_iron", HDR_MAG_HI, &k_mag_mmc, MAG_SOFT},
    {'c', K_BATCH, "mmc_hard_iron_check", HDR_MAG_CHECK, &k_mag_mmc, MAG_CHECK},
    {'d', K_BATCH, "mmc_calibrated", HDR_MAG_CAL, &k_mag_mmc, MAG_CAL},
    {'e', K_STREAM, "mmc_compass", HDR_MAG_COMPASS, &k_mag_mmc, MAG_COMPASS},
    {'f', K_BATCH, "bm_hard_iron", HDR_MAG_RAW, &k_mag_bm, MAG_HARD},
    {'g', K_BATCH, "bm_soft_iron", HDR_MAG_HI, &k_mag_bm, MAG_SOFT},
    {'h', K_BATCH, "bm_hard_iron_check", HDR_MAG_CHECK, &k_mag_bm, MAG_CHECK},
    {'i', K_BATCH, "bm_calibrated", HDR_MAG_CAL, &k_mag_bm, MAG_CAL},
    {'j', K_STREAM, "bm_compass", HDR_MAG_COMPASS, &k_mag_bm, MAG_COMPASS},
    {'k', K_BATCH, "imu_offsets", "i,ax_raw,ay_raw,az_raw,gx_raw,gy_raw,gz_raw", NULL, MAG_HARD},
    {'l', K_BATCH, "imu_calibrated",
     "i,ax_raw,ay_raw,az_raw,ax_cal,ay_cal,az_cal,gx_raw,gy_raw,gz_raw,gx_cal,gy_cal,gz_cal",
     NULL, MAG_HARD},
    {'m', K_STREAM, "tilt", "i,ax_cal,ay_cal,az_cal,tilt_deg", NULL, MAG_HARD},
    {'n', K_STREAM, "azimuth", "i,cf_azimuth_deg,mmc_azimuth_deg,gyro_rect_deg,gyro_trap_deg", NULL, MAG_HARD},
    {'o', K_DUMP, "log_read", "slot,seq,type,index,value_deg,time_ms", NULL, MAG_HARD},
    {'p', K_ERASE, "eeprom_erase", NULL, NULL, MAG_HARD},
    {'s', K_INSTANT, "calibration_print", NULL, NULL, MAG_HARD},
    {'r', K_RESET, "calibration_reset", NULL, NULL, MAG_HARD},
};

static app_cal_t *s_cal;
static app_cal_source_t s_source;

static struct {
    const cmd_info_t *info;
    phase_t phase;
    uint16_t n;
    uint32_t dropped0;
    bool stop;
    bool failed;
    const char *fail_part;
    drv_status_t fail_status;
    union {
        struct {
            union {
                inc_mmc_minmax_state_t mmc;
                inc_bm_minmax_state_t bm;
            } mm;
            int16_t hi_min[3]; /* hard-iron corrected extremes (b, g) */
            int16_t hi_max[3];
        } mag;
        struct {
            inc_accel_offset_accumulate_state_t acc;
            inc_gyro_offset_accumulate_state_t gyr;
        } imu;
        struct {
            inc_comp_filter_state_t cf;
            inc_gyro_rect_state_t rect;
            inc_gyro_trap_state_t trap;
        } az;
        struct {
            uint16_t slot;
            uint16_t end;
            uint16_t valid;
            uint16_t torn;
            uint16_t read_errors;
            uint16_t gaps;
        } dump;
        struct {
            uint16_t step; /* steps done (app_erase_step) */
            uint16_t steps; /* app_erase_steps(keep) */
            const app_cal_t *keep; /* the calibration in use, when stored; else NULL */
            drv_status_t status;
            drv_status_t cal_status; /* of the rewrite of keep */
            bool cal_written; /* keep written and read back */
        } erase;
        struct {
            uint8_t step; /* app_calstore_reset_step */
            drv_status_t status;
        } reset;
    } u;
} s_job;

void app_cmd_init(app_cal_t *cal, app_cal_source_t source)
{
    s_cal = cal;
    s_source = source;
    s_job.info = NULL;
    s_job.phase = PH_IDLE;
}

app_cal_source_t app_cmd_cal_source(void)
{
    return s_source;
}

static const cmd_info_t *find(char c)
{
    size_t i;
    for (i = 0u; i < sizeof k_cmds / sizeof k_cmds[0]; i++) {
        if (k_cmds[i].letter == c) {
            return &k_cmds[i];
        }
    }
    return NULL;
}

char app_cmd_running(void)
{
    return (s_job.phase == PH_IDLE || s_job.info == NULL) ? '\0' : s_job.info->letter;
}

bool app_cmd_begin_pending(void)
{
    return s_job.phase == PH_BEGIN;
}

bool app_cmd_is_stream(char c)
{
    const cmd_info_t *info = find(c);
    return info != NULL && info->kind == K_STREAM;
}

void app_cmd_stop(void)
{
    s_job.stop = true;
}

void app_cmd_abort(void)
{
    if (s_job.phase != PH_IDLE && s_job.info != NULL &&
        (s_job.info->kind == K_BATCH || s_job.info->kind == K_ERASE)) {
        hal_led_set(HAL_LED_RED, false);
    }
    if (s_job.phase == PH_RUN && s_job.info != NULL && s_job.info->kind == K_ERASE) {
        /* erased from the end down: what is left is a valid, shorter log */
        (void)app_log_open();
    }
    s_job.phase = PH_IDLE;
    s_job.info = NULL;
}

/* --- small output helpers ------------------------------------------------- */

static void res_str(const char *key, const char *value)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_key(&l, key);
    app_line_str(&l, value);
    (void)app_out_line(&l);
}

static void res_u32(const char *key, uint32_t v)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_key(&l, key);
    app_line_u32(&l, v);
    (void)app_out_line(&l);
}

static void res_sfix(const char *key, int32_t raw, uint8_t frac, uint8_t dec)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_key(&l, key);
    app_line_sfix(&l, raw, frac, dec);
    (void)app_out_line(&l);
}

static void csv_i(app_line_t *l, int32_t v)
{
    app_line_char(l, ',');
    app_line_i32(l, v);
}

static void csv_sfix(app_line_t *l, int32_t raw, uint8_t frac, uint8_t dec)
{
    app_line_char(l, ',');
    app_line_sfix(l, raw, frac, dec);
}

static void csv_deg16(app_line_t *l, uint16_t bam)
{
    app_line_char(l, ',');
    app_line_bam16_deg(l, bam);
}

static void csv_deg32(app_line_t *l, uint32_t bam)
{
    app_line_char(l, ',');
    app_line_bam32_deg(l, bam);
}

static void line_start(app_line_t *l)
{
    app_line_begin(l);
    app_line_u32(l, s_job.n);
}

static void fail(const char *part, drv_status_t st)
{
    s_job.failed = true;
    s_job.fail_part = part;
    s_job.fail_status = st;
}

static void store_result(uint8_t flag)
{
    drv_status_t st;
    s_cal->flags = (uint8_t)(s_cal->flags | flag);
    st = app_calstore_save(s_cal);
    if (st == DRV_OK) {
        s_source = APP_CAL_SRC_EEPROM;
        res_str("stored", "yes");
    } else {
        app_line_t l;
        app_line_begin(&l);
        app_line_str(&l, "ERR eeprom ");
        app_line_str(&l, drv_status_name(st));
        app_line_str(&l, ": calibration in use but not stored");
        (void)app_out_line(&l);
    }
}

/* --- magnetometers (a..e MMC5633, f..j BM1422) ------------------------------
 * One implementation for both; each magnetometer is a const descriptor
 * (mag_desc_t) whose functions bridge the generic int32_t / mag_params_t view
 * to its generated blocks' own types. The generated blocks of every
 * magnetometer share their field names, so APP_MAG_BLOCKS writes the bridge
 * for a block prefix; a third magnetometer is one APP_MAG_BLOCKS line, one
 * descriptor and its five k_cmds rows (and its state in s_job.u.mag.mm). */

static bool mag_read(const mag_desc_t *d, int32_t raw[3])
{
    const drv_status_t st = d->measure(raw);
    if (st != DRV_OK) {
        fail(d->part, st);
        return false;
    }
    return true;
}

/* Bridge functions of the magnetometer whose generated blocks are inc_PFX_*:
 * DRV_MEASURE/DRV_SAMPLE its driver, RAW_T the blocks' count type, OFF the
 * mag_params_t.off member its calibrate block's offset format uses (u or s)
 * and OFF_T that format's C type. */
#define APP_MAG_BLOCKS(PFX, DRV_MEASURE, DRV_SAMPLE, RAW_T, OFF, OFF_T)                    \
    static drv_status_t PFX##_measure(int32_t raw[3])                                      \
    {                                                                                       \
        DRV_SAMPLE m;                                                                       \
        const drv_status_t st = DRV_MEASURE(&m);                                            \
        raw[0] = m.raw[0];                                                                  \
        raw[1] = m.raw[1];                                                                  \
        raw[2] = m.raw[2];                                                                  \
        return st;                                                                          \
    }                                                                                       \
    static void PFX##_minmax_init(void)                                                     \
    {                                                                                       \
        inc_##PFX##_minmax_init(&s_job.u.mag.mm.PFX);                                       \
    }                                                                                       \
    static void PFX##_minmax(const int32_t raw[3])                                          \
    {                                                                                       \
        inc_##PFX##_minmax_in_t in;                                                         \
        inc_##PFX##_minmax_out_t out;                                                       \
        in.mx_cnt = (RAW_T)raw[0];                                                          \
        in.my_cnt = (RAW_T)raw[1];                                                          \
        in.mz_cnt = (RAW_T)raw[2];                                                          \
        inc_##PFX##_minmax_step(&s_job.u.mag.mm.PFX, &in, &out); /* (1.11) (1.19) */        \
    }                                                                                       \
    static int32_t PFX##_extreme(uint8_t axis, bool max)                                   \
    {                                                                                       \
        const inc_##PFX##_minmax_state_t *mm = &s_job.u.mag.mm.PFX;                         \
        if (axis == 0u) {                                                                   \
            return max ? mm->max_x_cnt : mm->min_x_cnt;                                     \
        }                                                                                   \
        if (axis == 1u) {                                                                   \
            return max ? mm->max_y_cnt : mm->min_y_cnt;                                     \
        }                                                                                   \
        return max ? mm->max_z_cnt : mm->min_z_cnt;                                         \
    }                                                                                       \
    static void PFX##_hard_iron(mag_params_t *p)                                            \
    {                                                                                       \
        const inc_##PFX##_minmax_state_t *mm = &s_job.u.mag.mm.PFX;                         \
        inc_##PFX##_hard_iron_in_t in;                                                      \
        inc_##PFX##_hard_iron_out_t out;                                                    \
        in.min_x_cnt = mm->min_x_cnt;                                                       \
        in.min_y_cnt = mm->min_y_cnt;                                                       \
        in.min_z_cnt = mm->min_z_cnt;                                                       \
        in.max_x_cnt = mm->max_x_cnt;                                                       \
        in.max_y_cnt = mm->max_y_cnt;                                                       \
        in.max_z_cnt = mm->max_z_cnt;                                                       \
        inc_##PFX##_hard_iron_step(&in, &out); /* (1.11) */                                 \
        p->off.OFF[0] = out.offset_x_cnt;                                                       \
        p->off.OFF[1] = out.offset_y_cnt;                                                       \
        p->off.OFF[2] = out.offset_z_cnt;                                                       \
    }                                                                                       \
    static void PFX##_soft_iron(mag_params_t *p)                                            \
    {                                                                                       \
        const inc_##PFX##_minmax_state_t *mm = &s_job.u.mag.mm.PFX;                         \
        inc_##PFX##_soft_iron_in_t in;                                                      \
        inc_##PFX##_soft_iron_out_t out;                                                    \
        in.min_x_cnt = mm->min_x_cnt;                                                       \
        in.min_y_cnt = mm->min_y_cnt;                                                       \
        in.max_x_cnt = mm->max_x_cnt;                                                       \
        in.max_y_cnt = mm->max_y_cnt;                                                       \
        inc_##PFX##_soft_iron_step(&in, &out); /* (1.19) (1.20) (1.21) */                   \
        p->scale[0] = out.scale_x;                                                          \
        p->scale[1] = out.scale_y;                                                          \
    }                                                                                       \
    static void PFX##_load(mag_params_t *p)                                                 \
    {                                                                                       \
        const inc_##PFX##_calibrate_params_t *c = &s_cal->PFX;                              \
        p->off.OFF[0] = c->offset_x_cnt;                                                        \
        p->off.OFF[1] = c->offset_y_cnt;                                                        \
        p->off.OFF[2] = c->offset_z_cnt;                                                        \
        p->scale[0] = c->scale_x;                                                           \
        p->scale[1] = c->scale_y;                                                           \
        p->scale[2] = c->scale_z;                                                           \
    }                                                                                       \
    static void PFX##_params(const mag_params_t *p, inc_##PFX##_calibrate_params_t *c)      \
    {                                                                                       \
        c->offset_x_cnt = (OFF_T)p->off.OFF[0];                                                 \
        c->offset_y_cnt = (OFF_T)p->off.OFF[1];                                                 \
        c->offset_z_cnt = (OFF_T)p->off.OFF[2];                                                 \
        c->scale_x = p->scale[0];                                                           \
        c->scale_y = p->scale[1];                                                           \
        c->scale_z = p->scale[2];                                                           \
    }                                                                                       \
    static void PFX##_save(const mag_params_t *p)                                           \
    {                                                                                       \
        PFX##_params(p, &s_cal->PFX);                                                       \
    }                                                                                       \
    static void PFX##_calibrate(const mag_params_t *p, const int32_t raw[3], int16_t cal[3]) \
    {                                                                                       \
        inc_##PFX##_calibrate_params_t c;                                                   \
        inc_##PFX##_calibrate_in_t in;                                                      \
        inc_##PFX##_calibrate_out_t out;                                                    \
        PFX##_params(p, &c);                                                                \
        in.mx_cnt = (RAW_T)raw[0];                                                          \
        in.my_cnt = (RAW_T)raw[1];                                                          \
        in.mz_cnt = (RAW_T)raw[2];                                                          \
        inc_##PFX##_calibrate_step(&c, &in, &out); /* (1.12) (1.22) */                      \
        cal[0] = out.mx_cal_cnt;                                                            \
        cal[1] = out.my_cal_cnt;                                                            \
        cal[2] = out.mz_cal_cnt;                                                            \
    }                                                                                       \
    static uint16_t PFX##_azimuth(int16_t mx, int16_t my)                                   \
    {                                                                                       \
        inc_##PFX##_azimuth_in_t in;                                                        \
        inc_##PFX##_azimuth_out_t out;                                                      \
        in.mx_cnt = mx;                                                                     \
        in.my_cnt = my;                                                                     \
        inc_##PFX##_azimuth_step(&in, &out); /* (2.12) */                                   \
        return out.azimuth_deg;                                                             \
    }

/* MMC5633: counts uQ16.0 offset binary, offsets uQ16.16, calibrated sQ13.2 */
APP_MAG_BLOCKS(mmc, drv_mmc5633_measure, drv_mmc5633_sample_t, uint16_t, u, uint32_t)
/* BM1422: counts sQ15.0, offsets sQ13.2, calibrated sQ14.1 */
APP_MAG_BLOCKS(bm, drv_bm1422_measure, drv_bm1422_sample_t, int16_t, s, int16_t)

#define APP_MAG_DESC(PFX)                                                                  \
    .measure = PFX##_measure, .minmax_init = PFX##_minmax_init, .minmax = PFX##_minmax,   \
    .extreme = PFX##_extreme, .hard_iron = PFX##_hard_iron, .soft_iron = PFX##_soft_iron, \
    .load = PFX##_load, .save = PFX##_save, .calibrate = PFX##_calibrate,                 \
    .azimuth = PFX##_azimuth

static const mag_desc_t k_mag_mmc = {
    .part = "mmc5633",
    .key = "mmc",
    .cal_frac = 2u,
    .offset_frac = 16u,
    .offset_signed = false,
    .flag_hard = APP_CAL_FLAG_MMC_HARD,
    .flag_soft = APP_CAL_FLAG_MMC_SOFT,
    APP_MAG_DESC(mmc),
};

static const mag_desc_t k_mag_bm = {
    .part = "bm1422",
    .key = "bm",
    .cal_frac = 1u,
    .offset_frac = 2u,
    .offset_signed = true,
    .flag_hard = APP_CAL_FLAG_BM_HARD,
    .flag_soft = APP_CAL_FLAG_BM_SOFT,
    APP_MAG_DESC(bm),
};

/* "[prefix_]name_<axis>=" */
static void mag_key(app_line_t *l, const char *prefix, const char *name, uint8_t axis)
{
    app_line_begin(l);
    if (prefix != NULL) {
        app_line_str(l, prefix);
        app_line_char(l, '_');
    }
    app_line_str(l, name);
    app_line_char(l, '_');
    app_line_char(l, (char)('x' + (char)axis));
    app_line_char(l, '=');
}

/* "name_<axis>=" and v / 2^frac with frac decimals (exact) */
static void mag_res(const char *name, uint8_t axis, int32_t v, uint8_t frac)
{
    app_line_t l;
    mag_key(&l, NULL, name, axis);
    app_line_sfix(&l, v, frac, frac);
    (void)app_out_line(&l);
}

/* offset_x..z in the calibrate block's format, 2 decimals */
static void mag_print_offsets(const mag_desc_t *d, const char *prefix, const mag_params_t *p)
{
    app_line_t l;
    uint8_t i;
    for (i = 0u; i < 3u; i++) {
        mag_key(&l, prefix, "offset", i);
        if (d->offset_signed) {
            app_line_sfix(&l, p->off.s[i], d->offset_frac, 2u);
        } else {
            app_line_ufix(&l, p->off.u[i], d->offset_frac, 2u);
        }
        (void)app_out_line(&l);
    }
}

/* scale_x..z, uQ3.13, 4 decimals */
static void mag_print_scales(const char *prefix, const mag_params_t *p)
{
    app_line_t l;
    uint8_t i;
    for (i = 0u; i < 3u; i++) {
        mag_key(&l, prefix, "scale", i);
        app_line_ufix(&l, p->scale[i], 13u, 4u);
        (void)app_out_line(&l);
    }
}

static void track_minmax(int16_t *mn, int16_t *mx, const int16_t v[3], bool first)
{
    uint8_t i;
    for (i = 0u; i < 3u; i++) {
        if (first || v[i] < mn[i]) {
            mn[i] = v[i];
        }
        if (first || v[i] > mx[i]) {
            mx[i] = v[i];
        }
    }
}

static void mag_sample(const mag_desc_t *d, mag_op_t op)
{
    int32_t raw[3];
    int16_t cal[3];
    mag_params_t p;
    app_line_t l;
    uint8_t i;

    if (!mag_read(d, raw)) {
        return;
    }
    line_start(&l);
    d->load(&p);
    if (op == MAG_HARD || op == MAG_SOFT) {
        d->minmax(raw); /* (1.11) (1.19) */
    }
    if (op == MAG_HARD || op == MAG_CHECK) {
        for (i = 0u; i < 3u; i++) {
            csv_i(&l, raw[i]);
        }
    }
    if (op != MAG_HARD) {
        if (op == MAG_SOFT || op == MAG_CHECK) {
            /* the calibration in use with unity scales: hard iron only (1.12) */
            p.scale[0] = APP_MAG_SCALE_ONE;
            p.scale[1] = APP_MAG_SCALE_ONE;
            p.scale[2] = APP_MAG_SCALE_ONE;
        }
        d->calibrate(&p, raw, cal); /* (1.12) (1.22) */
        if (op == MAG_SOFT) {
            track_minmax(s_job.u.mag.hi_min, s_job.u.mag.hi_max, cal, s_job.n == 0u);
        }
        csv_sfix(&l, cal[0], d->cal_frac, d->cal_frac);
        csv_sfix(&l, cal[1], d->cal_frac, d->cal_frac);
        if (op == MAG_COMPASS) {
            csv_deg16(&l, d->azimuth(cal[0], cal[1])); /* (2.12) */
        } else {
            csv_sfix(&l, cal[2], d->cal_frac, d->cal_frac);
        }
    }
    (void)app_out_line(&l);
}

static void mag_finish(const mag_desc_t *d, mag_op_t op)
{
    mag_params_t p;
    uint8_t i;

    d->load(&p);
    if (op == MAG_HARD) {
        d->hard_iron(&p); /* (1.11) */
        for (i = 0u; i < 3u; i++) {
            mag_res("max", i, d->extreme(i, true), 0u);
            mag_res("min", i, d->extreme(i, false), 0u);
        }
        mag_print_offsets(d, NULL, &p);
        d->save(&p);
        store_result(d->flag_hard);
    } else if (op == MAG_SOFT) {
        d->soft_iron(&p); /* (1.19) (1.20) (1.21): scale_x, scale_y; z kept */
        for (i = 0u; i < 3u; i++) {
            mag_res("max", i, s_job.u.mag.hi_max[i], d->cal_frac);
            mag_res("min", i, s_job.u.mag.hi_min[i], d->cal_frac);
        }
        /* delta = (max - min) / 2 (1.19): the raw span printed with one
         * binary fraction bit, i.e. exactly halved */
        for (i = 0u; i < 3u; i++) {
            mag_res("delta", i, d->extreme(i, true) - d->extreme(i, false), 1u);
        }
        mag_print_scales(NULL, &p);
        d->save(&p);
        store_result(d->flag_soft);
    } else {
        mag_print_offsets(d, NULL, &p);
        if (op != MAG_CHECK) {
            mag_print_scales(NULL, &p);
        }
    }
}

/* --- IIM-42652 (k..n) --------------------------------------------------------- */

static bool imu_read(drv_iim42652_sample_t *s)
{
    const drv_status_t st = drv_iim42652_read(s);
    if (st != DRV_OK) {
        fail("iim42652", st);
        return false;
    }
    return true;
}

static void print_imu_offsets(void)
{
    res_sfix("accel_offset_x", s_cal->accel.ax_offset_cnt, 2u, 2u);
    res_sfix("accel_offset_y", s_cal->accel.ay_offset_cnt, 2u, 2u);
    res_sfix("accel_offset_z", s_cal->accel.az_offset_cnt, 2u, 2u);
    res_sfix("gyro_offset_x", s_cal->gyro.gx_offset_cnt, 18u, 4u);
    res_sfix("gyro_offset_y", s_cal->gyro.gy_offset_cnt, 18u, 4u);
    res_sfix("gyro_offset_z", s_cal->gyro.gz_offset_cnt, 18u, 4u);
}

static void imu_sample(char c)
{
    drv_iim42652_sample_t s;
    app_line_t l;
    uint8_t i;

    if (!imu_read(&s)) {
        return;
    }
    line_start(&l);
    if (c == 'k') {
        inc_accel_offset_accumulate_in_t ain;
        inc_accel_offset_accumulate_out_t aout;
        ain.x_cnt = s.accel_raw[0];
        ain.y_cnt = s.accel_raw[1];
        ain.z_cnt = s.accel_raw[2];
        inc_accel_offset_accumulate_step(&s_job.u.imu.acc, &ain, &aout); /* (1.4) */
        app_imu_gyro_accumulate(&s_job.u.imu.gyr, &s); /* (1.8) */
        for (i = 0u; i < 3u; i++) {
            csv_i(&l, s.accel_raw[i]);
        }
        for (i = 0u; i < 3u; i++) {
            csv_i(&l, s.gyro_raw[i]);
        }
    } else if (c == 'l') {
        inc_accel_offset_apply_out_t a;
        inc_gyro_offset_apply_out_t g;
        app_imu_accel_cal(&s_cal->accel, &s, &a); /* (1.5) */
        app_imu_gyro_cal(&s_cal->gyro, &s, &g); /* (1.9) */
        for (i = 0u; i < 3u; i++) {
            csv_i(&l, s.accel_raw[i]);
        }
        csv_i(&l, a.ax_cal_cnt);
        csv_i(&l, a.ay_cal_cnt);
        csv_i(&l, a.az_cal_cnt);
        for (i = 0u; i < 3u; i++) {
            csv_i(&l, s.gyro_raw[i]);
        }
        csv_sfix(&l, g.gx_cal_cnt, 16u, 3u);
        csv_sfix(&l, g.gy_cal_cnt, 16u, 3u);
        csv_sfix(&l, g.gz_cal_cnt, 16u, 3u);
    } else { /* 'm' */
        inc_accel_offset_apply_out_t a;
        app_imu_accel_cal(&s_cal->accel, &s, &a); /* (1.5) */
        csv_i(&l, a.ax_cal_cnt);
        csv_i(&l, a.ay_cal_cnt);
        csv_i(&l, a.az_cal_cnt);
        csv_deg16(&l, app_imu_tilt(&a)); /* (2.7) */
    }
    (void)app_out_line(&l);
}

static void imu_finish(char c)
{
    if (c == 'k') {
        inc_accel_offset_finalize_in_t ain;
        inc_accel_offset_finalize_out_t aout;
        ain.sum_x_cnt = s_job.u.imu.acc.sum_x_cnt;
        ain.sum_y_cnt = s_job.u.imu.acc.sum_y_cnt;
        ain.sum_z_cnt = s_job.u.imu.acc.sum_z_cnt;
        ain.n = s_job.u.imu.acc.n;
        inc_accel_offset_finalize_step(&ain, &aout); /* (1.4), z less 1 g */
        s_cal->accel.ax_offset_cnt = aout.ax_offset_cnt;
        s_cal->accel.ay_offset_cnt = aout.ay_offset_cnt;
        s_cal->accel.az_offset_cnt = aout.az_offset_cnt;
        app_imu_gyro_offsets(&s_job.u.imu.gyr, &s_cal->gyro); /* (1.8) */
        print_imu_offsets();
        store_result(APP_CAL_FLAG_IMU);
    } else if (c == 'l') {
        print_imu_offsets();
    }
}

/* n: complementary filter (4.8), gyro rectangle (2.9) and trapezoid (2.10) */
static void azimuth_sample(void)
{
    drv_iim42652_sample_t s;
    int32_t raw[3];
    int16_t mc[3];
    mag_params_t mp;
    inc_gyro_offset_apply_out_t g;
    int32_t gz_dps;
    inc_mmc_azimuth_out_t azo;
    inc_comp_filter_in_t cfi;
    inc_comp_filter_out_t cfo;
    inc_gyro_rect_in_t ri;
    inc_gyro_rect_out_t ro;
    inc_gyro_trap_in_t ti;
    inc_gyro_trap_out_t to;
    app_line_t l;

    if (!imu_read(&s) || !mag_read(&k_mag_mmc, raw)) {
        return;
    }
    app_imu_gyro_cal(&s_cal->gyro, &s, &g); /* (1.9) */
    gz_dps = app_imu_gz_dps(&g);
    k_mag_mmc.load(&mp);
    k_mag_mmc.calibrate(&mp, raw, mc); /* (1.12) (1.22) */
    azo.azimuth_deg = k_mag_mmc.azimuth(mc[0], mc[1]); /* (2.12) */
    if (s_job.n == 0u) {
        /* start every angle at the first magnetometer azimuth, as the model
         * does (models/system.py initial_from): BAM16 -> BAM32 is << 16 */
        const uint32_t start = (uint32_t)azo.azimuth_deg << 16u;
        s_job.u.az.cf.azimuth_deg = start;
        s_job.u.az.cf.mag_hold_deg = azo.azimuth_deg;
        s_job.u.az.cf.gz_hold_dps = gz_dps;
        s_job.u.az.rect.azimuth_deg = start;
        s_job.u.az.trap.azimuth_deg = start;
        s_job.u.az.trap.gz_hold_dps = gz_dps;
    }
    cfi.gz_dps = gz_dps;
    cfi.mag_azimuth_deg = azo.azimuth_deg;
    inc_comp_filter_step(&s_job.u.az.cf, &cfi, &cfo);
    ri.gz_dps = gz_dps;
    inc_gyro_rect_step(&s_job.u.az.rect, &ri, &ro);
    ti.gz_dps = gz_dps;
    inc_gyro_trap_step(&s_job.u.az.trap, &ti, &to);
    line_start(&l);
    csv_deg32(&l, cfo.azimuth_deg);
    csv_deg16(&l, azo.azimuth_deg);
    csv_deg32(&l, ro.azimuth_deg);
    csv_deg32(&l, to.azimuth_deg);
    (void)app_out_line(&l);
}

/* --- o, p, s, r ------------------------------------------------------------ */

static void dump_step(void)
{
    uint8_t k;
    for (k = 0u; k < APP_CMD_DUMP_PER_POLL; k++) {
        app_log_record_t rec;
        app_log_slot_t st;
        app_line_t l;
        if (s_job.u.dump.slot >= s_job.u.dump.end) {
            s_job.stop = true;
            return;
        }
        if (app_out_free() < (uint16_t)(APP_LINE_MAX + 2u)) {
            return; /* wait for room: nothing is dropped while reading out */
        }
        st = app_log_read_slot(s_job.u.dump.slot, &rec);
        if (st == APP_LOG_SLOT_VALID) {
            app_line_begin(&l);
            app_line_u32(&l, s_job.u.dump.slot);
            app_line_char(&l, ',');
            app_line_u32(&l, rec.seq);
            app_line_char(&l, ',');
            app_line_str(&l, app_log_type_name(rec.type));
            if (rec.type == APP_LOG_TYPE_POWER_UP) {
                app_line_str(&l, ",,"); /* a marker: no index, no value */
            } else {
                app_line_char(&l, ',');
                app_line_u32(&l, rec.index);
                csv_deg16(&l, rec.value_bam);
            }
            app_line_char(&l, ',');
            app_line_u32(&l, rec.time_ms);
            (void)app_out_line(&l);
            s_job.u.dump.valid++;
        } else if (st == APP_LOG_SLOT_TORN) {
            s_job.u.dump.torn++;
        } else if (st == APP_LOG_SLOT_READ_ERROR) {
            s_job.u.dump.read_errors++;
        } else {
            s_job.u.dump.gaps++; /* an erased slot inside the used range */
        }
        s_job.u.dump.slot++;
    }
}

static void print_calibration(void)
{
    static const mag_desc_t *const k_mags[] = {&k_mag_mmc, &k_mag_bm};
    const char *slot_name = "none";
    size_t i;
    if (app_calstore_slot() == 0u) {
        slot_name = "A";
    } else if (app_calstore_slot() == 1u) {
        slot_name = "B";
    }
    res_str("calibration_source", app_cal_source_name(s_source));
    res_str("slot", slot_name);
    res_u32("generation", app_calstore_generation());
    res_str("slot_a", app_cal_slot_state_name(app_calstore_slot_state(0u)));
    res_str("slot_b", app_cal_slot_state_name(app_calstore_slot_state(1u)));
    res_u32("flags", s_cal->flags);
    print_imu_offsets();
    for (i = 0u; i < sizeof k_mags / sizeof k_mags[0]; i++) {
        mag_params_t p;
        k_mags[i]->load(&p);
        mag_print_offsets(k_mags[i], k_mags[i]->key, &p);
        mag_print_scales(k_mags[i]->key, &p);
    }
}

/* One erase step (one EEPROM write cycle) per pass: app_log_erase_step
 * says why one step fits in a sample period; app_erase.h gives the order
 * that keeps the calibration in use. */
static void erase_step(void)
{
    const uint16_t step = s_job.u.erase.step;
    const drv_status_t st = app_erase_step(step, s_job.u.erase.keep);
    if (st != DRV_OK) {
        s_job.u.erase.status = st;
        if (s_job.u.erase.keep != NULL && app_erase_step_is_calibration(step) &&
            !s_job.u.erase.cal_written) {
            s_job.u.erase.cal_status = st; /* the old slot stays untouched */
        }
        s_job.stop = true;
        return;
    }
    if (s_job.u.erase.keep != NULL && step == APP_LOG_ERASE_STEPS + 1u) {
        s_job.u.erase.cal_written = true; /* written and read back: in use */
    }
    s_job.u.erase.step++;
    if (s_job.u.erase.step >= s_job.u.erase.steps) {
        s_job.stop = true;
    } else if (s_job.u.erase.step % APP_CMD_ERASE_PROGRESS_STEPS == 0u &&
               s_job.u.erase.step <= APP_LOG_ERASE_STEPS &&
               app_out_free() >= (uint16_t)(APP_LINE_MAX + 2u)) {
        res_u32("erased_pages", s_job.u.erase.step / APP_CMD_ERASE_STEPS_PER_PAGE);
    } else {
        /* no progress line this step */
    }
}

/* Pages done: the log pages erased, then both calibration pages once the
 * calibration part has run (one of them holding the calibration in use). */
static uint16_t erased_pages(void)
{
    const uint16_t step = s_job.u.erase.step;
    if (step >= s_job.u.erase.steps) {
        return (uint16_t)DRV_CAT24M01_PAGES;
    }
    return (uint16_t)((step < APP_LOG_ERASE_STEPS ? step : APP_LOG_ERASE_STEPS) /
                      APP_CMD_ERASE_STEPS_PER_PAGE);
}

/* After the last step, in a pass of its own: the results. */
static void erase_finish(void)
{
    const drv_status_t st = s_job.u.erase.status;
    res_str("erase", (st == DRV_OK) ? "ok" : drv_status_name(st));
    res_u32("erased_pages", erased_pages());
    if (s_job.u.erase.cal_written) {
        res_str("calibration_rewritten", "yes");
    } else if (s_job.u.erase.cal_status != DRV_OK) {
        res_str("calibration_rewritten", drv_status_name(s_job.u.erase.cal_status));
    } else {
        res_str("calibration_rewritten", "no");
    }
    if (st == DRV_OK && s_job.u.erase.keep == NULL) {
        s_source = APP_CAL_SRC_NONE; /* nothing is stored now */
    }
}

/* One slot per pass: app_calstore_reset_step (the slot not in use first). */
static void reset_step(void)
{
    const drv_status_t st = app_calstore_reset_step(s_job.u.reset.step);
    if (st != DRV_OK) {
        s_job.u.reset.status = st;
        s_job.stop = true;
        return;
    }
    s_job.u.reset.step++;
    if (s_job.u.reset.step >= APP_CAL_RESET_STEPS) {
        s_job.stop = true;
    }
}

/* --- the job machine ------------------------------------------------------- */

void app_cmd_start(char c)
{
    const cmd_info_t *info = find(c);
    if (info == NULL || s_job.phase != PH_IDLE) {
        return;
    }
    s_job.info = info;
    s_job.phase = PH_BEGIN;
    s_job.n = 0u;
    s_job.stop = false;
    s_job.failed = false;
    s_job.fail_part = "";
    s_job.fail_status = DRV_OK;
    if (info->mag != NULL && (info->mag_op == MAG_HARD || info->mag_op == MAG_SOFT)) {
        info->mag->minmax_init();
    }
    switch (c) {
    case 'k':
        inc_accel_offset_accumulate_init(&s_job.u.imu.acc);
        inc_gyro_offset_accumulate_init(&s_job.u.imu.gyr);
        break;
    case 'n':
        inc_comp_filter_init(&s_job.u.az.cf);
        inc_gyro_rect_init(&s_job.u.az.rect);
        inc_gyro_trap_init(&s_job.u.az.trap);
        break;
    case 'o':
        s_job.u.dump.slot = 0u;
        s_job.u.dump.end = app_log_used();
        s_job.u.dump.valid = 0u;
        s_job.u.dump.torn = 0u;
        s_job.u.dump.read_errors = 0u;
        s_job.u.dump.gaps = 0u;
        break;
    case 'p':
        s_job.u.erase.step = 0u;
        s_job.u.erase.keep = (s_source == APP_CAL_SRC_EEPROM) ? s_cal : NULL;
        s_job.u.erase.steps = app_erase_steps(s_job.u.erase.keep);
        s_job.u.erase.status = DRV_OK;
        s_job.u.erase.cal_status = DRV_OK;
        s_job.u.erase.cal_written = false;
        break;
    case 'r':
        s_job.u.reset.step = 0u;
        s_job.u.reset.status = DRV_OK;
        break;
    default:
        break;
    }
}

static void do_begin(void)
{
    const cmd_info_t *info = s_job.info;
    app_line_t l;
    if (app_out_free() < APP_CMD_RESULT_ROOM) {
        return;
    }
    app_line_begin(&l);
    app_line_str(&l, "BEGIN ");
    app_line_char(&l, info->letter);
    app_line_char(&l, ' ');
    app_line_str(&l, info->name);
    if (info->kind == K_BATCH) {
        app_line_str(&l, " samples=");
        app_line_u32(&l, APP_CMD_BATCH_SAMPLES);
    } else if (info->kind == K_STREAM) {
        app_line_str(&l, " stream stop=");
        app_line_char(&l, info->letter);
    } else if (info->kind == K_DUMP) {
        app_line_str(&l, " slots_used=");
        app_line_u32(&l, s_job.u.dump.end);
    } else if (info->kind == K_ERASE) {
        app_line_str(&l, " pages=");
        app_line_u32(&l, DRV_CAT24M01_PAGES);
    } else {
        /* no count */
    }
    (void)app_out_line(&l);
    if (info->header != NULL) {
        (void)app_out_str(info->header);
    }
    s_job.dropped0 = app_out_dropped_total();
    if (info->kind == K_BATCH || info->kind == K_ERASE) {
        hal_led_set(HAL_LED_RED, true); /* busy: just before the first sample or step */
    }
    s_job.phase = (info->kind == K_INSTANT) ? PH_FINISH : PH_RUN;
}

static void do_sample(const cmd_info_t *info)
{
    const char c = info->letter;
    if (info->mag != NULL) {
        mag_sample(info->mag, (mag_op_t)info->mag_op);
    } else if (c == 'n') {
        azimuth_sample();
    } else {
        imu_sample(c);
    }
    if (!s_job.failed) {
        s_job.n++;
    }
}

static void do_run(bool sample_due)
{
    const cmd_info_t *info = s_job.info;
    switch (info->kind) {
    case K_BATCH:
        if (sample_due && !s_job.failed && s_job.n < APP_CMD_BATCH_SAMPLES) {
            do_sample(info);
        }
        if (s_job.failed || s_job.n >= APP_CMD_BATCH_SAMPLES) {
            hal_led_set(HAL_LED_RED, false); /* after the last sample */
            s_job.phase = PH_FINISH;
        }
        break;
    case K_STREAM:
        if (s_job.stop) {
            s_job.phase = PH_FINISH;
            break;
        }
        if (sample_due && !s_job.failed) {
            do_sample(info);
        }
        if (s_job.failed) {
            s_job.phase = PH_FINISH;
        }
        break;
    case K_DUMP:
        dump_step();
        if (s_job.stop) {
            s_job.phase = PH_FINISH;
        }
        break;
    case K_ERASE:
        erase_step();
        if (s_job.stop) {
            hal_led_set(HAL_LED_RED, false); /* after the last step */
            s_job.phase = PH_FINISH;
        }
        break;
    case K_RESET:
        reset_step();
        if (s_job.stop) {
            s_job.phase = PH_FINISH;
        }
        break;
    case K_INSTANT:
    default:
        s_job.phase = PH_FINISH;
        break;
    }
}

static void do_finish(void)
{
    const char c = s_job.info->letter;
    app_line_t l;
    if (app_out_free() < APP_CMD_RESULT_ROOM) {
        return;
    }
    if (s_job.failed) {
        app_line_begin(&l);
        app_line_str(&l, "ERR ");
        app_line_str(&l, s_job.fail_part);
        app_line_char(&l, ' ');
        app_line_str(&l, drv_status_name(s_job.fail_status));
        app_line_str(&l, " at sample ");
        app_line_u32(&l, s_job.n);
        (void)app_out_line(&l);
    } else if (s_job.info->mag != NULL && s_job.info->mag_op != MAG_COMPASS) {
        mag_finish(s_job.info->mag, (mag_op_t)s_job.info->mag_op);
    } else if (c == 'k' || c == 'l') {
        imu_finish(c);
    } else if (c == 'o') {
        res_u32("records", s_job.u.dump.valid);
        res_u32("torn_skipped", s_job.u.dump.torn);
        res_u32("gaps_skipped", s_job.u.dump.gaps);
        if (s_job.u.dump.read_errors != 0u) {
            res_u32("read_errors", s_job.u.dump.read_errors);
        }
        res_u32("slots_used", app_log_used());
        res_u32("slots_total", APP_LOG_SLOTS);
        res_str("log_status", app_log_status_name(app_log_status()));
    } else if (c == 'p') {
        erase_finish();
    } else if (c == 's') {
        print_calibration();
    } else if (c == 'r') {
        const drv_status_t st = s_job.u.reset.status;
        if (st == DRV_OK) {
            app_cal_defaults(s_cal);
            s_source = APP_CAL_SRC_NONE;
        } /* else: the slot in use may still hold it: it stays in use */
        res_str("reset", (st == DRV_OK) ? "ok" : drv_status_name(st));
        res_str("calibration_source", app_cal_source_name(s_source));
    } else {
        /* e, j, m, n: their lines are out already */
    }
    if (s_job.info->kind == K_STREAM) {
        res_u32("samples", s_job.n);
    }
    if (s_job.info->kind == K_BATCH || s_job.info->kind == K_STREAM) {
        res_u32("dropped_lines", app_out_dropped_total() - s_job.dropped0);
    }
    app_line_begin(&l);
    app_line_str(&l, "END ");
    app_line_char(&l, c);
    (void)app_out_line(&l);
    s_job.phase = PH_IDLE;
    s_job.info = NULL;
}

void app_cmd_poll(bool sample_due)
{
    if (s_job.phase == PH_BEGIN) {
        do_begin();
    } else if (s_job.phase == PH_RUN) {
        do_run(sample_due);
    } else if (s_job.phase == PH_FINISH) {
        /* A pass of its own, not the last sample's: storing a calibration
         * (EEPROM write cycle + read-back, about 8 ms) after the last MMC
         * sample (about 4 ms) would pass the 10 ms of one sample period. */
        do_finish();
    } else {
        /* idle */
    }
}
