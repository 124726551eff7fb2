# mk/firmware.mk: the firmware builds.
#   firmware-host    build/firmware/inclino-device: the virtual device, the
#                    firmware on the host against the simulated parts of
#                    firmware/hal/host/ (firmware/hal/host/README.md)
#   firmware-pic24   build/pic24/inclino.hex: the PIC24FJ64GU202 image with XC16
#                    (needs XC16 and MCC's USB output, see firmware/README.md
#                    "PIC24 target"); `make -n firmware-pic24
#                    XC16_DIR=/opt/microchip/xc16/v2.10` prints the compile and
#                    link lines without the tools
#   the portable firmware under avr-gcc, added to c-avr-check (mk/c-tests.mk)
# Uses C_SOURCES, C_INCLUDES, HOST_CFLAGS, AVR_OBJS of mk/c-tests.mk.

# ---------------------------------------------------------------------------
# Virtual device
# ---------------------------------------------------------------------------

FW_HOST_BIN = $(BUILD)/firmware/inclino-device
FW_HOST_SRCS = $(wildcard firmware/app/*.c) $(wildcard firmware/drivers/*.c) \
               $(wildcard firmware/hal/host/*.c) $(C_SOURCES)
FW_HOST_OBJS = $(patsubst %.c,$(BUILD)/firmware/host/obj/%.o,$(FW_HOST_SRCS))

.PHONY: firmware-host
## firmware-host: build/firmware/inclino-device, the virtual device (terminal on a pty)
firmware-host: $(FW_HOST_BIN)

$(FW_HOST_BIN): $(FW_HOST_OBJS)
	$(HOST_CC) $(HOST_CFLAGS) $^ -o $@

$(BUILD)/firmware/host/obj/%.o: %.c
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(C_INCLUDES) -MMD -MP -c $< -o $@

-include $(shell find $(BUILD)/firmware/host -name '*.d' 2>/dev/null)

# The pytest virtual-device test drives the executable (it also runs
# `make firmware-host` itself when started without make); `make retune`
# rebuilds it too.
PY_TEST_DEPS += firmware-host
RETUNE_BUILD_TARGETS += firmware-host

# ---------------------------------------------------------------------------
# PIC24 target: the PIC24FJ64GU202 image with XC16
# ---------------------------------------------------------------------------

XC16_DIR ?=
XC16_CC := $(if $(strip $(XC16_DIR)),$(XC16_DIR)/bin/xc16-gcc,$(shell command -v xc16-gcc 2>/dev/null))
XC16_BIN2HEX := $(if $(strip $(XC16_DIR)),$(XC16_DIR)/bin/xc16-bin2hex,$(patsubst %xc16-gcc,%xc16-bin2hex,$(XC16_CC)))
PIC24_MCU = 24FJ64GU202
PIC24_BUILD = $(BUILD)/pic24
PIC24_MCC_DIR = firmware/hal/pic24/mcc_generated_files
# Only MCC's USB device stack is used: its system.c / pin_manager.c /
# clock.c / main.c would duplicate hal/pic24 (configuration words, pins).
PIC24_MCC_SOURCES = $(sort $(wildcard $(PIC24_MCC_DIR)/usb/*.c))
PIC24_OWN_SOURCES = $(sort $(wildcard firmware/hal/pic24/*.c firmware/drivers/*.c firmware/app/*.c)) \
                    $(C_SOURCES)
PIC24_INCLUDES = $(addprefix -I,generated firmware/hal firmware/hal/pic24 firmware/drivers \
                   firmware/app $(PIC24_MCC_DIR) $(PIC24_MCC_DIR)/usb)
# XC16 (free licence: -O1 at most). The project's own code is held to the
# project's warnings; MCC's stack is third-party code and is not. XC16's
# older GCC has not been run on these sources here: should it warn where gcc
# and avr-gcc do not, PIC24_WERROR= keeps the warnings but builds.
PIC24_WERROR ?= -Werror
PIC24_CFLAGS = -mcpu=$(PIC24_MCU) -omf=elf -std=gnu99 -O1 -msmart-io=1 \
               -ffunction-sections -fdata-sections
PIC24_WARN = -Wall -Wextra -Wconversion -Wsign-conversion $(PIC24_WERROR)
PIC24_LDFLAGS = -mcpu=$(PIC24_MCU) -omf=elf \
                -Wl,--script=p$(PIC24_MCU).gld,--heap=0,--stack=512,--gc-sections,--report-mem,-Map=$(PIC24_BUILD)/inclino.map
PIC24_OWN_OBJS = $(patsubst %.c,$(PIC24_BUILD)/obj/%.o,$(PIC24_OWN_SOURCES))
PIC24_MCC_OBJS = $(patsubst %.c,$(PIC24_BUILD)/obj/%.o,$(PIC24_MCC_SOURCES))

.PHONY: firmware-pic24 pic24-tools
## firmware-pic24: build/pic24/inclino.hex with XC16 (XC16_DIR=...; needs MCC's USB stack)
firmware-pic24: pic24-tools $(PIC24_BUILD)/inclino.hex
	@echo "firmware-pic24: $(PIC24_BUILD)/inclino.hex"

# Say what is missing and stop (exit 1) before any compile is attempted.
## pic24-tools: check that XC16 and MCC's USB stack are there (what firmware-pic24 needs)
pic24-tools:
	@missing=0; \
	if [ -z "$(XC16_CC)" ] || [ ! -x "$(XC16_CC)" ]; then \
	    echo "firmware-pic24: Microchip XC16 not found (no xc16-gcc on PATH$(if $(strip $(XC16_DIR)),; XC16_DIR=$(XC16_DIR) has no bin/xc16-gcc,; XC16_DIR not set))." >&2; \
	    echo "  install XC16 (v1.41 as the original, or later) from microchip.com and put its bin/ on PATH or set XC16_DIR=/opt/microchip/xc16/vX.YY" >&2; \
	    missing=1; \
	elif [ ! -x "$(XC16_BIN2HEX)" ]; then \
	    echo "firmware-pic24: $(XC16_BIN2HEX) not found (part of XC16)" >&2; missing=1; \
	fi; \
	if [ ! -f "$(PIC24_MCC_DIR)/usb/usb.h" ]; then \
	    echo "firmware-pic24: MCC USB device stack not found: $(PIC24_MCC_DIR)/usb/usb.h" >&2; \
	    echo "  generate it with MPLAB Code Configurator (USB Device, CDC) into $(PIC24_MCC_DIR)/ (firmware/README.md, PIC24 target)" >&2; \
	    missing=1; \
	fi; \
	if [ ! -f firmware/app/app.h ]; then \
	    echo "firmware-pic24: firmware/app/app.h not found (the application is needed for an image)" >&2; missing=1; \
	fi; \
	exit $$missing

$(PIC24_BUILD)/inclino.hex: $(PIC24_BUILD)/inclino.elf
	$(XC16_BIN2HEX) $< -a -omf=elf

$(PIC24_BUILD)/inclino.elf: $(PIC24_OWN_OBJS) $(PIC24_MCC_OBJS)
	@mkdir -p $(@D)
	$(XC16_CC) $(PIC24_LDFLAGS) $^ -o $@

$(PIC24_OWN_OBJS): $(PIC24_BUILD)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(XC16_CC) $(PIC24_CFLAGS) $(PIC24_WARN) $(PIC24_INCLUDES) -MMD -MP -c $< -o $@

$(PIC24_MCC_OBJS): $(PIC24_BUILD)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(XC16_CC) $(PIC24_CFLAGS) $(PIC24_INCLUDES) -MMD -MP -c $< -o $@

-include $(shell find $(PIC24_BUILD) -name '*.d' 2>/dev/null)

# ---------------------------------------------------------------------------
# The portable firmware under avr-gcc (16-bit int, warnings as errors) as
# part of c-avr-check: drivers and application by wildcard (whatever exists),
# their headers, hal.h, and the PIC24 HAL itself against the SFR stub
# (firmware/test/pic24_sfr_stub.h); main_pic24.c once firmware/app/app.h exists.
# ---------------------------------------------------------------------------

FW_AVR_SOURCES = $(sort $(wildcard firmware/drivers/*.c firmware/app/*.c) \
                   $(filter-out $(if $(wildcard firmware/app/app.h),,firmware/hal/pic24/main_pic24.c), \
                     $(wildcard firmware/hal/pic24/*.c)) firmware/test/pic24_sfr_stub.c)
FW_AVR_HEADERS = $(sort firmware/hal/hal.h $(wildcard firmware/drivers/*.h firmware/app/*.h))
FW_AVR_OBJS = $(patsubst %.c,$(BUILD)/avr/%.o,$(FW_AVR_SOURCES)) \
              $(patsubst %.h,$(BUILD)/avr/%.h.o,$(FW_AVR_HEADERS))
AVR_OBJS += $(FW_AVR_OBJS)
