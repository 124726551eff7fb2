/*
 * drv_bm1422.h - ROHM BM1422AGMV magnetometer (I2C, DRDY pin), 14-bit mode.
 *
 * Register facts: docs/parts.md, "ROHM BM1422AGMV".
 */
#ifndef DRV_BM1422_H
#define DRV_BM1422_H

#include <stdint.h>

#include "drv_status.h"

typedef struct {
    int16_t raw[3]; /* x, y, z counts, little-endian on the wire */
} drv_bm1422_sample_t;

/* The vendor's sequence: check WIA (0x41: DRV_ERR_IDENTITY otherwise), power
 * on in 14-bit single-measurement mode, release the reset, DRDY on, averaging. */
drv_status_t drv_bm1422_init(void);
/* Start a single measurement (CNTL3 FORCE), wait for DRDY within its limit
 * (DRV_ERR_TIMEOUT otherwise), read the 6 data bytes. */
drv_status_t drv_bm1422_measure(drv_bm1422_sample_t *sample);
/* Power down (CNTL1 PC1 = 0). */
drv_status_t drv_bm1422_sleep(void);

#endif /* DRV_BM1422_H */
