/* fake_hal.c - test double of hal.h (see fake_hal.h). */
#include "fake_hal.h"

#include <string.h>

fake_hal_t fake_hal;

void fake_hal_reset(void)
{
    memset(&fake_hal, 0, sizeof fake_hal);
    fake_hal.adc_battery = 2400u; /* about 3.9 V through the assumed 2:1 divider */
    fake_hal.tx_accept_per_call = 0xFFFFu;
}

void fake_hal_send_bytes(const uint8_t *bytes, uint32_t len)
{
    uint32_t i;
    for (i = 0u; i < len && fake_hal.rx_len < FAKE_HAL_RX_BYTES; i++) {
        fake_hal.rx[fake_hal.rx_len++] = bytes[i];
    }
}

void fake_hal_send(const char *text)
{
    fake_hal_send_bytes((const uint8_t *)text, (uint32_t)strlen(text));
}

const char *fake_hal_output(void)
{
    fake_hal.tx[fake_hal.tx_len] = '\0';
    return fake_hal.tx;
}

void fake_hal_clear_output(void)
{
    fake_hal.tx_len = 0u;
    fake_hal.tx[0] = '\0';
}

void hal_init(void) {}

hal_status_t hal_spi_transfer(const uint8_t *tx, uint8_t *rx, uint16_t len)
{
    (void)tx;
    (void)rx;
    (void)len;
    return HAL_BUS_ERROR;
}

hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, uint16_t wlen,
                                uint8_t *rdata, uint16_t rlen)
{
    (void)addr7;
    (void)wdata;
    (void)wlen;
    (void)rdata;
    (void)rlen;
    return HAL_BUS_ERROR;
}

void hal_led_set(hal_led_t led, bool on)
{
    const unsigned i = (unsigned)led;
    if (i < 3u) {
        if (on && !fake_hal.led[i]) {
            fake_hal.led_on_count[i]++;
        }
        fake_hal.led[i] = on;
    }
}

bool hal_button_down(void)
{
    return fake_hal.button_down;
}
bool hal_imu_int1(void)
{
    return true;
}
bool hal_bm_drdy(void)
{
    return true;
}
bool hal_charger_charging(void)
{
    return fake_hal.charging;
}
void hal_sensor_power(bool on)
{
    fake_hal.sensor_power = on;
}
uint16_t hal_adc_battery(void)
{
    return fake_hal.adc_battery;
}
uint32_t hal_millis(void)
{
    return fake_hal.millis;
}
uint32_t hal_micros(void)
{
    return fake_hal.micros;
}
void hal_delay_us(uint16_t us)
{
    (void)us;
}

void hal_sample_timer_start(uint32_t period_us)
{
    fake_hal.sample_period_us = period_us;
}

bool hal_sample_due(void)
{
    if (fake_hal.ticks_pending > 0u) {
        fake_hal.ticks_pending--;
        return true;
    }
    return false;
}

bool hal_usb_attached(void)
{
    return fake_hal.usb_attached;
}
void hal_usb_cdc_task(void) {}

uint16_t hal_usb_cdc_read(uint8_t *buf, uint16_t max)
{
    uint16_t n = 0u;
    while (n < max && fake_hal.rx_pos < fake_hal.rx_len) {
        buf[n++] = fake_hal.rx[fake_hal.rx_pos++];
    }
    return n;
}

uint16_t hal_usb_cdc_write(const uint8_t *buf, uint16_t len)
{
    uint16_t n = (len < fake_hal.tx_accept_per_call) ? len : fake_hal.tx_accept_per_call;
    uint16_t i;
    for (i = 0u; i < n; i++) {
        if (fake_hal.tx_len < FAKE_HAL_TX_BYTES) {
            fake_hal.tx[fake_hal.tx_len++] = (char)buf[i];
        }
    }
    return n;
}

void hal_enter_low_power(void)
{
    fake_hal.low_power_entries++;
    if (fake_hal.on_low_power != NULL) {
        fake_hal.on_low_power();
    }
}
