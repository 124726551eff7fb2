/*
 * drv_cat24m01.h - onsemi CAT24M01 1-Mbit I2C EEPROM.
 *
 * 131,072 bytes in 512 pages of 256; address bit 16 travels in the device
 * address byte (docs/parts.md, "onsemi CAT24M01"). Writes end with acknowledge
 * polling, never a fixed delay.
 */
#ifndef DRV_CAT24M01_H
#define DRV_CAT24M01_H

#include <stdint.h>

#include "drv_status.h"

#define DRV_CAT24M01_SIZE_BYTES 131072UL
#define DRV_CAT24M01_PAGE_BYTES 256U
#define DRV_CAT24M01_PAGES 512U /* SIZE_BYTES / PAGE_BYTES */

/* Probe the device (a zero-length write must be acknowledged). */
drv_status_t drv_cat24m01_init(void);
/* Sequential read of len bytes from addr (addr + len <= SIZE). */
drv_status_t drv_cat24m01_read(uint32_t addr, uint8_t *buf, uint16_t len);
/* Write len bytes at addr, split at page boundaries; each page write is
 * finished by acknowledge polling (DRV_ERR_TIMEOUT when it never ends). */
drv_status_t drv_cat24m01_write(uint32_t addr, const uint8_t *buf, uint16_t len);
/* Fill [addr, addr + len) with 0xFF: one write cycle per page part (at most
 * a page, split like drv_cat24m01_write), each finished by acknowledge
 * polling. Lets a caller erase in steps short enough for its time budget. */
drv_status_t drv_cat24m01_erase(uint32_t addr, uint16_t len);
/* Fill page (0..DRV_CAT24M01_PAGES - 1) with 0xFF: drv_cat24m01_erase of
 * its 256 bytes (DRV_ERR_RANGE for a page past the end). */
drv_status_t drv_cat24m01_erase_page(uint16_t page);
/* Fill the whole memory with 0xFF: drv_cat24m01_erase_page of every page. */
drv_status_t drv_cat24m01_erase_all(void);

#endif /* DRV_CAT24M01_H */
