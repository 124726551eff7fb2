/*
 * sim_bm1422.c - simulated ROHM BM1422AGMV (I2C + DRDY pin), register level.
 *
 * Modelled (SENSORS.md): register pointer + auto-increment; WIA 0x41; CNTL1
 * (PC1 power, OUT_BIT 14/12-bit, FS1 single measurement; 1 ms after power-on
 * before the next access); CNTL4 (0x5C/0x5D) write releases the reset, before
 * which FORCE does nothing; CNTL2 DREN / DRP for the DRDY pin; CNTL3 FORCE
 * starts one measurement (clears itself) that ends after SIM_BM_MEAS_NS,
 * setting STA1 RD_DRDY and the pin; reading a data register clears them;
 * DATAX/Y/Z little-endian int16 (14-bit: the scenario's count; 12-bit: /4).
 */
#include <string.h>

#include "sim_devices.h"

#define R_WIA 0x0FU
#define R_DATAX 0x10U
#define R_DATAZ_H 0x15U
#define R_STA1 0x18U
#define R_CNTL1 0x1BU
#define R_CNTL2 0x1CU
#define R_CNTL3 0x1DU
#define R_AVE_A 0x40U
#define R_CNTL4_L 0x5CU
#define R_CNTL4_H 0x5DU

#define WIA_VALUE 0x41U
#define WRONG_ID_VALUE 0x40U
#define STA1_RD_DRDY 0x40U
#define C1_PC1 0x80U
#define C1_OUT_BIT 0x40U
#define C1_FS1 0x02U
#define C2_DREN 0x08U
#define C2_DRP 0x04U
#define C3_FORCE 0x40U
#define POWER_ON_NS 1000000ULL
/* One single measurement with 4x averaging: within the vendor's 2 ms wait. */
#define SIM_BM_MEAS_NS 1500000ULL
#define LIMIT_14BIT 8191

static uint8_t s_reg[0x60];
static uint8_t s_ptr;
static bool s_reset_released;
static bool s_meas_pending;
static uint64_t s_meas_start;
static uint64_t s_powered_at;
static bool s_ready;
static int16_t s_frozen[3];
static bool s_frozen_valid;

void sim_bm_reset(void)
{
    memset(s_reg, 0, sizeof s_reg);
    s_reg[R_WIA] = WIA_VALUE;
    s_ptr = 0U;
    s_reset_released = false;
    s_meas_pending = false;
    s_powered_at = 0U;
    s_ready = false;
    s_frozen_valid = false;
}

static void finish(uint64_t now)
{
    hal_host_raw_t raw;
    int16_t v[3];
    unsigned i;
    hal_host_fault_t f = sim_fault(HAL_HOST_DEV_BM);
    if (!s_meas_pending || now < s_meas_start + SIM_BM_MEAS_NS || f == HAL_HOST_FAULT_NO_DATA) {
        return;
    }
    s_meas_pending = false;
    sim_raw_at('b', s_meas_start, &raw);
    for (i = 0U; i < 3U; i++) {
        int32_t x = raw.bm[i];
        if (f == HAL_HOST_FAULT_SATURATED) {
            x = x < 0 ? -LIMIT_14BIT : LIMIT_14BIT;
        }
        if ((s_reg[R_CNTL1] & C1_OUT_BIT) == 0U) {
            x /= 4; /* 12-bit: 6 LSB/uT against 24 */
        }
        v[i] = sim_sat16(x);
    }
    sim_hold_when_stuck(f, v, s_frozen, sizeof v, &s_frozen_valid);
    for (i = 0U; i < 3U; i++) {
        uint16_t u = (uint16_t)v[i];
        s_reg[R_DATAX + 2U * i] = (uint8_t)(u & 0xFFU);
        s_reg[R_DATAX + 2U * i + 1U] = (uint8_t)(u >> 8);
    }
    s_ready = true;
}

static void write_reg(uint64_t now, uint8_t reg, uint8_t v)
{
    switch (reg) {
    case R_CNTL1: {
        bool was_on = (s_reg[R_CNTL1] & C1_PC1) != 0U;
        s_reg[reg] = v;
        if (!was_on && (v & C1_PC1) != 0U) {
            s_powered_at = now;
            s_reset_released = false;
        }
        return;
    }
    case R_CNTL4_L:
    case R_CNTL4_H:
        s_reg[reg] = v;
        s_reset_released = true;
        return;
    case R_CNTL3:
        if ((v & C3_FORCE) != 0U && (s_reg[R_CNTL1] & (C1_PC1 | C1_FS1)) == (C1_PC1 | C1_FS1) &&
            s_reset_released) {
            s_meas_pending = true;
            s_meas_start = now;
            s_ready = false;
        }
        return; /* FORCE clears itself */
    case R_CNTL2:
    case R_AVE_A:
        s_reg[reg] = v;
        return;
    default:
        return;
    }
}

hal_status_t sim_bm_i2c(uint64_t now, const uint8_t *w, uint16_t wlen, uint8_t *r, uint16_t rlen)
{
    uint16_t i;
    hal_host_fault_t f = sim_fault(HAL_HOST_DEV_BM);
    if (f == HAL_HOST_FAULT_NACK) {
        return HAL_NACK_ADDR;
    }
    if ((s_reg[R_CNTL1] & C1_PC1) != 0U && now < s_powered_at + POWER_ON_NS) {
        sim_violation(HAL_HOST_DEV_BM);
    }
    finish(now);
    if (wlen > 0U) {
        s_ptr = w[0];
        for (i = 1U; i < wlen; i++) {
            if (s_ptr < sizeof s_reg) {
                write_reg(now, s_ptr, w[i]);
            }
            s_ptr++;
        }
    }
    for (i = 0U; i < rlen; i++) {
        uint8_t v = s_ptr < sizeof s_reg ? s_reg[s_ptr] : 0U;
        if (s_ptr == R_WIA && f == HAL_HOST_FAULT_WRONG_ID) {
            v = WRONG_ID_VALUE;
        }
        if (s_ptr == R_STA1) {
            v = s_ready ? STA1_RD_DRDY : 0U;
        }
        if (s_ptr >= R_DATAX && s_ptr <= R_DATAZ_H) {
            s_ready = false; /* reading the data clears DRDY */
        }
        r[i] = v;
        s_ptr++;
    }
    return HAL_OK;
}

bool sim_bm_drdy(uint64_t now)
{
    bool active;
    finish(now);
    if ((s_reg[R_CNTL2] & C2_DREN) == 0U) {
        return false;
    }
    active = s_ready;
    return (s_reg[R_CNTL2] & C2_DRP) != 0U ? active : !active;
}

uint8_t sim_bm_peek(uint8_t reg)
{
    return reg < sizeof s_reg ? s_reg[reg] : 0U;
}
