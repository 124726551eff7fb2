/*
 * app_modes.h - the battery-mode button and LED state machine (docs/device.md 3.3).
 *
 * compass (green) -> gyro azimuth (red) -> tilt (blue) -> compass ...
 * The raw button level is debounced in time: a level counts only after it
 * stayed the same for APP_BUTTON_DEBOUNCE_MS (from hal_millis, wrap-safe);
 * each debounced press (released -> pressed) advances the mode once, so
 * contact bounce and holding the button do not skip modes.
 */
#ifndef APP_MODES_H
#define APP_MODES_H

#include <stdbool.h>
#include <stdint.h>

#include "hal.h"

#define APP_BUTTON_DEBOUNCE_MS 30u

typedef enum {
    APP_MODE_COMPASS = 1, /* = APP_LOG_TYPE_COMPASS */
    APP_MODE_GYRO_AZIMUTH = 2, /* = APP_LOG_TYPE_GYRO_AZIMUTH */
    APP_MODE_TILT = 3 /* = APP_LOG_TYPE_TILT */
} app_mode_t;

typedef struct {
    app_mode_t mode;
    bool stable_down; /* the debounced level */
    bool raw_down; /* the last raw level seen */
    uint32_t raw_since_ms; /* when raw_down last changed */
} app_modes_t;

void app_modes_init(app_modes_t *m, bool raw_down, uint32_t now_ms);
/* Feed the raw level; true when a debounced press changed the mode. */
bool app_modes_update(app_modes_t *m, bool raw_down, uint32_t now_ms);
app_mode_t app_modes_next(app_mode_t mode);
hal_led_t app_modes_led(app_mode_t mode);
const char *app_modes_name(app_mode_t mode);

#endif /* APP_MODES_H */
