/*
 * app_sample.h - one sample of the parts a generated chain reads.
 *
 * A chain says which parts it needs (inc_chain_t.sensors: INC_SENSOR_IMU,
 * _MMC, _BM); this reads exactly those through their drivers into the raw
 * sample the chain takes (inc_raw_t, generated/inc_chain_types.h).
 */
#ifndef APP_SAMPLE_H
#define APP_SAMPLE_H

#include <stdint.h>

#include "drv_status.h"
#include "inc_chains.h"

/* Reads the parts in sensors into raw (the other channels are left as they
 * are). DRV_OK, or the first failure with *part naming the part. */
drv_status_t app_sample_read(uint8_t sensors, inc_raw_t *raw, const char **part);

#endif /* APP_SAMPLE_H */
