/*
 * fuzz_fmi2.h - the body of an FMI 2.0 co-simulation FMU harness, included by
 * fuzz_fmu_<name>.c after it defines FMU_GUID, FMU_RESOURCES (a file:// URI
 * or NULL) and FMU_KEEP_INSTANCE (1: instantiate once, fmi2Reset per input,
 * for an FMU whose instantiation reads files). mk/fuzz.mk passes the GUID
 * and the resource URI from the FMU that `inclino fmu` built (build/fmu).
 *
 * The input is a program: each op byte is followed by its operands, read
 * little-endian (a real is any 64-bit pattern: NaN, inf, subnormal, huge):
 *   0 vr real   fmi2SetReal        1 vr int32  fmi2SetInteger
 *   2 t h       fmi2DoStep (t, h)  3          fmi2GetReal of vr 0..95, GetInteger 0..23
 *   4           exit initialization mode (ops before it run in it)
 *   5           fmi2Reset, setup, enter initialization mode again
 * vr is one byte (0..255: most are no variable of the FMU, which must say so).
 * Checked: no memory error or undefined behaviour (ASan/UBSan: a NaN
 * reaching an integer conversion is one), every call returns an fmi2Status.
 */
#ifndef FUZZ_FMI2_H
#define FUZZ_FMI2_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fuzz_support.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void fz_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                      fmi2String category, fmi2String message, ...)
{
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    (void)message; /* the message itself may hold % conversions: not formatted */
}

static void *fz_alloc(size_t n, size_t size)
{
    return calloc(n, size);
}

static const fmi2CallbackFunctions k_fz_callbacks = {fz_logger, fz_alloc, free, NULL, NULL};

typedef struct {
    const uint8_t *p;
    size_t left;
} fz_reader_t;

static uint64_t fz_take(fz_reader_t *r, unsigned bytes)
{
    uint64_t v = 0u;
    unsigned i;
    for (i = 0u; i < bytes; i++) {
        uint64_t b = 0u;
        if (r->left > 0u) {
            b = *r->p++;
            r->left--;
        }
        v |= b << (8u * i);
    }
    return v;
}

static double fz_real(fz_reader_t *r)
{
    const uint64_t bits = fz_take(r, 8u);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

static void fz_status(fmi2Status st)
{
    FUZZ_CHECK(st == fmi2OK || st == fmi2Warning || st == fmi2Discard || st == fmi2Error ||
                   st == fmi2Fatal || st == fmi2Pending,
               "an FMI call returned no fmi2Status");
}

static fmi2Component fz_instance;

static void fz_start(fmi2Component c)
{
    fz_status(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    fz_status(fmi2EnterInitializationMode(c));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_reader_t r = {data, size};
    fmi2Component c = fz_instance;
    if (c == NULL) {
        c = fmi2Instantiate("fuzz", fmi2CoSimulation, FMU_GUID, FMU_RESOURCES, &k_fz_callbacks,
                            fmi2False, fmi2False);
        FUZZ_CHECK(c != NULL, "fmi2Instantiate failed");
        if (FMU_KEEP_INSTANCE) {
            fz_instance = c;
        }
    } else {
        fz_status(fmi2Reset(c));
    }
    fz_start(c);
    while (r.left > 0u) {
        const uint8_t op = (uint8_t)(fz_take(&r, 1u) % 6u);
        if (op == 0u) {
            const fmi2ValueReference vr = (fmi2ValueReference)fz_take(&r, 1u);
            const fmi2Real v = fz_real(&r);
            fz_status(fmi2SetReal(c, &vr, 1u, &v));
        } else if (op == 1u) {
            const fmi2ValueReference vr = (fmi2ValueReference)fz_take(&r, 1u);
            const uint32_t u = (uint32_t)fz_take(&r, 4u);
            fmi2Integer v;
            memcpy(&v, &u, sizeof v);
            fz_status(fmi2SetInteger(c, &vr, 1u, &v));
        } else if (op == 2u) {
            const fmi2Real t = fz_real(&r);
            const fmi2Real h = fz_real(&r);
            fz_status(fmi2DoStep(c, t, h, fmi2True));
        } else if (op == 3u) {
            fmi2ValueReference vr;
            for (vr = 0u; vr < 96u; vr++) {
                fmi2Real x;
                fz_status(fmi2GetReal(c, &vr, 1u, &x));
            }
            for (vr = 0u; vr < 24u; vr++) {
                fmi2Integer n;
                fz_status(fmi2GetInteger(c, &vr, 1u, &n));
            }
        } else if (op == 4u) {
            fz_status(fmi2ExitInitializationMode(c));
        } else {
            fz_status(fmi2Reset(c));
            fz_start(c);
        }
    }
    fz_status(fmi2Terminate(c));
    if (!FMU_KEEP_INSTANCE) {
        fmi2FreeInstance(c);
    }
    return 0;
}

#endif /* FUZZ_FMI2_H */
