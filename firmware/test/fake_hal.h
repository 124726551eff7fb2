/*
 * fake_hal.h - a test double of hal.h for the app tests.
 *
 * Plain state the test sets and reads: time, button, USB (attached, bytes
 * the host sends, bytes the firmware wrote, how much the host takes per
 * write), ADC, charger, LEDs, sensor power, sample-timer ticks, low-power
 * entries. The buses are not used by the app (its drivers are faked in
 * fake_drivers.c) and answer HAL_BUS_ERROR.
 */
#ifndef FAKE_HAL_H
#define FAKE_HAL_H

#include <stdbool.h>
#include <stdint.h>

#include "hal.h"

#define FAKE_HAL_RX_BYTES 8192u
#define FAKE_HAL_TX_BYTES 262144UL

typedef struct {
    uint32_t millis;
    uint32_t micros; /* hal_micros */
    bool button_down;
    bool usb_attached;
    bool charging;
    uint16_t adc_battery;
    bool led[3];
    uint32_t led_on_count[3]; /* off -> on transitions */
    bool sensor_power;
    uint32_t sample_period_us;
    uint32_t ticks_pending; /* hal_sample_due() returns true while > 0 */
    uint32_t low_power_entries;
    void (*on_low_power)(void); /* called inside hal_enter_low_power */
    /* USB: host -> device */
    uint8_t rx[FAKE_HAL_RX_BYTES];
    uint32_t rx_len;
    uint32_t rx_pos;
    /* USB: device -> host */
    char tx[FAKE_HAL_TX_BYTES + 1u];
    uint32_t tx_len;
    uint16_t tx_accept_per_call; /* 0xFFFF = everything; 0 = host not reading */
} fake_hal_t;

extern fake_hal_t fake_hal;

void fake_hal_reset(void);
void fake_hal_send(const char *text);
void fake_hal_send_bytes(const uint8_t *bytes, uint32_t len);
/* The captured output as a NUL-terminated string; clear it. */
const char *fake_hal_output(void);
void fake_hal_clear_output(void);

#endif /* FAKE_HAL_H */
