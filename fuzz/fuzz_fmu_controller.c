/*
 * fuzz_fmu_controller.c - the FMI 2.0 controller FMU (build/fmu/controller):
 * setReal/setInteger with any value reference and value, doStep with any time
 * and step, in and after initialization mode (fuzz_fmi2.h).
 * fuzz-args: -max_len=256
 */
#define FMU_RESOURCES NULL
#define FMU_KEEP_INSTANCE 0
#include "fuzz_fmi2.h"
