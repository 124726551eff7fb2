/*
 * sim_devices.h - register-level simulated parts behind the host HAL.
 *
 * Internal to firmware/hal/host: hal_host.c routes each bus transfer to one of
 * these. Each part re-states the SENSORS.md facts on its own side (addresses,
 * registers, bits), independent of the drivers, so that a driver that gets a
 * fact wrong fails against its part. Times are simulated nanoseconds.
 */
#ifndef SIM_DEVICES_H
#define SIM_DEVICES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "hal.h"
#include "hal_host.h"

/* Shared by the parts (hal_host.c). */
hal_host_fault_t sim_fault(hal_host_device_t dev);
void sim_violation(hal_host_device_t dev);
/* The scenario's raw counts at simulated time t_ns. */
/* The scenario row at t_ns for the part `part` ('i' IMU, 'm' MMC, 'b' BM); with a
 * read trace open (hal_host_trace_reads) each call is written to it as "part,row". */
void sim_raw_at(char part, uint64_t t_ns, hal_host_raw_t *raw);
/* int32 -> int16 with saturation. */
int16_t sim_sat16(int32_t v);
/* The STUCK fault for a part that measures on request: while fault is
 * HAL_HOST_FAULT_STUCK the first sample (size bytes) is kept in frozen and
 * every later one is overwritten with it; any other fault drops the copy. */
void sim_hold_when_stuck(hal_host_fault_t fault, void *sample, void *frozen, size_t size,
                         bool *frozen_valid);

/* IIM-42652 (SPI). */
void sim_imu_reset(void);
hal_status_t sim_imu_spi(uint64_t now_ns, const uint8_t *tx, uint8_t *rx, uint16_t len);
bool sim_imu_int1(uint64_t now_ns);
/* Register peek for tests (bank 0), no side effects. */
uint8_t sim_imu_peek(uint8_t reg);

/* MMC5633NJL (I2C). */
#define SIM_MMC_ADDR7 0x30U
/* Residual magnetisation added to every axis until a SET then a RESET pulse. */
#define SIM_MMC_RESIDUAL_COUNTS 48
void sim_mmc_reset(void);
hal_status_t sim_mmc_i2c(uint64_t now_ns, const uint8_t *w, uint16_t wlen, uint8_t *r,
                         uint16_t rlen);
uint8_t sim_mmc_peek(uint8_t reg);

/* BM1422AGMV (I2C + DRDY). */
#define SIM_BM_ADDR7 0x0FU
void sim_bm_reset(void);
hal_status_t sim_bm_i2c(uint64_t now_ns, const uint8_t *w, uint16_t wlen, uint8_t *r,
                        uint16_t rlen);
bool sim_bm_drdy(uint64_t now_ns);
uint8_t sim_bm_peek(uint8_t reg);

/* CAT24M01 (I2C). */
#define SIM_EEPROM_ADDR7_BASE 0x50U /* 1010 A2 A1 a16, A2 = A1 = 0 on the board */
#define SIM_EEPROM_SIZE 131072UL
#define SIM_EEPROM_PAGE 256U
/* Write cycle: about 5 ms max (SENSORS.md, unconfirmed); the simulation takes
 * the maximum so that acknowledge polling is exercised at its longest. */
#define SIM_EEPROM_WRITE_CYCLE_NS 5000000ULL
bool sim_eeprom_claims(uint8_t addr7);
void sim_eeprom_reset_bus(void); /* bus state only; the array persists */
hal_status_t sim_eeprom_i2c(uint64_t start_ns, uint64_t end_ns, uint8_t addr7,
                            const uint8_t *w, uint16_t wlen, uint8_t *r, uint16_t rlen);
void sim_eeprom_fault_cleared(void);
/* Close any backing file, fill the array with 0xFF, clear the statistics. */
void sim_eeprom_wipe(void);

#endif /* SIM_DEVICES_H */
