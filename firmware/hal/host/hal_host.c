/*
 * hal_host.c - hal.h on a PC: the buses reach the simulated parts (sim_*.c),
 * time is simulated, pins and the battery are set from the host side
 * (hal_host.h).
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime for hal_micros */
#include <string.h>
#include <time.h>

#include "hal.h"
#include "hal_host.h"
#include "sim_devices.h"

/* SPI: 8 MHz, 1 us per byte (the IIM-42652 takes up to 24 MHz). */
#define SPI_NS_PER_BYTE 1000ULL
#define I2C_NS_PER_BIT (1000000000ULL / HAL_HOST_I2C_HZ)
#define DEFAULT_BATTERY_MV 3900U

static uint64_t s_now_ns;
static uint64_t s_tick_ns; /* sample timer period, 0 = stopped */
static uint64_t s_next_ns;
static uint32_t s_ticks;
static hal_host_fault_t s_fault[HAL_HOST_DEV_COUNT];
static uint32_t s_violations[HAL_HOST_DEV_COUNT];
static bool s_button;
static bool s_usb;
static bool s_charging;
static uint16_t s_adc;
static bool s_led[3];
static bool s_sensor_power;
static uint32_t s_low_power_entries;
static bool s_in_low_power;
static void (*s_idle_hook)(void);
static void (*s_cdc_hook)(void);

static uint8_t s_rx[HAL_HOST_CDC_BUF_BYTES]; /* PC -> firmware */
static size_t s_rx_head;
static size_t s_rx_len;
static uint8_t s_tx[HAL_HOST_CDC_BUF_BYTES]; /* firmware -> PC */
static size_t s_tx_head;
static size_t s_tx_len;

/* --- shared with the parts ----------------------------------------------------- */

hal_host_fault_t sim_fault(hal_host_device_t dev)
{
    return s_fault[dev];
}

void sim_violation(hal_host_device_t dev)
{
    s_violations[dev]++;
}

int16_t sim_sat16(int32_t v)
{
    if (v > INT16_MAX) {
        return INT16_MAX;
    }
    if (v < INT16_MIN) {
        return INT16_MIN;
    }
    return (int16_t)v;
}

void sim_hold_when_stuck(hal_host_fault_t fault, void *sample, void *frozen, size_t size,
                         bool *frozen_valid)
{
    if (fault == HAL_HOST_FAULT_STUCK) {
        if (!*frozen_valid) {
            memcpy(frozen, sample, size);
            *frozen_valid = true;
        }
        memcpy(sample, frozen, size);
    } else {
        *frozen_valid = false;
    }
}

static void sensors_power_on_reset(void)
{
    sim_imu_reset();
    sim_mmc_reset();
    sim_bm_reset();
}

/* --- world ----------------------------------------------------------------------- */

void hal_host_reset(void)
{
    hal_host_raw_t zero;
    unsigned i;
    s_now_ns = 0U;
    s_tick_ns = 0U;
    s_next_ns = 0U;
    s_ticks = 0U;
    for (i = 0U; i < HAL_HOST_DEV_COUNT; i++) {
        s_fault[i] = HAL_HOST_FAULT_NONE;
        s_violations[i] = 0U;
    }
    s_button = false;
    s_usb = true;
    s_charging = false;
    hal_host_battery_mv_set(DEFAULT_BATTERY_MV);
    memset(s_led, 0, sizeof s_led);
    s_sensor_power = true;
    s_low_power_entries = 0U;
    s_in_low_power = false;
    s_idle_hook = 0;
    s_cdc_hook = 0;
    s_rx_head = s_rx_len = 0U;
    s_tx_head = s_tx_len = 0U;
    hal_host_scenario_unload();
    hal_host_scenario_loop(true);
    memset(&zero, 0, sizeof zero);
    zero.mmc[0] = zero.mmc[1] = zero.mmc[2] = 32768U;
    hal_host_set_raw(&zero);
    sensors_power_on_reset();
    sim_eeprom_wipe();
}

uint64_t hal_host_time_ns(void)
{
    return s_now_ns;
}

void hal_host_advance_ns(uint64_t ns)
{
    s_now_ns += ns;
}

void hal_host_advance_us(uint32_t us)
{
    s_now_ns += (uint64_t)us * 1000ULL;
}

uint64_t hal_host_sample_next_ns(void)
{
    return s_tick_ns == 0U ? UINT64_MAX : s_next_ns;
}

uint32_t hal_host_sample_ticks(void)
{
    return s_ticks;
}

/* --- faults ------------------------------------------------------------------------ */

void hal_host_fault_set(hal_host_device_t dev, hal_host_fault_t fault)
{
    if ((unsigned)dev >= HAL_HOST_DEV_COUNT || (unsigned)fault >= HAL_HOST_FAULT_COUNT) {
        return;
    }
    s_fault[dev] = fault;
    if (dev == HAL_HOST_DEV_EEPROM && fault == HAL_HOST_FAULT_NONE) {
        sim_eeprom_fault_cleared();
    }
}

void hal_host_fault_clear(hal_host_device_t dev)
{
    hal_host_fault_set(dev, HAL_HOST_FAULT_NONE);
}

hal_host_fault_t hal_host_fault_get(hal_host_device_t dev)
{
    return (unsigned)dev < HAL_HOST_DEV_COUNT ? s_fault[dev] : HAL_HOST_FAULT_NONE;
}

uint32_t hal_host_timing_violations(hal_host_device_t dev)
{
    return (unsigned)dev < HAL_HOST_DEV_COUNT ? s_violations[dev] : 0U;
}

static const char *const k_dev_names[HAL_HOST_DEV_COUNT] = {"imu", "mmc", "bm", "eeprom"};
static const char *const k_fault_names[HAL_HOST_FAULT_COUNT] = {
    "none", "nack", "wrong_id", "stuck", "saturated", "power_loss", "no_data"};

const char *hal_host_device_name(hal_host_device_t dev)
{
    return (unsigned)dev < HAL_HOST_DEV_COUNT ? k_dev_names[dev] : "?";
}

const char *hal_host_fault_name(hal_host_fault_t fault)
{
    return (unsigned)fault < HAL_HOST_FAULT_COUNT ? k_fault_names[fault] : "?";
}

bool hal_host_device_parse(const char *s, hal_host_device_t *dev)
{
    unsigned i;
    for (i = 0U; i < HAL_HOST_DEV_COUNT; i++) {
        if (strcmp(s, k_dev_names[i]) == 0) {
            *dev = (hal_host_device_t)i;
            return true;
        }
    }
    return false;
}

bool hal_host_fault_parse(const char *s, hal_host_fault_t *fault)
{
    unsigned i;
    for (i = 0U; i < HAL_HOST_FAULT_COUNT; i++) {
        if (strcmp(s, k_fault_names[i]) == 0) {
            *fault = (hal_host_fault_t)i;
            return true;
        }
    }
    return false;
}

/* --- pins, ADC, power ------------------------------------------------------------- */

void hal_host_button_set(bool down)
{
    s_button = down;
}

void hal_host_usb_set(bool attached)
{
    s_usb = attached;
}

void hal_host_charging_set(bool charging)
{
    s_charging = charging;
}

void hal_host_battery_mv_set(uint16_t mv)
{
    uint32_t pin_mv = (uint32_t)mv * HAL_HOST_BATTERY_DIVIDER_NUM / HAL_HOST_BATTERY_DIVIDER_DEN;
    uint32_t counts = (pin_mv * 4095U + HAL_HOST_ADC_VREF_MV / 2U) / HAL_HOST_ADC_VREF_MV;
    s_adc = (uint16_t)(counts > 4095U ? 4095U : counts);
}

void hal_host_battery_adc_set(uint16_t counts)
{
    s_adc = counts > 4095U ? 4095U : counts;
}

bool hal_host_led(hal_led_t led)
{
    return (unsigned)led < 3U ? s_led[led] : false;
}

bool hal_host_sensor_power(void)
{
    return s_sensor_power;
}

uint32_t hal_host_low_power_entries(void)
{
    return s_low_power_entries;
}

bool hal_host_in_low_power(void)
{
    return s_in_low_power;
}

void hal_host_set_idle_hook(void (*hook)(void))
{
    s_idle_hook = hook;
}

/* --- CDC pipes ------------------------------------------------------------------------ */

size_t hal_host_cdc_push(const uint8_t *data, size_t len)
{
    size_t n = 0U;
    while (n < len && s_rx_len < sizeof s_rx) {
        s_rx[(s_rx_head + s_rx_len) % sizeof s_rx] = data[n++];
        s_rx_len++;
    }
    return n;
}

size_t hal_host_cdc_pull(uint8_t *buf, size_t max)
{
    size_t n = 0U;
    while (n < max && s_tx_len > 0U) {
        buf[n++] = s_tx[s_tx_head];
        s_tx_head = (s_tx_head + 1U) % sizeof s_tx;
        s_tx_len--;
    }
    return n;
}

size_t hal_host_cdc_peek(uint8_t *buf, size_t max)
{
    size_t n = 0U;
    while (n < max && n < s_tx_len) {
        buf[n] = s_tx[(s_tx_head + n) % sizeof s_tx];
        n++;
    }
    return n;
}

void hal_host_cdc_drop(size_t n)
{
    if (n > s_tx_len) {
        n = s_tx_len;
    }
    s_tx_head = (s_tx_head + n) % sizeof s_tx;
    s_tx_len -= n;
}

void hal_host_set_cdc_task_hook(void (*hook)(void))
{
    s_cdc_hook = hook;
}

size_t hal_host_cdc_tx_pending(void)
{
    return s_tx_len;
}

size_t hal_host_cdc_rx_free(void)
{
    return sizeof s_rx - s_rx_len;
}

/* --- hal.h ---------------------------------------------------------------------------- */

void hal_init(void)
{
    /* A power-on of the board: the sensors start from their reset state; the
     * world (scenario, faults, EEPROM contents, pins) is the host's. */
    s_tick_ns = 0U;
    memset(s_led, 0, sizeof s_led);
    s_sensor_power = true;
    sensors_power_on_reset();
    sim_eeprom_reset_bus();
}

hal_status_t hal_spi_transfer(const uint8_t *tx, uint8_t *rx, uint16_t len)
{
    uint8_t tmp[64];
    hal_status_t st;
    const uint8_t *src = tx;
    uint64_t start = s_now_ns;
    s_now_ns += (uint64_t)len * SPI_NS_PER_BYTE;
    if (!s_sensor_power) {
        memset(rx, 0xFF, len);
        return HAL_BUS_ERROR;
    }
    if (tx == rx) {
        /* the exchange reads tx while it writes rx */
        if (len > sizeof tmp) {
            return HAL_BUS_ERROR;
        }
        memcpy(tmp, tx, len);
        src = tmp;
    }
    st = sim_imu_spi(start, src, rx, len);
    return st;
}

hal_status_t hal_i2c_write_read(uint8_t addr7, const uint8_t *wdata, uint16_t wlen,
                                uint8_t *rdata, uint16_t rlen)
{
    uint64_t start = s_now_ns;
    uint64_t bytes = 1U + (uint64_t)wlen + (rlen > 0U ? 1U + (uint64_t)rlen : 0U);
    uint64_t end = start + (bytes * 9U + 2U) * I2C_NS_PER_BIT;
    hal_status_t st = HAL_NACK_ADDR;

    if (sim_eeprom_claims(addr7)) {
        st = sim_eeprom_i2c(start, end, addr7, wdata, wlen, rdata, rlen);
    } else if (s_sensor_power && addr7 == SIM_MMC_ADDR7) {
        st = sim_mmc_i2c(start, wdata, wlen, rdata, rlen);
    } else if (s_sensor_power && addr7 == SIM_BM_ADDR7) {
        st = sim_bm_i2c(start, wdata, wlen, rdata, rlen);
    }
    if (st == HAL_NACK_ADDR) {
        end = start + (9U + 2U) * I2C_NS_PER_BIT;
    }
    s_now_ns = end;
    return st;
}

void hal_led_set(hal_led_t led, bool on)
{
    if ((unsigned)led < 3U) {
        s_led[led] = on;
    }
}

bool hal_button_down(void)
{
    return s_button;
}

bool hal_imu_int1(void)
{
    return s_sensor_power && sim_imu_int1(s_now_ns);
}

bool hal_bm_drdy(void)
{
    return s_sensor_power && sim_bm_drdy(s_now_ns);
}

bool hal_charger_charging(void)
{
    return s_charging;
}

void hal_sensor_power(bool on)
{
    if (on && !s_sensor_power) {
        sensors_power_on_reset();
    }
    s_sensor_power = on;
}

uint16_t hal_adc_battery(void)
{
    return s_adc;
}

uint32_t hal_millis(void)
{
    return (uint32_t)((s_now_ns / 1000000ULL) & 0xFFFFFFFFULL);
}

uint32_t hal_micros(void)
{
    /* the host's own clock: what the chain costs on this machine (the simulated
     * time of the parts does not advance while the CPU computes) */
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((((uint64_t)ts.tv_sec * 1000000ULL) + ((uint64_t)ts.tv_nsec / 1000ULL)) &
                      0xFFFFFFFFULL);
}

void hal_delay_us(uint16_t us)
{
    s_now_ns += (uint64_t)us * 1000ULL;
}

void hal_sample_timer_start(uint32_t period_us)
{
    s_tick_ns = (uint64_t)period_us * 1000ULL;
    s_next_ns = s_now_ns + s_tick_ns;
}

bool hal_sample_due(void)
{
    if (s_tick_ns == 0U || s_now_ns < s_next_ns) {
        return false;
    }
    s_next_ns += s_tick_ns;
    s_ticks++;
    return true;
}

bool hal_usb_attached(void)
{
    return s_usb;
}

void hal_usb_cdc_task(void)
{
    /* the host (host_main.c) moves bytes between the pipes and the pty */
    if (s_cdc_hook != 0) {
        s_cdc_hook();
    }
}

uint16_t hal_usb_cdc_read(uint8_t *buf, uint16_t max)
{
    uint16_t n = 0U;
    if (!s_usb) {
        return 0U;
    }
    while (n < max && s_rx_len > 0U) {
        buf[n++] = s_rx[s_rx_head];
        s_rx_head = (s_rx_head + 1U) % sizeof s_rx;
        s_rx_len--;
    }
    return n;
}

uint16_t hal_usb_cdc_write(const uint8_t *buf, uint16_t len)
{
    uint16_t n = 0U;
    if (!s_usb) {
        return 0U;
    }
    if (len > sizeof s_tx - s_tx_len && s_cdc_hook != 0) {
        s_cdc_hook(); /* like the USB stack sending a packet while we wait */
    }
    while (n < len && s_tx_len < sizeof s_tx) {
        s_tx[(s_tx_head + s_tx_len) % sizeof s_tx] = buf[n++];
        s_tx_len++;
    }
    return n;
}

void hal_enter_low_power(void)
{
    s_low_power_entries++;
    s_in_low_power = true;
    while (!s_button && !s_usb && s_idle_hook != 0) {
        s_idle_hook();
    }
    s_in_low_power = false;
}
