/*
 * fuzz_fmu_plant.c - the FMI 2.0 plant FMU of the smoke scenario
 * (build/fmu/plant_smoke): parameters and steps as for the controller
 * (fuzz_fmi2.h); instantiated once (it reads its tables), reset per input.
 * fuzz-args: -max_len=256
 */
#define FMU_KEEP_INSTANCE 1
#include "fuzz_fmi2.h"
