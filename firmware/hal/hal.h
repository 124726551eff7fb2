/*
 * hal.h - the one hardware interface the portable firmware uses.
 *
 * Two implementations: hal/pic24/ (PIC24FJ64GU202, register level, XC16)
 * and hal/host/ (the buses reach simulated devices; see hal/host/README).
 * Drivers (drivers/) and the application (app/) include only this header,
 * never a device header, so the same code builds with gcc, avr-gcc and xc16.
 *
 * Conventions: every call returns at once or after a bounded time; none
 * allocates. Bus calls report failure as a hal_status_t, never by blocking.
 */
#ifndef HAL_H
#define HAL_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    HAL_OK = 0,
    HAL_NACK_ADDR, /* I2C: the address byte was not acknowledged */
    HAL_NACK_DATA, /* I2C: a data byte was not acknowledged */
    HAL_TIMEOUT,   /* the peripheral did not finish within its limit */
    HAL_BUS_ERROR  /* collision, overflow or other peripheral fault */
} hal_status_t;

/* Clock, pins and peripherals; call once at start-up before anything else. */
void hal_init(void);

/* --- SPI1: the IIM-42652 (mode 0, MSB first) ------------------------------ */
/* Asserts the IMU chip select, exchanges len bytes (tx may equal rx),
 * releases chip select. */
hal_status_t hal_spi_transfer(const uint8_t *tx, uint8_t *rx, uint16_t len);

/* --- I2C1: both magnetometers and the EEPROM ----------------------------- */
/* addr7 is the 7-bit device address. A write of wlen bytes, then (when
 * rlen > 0) a repeated start and a read of rlen bytes; wlen may be 0 for a
 * plain read. Returns HAL_NACK_ADDR when the device does not answer its
 * address (the EEPROM's acknowledge polling relies on this). */
hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, uint16_t wlen,
                                uint8_t *rdata, uint16_t rlen);

/* --- GPIO ------------------------------------------------------------------ */
typedef enum { HAL_LED_GREEN = 0, HAL_LED_RED = 1, HAL_LED_BLUE = 2 } hal_led_t;
void hal_led_set(hal_led_t led, bool on);
bool hal_button_down(void);      /* raw level, true while pressed; app debounces */
bool hal_imu_int1(void);         /* IIM-42652 INT1 level (data ready) */
bool hal_bm_drdy(void);          /* BM1422AGMV DRDY level */
bool hal_charger_charging(void); /* MCP73832 STAT low = charging */
void hal_sensor_power(bool on);  /* sensor supply / bus pins on or off */

/* --- ADC ------------------------------------------------------------------- */
/* Battery voltage through the R8/R10 divider: the 12-bit conversion
 * (0..4095, full scale = the 3.3 V reference). */
uint16_t hal_adc_battery(void);

/* --- Time ------------------------------------------------------------------ */
uint32_t hal_millis(void);       /* milliseconds since hal_init, wraps */
/* Microseconds since hal_init, wraps: the timer the processor-in-the-loop mode
 * times the generated chain with (PIC24: Timer1's count within the ms tick; the
 * host build: the host's monotonic clock). */
uint32_t hal_micros(void);
void hal_delay_us(uint16_t us);  /* busy wait, for datasheet waits only */
/* Sample-rate timer: starts a periodic tick of period_us microseconds;
 * hal_sample_due() returns true once per elapsed period (and consumes it). */
void hal_sample_timer_start(uint32_t period_us);
bool hal_sample_due(void);

/* --- USB CDC terminal ------------------------------------------------------- */
bool hal_usb_attached(void);     /* VUSB present (USB powered) */
void hal_usb_cdc_task(void);     /* service the USB stack; call every loop */
/* Non-blocking: return the number of bytes moved (0 when none / no room). */
uint16_t hal_usb_cdc_read(uint8_t *buf, uint16_t max);
uint16_t hal_usb_cdc_write(const uint8_t *buf, uint16_t len);

/* --- Power ------------------------------------------------------------------ */
/* Sleep until the button or USB wakes the MCU (sensors already off). */
void hal_enter_low_power(void);

#endif /* HAL_H */
