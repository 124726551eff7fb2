/*
 * hal_pic24.c - hal.h on the PIC24FJ64GU202 (XC16), register level:
 * clock, pins and Peripheral Pin Select, SPI1, ADC1, Timer1 (millisecond
 * tick), Timer2 (sample rate), INT1 (IMU data ready), GPIO, Sleep.
 * I2C1 is in hal_pic24_i2c.c, USB CDC in hal_pic24_usb_cdc.c, the
 * configuration words in hal_pic24_config.c; pins in hal_pic24_pins.h.
 *
 * Registers and bits are named as in the PIC24FJ64GU205 family datasheet
 * and the family reference manuals (Oscillator, I/O Ports with PPS, Serial
 * Peripheral Interface with audio codec support, 12-bit A/D converter,
 * Timers, Interrupts, Power-Saving Features).
 */
#include "hal.h"

#include "hal_pic24_calc.h"
#include "hal_pic24_internal.h"
#include "hal_pic24_pins.h"
#include "hal_pic24_regs.h"

/* --- state shared with the interrupt handlers ----------------------------- */
static volatile uint32_t s_millis; /* Timer1 */
static volatile uint8_t s_samples_pending; /* Timer2, saturates at 255 */
static volatile uint16_t s_sample_post; /* Timer2 periods left in this tick */
static uint16_t s_sample_postscale = 1u;
static volatile bool s_int1_edge; /* INT1 rising edge since last read */

/* --- conditions for hal_pic24_wait_until() (bounded waits) --------------- */
static bool pll_locked(void)
{
    return OSCCONbits.LOCK != 0u;
}
static bool spi_tx_free(void)
{
    return SPI1STATLbits.SPITBF == 0u;
}
static bool spi_rx_full(void)
{
    return SPI1STATLbits.SPIRBF != 0u;
}
static bool adc_done(void)
{
    return AD1CON1bits.DONE != 0u;
}

/* --- clock ---------------------------------------------------------------------- */
static void clock_init(void)
{
    /* FNOSC = FRCPLL, PLLMODE = PLL96DIV2 come from the configuration words;
     * here: no divider between the PLL and the CPU (CPDIV 1:1 = 32 MHz), no
     * doze, FRC postscaler 1:1. */
    CLKDIVbits.ROI = 0u;
    CLKDIVbits.DOZEN = 0u;
    CLKDIVbits.RCDIV = 0u;
    CLKDIVbits.CPDIV = 0u;
    /* FRC self-tune against the USB start-of-frame packets, for the USB
     * clock tolerance without a crystal (STSRC = 1: USB, STEN = 1). */
    OSCTUNbits.STSRC = 1u;
    OSCTUNbits.STEN = 1u;
    /* the PLL locks within a few ms after reset; bounded, not forever */
    (void)hal_pic24_wait_until(pll_locked);
}

/* --- pins and PPS --------------------------------------------------------------- */
static void pins_init(void)
{
    /* outputs, inactive first: LEDs off, IMU chip select high, sensors off */
    HAL_PIN_LOW(HAL_PIN_LED_GREEN);
    HAL_PIN_LOW(HAL_PIN_LED_RED);
    HAL_PIN_LOW(HAL_PIN_LED_BLUE);
    HAL_PIN_HIGH(HAL_PIN_IMU_CS);
    HAL_PIN_LOW(HAL_PIN_SENSOR_PWR);
    HAL_PIN_LOW(HAL_PIN_SPI1_SCK);
    HAL_PIN_LOW(HAL_PIN_SPI1_SDO);

    HAL_PIN_DIGITAL(HAL_PIN_LED_GREEN);
    HAL_PIN_DIGITAL(HAL_PIN_LED_RED);
    HAL_PIN_DIGITAL(HAL_PIN_LED_BLUE);
    HAL_PIN_DIGITAL(HAL_PIN_IMU_CS);
    HAL_PIN_DIGITAL(HAL_PIN_SENSOR_PWR);
    HAL_PIN_DIGITAL(HAL_PIN_SPI1_SCK);
    HAL_PIN_DIGITAL(HAL_PIN_SPI1_SDO);
    HAL_PIN_DIGITAL(HAL_PIN_SPI1_SDI);
    HAL_PIN_DIGITAL(HAL_PIN_IMU_INT1);
    HAL_PIN_DIGITAL(HAL_PIN_BM_DRDY);
    HAL_PIN_DIGITAL(HAL_PIN_BUTTON);
    HAL_PIN_DIGITAL(HAL_PIN_CHG_STAT);
    HAL_PIN_DIGITAL(HAL_PIN_USB_VBUS);
    HAL_PIN_DIGITAL(HAL_PIN_I2C1_SCL);
    HAL_PIN_DIGITAL(HAL_PIN_I2C1_SDA);
    HAL_PIN_ANALOG(HAL_PIN_VBAT);

    HAL_PIN_OUTPUT(HAL_PIN_LED_GREEN);
    HAL_PIN_OUTPUT(HAL_PIN_LED_RED);
    HAL_PIN_OUTPUT(HAL_PIN_LED_BLUE);
    HAL_PIN_OUTPUT(HAL_PIN_IMU_CS);
    HAL_PIN_OUTPUT(HAL_PIN_SENSOR_PWR);
    HAL_PIN_OUTPUT(HAL_PIN_SPI1_SCK);
    HAL_PIN_OUTPUT(HAL_PIN_SPI1_SDO);
    HAL_PIN_INPUT(HAL_PIN_SPI1_SDI);
    HAL_PIN_INPUT(HAL_PIN_IMU_INT1);
    HAL_PIN_INPUT(HAL_PIN_BM_DRDY);
    HAL_PIN_INPUT(HAL_PIN_BUTTON);
    HAL_PIN_INPUT(HAL_PIN_CHG_STAT);
    HAL_PIN_INPUT(HAL_PIN_USB_VBUS);
    HAL_PIN_INPUT(HAL_PIN_VBAT);
    HAL_PIN_INPUT(HAL_PIN_I2C1_SCL); /* the I2C module drives them once enabled */
    HAL_PIN_INPUT(HAL_PIN_I2C1_SDA);

    /* the button pulls to ground; MCP73832 STAT is open drain */
    HAL_PIN_PULLUP(HAL_PIN_BUTTON);
    HAL_PIN_PULLUP(HAL_PIN_CHG_STAT);

    /* Peripheral Pin Select: unlock (IOLOCK = 0), map, lock again. With
     * IOL1WAY = ON this is the one reconfiguration allowed until reset. */
    __builtin_write_OSCCONL((uint8_t)(OSCCON & (uint16_t)~HAL_PIC24_OSCCON_IOLOCK));
    RPINR20bits.SDI1R = HAL_PIC24_RP_SPI1_SDI;
    /* SCK1 input mapped to the same pin as SCK1OUT (needed in slave mode
     * only; harmless and recommended for master mode) */
    RPINR20bits.SCK1R = HAL_PIC24_RP_SPI1_SCK;
    RPOR7bits.RP14R = HAL_PIC24_PPS_OUT_SDO1; /* HAL_PIC24_RP_SPI1_SDO = 14 */
    RPOR7bits.RP15R = HAL_PIC24_PPS_OUT_SCK1OUT; /* HAL_PIC24_RP_SPI1_SCK = 15 */
    RPINR0bits.INT1R = HAL_PIC24_RP_IMU_INT1;
    RPINR1bits.INT2R = HAL_PIC24_RP_BUTTON;
    __builtin_write_OSCCONL((uint8_t)(OSCCON | HAL_PIC24_OSCCON_IOLOCK));
}

/* --- SPI1: master, mode 0 (CKP = 0 idle low, CKE = 1: output changes on the
 * active-to-idle edge, so the IMU samples on the rising edge), 8 bit, standard
 * (non-enhanced) buffer, FCY as the clock ---------------------------------------- */
static void spi_init(void)
{
    uint16_t brg = 1u;

    SPI1CON1Lbits.SPIEN = 0u;
    SPI1CON1H = 0u; /* no audio, no framing */
    SPI1CON2L = 0u; /* word length from MODE32/MODE16 */
    SPI1STATLbits.SPIROV = 0u;
    (void)hal_pic24_spi_brg(HAL_PIC24_FCY_HZ, HAL_PIC24_SPI_MAX_HZ, &brg);
    SPI1BRGL = brg;
    SPI1CON1Lbits.MODE32 = 0u;
    SPI1CON1Lbits.MODE16 = 0u;
    SPI1CON1Lbits.ENHBUF = 0u;
    SPI1CON1Lbits.MCLKEN = 0u;
    SPI1CON1Lbits.SSEN = 0u;
    SPI1CON1Lbits.DISSDI = 0u;
    SPI1CON1Lbits.DISSDO = 0u;
    SPI1CON1Lbits.DISSCK = 0u;
    SPI1CON1Lbits.SMP = 0u;
    SPI1CON1Lbits.CKP = 0u;
    SPI1CON1Lbits.CKE = 1u;
    SPI1CON1Lbits.MSTEN = 1u;
    SPI1CON1Lbits.SPIEN = 1u;
}

hal_status_t hal_spi_transfer(const uint8_t *tx, uint8_t *rx, uint16_t len)
{
    hal_status_t st = HAL_OK;
    uint16_t i;

    if (SPI1STATLbits.SPIRBF != 0u) {
        (void)SPI1BUFL; /* a stale byte from before */
    }
    SPI1STATLbits.SPIROV = 0u;
    HAL_PIN_LOW(HAL_PIN_IMU_CS);
    for (i = 0u; i < len; ++i) {
        if (!hal_pic24_wait_until(spi_tx_free)) {
            st = HAL_TIMEOUT;
            break;
        }
        SPI1BUFL = tx[i];
        if (!hal_pic24_wait_until(spi_rx_full)) {
            st = HAL_TIMEOUT;
            break;
        }
        rx[i] = (uint8_t)(SPI1BUFL & 0xFFu); /* tx may equal rx: tx[i] was read first */
        if (SPI1STATLbits.SPIROV != 0u) {
            SPI1STATLbits.SPIROV = 0u;
            st = HAL_BUS_ERROR;
            break;
        }
    }
    HAL_PIN_HIGH(HAL_PIN_IMU_CS);
    return st;
}

/* --- ADC1: 12-bit, AVDD/AVSS reference, one channel, auto-convert -------------- */
static void adc_init(void)
{
    AD1CON1bits.ADON = 0u;
    AD1CON1bits.MODE12 = 1u;
    AD1CON1bits.FORM = 0u; /* unsigned integer, right justified */
    AD1CON1bits.SSRC = HAL_PIC24_ADC_SSRC_AUTO;
    AD1CON1bits.ASAM = 0u; /* sampling starts when SAMP is set */
    AD1CON2bits.PVCFG = 0u; /* AVDD */
    AD1CON2bits.NVCFG0 = 0u; /* AVSS */
    AD1CON2bits.CSCNA = 0u;
    AD1CON2bits.SMPI = 0u; /* done after every conversion */
    AD1CON2bits.BUFM = 0u;
    AD1CON2bits.ALTS = 0u;
    AD1CON3bits.ADRC = 0u; /* clock from TCY */
    AD1CON3bits.SAMC = HAL_PIC24_ADC_SAMC;
    AD1CON3bits.ADCS = HAL_PIC24_ADC_ADCS;
    AD1CHSbits.CH0NA = 0u; /* negative input AVSS */
    AD1CHSbits.CH0SA = HAL_PIC24_AN_VBAT;
    AD1CON1bits.ADON = 1u;
}

uint16_t hal_adc_battery(void)
{
    uint32_t sum = 0u;
    uint8_t i;

    if (AD1CON1bits.ADON == 0u) {
        adc_init();
        hal_delay_us(20u); /* ADC start-up after ADON */
    }
    AD1CHSbits.CH0SA = HAL_PIC24_AN_VBAT;
    for (i = 0u; i < HAL_PIC24_ADC_SAMPLES; ++i) {
        AD1CON1bits.DONE = 0u;
        AD1CON1bits.SAMP = 1u; /* SAMC TAD later the conversion starts by itself */
        if (!hal_pic24_wait_until(adc_done)) {
            /* A converter that never finishes reads as an empty battery: the
             * application then switches off, the safe side for the LiPo. */
            return 0u;
        }
        sum += (uint16_t)(ADC1BUF0 & HAL_PIC24_ADC_FULL_SCALE);
    }
    return (uint16_t)((sum + HAL_PIC24_ADC_SAMPLES / 2u) / HAL_PIC24_ADC_SAMPLES);
}

/* --- Timer1: the millisecond tick ------------------------------------------------- */
static void timer_apply(uint8_t timer, const hal_pic24_timer_cfg_t *cfg)
{
    if (timer == 1u) {
        T1CONbits.TON = 0u;
        T1CONbits.TCS = 0u; /* FCY */
        T1CONbits.TGATE = 0u;
        T1CONbits.TSIDL = 0u;
        T1CONbits.TCKPS = (uint8_t)(cfg->tckps & 3u);
        TMR1 = 0u;
        PR1 = cfg->pr;
    } else {
        T2CONbits.TON = 0u;
        T2CONbits.T32 = 0u; /* 16-bit, independent of Timer3 */
        T2CONbits.TCS = 0u;
        T2CONbits.TGATE = 0u;
        T2CONbits.TSIDL = 0u;
        T2CONbits.TCKPS = (uint8_t)(cfg->tckps & 3u);
        TMR2 = 0u;
        PR2 = cfg->pr;
    }
}

static void tick_init(void)
{
    hal_pic24_timer_cfg_t cfg = {0u, 15999u, 1u}; /* 1 ms at 16 MHz */

    (void)hal_pic24_timer_cfg(HAL_PIC24_FCY_HZ, HAL_PIC24_TICK_US, &cfg);
    timer_apply(1u, &cfg);
    s_millis = 0u;
    IPC0bits.T1IP = HAL_PIC24_IPL_TICK;
    IFS0bits.T1IF = 0u;
    IEC0bits.T1IE = 1u;
    T1CONbits.TON = 1u;
}

HAL_PIC24_ISR(_T1Interrupt)
{
    IFS0bits.T1IF = 0u;
    s_millis = s_millis + 1u;
}

uint32_t hal_millis(void)
{
    uint32_t ms;

    /* a 32-bit read is two 16-bit reads on this core: keep the tick out */
    IEC0bits.T1IE = 0u;
    ms = s_millis;
    IEC0bits.T1IE = 1u;
    return ms;
}

uint32_t hal_micros(void)
{
    uint32_t ms;
    uint16_t t;

    IEC0bits.T1IE = 0u;
    ms = s_millis;
    t = TMR1;
    if (IFS0bits.T1IF != 0u) {
        /* the tick fell due while its interrupt was held off: count it here */
        ms = ms + 1u;
        t = TMR1;
    }
    IEC0bits.T1IE = 1u;
    /* TMR1 counts 0..PR1 over one tick of HAL_PIC24_TICK_US */
    return (uint32_t)(ms * (uint32_t)HAL_PIC24_TICK_US +
                      ((uint32_t)t * (uint32_t)HAL_PIC24_TICK_US) / ((uint32_t)PR1 + 1u));
}

void hal_delay_us(uint16_t us)
{
    if (us != 0u) {
        __delay32((unsigned long)us * HAL_PIC24_CYCLES_PER_US);
    }
}

/* --- Timer2: the sample-rate tick --------------------------------------------------- */
void hal_sample_timer_start(uint32_t period_us)
{
    hal_pic24_timer_cfg_t cfg;

    T2CONbits.TON = 0u;
    IEC0bits.T2IE = 0u;
    IFS0bits.T2IF = 0u;
    s_samples_pending = 0u;
    if (!hal_pic24_timer_cfg(HAL_PIC24_FCY_HZ, period_us, &cfg)) {
        return; /* 0 or out of range: the timer stays off, nothing comes due */
    }
    timer_apply(2u, &cfg);
    s_sample_postscale = cfg.postscale;
    s_sample_post = cfg.postscale;
    IPC1bits.T2IP = HAL_PIC24_IPL_SAMPLE;
    IEC0bits.T2IE = 1u;
    T2CONbits.TON = 1u;
}

HAL_PIC24_ISR(_T2Interrupt)
{
    IFS0bits.T2IF = 0u;
    if (s_sample_post > 1u) {
        s_sample_post = (uint16_t)(s_sample_post - 1u);
        return;
    }
    s_sample_post = s_sample_postscale;
    if (s_samples_pending < 255u) {
        s_samples_pending = (uint8_t)(s_samples_pending + 1u);
    }
}

bool hal_sample_due(void)
{
    bool due = false;

    IEC0bits.T2IE = 0u;
    if (s_samples_pending != 0u) {
        s_samples_pending = (uint8_t)(s_samples_pending - 1u);
        due = true;
    }
    if (T2CONbits.TON != 0u) {
        IEC0bits.T2IE = 1u;
    }
    return due;
}

/* --- INT1: the IMU's data-ready line ------------------------------------------------ */
static void int1_init(void)
{
    /* rising edge: the drivers set the IIM-42652 INT1 active high */
    INTCON2bits.INT1EP = 0u;
    IPC5bits.INT1IP = HAL_PIC24_IPL_INT1;
    s_int1_edge = false;
    IFS1bits.INT1IF = 0u;
    IEC1bits.INT1IE = 1u;
}

HAL_PIC24_ISR(_INT1Interrupt)
{
    IFS1bits.INT1IF = 0u;
    s_int1_edge = true;
}

bool hal_imu_int1(void)
{
    /* The level, or a rising edge seen since the last call: in the IMU's
     * pulsed interrupt mode a 100 us pulse may come and go between polls. */
    bool edge;

    IEC1bits.INT1IE = 0u;
    edge = s_int1_edge;
    s_int1_edge = false;
    IEC1bits.INT1IE = 1u;
    return edge || HAL_PIN_READ(HAL_PIN_IMU_INT1);
}

/* --- GPIO ------------------------------------------------------------------------------ */
void hal_led_set(hal_led_t led, bool on)
{
    switch (led) {
    case HAL_LED_GREEN:
        if (on) {
            HAL_PIN_HIGH(HAL_PIN_LED_GREEN);
        } else {
            HAL_PIN_LOW(HAL_PIN_LED_GREEN);
        }
        break;
    case HAL_LED_RED:
        if (on) {
            HAL_PIN_HIGH(HAL_PIN_LED_RED);
        } else {
            HAL_PIN_LOW(HAL_PIN_LED_RED);
        }
        break;
    case HAL_LED_BLUE:
        if (on) {
            HAL_PIN_HIGH(HAL_PIN_LED_BLUE);
        } else {
            HAL_PIN_LOW(HAL_PIN_LED_BLUE);
        }
        break;
    default:
        break;
    }
}

bool hal_button_down(void)
{
    return !HAL_PIN_READ(HAL_PIN_BUTTON);
}
bool hal_bm_drdy(void)
{
    return HAL_PIN_READ(HAL_PIN_BM_DRDY);
}
bool hal_charger_charging(void)
{
    return !HAL_PIN_READ(HAL_PIN_CHG_STAT);
}
bool hal_usb_attached(void)
{
    return HAL_PIN_READ(HAL_PIN_USB_VBUS);
}

void hal_sensor_power(bool on)
{
    if (on) {
        HAL_PIN_HIGH(HAL_PIN_IMU_CS);
        HAL_PIN_HIGH(HAL_PIN_SENSOR_PWR);
        /* SCL1/SDA1 back to inputs (power-off drove them low) before the
         * module takes them over */
        HAL_PIN_INPUT(HAL_PIN_I2C1_SCL);
        HAL_PIN_INPUT(HAL_PIN_I2C1_SDA);
        hal_delay_us(10000u); /* supply rise and the parts' power-on reset */
        spi_init();
        hal_pic24_i2c_init();
    } else {
        /* Bus pins low so that no pin feeds the unpowered parts through their
         * protection diodes. */
        SPI1CON1Lbits.SPIEN = 0u;
        hal_pic24_i2c_disable();
        HAL_PIN_LOW(HAL_PIN_IMU_CS);
        HAL_PIN_LOW(HAL_PIN_SPI1_SCK);
        HAL_PIN_LOW(HAL_PIN_SPI1_SDO);
        HAL_PIN_LOW(HAL_PIN_I2C1_SCL);
        HAL_PIN_LOW(HAL_PIN_I2C1_SDA);
        HAL_PIN_OUTPUT(HAL_PIN_I2C1_SCL);
        HAL_PIN_OUTPUT(HAL_PIN_I2C1_SDA);
        HAL_PIN_LOW(HAL_PIN_SENSOR_PWR);
    }
}

/* --- Sleep ------------------------------------------------------------------------------ */
void hal_enter_low_power(void)
{
    uint16_t saved_ipl;

    if (hal_usb_attached()) {
        return; /* USB powered: stay awake for the terminal */
    }
    /* Timer1 runs from FCY and stops in Sleep: hal_millis() does not count
     * the time asleep. The sample timer is stopped; the application restarts
     * it when it measures again. */
    T2CONbits.TON = 0u;
    IEC0bits.T2IE = 0u;
    AD1CON1bits.ADON = 0u;

    /* CPU priority 7 masks every interrupt: an enabled source still wakes
     * the core from Sleep, which then continues after PWRSAV without
     * vectoring (Power-Saving Features, "Wake-up from Sleep"). */
    saved_ipl = SRbits.IPL;
    SRbits.IPL = HAL_PIC24_IPL_ALL_MASKED;

    /* button: INT2 on the falling edge (press pulls low) */
    INTCON2bits.INT2EP = 1u;
    IFS1bits.INT2IF = 0u;
    IEC1bits.INT2IE = 1u;
    /* USB: interrupt-on-change, rising edge of VBUS/RB6 */
    PADCONbits.IOCON = 1u;
    IOCPBbits.IOCPB6 = 1u;
    IOCFBbits.IOCFB6 = 0u;
    IFS1bits.IOCIF = 0u;
    IEC1bits.IOCIE = 1u;

    if (!hal_button_down() && !hal_usb_attached()) {
        __builtin_pwrsav(0); /* Sleep */
    }

    IEC1bits.INT2IE = 0u;
    IFS1bits.INT2IF = 0u;
    IEC1bits.IOCIE = 0u;
    IOCPBbits.IOCPB6 = 0u;
    IOCFBbits.IOCFB6 = 0u;
    IFS1bits.IOCIF = 0u;
    SRbits.IPL = (uint16_t)(saved_ipl & 7u);
}

/* --- start-up ------------------------------------------------------------------------------ */
void hal_init(void)
{
    clock_init();
    pins_init();
    tick_init();
    int1_init();
    adc_init();
    hal_sensor_power(true);
    hal_pic24_usb_init();
    INTCON2bits.GIE = 1u; /* global interrupt enable (set at reset; made sure) */
}
