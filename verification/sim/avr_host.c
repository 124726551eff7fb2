/*
 * avr_host.c - level L3 host: runs the batch server (templates/verify/avr_server.c.j2,
 * built for the ATmega1284P) in simavr and exchanges batches with
 * verification/l3.py over stdin/stdout.
 *
 *   avr_host SERVER.elf [BUDGET_PER_RECORD [READY_BUDGET]]
 *
 * Frames, both ways: a u32 payload length, then the payload (little-endian).
 *   hello  (host -> py, once): "IL3H", u16 version, u16 command block address,
 *          u16 params capacity, u16 state capacity, u16 io capacity,
 *          u32 measurement overhead (cycles), u64 cycles to the ready state.
 *   request (py -> host): u8 op (0 quit, 1 batch); for a batch: u8 instance,
 *          u16 count, u16 in_size, u16 out_size, u16 params_size, u16 state_size,
 *          then params, state and count input records.
 *   reply  (host -> py): u8 status, u8 0, u16 count, count output records, the
 *          final state, u32 calls, u32 min, u32 max, u64 sum (cycles per step call,
 *          the overhead subtracted), u16 stack bytes, u16 stack bytes at the calls
 *          (RAMEND - SP at the deepest START marker), then calls x u32 (each call's
 *          cycles).
 *
 * Stack: before each batch the free SRAM between the end of .bss and the
 * stack pointer is painted; after it, the deepest byte changed gives the
 * stack the program used (main's frame included). A batch that reaches the
 * end of .bss is reported as a stack overflow. The stack pointer is also read
 * at every START marker: the stack in use at the call site, so the stack of
 * the call itself (return address, frames of the callee and everything it
 * calls) is the first figure less the second.
 *
 * The server writes markers to GPIOR0 (START/END around each step call,
 * READY once, DONE after each batch); a write callback on GPIOR0 reads the
 * core's cycle counter. Exit status: 0 after a quit request or end of input
 * at a frame boundary; 2 bad frame or bad arguments; 3 the server never got
 * ready or its command block is not as expected; 4 the server crashed,
 * reset or did not finish a batch within its cycle budget; 5 I/O error.
 * Every failure is explained on stderr. simavr's own messages go to stderr.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>

#define MCU "atmega1284p"
#define FREQUENCY 16000000u
#define GPIOR0_DATA 0x3Eu /* data-space addresses on the ATmega1284P */
#define GPIOR1_DATA 0x4Au
#define GPIOR2_DATA 0x4Bu

#define VERSION 1u
#define MARK_START 1u
#define MARK_END 2u
#define MARK_READY 0xA5u
#define MARK_DONE 0x5Au

/* command block header offsets (templates/verify/avr_server.c.j2, l3_cmd_t) */
#define OFF_MAGIC 0u
#define OFF_VERSION 4u
#define OFF_GO 5u
#define OFF_STATUS 6u
#define OFF_INSTANCE 7u
#define OFF_COUNT 8u
#define OFF_IN_SIZE 10u
#define OFF_OUT_SIZE 12u
#define OFF_PARAMS_SIZE 14u
#define OFF_STATE_SIZE 16u
#define OFF_PARAMS_OFF 18u
#define OFF_PARAMS_CAP 20u
#define OFF_STATE_OFF 22u
#define OFF_STATE_CAP 24u
#define OFF_IO_OFF 26u
#define OFF_IO_CAP 28u
#define HEADER_SIZE 30u

#define REQ_HEADER 12u
#define DATA_START 0x100u /* first SRAM byte (.data) on the ATmega1284P */
#define PAINT 0xC5u

enum { EXIT_FRAME = 2, EXIT_READY = 3, EXIT_AVR = 4, EXIT_IO = 5 };

typedef struct {
    int phase;            /* 0 start-up, 1 idle, 2 batch */
    int ready;
    int done;
    int bad;              /* an unexpected marker (value in bad_mark) */
    uint8_t bad_mark;
    int in_call;
    avr_cycle_count_t t0;
    uint32_t call_depth;  /* RAMEND - SP at the deepest START of the batch */
    uint32_t overhead;
    int have_overhead;
    uint32_t calls;
    uint32_t cap;
    uint32_t *cycles;
} marks_t;

static avr_t *avr;
static marks_t mk;

static void die(int code, const char *fmt, ...)
{
    va_list ap;
    fputs("avr_host: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(code);
}

static void to_stderr(struct avr_t *a, const int level, const char *fmt, va_list ap)
{
    (void)a;
    if (level <= LOG_WARNING) {
        vfprintf(stderr, fmt, ap);
    }
}

static void on_gpior0(struct avr_t *a, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)param;
    a->data[addr] = v;
    if (v == MARK_START) {
        if (mk.in_call) {
            mk.bad = 1;
            mk.bad_mark = v;
        }
        mk.in_call = 1;
        mk.t0 = a->cycle;
        {
            const uint32_t sp = (uint32_t)a->data[R_SPL] | ((uint32_t)a->data[R_SPH] << 8);
            const uint32_t depth = (uint32_t)a->ramend - sp;
            mk.call_depth = depth > mk.call_depth ? depth : mk.call_depth;
        }
    } else if (v == MARK_END) {
        uint64_t d;
        if (!mk.in_call) {
            mk.bad = 1;
            mk.bad_mark = v;
            return;
        }
        mk.in_call = 0;
        d = (uint64_t)(a->cycle - mk.t0);
        if (!mk.have_overhead) {
            mk.overhead = (uint32_t)d;
            mk.have_overhead = 1;
        } else if (mk.phase == 2 && mk.calls < mk.cap) {
            mk.cycles[mk.calls] = (uint32_t)(d - mk.overhead);
            mk.calls++;
        } else {
            mk.bad = 1;
            mk.bad_mark = v;
        }
    } else if (v == MARK_READY) {
        if (mk.phase != 0) {
            mk.bad = 1; /* a reset: the start-up code ran again */
            mk.bad_mark = v;
        }
        mk.ready = 1;
    } else if (v == MARK_DONE) {
        mk.done = 1;
    } else {
        mk.bad = 1;
        mk.bad_mark = v;
    }
}

static uint16_t get16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static void put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
}

static void put32(uint8_t *p, uint32_t v)
{
    put16(p, v & 0xFFFFu);
    put16(p + 2, v >> 16);
}

static void put64(uint8_t *p, uint64_t v)
{
    put32(p, (uint32_t)(v & 0xFFFFFFFFu));
    put32(p + 4, (uint32_t)(v >> 32));
}

/* reads n bytes; returns 0 on end of input before the first byte, else dies on a short read */
static int read_all(uint8_t *buf, size_t n, int eof_ok)
{
    size_t got = fread(buf, 1u, n, stdin);
    if (got == n) {
        return 1;
    }
    if (got == 0u && eof_ok && feof(stdin)) {
        return 0;
    }
    die(EXIT_FRAME, "bad frame: input ended after %zu of %zu bytes", got, n);
    return 0;
}

static void write_frame(const uint8_t *payload, size_t n)
{
    uint8_t len[4];
    put32(len, (uint32_t)n);
    if (fwrite(len, 1u, 4u, stdout) != 4u || fwrite(payload, 1u, n, stdout) != n ||
        fflush(stdout) != 0) {
        die(EXIT_IO, "cannot write to stdout");
    }
}

/* runs the core until *flag is set or the budget is spent */
static void run_until(const int *flag, avr_cycle_count_t budget, const char *what)
{
    const avr_cycle_count_t start = avr->cycle;
    while (!*flag) {
        const int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            die(state == cpu_Crashed ? EXIT_AVR : (mk.phase == 0 ? EXIT_READY : EXIT_AVR),
                "the AVR %s (pc 0x%05lx, cycle %llu) while %s",
                state == cpu_Crashed ? "crashed" : "stopped", (unsigned long)avr->pc,
                (unsigned long long)avr->cycle, what);
        }
        if (mk.bad) {
            die(mk.phase == 0 ? EXIT_READY : EXIT_AVR,
                "unexpected marker 0x%02x from the AVR (pc 0x%05lx) while %s%s", mk.bad_mark,
                (unsigned long)avr->pc, what,
                mk.bad_mark == MARK_READY ? ": it was reset" : "");
        }
        if (avr->cycle - start > budget) {
            die(mk.phase == 0 ? EXIT_READY : EXIT_AVR,
                "the AVR did not finish %s within %llu cycles (pc 0x%05lx): looping or hung",
                what, (unsigned long long)budget, (unsigned long)avr->pc);
        }
    }
}

int main(int argc, char **argv)
{
    elf_firmware_t fw;
    unsigned long long per_record = 2000000ull;
    unsigned long long ready_budget = 20000000ull;
    uint16_t base, params_off, params_cap, state_off, state_cap, io_off, io_cap;
    uint8_t *req;
    uint8_t *rep;
    size_t req_cap, rep_cap;
    uint8_t hello[26];
    uint32_t paint_lo;

    if (argc < 2 || argc > 4) {
        die(EXIT_FRAME, "usage: avr_host SERVER.elf [BUDGET_PER_RECORD [READY_BUDGET]]");
    }
    if (argc > 2) {
        per_record = strtoull(argv[2], NULL, 10);
    }
    if (argc > 3) {
        ready_budget = strtoull(argv[3], NULL, 10);
    }
    if (per_record == 0u || ready_budget == 0u) {
        die(EXIT_FRAME, "cycle budgets must be positive integers");
    }
    avr_global_logger_set(to_stderr);
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0) {
        die(EXIT_READY, "cannot read the firmware %s", argv[1]);
    }
    avr = avr_make_mcu_by_name(MCU);
    if (avr == NULL) {
        die(EXIT_READY, "simavr does not know the MCU %s", MCU);
    }
    if (avr_init(avr) != 0) {
        die(EXIT_READY, "avr_init failed");
    }
    avr->log = LOG_WARNING;
    fw.frequency = FREQUENCY;
    avr_load_firmware(avr, &fw);
    avr->frequency = FREQUENCY;
    avr_register_io_write(avr, GPIOR0_DATA, on_gpior0, NULL);

    run_until(&mk.ready, ready_budget, "starting up (never reached its ready state)");
    if (!mk.have_overhead) {
        die(EXIT_READY, "the AVR got ready without its calibration markers");
    }
    base = (uint16_t)(avr->data[GPIOR1_DATA] | (avr->data[GPIOR2_DATA] << 8));
    if ((uint32_t)base + HEADER_SIZE > (uint32_t)avr->ramend + 1u ||
        memcmp(&avr->data[base + OFF_MAGIC], "IL3S", 4u) != 0 ||
        avr->data[base + OFF_VERSION] != VERSION) {
        die(EXIT_READY, "no command block (magic IL3S, version %u) at the reported address 0x%04x",
            VERSION, base);
    }
    params_off = get16(&avr->data[base + OFF_PARAMS_OFF]);
    params_cap = get16(&avr->data[base + OFF_PARAMS_CAP]);
    state_off = get16(&avr->data[base + OFF_STATE_OFF]);
    state_cap = get16(&avr->data[base + OFF_STATE_CAP]);
    io_off = get16(&avr->data[base + OFF_IO_OFF]);
    io_cap = get16(&avr->data[base + OFF_IO_CAP]);
    if (params_off < HEADER_SIZE || state_off < params_off + params_cap ||
        io_off < state_off + state_cap ||
        (uint32_t)base + io_off + io_cap > (uint32_t)avr->ramend + 1u) {
        die(EXIT_READY, "the command block at 0x%04x has an inconsistent layout", base);
    }
    paint_lo = DATA_START + fw.datasize + fw.bsssize;
    if (paint_lo >= (uint32_t)avr->ramend) {
        die(EXIT_READY, "the program's .data and .bss (%lu bytes) fill the SRAM",
            (unsigned long)(fw.datasize + fw.bsssize));
    }
    mk.phase = 1;
    mk.cap = io_cap;
    mk.cycles = malloc(sizeof(uint32_t) * (size_t)io_cap);
    req_cap = REQ_HEADER + (size_t)params_cap + state_cap + io_cap;
    rep_cap = 4u + (size_t)io_cap + state_cap + 24u + 4u * (size_t)io_cap;
    req = malloc(req_cap);
    rep = malloc(rep_cap);
    if (mk.cycles == NULL || req == NULL || rep == NULL) {
        die(EXIT_IO, "out of memory");
    }

    memcpy(hello, "IL3H", 4u);
    put16(hello + 4, VERSION);
    put16(hello + 6, base);
    put16(hello + 8, params_cap);
    put16(hello + 10, state_cap);
    put16(hello + 12, io_cap);
    put32(hello + 14, mk.overhead);
    put64(hello + 18, (uint64_t)avr->cycle);
    write_frame(hello, sizeof hello);

    for (;;) {
        uint8_t lenb[4];
        uint32_t len;
        uint16_t count, in_size, out_size, params_size, state_size;
        uint32_t in_bytes, out_bytes, i, mn, mx, sp, a;
        uint64_t sum;
        uint8_t *p;
        size_t r;

        if (!read_all(lenb, 4u, 1)) {
            return 0; /* end of input */
        }
        len = (uint32_t)lenb[0] | ((uint32_t)lenb[1] << 8) | ((uint32_t)lenb[2] << 16) |
              ((uint32_t)lenb[3] << 24);
        if (len == 0u || len > req_cap) {
            die(EXIT_FRAME, "bad frame: payload length %lu (at most %zu)", (unsigned long)len,
                req_cap);
        }
        read_all(req, len, 0);
        if (req[0] == 0u && len == 1u) {
            return 0; /* quit */
        }
        if (req[0] != 1u || len < REQ_HEADER) {
            die(EXIT_FRAME, "bad frame: op %u with %lu bytes", req[0], (unsigned long)len);
        }
        count = get16(req + 2);
        in_size = get16(req + 4);
        out_size = get16(req + 6);
        params_size = get16(req + 8);
        state_size = get16(req + 10);
        in_bytes = (uint32_t)count * in_size;
        out_bytes = (uint32_t)count * out_size;
        if (params_size > params_cap || state_size > state_cap || in_size == 0u ||
            out_size == 0u || in_bytes + out_bytes > io_cap) {
            die(EXIT_FRAME,
                "bad frame: %u records of %u + %u bytes, params %u, state %u do not fit "
                "(io %u, params %u, state %u bytes)",
                count, in_size, out_size, params_size, state_size, io_cap, params_cap, state_cap);
        }
        if (len != REQ_HEADER + (uint32_t)params_size + state_size + in_bytes) {
            die(EXIT_FRAME, "bad frame: payload of %lu bytes, the header implies %lu",
                (unsigned long)len,
                (unsigned long)(REQ_HEADER + (uint32_t)params_size + state_size + in_bytes));
        }
        avr->data[base + OFF_INSTANCE] = req[1];
        put16(&avr->data[base + OFF_COUNT], count);
        put16(&avr->data[base + OFF_IN_SIZE], in_size);
        put16(&avr->data[base + OFF_OUT_SIZE], out_size);
        put16(&avr->data[base + OFF_PARAMS_SIZE], params_size);
        put16(&avr->data[base + OFF_STATE_SIZE], state_size);
        p = req + REQ_HEADER;
        memcpy(&avr->data[base + params_off], p, params_size);
        p += params_size;
        memcpy(&avr->data[base + state_off], p, state_size);
        p += state_size;
        memcpy(&avr->data[base + io_off], p, in_bytes);
        sp = (uint32_t)avr->data[R_SPL] | ((uint32_t)avr->data[R_SPH] << 8);
        if (sp > paint_lo) {
            memset(&avr->data[paint_lo], PAINT, sp - paint_lo);
        }
        mk.calls = 0u;
        mk.call_depth = 0u;
        mk.done = 0;
        mk.phase = 2;
        avr->data[base + OFF_GO] = 1u;
        run_until(&mk.done, (avr_cycle_count_t)per_record * (count + 1u), "a batch");
        mk.phase = 1;
        if (avr->data[base + OFF_GO] != 0u) {
            die(EXIT_AVR, "the AVR signalled done without clearing go");
        }

        for (a = paint_lo; a < sp && avr->data[a] == PAINT; ++a) {
        }
        if (a == paint_lo) {
            die(EXIT_AVR, "stack overflow: the stack reached the end of .bss (0x%04lx)",
                (unsigned long)paint_lo);
        }
        rep[0] = avr->data[base + OFF_STATUS];
        rep[1] = 0u;
        put16(rep + 2, count);
        r = 4u;
        if (rep[0] == 0u) {
            if (mk.calls != count) {
                die(EXIT_AVR, "%lu step calls measured for %u records", (unsigned long)mk.calls,
                    count);
            }
            memcpy(rep + r, &avr->data[base + io_off + in_bytes], out_bytes);
            r += out_bytes;
            memcpy(rep + r, &avr->data[base + state_off], state_size);
            r += state_size;
        }
        mn = UINT32_MAX;
        mx = 0u;
        sum = 0u;
        for (i = 0u; i < mk.calls; ++i) {
            const uint32_t c = mk.cycles[i];
            mn = c < mn ? c : mn;
            mx = c > mx ? c : mx;
            sum += c;
        }
        put32(rep + r, mk.calls);
        put32(rep + r + 4u, mk.calls ? mn : 0u);
        put32(rep + r + 8u, mx);
        put64(rep + r + 12u, sum);
        put16(rep + r + 20u, (uint32_t)avr->ramend + 1u - a);
        put16(rep + r + 22u, mk.call_depth);
        r += 24u;
        for (i = 0u; i < mk.calls; ++i) {
            put32(rep + r, mk.cycles[i]);
            r += 4u;
        }
        write_frame(rep, r);
    }
}
