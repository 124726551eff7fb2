/* test_app_terminal.c - the terminal: parser rules, every command's framing,
 * errors for unknown and malformed input, overlong lines, binary noise,
 * the busy LED, streams stopped by their letter, a host that stops reading. */
#include <stdio.h>
#include <string.h>

#include "app.h"
#include "app_cmd.h"
#include "app_harness.h"
#include "app_out.h"
#include "app_terminal.h"
#include "fake_drivers.h"
#include "fake_hal.h"
#include "unity.h"

void setUp(void)
{
    harness_boot(true, false);
    harness_run(3u); /* the banner goes out */
    fake_hal_clear_output();
}

void tearDown(void) {}

/* --- the parser alone --------------------------------------------------------- */

static app_term_event_t feed_all(app_term_parser_t *p, const char *s, char *letter)
{
    app_term_event_t last = APP_TERM_NONE;
    while (*s != '\0') {
        const app_term_event_t ev = app_term_parser_feed(p, (uint8_t)*s, letter);
        if (ev != APP_TERM_NONE) {
            last = ev;
        }
        s++;
    }
    return last;
}

static void test_parser_every_command_letter_on_its_own_line(void)
{
    const char *letters = "abcdefghijklmnopsr";
    app_term_parser_t p;
    app_term_parser_init(&p);
    while (*letters != '\0') {
        char line[4] = {*letters, '\r', '\n', '\0'};
        char got = '\0';
        TEST_ASSERT_EQUAL(APP_TERM_COMMAND, feed_all(&p, line, &got));
        TEST_ASSERT_EQUAL_CHAR(*letters, got);
        letters++;
    }
}

static void test_parser_blanks_around_a_letter_are_ignored(void)
{
    app_term_parser_t p;
    char got = '\0';
    app_term_parser_init(&p);
    TEST_ASSERT_EQUAL(APP_TERM_COMMAND, feed_all(&p, " \t k \t\n", &got));
    TEST_ASSERT_EQUAL_CHAR('k', got);
    TEST_ASSERT_EQUAL(APP_TERM_NONE, feed_all(&p, "\r\n\n\r   \n", &got)); /* empty lines */
}

static void test_parser_unknown_letters_and_symbols(void)
{
    const char *unknown = "quvyzA0#!";
    app_term_parser_t p;
    app_term_parser_init(&p);
    while (*unknown != '\0') {
        char line[3] = {*unknown, '\n', '\0'};
        char got = '\0';
        TEST_ASSERT_EQUAL(APP_TERM_UNKNOWN, feed_all(&p, line, &got));
        TEST_ASSERT_EQUAL_CHAR(*unknown, got);
        unknown++;
    }
}

static void test_parser_two_letters_are_malformed(void)
{
    app_term_parser_t p;
    char got = '\0';
    app_term_parser_init(&p);
    TEST_ASSERT_EQUAL(APP_TERM_MALFORMED, feed_all(&p, "ab\n", &got));
    TEST_ASSERT_EQUAL_STRING("ab", p.text);
}

static void test_parser_nonprintable_bytes_are_reported(void)
{
    app_term_parser_t p;
    char got = '\0';
    const uint8_t bad[3] = {0x01u, 0x80u, 0x7Fu};
    uint8_t i;
    app_term_parser_init(&p);
    for (i = 0u; i < 3u; i++) {
        TEST_ASSERT_EQUAL(APP_TERM_NONE, app_term_parser_feed(&p, (uint8_t)'a', &got));
        TEST_ASSERT_EQUAL(APP_TERM_NONE, app_term_parser_feed(&p, bad[i], &got));
        TEST_ASSERT_EQUAL(APP_TERM_NONPRINTABLE, app_term_parser_feed(&p, (uint8_t)'\n', &got));
        TEST_ASSERT_EQUAL_HEX8(bad[i], p.bad_byte);
    }
}

static void test_parser_an_overlong_line_is_cut_and_the_next_line_works(void)
{
    app_term_parser_t p;
    char got = '\0';
    uint16_t i;
    app_term_parser_init(&p);
    for (i = 0u; i < 1000u; i++) {
        TEST_ASSERT_EQUAL(APP_TERM_NONE, app_term_parser_feed(&p, (uint8_t)'a', &got));
        TEST_ASSERT_TRUE(p.len <= APP_TERM_LINE_MAX);
    }
    TEST_ASSERT_EQUAL(APP_TERM_TOO_LONG, app_term_parser_feed(&p, (uint8_t)'\n', &got));
    TEST_ASSERT_EQUAL(APP_TERM_COMMAND, feed_all(&p, "s\n", &got));
    TEST_ASSERT_EQUAL_CHAR('s', got);
}

static void test_parser_exactly_the_maximum_length_is_not_too_long(void)
{
    app_term_parser_t p;
    char got = '\0';
    char line[APP_TERM_LINE_MAX + 2u];
    memset(line, 'z', APP_TERM_LINE_MAX);
    line[APP_TERM_LINE_MAX] = '\n';
    line[APP_TERM_LINE_MAX + 1u] = '\0';
    app_term_parser_init(&p);
    TEST_ASSERT_EQUAL(APP_TERM_MALFORMED, feed_all(&p, line, &got));
}

static void test_parser_trailing_blanks_count_as_little_as_leading_ones(void)
{
    app_term_parser_t p;
    char got = '\0';
    char line[128];
    app_term_parser_init(&p);
    /* a letter, then 40 blanks (spaces and tabs), then the line end: the command */
    (void)snprintf(line, sizeof line, "k%40s\r\n", "");
    line[7] = '\t';
    TEST_ASSERT_EQUAL(APP_TERM_COMMAND, feed_all(&p, line, &got));
    TEST_ASSERT_EQUAL_CHAR('k', got);
    /* both sides at once */
    (void)snprintf(line, sizeof line, "%40sl%40s\n", "", "");
    TEST_ASSERT_EQUAL(APP_TERM_COMMAND, feed_all(&p, line, &got));
    TEST_ASSERT_EQUAL_CHAR('l', got);
    /* 31 characters + blanks: malformed, not too long; the text has no tail */
    (void)snprintf(line, sizeof line, "%s%50s\n", "abcdefghijklmnopqrstuvwxyz01234", "");
    TEST_ASSERT_EQUAL(APP_TERM_MALFORMED, feed_all(&p, line, &got));
    TEST_ASSERT_EQUAL_STRING("abcdefghijklmnopqrstuvwxyz01234", p.text);
    app_term_parser_init(&p);
    /* blanks inside a line still count: 1 + 31 + 1 = 33 bytes is too long */
    (void)snprintf(line, sizeof line, "a%31sb\n", "");
    TEST_ASSERT_EQUAL(APP_TERM_TOO_LONG, feed_all(&p, line, &got));
    /* 1 + 30 + 1 = 32 is not, and keeps its inner blanks */
    (void)snprintf(line, sizeof line, "a%30sb\n", "");
    TEST_ASSERT_EQUAL(APP_TERM_MALFORMED, feed_all(&p, line, &got));
    TEST_ASSERT_EQUAL_UINT8(32u, p.len);
}

static void test_a_letter_with_trailing_blanks_runs_over_usb(void)
{
    char line[64];
    (void)snprintf(line, sizeof line, "s%40s\r\n", "");
    fake_hal_send(line);
    TEST_ASSERT_TRUE(harness_run_until("END s\r\n", 20u));
    TEST_ASSERT_NULL(strstr(fake_hal_output(), "ERR"));
}

static uint32_t g_lcg = 12345u;
static uint8_t noise_byte(void)
{
    g_lcg = g_lcg * 1103515245u + 12345u;
    return (uint8_t)(g_lcg >> 16u);
}

static void test_parser_binary_noise_never_overflows(void)
{
    app_term_parser_t p;
    char got = '\0';
    uint32_t i;
    app_term_parser_init(&p);
    for (i = 0u; i < 200000u; i++) {
        (void)app_term_parser_feed(&p, noise_byte(), &got);
        TEST_ASSERT_TRUE(p.len <= APP_TERM_LINE_MAX);
        TEST_ASSERT_EQUAL_CHAR('\0', p.text[p.len]);
    }
}

/* --- the terminal on the running app --------------------------------------------- */

static void test_start_up_banner_names_the_parts_and_the_calibration_source(void)
{
    harness_boot(true, false);
    fake_hal.adc_battery = 2606u; /* 4200 mV through the 2:1 divider */
    fake_hal.charging = true;
    app_init();
    harness_run(5u);
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "INFO battery_mv=4200 charging=yes\r\n"));
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "INFO inclino ready"));
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "INFO iim42652=DRV_OK"));
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(),
                                "WARN calibration: defaults_none_stored, using the generated defaults"));
    TEST_ASSERT_EQUAL(APP_STATE_TERMINAL, app_state());
}

static void test_a_part_that_fails_init_is_named_in_the_banner(void)
{
    fake_hal_reset();
    fake_drivers_reset();
    fake_hal.usb_attached = true;
    fake_drv.bm_init = DRV_ERR_IDENTITY;
    app_init();
    harness_run(3u);
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "ERR bm1422=DRV_ERR_IDENTITY"));
}

static void test_unknown_command_error_text(void)
{
    const char *out;
    fake_hal_clear_output();
    fake_hal_send("q\r\n");
    harness_run(3u);
    out = fake_hal_output();
    TEST_ASSERT_EQUAL_STRING("ERR unknown command 'q'\r\n", out);
}

static void test_malformed_nonprintable_and_overlong_lines_get_err_lines(void)
{
    char longline[80];
    fake_hal_clear_output();
    fake_hal_send("abc\n");
    fake_hal_send_bytes((const uint8_t *)"\x02\n", 2u);
    memset(longline, 'k', 60u);
    longline[60] = '\n';
    longline[61] = '\0';
    fake_hal_send(longline);
    harness_run(10u);
    TEST_ASSERT_EQUAL_STRING("ERR malformed command 'abc': one letter per line\r\n"
                             "ERR non-printable byte 0x02 in line\r\n"
                             "ERR line too long (max 32 bytes)\r\n",
                             fake_hal_output());
    TEST_ASSERT_EQUAL('\0', app_cmd_running());
}

static void test_binary_noise_then_the_terminal_still_answers(void)
{
    uint8_t noise[4096];
    uint32_t i;
    const char *out;
    for (i = 0u; i < sizeof noise; i++) {
        noise[i] = noise_byte();
        if (noise[i] == '\r' || noise[i] == '\n') {
            noise[i] = 0x00u; /* one long garbage line: no command may start */
        }
    }
    fake_hal_send_bytes(noise, sizeof noise);
    fake_hal_send("\n");
    harness_run(400u);
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "ERR line too long (max 32 bytes)"));
    TEST_ASSERT_EQUAL('\0', app_cmd_running());
    out = harness_command("s\n", 's');
    TEST_ASSERT_NOT_NULL(out);
    TEST_ASSERT_NOT_NULL(strstr(out, "BEGIN s calibration_print"));
}

static void test_every_batch_command_takes_500_samples_with_the_red_led_on(void)
{
    const char *batch = "abcdfghikl";
    while (*batch != '\0') {
        char cmd[3] = {*batch, '\n', '\0'};
        char begin[32];
        const char *out;
        uint32_t reads0;
        uint32_t leds0 = fake_hal.led_on_count[HAL_LED_RED];
        fake_drv.reads_red_on = 0u;
        reads0 = fake_drv.imu_reads + fake_drv.mmc_reads + fake_drv.bm_reads;
        out = harness_command(cmd, *batch);
        TEST_ASSERT_NOT_NULL_MESSAGE(out, cmd);
        (void)snprintf(begin, sizeof begin, "BEGIN %c ", *batch);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(1u, harness_count_prefix(out, begin), cmd);
        TEST_ASSERT_NOT_NULL_MESSAGE(strstr(out, " samples=500\r\ni,"), cmd); /* then the header */
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(500u, harness_count_rows(out), cmd);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(500u,
                                         fake_drv.imu_reads + fake_drv.mmc_reads + fake_drv.bm_reads - reads0,
                                         cmd);
        /* every sample read with the red LED on; on once; off at the end */
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(500u, fake_drv.reads_red_on, cmd);
        TEST_ASSERT_EQUAL_UINT32_MESSAGE(leds0 + 1u, fake_hal.led_on_count[HAL_LED_RED], cmd);
        TEST_ASSERT_FALSE_MESSAGE(fake_hal.led[HAL_LED_RED], cmd);
        TEST_ASSERT_NOT_NULL_MESSAGE(strstr(out, "dropped_lines=0\r\nEND "), cmd);
        batch++;
    }
}

static void test_rows_count_up_from_zero(void)
{
    const char *out = harness_command("d\n", 'd');
    uint32_t i;
    TEST_ASSERT_NOT_NULL(out);
    for (i = 0u; i < 500u; i += 37u) {
        H_NEAR(i, harness_field(out, i, 0u), 0.0);
    }
}

static void test_each_stream_stops_on_its_letter_without_a_line_end(void)
{
    const char *streams = "ejmn";
    while (*streams != '\0') {
        char cmd[3] = {*streams, '\n', '\0'};
        char stop[2] = {*streams, '\0'};
        char end[8];
        const char *out;
        fake_hal_clear_output();
        fake_hal_send(cmd);
        harness_run(2u); /* BEGIN */
        harness_run(40u);
        TEST_ASSERT_EQUAL_CHAR(*streams, app_cmd_running());
        fake_hal_send(stop); /* one key, no Enter */
        (void)snprintf(end, sizeof end, "END %c\r\n", *streams);
        TEST_ASSERT_TRUE_MESSAGE(harness_run_until(end, 5u), cmd);
        out = fake_hal_output();
        TEST_ASSERT_NOT_NULL_MESSAGE(strstr(out, "stream stop="), cmd);
        TEST_ASSERT_TRUE_MESSAGE(harness_count_rows(out) >= 39u && harness_count_rows(out) <= 42u, cmd);
        H_NEAR(harness_count_rows(out), harness_number(out, "samples"), 0.0);
        TEST_ASSERT_FALSE(fake_hal.led[HAL_LED_RED]); /* streams do not light the busy LED */
        streams++;
    }
    /* a following line end is harmless */
    fake_hal_clear_output();
    fake_hal_send("\r\n");
    harness_run(3u);
    TEST_ASSERT_EQUAL_STRING("", fake_hal_output());
}

static void test_a_single_key_press_runs_its_command_after_a_pause(void)
{
    fake_hal_send("s");
    harness_run(20u); /* 200 ms: still waiting for more of the line */
    TEST_ASSERT_NULL(strstr(fake_hal_output(), "BEGIN s"));
    TEST_ASSERT_TRUE(harness_run_until("END s\r\n", 60u));
    /* the Enter that may follow is an empty line: no error */
    fake_hal_clear_output();
    fake_hal_send("\r\n");
    harness_run(30u);
    TEST_ASSERT_EQUAL_STRING("", fake_hal_output());
}

static void test_two_letters_without_a_line_end_wait_for_it(void)
{
    fake_hal_send("ab");
    harness_run(50u);
    TEST_ASSERT_EQUAL_STRING("", fake_hal_output());
    TEST_ASSERT_EQUAL_CHAR('\0', app_cmd_running());
    fake_hal_send("\n");
    harness_run(2u);
    TEST_ASSERT_EQUAL_STRING("ERR malformed command 'ab': one letter per line\r\n", fake_hal_output());
}

static void test_a_stream_also_stops_on_its_letter_as_a_line(void)
{
    fake_hal_send("m\r\n");
    harness_run(20u);
    fake_hal_clear_output();
    fake_hal_send("m\r\n");
    TEST_ASSERT_TRUE(harness_run_until("END m\r\n", 5u));
    TEST_ASSERT_NULL(strstr(fake_hal_output(), "ERR"));
}

static void test_a_command_while_another_runs_is_refused(void)
{
    fake_hal_send("a\n");
    harness_run(10u);
    fake_hal_clear_output();
    fake_hal_send("k\n");
    harness_run(2u);
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "ERR busy: 'k' ignored while 'a' runs"));
    TEST_ASSERT_TRUE(harness_run_until("END a\r\n", 600u));
    TEST_ASSERT_NULL(strstr(fake_hal_output(), "BEGIN k"));
}

static void test_a_host_that_stops_reading_never_stalls_sampling(void)
{
    uint32_t reads0;
    const char *out;
    double dropped;
    fake_hal_send("e\n");
    harness_run(3u);
    fake_hal.tx_accept_per_call = 0u; /* the host stops reading */
    reads0 = fake_drv.mmc_reads;
    harness_run(300u);
    TEST_ASSERT_EQUAL_UINT32(300u, fake_drv.mmc_reads - reads0); /* one sample per tick */
    TEST_ASSERT_TRUE(app_out_used() <= APP_OUT_BYTES);
    fake_hal.tx_accept_per_call = 64u; /* it reads again, slowly */
    fake_hal_send("e");
    TEST_ASSERT_TRUE(harness_run_until("END e\r\n", 200u));
    out = fake_hal_output();
    dropped = harness_number(out, "dropped_lines");
    TEST_ASSERT_TRUE(dropped > 0.0);
    /* lines arrive whole: received rows + dropped = samples */
    H_NEAR(harness_number(out, "samples"), (double)harness_count_rows(out) + dropped, 0.0);
}

static void test_usb_pulled_switches_to_battery_operation(void)
{
    fake_hal_send("e\n");
    harness_run(10u);
    fake_hal.usb_attached = false;
    harness_run(2u);
    TEST_ASSERT_EQUAL(APP_STATE_BATTERY, app_state());
    TEST_ASSERT_EQUAL_CHAR('\0', app_cmd_running());
    fake_hal.usb_attached = true;
    fake_hal_clear_output();
    harness_run(2u);
    TEST_ASSERT_EQUAL(APP_STATE_TERMINAL, app_state());
    TEST_ASSERT_NOT_NULL(strstr(fake_hal_output(), "INFO inclino ready"));
}

int main(void)
{
    UNITY_BEGIN();
    RUN_TEST(test_parser_every_command_letter_on_its_own_line);
    RUN_TEST(test_parser_blanks_around_a_letter_are_ignored);
    RUN_TEST(test_parser_unknown_letters_and_symbols);
    RUN_TEST(test_parser_two_letters_are_malformed);
    RUN_TEST(test_parser_nonprintable_bytes_are_reported);
    RUN_TEST(test_parser_an_overlong_line_is_cut_and_the_next_line_works);
    RUN_TEST(test_parser_exactly_the_maximum_length_is_not_too_long);
    RUN_TEST(test_parser_trailing_blanks_count_as_little_as_leading_ones);
    RUN_TEST(test_a_letter_with_trailing_blanks_runs_over_usb);
    RUN_TEST(test_parser_binary_noise_never_overflows);
    RUN_TEST(test_start_up_banner_names_the_parts_and_the_calibration_source);
    RUN_TEST(test_a_part_that_fails_init_is_named_in_the_banner);
    RUN_TEST(test_unknown_command_error_text);
    RUN_TEST(test_malformed_nonprintable_and_overlong_lines_get_err_lines);
    RUN_TEST(test_binary_noise_then_the_terminal_still_answers);
    RUN_TEST(test_every_batch_command_takes_500_samples_with_the_red_led_on);
    RUN_TEST(test_rows_count_up_from_zero);
    RUN_TEST(test_each_stream_stops_on_its_letter_without_a_line_end);
    RUN_TEST(test_a_single_key_press_runs_its_command_after_a_pause);
    RUN_TEST(test_two_letters_without_a_line_end_wait_for_it);
    RUN_TEST(test_a_stream_also_stops_on_its_letter_as_a_line);
    RUN_TEST(test_a_command_while_another_runs_is_refused);
    RUN_TEST(test_a_host_that_stops_reading_never_stalls_sampling);
    RUN_TEST(test_usb_pulled_switches_to_battery_operation);
    return UNITY_END();
}
