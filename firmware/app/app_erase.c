/* app_erase.c - `p` in steps (see app_erase.h). */
#include "app_erase.h"

#include "app_log.h"

uint16_t app_erase_steps(const app_cal_t *keep)
{
    return (uint16_t)(APP_LOG_ERASE_STEPS + app_calstore_erase_steps(keep));
}

bool app_erase_step_is_calibration(uint16_t step)
{
    return step >= APP_LOG_ERASE_STEPS;
}

drv_status_t app_erase_step(uint16_t step, const app_cal_t *keep)
{
    if (step < APP_LOG_ERASE_STEPS) {
        return app_log_erase_step(step);
    }
    return app_calstore_erase_step((uint16_t)(step - APP_LOG_ERASE_STEPS), keep);
}
