/*
 * sim_cat24m01.c - simulated onsemi CAT24M01 1-Mbit I2C EEPROM.
 *
 * Modelled (SENSORS.md): 131,072 bytes in pages of 256; device address
 * 1 0 1 0 A2 A1 a16 (A2 = A1 = 0), then address bits 15..8, 7..0; data bytes
 * of a write go into the page buffer at (offset + i) mod 256, so a write
 * running past the page end wraps to the start of the same page; the write
 * cycle starts at the stop and lasts SIM_EEPROM_WRITE_CYCLE_NS, during which
 * the part does not acknowledge its address; a write of only the two address
 * bytes sets the address pointer (the random-read set-up) and starts no
 * cycle; reads are sequential from the pointer over the whole array.
 * Power loss (HAL_HOST_FAULT_POWER_LOSS): the next write cycle commits only
 * its first N data bytes, then the part NACKs until the fault is cleared.
 * Power loss after a byte budget (hal_host_eeprom_power_loss_after): write
 * cycles commit whole while the budget lasts; the cycle that uses it up
 * commits only the bytes left in it and the part is dead (NACKs) until the
 * fault is cleared, so a cut can fall after any single byte of a sequence
 * of write cycles (firmware/test/test_powerloss.c).
 * Backing file: every committed page is written through.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "sim_devices.h"

static uint8_t s_mem[SIM_EEPROM_SIZE];
static uint32_t s_ptr;
static uint64_t s_busy_until;
static bool s_dead;
static uint16_t s_loss_bytes;
static bool s_budget_on;
static uint32_t s_budget;
static FILE *s_file;
static uint32_t s_cycles;
static uint32_t s_busy_nacks;
static uint16_t s_last_bytes;
static uint32_t s_bytes_committed;

bool sim_eeprom_claims(uint8_t addr7)
{
    return (addr7 & 0x7EU) == SIM_EEPROM_ADDR7_BASE;
}

void sim_eeprom_reset_bus(void)
{
    s_ptr = 0U;
    s_busy_until = 0U;
    s_dead = false;
}

void sim_eeprom_fault_cleared(void)
{
    s_dead = false; /* power restored */
    s_budget_on = false;
}

void hal_host_eeprom_power_loss_after(uint32_t bytes)
{
    s_budget_on = true;
    s_budget = bytes;
    s_dead = false;
}

void hal_host_eeprom_power_restore(void)
{
    sim_eeprom_fault_cleared();
    sim_eeprom_reset_bus();
}

bool hal_host_eeprom_dead(void)
{
    return s_dead;
}

void hal_host_eeprom_power_loss_bytes(uint16_t bytes)
{
    s_loss_bytes = bytes;
}

uint8_t *hal_host_eeprom_array(void)
{
    return s_mem;
}

uint32_t hal_host_eeprom_write_cycles(void)
{
    return s_cycles;
}

uint32_t hal_host_eeprom_busy_nacks(void)
{
    return s_busy_nacks;
}

uint32_t hal_host_eeprom_bytes_committed(void)
{
    return s_bytes_committed;
}

uint16_t hal_host_eeprom_last_write_bytes(void)
{
    return s_last_bytes;
}

void hal_host_eeprom_stats_clear(void)
{
    s_cycles = 0U;
    s_busy_nacks = 0U;
    s_last_bytes = 0U;
    s_bytes_committed = 0U;
}

static void write_through(uint32_t page_base)
{
    if (s_file == NULL) {
        return;
    }
    if (fseek(s_file, (long)page_base, SEEK_SET) == 0) {
        (void)fwrite(&s_mem[page_base], 1U, SIM_EEPROM_PAGE, s_file);
        (void)fflush(s_file);
    }
}

bool hal_host_eeprom_open(const char *path, char *err, size_t err_len)
{
    FILE *f;
    long size;
    hal_host_eeprom_close();
    f = fopen(path, "r+b");
    if (f == NULL && errno == ENOENT) {
        f = fopen(path, "w+b");
        if (f != NULL) {
            memset(s_mem, 0xFF, sizeof s_mem);
            if (fwrite(s_mem, 1U, sizeof s_mem, f) != sizeof s_mem || fflush(f) != 0) {
                (void)snprintf(err, err_len, "%s: cannot write %lu bytes: %s", path,
                               (unsigned long)SIM_EEPROM_SIZE, strerror(errno));
                (void)fclose(f);
                return false;
            }
            s_file = f;
            return true;
        }
    }
    if (f == NULL) {
        (void)snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return false;
    }
    if (fseek(f, 0L, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0L, SEEK_SET) != 0) {
        (void)snprintf(err, err_len, "%s: cannot seek: %s", path, strerror(errno));
        (void)fclose(f);
        return false;
    }
    if ((unsigned long)size != SIM_EEPROM_SIZE) {
        (void)snprintf(err, err_len, "%s: %ld bytes, an EEPROM image must have exactly %lu", path,
                       size, (unsigned long)SIM_EEPROM_SIZE);
        (void)fclose(f);
        return false;
    }
    if (fread(s_mem, 1U, sizeof s_mem, f) != sizeof s_mem) {
        (void)snprintf(err, err_len, "%s: short read", path);
        (void)fclose(f);
        return false;
    }
    s_file = f;
    return true;
}

void hal_host_eeprom_close(void)
{
    if (s_file != NULL) {
        (void)fclose(s_file);
        s_file = NULL;
    }
}

void sim_eeprom_wipe(void)
{
    hal_host_eeprom_close();
    memset(s_mem, 0xFF, sizeof s_mem);
    hal_host_eeprom_stats_clear();
    s_loss_bytes = 0U;
    s_budget_on = false;
    sim_eeprom_reset_bus();
}

hal_status_t sim_eeprom_i2c(uint64_t start, uint64_t end, uint8_t addr7, const uint8_t *w,
                            uint16_t wlen, uint8_t *r, uint16_t rlen)
{
    uint16_t i;
    if (sim_fault(HAL_HOST_DEV_EEPROM) == HAL_HOST_FAULT_NACK || s_dead) {
        return HAL_NACK_ADDR;
    }
    if (start < s_busy_until) {
        s_busy_nacks++;
        return HAL_NACK_ADDR;
    }
    if (wlen >= 2U) {
        s_ptr = ((uint32_t)(addr7 & 0x01U) << 16) | ((uint32_t)w[0] << 8) | (uint32_t)w[1];
    }
    if (wlen > 2U) {
        uint32_t base = s_ptr & ~(uint32_t)(SIM_EEPROM_PAGE - 1U);
        uint32_t off = s_ptr & (SIM_EEPROM_PAGE - 1U);
        uint16_t n = (uint16_t)(wlen - 2U);
        uint16_t commit = n;
        if (sim_fault(HAL_HOST_DEV_EEPROM) == HAL_HOST_FAULT_POWER_LOSS) {
            commit = s_loss_bytes < n ? s_loss_bytes : n;
            s_dead = true;
        }
        if (s_budget_on) {
            if (s_budget <= (uint32_t)commit) {
                commit = (uint16_t)s_budget;
                s_dead = true; /* the cut: this cycle ends after the budget's last byte */
            }
            s_budget -= commit;
        }
        for (i = 0U; i < commit; i++) {
            s_mem[base + ((off + i) & (SIM_EEPROM_PAGE - 1U))] = w[2U + i];
        }
        s_bytes_committed += commit;
        write_through(base);
        s_ptr = base + ((off + n) & (SIM_EEPROM_PAGE - 1U));
        s_cycles++;
        s_last_bytes = n;
        s_busy_until = end + SIM_EEPROM_WRITE_CYCLE_NS;
        return HAL_OK; /* a read after a data write is not modelled */
    }
    for (i = 0U; i < rlen; i++) {
        r[i] = s_mem[s_ptr];
        s_ptr = (s_ptr + 1U) % SIM_EEPROM_SIZE;
    }
    return HAL_OK;
}
