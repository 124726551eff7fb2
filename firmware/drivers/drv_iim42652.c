/*
 * drv_iim42652.c - TDK InvenSense IIM-42652 over SPI, register level.
 *
 * Every address and bit below is from docs/parts.md, "TDK InvenSense IIM-42652".
 * SPI framing: first byte = R/W (bit 7, 1 = read) + address; the part
 * auto-increments the address in a burst.
 */
#include "drv_iim42652.h"

#include "drv_bytes.h"
#include "drv_watch.h"
#include "hal.h"

/* --- SPI framing ----------------------------------------------------------- */
#define IIM_SPI_READ 0x80U
#define IIM_SPI_ADDR_MASK 0x7FU

/* --- registers (bank 0; REG_BANK_SEL is reachable from every bank) --------- */
#define IIM_REG_DEVICE_CONFIG 0x11U
#define IIM_REG_INT_CONFIG 0x14U
#define IIM_REG_TEMP_DATA1 0x1DU
#define IIM_REG_INT_STATUS 0x2DU
#define IIM_REG_PWR_MGMT0 0x4EU
#define IIM_REG_GYRO_CONFIG0 0x4FU
#define IIM_REG_ACCEL_CONFIG0 0x50U
#define IIM_REG_INT_CONFIG1 0x64U
#define IIM_REG_INT_SOURCE0 0x65U
#define IIM_REG_WHO_AM_I 0x75U
#define IIM_REG_BANK_SEL 0x76U

/* --- values and bits ------------------------------------------------------- */
#define IIM_WHO_AM_I_VALUE 0x6FU
#define IIM_BANK_0 0x00U
#define IIM_DEVICE_CONFIG_SOFT_RESET 0x01U /* bit0 SOFT_RESET_CONFIG */
#define IIM_INT_CONFIG_INT1_ACTIVE_HIGH 0x01U /* bit0 polarity */
#define IIM_INT_CONFIG_INT1_PUSH_PULL 0x02U /* bit1 drive */
#define IIM_INT_CONFIG_INT1_LATCHED 0x04U /* bit2 mode */
#define IIM_INT_STATUS_DATA_RDY 0x08U /* bit3, clear on read */
#define IIM_PWR_ACCEL_MODE_LN 0x03U /* [1:0] = 11 low noise */
#define IIM_PWR_GYRO_MODE_LN 0x0CU /* [3:2] = 11 low noise */
#define IIM_CONFIG0_FS_SHIFT 5U /* [7:5] FS_SEL */
#define IIM_CONFIG0_ODR_MASK 0x0FU /* [3:0] ODR */
#define IIM_INT_CONFIG1_ASYNC_RESET 0x10U /* bit4, must be cleared */
#define IIM_INT_SOURCE0_UI_DRDY_INT1_EN 0x08U /* bit3 */

#define IIM_ACCEL_FS_SEL_MAX 3U /* 0: +-16 g .. 3: +-2 g */
#define IIM_GYRO_FS_SEL_MAX 7U /* 0: +-2000 dps .. 7: +-15.625 dps */

/* --- datasheet waits -------------------------------------------------------- */
#define IIM_SOFT_RESET_WAIT_US 1000U /* "wait 1 ms after" SOFT_RESET_CONFIG */
#define IIM_PWR_ON_WAIT_US 200U /* no writes for 200 us after sensors on */

/* TEMP_DATA1 .. GYRO_DATA_Z0: 14 bytes in one burst. */
#define IIM_BURST_BYTES 14U

/* Stuck-data check: this many consecutive reads with every accel and gyro
 * axis bit-identical are reported as DRV_ERR_STUCK. At the typical noise
 * (docs/parts.md: accel 70 ug/sqrt(Hz) gives several counts RMS at 100 Hz),
 * even one repeat of all six axes is rare. */
#define IIM_STUCK_REPEATS 8U

/* A 16-bit output at either end of its range means the axis saturated. */
static const drv_watch_limits_t s_limits = {INT16_MIN, INT16_MAX, IIM_STUCK_REPEATS};
static drv_watch_t s_watch;

static drv_status_t iim_write(uint8_t reg, uint8_t value)
{
    uint8_t frame[2];
    frame[0] = (uint8_t)(reg & IIM_SPI_ADDR_MASK);
    frame[1] = value;
    return hal_spi_transfer(frame, frame, 2U) == HAL_OK ? DRV_OK : DRV_ERR_BUS;
}

/* Burst read of len (<= IIM_BURST_BYTES) registers from reg. */
static drv_status_t iim_read(uint8_t reg, uint8_t *out, uint8_t len)
{
    uint8_t frame[IIM_BURST_BYTES + 1U];
    uint8_t i;
    frame[0] = (uint8_t)(IIM_SPI_READ | (reg & IIM_SPI_ADDR_MASK));
    for (i = 1U; i <= len; i++) {
        frame[i] = 0U;
    }
    if (hal_spi_transfer(frame, frame, (uint16_t)(len + 1U)) != HAL_OK) {
        return DRV_ERR_BUS;
    }
    for (i = 0U; i < len; i++) {
        out[i] = frame[i + 1U];
    }
    return DRV_OK;
}

static bool odr_code_supported(uint8_t odr_code)
{
    /* The codes docs/parts.md lists: 6 = 1 kHz, 15 = 500 Hz, 7 = 200 Hz,
     * 8 = 100 Hz, 9 = 50 Hz, 10 = 25 Hz, 11 = 12.5 Hz. */
    return odr_code == 6U || (odr_code >= 7U && odr_code <= 11U) || odr_code == 15U;
}

drv_status_t drv_iim42652_init(uint8_t accel_fs_sel, uint8_t gyro_fs_sel, uint8_t odr_code)
{
    drv_status_t st;
    uint8_t v;
    uint8_t want_pwr = (uint8_t)(IIM_PWR_ACCEL_MODE_LN | IIM_PWR_GYRO_MODE_LN);

    if (accel_fs_sel > IIM_ACCEL_FS_SEL_MAX || gyro_fs_sel > IIM_GYRO_FS_SEL_MAX ||
        !odr_code_supported(odr_code)) {
        return DRV_ERR_RANGE;
    }
    drv_watch_reset(&s_watch);
    if ((st = iim_write(IIM_REG_BANK_SEL, IIM_BANK_0)) != DRV_OK) {
        return st;
    }
    if ((st = iim_write(IIM_REG_DEVICE_CONFIG, IIM_DEVICE_CONFIG_SOFT_RESET)) != DRV_OK) {
        return st;
    }
    hal_delay_us(IIM_SOFT_RESET_WAIT_US);
    if ((st = iim_write(IIM_REG_BANK_SEL, IIM_BANK_0)) != DRV_OK) {
        return st;
    }
    if ((st = iim_read(IIM_REG_WHO_AM_I, &v, 1U)) != DRV_OK) {
        return st;
    }
    if (v != IIM_WHO_AM_I_VALUE) {
        return DRV_ERR_IDENTITY;
    }
    st = iim_write(IIM_REG_INT_CONFIG,
                   (uint8_t)(IIM_INT_CONFIG_INT1_ACTIVE_HIGH | IIM_INT_CONFIG_INT1_PUSH_PULL |
                             IIM_INT_CONFIG_INT1_LATCHED));
    if (st != DRV_OK) {
        return st;
    }
    if ((st = iim_read(IIM_REG_INT_CONFIG1, &v, 1U)) != DRV_OK) {
        return st;
    }
    if ((st = iim_write(IIM_REG_INT_CONFIG1, (uint8_t)(v & (uint8_t)~IIM_INT_CONFIG1_ASYNC_RESET))) !=
        DRV_OK) {
        return st;
    }
    if ((st = iim_write(IIM_REG_INT_SOURCE0, IIM_INT_SOURCE0_UI_DRDY_INT1_EN)) != DRV_OK) {
        return st;
    }
    st = iim_write(IIM_REG_GYRO_CONFIG0,
                   (uint8_t)((uint8_t)(gyro_fs_sel << IIM_CONFIG0_FS_SHIFT) | odr_code));
    if (st != DRV_OK) {
        return st;
    }
    st = iim_write(IIM_REG_ACCEL_CONFIG0,
                   (uint8_t)((uint8_t)(accel_fs_sel << IIM_CONFIG0_FS_SHIFT) | odr_code));
    if (st != DRV_OK) {
        return st;
    }
    if ((st = iim_write(IIM_REG_PWR_MGMT0, want_pwr)) != DRV_OK) {
        return st;
    }
    hal_delay_us(IIM_PWR_ON_WAIT_US);
    /* Read back: a part that took none of the writes is not working. */
    if ((st = iim_read(IIM_REG_PWR_MGMT0, &v, 1U)) != DRV_OK) {
        return st;
    }
    return v == want_pwr ? DRV_OK : DRV_ERR_BUS;
}

drv_status_t drv_iim42652_data_ready(bool *ready)
{
    uint8_t v;
    drv_status_t st = iim_read(IIM_REG_INT_STATUS, &v, 1U);
    *ready = st == DRV_OK && (v & IIM_INT_STATUS_DATA_RDY) != 0U;
    return st;
}

drv_status_t drv_iim42652_read(drv_iim42652_sample_t *sample)
{
    uint8_t b[IIM_BURST_BYTES];
    int32_t axes[6];
    uint8_t i;
    drv_status_t st = iim_read(IIM_REG_TEMP_DATA1, b, IIM_BURST_BYTES);
    if (st != DRV_OK) {
        return st;
    }
    sample->temp_raw = drv_u16_to_s16(drv_be16(&b[0]));
    for (i = 0U; i < 3U; i++) {
        sample->accel_raw[i] = drv_u16_to_s16(drv_be16(&b[2U + 2U * i]));
        sample->gyro_raw[i] = drv_u16_to_s16(drv_be16(&b[8U + 2U * i]));
        axes[i] = sample->accel_raw[i];
        axes[3U + i] = sample->gyro_raw[i];
    }
    return drv_watch_check(&s_watch, &s_limits, axes, 6U);
}

drv_status_t drv_iim42652_sleep(void)
{
    drv_status_t st = iim_write(IIM_REG_BANK_SEL, IIM_BANK_0);
    if (st != DRV_OK) {
        return st;
    }
    return iim_write(IIM_REG_PWR_MGMT0, 0U);
}
