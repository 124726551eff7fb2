/*
 * hal_host.h - the host side of the host HAL: the simulated world behind hal.h.
 *
 * hal_host.c implements hal.h on a PC. Its SPI and I2C reach register-level
 * simulated devices (sim_*.c), fed with raw counts from a scenario CSV written
 * by `inclino simulate` (one row per sample period of simulated time). Time is
 * simulated: hal_millis(), hal_delay_us() and the sample timer follow a clock
 * that only the host advances (hal_host_advance_us) or that a delay or a bus
 * transfer moves on (I2C at HAL_HOST_I2C_HZ costs its bus time). Tests and the
 * virtual device (host_main.c) use this header to drive the world: feed data,
 * inject faults, press the button, pull USB, lower the battery.
 *
 * Host-only code: it may allocate (the scenario table) and use stdio.
 */
#ifndef HAL_HOST_H
#define HAL_HOST_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "hal.h"

/* I2C bus clock of the simulation: every byte costs 9 clocks, every transfer
 * 2 more (start, stop); a NACKed address ends the transfer after one byte. */
#define HAL_HOST_I2C_HZ 400000UL

/* The scenario's raw counts are at the design's full scales (design.toml):
 * accel FS_SEL 3 (+-2 g), gyro FS_SEL 2 (+-500 dps), MMC 16-bit, BM 14-bit.
 * The simulated parts rescale when the firmware configures another range. */
#define HAL_HOST_SCENARIO_ACCEL_FS_SEL 3U
#define HAL_HOST_SCENARIO_GYRO_FS_SEL 2U

/* Battery divider of the simulation: ADC counts = mV * 4095 / (3300 * ratio).
 * HAL_HOST_BATTERY_DIVIDER_NUM / _DEN = R10 / (R8 + R10). Must agree with the
 * application's constant; tests may set the ADC counts directly instead. */
#define HAL_HOST_BATTERY_DIVIDER_NUM 1U
#define HAL_HOST_BATTERY_DIVIDER_DEN 2U
#define HAL_HOST_ADC_VREF_MV 3300U

typedef enum {
    HAL_HOST_DEV_IMU = 0, /* IIM-42652 on SPI */
    HAL_HOST_DEV_MMC, /* MMC5633NJL on I2C */
    HAL_HOST_DEV_BM, /* BM1422AGMV on I2C */
    HAL_HOST_DEV_EEPROM, /* CAT24M01 on I2C */
    HAL_HOST_DEV_COUNT
} hal_host_device_t;

typedef enum {
    HAL_HOST_FAULT_NONE = 0,
    HAL_HOST_FAULT_NACK, /* I2C: address never acknowledged; SPI: HAL_BUS_ERROR */
    HAL_HOST_FAULT_WRONG_ID, /* WHO_AM_I / product ID / WIA read another value */
    HAL_HOST_FAULT_STUCK, /* data registers frozen at their current value */
    HAL_HOST_FAULT_SATURATED, /* data registers at the end of the range (sign of the input) */
    HAL_HOST_FAULT_POWER_LOSS, /* EEPROM only: the next page write commits only its first
                                  hal_host_eeprom_power_loss_bytes bytes, then the part is dead
                                  (NACKs) until the fault is cleared */
    HAL_HOST_FAULT_NO_DATA, /* sensors: the bus answers but no measurement ever ends
                                  (no DATA_RDY, no Meas_M_done, no DRDY) */
    HAL_HOST_FAULT_COUNT
} hal_host_fault_t;

/* One sample of raw counts as the scenario CSV gives it. */
typedef struct {
    int16_t accel[3]; /* IIM-42652 counts at HAL_HOST_SCENARIO_ACCEL_FS_SEL */
    int16_t gyro[3]; /* at HAL_HOST_SCENARIO_GYRO_FS_SEL */
    int16_t temp; /* TEMP_DATA (0 = 25 degC) */
    uint16_t mmc[3]; /* 16-bit offset binary */
    int16_t bm[3]; /* 14-bit signed */
} hal_host_raw_t;

/* --- the whole world ------------------------------------------------------- */
/* Back to power-on: clock 0, devices at their reset state, no faults, USB
 * attached, button up, battery 3.9 V, not charging, no scenario (all raw
 * counts zero; MMC at its zero field 32768), EEPROM in memory, all 0xFF. */
void hal_host_reset(void);

/* --- clock ------------------------------------------------------------------ */
uint64_t hal_host_time_ns(void);
void hal_host_advance_us(uint32_t us);
void hal_host_advance_ns(uint64_t ns);
/* Next sample-timer tick in ns (UINT64_MAX when the timer is not running). */
uint64_t hal_host_sample_next_ns(void);
/* Ticks consumed by hal_sample_due() since reset. */
uint32_t hal_host_sample_ticks(void);

/* --- scenario data ------------------------------------------------------------ */
/* Load a CSV written by `inclino simulate`: columns accel_{x,y,z}_raw,
 * gyro_*, mmc_*, bm_* (and t_s for the sample period; temp_raw optional).
 * Returns false with a message naming the file, line and column at fault. */
bool hal_host_scenario_load(const char *path, char *err, size_t err_len);
void hal_host_scenario_unload(void);
size_t hal_host_scenario_rows(void);
uint32_t hal_host_scenario_period_us(void);
/* After the last row: repeat from the first (true, the default) or hold the last. */
void hal_host_scenario_loop(bool loop);
/* The row fed at simulated time t_ns, and its index. Without a scenario, the
 * constant sample set by hal_host_set_raw(). */
size_t hal_host_scenario_row_at(uint64_t t_ns, hal_host_raw_t *out);
/* Write every scenario row a simulated part delivers to f ("i|m|b,row" lines), or
 * stop (NULL): the firmware-level test (L5) learns which row each read got. */
void hal_host_trace_reads(FILE *f);
/* Constant input (used when no scenario is loaded). */
void hal_host_set_raw(const hal_host_raw_t *raw);

/* --- faults ---------------------------------------------------------------------- */
void hal_host_fault_set(hal_host_device_t dev, hal_host_fault_t fault);
void hal_host_fault_clear(hal_host_device_t dev);
hal_host_fault_t hal_host_fault_get(hal_host_device_t dev);
/* Bytes of the page that reach the array when HAL_HOST_FAULT_POWER_LOSS hits. */
void hal_host_eeprom_power_loss_bytes(uint16_t bytes);
/* Power loss after `bytes` more data bytes reach the array, counted over
 * any number of write cycles (0: the next write commits nothing); the part is
 * then dead until hal_host_eeprom_power_restore (or a fault clear). */
void hal_host_eeprom_power_loss_after(uint32_t bytes);
/* Power back: the budget off, the part answering, bus state reset (the array persists). */
void hal_host_eeprom_power_restore(void);
/* True once a power loss has cut the part off. */
bool hal_host_eeprom_dead(void);
const char *hal_host_device_name(hal_host_device_t dev);
const char *hal_host_fault_name(hal_host_fault_t fault);
/* Parse "imu", "mmc", "bm", "eeprom" / "nack", "wrong_id", "stuck",
 * "saturated", "power_loss", "no_data", "none": false when unknown. */
bool hal_host_device_parse(const char *s, hal_host_device_t *dev);
bool hal_host_fault_parse(const char *s, hal_host_fault_t *fault);

/* Accesses that broke a datasheet wait (e.g. a write within 200 us of
 * PWR_MGMT0 turning the IMU on, an MMC access within 1 ms of SET/RESET). */
uint32_t hal_host_timing_violations(hal_host_device_t dev);

/* --- EEPROM backing and statistics ------------------------------------------------- */
/* Back the EEPROM by a file of exactly 131,072 bytes (created filled with 0xFF
 * when missing). Every finished write cycle is written through to the file. */
bool hal_host_eeprom_open(const char *path, char *err, size_t err_len);
void hal_host_eeprom_close(void);
/* Direct access to the array (tests): no bus, no time. */
uint8_t *hal_host_eeprom_array(void);
uint32_t hal_host_eeprom_write_cycles(void);
uint32_t hal_host_eeprom_busy_nacks(void); /* address NACKs while a write cycle ran */
uint16_t hal_host_eeprom_last_write_bytes(void); /* data bytes of the last page write */
uint32_t hal_host_eeprom_bytes_committed(void); /* data bytes written into the array */
void hal_host_eeprom_stats_clear(void);

/* --- pins, ADC, power -------------------------------------------------------------- */
void hal_host_button_set(bool down);
void hal_host_usb_set(bool attached);
void hal_host_charging_set(bool charging);
void hal_host_battery_mv_set(uint16_t mv); /* through the divider */
void hal_host_battery_adc_set(uint16_t counts); /* the raw 12-bit conversion */
bool hal_host_led(hal_led_t led);
bool hal_host_sensor_power(void);
uint32_t hal_host_low_power_entries(void);
bool hal_host_in_low_power(void);
/* Called repeatedly by hal_enter_low_power() while nothing wakes the MCU; it
 * must advance time or change the world. Without a hook, low power returns at
 * once (unit tests look at hal_host_low_power_entries()). */
void hal_host_set_idle_hook(void (*hook)(void));

/* --- USB CDC byte pipes -------------------------------------------------------------- */
#define HAL_HOST_CDC_BUF_BYTES 4096U
/* Bytes from the host PC to the firmware; returns how many were taken. */
size_t hal_host_cdc_push(const uint8_t *data, size_t len);
/* Bytes the firmware wrote; returns how many were moved to buf. */
size_t hal_host_cdc_pull(uint8_t *buf, size_t max);
size_t hal_host_cdc_tx_pending(void);
/* Look at up to max pending bytes without taking them; then drop n of them. */
size_t hal_host_cdc_peek(uint8_t *buf, size_t max);
void hal_host_cdc_drop(size_t n);
/* Called by hal_usb_cdc_task(), and by hal_usb_cdc_write() when the pipe is
 * full, so that the host can move bytes while the firmware waits. */
void hal_host_set_cdc_task_hook(void (*hook)(void));
size_t hal_host_cdc_rx_free(void);

#endif /* HAL_HOST_H */
