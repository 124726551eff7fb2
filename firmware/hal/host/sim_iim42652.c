/*
 * sim_iim42652.c - simulated TDK InvenSense IIM-42652 (SPI), register level.
 *
 * Modelled (SENSORS.md): SPI framing (byte 0 = R/W bit 7 + address, then a
 * burst with auto-increment), REG_BANK_SEL in every bank (banks 1..4 hold
 * plain storage), WHO_AM_I, DEVICE_CONFIG soft reset (1 ms busy: reads give 0,
 * writes are lost), PWR_MGMT0 (data only in a non-off mode; 200 us without
 * writes after turning on), GYRO/ACCEL_CONFIG0 (FS_SEL rescales the scenario's
 * counts, ODR sets the data-ready rate), INT_STATUS DATA_RDY / RESET_DONE
 * (clear on read), INT1 routing (INT_CONFIG, INT_CONFIG1 async reset,
 * INT_SOURCE0), big-endian data registers.
 */
#include <string.h>

#include "sim_devices.h"

#define R_DEVICE_CONFIG 0x11U
#define R_INT_CONFIG 0x14U
#define R_TEMP_DATA1 0x1DU
#define R_GYRO_DATA_Z0 0x2AU
#define R_INT_STATUS 0x2DU
#define R_PWR_MGMT0 0x4EU
#define R_GYRO_CONFIG0 0x4FU
#define R_ACCEL_CONFIG0 0x50U
#define R_INT_CONFIG1 0x64U
#define R_INT_SOURCE0 0x65U
#define R_WHO_AM_I 0x75U
#define R_BANK_SEL 0x76U

#define WHO_AM_I_VALUE 0x6FU
#define WRONG_ID_VALUE 0x42U /* another part's identity (a sibling's WHO_AM_I) */
#define ST_DATA_RDY 0x08U
#define ST_RESET_DONE 0x10U
#define INT_CONFIG1_ASYNC_RESET 0x10U
#define INT_SOURCE0_DRDY_INT1 0x08U
#define INT_CONFIG_ACTIVE_HIGH 0x01U
#define INT_CONFIG_LATCHED 0x04U
#define PWR_ACCEL_MASK 0x03U
#define PWR_GYRO_MASK 0x0CU
#define SOFT_RESET_NS 1000000ULL
#define PWR_ON_NS 200000ULL
#define PULSE_NS 100000ULL /* INT1 pulse width in pulsed mode */
#define DATA_OFF_VALUE (-32768)

static uint8_t s_bank0[128];
static uint8_t s_banks[4][128];
static uint8_t s_bank;
static uint64_t s_busy_until;
static uint64_t s_pwr_on_at;
static bool s_pwr_on_valid;
static uint64_t s_tick_cleared; /* ODR tick index whose DATA_RDY was read */
static bool s_reset_done;
static int16_t s_frozen[7];
static bool s_frozen_valid;

static void load_reset_values(void)
{
    memset(s_bank0, 0, sizeof s_bank0);
    memset(s_banks, 0, sizeof s_banks);
    s_bank0[R_GYRO_CONFIG0] = 0x06U; /* reset: 1 kHz, +-2000 dps */
    s_bank0[R_ACCEL_CONFIG0] = 0x06U; /* reset: 1 kHz, +-16 g */
    s_bank0[R_INT_CONFIG1] = INT_CONFIG1_ASYNC_RESET;
    s_bank0[R_INT_SOURCE0] = 0x10U; /* RESET_DONE_INT1_EN */
    s_bank0[R_WHO_AM_I] = WHO_AM_I_VALUE;
    s_bank = 0U;
    s_pwr_on_valid = false;
    s_tick_cleared = UINT64_MAX;
    s_reset_done = true;
    s_frozen_valid = false;
}

void sim_imu_reset(void)
{
    load_reset_values();
    s_busy_until = 0U;
}

static uint64_t odr_period_ns(void)
{
    switch (s_bank0[R_ACCEL_CONFIG0] & 0x0FU) {
    case 6U:
        return 1000000ULL;
    case 15U:
        return 2000000ULL;
    case 7U:
        return 5000000ULL;
    case 8U:
        return 10000000ULL;
    case 9U:
        return 20000000ULL;
    case 10U:
        return 40000000ULL;
    case 11U:
        return 80000000ULL;
    default:
        return 1000000ULL;
    }
}

static bool sensors_on(void)
{
    return (s_bank0[R_PWR_MGMT0] & (PWR_ACCEL_MASK | PWR_GYRO_MASK)) != 0U;
}

/* Ticks of the output data rate since the sensors were turned on. */
static bool current_tick(uint64_t now, uint64_t *tick)
{
    uint64_t p = odr_period_ns();
    if (!sensors_on() || !s_pwr_on_valid || now < s_pwr_on_at + p) {
        return false;
    }
    /* Ticks on the absolute simulated clock, so that tick k carries scenario
     * row k when the ODR equals the scenario's rate (the phase of a real
     * part's ODR clock is arbitrary anyway). */
    *tick = now / p;
    return true;
}

static int16_t scale(int16_t raw, int32_t lsb_now, int32_t lsb_scn)
{
    int32_t num = (int32_t)raw * lsb_now;
    int32_t q = num >= 0 ? (num + lsb_scn / 2) / lsb_scn : -((-num + lsb_scn / 2) / lsb_scn);
    return sim_sat16(q);
}

/* accel x y z, gyro x y z, temp, at the latest ODR tick. */
static void data_now(uint64_t now, int16_t out[7])
{
    static const int32_t accel_lsb[4] = {2048, 4096, 8192, 16384};
    static const int32_t gyro_lsb_x10[8] = {164, 328, 655, 1310, 2620, 5243, 10486, 20972};
    hal_host_raw_t raw;
    uint64_t tick;
    uint8_t afs = (uint8_t)((s_bank0[R_ACCEL_CONFIG0] >> 5) & 0x03U);
    uint8_t gfs = (uint8_t)((s_bank0[R_GYRO_CONFIG0] >> 5) & 0x07U);
    unsigned i;
    hal_host_fault_t f = sim_fault(HAL_HOST_DEV_IMU);

    if (!current_tick(now, &tick)) {
        for (i = 0U; i < 6U; i++) {
            out[i] = DATA_OFF_VALUE;
        }
        out[6] = DATA_OFF_VALUE;
        return;
    }
    if (f == HAL_HOST_FAULT_STUCK && s_frozen_valid) {
        memcpy(out, s_frozen, sizeof s_frozen);
        return;
    }
    sim_raw_at('i', tick * odr_period_ns(), &raw);
    for (i = 0U; i < 3U; i++) {
        out[i] = (s_bank0[R_PWR_MGMT0] & PWR_ACCEL_MASK) != 0U
                     ? scale(raw.accel[i], accel_lsb[afs], accel_lsb[HAL_HOST_SCENARIO_ACCEL_FS_SEL])
                     : DATA_OFF_VALUE;
        out[3U + i] = (s_bank0[R_PWR_MGMT0] & PWR_GYRO_MASK) != 0U
                          ? scale(raw.gyro[i], gyro_lsb_x10[gfs],
                                  gyro_lsb_x10[HAL_HOST_SCENARIO_GYRO_FS_SEL])
                          : DATA_OFF_VALUE;
    }
    out[6] = raw.temp;
    if (f == HAL_HOST_FAULT_SATURATED) {
        for (i = 0U; i < 6U; i++) {
            out[i] = out[i] < 0 ? INT16_MIN : INT16_MAX;
        }
    }
    if (f == HAL_HOST_FAULT_STUCK) {
        memcpy(s_frozen, out, sizeof s_frozen);
        s_frozen_valid = true;
    } else {
        s_frozen_valid = false;
    }
}

static bool data_ready(uint64_t now)
{
    uint64_t tick;
    if (sim_fault(HAL_HOST_DEV_IMU) == HAL_HOST_FAULT_NO_DATA) {
        return false;
    }
    return current_tick(now, &tick) && tick != s_tick_cleared;
}

static uint8_t read_reg(uint64_t now, uint8_t reg, const int16_t data[7])
{
    if (reg == R_BANK_SEL) {
        return s_bank;
    }
    if (s_bank != 0U) {
        return s_banks[s_bank - 1U][reg & 0x7FU];
    }
    if (reg >= R_TEMP_DATA1 && reg <= R_GYRO_DATA_Z0) {
        /* temp, accel x y z, gyro x y z: big-endian pairs */
        unsigned k = (unsigned)(reg - R_TEMP_DATA1);
        unsigned idx = k / 2U;
        int16_t v = idx == 0U ? data[6] : data[idx - 1U];
        uint16_t u = (uint16_t)v;
        return (k % 2U) == 0U ? (uint8_t)(u >> 8) : (uint8_t)(u & 0xFFU);
    }
    if (reg == R_INT_STATUS) {
        uint8_t v = 0U;
        uint64_t tick;
        if (data_ready(now)) {
            v |= ST_DATA_RDY;
        }
        if (s_reset_done) {
            v |= ST_RESET_DONE;
        }
        if (current_tick(now, &tick)) {
            s_tick_cleared = tick; /* clear on read */
        }
        s_reset_done = false;
        return v;
    }
    if (reg == R_WHO_AM_I && sim_fault(HAL_HOST_DEV_IMU) == HAL_HOST_FAULT_WRONG_ID) {
        return WRONG_ID_VALUE;
    }
    return s_bank0[reg & 0x7FU];
}

static void write_reg(uint64_t now, uint8_t reg, uint8_t v)
{
    if (reg == R_BANK_SEL) {
        s_bank = (uint8_t)(v & 0x07U);
        if (s_bank > 4U) {
            s_bank = 0U; /* banks 0..4 only */
        }
        return;
    }
    if (s_bank != 0U) {
        s_banks[s_bank - 1U][reg & 0x7FU] = v;
        return;
    }
    switch (reg) {
    case R_DEVICE_CONFIG:
        if ((v & 0x01U) != 0U) {
            load_reset_values();
            s_busy_until = now + SOFT_RESET_NS;
            return;
        }
        s_bank0[reg] = v;
        return;
    case R_PWR_MGMT0: {
        bool was_on = sensors_on();
        s_bank0[reg] = v;
        if (!was_on && sensors_on()) {
            s_pwr_on_at = now;
            s_pwr_on_valid = true;
            s_tick_cleared = UINT64_MAX;
        } else if (!sensors_on()) {
            s_pwr_on_valid = false;
        }
        return;
    }
    case R_TEMP_DATA1:
    case R_INT_STATUS:
    case R_WHO_AM_I:
        return; /* read-only */
    default:
        if (reg >= R_TEMP_DATA1 && reg <= R_GYRO_DATA_Z0) {
            return;
        }
        s_bank0[reg & 0x7FU] = v;
        return;
    }
}

hal_status_t sim_imu_spi(uint64_t now, const uint8_t *tx, uint8_t *rx, uint16_t len)
{
    uint8_t first;
    uint8_t addr;
    bool read;
    int16_t data[7];
    uint16_t i;

    if (len == 0U) {
        return HAL_OK;
    }
    first = tx[0];
    read = (first & 0x80U) != 0U;
    addr = (uint8_t)(first & 0x7FU);
    if (sim_fault(HAL_HOST_DEV_IMU) == HAL_HOST_FAULT_NACK) {
        for (i = 0U; i < len; i++) {
            rx[i] = 0xFFU;
        }
        return HAL_BUS_ERROR;
    }
    if (now < s_busy_until) {
        /* inside the soft-reset time: the part does not answer */
        sim_violation(HAL_HOST_DEV_IMU);
        for (i = 0U; i < len; i++) {
            rx[i] = 0x00U;
        }
        return HAL_OK;
    }
    if (!read && s_pwr_on_valid && now < s_pwr_on_at + PWR_ON_NS) {
        sim_violation(HAL_HOST_DEV_IMU);
    }
    data_now(now, data); /* one snapshot for the whole burst */
    rx[0] = 0x00U;
    for (i = 1U; i < len; i++) {
        if (read) {
            rx[i] = read_reg(now, addr, data);
        } else {
            uint8_t v = tx[i];
            rx[i] = 0x00U;
            write_reg(now, addr, v);
        }
        addr = (uint8_t)((addr + 1U) & 0x7FU);
    }
    return HAL_OK;
}

bool sim_imu_int1(uint64_t now)
{
    uint8_t cfg = s_bank0[R_INT_CONFIG];
    bool active = false;
    uint64_t tick;
    bool routed = (s_bank0[R_INT_CONFIG1] & INT_CONFIG1_ASYNC_RESET) == 0U &&
                  (s_bank0[R_INT_SOURCE0] & INT_SOURCE0_DRDY_INT1) != 0U;
    if (routed && sim_fault(HAL_HOST_DEV_IMU) != HAL_HOST_FAULT_NO_DATA &&
        current_tick(now, &tick)) {
        if ((cfg & INT_CONFIG_LATCHED) != 0U) {
            active = tick != s_tick_cleared;
        } else {
            uint64_t p = odr_period_ns();
            active = (now % p) < PULSE_NS;
        }
    }
    return (cfg & INT_CONFIG_ACTIVE_HIGH) != 0U ? active : !active;
}

uint8_t sim_imu_peek(uint8_t reg)
{
    return s_bank0[reg & 0x7FU];
}
