/*
 * app_battery.h - battery voltage, low-battery decision, charger state.
 *
 * The battery reaches the ADC through the divider R8/R10 (docs/device.md 2):
 *   V_adc = V_bat * R10 / (R8 + R10),  V_bat = V_adc * APP_BATTERY_DIVIDER_RATIO.
 * docs/device.md 2 does not give the resistor values. The ratio must be above
 * 4.26 V / 3.3 V = 1.29 for a full cell to stay inside the 3.3 V ADC range;
 * APP_BATTERY_DIVIDER_NUM / _DEN = 2 / 1 assumes R8 = R10 (unconfirmed:
 * read R8 and R10 off the board and change only this constant).
 * The ADC is 12-bit with full scale = the 3.3 V reference (hal.h):
 *   V_bat_mV = adc * 3300 * NUM / (4095 * DEN), integer arithmetic.
 * Low battery: below APP_BATTERY_LOW_MV (3.0 V, docs/device.md 2) for
 * APP_BATTERY_LOW_CONFIRM consecutive checks (one check per
 * APP_BATTERY_CHECK_MS), so one noisy conversion does not switch off.
 */
#ifndef APP_BATTERY_H
#define APP_BATTERY_H

#include <stdbool.h>
#include <stdint.h>

#define APP_BATTERY_DIVIDER_NUM 2u /* unconfirmed: R8 = R10 assumed */
#define APP_BATTERY_DIVIDER_DEN 1u
#define APP_BATTERY_VREF_MV 3300u
#define APP_BATTERY_ADC_FULL 4095u
#define APP_BATTERY_LOW_MV 3000u
#define APP_BATTERY_LOW_CONFIRM 3u
#define APP_BATTERY_CHECK_MS 1000u

typedef struct {
    uint8_t low_count; /* consecutive checks below the threshold */
    uint16_t last_mv;
} app_battery_t;

/* Battery millivolts from a 12-bit conversion (values above 4095 clamp). */
uint16_t app_battery_mv_from_adc(uint16_t adc);
void app_battery_init(app_battery_t *b);
/* One check with a fresh conversion in mV; true once the battery is low
 * (APP_BATTERY_LOW_CONFIRM checks in a row under APP_BATTERY_LOW_MV). */
bool app_battery_check(app_battery_t *b, uint16_t mv);
/* MCP73832 STAT low = charging (through hal_charger_charging). */
bool app_battery_charging(void);

#endif /* APP_BATTERY_H */
