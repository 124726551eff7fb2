/*
 * sim_scenario.c - the scenario CSV (`inclino simulate --out`) as the raw
 * counts the simulated parts deliver, one row per sample period of simulated
 * time. Host-only: the table is allocated once at load.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_devices.h"

/* Default sample period when the file has one row: design.toml 100 Hz. */
#define DEFAULT_PERIOD_US 10000U
#define LINE_MAX_BYTES 8192U

enum { C_AX,
       C_AY,
       C_AZ,
       C_GX,
       C_GY,
       C_GZ,
       C_MX,
       C_MY,
       C_MZ,
       C_BX,
       C_BY,
       C_BZ,
       C_TEMP,
       C_T,
       C_N };

static const char *const k_names[C_N] = {
    "accel_x_raw", "accel_y_raw", "accel_z_raw", "gyro_x_raw", "gyro_y_raw",
    "gyro_z_raw", "mmc_x_raw", "mmc_y_raw", "mmc_z_raw", "bm_x_raw",
    "bm_y_raw", "bm_z_raw", "temp_raw", "t_s"};

static hal_host_raw_t *s_rows;
static size_t s_n;
static uint32_t s_period_us = DEFAULT_PERIOD_US;
static bool s_loop = true;
static hal_host_raw_t s_const;

void hal_host_scenario_unload(void)
{
    free(s_rows);
    s_rows = NULL;
    s_n = 0U;
    s_period_us = DEFAULT_PERIOD_US;
}

size_t hal_host_scenario_rows(void)
{
    return s_n;
}

uint32_t hal_host_scenario_period_us(void)
{
    return s_period_us;
}

void hal_host_scenario_loop(bool loop)
{
    s_loop = loop;
}

void hal_host_set_raw(const hal_host_raw_t *raw)
{
    s_const = *raw;
}

size_t hal_host_scenario_row_at(uint64_t t_ns, hal_host_raw_t *out)
{
    uint64_t idx;
    if (s_n == 0U) {
        *out = s_const;
        return 0U;
    }
    idx = t_ns / ((uint64_t)s_period_us * 1000ULL);
    if (idx >= s_n) {
        idx = s_loop ? idx % s_n : s_n - 1U;
    }
    *out = s_rows[idx];
    return (size_t)idx;
}

static FILE *s_trace;

void hal_host_trace_reads(FILE *f)
{
    s_trace = f;
}

void sim_raw_at(char part, uint64_t t_ns, hal_host_raw_t *raw)
{
    const size_t row = hal_host_scenario_row_at(t_ns, raw);
    if (s_trace != NULL && s_n > 0U) {
        (void)fprintf(s_trace, "%c,%lu\n", part, (unsigned long)row);
        (void)fflush(s_trace);
    }
}

/* Split line in place at commas; returns the field count (at most max). */
static size_t split(char *line, char **fields, size_t max)
{
    size_t n = 0U;
    char *p = line;
    char *nl = strpbrk(line, "\r\n");
    if (nl != NULL) {
        *nl = '\0';
    }
    while (n < max) {
        char *c = strchr(p, ',');
        fields[n++] = p;
        if (c == NULL) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    return n;
}

static bool parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    errno = 0;
    v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) {
        return false;
    }
    *out = v;
    return true;
}

bool hal_host_scenario_load(const char *path, char *err, size_t err_len)
{
    static char line[LINE_MAX_BYTES];
    char *fields[256];
    long col[C_N];
    FILE *f = fopen(path, "r");
    size_t nf;
    size_t cap = 0U;
    size_t line_no = 1U;
    double t0 = 0.0;
    double t1 = 0.0;
    unsigned i;
    hal_host_raw_t *rows = NULL;
    size_t n = 0U;

    if (f == NULL) {
        (void)snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return false;
    }
    if (fgets(line, sizeof line, f) == NULL) {
        (void)snprintf(err, err_len, "%s: empty file (expected a CSV header line)", path);
        (void)fclose(f);
        return false;
    }
    nf = split(line, fields, 256U);
    for (i = 0U; i < C_N; i++) {
        size_t k;
        col[i] = -1;
        for (k = 0U; k < nf; k++) {
            if (strcmp(fields[k], k_names[i]) == 0) {
                col[i] = (long)k;
            }
        }
        if (col[i] < 0 && i != C_TEMP && i != C_T) {
            (void)snprintf(err, err_len, "%s:1: no column '%s' (a CSV from `inclino simulate`?)",
                           path, k_names[i]);
            (void)fclose(f);
            return false;
        }
    }
    while (fgets(line, sizeof line, f) != NULL) {
        hal_host_raw_t r;
        memset(&r, 0, sizeof r);
        line_no++;
        if (line[0] == '\n' || line[0] == '\0') {
            continue;
        }
        nf = split(line, fields, 256U);
        for (i = 0U; i < C_N; i++) {
            long v = 0;
            long lo = -32768;
            long hi = 32767;
            if (col[i] < 0 || i == C_T) {
                continue;
            }
            if ((size_t)col[i] >= nf) {
                (void)snprintf(err, err_len, "%s:%lu: no value for '%s'", path,
                               (unsigned long)line_no, k_names[i]);
                goto fail;
            }
            if (i >= C_MX && i <= C_MZ) {
                lo = 0;
                hi = 65535;
            }
            if (!parse_long(fields[col[i]], lo, hi, &v)) {
                (void)snprintf(err, err_len, "%s:%lu: column '%s': '%s' is not an integer in %ld..%ld",
                               path, (unsigned long)line_no, k_names[i], fields[col[i]], lo, hi);
                goto fail;
            }
            switch (i) {
            case C_AX:
            case C_AY:
            case C_AZ:
                r.accel[i - C_AX] = (int16_t)v;
                break;
            case C_GX:
            case C_GY:
            case C_GZ:
                r.gyro[i - C_GX] = (int16_t)v;
                break;
            case C_MX:
            case C_MY:
            case C_MZ:
                r.mmc[i - C_MX] = (uint16_t)v;
                break;
            case C_BX:
            case C_BY:
            case C_BZ:
                r.bm[i - C_BX] = (int16_t)v;
                break;
            default:
                r.temp = (int16_t)v;
                break;
            }
        }
        if (col[C_TEMP] < 0) {
            r.temp = 0;
        }
        if (col[C_T] >= 0 && (size_t)col[C_T] < nf && n < 2U) {
            double t = strtod(fields[col[C_T]], NULL);
            if (n == 0U) {
                t0 = t;
            } else {
                t1 = t;
            }
        }
        if (n == cap) {
            size_t ncap = cap == 0U ? 1024U : cap * 2U;
            hal_host_raw_t *p = realloc(rows, ncap * sizeof *rows);
            if (p == NULL) {
                (void)snprintf(err, err_len, "%s:%lu: out of memory", path, (unsigned long)line_no);
                goto fail;
            }
            rows = p;
            cap = ncap;
        }
        rows[n++] = r;
    }
    (void)fclose(f);
    if (n == 0U) {
        (void)snprintf(err, err_len, "%s: no data rows after the header", path);
        free(rows);
        return false;
    }
    hal_host_scenario_unload();
    s_rows = rows;
    s_n = n;
    if (n >= 2U && col[C_T] >= 0) {
        double p_us = (t1 - t0) * 1e6;
        if (!(p_us >= 1.0 && p_us <= 1e7)) {
            (void)snprintf(err, err_len, "%s:3: t_s step %g s is not a sample period", path, t1 - t0);
            hal_host_scenario_unload();
            return false;
        }
        s_period_us = (uint32_t)(p_us + 0.5);
    }
    return true;
fail:
    (void)fclose(f);
    free(rows);
    return false;
}
