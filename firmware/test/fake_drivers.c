/* fake_drivers.c - driver test doubles (see fake_drivers.h). */
#include "fake_drivers.h"

#include <string.h>

#include "fake_hal.h"

fake_drivers_t fake_drv;

void fake_drivers_reset(void)
{
    memset(&fake_drv, 0, sizeof fake_drv);
    fake_drv.imu_init = DRV_OK;
    fake_drv.mmc_init = DRV_OK;
    fake_drv.bm_init = DRV_OK;
    fake_drv.eeprom_init = DRV_OK;
    fake_drv.mmc_fixed.raw[0] = 32768u;
    fake_drv.mmc_fixed.raw[1] = 32768u;
    fake_drv.mmc_fixed.raw[2] = 32768u;
    fake_drv.imu_fixed.accel_raw[2] = 16384; /* flat, 1 g on z */
    fake_drv.imu_fail_at = UINT32_MAX;
    fake_drv.mmc_fail_at = UINT32_MAX;
    fake_drv.bm_fail_at = UINT32_MAX;
    fake_drv.fail_status = DRV_ERR_TIMEOUT;
    memset(fake_drv.eeprom, 0xFF, sizeof fake_drv.eeprom);
    fake_drv.tear_after = -1;
    fake_drv.eeprom_erase_fail_at = UINT32_MAX;
}

static void note_led(void)
{
    if (fake_hal.led[HAL_LED_RED]) {
        fake_drv.reads_red_on++;
    }
}

/* --- IIM-42652 --- */
drv_status_t drv_iim42652_init(uint8_t accel_fs_sel, uint8_t gyro_fs_sel, uint8_t odr_code)
{
    (void)accel_fs_sel;
    (void)gyro_fs_sel;
    (void)odr_code;
    return fake_drv.imu_init;
}

drv_status_t drv_iim42652_data_ready(bool *ready)
{
    *ready = true;
    return DRV_OK;
}

drv_status_t drv_iim42652_read(drv_iim42652_sample_t *sample)
{
    const uint32_t i = fake_drv.imu_reads++;
    note_led();
    if (i == fake_drv.imu_fail_at) {
        return fake_drv.fail_status;
    }
    if (fake_drv.imu_gen != NULL) {
        fake_drv.imu_gen(i, sample);
    } else {
        *sample = fake_drv.imu_fixed;
    }
    return DRV_OK;
}

drv_status_t drv_iim42652_sleep(void)
{
    fake_drv.imu_sleeps++;
    return DRV_OK;
}

/* --- MMC5633 --- */
drv_status_t drv_mmc5633_init(void)
{
    return fake_drv.mmc_init;
}

drv_status_t drv_mmc5633_set_reset(void)
{
    return DRV_OK;
}

drv_status_t drv_mmc5633_measure(drv_mmc5633_sample_t *sample)
{
    const uint32_t i = fake_drv.mmc_reads++;
    note_led();
    if (i == fake_drv.mmc_fail_at) {
        return fake_drv.fail_status;
    }
    if (fake_drv.mmc_gen != NULL) {
        fake_drv.mmc_gen(i, sample);
    } else {
        *sample = fake_drv.mmc_fixed;
    }
    return DRV_OK;
}

/* --- BM1422 --- */
drv_status_t drv_bm1422_init(void)
{
    return fake_drv.bm_init;
}

drv_status_t drv_bm1422_measure(drv_bm1422_sample_t *sample)
{
    const uint32_t i = fake_drv.bm_reads++;
    note_led();
    if (i == fake_drv.bm_fail_at) {
        return fake_drv.fail_status;
    }
    if (fake_drv.bm_gen != NULL) {
        fake_drv.bm_gen(i, sample);
    } else {
        *sample = fake_drv.bm_fixed;
    }
    return DRV_OK;
}

drv_status_t drv_bm1422_sleep(void)
{
    fake_drv.bm_sleeps++;
    return DRV_OK;
}

/* --- CAT24M01 in RAM --- */
drv_status_t drv_cat24m01_init(void)
{
    return fake_drv.eeprom_init;
}

drv_status_t drv_cat24m01_read(uint32_t addr, uint8_t *buf, uint16_t len)
{
    if (fake_drv.eeprom_fail_reads) {
        return DRV_ERR_BUS;
    }
    if (addr > DRV_CAT24M01_SIZE_BYTES || (uint32_t)len > DRV_CAT24M01_SIZE_BYTES - addr) {
        return DRV_ERR_RANGE;
    }
    memcpy(buf, &fake_drv.eeprom[addr], len);
    fake_drv.eeprom_read_bytes += len;
    return DRV_OK;
}

drv_status_t drv_cat24m01_write(uint32_t addr, const uint8_t *buf, uint16_t len)
{
    if (fake_drv.eeprom_fail_writes) {
        return DRV_ERR_BUS;
    }
    if (addr > DRV_CAT24M01_SIZE_BYTES || (uint32_t)len > DRV_CAT24M01_SIZE_BYTES - addr) {
        return DRV_ERR_RANGE;
    }
    fake_drv.eeprom_writes++;
    if (fake_drv.tear_after >= 0) {
        uint32_t k = (uint32_t)fake_drv.tear_after;
        fake_drv.tear_after = -1;
        if (k > len) {
            k = len;
        }
        memcpy(&fake_drv.eeprom[addr], buf, k);
        if (k < len) {
            fake_drv.eeprom[addr + k] = 0x00u; /* half-programmed byte */
        }
        return DRV_ERR_TIMEOUT;
    }
    memcpy(&fake_drv.eeprom[addr], buf, len);
    return DRV_OK;
}

drv_status_t drv_cat24m01_erase(uint32_t addr, uint16_t len)
{
    const uint32_t call = fake_drv.eeprom_erase_calls++;
    if (addr > DRV_CAT24M01_SIZE_BYTES || (uint32_t)len > DRV_CAT24M01_SIZE_BYTES - addr) {
        return DRV_ERR_RANGE;
    }
    if (call == fake_drv.eeprom_erase_fail_at) {
        return DRV_ERR_TIMEOUT;
    }
    memset(&fake_drv.eeprom[addr], 0xFF, len);
    return DRV_OK;
}

drv_status_t drv_cat24m01_erase_page(uint16_t page)
{
    if (page >= DRV_CAT24M01_PAGES) {
        return DRV_ERR_RANGE;
    }
    return drv_cat24m01_erase((uint32_t)page * DRV_CAT24M01_PAGE_BYTES,
                              (uint16_t)DRV_CAT24M01_PAGE_BYTES);
}

drv_status_t drv_cat24m01_erase_all(void)
{
    fake_drv.eeprom_erases++;
    memset(fake_drv.eeprom, 0xFF, sizeof fake_drv.eeprom);
    return DRV_OK;
}
