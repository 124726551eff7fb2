/* app_sample.c - one sample of the parts a chain reads (app_sample.h). */
#include "app_sample.h"

#include "drv_bm1422.h"
#include "drv_iim42652.h"
#include "drv_mmc5633.h"

drv_status_t app_sample_read(uint8_t sensors, inc_raw_t *raw, const char **part)
{
    drv_status_t st = DRV_OK;
    if ((sensors & INC_SENSOR_IMU) != 0u) {
        drv_iim42652_sample_t s;
        st = drv_iim42652_read(&s);
        if (st != DRV_OK) {
            *part = "iim42652";
            return st;
        }
        raw->accel_x = s.accel_raw[0];
        raw->accel_y = s.accel_raw[1];
        raw->accel_z = s.accel_raw[2];
        raw->gyro_x = s.gyro_raw[0];
        raw->gyro_y = s.gyro_raw[1];
        raw->gyro_z = s.gyro_raw[2];
    }
    if ((sensors & INC_SENSOR_MMC) != 0u) {
        drv_mmc5633_sample_t m;
        st = drv_mmc5633_measure(&m);
        if (st != DRV_OK) {
            *part = "mmc5633";
            return st;
        }
        raw->mmc_x = m.raw[0];
        raw->mmc_y = m.raw[1];
        raw->mmc_z = m.raw[2];
    }
    if ((sensors & INC_SENSOR_BM) != 0u) {
        drv_bm1422_sample_t b;
        st = drv_bm1422_measure(&b);
        if (st != DRV_OK) {
            *part = "bm1422";
            return st;
        }
        raw->bm_x = b.raw[0];
        raw->bm_y = b.raw[1];
        raw->bm_z = b.raw[2];
    }
    return st;
}
