/*
 * drv_bm1422.c - ROHM BM1422AGMV over I2C with its DRDY pin, 14-bit mode.
 *
 * Every address and bit below is from docs/parts.md, "ROHM BM1422AGMV"; the
 * start-up follows the vendor's sequence listed there.
 */
#include "drv_bm1422.h"

#include <stdbool.h>

#include "drv_bytes.h"
#include "drv_watch.h"
#include "hal.h"

/* 7-bit address: 0x0E or 0x0F by the ADDR pin. Unconfirmed for this board:
 * 0x0F as in the vendor's example. */
#define BM_I2C_ADDR 0x0FU

/* --- registers --------------------------------------------------------------- */
#define BM_REG_WIA 0x0FU
#define BM_REG_DATAX 0x10U /* X, Y, Z: little-endian int16 pairs */
#define BM_REG_CNTL1 0x1BU
#define BM_REG_CNTL2 0x1CU
#define BM_REG_CNTL3 0x1DU
#define BM_REG_AVE_A 0x40U
#define BM_REG_CNTL4 0x5CU /* 0x5C/0x5D */

#define BM_WIA_VALUE 0x41U
#define BM_CNTL1_PC1 0x80U /* bit7 power */
#define BM_CNTL1_OUT_BIT 0x40U /* bit6, 1 = 14-bit */
#define BM_CNTL1_FS1 0x02U /* bit1, 1 = single measurement */
#define BM_CNTL2_DREN 0x08U /* bit3 DRDY pin on */
#define BM_CNTL2_DRP 0x04U /* bit2, 1 = DRDY active high */
#define BM_CNTL3_FORCE 0x40U /* bit6 start one measurement */
#define BM_AVE_A_4X 0x00U

/* After power on (CNTL1) the vendor waits 1 ms. */
#define BM_POWER_ON_WAIT_US 1000U
/* The vendor waits 2 ms for a measurement; allow twice that for DRDY. */
#define BM_MEAS_TIMEOUT_US 4000U
#define BM_POLL_US 100U
#define BM_MEAS_POLLS (BM_MEAS_TIMEOUT_US / BM_POLL_US)

/* 14-bit output limit. Unconfirmed: the datasheet's exact clip value is not in
 * docs/parts.md; the plant model clips at +-(2^13 - 1). */
#define BM_RAW_LIMIT_14BIT 8191

/* Stuck-data check: consecutive measurements with all three axes identical. */
#define BM_STUCK_REPEATS 32U

static const drv_watch_limits_t s_limits = {-BM_RAW_LIMIT_14BIT, BM_RAW_LIMIT_14BIT,
                                            BM_STUCK_REPEATS};
static drv_watch_t s_watch;

static drv_status_t bm_write(uint8_t reg, const uint8_t *data, uint8_t len)
{
    uint8_t w[3];
    uint8_t i;
    w[0] = reg;
    for (i = 0U; i < len && i < 2U; i++) {
        w[1U + i] = data[i];
    }
    return hal_i2c_write_read(BM_I2C_ADDR, w, (uint16_t)(1U + i), (uint8_t *)0, 0U) == HAL_OK
               ? DRV_OK
               : DRV_ERR_BUS;
}

static drv_status_t bm_write1(uint8_t reg, uint8_t value)
{
    return bm_write(reg, &value, 1U);
}

static drv_status_t bm_read(uint8_t reg, uint8_t *out, uint16_t len)
{
    return hal_i2c_write_read(BM_I2C_ADDR, &reg, 1U, out, len) == HAL_OK ? DRV_OK : DRV_ERR_BUS;
}

drv_status_t drv_bm1422_init(void)
{
    static const uint8_t cntl4_release[2] = {0x00U, 0x00U};
    drv_status_t st;
    uint8_t wia;

    drv_watch_reset(&s_watch);
    if ((st = bm_read(BM_REG_WIA, &wia, 1U)) != DRV_OK) {
        return st;
    }
    if (wia != BM_WIA_VALUE) {
        return DRV_ERR_IDENTITY;
    }
    st = bm_write1(BM_REG_CNTL1, (uint8_t)(BM_CNTL1_PC1 | BM_CNTL1_OUT_BIT | BM_CNTL1_FS1));
    if (st != DRV_OK) {
        return st;
    }
    hal_delay_us(BM_POWER_ON_WAIT_US);
    if ((st = bm_write(BM_REG_CNTL4, cntl4_release, 2U)) != DRV_OK) {
        return st;
    }
    if ((st = bm_write1(BM_REG_CNTL2, (uint8_t)(BM_CNTL2_DREN | BM_CNTL2_DRP))) != DRV_OK) {
        return st;
    }
    return bm_write1(BM_REG_AVE_A, BM_AVE_A_4X);
}

drv_status_t drv_bm1422_measure(drv_bm1422_sample_t *sample)
{
    uint8_t b[6];
    uint16_t polls;
    int32_t axes[3];
    uint8_t i;
    bool ready = false;
    drv_status_t st = bm_write1(BM_REG_CNTL3, BM_CNTL3_FORCE);
    if (st != DRV_OK) {
        return st;
    }
    for (polls = 0U; polls < BM_MEAS_POLLS && !ready; polls++) {
        hal_delay_us(BM_POLL_US);
        ready = hal_bm_drdy();
    }
    if (!ready) {
        return DRV_ERR_TIMEOUT;
    }
    if ((st = bm_read(BM_REG_DATAX, b, 6U)) != DRV_OK) {
        return st;
    }
    for (i = 0U; i < 3U; i++) {
        sample->raw[i] = drv_u16_to_s16(drv_le16(&b[2U * i]));
        axes[i] = sample->raw[i];
    }
    return drv_watch_check(&s_watch, &s_limits, axes, 3U);
}

drv_status_t drv_bm1422_sleep(void)
{
    return bm_write1(BM_REG_CNTL1, 0x00U);
}
