/* test_app_calstore.c - the calibration block: layout, round trip, CRC and
 * version failures, two slots against a power loss while saving, reset. */
#include <string.h>

#include "app_calstore.h"
#include "app_params.h"
#include "app_crc16.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "inc_defaults.h"
#include "unity.h"

void setUp(void)
{
    fake_hal_reset();
    fake_drivers_reset();
}

void tearDown(void) {}

/* Every parameter set to a value of its declared range that depends on k and
 * on its index (the first at its lowest value, the last at its highest). */
static app_cal_t sample_cal(uint16_t k)
{
    app_cal_t c;
    uint8_t i;
    app_cal_defaults(&c);
    for (i = 0u; i < INC_PARAM_COUNT; i++) {
        const inc_param_t *d = &INC_PARAMS[i];
        const uint32_t span = d->hi - d->lo; /* modulo 2^32: also for signed types */
        const uint32_t step = (uint32_t)i * UINT32_C(40503) + (uint32_t)k * UINT32_C(977);
        uint32_t v = (uint32_t)(d->lo + step);
        if (span != UINT32_C(0xFFFFFFFF)) {
            v = (uint32_t)(d->lo + step % (uint32_t)(span + 1u));
        }
        if (i == 0u) {
            v = d->lo;
        } else if (i + 1u == INC_PARAM_COUNT) {
            v = d->hi;
        }
        app_param_set_bits(&c.params, i, v);
        TEST_ASSERT_TRUE(app_param_in_range(i, app_param_bits(&c.params, i)));
    }
    for (i = 0u; i < INC_PARAM_GROUP_COUNT; i++) {
        c.origin[i] = (uint8_t)((i % 3u == 0u) ? 'k' : ((i % 3u == 1u) ? 'w' : 0u));
    }
    return c;
}

static void assert_cal_equal(const app_cal_t *a, const app_cal_t *b)
{
    uint8_t i;
    for (i = 0u; i < INC_PARAM_COUNT; i++) {
        TEST_ASSERT_EQUAL_HEX32_MESSAGE(app_param_bits(&a->params, i),
                                        app_param_bits(&b->params, i), INC_PARAMS[i].key);
    }
    TEST_ASSERT_EQUAL_MEMORY(a->origin, b->origin, INC_PARAM_GROUP_COUNT);
}

static void assert_defaults(const app_cal_t *c)
{
    app_cal_t d;
    app_cal_defaults(&d);
    assert_cal_equal(&d, c);
}

static void test_the_block_layout_matches_its_documentation(void)
{
    const app_cal_t c = sample_cal(0);
    uint8_t b[APP_CAL_BLOCK_BYTES];
    uint16_t crc;
    uint16_t pos = APP_CAL_HEADER_BYTES + INC_PARAM_GROUP_COUNT;
    uint8_t i;
    TEST_ASSERT_TRUE(APP_CAL_BLOCK_BYTES <= 256u); /* one EEPROM page */
    app_cal_encode(&c, 0x0102u, b);
    TEST_ASSERT_EQUAL_MEMORY("INCC", b, 4u);
    TEST_ASSERT_EQUAL_UINT8(APP_CAL_VERSION, b[4]);
    TEST_ASSERT_EQUAL_HEX8(0x02u, b[6]); /* generation, little-endian */
    TEST_ASSERT_EQUAL_HEX8(0x01u, b[7]);
    TEST_ASSERT_EQUAL_HEX8((uint8_t)(INC_PARAMS_LAYOUT & 0xFFu), b[8]);
    TEST_ASSERT_EQUAL_HEX8((uint8_t)(INC_PARAMS_LAYOUT >> 8u), b[9]);
    TEST_ASSERT_EQUAL_UINT8((uint8_t)(APP_CAL_PAYLOAD_BYTES & 0xFFu), b[10]);
    TEST_ASSERT_EQUAL_MEMORY(c.origin, &b[APP_CAL_HEADER_BYTES], INC_PARAM_GROUP_COUNT);
    /* every parameter little-endian in the order of the generated table */
    for (i = 0u; i < INC_PARAM_COUNT; i++) {
        const uint32_t v = app_param_bits(&c.params, i);
        uint8_t k;
        for (k = 0u; k < app_ctype_bytes(INC_PARAMS[i].ctype); k++) {
            TEST_ASSERT_EQUAL_HEX8_MESSAGE((uint8_t)(v >> (8u * k)), b[pos], INC_PARAMS[i].key);
            pos++;
        }
    }
    TEST_ASSERT_EQUAL_UINT16(APP_CAL_BLOCK_BYTES - 2u, pos);
    crc = app_crc16(b, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u));
    TEST_ASSERT_EQUAL_HEX8((uint8_t)(crc & 0xFFu), b[APP_CAL_BLOCK_BYTES - 2u]);
    TEST_ASSERT_EQUAL_HEX8((uint8_t)(crc >> 8u), b[APP_CAL_BLOCK_BYTES - 1u]);
}

static void test_encode_decode_round_trip_keeps_every_field(void)
{
    const app_cal_t c = sample_cal(3);
    app_cal_t back;
    uint8_t b[APP_CAL_BLOCK_BYTES];
    uint16_t gen = 0u;
    app_cal_encode(&c, 77u, b);
    TEST_ASSERT_EQUAL(APP_CAL_SLOT_VALID, app_cal_decode(b, &back, &gen));
    TEST_ASSERT_EQUAL_UINT16(77u, gen);
    assert_cal_equal(&c, &back);
}

static void test_nothing_stored_gives_the_generated_defaults(void)
{
    app_cal_t c = sample_cal(0);
    TEST_ASSERT_EQUAL(APP_CAL_SRC_NONE, app_calstore_load(&c));
    assert_defaults(&c);
    /* the defaults are the generated ones */
    TEST_ASSERT_EQUAL_UINT32(INC_MMC_CALIBRATE_DEFAULT_PARAMS.offset_x_cnt,
                             c.params.mmc_calibrate.offset_x_cnt);
    TEST_ASSERT_EQUAL_UINT8(0xFFu, app_calstore_slot());
}

static void test_save_then_load_after_a_power_cycle(void)
{
    const app_cal_t c = sample_cal(1);
    app_cal_t back;
    TEST_ASSERT_EQUAL(APP_CAL_SRC_NONE, app_calstore_load(&back));
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c));
    TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&back));
    assert_cal_equal(&c, &back);
    /* nothing outside the two calibration pages was touched */
    TEST_ASSERT_EQUAL_HEX8(0xFFu, fake_drv.eeprom[APP_CAL_AREA_END]);
}

static void test_saves_alternate_slots_and_the_newest_wins(void)
{
    const app_cal_t c1 = sample_cal(1);
    const app_cal_t c2 = sample_cal(2);
    const app_cal_t c3 = sample_cal(3);
    app_cal_t back;
    (void)app_calstore_load(&back);
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c1));
    TEST_ASSERT_EQUAL_UINT8(0u, app_calstore_slot());
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c2));
    TEST_ASSERT_EQUAL_UINT8(1u, app_calstore_slot());
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c3));
    TEST_ASSERT_EQUAL_UINT8(0u, app_calstore_slot());
    TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&back));
    TEST_ASSERT_EQUAL_UINT16(3u, app_calstore_generation());
    assert_cal_equal(&c3, &back);
}

static void test_a_power_loss_while_saving_keeps_the_previous_calibration(void)
{
    const app_cal_t c1 = sample_cal(1);
    const app_cal_t c2 = sample_cal(2);
    app_cal_t back;
    (void)app_calstore_load(&back);
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c1));
    fake_drv.tear_after = 30; /* the second save is torn */
    TEST_ASSERT_NOT_EQUAL(DRV_OK, app_calstore_save(&c2));
    TEST_ASSERT_EQUAL(APP_CAL_SRC_EEPROM, app_calstore_load(&back));
    assert_cal_equal(&c1, &back);
    TEST_ASSERT_EQUAL(APP_CAL_SLOT_BAD_CRC, app_calstore_slot_state(1u));
}

static void test_a_corrupt_block_fails_its_crc_and_gives_defaults(void)
{
    const app_cal_t c = sample_cal(1);
    app_cal_t back;
    (void)app_calstore_load(&back);
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c));
    fake_drv.eeprom[APP_CAL_SLOT_A_ADDR + 40u] ^= 0x04u; /* one bit of a parameter */
    TEST_ASSERT_EQUAL(APP_CAL_SRC_CORRUPT, app_calstore_load(&back));
    TEST_ASSERT_EQUAL(APP_CAL_SLOT_BAD_CRC, app_calstore_slot_state(0u));
    assert_defaults(&back);
}

static void test_another_layout_version_is_not_loaded(void)
{
    const app_cal_t c = sample_cal(1);
    uint8_t b[APP_CAL_BLOCK_BYTES];
    uint16_t crc;
    app_cal_t back;
    app_cal_encode(&c, 1u, b);
    b[4] = (uint8_t)(APP_CAL_VERSION + 1u);
    crc = app_crc16(b, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u)); /* consistent, of a future version */
    b[APP_CAL_BLOCK_BYTES - 2u] = (uint8_t)(crc & 0xFFu);
    b[APP_CAL_BLOCK_BYTES - 1u] = (uint8_t)(crc >> 8u);
    memcpy(&fake_drv.eeprom[APP_CAL_SLOT_B_ADDR], b, sizeof b);
    TEST_ASSERT_EQUAL(APP_CAL_SRC_CORRUPT, app_calstore_load(&back));
    TEST_ASSERT_EQUAL(APP_CAL_SLOT_BAD_VERSION, app_calstore_slot_state(1u));
}

static void test_a_block_of_another_design_is_refused_by_name(void)
{
    const app_cal_t c = sample_cal(1);
    uint8_t b[APP_CAL_BLOCK_BYTES];
    uint16_t crc;
    app_cal_t back;
    app_cal_encode(&c, 1u, b);
    b[8] = (uint8_t)(b[8] ^ 0x01u); /* another parameter layout, consistent CRC */
    crc = app_crc16(b, (uint16_t)(APP_CAL_BLOCK_BYTES - 2u));
    b[APP_CAL_BLOCK_BYTES - 2u] = (uint8_t)(crc & 0xFFu);
    b[APP_CAL_BLOCK_BYTES - 1u] = (uint8_t)(crc >> 8u);
    memcpy(&fake_drv.eeprom[APP_CAL_SLOT_A_ADDR], b, sizeof b);
    TEST_ASSERT_EQUAL(APP_CAL_SRC_OTHER_LAYOUT, app_calstore_load(&back));
    TEST_ASSERT_EQUAL(APP_CAL_SLOT_BAD_LAYOUT, app_calstore_slot_state(0u));
    TEST_ASSERT_EQUAL_STRING("defaults_stored_block_of_another_design",
                             app_cal_source_name(APP_CAL_SRC_OTHER_LAYOUT));
    assert_defaults(&back);
}

static void test_reset_invalidates_both_slots(void)
{
    const app_cal_t c = sample_cal(1);
    app_cal_t back;
    (void)app_calstore_load(&back);
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c));
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_save(&c));
    TEST_ASSERT_EQUAL(DRV_OK, app_calstore_reset());
    TEST_ASSERT_EQUAL(APP_CAL_SRC_NONE, app_calstore_load(&back));
    assert_defaults(&back);
}

static void test_an_eeprom_that_does_not_answer_gives_defaults(void)
{
    app_cal_t back;
    fake_drv.eeprom_fail_reads = true;
    TEST_ASSERT_EQUAL(APP_CAL_SRC_READ_ERROR, app_calstore_load(&back));
    assert_defaults(&back);
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_the_block_layout_matches_its_documentation);
    RUN_TEST(test_encode_decode_round_trip_keeps_every_field);
    RUN_TEST(test_nothing_stored_gives_the_generated_defaults);
    RUN_TEST(test_save_then_load_after_a_power_cycle);
    RUN_TEST(test_saves_alternate_slots_and_the_newest_wins);
    RUN_TEST(test_a_power_loss_while_saving_keeps_the_previous_calibration);
    RUN_TEST(test_a_corrupt_block_fails_its_crc_and_gives_defaults);
    RUN_TEST(test_another_layout_version_is_not_loaded);
    RUN_TEST(test_a_block_of_another_design_is_refused_by_name);
    RUN_TEST(test_reset_invalidates_both_slots);
    RUN_TEST(test_an_eeprom_that_does_not_answer_gives_defaults);
    return UNITY_END();
}
