/* app_cmd.c - the terminal commands (see app_cmd.h).
 *
 * Every command that samples runs a generated chain (generated/inc_chains.h):
 * the chain says which parts it reads, its CSV columns and results and how to
 * print them (inc_field_t), and which parameters its batch writes. Nothing
 * here names a block, a field or a format: switching design.toml's
 * calibration path and regenerating changes what these commands compute. */
#include "app_cmd.h"

#include <stddef.h>
#include <string.h>

#include "app_calcheck.h"
#include "app_crc16.h"
#include "app_erase.h"
#include "app_fmt.h"
#include "app_log.h"
#include "app_out.h"
#include "app_params.h"
#include "app_sample.h"
#include "drv_cat24m01.h"
#include "hal.h"

/* slots `o` reads per poll while the ring has room for a line each */
#define APP_CMD_DUMP_PER_POLL 8u
/* `p`: an erased_pages=N progress line every this many erase steps (64 pages) */
#define APP_CMD_ERASE_PROGRESS_STEPS 512u
#define APP_CMD_ERASE_STEPS_PER_PAGE (DRV_CAT24M01_PAGE_BYTES / APP_LOG_ERASE_STEP_BYTES)
/* bytes a result block may need; BEGIN and results wait for this much room */
#define APP_CMD_RESULT_ROOM 768u
/* `t`: room one sample's reply needs before its line is run */
#define APP_CMD_PIL_ROOM 640u
/* `w`: with no line for this long the write is abandoned (nothing stored) */
#define APP_CMD_WRITE_TIMEOUT_MS 10000UL

typedef enum { PH_IDLE = 0,
               PH_BEGIN,
               PH_RUN,
               PH_FINISH } phase_t;

typedef enum {
    K_BATCH = 0, /* a chain over APP_CMD_BATCH_SAMPLES samples, red LED */
    K_STREAM, /* a chain until stopped */
    K_DUMP, /* o */
    K_ERASE, /* p: one erase step per pass, red LED */
    K_RESET, /* r: one calibration slot invalidated per pass */
    K_INSTANT, /* x: results only */
    K_HELP, /* ?: one line per command while the ring has room */
    K_LIST, /* s: the calibration, a group per pass while the ring has room */
    K_PIL, /* t: the chain on raw samples sent by the host */
    K_WRITE /* w: parameters sent by the host */
} kind_t;

typedef struct {
    char letter;
    kind_t kind;
    const char *name;
    const inc_chain_t *chain; /* the chain it runs, or NULL */
    const char *help;
} cmd_info_t;

static const cmd_info_t k_cmds[] = {
    {'a', K_BATCH, "mmc_hard_iron", &INC_CHAIN_MMC_HARD_IRON, "MMC hard-iron offsets (1.11): turn the board 360 deg about z"},
    {'b', K_BATCH, "mmc_soft_iron", &INC_CHAIN_MMC_SOFT_IRON, "MMC per-axis soft-iron scales (1.19)..(1.21): turn 360 deg"},
    {'c', K_BATCH, "mmc_hard_iron_check", &INC_CHAIN_MMC_HARD_IRON_CHECK, "MMC raw and hard-iron corrected (1.12)"},
    {'d', K_BATCH, "mmc_calibrated", &INC_CHAIN_MMC_CALIBRATED, "MMC calibrated counts, the design's calibration"},
    {'e', K_STREAM, "mmc_compass", &INC_CHAIN_MMC_COMPASS, "stream: MMC calibrated x, y and azimuth (2.12); e stops"},
    {'f', K_BATCH, "bm_hard_iron", &INC_CHAIN_BM_HARD_IRON, "BM hard-iron offsets (1.11): turn the board 360 deg about z"},
    {'g', K_BATCH, "bm_soft_iron", &INC_CHAIN_BM_SOFT_IRON, "BM per-axis soft-iron scales (1.19)..(1.21): turn 360 deg"},
    {'h', K_BATCH, "bm_hard_iron_check", &INC_CHAIN_BM_HARD_IRON_CHECK, "BM raw and hard-iron corrected (1.12)"},
    {'i', K_BATCH, "bm_calibrated", &INC_CHAIN_BM_CALIBRATED, "BM calibrated counts, the design's calibration"},
    {'j', K_STREAM, "bm_compass", &INC_CHAIN_BM_COMPASS, "stream: BM calibrated x, y and azimuth (2.12); j stops"},
    {'k', K_BATCH, "imu_offsets", &INC_CHAIN_IMU_OFFSETS, "accel and gyro offsets at rest (1.4) (1.8): board flat and still"},
    {'l', K_BATCH, "imu_calibrated", &INC_CHAIN_IMU_CALIBRATED, "IMU raw and calibrated counts"},
    {'m', K_STREAM, "tilt", &INC_CHAIN_TILT, "stream: calibrated accel and the tilt (2.7); m stops"},
    {'n', K_STREAM, "azimuth", &INC_CHAIN_AZIMUTH, "stream: filter (4.8), MMC, gyro (2.9) (2.10), tilt-compensated azimuths; n stops"},
    {'o', K_DUMP, "log_read", NULL, "print the EEPROM log"},
    {'p', K_ERASE, "eeprom_erase", NULL, "erase the EEPROM (the calibration in use is kept: rewritten before its old slot goes)"},
    {'s', K_LIST, "calibration_print", NULL, "print the calibration in use and where each part came from"},
    {'r', K_RESET, "calibration_reset", NULL, "reset the stored calibration to the generated defaults"},
    {'w', K_WRITE, "calibration_write", NULL, "write parameters: key=value lines, then crc=XXXX (inclino device calibrate)"},
    {'t', K_PIL, "processor_in_the_loop", &INC_CHAIN_DEVICE, "processor in the loop: raw samples in, the chain's outputs out; t ends"},
    {'x', K_INSTANT, "exact_output", NULL, "toggle exact output: every value as its integer (Q format, binary angle)"},
    {'?', K_HELP, "help", NULL, "this list"},
};
#define APP_CMD_COUNT (sizeof k_cmds / sizeof k_cmds[0])

static app_cal_t *s_cal;
static app_cal_source_t s_source;
static bool s_exact;

static struct {
    const cmd_info_t *info;
    phase_t phase;
    uint16_t n;
    uint32_t dropped0;
    bool stop;
    bool failed;
    bool storing; /* a calibration save waits for its read-back pass */
    const char *fail_part;
    drv_status_t fail_status;
    inc_raw_t raw;
    app_calcheck_batch_t check; /* stillness of k, turn of a, b, f, g (app_calcheck.h) */
    inc_chain_state_any_t st;
    inc_chain_out_any_t out;
    union {
        inc_chain_result_any_t res;
        struct {
            char line[APP_CMD_DATA_LINE_MAX + 1u];
            bool pending;
            uint32_t worst_us;
            uint16_t refused;
        } pil;
        struct {
            app_cal_t cal; /* the calibration in use with the lines applied */
            uint16_t crc;
            uint16_t lines;
            uint16_t refused;
            uint8_t written[INC_PARAM_GROUP_COUNT];
            uint32_t last_ms;
            bool crc_ok;
        } write;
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
        uint8_t list_index; /* ? and s: the next line or group to print */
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
    for (i = 0u; i < APP_CMD_COUNT; i++) {
        if (k_cmds[i].letter == c) {
            return &k_cmds[i];
        }
    }
    return NULL;
}

bool app_cmd_exists(char c)
{
    return find(c) != NULL;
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

bool app_cmd_takes_lines(void)
{
    return s_job.phase == PH_RUN && s_job.info != NULL &&
           (s_job.info->kind == K_PIL || s_job.info->kind == K_WRITE);
}

bool app_cmd_exact(void)
{
    return s_exact;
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

/* "<group>.<what>=" */
static void group_key(app_line_t *l, uint8_t g, const char *what)
{
    app_line_begin(l);
    app_line_str(l, INC_PARAM_GROUPS[g].name);
    app_line_char(l, '.');
    app_line_str(l, what);
    app_line_char(l, '=');
}

static void print_origin(uint8_t g)
{
    app_line_t l;
    const uint8_t o = s_cal->origin[g];
    group_key(&l, g, "origin");
    if (o == APP_CAL_ORIGIN_DEFAULT) {
        app_line_str(&l, "default");
    } else if (o == (uint8_t)APP_CAL_ORIGIN_HOST) {
        app_line_str(&l, "host");
    } else if (o >= (uint8_t)'a' && o <= (uint8_t)'z') {
        app_line_str(&l, "command_");
        app_line_char(&l, (char)o);
    } else {
        app_line_str(&l, "unknown");
    }
    (void)app_out_line(&l);
}

/* Every parameter of group g: "<key>=<value>" (exact mode: its integer). */
static void print_group(uint8_t g)
{
    uint8_t k;
    for (k = 0u; k < INC_PARAM_COUNT; k++) {
        app_line_t l;
        if (INC_PARAMS[k].group != g) {
            continue;
        }
        app_line_begin(&l);
        app_line_key(&l, INC_PARAMS[k].key);
        app_line_param(&l, &s_cal->params, k, s_exact);
        (void)app_out_line(&l);
    }
}

static void fail(const char *part, drv_status_t st)
{
    s_job.failed = true;
    s_job.fail_part = part;
    s_job.fail_status = st;
}

static void store_failed(drv_status_t st)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_str(&l, "ERR eeprom ");
    app_line_str(&l, drv_status_name(st));
    app_line_str(&l, ": calibration in use but not stored");
    (void)app_out_line(&l);
}

/* The save's first half (the page write); the read-back follows in a pass of
 * its own (store_finish): both together would pass the 10 ms sample period. */
static void store(void)
{
    const drv_status_t st = app_calstore_save_start(s_cal);
    if (st == DRV_OK) {
        s_job.storing = true;
    } else {
        store_failed(st);
    }
}

static void store_finish(void)
{
    const drv_status_t st = app_calstore_save_finish();
    s_job.storing = false;
    if (st == DRV_OK) {
        s_source = APP_CAL_SRC_EEPROM;
        res_str("stored", "yes");
        res_u32("generation", app_calstore_generation());
    } else {
        store_failed(st);
    }
}

/* --- chains (a..n) ------------------------------------------------------------ */

/* The raw channel k read by chain c (its part is one of c->sensors)? */
static bool reads_channel(const inc_chain_t *c, uint8_t k)
{
    return (c->sensors & INC_RAW_SENSOR[k]) != 0u;
}

/* "i,<outputs>"; exact output adds the raw counts the chain read ("raw_<channel>"):
 * each row is then the chain's inputs and outputs, bit for bit. */
static void chain_header(const inc_chain_t *c)
{
    app_line_t l;
    uint8_t k;
    app_line_begin(&l);
    app_line_char(&l, 'i');
    for (k = 0u; k < c->n_outputs; k++) {
        app_line_char(&l, ',');
        app_line_str(&l, c->outputs[k].name);
    }
    for (k = 0u; s_exact && k < INC_RAW_COUNT; k++) {
        if (reads_channel(c, k)) {
            app_line_str(&l, ",raw_");
            app_line_str(&l, INC_RAW_NAMES[k]);
        }
    }
    (void)app_out_line(&l);
}

static void chain_sample(const inc_chain_t *c)
{
    const char *part = "";
    const drv_status_t st = app_sample_read(c->sensors, &s_job.raw, &part);
    app_line_t l;
    uint8_t k;
    if (st != DRV_OK) {
        fail(part, st);
        return;
    }
    app_calcheck_raw(&s_job.check, &s_job.raw);
    inc_chain_step(c->id, &s_job.st, &s_cal->params, &s_job.raw, &s_job.out);
    app_line_begin(&l);
    app_line_u32(&l, s_job.n);
    for (k = 0u; k < c->n_outputs; k++) {
        app_line_char(&l, ',');
        app_line_field(&l, &s_job.out, &c->outputs[k], s_exact);
    }
    for (k = 0u; s_exact && k < INC_RAW_COUNT; k++) {
        if (reads_channel(c, k)) {
            app_line_char(&l, ',');
            app_line_i32(&l, inc_raw_get(&s_job.raw, k));
        }
    }
    (void)app_out_line(&l);
}

/* After a batch: its results; the parameters it wrote, stored. */
static void chain_finish(const inc_chain_t *c)
{
    uint8_t k;
    if (c->batch == 0u) {
        /* what the chain ran with */
        for (k = 0u; k < c->n_uses; k++) {
            print_origin(c->uses[k]);
            print_group(c->uses[k]);
        }
        return;
    }
    {
        /* a board that moved (k) or less than a full turn (a b f g): nothing
         * stored, the calibration in use stays (app_calcheck.h) */
        const app_calcheck_t r = app_calcheck_verdict(&s_job.check);
        if (!r.ok) {
            app_line_t l;
            app_calcheck_line(&l, s_job.info->letter, &r);
            (void)app_out_line(&l);
            return;
        }
    }
    inc_chain_finish(c->id, &s_job.st, &s_cal->params, &s_job.u.res);
    for (k = 0u; k < c->n_results; k++) {
        app_line_t l;
        app_line_begin(&l);
        app_line_key(&l, c->results[k].name);
        app_line_field(&l, &s_job.u.res, &c->results[k], s_exact);
        (void)app_out_line(&l);
    }
    for (k = 0u; k < c->n_writes; k++) {
        const uint8_t g = c->writes[k];
        app_line_t l;
        s_cal->origin[g] = (uint8_t)s_job.info->letter;
        group_key(&l, g, "written");
        /* a group off the design's path is kept for the commands that use it
         * (c, h) but does not change the compass */
        app_line_str(&l, (INC_PARAM_GROUPS[g].in_use != 0u) ? "in_use" : "not_on_design_path");
        (void)app_out_line(&l);
    }
    store();
}

/* --- t: processor in the loop -------------------------------------------------- */

static void pil_refuse(uint8_t field, const char *why)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_str(&l, "ERR t field ");
    app_line_str(&l, (field < INC_RAW_COUNT) ? INC_RAW_NAMES[field] : "(extra)");
    app_line_str(&l, " (position ");
    app_line_u32(&l, (uint32_t)field + 1u);
    app_line_str(&l, "): ");
    app_line_str(&l, why);
    (void)app_out_line(&l);
    s_job.u.pil.refused++;
}

/* One line "v1,...,v12" (INC_RAW_NAMES order) into s_job.raw; false: refused. */
static bool pil_parse(const char *text)
{
    uint8_t field = 0u;
    const char *p = text;
    for (;;) {
        const char *end = strchr(p, ',');
        const uint8_t len = (uint8_t)((end != NULL) ? (size_t)(end - p) : strlen(p));
        uint32_t bits = 0u;
        int8_t got;
        if (field >= INC_RAW_COUNT) {
            pil_refuse(field, "more fields than raw channels");
            return false;
        }
        got = app_parse_int(p, len, INC_CT_INT32, &bits);
        if (got != 0) {
            pil_refuse(field, (len == 0u) ? "empty" : "not an integer");
            return false;
        }
        if (inc_raw_set(&s_job.raw, field, (int32_t)bits) != 0) {
            pil_refuse(field, "outside the channel's range (models/system.py raw_sources)");
            return false;
        }
        field++;
        if (end == NULL) {
            break;
        }
        p = end + 1;
    }
    if (field != INC_RAW_COUNT) {
        pil_refuse(field, "missing");
        return false;
    }
    return true;
}

/* The chain on one sample: "<i>,<k>,<values from k>..." lines, then "<i>,us,<t>". */
static void pil_sample(const inc_chain_t *c)
{
    uint32_t t0;
    uint32_t us;
    uint8_t k = 0u;
    t0 = hal_micros();
    inc_chain_step(c->id, &s_job.st, &s_cal->params, &s_job.raw, &s_job.out);
    us = hal_micros() - t0;
    if (us > s_job.u.pil.worst_us) {
        s_job.u.pil.worst_us = us;
    }
    while (k < c->n_outputs) {
        app_line_t l;
        app_line_begin(&l);
        app_line_u32(&l, s_job.n);
        app_line_char(&l, ',');
        app_line_u32(&l, k);
        while (k < c->n_outputs && l.len < (uint8_t)(APP_LINE_MAX - 16u)) {
            app_line_char(&l, ',');
            app_line_field(&l, &s_job.out, &c->outputs[k], true);
            k++;
        }
        (void)app_out_line(&l);
    }
    {
        app_line_t l;
        app_line_begin(&l);
        app_line_u32(&l, s_job.n);
        app_line_str(&l, ",us,");
        app_line_u32(&l, us);
        (void)app_out_line(&l);
    }
    s_job.n++;
}

static void pil_run(void)
{
    if (s_job.stop) {
        s_job.phase = PH_FINISH;
        return;
    }
    if (!s_job.u.pil.pending || app_out_free() < APP_CMD_PIL_ROOM) {
        return;
    }
    s_job.u.pil.pending = false;
    if (pil_parse(s_job.u.pil.line)) {
        pil_sample(s_job.info->chain);
    }
}

/* --- w: parameters from the host ------------------------------------------------ */

static void write_refuse(const char *what, const char *text, uint8_t len)
{
    app_line_t l;
    app_line_begin(&l);
    app_line_str(&l, "ERR w line ");
    app_line_u32(&l, (uint32_t)s_job.u.write.lines);
    app_line_str(&l, ": ");
    app_line_str(&l, what);
    app_line_str(&l, " '");
    while (len > 0u && *text != '\0') {
        app_line_char(&l, *text);
        text++;
        len--;
    }
    app_line_char(&l, '\'');
    (void)app_out_line(&l);
    s_job.u.write.refused++;
}

static uint8_t hexval(char c)
{
    if (c >= '0' && c <= '9') {
        return (uint8_t)(c - '0');
    }
    if (c >= 'A' && c <= 'F') {
        return (uint8_t)(c - 'A' + 10);
    }
    if (c >= 'a' && c <= 'f') {
        return (uint8_t)(c - 'a' + 10);
    }
    return 0xFFu;
}

/* "crc=XXXX": the end of the write. */
static void write_crc(const char *hex)
{
    uint16_t v = 0u;
    uint8_t i;
    for (i = 0u; i < 4u; i++) {
        const uint8_t h = hexval(hex[i]);
        if (h == 0xFFu) {
            write_refuse("crc is not 4 hex digits", hex, 8u);
            s_job.phase = PH_FINISH;
            return;
        }
        v = (uint16_t)((uint16_t)(v << 4u) | h);
    }
    if (hex[4] != '\0') {
        write_refuse("crc is not 4 hex digits", hex, 8u);
    } else if (v != s_job.u.write.crc) {
        write_refuse("crc mismatch over the key=value lines, sent", hex, 4u);
    } else {
        s_job.u.write.crc_ok = true;
    }
    s_job.phase = PH_FINISH;
}

static void write_line(const char *text)
{
    const char *eq = strchr(text, '=');
    const uint8_t klen = (uint8_t)((eq != NULL) ? (size_t)(eq - text) : strlen(text));
    int16_t k;
    uint32_t bits = 0u;
    s_job.u.write.lines++;
    s_job.u.write.last_ms = hal_millis();
    if (eq != NULL && klen == 3u && memcmp(text, "crc", 3u) == 0) {
        write_crc(eq + 1);
        return;
    }
    s_job.u.write.crc = app_crc16_update(s_job.u.write.crc, (const uint8_t *)text,
                                         (uint16_t)strlen(text));
    s_job.u.write.crc = app_crc16_update(s_job.u.write.crc, (const uint8_t *)"\n", 1u);
    if (eq == NULL) {
        write_refuse("expected key=value, got", text, 40u);
        return;
    }
    k = app_param_find(text, klen);
    if (k < 0) {
        write_refuse("unknown key (generated/manifest.json chains.params)", text, klen);
        return;
    }
    if (app_parse_int(eq + 1, (uint8_t)strlen(eq + 1), INC_PARAMS[k].ctype, &bits) != 0 ||
        !app_param_in_range((uint8_t)k, bits)) {
        write_refuse("value outside the format range of", text, klen);
        return;
    }
    app_param_set_bits(&s_job.u.write.cal.params, (uint8_t)k, bits);
    s_job.u.write.written[INC_PARAMS[k].group] = 1u;
}

static void write_finish(void)
{
    uint8_t g;
    res_u32("lines", s_job.u.write.lines);
    if (!s_job.u.write.crc_ok || s_job.u.write.refused != 0u) {
        res_u32("refused", s_job.u.write.refused);
        res_str("stored", "no: the calibration in use is unchanged");
        return;
    }
    for (g = 0u; g < INC_PARAM_GROUP_COUNT; g++) {
        if (s_job.u.write.written[g] != 0u) {
            s_job.u.write.cal.origin[g] = (uint8_t)APP_CAL_ORIGIN_HOST;
        }
    }
    *s_cal = s_job.u.write.cal;
    store();
}

void app_cmd_line(const char *text)
{
    if (!app_cmd_takes_lines()) {
        return;
    }
    if (s_job.info->kind == K_WRITE) {
        write_line(text);
    } else if (text[0] == s_job.info->letter && text[1] == '\0') {
        s_job.stop = true; /* t ends the mode */
    } else if (s_job.u.pil.pending) {
        pil_refuse(0u, "a sample came before the reply to the last one");
    } else {
        size_t n = strlen(text);
        if (n > APP_CMD_DATA_LINE_MAX) {
            n = APP_CMD_DATA_LINE_MAX;
        }
        (void)memcpy(s_job.u.pil.line, text, n);
        s_job.u.pil.line[n] = '\0';
        s_job.u.pil.pending = true;
    }
}

/* --- o, p, s, r, x, ? ---------------------------------------------------------- */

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
                app_line_char(&l, ',');
                if (s_exact) {
                    app_line_u32(&l, rec.value_bam);
                } else {
                    app_line_bam16_deg(&l, rec.value_bam);
                }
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

static void help_step(void)
{
    while (s_job.u.list_index < APP_CMD_COUNT) {
        const cmd_info_t *c = &k_cmds[s_job.u.list_index];
        app_line_t l;
        if (app_out_free() < (uint16_t)(APP_LINE_MAX + 2u)) {
            return;
        }
        app_line_begin(&l);
        app_line_char(&l, c->letter);
        app_line_char(&l, ',');
        app_line_str(&l, c->name);
        app_line_char(&l, ',');
        app_line_str(&l, c->help);
        (void)app_out_line(&l);
        s_job.u.list_index++;
    }
    s_job.stop = true;
}

static void print_calibration(void)
{
    const char *slot_name = "none";
    app_line_t l;
    uint8_t g;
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
    app_line_begin(&l);
    app_line_key(&l, "params_layout");
    app_line_u32(&l, INC_PARAMS_LAYOUT);
    (void)app_out_line(&l);
    for (g = 0u; g < INC_PARAM_GROUP_COUNT; g++) {
        print_origin(g);
        if (INC_PARAM_GROUPS[g].fit[0] != '\0') {
            group_key(&l, g, "fit");
            app_line_str(&l, INC_PARAM_GROUPS[g].fit);
            (void)app_out_line(&l);
        }
        group_key(&l, g, "in_use");
        app_line_str(&l, (INC_PARAM_GROUPS[g].in_use != 0u) ? "yes" : "no");
        (void)app_out_line(&l);
    }
}

/* `s` lists more than the ring holds: one group per pass while there is room. */
static void calibration_step(void)
{
    if (s_job.u.list_index == 0u) {
        if (app_out_free() < APP_CMD_RESULT_ROOM) {
            return;
        }
        print_calibration();
        s_job.u.list_index = 1u;
        return;
    }
    while (s_job.u.list_index <= INC_PARAM_GROUP_COUNT) {
        if (app_out_free() < APP_CMD_RESULT_ROOM / 2u) {
            return;
        }
        print_group((uint8_t)(s_job.u.list_index - 1u));
        s_job.u.list_index++;
    }
    s_job.stop = true;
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
    s_job.storing = false;
    s_job.fail_part = "";
    s_job.fail_status = DRV_OK;
    (void)memset(&s_job.u, 0, sizeof s_job.u);
    if (info->chain != NULL) {
        inc_chain_init(info->chain->id, &s_job.st);
    }
    app_calcheck_begin(&s_job.check, c);
    if (info->kind == K_DUMP) {
        s_job.u.dump.end = app_log_used();
    } else if (info->kind == K_ERASE) {
        s_job.u.erase.keep = (s_source == APP_CAL_SRC_EEPROM) ? s_cal : NULL;
        s_job.u.erase.steps = app_erase_steps(s_job.u.erase.keep);
        s_job.u.erase.status = DRV_OK;
        s_job.u.erase.cal_status = DRV_OK;
    } else if (info->kind == K_WRITE) {
        s_job.u.write.cal = *s_cal;
        s_job.u.write.crc = APP_CRC16_INIT;
        s_job.u.write.last_ms = hal_millis();
    } else {
        /* nothing more to set up */
    }
}

static void begin_suffix(app_line_t *l, const cmd_info_t *info)
{
    if (info->kind == K_BATCH) {
        app_line_str(l, " samples=");
        app_line_u32(l, APP_CMD_BATCH_SAMPLES);
    } else if (info->kind == K_STREAM) {
        app_line_str(l, " stream stop=");
        app_line_char(l, info->letter);
    } else if (info->kind == K_DUMP) {
        app_line_str(l, " slots_used=");
        app_line_u32(l, s_job.u.dump.end);
    } else if (info->kind == K_ERASE) {
        app_line_str(l, " pages=");
        app_line_u32(l, DRV_CAT24M01_PAGES);
    } else if (info->kind == K_PIL) {
        app_line_str(l, " chain=");
        app_line_str(l, info->chain->name);
        app_line_str(l, " inputs=");
        app_line_u32(l, INC_RAW_COUNT);
        app_line_str(l, " outputs=");
        app_line_u32(l, info->chain->n_outputs);
        app_line_str(l, " stop=");
        app_line_char(l, info->letter);
    } else if (info->kind == K_WRITE) {
        app_line_str(l, " params_layout=");
        app_line_u32(l, INC_PARAMS_LAYOUT);
    } else {
        /* no count */
    }
    if (s_exact && info->chain != NULL) {
        app_line_str(l, " exact=1");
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
    begin_suffix(&l, info);
    (void)app_out_line(&l);
    if (info->chain != NULL && info->kind != K_PIL) {
        chain_header(info->chain);
    } else if (info->kind == K_DUMP) {
        (void)app_out_str("slot,seq,type,index,value_deg,time_ms");
    } else {
        /* no CSV */
    }
    s_job.dropped0 = app_out_dropped_total();
    if (info->kind == K_BATCH || info->kind == K_ERASE) {
        hal_led_set(HAL_LED_RED, true); /* busy: just before the first sample or step */
    }
    s_job.phase = (info->kind == K_INSTANT) ? PH_FINISH : PH_RUN;
}

static void sample_run(bool sample_due)
{
    const cmd_info_t *info = s_job.info;
    const bool batch = info->kind == K_BATCH;
    if (!batch && s_job.stop) {
        s_job.phase = PH_FINISH;
        return;
    }
    if (sample_due && !s_job.failed && (!batch || s_job.n < APP_CMD_BATCH_SAMPLES)) {
        chain_sample(info->chain);
        if (!s_job.failed) {
            s_job.n++;
        }
    }
    if (s_job.failed || (batch && s_job.n >= APP_CMD_BATCH_SAMPLES)) {
        if (batch) {
            hal_led_set(HAL_LED_RED, false); /* after the last sample */
        }
        s_job.phase = PH_FINISH;
    }
}

static void do_run(bool sample_due)
{
    switch (s_job.info->kind) {
    case K_BATCH:
    case K_STREAM:
        sample_run(sample_due);
        break;
    case K_DUMP:
        dump_step();
        break;
    case K_ERASE:
        erase_step();
        if (s_job.stop) {
            hal_led_set(HAL_LED_RED, false); /* after the last step */
        }
        break;
    case K_RESET:
        reset_step();
        break;
    case K_HELP:
        help_step();
        break;
    case K_LIST:
        calibration_step();
        break;
    case K_PIL:
        pil_run();
        break;
    case K_WRITE:
        if ((uint32_t)(hal_millis() - s_job.u.write.last_ms) >= APP_CMD_WRITE_TIMEOUT_MS) {
            write_refuse("no line for 10 s: the write is abandoned", "", 0u);
            s_job.phase = PH_FINISH;
        }
        break;
    case K_INSTANT:
    default:
        s_job.phase = PH_FINISH;
        break;
    }
    if (s_job.stop && s_job.info->kind != K_BATCH && s_job.info->kind != K_STREAM) {
        s_job.phase = PH_FINISH;
    }
}

static void finish_command(char c)
{
    if (s_job.failed) {
        app_line_t l;
        app_line_begin(&l);
        app_line_str(&l, "ERR ");
        app_line_str(&l, s_job.fail_part);
        app_line_char(&l, ' ');
        app_line_str(&l, drv_status_name(s_job.fail_status));
        app_line_str(&l, " at sample ");
        app_line_u32(&l, s_job.n);
        (void)app_out_line(&l);
    } else if (s_job.info->kind == K_BATCH) {
        chain_finish(s_job.info->chain);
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
    } else if (c == 'r') {
        const drv_status_t st = s_job.u.reset.status;
        if (st == DRV_OK) {
            app_cal_defaults(s_cal);
            s_source = APP_CAL_SRC_NONE;
        } /* else: the slot in use may still hold it: it stays in use */
        res_str("reset", (st == DRV_OK) ? "ok" : drv_status_name(st));
        res_str("calibration_source", app_cal_source_name(s_source));
    } else if (c == 'x') {
        s_exact = !s_exact;
        res_str("exact", s_exact ? "on" : "off");
    } else if (c == 't') {
        res_u32("samples", s_job.n);
        res_u32("refused", s_job.u.pil.refused);
        res_u32("worst_us", s_job.u.pil.worst_us);
    } else if (c == 'w') {
        write_finish();
    } else {
        /* e, j, m, n, s, ?: their lines are out already */
    }
}

static void do_finish(void)
{
    const char c = s_job.info->letter;
    app_line_t l;
    if (app_out_free() < APP_CMD_RESULT_ROOM) {
        return;
    }
    if (s_job.storing) {
        store_finish(); /* the pass after the write */
    } else {
        finish_command(c);
        if (s_job.storing) {
            return; /* END after the read-back */
        }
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
