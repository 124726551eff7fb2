/*
 * drv_mmc5633.c - MEMSIC MMC5633NJL over I2C, 16-bit mode, register level.
 *
 * Every address and bit below is from docs/parts.md, "MEMSIC MMC5633NJL";
 * the facts marked unconfirmed there keep their mark here, one constant each.
 */
#include "drv_mmc5633.h"

#include <stdbool.h>

#include "drv_bytes.h"
#include "drv_watch.h"
#include "hal.h"

/* 7-bit address. Unconfirmed: from the sibling MMC5603. */
#define MMC_I2C_ADDR 0x30U

/* --- registers --------------------------------------------------------------- */
#define MMC_REG_XOUT0 0x00U /* X0 X1 Y0 Y1 Z0 Z1: 16-bit, high byte first */
#define MMC_REG_STATUS1 0x18U
#define MMC_REG_CTRL0 0x1BU /* Internal Control 0 */
#define MMC_REG_CTRL1 0x1CU /* Internal Control 1 */
#define MMC_REG_PRODUCT_ID 0x39U

/* Product ID value. Unconfirmed (docs/parts.md). */
#define MMC_PRODUCT_ID_VALUE 0x10U
/* STATUS1 Meas_M_done. Unconfirmed: one public driver has bits 6/7 swapped. */
#define MMC_STATUS1_MEAS_M_DONE 0x40U

#define MMC_CTRL0_TM_M 0x01U /* bit0: take a magnetic measurement */
#define MMC_CTRL0_SET 0x08U /* bit3 */
#define MMC_CTRL0_RESET 0x10U /* bit4 */
#define MMC_CTRL1_SW_RESET 0x80U
/* BW[1:0] = 01: 3.5 ms per measurement, so that the MMC, the BM and the IMU
 * all fit one 10 ms sample period (100 Hz, design.toml [sampling]). */
#define MMC_CTRL1_BW_3MS5 0x01U
#define MMC_MEAS_TIME_US 3500U

/* SET/RESET: "at least 1 ms before the next operation". */
#define MMC_SET_RESET_WAIT_US 1000U
/* Wait after SW_RESET. Unconfirmed: not in docs/parts.md; a public MMC5603 driver
 * waits 20 ms. Only at start-up. */
#define MMC_SW_RESET_WAIT_US 20000U

/* Measurement time limit: twice the BW time, polled every MMC_POLL_US. */
#define MMC_POLL_US 250U
#define MMC_MEAS_POLLS ((2U * MMC_MEAS_TIME_US) / MMC_POLL_US)

/* 16-bit offset binary: the two ends of the range mean the field saturated. */
#define MMC_RAW_MIN 0U
#define MMC_RAW_MAX 0xFFFFU

/* Stuck-data check: consecutive measurements with all three axes identical.
 * The 2 mG RMS noise (about 2 counts) makes long runs of identical triples
 * vanishingly rare; a zero-order-held slower ODR repeats at most a few. */
#define MMC_STUCK_REPEATS 32U

static const drv_watch_limits_t s_limits = {MMC_RAW_MIN, MMC_RAW_MAX, MMC_STUCK_REPEATS};
static drv_watch_t s_watch;

static drv_status_t mmc_write(uint8_t reg, uint8_t value)
{
    uint8_t w[2];
    w[0] = reg;
    w[1] = value;
    return hal_i2c_write_read(MMC_I2C_ADDR, w, 2U, (uint8_t *)0, 0U) == HAL_OK ? DRV_OK
                                                                               : DRV_ERR_BUS;
}

static drv_status_t mmc_read(uint8_t reg, uint8_t *out, uint16_t len)
{
    return hal_i2c_write_read(MMC_I2C_ADDR, &reg, 1U, out, len) == HAL_OK ? DRV_OK : DRV_ERR_BUS;
}

drv_status_t drv_mmc5633_init(void)
{
    drv_status_t st;
    uint8_t id;

    drv_watch_reset(&s_watch);
    if ((st = mmc_write(MMC_REG_CTRL1, MMC_CTRL1_SW_RESET)) != DRV_OK) {
        return st;
    }
    hal_delay_us(MMC_SW_RESET_WAIT_US);
    if ((st = mmc_read(MMC_REG_PRODUCT_ID, &id, 1U)) != DRV_OK) {
        return st;
    }
    if (id != MMC_PRODUCT_ID_VALUE) {
        return DRV_ERR_IDENTITY;
    }
    if ((st = mmc_write(MMC_REG_CTRL1, MMC_CTRL1_BW_3MS5)) != DRV_OK) {
        return st;
    }
    return drv_mmc5633_set_reset();
}

drv_status_t drv_mmc5633_set_reset(void)
{
    drv_status_t st = mmc_write(MMC_REG_CTRL0, MMC_CTRL0_SET);
    if (st != DRV_OK) {
        return st;
    }
    hal_delay_us(MMC_SET_RESET_WAIT_US);
    if ((st = mmc_write(MMC_REG_CTRL0, MMC_CTRL0_RESET)) != DRV_OK) {
        return st;
    }
    hal_delay_us(MMC_SET_RESET_WAIT_US);
    return DRV_OK;
}

drv_status_t drv_mmc5633_measure(drv_mmc5633_sample_t *sample)
{
    uint8_t b[6];
    uint8_t status = 0U;
    uint16_t polls;
    int32_t axes[3];
    uint8_t i;
    drv_status_t st = mmc_write(MMC_REG_CTRL0, MMC_CTRL0_TM_M);
    if (st != DRV_OK) {
        return st;
    }
    for (polls = 0U; polls < MMC_MEAS_POLLS; polls++) {
        hal_delay_us(MMC_POLL_US);
        if ((st = mmc_read(MMC_REG_STATUS1, &status, 1U)) != DRV_OK) {
            return st;
        }
        if ((status & MMC_STATUS1_MEAS_M_DONE) != 0U) {
            break;
        }
    }
    if ((status & MMC_STATUS1_MEAS_M_DONE) == 0U) {
        return DRV_ERR_TIMEOUT;
    }
    if ((st = mmc_read(MMC_REG_XOUT0, b, 6U)) != DRV_OK) {
        return st;
    }
    for (i = 0U; i < 3U; i++) {
        sample->raw[i] = drv_be16(&b[2U * i]);
        axes[i] = sample->raw[i];
    }
    return drv_watch_check(&s_watch, &s_limits, axes, 3U);
}
