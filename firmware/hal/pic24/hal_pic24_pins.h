/*
 * hal_pic24_pins.h - which PIC24FJ64GU202 pin does what: the one place.
 *
 * THIS MUST MATCH THE BOARD'S SCHEMATIC. The schematic is not part of the
 * specification (docs/device.md 2 names the parts and buses, not the MCU
 * pins), so the assignment below is a plausible one chosen for the 28-pin
 * SPDIP/SSOP/SOIC package (pin numbers are SPDIP numbers; the QFN numbers
 * differ, the port bits do not). Check every line against the real board and
 * the datasheet's pin diagram before flashing; a wrong pin here is a wrong
 * pin everywhere, nothing else in hal/pic24 hard-codes a pin.
 *
 * Fixed by the silicon, not a choice (USB and the fixed-function I2C1):
 *   pin 15  VBUS/RB6     USB bus sense (VUSB through the 100 ohm resistor);
 *                        MCC's own PIC24FJ64GU205 configuration senses VBUS
 *                        on RB6 too (USB_BUS_SENSE PORTBbits.RB6)
 *   pin 21  D+/RB10, pin 22 D-/RB11, pin 23 VUSB3V3: the USB transceiver
 *   pin 17  SCL1/RB8, pin 18 SDA1/RB9 with ALTI2C1 = OFF (hal_pic24_config.c).
 *           Unconfirmed: on the sibling PIC24FJ64GA70x parts RB8/RB9 are the
 *           *alternate* I2C1 location (ALTI2C1 = ALTI2CEN there); check the
 *           GU202 pin table and, if so, change that one configuration word.
 *   pins 4/5  PGED1/PGEC1 (RB0/RB1): the programming port (ICS = PGD1)
 *
 * Remappable functions go through Peripheral Pin Select: RPn is the RP number
 * of the pin; on this 28-pin family RBn is RPn for the RB pins used here
 * (unconfirmed for the GU202 from its own pin table: HAL_PIC24_RP_* below
 * keep each RP number in one constant so a correction is one line).
 *
 * Each pin is one named constant "PORT, BIT" used through the HAL_PIN_*
 * macros in hal_pic24_regs.h.
 */
#ifndef HAL_PIC24_PINS_H
#define HAL_PIC24_PINS_H

/* --- SPI1 to the IIM-42652 (PPS) ------------------------------------------ */
#define HAL_PIN_IMU_CS B, 7 /* pin 16, GPIO output, active low */
#define HAL_PIN_SPI1_SDI B, 13 /* pin 24, RP13 -> SDI1 (MISO) */
#define HAL_PIN_SPI1_SDO B, 14 /* pin 25, RP14 <- SDO1 (MOSI) */
#define HAL_PIN_SPI1_SCK B, 15 /* pin 26, RP15 <- SCK1OUT */
#define HAL_PIC24_RP_SPI1_SDI 13u /* unconfirmed: RB13 = RP13 */
#define HAL_PIC24_RP_SPI1_SDO 14u /* unconfirmed: RB14 = RP14 */
#define HAL_PIC24_RP_SPI1_SCK 15u /* unconfirmed: RB15 = RP15 */

/* --- IIM-42652 INT1 (data ready) -> INT1 through PPS ----------------------- */
#define HAL_PIN_IMU_INT1 B, 2 /* pin 6, RP2 -> INT1 */
#define HAL_PIC24_RP_IMU_INT1 2u /* unconfirmed: RB2 = RP2 */

/* --- I2C1: MMC5633NJL, BM1422AGMV, CAT24M01 (fixed function) --------------- */
#define HAL_PIN_I2C1_SCL B, 8 /* pin 17 */
#define HAL_PIN_I2C1_SDA B, 9 /* pin 18 */

/* --- GPIO inputs ------------------------------------------------------------ */
#define HAL_PIN_BM_DRDY B, 3 /* pin 7, BM1422 DRDY (CNTL2 DRP = 1: active high) */
#define HAL_PIN_BUTTON B, 4 /* pin 11, to ground when pressed, pull-up on;
                                       SOSCI: needs SOSCSEL = OFF */
#define HAL_PIC24_RP_BUTTON 4u /* unconfirmed: RB4 = RP4; -> INT2, the Sleep wake-up */
#define HAL_PIN_CHG_STAT A, 1 /* pin 3, MCP73832 STAT (open drain, low = charging) */
#define HAL_PIN_USB_VBUS B, 6 /* pin 15, VBUS sense (see above) */

/* --- GPIO outputs ----------------------------------------------------------- */
#define HAL_PIN_LED_GREEN A, 2 /* pin 9  (OSCI: POSCMD = NONE), high = on */
#define HAL_PIN_LED_RED A, 3 /* pin 10 (OSCO: OSCIOFCN = ON), high = on */
#define HAL_PIN_LED_BLUE A, 4 /* pin 12 (SOSCO: SOSCSEL = OFF), high = on */
#define HAL_PIN_SENSOR_PWR B, 5 /* pin 14, high = sensor supply on */

/* --- Analog ----------------------------------------------------------------- */
#define HAL_PIN_VBAT A, 0 /* pin 2, AN0: battery through R8/R10 */
#define HAL_PIC24_AN_VBAT 0u /* AN0 = RA0 */

#endif /* HAL_PIC24_PINS_H */
