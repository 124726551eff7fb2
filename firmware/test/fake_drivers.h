/*
 * fake_drivers.h - test doubles of the four drivers for the app tests.
 *
 * Sensors: each read calls the test's generator with the read's index (or
 * returns a fixed sample), and fails with a chosen status at a chosen read.
 * Each read also records whether the red LED was on (the busy-LED checks).
 * EEPROM: 131,072 bytes of RAM, erased = 0xFF, with a one-shot torn write:
 * the next write programs only its first `tear_after` bytes, leaves one more
 * byte half-programmed (0x00) and returns DRV_ERR_TIMEOUT, as a power loss
 * during the page write would.
 */
#ifndef FAKE_DRIVERS_H
#define FAKE_DRIVERS_H

#include <stdbool.h>
#include <stdint.h>

#include "drv_bm1422.h"
#include "drv_cat24m01.h"
#include "drv_iim42652.h"
#include "drv_mmc5633.h"

typedef struct {
    /* init results */
    drv_status_t imu_init, mmc_init, bm_init, eeprom_init;
    /* generators (NULL: the fixed sample below) */
    void (*imu_gen)(uint32_t i, drv_iim42652_sample_t *s);
    void (*mmc_gen)(uint32_t i, drv_mmc5633_sample_t *s);
    void (*bm_gen)(uint32_t i, drv_bm1422_sample_t *s);
    drv_iim42652_sample_t imu_fixed;
    drv_mmc5633_sample_t mmc_fixed;
    drv_bm1422_sample_t bm_fixed;
    /* reads so far, and reads done with the red LED on */
    uint32_t imu_reads, mmc_reads, bm_reads;
    uint32_t reads_red_on;
    /* fail the read with this index (UINT32_MAX: never) */
    uint32_t imu_fail_at, mmc_fail_at, bm_fail_at;
    drv_status_t fail_status;
    uint32_t imu_sleeps, bm_sleeps;
    /* EEPROM */
    uint8_t eeprom[DRV_CAT24M01_SIZE_BYTES];
    int32_t tear_after; /* < 0: no tear pending */
    bool eeprom_fail_reads;
    bool eeprom_fail_writes;
    uint32_t eeprom_writes, eeprom_erases;
    uint32_t eeprom_read_bytes; /* bytes read so far (the readers' cost) */
    /* drv_cat24m01_erase calls, and the call index that fails with
     * DRV_ERR_TIMEOUT (UINT32_MAX: none) */
    uint32_t eeprom_erase_calls, eeprom_erase_fail_at;
} fake_drivers_t;

extern fake_drivers_t fake_drv;

/* All reads succeed with zero-field samples, EEPROM erased. */
void fake_drivers_reset(void);

#endif /* FAKE_DRIVERS_H */
