/*
 * drv_cat24m01.c - onsemi CAT24M01 1-Mbit I2C EEPROM.
 *
 * docs/parts.md, "onsemi CAT24M01": 512 pages of 256 bytes, a page write wraps
 * inside its page, the device address byte is 1 0 1 0 A2 A1 a16 R/W, then
 * address bits 15..8 and 7..0. A write is finished by acknowledge polling:
 * the part does not acknowledge its address while its write cycle runs, so
 * the driver retries the bare address a bounded number of times (no delays).
 */
#include "drv_cat24m01.h"

#include "hal.h"

#define CAT_I2C_BASE 0x50U /* 1 0 1 0 in the 7-bit address */
#define CAT_I2C_A2A1_STRAP 0x0U /* A1, A2 open: pulled down internally */
#define CAT_I2C_A2A1_SHIFT 1U
#define CAT_I2C_A16_BIT 0x01U /* address bit 16 in the device address */
#define CAT_ADDR_BYTES 2U /* address bits 15..8, 7..0 */

/* Bytes per write cycle: a whole page by default (fewest write cycles); a
 * build may define it smaller (a divisor of the page size) to save RAM. */
#ifndef DRV_CAT24M01_WRITE_CHUNK_BYTES
#define DRV_CAT24M01_WRITE_CHUNK_BYTES DRV_CAT24M01_PAGE_BYTES
#endif

/* Acknowledge polling bound. Each poll is one address byte on the bus
 * (9 clocks plus start/stop): about 27 us at 400 kHz, so 1000 polls last at
 * least about 27 ms at 400 kHz (11 ms at 1 MHz), well above the write cycle of
 * about 5 ms (unconfirmed, docs/parts.md). */
#define DRV_CAT24M01_ACK_POLL_MAX 1000U

/* Reads are split where address bit 16 (in the device address) changes. */
#define CAT_A16_SPAN 0x10000UL

static uint8_t s_tx[CAT_ADDR_BYTES + DRV_CAT24M01_WRITE_CHUNK_BYTES];

static uint8_t cat_addr7(uint32_t addr)
{
    return (uint8_t)(CAT_I2C_BASE | (CAT_I2C_A2A1_STRAP << CAT_I2C_A2A1_SHIFT) |
                     (((addr >> 16) & 1UL) != 0UL ? CAT_I2C_A16_BIT : 0U));
}

/* Poll the bare address until the part acknowledges: DRV_OK, DRV_ERR_TIMEOUT
 * after the bound, DRV_ERR_BUS on any other bus failure. */
static drv_status_t cat_ack_poll(uint8_t addr7)
{
    uint16_t i;
    for (i = 0U; i < DRV_CAT24M01_ACK_POLL_MAX; i++) {
        hal_status_t hs = hal_i2c_write_read(addr7, (const uint8_t *)0, 0U, (uint8_t *)0, 0U);
        if (hs == HAL_OK) {
            return DRV_OK;
        }
        if (hs != HAL_NACK_ADDR) {
            return DRV_ERR_BUS;
        }
    }
    return DRV_ERR_TIMEOUT;
}

drv_status_t drv_cat24m01_init(void)
{
    /* A write cycle started before a reset may still run: poll, then give up. */
    drv_status_t st = cat_ack_poll(cat_addr7(0UL));
    return st == DRV_ERR_TIMEOUT ? DRV_ERR_BUS : st;
}

drv_status_t drv_cat24m01_read(uint32_t addr, uint8_t *buf, uint16_t len)
{
    if (addr > DRV_CAT24M01_SIZE_BYTES || (uint32_t)len > DRV_CAT24M01_SIZE_BYTES - addr) {
        return DRV_ERR_RANGE;
    }
    while (len > 0U) {
        uint8_t a[CAT_ADDR_BYTES];
        uint32_t span = CAT_A16_SPAN - (addr & (CAT_A16_SPAN - 1UL));
        uint16_t n = (span < (uint32_t)len) ? (uint16_t)span : len;
        a[0] = (uint8_t)((addr >> 8) & 0xFFUL);
        a[1] = (uint8_t)(addr & 0xFFUL);
        if (hal_i2c_write_read(cat_addr7(addr), a, CAT_ADDR_BYTES, buf, n) != HAL_OK) {
            return DRV_ERR_BUS;
        }
        addr += n;
        buf += n;
        len = (uint16_t)(len - n);
    }
    return DRV_OK;
}

/* One write cycle of n bytes (inside one page) from src, or of 0xFF when src
 * is null, finished by acknowledge polling. */
static drv_status_t cat_write_chunk(uint32_t addr, const uint8_t *src, uint16_t n)
{
    uint16_t i;
    uint8_t a7 = cat_addr7(addr);
    s_tx[0] = (uint8_t)((addr >> 8) & 0xFFUL);
    s_tx[1] = (uint8_t)(addr & 0xFFUL);
    for (i = 0U; i < n; i++) {
        s_tx[CAT_ADDR_BYTES + i] = src != (const uint8_t *)0 ? src[i] : 0xFFU;
    }
    if (hal_i2c_write_read(a7, s_tx, (uint16_t)(CAT_ADDR_BYTES + n), (uint8_t *)0, 0U) != HAL_OK) {
        return DRV_ERR_BUS;
    }
    return cat_ack_poll(a7);
}

/* Split [addr, addr + len) at page boundaries and at the chunk size. */
static drv_status_t cat_write_split(uint32_t addr, const uint8_t *buf, uint32_t len)
{
    if (addr > DRV_CAT24M01_SIZE_BYTES || len > DRV_CAT24M01_SIZE_BYTES - addr) {
        return DRV_ERR_RANGE;
    }
    while (len > 0UL) {
        uint32_t room = DRV_CAT24M01_PAGE_BYTES - (addr % DRV_CAT24M01_PAGE_BYTES);
        uint16_t n;
        drv_status_t st;
        if (room > DRV_CAT24M01_WRITE_CHUNK_BYTES) {
            room = DRV_CAT24M01_WRITE_CHUNK_BYTES;
        }
        n = (uint16_t)(len < room ? len : room);
        if ((st = cat_write_chunk(addr, buf, n)) != DRV_OK) {
            return st;
        }
        addr += n;
        len -= n;
        if (buf != (const uint8_t *)0) {
            buf += n;
        }
    }
    return DRV_OK;
}

drv_status_t drv_cat24m01_write(uint32_t addr, const uint8_t *buf, uint16_t len)
{
    if (buf == (const uint8_t *)0 && len > 0U) {
        return DRV_ERR_RANGE;
    }
    return cat_write_split(addr, buf, len);
}

drv_status_t drv_cat24m01_erase(uint32_t addr, uint16_t len)
{
    return cat_write_split(addr, (const uint8_t *)0, len);
}

drv_status_t drv_cat24m01_erase_page(uint16_t page)
{
    if (page >= DRV_CAT24M01_PAGES) {
        return DRV_ERR_RANGE;
    }
    return drv_cat24m01_erase((uint32_t)page * DRV_CAT24M01_PAGE_BYTES,
                              (uint16_t)DRV_CAT24M01_PAGE_BYTES);
}

drv_status_t drv_cat24m01_erase_all(void)
{
    uint16_t page;
    for (page = 0U; page < DRV_CAT24M01_PAGES; page++) {
        const drv_status_t st = drv_cat24m01_erase_page(page);
        if (st != DRV_OK) {
            return st;
        }
    }
    return DRV_OK;
}
