/*
 * hal_avr_stub.c - hal.h for avr-gcc, FOR LINKING ONLY: bench/firmware_size.py
 * links drivers + app + generated/ against it to measure a flash/RAM size
 * proxy on a 16-bit-int core. It drives nothing real; every call touches a
 * volatile sink so the callers are not optimised away. Not a target.
 */
#include "hal.h"

static volatile uint8_t sink_u8;
static volatile uint16_t sink_u16;
static volatile uint32_t sink_u32;

void hal_init(void)
{
    sink_u8 = 1u;
}

hal_status_t hal_spi_transfer(const uint8_t *tx, uint8_t *rx, uint16_t len)
{
    uint16_t i;
    for (i = 0u; i < len; ++i) {
        sink_u8 = tx[i];
        rx[i] = sink_u8;
    }
    return (hal_status_t)sink_u8;
}

hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, uint16_t wlen,
                                uint8_t *rdata, uint16_t rlen)
{
    uint16_t i;
    sink_u8 = addr7;
    for (i = 0u; i < wlen; ++i) {
        sink_u8 = wdata[i];
    }
    for (i = 0u; i < rlen; ++i) {
        rdata[i] = sink_u8;
    }
    return (hal_status_t)sink_u8;
}

void hal_led_set(hal_led_t led, bool on)
{
    sink_u8 = (uint8_t)((uint8_t)led | (on ? 0x80u : 0u));
}
bool hal_button_down(void)
{
    return sink_u8 != 0u;
}
bool hal_imu_int1(void)
{
    return sink_u8 != 0u;
}
bool hal_bm_drdy(void)
{
    return sink_u8 != 0u;
}
bool hal_charger_charging(void)
{
    return sink_u8 != 0u;
}
void hal_sensor_power(bool on)
{
    sink_u8 = on ? 1u : 0u;
}
uint16_t hal_adc_battery(void)
{
    return sink_u16;
}
uint32_t hal_millis(void)
{
    return sink_u32;
}
uint32_t hal_micros(void)
{
    return sink_u32;
}
void hal_delay_us(uint16_t us)
{
    sink_u16 = us;
}
void hal_sample_timer_start(uint32_t period_us)
{
    sink_u32 = period_us;
}
bool hal_sample_due(void)
{
    return sink_u8 != 0u;
}
bool hal_usb_attached(void)
{
    return sink_u8 != 0u;
}
void hal_usb_cdc_task(void)
{
    sink_u8 = 0u;
}

uint16_t hal_usb_cdc_read(uint8_t *buf, uint16_t max)
{
    if (max > 0u) {
        buf[0] = sink_u8;
        return 1u;
    }
    return 0u;
}

uint16_t hal_usb_cdc_write(const uint8_t *buf, uint16_t len)
{
    uint16_t i;
    for (i = 0u; i < len; ++i) {
        sink_u8 = buf[i];
    }
    return len;
}

void hal_enter_low_power(void)
{
    sink_u8 = 2u;
}
