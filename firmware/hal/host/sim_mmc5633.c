/*
 * sim_mmc5633.c - simulated MEMSIC MMC5633NJL (I2C), register level.
 *
 * Modelled (SENSORS.md): a register pointer set by the first written byte,
 * auto-increment on reads and writes; product ID 0x39; Internal Control 0
 * (TM_M starts a measurement that takes the BW time of Internal Control 1,
 * then sets Meas_M_done in STATUS1 and latches the outputs; SET/RESET; the
 * command bits clear themselves); Internal Control 1 BW and SW_RESET; output
 * registers X0 X1 Y0 Y1 Z0 Z1 (+ extra bits 0x06..0x08) as the 20-bit
 * unsigned offset-binary value whose top 16 bits are the scenario's count.
 * Residual magnetisation: until a SET then a RESET pulse, every axis reads
 * SIM_MMC_RESIDUAL_COUNTS high. Any access within 1 ms of SET or RESET is a
 * timing violation.
 */
#include <string.h>

#include "sim_devices.h"

#define R_XOUT0 0x00U
#define R_XYZOUT2 0x08U
#define R_STATUS1 0x18U
#define R_ODR 0x1AU
#define R_CTRL0 0x1BU
#define R_CTRL1 0x1CU
#define R_CTRL2 0x1DU
#define R_PRODUCT_ID 0x39U

#define PRODUCT_ID_VALUE 0x10U
#define WRONG_ID_VALUE 0x00U
#define ST_MEAS_M_DONE 0x40U
#define C0_TM_M 0x01U
#define C0_SET 0x08U
#define C0_RESET 0x10U
#define C1_SW_RESET 0x80U
#define C1_BW_MASK 0x03U
#define SR_WAIT_NS 1000000ULL

static uint8_t s_reg[64];
static uint8_t s_ptr;
static bool s_meas_pending;
static uint64_t s_meas_start;
static uint64_t s_meas_done_at;
static uint64_t s_sr_until; /* SET/RESET wait ends */
static bool s_set_seen;
static bool s_clean; /* a SET then a RESET since power-on */
static uint16_t s_frozen[3];
static bool s_frozen_valid;

static void power_on_state(void)
{
    memset(s_reg, 0, sizeof s_reg);
    s_reg[R_PRODUCT_ID] = PRODUCT_ID_VALUE;
    s_ptr = 0U;
    s_meas_pending = false;
    s_set_seen = false;
    s_clean = false;
    s_frozen_valid = false;
}

void sim_mmc_reset(void)
{
    power_on_state();
    s_sr_until = 0U;
}

static uint64_t bw_ns(void)
{
    static const uint64_t t[4] = {6600000ULL, 3500000ULL, 2000000ULL, 1200000ULL};
    return t[s_reg[R_CTRL1] & C1_BW_MASK];
}

static uint16_t sat_u16(int32_t v)
{
    if (v < 0) {
        return 0U;
    }
    if (v > 0xFFFF) {
        return 0xFFFFU;
    }
    return (uint16_t)v;
}

static void finish_measurement(uint64_t now)
{
    hal_host_raw_t raw;
    uint16_t v[3];
    unsigned i;
    hal_host_fault_t f = sim_fault(HAL_HOST_DEV_MMC);
    if (!s_meas_pending || now < s_meas_done_at || f == HAL_HOST_FAULT_NO_DATA) {
        return;
    }
    s_meas_pending = false;
    sim_raw_at('m', s_meas_start, &raw);
    for (i = 0U; i < 3U; i++) {
        int32_t x = (int32_t)raw.mmc[i] + (s_clean ? 0 : SIM_MMC_RESIDUAL_COUNTS);
        v[i] = sat_u16(x);
        if (f == HAL_HOST_FAULT_SATURATED) {
            v[i] = raw.mmc[i] < 32768U ? 0U : 0xFFFFU;
        }
    }
    sim_hold_when_stuck(f, v, s_frozen, sizeof v, &s_frozen_valid);
    for (i = 0U; i < 3U; i++) {
        s_reg[R_XOUT0 + 2U * i] = (uint8_t)(v[i] >> 8);
        s_reg[R_XOUT0 + 2U * i + 1U] = (uint8_t)(v[i] & 0xFFU);
    }
    /* 20-bit value = 16-bit << 4: the extra bits (7:4 of 0x06..0x08) are 0 */
    s_reg[0x06] = 0U;
    s_reg[0x07] = 0U;
    s_reg[R_XYZOUT2] = 0U;
    s_reg[R_STATUS1] |= ST_MEAS_M_DONE;
}

static void write_reg(uint64_t now, uint8_t reg, uint8_t v)
{
    switch (reg) {
    case R_CTRL0:
        if ((v & C0_TM_M) != 0U) {
            s_meas_pending = true;
            s_meas_start = now;
            s_meas_done_at = now + bw_ns();
            s_reg[R_STATUS1] &= (uint8_t)~ST_MEAS_M_DONE;
        }
        if ((v & C0_SET) != 0U) {
            s_set_seen = true;
            s_sr_until = now + SR_WAIT_NS;
        }
        if ((v & C0_RESET) != 0U) {
            if (s_set_seen) {
                s_clean = true;
            }
            s_sr_until = now + SR_WAIT_NS;
        }
        return; /* command bits clear themselves */
    case R_CTRL1:
        if ((v & C1_SW_RESET) != 0U) {
            power_on_state();
            return;
        }
        s_reg[reg] = v;
        return;
    case R_ODR:
    case R_CTRL2:
        s_reg[reg] = v;
        return;
    default:
        return; /* outputs, status and ID are read-only */
    }
}

hal_status_t sim_mmc_i2c(uint64_t now, const uint8_t *w, uint16_t wlen, uint8_t *r, uint16_t rlen)
{
    uint16_t i;
    hal_host_fault_t f = sim_fault(HAL_HOST_DEV_MMC);
    if (f == HAL_HOST_FAULT_NACK) {
        return HAL_NACK_ADDR;
    }
    if (now < s_sr_until) {
        sim_violation(HAL_HOST_DEV_MMC);
    }
    finish_measurement(now);
    if (wlen > 0U) {
        s_ptr = (uint8_t)(w[0] & 0x3FU);
        for (i = 1U; i < wlen; i++) {
            write_reg(now, s_ptr, w[i]);
            s_ptr = (uint8_t)((s_ptr + 1U) & 0x3FU);
        }
    }
    for (i = 0U; i < rlen; i++) {
        uint8_t v = s_reg[s_ptr];
        if (s_ptr == R_PRODUCT_ID && f == HAL_HOST_FAULT_WRONG_ID) {
            v = WRONG_ID_VALUE;
        }
        r[i] = v;
        s_ptr = (uint8_t)((s_ptr + 1U) & 0x3FU);
    }
    return HAL_OK;
}

uint8_t sim_mmc_peek(uint8_t reg)
{
    return s_reg[reg & 0x3FU];
}
