/*
 * drv_mmc5633.h - MEMSIC MMC5633NJL magnetometer (I2C), 16-bit mode.
 *
 * Register facts: docs/parts.md, "MEMSIC MMC5633NJL".
 */
#ifndef DRV_MMC5633_H
#define DRV_MMC5633_H

#include <stdint.h>

#include "drv_status.h"

typedef struct {
    uint16_t raw[3]; /* x, y, z: unsigned offset binary, zero field 32768 */
} drv_mmc5633_sample_t;

/* Software reset, check the product ID (DRV_ERR_IDENTITY otherwise), set the
 * bandwidth, and do one SET/RESET pulse pair. */
drv_status_t drv_mmc5633_init(void);
/* SET then RESET pulse (each followed by the required wait): removes residual
 * magnetisation and temperature offset drift. */
drv_status_t drv_mmc5633_set_reset(void);
/* Trigger one measurement (TM_M), poll Meas_M_done within its time limit
 * (DRV_ERR_TIMEOUT otherwise), read the 16-bit outputs. */
drv_status_t drv_mmc5633_measure(drv_mmc5633_sample_t *sample);

#endif /* DRV_MMC5633_H */
