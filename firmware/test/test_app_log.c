/* test_app_log.c - EEPROM record format, torn records, a full memory. */
#include <string.h>

#include "app_crc16.h"
#include "app_log.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "unity.h"

void setUp(void)
{
    fake_hal_reset();
    fake_drivers_reset();
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
}

void tearDown(void) {}

static void test_the_layout_constants_agree(void)
{
    TEST_ASSERT_EQUAL_UINT32(APP_LOG_SLOTS,
                             (APP_LOG_END_ADDR - APP_LOG_START_ADDR) / APP_LOG_RECORD_BYTES);
    TEST_ASSERT_EQUAL_UINT32(DRV_CAT24M01_SIZE_BYTES, APP_LOG_END_ADDR);
    TEST_ASSERT_EQUAL_UINT32(0u, DRV_CAT24M01_PAGE_BYTES % APP_LOG_RECORD_BYTES);
    TEST_ASSERT_EQUAL_UINT32(0u, APP_LOG_START_ADDR % DRV_CAT24M01_PAGE_BYTES);
    /* erase steps: whole records, whole steps per page, the whole log area */
    TEST_ASSERT_EQUAL_UINT32(0u, APP_LOG_ERASE_STEP_BYTES % APP_LOG_RECORD_BYTES);
    TEST_ASSERT_EQUAL_UINT32(0u, DRV_CAT24M01_PAGE_BYTES % APP_LOG_ERASE_STEP_BYTES);
    TEST_ASSERT_EQUAL_UINT32(APP_LOG_END_ADDR - APP_LOG_START_ADDR,
                             (uint32_t)APP_LOG_ERASE_STEPS * APP_LOG_ERASE_STEP_BYTES);
}

static void test_a_record_is_16_little_endian_bytes_with_its_crc(void)
{
    const app_log_record_t rec = {APP_LOG_TYPE_TILT, 0x1234u, 0xABCDu, 0x01020304UL, 0x0A0B0C0DUL};
    uint8_t b[APP_LOG_RECORD_BYTES];
    const uint8_t head[14] = {3u, 0xA1u, 0x34u, 0x12u, 0xCDu, 0xABu, 0x04u,
                              0x03u, 0x02u, 0x01u, 0x0Du, 0x0Cu, 0x0Bu, 0x0Au};
    uint16_t crc;
    app_log_record_t back;
    app_log_encode(&rec, b);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(head, b, 14u);
    crc = app_crc16(head, 14u);
    TEST_ASSERT_EQUAL_HEX8((uint8_t)(crc & 0xFFu), b[14]);
    TEST_ASSERT_EQUAL_HEX8((uint8_t)(crc >> 8u), b[15]);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_decode(b, &back));
    TEST_ASSERT_EQUAL_UINT8(rec.type, back.type);
    TEST_ASSERT_EQUAL_UINT16(rec.index, back.index);
    TEST_ASSERT_EQUAL_UINT16(rec.value_bam, back.value_bam);
    TEST_ASSERT_EQUAL_UINT32(rec.seq, back.seq);
    TEST_ASSERT_EQUAL_UINT32(rec.time_ms, back.time_ms);
}

static void test_every_single_bit_flip_is_detected(void)
{
    const app_log_record_t rec = {APP_LOG_TYPE_COMPASS, 7u, 32768u, 99u, 1234u};
    uint8_t b[APP_LOG_RECORD_BYTES];
    uint8_t i;
    uint8_t bit;
    app_log_record_t back;
    app_log_encode(&rec, b);
    for (i = 0u; i < APP_LOG_RECORD_BYTES; i++) {
        for (bit = 0u; bit < 8u; bit++) {
            b[i] ^= (uint8_t)(1u << bit);
            TEST_ASSERT_EQUAL(APP_LOG_SLOT_TORN, app_log_decode(b, &back));
            b[i] ^= (uint8_t)(1u << bit);
        }
    }
}

static void test_an_erased_slot_is_the_end(void)
{
    uint8_t b[APP_LOG_RECORD_BYTES];
    app_log_record_t back;
    memset(b, 0xFF, sizeof b);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_ERASED, app_log_decode(b, &back));
    TEST_ASSERT_EQUAL_UINT16(0u, app_log_used());
}

static void test_records_append_in_order_and_survive_a_restart(void)
{
    uint16_t i;
    app_log_record_t rec;
    for (i = 0u; i < 37u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK,
                          app_log_append(APP_LOG_TYPE_COMPASS, (uint16_t)(i * 10u), (uint16_t)(i * 100u), i));
    }
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open()); /* power cycle */
    TEST_ASSERT_EQUAL_UINT16(37u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, 0u, 5u, 0u));
    for (i = 0u; i < 38u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(i, &rec));
        TEST_ASSERT_EQUAL_UINT32(i, rec.seq); /* the sequence goes on after the restart */
    }
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_TILT, rec.type);
    /* the records sit where the layout says: slot 0 at 0x200 */
    TEST_ASSERT_EQUAL_HEX8(APP_LOG_TYPE_COMPASS, fake_drv.eeprom[0x200]);
    TEST_ASSERT_EQUAL_HEX8(APP_LOG_FORMAT, fake_drv.eeprom[0x201]);
    TEST_ASSERT_EQUAL_HEX8(0xFFu, fake_drv.eeprom[0x200 + 38u * 16u]);
}

static void check_torn_in_the_middle(int32_t tear_after)
{
    uint16_t i;
    app_log_record_t rec;
    uint32_t last_seq = 0u;
    for (i = 0u; i < 5u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, i, i, 0u));
    }
    fake_drv.tear_after = tear_after; /* power lost during the 6th record */
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, app_log_append(APP_LOG_TYPE_TILT, 5u, 5u, 0u));
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open()); /* power back */
    TEST_ASSERT_EQUAL_UINT16(6u, app_log_used());
    for (i = 0u; i < 3u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, i, i, 0u));
    }
    for (i = 0u; i < 5u; i++) { /* every earlier record readable */
        TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(i, &rec));
        TEST_ASSERT_EQUAL_UINT16(i, rec.index);
        last_seq = rec.seq;
    }
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_TORN, app_log_read_slot(5u, &rec));
    for (i = 6u; i < 9u; i++) { /* and the log goes on after the torn one */
        TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(i, &rec));
        TEST_ASSERT_EQUAL(APP_LOG_TYPE_COMPASS, rec.type);
        TEST_ASSERT_TRUE(rec.seq > last_seq);
        last_seq = rec.seq;
    }
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_ERASED, app_log_read_slot(9u, &rec));
}

static void test_a_record_torn_at_its_first_byte_is_skipped(void)
{
    check_torn_in_the_middle(0);
}
static void test_a_record_torn_halfway_is_skipped(void)
{
    check_torn_in_the_middle(7);
}
static void test_a_record_torn_before_its_crc_is_skipped(void)
{
    check_torn_in_the_middle(14);
}

static void test_a_full_memory_stops_logging_without_overwriting(void)
{
    uint16_t i;
    uint8_t before[APP_LOG_START_ADDR];
    app_log_record_t rec;
    memset(fake_drv.eeprom, 0x5A, APP_LOG_START_ADDR); /* stand-in for the calibration slots */
    memcpy(before, fake_drv.eeprom, sizeof before);
    for (i = 0u; i < APP_LOG_SLOTS; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_GYRO_AZIMUTH, i, i, i));
    }
    TEST_ASSERT_EQUAL(APP_LOG_FULL, app_log_status());
    TEST_ASSERT_EQUAL(APP_LOG_FULL, app_log_append(APP_LOG_TYPE_GYRO_AZIMUTH, 0u, 0u, 0u));
    TEST_ASSERT_EQUAL(APP_LOG_FULL, app_log_append(APP_LOG_TYPE_GYRO_AZIMUTH, 0u, 0u, 0u));
    TEST_ASSERT_EQUAL_UINT32(APP_LOG_SLOTS, fake_drv.eeprom_writes);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(before, fake_drv.eeprom, sizeof before);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(0u, &rec));
    TEST_ASSERT_EQUAL_UINT32(0u, rec.seq);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(APP_LOG_SLOTS - 1u, &rec));
    TEST_ASSERT_EQUAL_UINT32(APP_LOG_SLOTS - 1u, rec.seq);
    /* still full after a restart */
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL(APP_LOG_FULL, app_log_status());
    TEST_ASSERT_EQUAL_UINT16(APP_LOG_SLOTS, app_log_used());
    /* erase empties it */
    TEST_ASSERT_EQUAL(DRV_OK, app_log_erase());
    TEST_ASSERT_EQUAL_UINT32(1u, fake_drv.eeprom_erases);
    TEST_ASSERT_EQUAL_UINT16(0u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_status());
}

static void test_stepwise_erase_shrinks_the_log_from_its_end(void)
{
    /* 40 records in slots 0..39 (0x200..0x47F); a byte of garbage at the top */
    const uint32_t cut = APP_LOG_START_ADDR + 20u * APP_LOG_RECORD_BYTES; /* 0x340 */
    /* step k erases 0x200 + [(4079 - k) * 32, +32): the step erasing 0x340 is 4079 - 10 */
    const uint16_t last_step_kept_20 =
        (uint16_t)(APP_LOG_ERASE_STEPS - 1u - (cut - APP_LOG_START_ADDR) / 32u);
    uint8_t cal_area[APP_LOG_START_ADDR];
    app_log_record_t rec;
    uint16_t i;
    for (i = 0u; i < 40u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, i, i, i));
    }
    fake_drv.eeprom[DRV_CAT24M01_SIZE_BYTES - 1u] = 0x00u;
    memset(fake_drv.eeprom, 0x5A, APP_LOG_START_ADDR); /* stand-in for the calibration slots */
    memcpy(cal_area, fake_drv.eeprom, sizeof cal_area);
    TEST_ASSERT_EQUAL(DRV_OK, app_log_erase_step(0u));
    TEST_ASSERT_EQUAL_HEX8(0xFFu, fake_drv.eeprom[DRV_CAT24M01_SIZE_BYTES - 1u]);
    for (i = 1u; i <= last_step_kept_20; i++) {
        TEST_ASSERT_EQUAL(DRV_OK, app_log_erase_step(i));
    }
    /* interrupted here: the rest is a valid log of the first 20 records */
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL_UINT16(20u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(19u, &rec));
    TEST_ASSERT_EQUAL_UINT32(19u, rec.seq);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_ERASED, app_log_read_slot(20u, &rec));
    for (i = (uint16_t)(last_step_kept_20 + 1u); i < APP_LOG_ERASE_STEPS; i++) {
        TEST_ASSERT_EQUAL(DRV_OK, app_log_erase_step(i));
    }
    /* the last step reopened the log: empty; every byte of the log area
     * erased, the calibration slots not touched (app_calstore_erase_step) */
    TEST_ASSERT_EQUAL_UINT16(0u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_status());
    TEST_ASSERT_EACH_EQUAL_HEX8(0xFFu, &fake_drv.eeprom[APP_LOG_START_ADDR],
                                APP_LOG_END_ADDR - APP_LOG_START_ADDR);
    TEST_ASSERT_EQUAL_HEX8_ARRAY(cal_area, fake_drv.eeprom, sizeof cal_area);
    TEST_ASSERT_EQUAL_UINT32(APP_LOG_ERASE_STEPS, fake_drv.eeprom_erase_calls);
    TEST_ASSERT_EQUAL(DRV_ERR_RANGE, app_log_erase_step(APP_LOG_ERASE_STEPS));
    /* the state the last step left is what a fresh open finds */
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, 7u, 8u, 9u));
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(0u, &rec));
    TEST_ASSERT_EQUAL_UINT32(0u, rec.seq);
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL_UINT16(1u, app_log_used());
}

static void test_a_failing_erase_step_is_an_eeprom_error(void)
{
    fake_drv.eeprom_erase_fail_at = 0u;
    TEST_ASSERT_EQUAL(DRV_ERR_TIMEOUT, app_log_erase_step(0u));
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, app_log_status());
}

/* Write a valid record straight into slot `slot` of the RAM EEPROM. */
static void put_record(uint16_t slot, uint32_t seq)
{
    const app_log_record_t rec = {APP_LOG_TYPE_TILT, (uint16_t)slot, 0u, seq, seq};
    app_log_encode(&rec, &fake_drv.eeprom[APP_LOG_START_ADDR + (uint32_t)slot * APP_LOG_RECORD_BYTES]);
}

static void test_a_failed_append_hides_nothing_after_a_restart(void)
{
    /* issue: 31 records, one append the EEPROM refuses (NACK, nothing
     * written), 29 more; a restart must find all 60, and the next record
     * goes after them */
    app_log_record_t rec;
    uint16_t i;
    uint16_t valid = 0u;
    uint32_t last_seq = 0u;
    for (i = 0u; i < 31u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, i, i, i));
    }
    fake_drv.eeprom_fail_writes = true;
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, app_log_append(APP_LOG_TYPE_TILT, 31u, 31u, 31u));
    fake_drv.eeprom_fail_writes = false;
    for (i = 32u; i < 61u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, i, i, i));
    }
    TEST_ASSERT_EQUAL_UINT16(60u, app_log_used()); /* the failed one took no slot */
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL_UINT16(60u, app_log_used());
    for (i = 0u; i < 60u; i++) {
        TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(i, &rec));
        TEST_ASSERT_TRUE(i == 0u || rec.seq > last_seq);
        last_seq = rec.seq;
        valid++;
    }
    TEST_ASSERT_EQUAL_UINT16(60u, valid);
    /* the record not stored left a gap in the sequence numbers, not in the slots */
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(31u, &rec));
    TEST_ASSERT_EQUAL_UINT32(32u, rec.seq);
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, 0u, 0u, 0u));
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(60u, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_COMPASS, rec.type);
    TEST_ASSERT_EQUAL_UINT32(61u, rec.seq); /* 0..60 were spent before the restart */
}

static void test_a_failed_append_is_written_again_in_the_same_slot(void)
{
    app_log_record_t rec;
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_TILT, 0u, 0u, 0u));
    fake_drv.tear_after = 7; /* torn: 7 bytes, then a half-programmed one */
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, app_log_append(APP_LOG_TYPE_TILT, 1u, 1u, 1u));
    TEST_ASSERT_EQUAL_UINT16(1u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_TORN, app_log_read_slot(1u, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, 2u, 2u, 2u));
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(1u, &rec)); /* over the torn bytes */
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_COMPASS, rec.type);
    TEST_ASSERT_EQUAL_UINT16(2u, app_log_used());
}

static void test_a_gap_in_an_image_is_stepped_over_and_nothing_is_overwritten(void)
{
    /* records in slots 0..14 and 16..20, slot 15 erased: a probe of the
     * old search (first erased slot) landed on 15 and hid 16..20, and the
     * next append wrote over slot 16 */
    uint8_t before[6u * APP_LOG_RECORD_BYTES];
    app_log_record_t rec;
    uint16_t i;
    for (i = 0u; i < 21u; i++) {
        if (i != 15u) {
            put_record(i, i);
        }
    }
    memcpy(before, &fake_drv.eeprom[APP_LOG_START_ADDR + 15u * APP_LOG_RECORD_BYTES], sizeof before);
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL_UINT16(21u, app_log_used());
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_ERASED, app_log_read_slot(15u, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append(APP_LOG_TYPE_COMPASS, 0u, 0u, 0u));
    TEST_ASSERT_EQUAL_HEX8_ARRAY(before, &fake_drv.eeprom[APP_LOG_START_ADDR + 15u * APP_LOG_RECORD_BYTES],
                                 sizeof before);
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(21u, &rec));
    TEST_ASSERT_EQUAL_UINT32(21u, rec.seq);
}

static void test_gaps_up_to_the_window_anywhere_are_stepped_over(void)
{
    /* for every gap length below the window and many positions, the end is
     * found after the last written slot */
    uint16_t len;
    uint16_t at;
    for (len = 1u; len < APP_LOG_GAP_WINDOW; len++) {
        for (at = 1u; at < 200u; at = (uint16_t)(at + 7u)) {
            const uint16_t end = (uint16_t)(at + len + 3u);
            uint16_t i;
            memset(fake_drv.eeprom, 0xFF, sizeof fake_drv.eeprom);
            for (i = 0u; i < end; i++) {
                if (i < at || i >= at + len) {
                    put_record(i, i);
                }
            }
            TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
            TEST_ASSERT_EQUAL_UINT16(end, app_log_used());
        }
    }
}

static void test_the_power_up_marker_is_a_record_type(void)
{
    app_log_record_t rec;
    app_log_power_up();
    TEST_ASSERT_TRUE(app_log_marker_pending());
    fake_drv.eeprom_fail_writes = true;
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, app_log_append_marker(12u));
    TEST_ASSERT_TRUE(app_log_marker_pending()); /* still to be written */
    fake_drv.eeprom_fail_writes = false;
    TEST_ASSERT_EQUAL(APP_LOG_OK, app_log_append_marker(13u));
    TEST_ASSERT_FALSE(app_log_marker_pending());
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_VALID, app_log_read_slot(0u, &rec));
    TEST_ASSERT_EQUAL(APP_LOG_TYPE_POWER_UP, rec.type);
    TEST_ASSERT_EQUAL_UINT32(13u, rec.time_ms);
    TEST_ASSERT_EQUAL_STRING("power_up", app_log_type_name(APP_LOG_TYPE_POWER_UP));
    TEST_ASSERT_EQUAL_STRING("unknown", app_log_type_name(5u));
}

static void test_the_end_of_log_search_reads_a_bounded_amount_on_any_image(void)
{
    /* at most APP_LOG_GAP_SEARCHES + 1 bisections of 13 reads and as many
     * windows of APP_LOG_GAP_WINDOW, then at most APP_LOG_SEQ_LOOKBACK slots
     * back for the sequence number, whatever the image holds (the back-walk
     * used to read every torn slot down to the first one: 8160 reads on an
     * image of torn records) */
    const uint32_t bound = ((APP_LOG_GAP_SEARCHES + 1u) * (13u + APP_LOG_GAP_WINDOW) +
                            APP_LOG_SEQ_LOOKBACK) * APP_LOG_RECORD_BYTES;
    uint32_t seed = 99u;
    uint32_t i;
    uint8_t fill;
    for (fill = 0u; fill < 3u; fill++) {
        for (i = APP_LOG_START_ADDR; i < DRV_CAT24M01_SIZE_BYTES; i++) {
            seed = seed * 1103515245u + 12345u;
            fake_drv.eeprom[i] = (fill == 0u) ? 0x00u /* every slot torn */
                                 : (fill == 1u) ? (uint8_t)(seed >> 16u) /* noise */
                                                : ((i / 16u) % 17u == 3u ? 0x11u : 0xFFu);
        }
        fake_drv.eeprom_read_bytes = 0u;
        TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
        TEST_ASSERT_TRUE(fake_drv.eeprom_read_bytes <= bound);
        TEST_ASSERT_TRUE(app_log_used() <= APP_LOG_SLOTS);
    }
}

static void test_a_log_without_gaps_opens_with_one_bisection_and_one_window(void)
{
    uint16_t i;
    for (i = 0u; i < 300u; i++) {
        put_record(i, i);
    }
    fake_drv.eeprom_read_bytes = 0u;
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL_UINT16(300u, app_log_used());
    /* 13 bisection reads, 16 window reads, 1 read for the sequence number */
    TEST_ASSERT_EQUAL_UINT32((13u + APP_LOG_GAP_WINDOW + 1u) * APP_LOG_RECORD_BYTES,
                             fake_drv.eeprom_read_bytes);
}

static void test_more_gaps_than_searched_still_end_on_an_erased_slot(void)
{
    /* every other slot erased up to 400: after APP_LOG_GAP_SEARCHES gaps the
     * end is an erased slot, so the next append writes over nothing */
    uint16_t i;
    app_log_record_t rec;
    for (i = 0u; i < 400u; i += 2u) {
        put_record(i, i);
    }
    TEST_ASSERT_EQUAL(DRV_OK, app_log_open());
    TEST_ASSERT_EQUAL(APP_LOG_SLOT_ERASED, app_log_read_slot(app_log_used(), &rec));
    TEST_ASSERT_TRUE(app_log_used() >= 2u * APP_LOG_GAP_SEARCHES);
}

static void test_an_eeprom_that_does_not_answer_is_an_error(void)
{
    fake_drv.eeprom_fail_reads = true;
    TEST_ASSERT_EQUAL(DRV_ERR_BUS, app_log_open());
    TEST_ASSERT_EQUAL(APP_LOG_EEPROM_ERROR, app_log_status());
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_the_layout_constants_agree);
    RUN_TEST(test_a_record_is_16_little_endian_bytes_with_its_crc);
    RUN_TEST(test_every_single_bit_flip_is_detected);
    RUN_TEST(test_an_erased_slot_is_the_end);
    RUN_TEST(test_records_append_in_order_and_survive_a_restart);
    RUN_TEST(test_a_record_torn_at_its_first_byte_is_skipped);
    RUN_TEST(test_a_record_torn_halfway_is_skipped);
    RUN_TEST(test_a_record_torn_before_its_crc_is_skipped);
    RUN_TEST(test_a_full_memory_stops_logging_without_overwriting);
    RUN_TEST(test_stepwise_erase_shrinks_the_log_from_its_end);
    RUN_TEST(test_a_failing_erase_step_is_an_eeprom_error);
    RUN_TEST(test_an_eeprom_that_does_not_answer_is_an_error);
    RUN_TEST(test_a_failed_append_hides_nothing_after_a_restart);
    RUN_TEST(test_a_failed_append_is_written_again_in_the_same_slot);
    RUN_TEST(test_a_gap_in_an_image_is_stepped_over_and_nothing_is_overwritten);
    RUN_TEST(test_gaps_up_to_the_window_anywhere_are_stepped_over);
    RUN_TEST(test_the_power_up_marker_is_a_record_type);
    RUN_TEST(test_the_end_of_log_search_reads_a_bounded_amount_on_any_image);
    RUN_TEST(test_a_log_without_gaps_opens_with_one_bisection_and_one_window);
    RUN_TEST(test_more_gaps_than_searched_still_end_on_an_erased_slot);
    return UNITY_END();
}
