/*
 * drv_iim42652.h - TDK InvenSense IIM-42652 accelerometer + gyroscope (SPI).
 *
 * Register facts: docs/parts.md, "TDK InvenSense IIM-42652".
 */
#ifndef DRV_IIM42652_H
#define DRV_IIM42652_H

#include <stdbool.h>
#include <stdint.h>

#include "drv_status.h"

typedef struct {
    int16_t accel_raw[3]; /* x, y, z counts, big-endian on the wire */
    int16_t gyro_raw[3];  /* x, y, z counts */
    int16_t temp_raw;     /* TEMP_DATA; degC = temp_raw / 132.48 + 25 */
} drv_iim42652_sample_t;

/* Soft reset, check WHO_AM_I (0x6F: DRV_ERR_IDENTITY otherwise), set the
 * full scales (FS_SEL codes of docs/parts.md) and the ODR code for both sensors,
 * route data ready to INT1, turn accel and gyro on in low-noise mode. */
drv_status_t drv_iim42652_init(uint8_t accel_fs_sel, uint8_t gyro_fs_sel, uint8_t odr_code);
/* INT_STATUS DATA_RDY_INT (clears on read). */
drv_status_t drv_iim42652_data_ready(bool *ready);
/* One burst read of TEMP_DATA1 .. GYRO_DATA_Z0. */
drv_status_t drv_iim42652_read(drv_iim42652_sample_t *sample);
/* Accel and gyro off (PWR_MGMT0 = 0). */
drv_status_t drv_iim42652_sleep(void);

#endif /* DRV_IIM42652_H */
