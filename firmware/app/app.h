/*
 * app.h - the application entry points (both targets' main():
 *   hal_init(); app_init(); for (;;) app_poll();).
 *
 * Start-up (docs/device.md 3.1): sensors on and initialised, the sample timer at
 * 100 Hz, the EEPROM log opened, the stored calibration loaded (defaults
 * from generated/inc_defaults.h when absent or corrupt). Then
 *   USB attached -> terminal (app_terminal.h, app_cmd.h): a banner says
 *                   which parts answered and where the calibration came from;
 *   battery only -> gyro offsets at rest, then the compass (app_measure.h).
 * USB plugged in later switches to the terminal; USB pulled switches to
 * battery operation. On battery, a low battery (app_battery.h) turns the
 * sensors and LEDs off and enters low power; a wake-up with USB attached
 * restarts the terminal, a wake-up on a recovered battery restarts battery
 * operation.
 */
#ifndef APP_H
#define APP_H

void app_init(void); /* after hal_init(): sensors, stored calibration, mode from USB/battery */
void app_poll(void); /* one pass of the main loop; never blocks longer than one sample period */

/* --- state, for tests and the host's virtual device ------------------------ */
typedef enum {
    APP_STATE_TERMINAL = 0, /* USB: terminal commands */
    APP_STATE_BATTERY, /* battery: rest calibration, then the modes */
    APP_STATE_LOW_POWER /* battery low: sensors off */
} app_state_t;

app_state_t app_state(void);

#endif /* APP_H */
