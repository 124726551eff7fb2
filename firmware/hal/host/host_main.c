/*
 * host_main.c - inclino-device: the firmware on the host against the
 * simulated parts, its USB CDC terminal served on a pseudo-terminal.
 *
 *   hal_init(); app_init(); for (;;) app_poll();
 * with the simulated world around the loop: after each pass the host moves
 * bytes between the terminal and the pty, executes control commands read
 * from stdin, and advances the simulated clock (1 ms steps, never past the
 * next sample tick; as fast as possible, or paced with --realtime/--speed).
 * While the reader of the pty lags behind, the world pauses (a lossless
 * USB link). See firmware/hal/host/README.md for options and commands.
 */
#define _XOPEN_SOURCE 600
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "app.h"
#include "hal.h"
#include "hal_host.h"

#define STEP_NS 1000000ULL /* clock step when idle: 1 ms */
#define TX_HIGH_WATER 2048U /* pause the world above this backlog */
#define CONTROL_LINE_MAX 512U

static int s_master = -1;
static int s_slave = -1;
static double s_speed; /* simulated s per wall s; 0 = as fast as possible */
static uint64_t s_pace_sim0;
static double s_pace_wall0;
static volatile sig_atomic_t s_stop;
static bool s_stdin_open = true;
static char s_ctl[CONTROL_LINE_MAX];
static size_t s_ctl_len;
/* Button presses from `press`: each is down for s_press_ns, then up for as
 * long before the next queued one, so that every press is an edge the
 * firmware's debouncing sees. */
static uint32_t s_presses_queued;
static uint64_t s_press_ns;
static uint64_t s_press_phase_end = UINT64_MAX; /* end of the current down or up phase */
static bool s_press_down;
static double s_max_sim_s;
static bool s_verbose;
static uint64_t s_max_poll_ns; /* longest app_poll() in simulated time */
static bool s_started = true; /* false with --start-paused until `start` */

static void on_signal(int sig)
{
    (void)sig;
    s_stop = 1;
}

static double wall_s(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void pace_restart(void)
{
    s_pace_sim0 = hal_host_time_ns();
    s_pace_wall0 = wall_s();
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: inclino-device [options]\n"
            "  --scenario CSV        raw counts from `inclino simulate --out CSV`\n"
            "  --scenario-end MODE   loop (default) or hold after the last row\n"
            "  --eeprom FILE         EEPROM image (131072 bytes; created 0xFF when missing)\n"
            "  --realtime            pace simulated time at wall-clock speed\n"
            "  --speed X             pace at X simulated seconds per second\n"
            "  --usb 0|1             USB attached at start (default 1)\n"
            "  --battery-mv MV       battery voltage (default 3900)\n"
            "  --charging 0|1        charger STAT (default 0)\n"
            "  --fault DEV:FAULT[:N] inject a fault at start (repeatable); DEV imu|mmc|bm|eeprom,\n"
            "                        FAULT nack|wrong_id|stuck|saturated|no_data|power_loss (N bytes)\n"
            "  --link PATH           also make PATH a symlink to the terminal\n"
            "  --max-sim-s S         exit after S simulated seconds\n"
            "  --trace-reads FILE    write the scenario row each part's read got (\"i|m|b,row\")\n"
            "  --start-paused        power the board on only at the control command `start`\n"
            "                        (a client can open the terminal first and see the banner)\n"
            "  --verbose             print the set-up on stderr\n"
            "Control commands on stdin, one a line (replies on stdout: ok ... / error ...):\n"
            "  button down|up, press [MS], usb 0|1, battery_mv MV, battery_adc N,\n"
            "  charging 0|1, fault DEV FAULT [N], clear DEV, scenario CSV, speed X|max,\n"
            "  status, status_reset (max_poll_us), start, quit\n");
}

static void reply(const char *fmt, const char *a, const char *b)
{
    printf(fmt, a, b);
    putchar('\n');
    (void)fflush(stdout);
}

static bool parse_u16(const char *s, uint16_t *out)
{
    char *end;
    long v;
    errno = 0;
    v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < 0 || v > 65535) {
        return false;
    }
    *out = (uint16_t)v;
    return true;
}

static bool parse_bool(const char *s, bool *out)
{
    if (strcmp(s, "1") == 0 || strcmp(s, "on") == 0) {
        *out = true;
        return true;
    }
    if (strcmp(s, "0") == 0 || strcmp(s, "off") == 0) {
        *out = false;
        return true;
    }
    return false;
}

static bool apply_fault(const char *dev_s, const char *fault_s, const char *n_s, char *err,
                        size_t err_len)
{
    hal_host_device_t dev;
    hal_host_fault_t fault;
    uint16_t n = 0U;
    if (!hal_host_device_parse(dev_s, &dev)) {
        (void)snprintf(err, err_len, "unknown device '%s' (imu, mmc, bm, eeprom)", dev_s);
        return false;
    }
    if (!hal_host_fault_parse(fault_s, &fault)) {
        (void)snprintf(err, err_len,
                       "unknown fault '%s' (none, nack, wrong_id, stuck, saturated, power_loss, no_data)",
                       fault_s);
        return false;
    }
    if (fault == HAL_HOST_FAULT_POWER_LOSS && dev != HAL_HOST_DEV_EEPROM) {
        (void)snprintf(err, err_len, "power_loss applies to the eeprom only");
        return false;
    }
    if (dev == HAL_HOST_DEV_EEPROM && fault != HAL_HOST_FAULT_POWER_LOSS &&
        fault != HAL_HOST_FAULT_NACK && fault != HAL_HOST_FAULT_NONE) {
        (void)snprintf(err, err_len, "the eeprom takes nack or power_loss only");
        return false;
    }
    if (n_s != NULL && !parse_u16(n_s, &n)) {
        (void)snprintf(err, err_len, "bad byte count '%s'", n_s);
        return false;
    }
    if (fault == HAL_HOST_FAULT_POWER_LOSS) {
        hal_host_eeprom_power_loss_bytes(n);
    }
    hal_host_fault_set(dev, fault);
    return true;
}

static void print_status(void)
{
    hal_host_raw_t raw;
    size_t row = hal_host_scenario_row_at(hal_host_time_ns(), &raw);
    printf("ok status t_ms=%llu row=%lu led_green=%d led_red=%d led_blue=%d sensor_power=%d "
           "usb=%d low_power=%d low_power_entries=%lu sample_ticks=%lu eeprom_write_cycles=%lu "
           "app_state=%d max_poll_us=%llu\n",
           (unsigned long long)(hal_host_time_ns() / 1000000ULL), (unsigned long)row,
           hal_host_led(HAL_LED_GREEN), hal_host_led(HAL_LED_RED), hal_host_led(HAL_LED_BLUE),
           hal_host_sensor_power(), hal_usb_attached(), hal_host_in_low_power(),
           (unsigned long)hal_host_low_power_entries(), (unsigned long)hal_host_sample_ticks(),
           (unsigned long)hal_host_eeprom_write_cycles(), (int)app_state(),
           (unsigned long long)(s_max_poll_ns / 1000ULL));
    (void)fflush(stdout);
}

static void control_line(char *line)
{
    char *argv[4] = {NULL, NULL, NULL, NULL};
    char err[256];
    size_t argc = 0U;
    char *tok = strtok(line, " \t\r\n");
    uint16_t u;
    bool b;
    while (tok != NULL && argc < 4U) {
        argv[argc++] = tok;
        tok = strtok(NULL, " \t\r\n");
    }
    if (argc == 0U) {
        return;
    }
    if (strcmp(argv[0], "button") == 0 && argc == 2U &&
        (strcmp(argv[1], "down") == 0 || strcmp(argv[1], "up") == 0)) {
        hal_host_button_set(strcmp(argv[1], "down") == 0);
        s_presses_queued = 0U;
        s_press_phase_end = UINT64_MAX;
        s_press_down = false;
    } else if (strcmp(argv[0], "press") == 0 && argc <= 2U) {
        uint16_t ms = 100U;
        if (argc == 2U && !parse_u16(argv[1], &ms)) {
            reply("error press: bad duration '%s'%s", argv[1], "");
            return;
        }
        s_press_ns = (uint64_t)ms * 1000000ULL;
        s_presses_queued++;
        if (s_press_phase_end == UINT64_MAX) {
            s_press_phase_end = hal_host_time_ns(); /* start now */
        }
    } else if (strcmp(argv[0], "usb") == 0 && argc == 2U && parse_bool(argv[1], &b)) {
        hal_host_usb_set(b);
    } else if (strcmp(argv[0], "charging") == 0 && argc == 2U && parse_bool(argv[1], &b)) {
        hal_host_charging_set(b);
    } else if (strcmp(argv[0], "battery_mv") == 0 && argc == 2U && parse_u16(argv[1], &u)) {
        hal_host_battery_mv_set(u);
    } else if (strcmp(argv[0], "battery_adc") == 0 && argc == 2U && parse_u16(argv[1], &u) &&
               u <= 4095U) {
        hal_host_battery_adc_set(u);
    } else if (strcmp(argv[0], "fault") == 0 && (argc == 3U || argc == 4U)) {
        if (!apply_fault(argv[1], argv[2], argc == 4U ? argv[3] : NULL, err, sizeof err)) {
            reply("error fault: %s%s", err, "");
            return;
        }
    } else if (strcmp(argv[0], "clear") == 0 && argc == 2U) {
        hal_host_device_t dev;
        if (!hal_host_device_parse(argv[1], &dev)) {
            reply("error clear: unknown device '%s'%s", argv[1], "");
            return;
        }
        hal_host_fault_clear(dev);
    } else if (strcmp(argv[0], "scenario") == 0 && argc == 2U) {
        if (!hal_host_scenario_load(argv[1], err, sizeof err)) {
            reply("error scenario: %s%s", err, "");
            return;
        }
    } else if (strcmp(argv[0], "speed") == 0 && argc == 2U) {
        double x = strcmp(argv[1], "max") == 0 ? 0.0 : strtod(argv[1], NULL);
        if (x < 0.0 || (x == 0.0 && strcmp(argv[1], "max") != 0)) {
            reply("error speed: '%s' is not a positive number or max%s", argv[1], "");
            return;
        }
        s_speed = x;
        pace_restart();
    } else if (strcmp(argv[0], "status") == 0 && argc == 1U) {
        print_status();
        return;
    } else if (strcmp(argv[0], "status_reset") == 0 && argc == 1U) {
        s_max_poll_ns = 0U;
    } else if (strcmp(argv[0], "start") == 0 && argc == 1U) {
        s_started = true;
    } else if (strcmp(argv[0], "quit") == 0 && argc == 1U) {
        s_stop = 1;
    } else {
        reply("error unknown or malformed control command '%s'%s", argv[0],
              " (see inclino-device --help)");
        return;
    }
    printf("ok %s", argv[0]);
    if (argc > 1U) {
        printf(" %s", argv[1]);
    }
    printf(" t_ms=%llu\n", (unsigned long long)(hal_host_time_ns() / 1000000ULL));
    (void)fflush(stdout);
}

static void read_control(void)
{
    char buf[256];
    ssize_t n;
    struct pollfd p;
    if (!s_stdin_open) {
        return;
    }
    /* poll, not O_NONBLOCK: stdin may be the shell's terminal, whose flags
     * are shared with the shell */
    p.fd = STDIN_FILENO;
    p.events = POLLIN;
    p.revents = 0;
    if (poll(&p, 1U, 0) <= 0) {
        return;
    }
    n = read(STDIN_FILENO, buf, sizeof buf);
    if (n == 0) {
        s_stdin_open = false; /* EOF: no more control */
        return;
    }
    if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            s_stdin_open = false;
        }
        return;
    }
    for (ssize_t i = 0; i < n; i++) {
        char c = buf[i];
        if (c == '\n') {
            s_ctl[s_ctl_len] = '\0';
            control_line(s_ctl);
            s_ctl_len = 0U;
        } else if (s_ctl_len + 1U < sizeof s_ctl) {
            s_ctl[s_ctl_len++] = c;
        }
    }
}

/* Move bytes between the pty and the CDC pipes; read control commands. */
static void pump(void)
{
    uint8_t buf[512];
    size_t free_rx = hal_host_cdc_rx_free();
    if (free_rx > 0U) {
        ssize_t n = read(s_master, buf, free_rx < sizeof buf ? free_rx : sizeof buf);
        if (n > 0) {
            (void)hal_host_cdc_push(buf, (size_t)n);
        }
    }
    while (hal_host_cdc_tx_pending() > 0U) {
        size_t n = hal_host_cdc_peek(buf, sizeof buf);
        ssize_t w = write(s_master, buf, n);
        if (w <= 0) {
            break; /* the pty is full (or no reader): try again later */
        }
        hal_host_cdc_drop((size_t)w);
        if ((size_t)w < n) {
            break;
        }
    }
    read_control();
}

/* Wait for the pty or stdin up to timeout_ms (-1: forever, 0: just look). */
static void wait_io(int timeout_ms, bool want_out)
{
    struct pollfd p[2];
    nfds_t n = 1U;
    p[0].fd = s_master;
    p[0].events = (short)(POLLIN | (want_out ? POLLOUT : 0));
    p[0].revents = 0;
    if (s_stdin_open) {
        p[1].fd = STDIN_FILENO;
        p[1].events = POLLIN;
        p[1].revents = 0;
        n = 2U;
    }
    (void)poll(p, n, timeout_ms);
}

/* Hold the simulated time `now` until the wall clock reaches it (paced
 * runs). Pacing is by the clock alone: control commands arriving on stdin
 * meanwhile are read and answered, but do not end the wait (a wait ended by
 * any input let control traffic run the simulation unpaced); terminal bytes
 * wait on the pty until the next pass. A speed change restarts the pacing. */
static void pace(uint64_t now)
{
    for (;;) {
        double target;
        double w;
        struct pollfd p;
        int ms;
        if (!(s_speed > 0.0)) {
            return;
        }
        target = s_pace_wall0 + (double)(now - s_pace_sim0) * 1e-9 / s_speed;
        w = wall_s();
        if (target <= w) {
            if (target + 1.0 < w) {
                pace_restart(); /* fell behind by more than 1 s: do not race to catch up */
            }
            return;
        }
        ms = (int)((target - w) * 1000.0) + 1;
        if (!s_stdin_open) {
            (void)poll(NULL, 0U, ms); /* a plain sleep */
            continue;
        }
        p.fd = STDIN_FILENO;
        p.events = POLLIN;
        p.revents = 0;
        if (poll(&p, 1U, ms) > 0) {
            read_control();
        }
    }
}

/* Advance the clock one step and pace it; called after each loop pass. */
static void advance(bool consumed_tick)
{
    uint64_t now = hal_host_time_ns();
    uint64_t next = hal_host_sample_next_ns();
    uint64_t step = STEP_NS;
    if (consumed_tick && next <= now) {
        return; /* the firmware is behind: let it catch up */
    }
    if (next > now && next - now < step) {
        step = next - now;
    }
    hal_host_advance_ns(step);
    now += step;
    if (now >= s_press_phase_end) {
        if (s_press_down) {
            hal_host_button_set(false); /* release, then stay up as long */
            s_press_down = false;
            s_press_phase_end = now + s_press_ns;
        } else if (s_presses_queued > 0U) {
            hal_host_button_set(true);
            s_press_down = true;
            s_presses_queued--;
            s_press_phase_end = now + s_press_ns;
        } else {
            s_press_phase_end = UINT64_MAX;
        }
    }
    pace(now);
}

/* Service the world while the firmware sleeps or while the reader lags. */
static void idle_hook(void)
{
    pump();
    advance(false);
    if (s_stop) {
        /* leave low power so that main can exit */
        hal_host_usb_set(true);
    }
}

static void cdc_task_hook(void)
{
    pump();
}

static int open_pty(const char *link_path)
{
    struct termios t;
    char *name;
    s_master = posix_openpt(O_RDWR | O_NOCTTY);
    if (s_master < 0 || grantpt(s_master) != 0 || unlockpt(s_master) != 0 ||
        (name = ptsname(s_master)) == NULL) {
        fprintf(stderr, "inclino-device: cannot create a pseudo-terminal: %s\n", strerror(errno));
        return -1;
    }
    /* Hold the slave open: the pty then survives clients coming and going,
     * and raw mode is set once (no echo, no line editing, no CR/LF mapping). */
    s_slave = open(name, O_RDWR | O_NOCTTY);
    if (s_slave < 0 || tcgetattr(s_slave, &t) != 0) {
        fprintf(stderr, "inclino-device: cannot open %s: %s\n", name, strerror(errno));
        return -1;
    }
    t.c_iflag &= (tcflag_t) ~(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON);
    t.c_oflag &= (tcflag_t)~OPOST;
    t.c_lflag &= (tcflag_t) ~(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
    t.c_cflag &= (tcflag_t) ~(CSIZE | PARENB);
    t.c_cflag |= CS8;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    if (tcsetattr(s_slave, TCSANOW, &t) != 0) {
        fprintf(stderr, "inclino-device: cannot set raw mode on %s: %s\n", name, strerror(errno));
        return -1;
    }
    (void)fcntl(s_master, F_SETFL, fcntl(s_master, F_GETFL) | O_NONBLOCK);
    if (link_path != NULL) {
        (void)unlink(link_path);
        if (symlink(name, link_path) != 0) {
            fprintf(stderr, "inclino-device: cannot link %s -> %s: %s\n", link_path, name,
                    strerror(errno));
            return -1;
        }
    }
    printf("inclino-device: terminal on %s\n", name);
    (void)fflush(stdout);
    return 0;
}

static const char *need_arg(int argc, char **argv, int *i)
{
    if (*i + 1 >= argc) {
        fprintf(stderr, "inclino-device: option %s needs a value\n", argv[*i]);
        exit(2);
    }
    *i += 1;
    return argv[*i];
}

int main(int argc, char **argv)
{
    char err[512];
    const char *scenario = NULL;
    const char *eeprom = NULL;
    const char *link_path = NULL;
    bool loop = true;
    bool usb = true;
    bool charging = false;
    uint16_t battery_mv = 3900U;
    int i;

    hal_host_reset();
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--scenario") == 0) {
            scenario = need_arg(argc, argv, &i);
        } else if (strcmp(a, "--scenario-end") == 0) {
            const char *m = need_arg(argc, argv, &i);
            if (strcmp(m, "loop") != 0 && strcmp(m, "hold") != 0) {
                fprintf(stderr, "inclino-device: --scenario-end: '%s' is not loop or hold\n", m);
                return 2;
            }
            loop = strcmp(m, "loop") == 0;
        } else if (strcmp(a, "--eeprom") == 0) {
            eeprom = need_arg(argc, argv, &i);
        } else if (strcmp(a, "--realtime") == 0) {
            s_speed = 1.0;
        } else if (strcmp(a, "--speed") == 0) {
            const char *v = need_arg(argc, argv, &i);
            s_speed = strtod(v, NULL);
            if (!(s_speed > 0.0)) {
                fprintf(stderr, "inclino-device: --speed: '%s' is not a positive number\n", v);
                return 2;
            }
        } else if (strcmp(a, "--usb") == 0 || strcmp(a, "--charging") == 0) {
            const char *v = need_arg(argc, argv, &i);
            bool bv;
            if (!parse_bool(v, &bv)) {
                fprintf(stderr, "inclino-device: %s: '%s' is not 0 or 1\n", a, v);
                return 2;
            }
            if (strcmp(a, "--usb") == 0) {
                usb = bv;
            } else {
                charging = bv;
            }
        } else if (strcmp(a, "--battery-mv") == 0) {
            const char *v = need_arg(argc, argv, &i);
            if (!parse_u16(v, &battery_mv)) {
                fprintf(stderr, "inclino-device: --battery-mv: '%s' is not 0..65535\n", v);
                return 2;
            }
        } else if (strcmp(a, "--fault") == 0) {
            char spec[128];
            char *dev;
            char *fault;
            char *n;
            (void)snprintf(spec, sizeof spec, "%s", need_arg(argc, argv, &i));
            dev = strtok(spec, ":");
            fault = strtok(NULL, ":");
            n = strtok(NULL, ":");
            if (dev == NULL || fault == NULL || !apply_fault(dev, fault, n, err, sizeof err)) {
                fprintf(stderr, "inclino-device: --fault %s: %s\n", argv[i],
                        dev == NULL || fault == NULL ? "expected DEV:FAULT[:N]" : err);
                return 2;
            }
        } else if (strcmp(a, "--link") == 0) {
            link_path = need_arg(argc, argv, &i);
        } else if (strcmp(a, "--trace-reads") == 0) {
            const char *path = need_arg(argc, argv, &i);
            FILE *f = fopen(path, "w");
            if (f == NULL) {
                fprintf(stderr, "inclino-device: --trace-reads %s: cannot write it\n", path);
                return 2;
            }
            hal_host_trace_reads(f);
        } else if (strcmp(a, "--max-sim-s") == 0) {
            s_max_sim_s = strtod(need_arg(argc, argv, &i), NULL);
        } else if (strcmp(a, "--start-paused") == 0) {
            s_started = false;
        } else if (strcmp(a, "--verbose") == 0) {
            s_verbose = true;
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else {
            fprintf(stderr, "inclino-device: unknown option '%s'\n", a);
            usage(stderr);
            return 2;
        }
    }
    if (scenario != NULL && !hal_host_scenario_load(scenario, err, sizeof err)) {
        fprintf(stderr, "inclino-device: %s\n", err);
        return 1;
    }
    hal_host_scenario_loop(loop);
    if (eeprom != NULL && !hal_host_eeprom_open(eeprom, err, sizeof err)) {
        fprintf(stderr, "inclino-device: %s\n", err);
        return 1;
    }
    hal_host_usb_set(usb);
    hal_host_charging_set(charging);
    hal_host_battery_mv_set(battery_mv);
    if (open_pty(link_path) != 0) {
        return 1;
    }
    (void)signal(SIGINT, on_signal);
    (void)signal(SIGTERM, on_signal);
    (void)signal(SIGPIPE, SIG_IGN);
    if (s_verbose) {
        fprintf(stderr, "inclino-device: scenario %s (%lu rows, %lu us), eeprom %s\n",
                scenario != NULL ? scenario : "(none)", (unsigned long)hal_host_scenario_rows(),
                (unsigned long)hal_host_scenario_period_us(), eeprom != NULL ? eeprom : "(memory)");
    }
    hal_host_set_idle_hook(idle_hook);
    hal_host_set_cdc_task_hook(cdc_task_hook);
    while (!s_started && !s_stop) {
        wait_io(100, false);
        read_control();
        if (!s_stdin_open) {
            s_started = true; /* nobody will ever say start */
        }
    }
    pace_restart();

    hal_init();
    app_init();
    while (!s_stop) {
        uint32_t ticks;
        uint64_t t_poll;
        pump();
        if (hal_host_cdc_tx_pending() > TX_HIGH_WATER) {
            wait_io(20, true); /* the reader lags: the world waits */
            continue;
        }
        ticks = hal_host_sample_ticks();
        t_poll = hal_host_time_ns();
        app_poll();
        if (hal_host_time_ns() - t_poll > s_max_poll_ns) {
            s_max_poll_ns = hal_host_time_ns() - t_poll;
        }
        advance(hal_host_sample_ticks() != ticks);
        if (s_speed == 0.0 && (hal_host_time_ns() % 50000000ULL) < STEP_NS) {
            wait_io(0, false); /* let the kernel breathe at full speed */
        }
        if (s_max_sim_s > 0.0 && (double)hal_host_time_ns() * 1e-9 >= s_max_sim_s) {
            break;
        }
    }
    pump();
    hal_host_eeprom_close();
    if (s_slave >= 0) {
        (void)close(s_slave);
    }
    if (link_path != NULL) {
        (void)unlink(link_path);
    }
    return 0;
}
