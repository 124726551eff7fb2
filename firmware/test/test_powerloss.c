/*
 * test_powerloss.c - power cut after every single byte written, against the
 * simulated CAT24M01 (firmware/hal/host/sim_cat24m01.c,
 * hal_host_eeprom_power_loss_after) and the real driver, calibration store
 * and log:
 *   - a calibration save into slot B and into slot A;
 *   - a log record append;
 *   - a failed append (the part NACKs) followed by a restart, and the
 *     append written again after it, cut at every byte;
 *   - every step of `p` (app_erase_step: the whole log area, the
 *     calibration rewritten, the old slot erased), every byte of each;
 *   - both steps of `r`.
 * After each cut: power back, a restart (app_calstore_load, app_log_open)
 * on the same memory, then the checks: the store yields the previous or the
 * new calibration, never another one (the older generation, the defaults, a
 * mix); the log keeps every earlier acknowledged record, visible (inside the
 * used range) and unchanged; the next append goes after them. Each sweep
 * prints its counts: cuts tried and outcomes; any bad outcome fails.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>

#include "app_calstore.h"
#include "app_erase.h"
#include "app_log.h"
#include "app_params.h"
#include "drv_cat24m01.h"
#include "hal.h"
#include "hal_host.h"
#include "unity.h"

#define LOG_RECORDS 40u /* acknowledged records before the operation (2.5 pages) */

typedef struct {
    const char *name;
    uint32_t cuts;
    uint32_t previous; /* the state before the operation */
    uint32_t next; /* the state after it */
    uint32_t bad;
} tally_t;

static uint8_t s_before[DRV_CAT24M01_SIZE_BYTES];
static uint8_t s_cal_prev[APP_LOG_START_ADDR];

static void tally_print(const tally_t *t)
{
    printf("powerloss: %-34s cuts=%-6lu previous=%-6lu new=%-6lu bad=%lu\n", t->name,
           (unsigned long)t->cuts, (unsigned long)t->previous, (unsigned long)t->next,
           (unsigned long)t->bad);
    TEST_ASSERT_EQUAL_UINT32_MESSAGE(0u, t->bad, t->name);
    TEST_ASSERT_EQUAL_UINT32(t->cuts, t->previous + t->next + t->bad);
}

static void fresh_part(void)
{
    hal_host_reset(); /* clock 0, EEPROM erased, no faults */
    hal_init();
    TEST_ASSERT_EQUAL(DRV_OK, drv_cat24m01_init());
}

/* Power back, then what start-up does with the memory. */
static app_cal_source_t restart(app_cal_t *cal)
{
    hal_host_eeprom_power_restore();
    hal_host_fault_clear(HAL_HOST_DEV_EEPROM);
    TEST_ASSERT_EQUAL(DRV_OK, drv_cat24m01_init());
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    return app_calstore_load(cal);
}

/* Distinct calibrations: every parameter and origin differs between seeds
 * (raw bits, whatever each parameter's range: the store keeps bits). */
static void make_cal(app_cal_t *c, int16_t seed)
{
    uint8_t k;
    uint8_t g;
    app_cal_defaults(c);
    for (k = 0u; k < INC_PARAM_COUNT; k++) {
        app_param_set_bits(&c->params, k,
                           (uint32_t)((uint32_t)(uint16_t)seed * 2654435761UL + (uint32_t)k * 40503UL));
    }
    for (g = 0u; g < INC_PARAM_GROUP_COUNT; g++) {
        c->origin[g] = (uint8_t)("abfgkw"[((uint16_t)seed + g) % 6u]);
    }
}

static bool same_cal(const app_cal_t *a, const app_cal_t *b)
{
    uint8_t ea[APP_CAL_BLOCK_BYTES];
    uint8_t eb[APP_CAL_BLOCK_BYTES];
    app_cal_encode(a, 0u, ea);
    app_cal_encode(b, 0u, eb);
    return memcmp(ea, eb, sizeof ea) == 0;
}

/* The expected record of slot i of the test log. */
static void log_record(uint16_t i, app_log_record_t *r)
{
    r->type = (uint8_t)(APP_LOG_TYPE_COMPASS + i % 3u);
    r->index = (uint16_t)(i * 10u);
    r->value_bam = (uint16_t)(i * 1009u);
    r->seq = i;
    r->time_ms = 1000u + 100u * i;
}

/* Append the expected record i of the test log. */
static app_log_status_t append_as(uint16_t i)
{
    app_log_record_t r;
    log_record(i, &r);
    return app_log_append(r.type, r.index, r.value_bam, r.time_ms);
}

static void append_log(uint16_t n)
{
    uint16_t i;
    for (i = app_log_used(); i < n; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, append_as(i));
    }
}

static bool slot_erased(uint16_t slot)
{
    const uint8_t *m = hal_host_eeprom_array() + APP_LOG_START_ADDR + (uint32_t)slot * 16u;
    uint8_t k;
    for (k = 0u; k < APP_LOG_RECORD_BYTES; k++) {
        if (m[k] != 0xFFu) {
            return false;
        }
    }
    return true;
}

/* The log after a restart keeps the acknowledged records 0..n-1, each one
 * unchanged and inside the used range, or (erased == true, during `p`) has
 * lost a tail of them: every record still in the memory is unchanged or
 * torn by the cut step and lies inside the used range. */
static bool log_kept(uint16_t n, bool may_shrink)
{
    uint16_t i;
    for (i = 0u; i < n; i++) {
        app_log_record_t want;
        app_log_record_t got;
        app_log_slot_t st;
        if (may_shrink && slot_erased(i)) {
            continue;
        }
        if (i >= app_log_used()) {
            return false; /* hidden: the next append would go over it */
        }
        log_record(i, &want);
        st = app_log_read_slot(i, &got);
        if (st == APP_LOG_SLOT_TORN && may_shrink) {
            continue; /* half-erased by the cut step */
        }
        if (st != APP_LOG_SLOT_VALID || got.type != want.type || got.index != want.index ||
            got.value_bam != want.value_bam || got.time_ms != want.time_ms) {
            return false;
        }
        /* the log's own sequence numbers: from the append order */
        if (!may_shrink && got.seq < i) {
            return false;
        }
    }
    return true;
}

/* --- the calibration store ------------------------------------------------ */

/* Save `next` over a store holding `prev` (newest) and maybe an older one,
 * cut after every byte; the restart yields prev or next. */
static void sweep_save(tally_t *t, const app_cal_t *older, const app_cal_t *prev,
                       const app_cal_t *next)
{
    uint32_t total;
    uint32_t b;
    app_cal_t cal;
    fresh_part();
    (void)app_calstore_load(&cal);
    if (older != NULL) {
        TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(older));
    }
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(prev));
    memcpy(s_before, hal_host_eeprom_array(), APP_LOG_START_ADDR);
    hal_host_eeprom_stats_clear();
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(next));
    total = hal_host_eeprom_bytes_committed();
    TEST_ASSERT_EQUAL_UINT32(APP_CAL_BLOCK_BYTES, total);
    for (b = 0u; b <= total; b++) {
        app_cal_source_t src;
        memcpy(hal_host_eeprom_array(), s_before, APP_LOG_START_ADDR);
        TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&cal)); /* prev in use */
        TEST_ASSERT_TRUE(same_cal(&cal, prev));
        hal_host_eeprom_power_loss_after(b);
        (void)app_calstore_save(next);
        src = restart(&cal);
        t->cuts++;
        if (src == APP_CAL_SRC_EEPROM && same_cal(&cal, prev)) {
            t->previous++;
        } else if (src == APP_CAL_SRC_EEPROM && same_cal(&cal, next)) {
            t->next++;
        } else {
            t->bad++;
            printf("powerloss: %s: cut after byte %lu: source %s\n", t->name, (unsigned long)b,
                   app_cal_source_name(src));
        }
    }
}

static void test_a_cut_at_every_byte_of_a_calibration_save_keeps_the_previous_or_the_new(void)
{
    app_cal_t c1;
    app_cal_t c2;
    app_cal_t c3;
    tally_t into_b = {"calibration save into slot B", 0u, 0u, 0u, 0u};
    tally_t into_a = {"calibration save into slot A", 0u, 0u, 0u, 0u};
    make_cal(&c1, 11);
    make_cal(&c2, 222);
    make_cal(&c3, 3333);
    /* A holds c1 (in use), the save of c2 goes to the empty B */
    sweep_save(&into_b, NULL, &c1, &c2);
    /* A c1 (older), B c2 (in use): the save of c3 goes over c1 in A */
    sweep_save(&into_a, &c1, &c2, &c3);
    tally_print(&into_b);
    tally_print(&into_a);
    TEST_ASSERT_TRUE(into_b.next > 0u && into_b.previous > 0u);
    TEST_ASSERT_TRUE(into_a.next > 0u && into_a.previous > 0u);
}

/* --- the log -------------------------------------------------------------- */

static void test_a_cut_at_every_byte_of_a_log_append_keeps_every_earlier_record(void)
{
    tally_t t = {"log record append", 0u, 0u, 0u, 0u};
    uint32_t b;
    app_cal_t cal;
    fresh_part();
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    append_log(LOG_RECORDS);
    memcpy(s_before, hal_host_eeprom_array(), sizeof s_before);
    for (b = 0u; b <= APP_LOG_RECORD_BYTES; b++) {
        app_log_record_t r;
        memcpy(hal_host_eeprom_array(), s_before, sizeof s_before);
        TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
        TEST_ASSERT_EQUAL_UINT16(LOG_RECORDS, app_log_used());
        hal_host_eeprom_power_loss_after(b);
        (void)append_as(LOG_RECORDS);
        (void)restart(&cal);
        t.cuts++;
        /* every earlier record kept; the cut one valid (new), or torn or
         * absent (previous); then the next record goes after all of them */
        if (!log_kept(LOG_RECORDS, false)) {
            t.bad++;
            continue;
        }
        if (app_log_read_slot(LOG_RECORDS, &r) == APP_LOG_SLOT_VALID &&
            app_log_used() == LOG_RECORDS + 1u) {
            t.next++;
        } else {
            t.previous++;
        }
        if (append_as(LOG_RECORDS + 1u) != APP_LOG_OK || !log_kept(LOG_RECORDS, false)) {
            t.bad++;
            t.previous--;
        }
    }
    tally_print(&t);
    TEST_ASSERT_EQUAL_UINT32(1u, t.next); /* only the cut after its last byte */
}

static void test_a_failed_append_then_a_restart_keeps_every_record(void)
{
    /* the part NACKs one append (nothing written), 20 more go in, the cut
     * then falls at every byte of the next append; each restart finds all
     * acknowledged records (none hidden behind the failed one), and the
     * next append goes after them */
    tally_t t = {"failed append, more, cut, restart", 0u, 0u, 0u, 0u};
    const uint16_t acked = (uint16_t)(LOG_RECORDS + 20u);
    uint32_t b;
    app_cal_t cal;
    app_log_record_t r;
    uint16_t i;
    fresh_part();
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    append_log(LOG_RECORDS);
    hal_host_fault_set(HAL_HOST_DEV_EEPROM, HAL_HOST_FAULT_NACK);
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, append_as(LOG_RECORDS));
    hal_host_fault_clear(HAL_HOST_DEV_EEPROM);
    append_log(acked);
    /* a restart right away: all of them */
    (void)restart(&cal);
    TEST_ASSERT_EQUAL_UINT16(acked, app_log_used());
    TEST_ASSERT_TRUE(log_kept(acked, false));
    memcpy(s_before, hal_host_eeprom_array(), sizeof s_before);
    for (b = 0u; b <= APP_LOG_RECORD_BYTES; b++) {
        memcpy(hal_host_eeprom_array(), s_before, sizeof s_before);
        TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
        hal_host_fault_set(HAL_HOST_DEV_EEPROM, HAL_HOST_FAULT_NACK); /* fails again */
        TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, append_as(acked));
        hal_host_fault_clear(HAL_HOST_DEV_EEPROM);
        hal_host_eeprom_power_loss_after(b); /* and the next one is cut */
        (void)append_as(acked);
        (void)restart(&cal);
        t.cuts++;
        if (!log_kept(acked, false)) {
            t.bad++;
            continue;
        }
        for (i = 0u; i < 3u; i++) {
            if (append_as((uint16_t)(acked + 1u + i)) != APP_LOG_OK) {
                break;
            }
        }
        (void)restart(&cal);
        if (i < 3u || !log_kept(acked, false) || app_log_used() < acked + 3u) {
            t.bad++;
        } else if (app_log_read_slot(acked, &r) == APP_LOG_SLOT_VALID && r.index == acked * 10u) {
            t.next++;
        } else {
            t.previous++;
        }
    }
    tally_print(&t);
}

/* --- p and r -------------------------------------------------------------- */

/* The memory a step writes: [*addr, *addr + *len). */
static void step_range(uint16_t step, uint32_t *addr, uint32_t *len)
{
    if (!app_erase_step_is_calibration(step)) {
        *addr = APP_LOG_START_ADDR +
                (uint32_t)(APP_LOG_ERASE_STEPS - 1u - step) * APP_LOG_ERASE_STEP_BYTES;
        *len = APP_LOG_ERASE_STEP_BYTES;
    } else {
        *addr = 0u; /* the two calibration pages */
        *len = APP_LOG_START_ADDR;
    }
}

static void test_a_cut_at_every_byte_of_every_step_of_p_keeps_the_calibration_in_use(void)
{
    tally_t t = {"p, log area steps", 0u, 0u, 0u, 0u};
    tally_t cal_part = {"p, calibration steps", 0u, 0u, 0u, 0u};
    app_cal_t older;
    app_cal_t in_use;
    app_cal_t cal;
    uint16_t steps;
    uint16_t step;
    fresh_part();
    make_cal(&older, 77);
    make_cal(&in_use, 4444);
    (void)app_calstore_load(&cal);
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&older)); /* A, generation 1 */
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&in_use)); /* B, generation 2 */
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    append_log(LOG_RECORDS);
    steps = app_erase_steps(&in_use);
    TEST_ASSERT_EQUAL_UINT16(APP_LOG_ERASE_STEPS + 10u, steps);
    for (step = 0u; step < steps; step++) {
        uint32_t addr;
        uint32_t len;
        uint32_t total;
        uint32_t b;
        const uint8_t slot0 = app_calstore_slot();
        const uint16_t gen0 = app_calstore_generation();
        tally_t *tt = app_erase_step_is_calibration(step) ? &cal_part : &t;
        step_range(step, &addr, &len);
        memcpy(s_cal_prev, s_before, APP_LOG_START_ADDR); /* before the previous step */
        memcpy(s_before, hal_host_eeprom_array(), APP_LOG_START_ADDR);
        memcpy(s_before + addr, hal_host_eeprom_array() + addr, len);
        /* the step whole, to count its bytes (then undone) */
        hal_host_eeprom_stats_clear();
        TEST_ASSERT_EQUAL(DRV_OK, app_erase_step(step, &in_use));
        total = hal_host_eeprom_bytes_committed();
        for (b = 0u; b <= total; b++) {
            app_cal_source_t src;
            memcpy(hal_host_eeprom_array(), s_before, APP_LOG_START_ADDR);
            memcpy(hal_host_eeprom_array() + addr, s_before + addr, len);
            if (total > 0u) {
                /* the state before the step, as the running `p` had it */
                TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&cal));
                TEST_ASSERT_EQUAL_UINT8(slot0, app_calstore_slot());
                TEST_ASSERT_EQUAL_UINT16(gen0, app_calstore_generation());
                hal_host_eeprom_power_loss_after(b);
                (void)app_erase_step(step, &in_use);
            } /* else: a step that writes nothing (the read-back): cut before it */
            src = restart(&cal);
            tt->cuts++;
            if (src != APP_CAL_SRC_EEPROM || !same_cal(&cal, &in_use) || !log_kept(LOG_RECORDS, true)) {
                tt->bad++;
                printf("powerloss: p step %u cut after byte %lu: calibration %s%s\n", (unsigned)step,
                       (unsigned long)b, app_cal_source_name(src),
                       (src == APP_CAL_SRC_EEPROM && same_cal(&cal, &older)) ? " (the older one)" : "");
            } else if (same_cal(&cal, &in_use) && app_calstore_generation() == 2u) {
                tt->previous++; /* the block p started with (B, generation 2) */
            } else {
                tt->next++; /* the one p wrote (A, generation 3) */
            }
        }
        /* on to the next step from the state the whole step left: the
         * memory before it, the modules as `p` had them (a step that writes
         * nothing follows the write it reads back: that write again) */
        memcpy(hal_host_eeprom_array(), s_before, APP_LOG_START_ADDR);
        memcpy(hal_host_eeprom_array() + addr, s_before + addr, len);
        TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
        if (total == 0u) {
            memcpy(hal_host_eeprom_array(), s_cal_prev, APP_LOG_START_ADDR);
            TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&cal));
            TEST_ASSERT_EQUAL(DRV_OK, app_erase_step((uint16_t)(step - 1u), &in_use));
            TEST_ASSERT_EQUAL_HEX8_ARRAY(s_before, hal_host_eeprom_array(), APP_LOG_START_ADDR);
        } else {
            TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&cal));
        }
        TEST_ASSERT_EQUAL_UINT8(slot0, app_calstore_slot());
        TEST_ASSERT_EQUAL_UINT16(gen0, app_calstore_generation());
        TEST_ASSERT_EQUAL(DRV_OK, app_erase_step(step, &in_use));
    }
    tally_print(&t);
    tally_print(&cal_part);
    /* after p: the log empty, the calibration in use in slot A, B erased */
    (void)restart(&cal);
    TEST_ASSERT_EQUAL_UINT16(0u, app_log_used());
    TEST_ASSERT_TRUE(same_cal(&cal, &in_use));
    TEST_ASSERT_EQUAL_UINT8(0u, app_calstore_slot());
    TEST_ASSERT_EQUAL(APP_CAL_SLOT_EMPTY, app_calstore_slot_state(1u));
    TEST_ASSERT_TRUE(cal_part.next > 0u && cal_part.previous > 0u);
}

static void test_a_cut_at_every_byte_of_r_keeps_the_calibration_in_use_or_resets(void)
{
    tally_t t = {"r, both steps", 0u, 0u, 0u, 0u};
    app_cal_t older;
    app_cal_t in_use;
    app_cal_t cal;
    uint8_t step;
    fresh_part();
    make_cal(&older, 5);
    make_cal(&in_use, 606);
    (void)app_calstore_load(&cal);
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&older));
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&in_use));
    for (step = 0u; step < APP_CAL_RESET_STEPS; step++) {
        uint32_t b;
        memcpy(s_before, hal_host_eeprom_array(), APP_LOG_START_ADDR);
        for (b = 0u; b <= 4u; b++) {
            app_cal_source_t src;
            memcpy(hal_host_eeprom_array(), s_before, APP_LOG_START_ADDR);
            (void)app_calstore_load(&cal);
            hal_host_eeprom_power_loss_after(b);
            (void)app_calstore_reset_step(step);
            src = restart(&cal);
            t.cuts++;
            if (src == APP_CAL_SRC_EEPROM && same_cal(&cal, &in_use)) {
                t.previous++;
            } else if (src == APP_CAL_SRC_NONE) {
                t.next++; /* reset: nothing stored */
            } else {
                t.bad++;
            }
        }
        memcpy(hal_host_eeprom_array(), s_before, APP_LOG_START_ADDR);
        (void)app_calstore_load(&cal);
        TEST_ASSERT_EQUAL(DRV_OK, app_calstore_reset_step(step));
    }
    tally_print(&t);
    TEST_ASSERT_TRUE(t.next > 0u);
}

void setUp(void) {}
void tearDown(void) {}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_a_cut_at_every_byte_of_a_calibration_save_keeps_the_previous_or_the_new);
    RUN_TEST(test_a_cut_at_every_byte_of_a_log_append_keeps_every_earlier_record);
    RUN_TEST(test_a_failed_append_then_a_restart_keeps_every_record);
    RUN_TEST(test_a_cut_at_every_byte_of_every_step_of_p_keeps_the_calibration_in_use);
    RUN_TEST(test_a_cut_at_every_byte_of_r_keeps_the_calibration_in_use_or_resets);
    return UNITY_END();
}
