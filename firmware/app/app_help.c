/* app_help.c - one line of purpose per terminal command (see app_help.h). */
#include "app_help.h"

#include <stddef.h>

typedef struct {
    char letter;
    const char *purpose;
} help_t;

static const help_t k_help[] = {
    {'a', "MMC hard-iron offsets (1.11) from 500 samples of one full turn; stores"},
    {'b', "MMC soft-iron scales x y (1.19)..(1.21) from one full turn; stores"},
    {'c', "MMC raw and hard-iron corrected counts (1.12); 500 samples"},
    {'d', "MMC calibrated counts (1.12) (1.22); 500 samples"},
    {'e', "MMC compass stream: calibrated x y and azimuth (2.12); e again stops"},
    {'f', "BM hard-iron offsets (1.11) from one full turn; stores"},
    {'g', "BM soft-iron scales x y (1.19)..(1.21) from one full turn; stores"},
    {'h', "BM raw and hard-iron corrected counts (1.12); 500 samples"},
    {'i', "BM calibrated counts (1.12) (1.22); 500 samples"},
    {'j', "BM compass stream: calibrated x y and azimuth (2.12); j again stops"},
    {'k', "accel and gyro offsets (1.4) (1.8) from 500 samples at rest; stores"},
    {'l', "IMU raw and calibrated counts (1.5) (1.9); 500 samples"},
    {'m', "tilt stream (2.7) from the calibrated accel; m again stops"},
    {'n', "azimuth stream: filter (4.8) MMC (2.12) gyro (2.9) (2.10); n again stops"},
    {'o', "read the EEPROM log: records torn_skipped and fill"},
    {'p', "erase the EEPROM log (the calibration is written back)"},
    {'s', "print the calibration in use and where it comes from"},
    {'r', "reset the stored calibration to the generated defaults"},
    {'?', "this list"},
};

const char *app_help_purpose(char c)
{
    size_t i;
    for (i = 0u; i < sizeof k_help / sizeof k_help[0]; i++) {
        if (k_help[i].letter == c) {
            return k_help[i].purpose;
        }
    }
    return "";
}
