# inclino: one Makefile drives the Python pipeline (through `inclino`), the
# compilers and the tests (ARCHITECTURE.md, "Where things live").
#
#   make            setup, then the main job (MAIN_JOB below)
#   make setup      venv + package, Debian tools (as root), Unity
#   make generate   models -> generated/ (fixed-point C, manifest.json)
#   make check-generated   regenerate into a temp folder, fail with the diff
#   make verify     every scenario through L0, L1, L2, L3: table + build/verify.json
#   make test       ruff, check-generated, pytest, C unit tests, verify --short
#   make docs       the design report: build/docs/index.html and index.pdf
#   make c-test     C unit tests (gcc, gcc + ASan/UBSan) and the avr-gcc
#                   16-bit-int compile check
#   make retune CROSSOVER_HZ=0.2   set the filter crossover, regenerate, rebuild,
#                   verify, re-render, print what changed (inclino retune)
#   make tune-quick the crossover study, quick (inclino tune --quick)
#   make firmware-host   build/firmware/inclino-device: the virtual device
#   make clean      remove build/        make distclean   also .venv/
#
# GNU make, POSIX sh recipes; works on a fresh Debian 12 machine.

PYTHON ?= python3
VENV = .venv
INCLINO = $(VENV)/bin/inclino
UNITY_DIR ?=

BUILD = build
HOST_CC ?= gcc
AVR_CC ?= avr-gcc
AVR_MCU ?= atmega1284p

# Debian packages the firmware levels need (avr-gcc: 16-bit-int proxy build,
# simavr + libsimavr-dev: run it and drive it from a host program, clang-format:
# C formatting).
DEBS = gcc-avr avr-libc simavr libsimavr-dev libelf-dev pkg-config clang-format

.DEFAULT_GOAL := all
.DELETE_ON_ERROR:
.SUFFIXES:

# ---------------------------------------------------------------------------
# Main job: a list of steps; later work appends generate/verify/docs steps.
# ---------------------------------------------------------------------------

SIM_SCENARIOS = smoke slow_two_turns
MAIN_JOB = generate $(addprefix simulate-,$(SIM_SCENARIOS)) verify

.PHONY: all main-job
all: setup main-job
main-job: $(MAIN_JOB)

.PHONY: $(addprefix simulate-,$(SIM_SCENARIOS))
$(addprefix simulate-,$(SIM_SCENARIOS)): simulate-%: setup
	@mkdir -p $(BUILD)
	$(INCLINO) simulate $* --out $(BUILD)/$*.csv

# ---------------------------------------------------------------------------
# Code generation: models -> generated/ (committed; never edited by hand)
# ---------------------------------------------------------------------------

.PHONY: generate check-generated verify verify-short
generate: setup
	$(INCLINO) generate

# Back-to-back verification: every scenario at L0, L1, L2 and L3 (simavr).
verify: setup
	@mkdir -p $(BUILD)
	$(INCLINO) verify --json $(BUILD)/verify.json

# The short scenarios only: part of `make test`.
verify-short: setup
	$(INCLINO) verify --short

# Regenerate into a temporary folder and compare with the committed files.
check-generated: setup
	@tmp=$$(mktemp -d); \
	$(INCLINO) generate --quiet --out "$$tmp" >/dev/null || { rm -rf "$$tmp"; exit 1; }; \
	if diff -ru generated "$$tmp" >"$$tmp.diff"; then \
	    echo "check-generated: generated/ is up to date"; rm -rf "$$tmp" "$$tmp.diff"; \
	else \
	    head -n 80 "$$tmp.diff"; rm -rf "$$tmp" "$$tmp.diff"; \
	    echo "check-generated: generated/ differs from the models: run 'make generate' and commit" >&2; \
	    exit 1; \
	fi

# ---------------------------------------------------------------------------
# Setup
# ---------------------------------------------------------------------------

.PHONY: setup debs unity
setup: debs $(VENV)/.installed unity

# Install missing Debian packages when root; otherwise say what is missing
# and carry on (the tests that need them skip). gcc is added when there is no
# host C compiler, xz-utils when there is no xz (the Unity fetch unpacks a
# .tar.xz), python3-venv when a venv is still to be made and
# $(PYTHON) has no ensurepip.
debs:
	@missing=; \
	if command -v dpkg-query >/dev/null 2>&1; then \
	    for p in $(DEBS); do \
	        s=$$(dpkg-query -W -f='$${db:Status-Status}' "$$p" 2>/dev/null) || s=; \
	        [ "$$s" = installed ] || missing="$$missing $$p"; \
	    done; \
	    command -v $(HOST_CC) >/dev/null 2>&1 || missing="$$missing gcc libc6-dev"; \
	    command -v xz >/dev/null 2>&1 || missing="$$missing xz-utils"; \
	    if [ ! -x $(VENV)/bin/python ] && \
	       ! $(PYTHON) -c 'import ensurepip' >/dev/null 2>&1; then \
	        missing="$$missing python3-venv"; \
	    fi; \
	else \
	    echo "setup: no dpkg-query (not Debian?); not checking for: $(DEBS)"; \
	fi; \
	if [ -n "$$missing" ]; then \
	    if [ "$$(id -u)" = 0 ]; then \
	        echo "setup: installing Debian packages:$$missing"; \
	        apt-get update && \
	        DEBIAN_FRONTEND=noninteractive apt-get install -y $$missing || exit 1; \
	    else \
	        echo "setup: missing Debian packages:$$missing"; \
	        echo "setup: not root, not installing them; run as root:" \
	             "apt-get install$$missing  (the tests that need them will skip)"; \
	    fi; \
	fi

$(VENV)/bin/python: | debs
	$(PYTHON) -m venv $(VENV)

# pip runs again only when pyproject.toml changes.
$(VENV)/.installed: pyproject.toml | $(VENV)/bin/python
	@echo "$(VENV)/bin/pip install -e '.[dev]'  (log: $(VENV)/pip-install.log)"
	@$(VENV)/bin/pip install -e '.[dev]' >$(VENV)/pip-install.log 2>&1 || \
	    { tail -n 40 $(VENV)/pip-install.log; echo "setup: pip install failed" >&2; exit 1; }
	@touch $@

# Unity: fetched and sha256-checked into build/_deps/unity (tools/fetch_unity.sh),
# or taken as is from UNITY_DIR=/path (the folder holding unity.c and unity.h).
ifeq ($(strip $(UNITY_DIR)),)
UNITY := $(BUILD)/_deps/unity
UNITY_DEPS := $(UNITY)/.verified
unity: $(UNITY_DEPS)
$(UNITY_DEPS): tools/fetch_unity.sh tools/unity.sha256
	sh tools/fetch_unity.sh $(UNITY)
	@touch $@
else
UNITY := $(patsubst %/,%,$(UNITY_DIR))
UNITY_DEPS := $(wildcard $(UNITY)/unity.c $(UNITY)/unity.h $(UNITY)/unity_internals.h)
unity:
	@for f in unity.c unity.h; do \
	    if [ ! -f "$(UNITY)/$$f" ]; then \
	        echo "error: UNITY_DIR=$(UNITY_DIR): no $$f there" \
	             "(UNITY_DIR must be Unity's src/ folder, holding unity.c and unity.h)" >&2; \
	        exit 1; \
	    fi; \
	done
endif

# ---------------------------------------------------------------------------
# Tests
# ---------------------------------------------------------------------------

.PHONY: test lint py-test
test: setup lint check-generated py-test c-test verify-short

lint: setup
	$(VENV)/bin/ruff check .

py-test: setup
	$(VENV)/bin/pytest

# ---------------------------------------------------------------------------
# C unit tests: firmware/test/test_<module>.c + <module>.c (when the module is
# not header-only) + Unity, each built twice and run:
#   build/test/host/  gcc, strict warnings as errors
#   build/test/san/   the same plus AddressSanitizer/UBSan, aborting on any report
# and generated/ compiled (not run) with avr-gcc, where int is 16 bits
# as on the PIC24, to catch 16-bit-int mistakes.
# ---------------------------------------------------------------------------

C_MODULE_DIRS = generated
# Firmware include folders: the portable code (hal.h, drivers, app) and the
# host HAL with its simulated devices; firmware/test holds test doubles.
FW_INCLUDE_DIRS = firmware/hal firmware/drivers firmware/app firmware/hal/host firmware/test
C_INCLUDES = $(addprefix -I,$(C_MODULE_DIRS) $(FW_INCLUDE_DIRS))
C_WARN = -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Werror
HOST_CFLAGS = -std=c99 $(C_WARN) -O1 -g
SAN_FLAGS = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
# Unity is third-party code: built with the same standard but not held to
# this project's warning set. Its headers come in as system headers.
UNITY_CFLAGS = -std=c99 -O1 -g
AVR_CFLAGS = -mmcu=$(AVR_MCU) -std=c99 -Os $(C_WARN)

C_TESTS = $(sort $(patsubst firmware/test/%.c,%,$(wildcard firmware/test/test_*.c)) \
                 test_generated_vectors)
C_HEADERS = $(wildcard $(addsuffix /*.h,$(C_MODULE_DIRS)))
C_SOURCES = $(wildcard $(addsuffix /*.c,$(C_MODULE_DIRS)))

# the module source for test_<m>: <m>.c in one of C_MODULE_DIRS, if any
module_src = $(firstword $(wildcard $(addsuffix /$(patsubst test_%,%,$(1)).c,$(C_MODULE_DIRS))))

HOST_TEST_BINS = $(addprefix $(BUILD)/test/host/,$(C_TESTS))
SAN_TEST_BINS = $(addprefix $(BUILD)/test/san/,$(C_TESTS))

.PHONY: c-test c-test-host c-test-san c-avr-check
c-test: debs unity c-test-host c-test-san c-avr-check

$(BUILD)/test/host/unity.o: $(UNITY_DEPS) | unity
	@mkdir -p $(@D)
	$(HOST_CC) $(UNITY_CFLAGS) -c $(UNITY)/unity.c -o $@

$(BUILD)/test/san/unity.o: $(UNITY_DEPS) | unity
	@mkdir -p $(@D)
	$(HOST_CC) $(UNITY_CFLAGS) $(SAN_FLAGS) -c $(UNITY)/unity.c -o $@

# Objects: one per source and variant, -MMD records the headers each used.
$(BUILD)/test/host/obj/%.o: %.c $(UNITY_DEPS) | unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(C_INCLUDES) -isystem $(UNITY) -MMD -MP -c $< -o $@

$(BUILD)/test/san/obj/%.o: %.c $(UNITY_DEPS) | unity
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(SAN_FLAGS) $(C_INCLUDES) -isystem $(UNITY) -MMD -MP -c $< -o $@

# test_<m>: its own object, <m>.o when <m>.c exists, Unity; a test_generated_*
# test links every generated block. test_generated_vectors.c is written at build
# time by `inclino vectors` from the Python twin (not committed).
VECTORS_SRC = $(BUILD)/vectors/test_generated_vectors.c
test_src = $(if $(filter test_generated_vectors,$(1)),$(VECTORS_SRC),firmware/test/$(1).c)
# firmware/test/test_<m>.deps, when present, lists the sources the test links
# (paths from the repository root, whitespace-separated; generated/*.c allowed).
test_deps_file = $(wildcard firmware/test/$(1).deps)
test_deps = $(if $(filter test_generated_%,$(1)),$(C_SOURCES),$(if $(call test_deps_file,$(1)),$(shell cat $(call test_deps_file,$(1))),$(call module_src,$(1))))
test_objs = $(patsubst %.c,$(BUILD)/test/$(2)/obj/%.o,$(call test_src,$(1)) $(call test_deps,$(1)))

$(VECTORS_SRC): $(C_SOURCES) $(C_HEADERS) | setup
	$(INCLINO) vectors --out $(BUILD)/vectors $(if $(DESIGN),--design $(DESIGN))

define c_test_rules
$(BUILD)/test/host/$(1): $(call test_objs,$(1),host) $(BUILD)/test/host/unity.o
	$(HOST_CC) $(HOST_CFLAGS) $$^ -o $$@

$(BUILD)/test/san/$(1): $(call test_objs,$(1),san) $(BUILD)/test/san/unity.o
	$(HOST_CC) $(HOST_CFLAGS) $(SAN_FLAGS) $$^ -o $$@
endef
$(foreach t,$(C_TESTS),$(eval $(call c_test_rules,$(t))))

-include $(shell find $(BUILD)/test $(BUILD)/avr -name '*.d' 2>/dev/null)

# Run every binary, print its Unity summary, fail at the end if any failed.
run_tests = \
	rc=0; \
	for t in $(1); do \
	    echo "== $$t"; \
	    $(2) "$$t" || { echo "FAILED: $$t" >&2; rc=1; }; \
	done; \
	exit $$rc

c-test-host: $(HOST_TEST_BINS)
	@$(call run_tests,$^,)

# detect_leaks=0: LeakSanitizer needs ptrace, which containers often deny.
c-test-san: $(SAN_TEST_BINS)
	@$(call run_tests,$^,ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1)

# avr-gcc compile check: each source, and each header through a one-line TU;
# -fkeep-inline-functions makes the static inline helpers get compiled in full.
AVR_OBJS = $(patsubst %.c,$(BUILD)/avr/%.o,$(C_SOURCES)) \
           $(patsubst %.h,$(BUILD)/avr/%.h.o,$(C_HEADERS))

c-avr-check:
	@if command -v $(AVR_CC) >/dev/null 2>&1; then \
	    $(MAKE) --no-print-directory avr-objs && \
	    echo "avr-gcc ($(AVR_MCU), 16-bit int): $(words $(AVR_OBJS)) translation units compile cleanly"; \
	else \
	    echo "c-avr-check: SKIPPED, $(AVR_CC) not found (Debian: apt-get install gcc-avr avr-libc)"; \
	fi

.PHONY: avr-objs
avr-objs: $(AVR_OBJS)
	@:

$(BUILD)/avr/%.o: %.c
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_CFLAGS) $(C_INCLUDES) -MMD -MP -c $< -o $@

$(BUILD)/avr/%.h.o: %.h
	@mkdir -p $(@D)
	printf '#include "%s"\n' $(<F) > $(BUILD)/avr/$*.h.c
	$(AVR_CC) $(AVR_CFLAGS) -fkeep-inline-functions $(C_INCLUDES) -MMD -MP \
	    -c $(BUILD)/avr/$*.h.c -o $@



# ---------------------------------------------------------------------------
# FMU co-simulation (level L4): verification/fmu_*.py, verification/cosim.py
#   make fmu          build/fmu/controller.fmu and plant_smoke.fmu (FMI 2.0 CS,
#                     source FMUs with a binary for this host, built by fmpy
#                     through cmake), checked by fmpy's validate_fmu
#   make fmu-verify   every scenario co-simulated: plant FMU = inclino simulate,
#                     controller FMU (FMI 2.0 and 3.0) = L2, bit for bit
# ---------------------------------------------------------------------------

# fmpy compiles source FMUs with cmake
DEBS += cmake
FMU_DIR = $(BUILD)/fmu
FMU_SCENARIOS = $(sort $(basename $(notdir $(wildcard verification/scenarios/*.toml))))

.PHONY: fmu fmu-verify
fmu: setup
	$(INCLINO) fmu --out $(FMU_DIR)

fmu-verify: setup
	@for s in $(FMU_SCENARIOS); do \
	    $(INCLINO) cosim $$s --fmi3 --fmu-dir $(FMU_DIR) --out $(FMU_DIR)/cosim_$$s.csv --quiet \
	        || exit 1; \
	done

test: fmu
# the main job (`make`) includes them (a rule line: main-job's list was read above)
main-job: fmu fmu-verify

# ---------------------------------------------------------------------------
# PIC24 target (fw-pic24): the PIC24FJ64GU202 image with XC16, the portable
# firmware under avr-gcc, the flash/RAM size proxy.
#
#   make firmware-pic24     build/pic24/inclino.hex (needs XC16 and MCC's
#                           USB output, see firmware/README.md "PIC24 target")
#   make -n firmware-pic24 XC16_DIR=/opt/microchip/xc16/v2.10
#                           print the compile and link lines without tools
#   make firmware-size      bench/firmware_size.py (avr-gcc size proxy)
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

.PHONY: firmware-pic24 pic24-tools firmware-size
firmware-pic24: pic24-tools $(PIC24_BUILD)/inclino.hex
	@echo "firmware-pic24: $(PIC24_BUILD)/inclino.hex"

# Say what is missing and stop (exit 1) before any compile is attempted.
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

# The portable firmware under avr-gcc (16-bit int, warnings as errors) as
# part of c-avr-check: drivers and application by wildcard (whatever exists),
# their headers, hal.h, and the PIC24 HAL itself against the SFR stub
# (firmware/test/pic24_sfr_stub.h); main_pic24.c once firmware/app/app.h exists.
FW_AVR_SOURCES = $(sort $(wildcard firmware/drivers/*.c firmware/app/*.c) \
                   $(filter-out $(if $(wildcard firmware/app/app.h),,firmware/hal/pic24/main_pic24.c), \
                     $(wildcard firmware/hal/pic24/*.c)) firmware/test/pic24_sfr_stub.c)
FW_AVR_HEADERS = $(sort firmware/hal/hal.h $(wildcard firmware/drivers/*.h firmware/app/*.h))
FW_AVR_OBJS = $(patsubst %.c,$(BUILD)/avr/%.o,$(FW_AVR_SOURCES)) \
              $(patsubst %.h,$(BUILD)/avr/%.h.o,$(FW_AVR_HEADERS))
AVR_OBJS += $(FW_AVR_OBJS)
avr-objs: $(FW_AVR_OBJS)

firmware-size: setup
	$(VENV)/bin/python bench/firmware_size.py

# ---------------------------------------------------------------------------
# Retune (issue 7): `make retune CROSSOVER_HZ=0.2` runs `inclino retune`, which
# writes design.toml (tomlkit, comments kept), regenerates generated/, runs
# `make retune-build`, `verify --short` and `inclino docs` (when it exists), and
# prints what changed. RETUNE_BUILD_TARGETS are the firmware builds it rebuilds:
# extend it (RETUNE_BUILD_TARGETS += firmware-host firmware-avr) as they appear.
# DESIGN: a design file other than models/design.toml for the vectors that
# test_generated_vectors checks (retune passes it with --design).
# ---------------------------------------------------------------------------

CROSSOVER_HZ ?=
DESIGN ?=
RETUNE_BUILD_TARGETS = c-test

.PHONY: retune retune-build tune-quick
retune: setup
	@if [ -z "$(CROSSOVER_HZ)" ]; then \
	    echo "retune: no crossover given: make retune CROSSOVER_HZ=0.2 (Hz)" >&2; exit 2; \
	fi
	$(INCLINO) retune --crossover-hz $(CROSSOVER_HZ) $(if $(DESIGN),--design $(DESIGN))

retune-build: $(RETUNE_BUILD_TARGETS)

# The crossover study in seconds (few seeds, short scenarios, coarse grid).
tune-quick: setup
	@mkdir -p $(BUILD)
	$(INCLINO) tune --quick --json $(BUILD)/tune.json

# ---------------------------------------------------------------------------
# Design report (issue 7): build/docs/index.html, index.pdf, screenshot.png
#   make docs   uses build/verify.json when present (make verify), else runs
#               verify on the short scenarios; build/tune.json (inclino tune
#               --json, remade when design.toml changes); then `inclino docs`.
# Headless Chromium prints the PDF and checks the page (Debian: chromium).
# ---------------------------------------------------------------------------

DOCS_DEBS = chromium
DEBS += $(DOCS_DEBS)
# the main job ends with the report (after verify: it reads build/verify.json)
main-job: docs
DOCS_OUT = $(BUILD)/docs
DOCS_VERIFY_JSON = $(BUILD)/verify.json
DOCS_VERIFY_SHORT_JSON = $(BUILD)/verify-short.json
DOCS_TUNE_JSON = $(BUILD)/tune.json

.PHONY: docs verify-short-json
verify-short-json: setup
	@mkdir -p $(BUILD)
	$(INCLINO) verify --short --json $(DOCS_VERIFY_SHORT_JSON)

# The crossover study the report plots (analytic + Monte Carlo, ~15 s): made
# again whenever the design changes.
$(DOCS_TUNE_JSON): models/design.toml | setup
	@mkdir -p $(BUILD)
	$(INCLINO) tune --json $@

docs: setup $(DOCS_TUNE_JSON)
	@mkdir -p $(BUILD)
	@if [ -f $(DOCS_VERIFY_JSON) ]; then \
	    echo "docs: verification results from $(DOCS_VERIFY_JSON)"; \
	    verify=$(DOCS_VERIFY_JSON); \
	else \
	    echo "docs: no $(DOCS_VERIFY_JSON) (make verify): verifying the short scenarios"; \
	    $(MAKE) --no-print-directory verify-short-json || exit 1; \
	    verify=$(DOCS_VERIFY_SHORT_JSON); \
	fi; \
	tune="--tune-json $(DOCS_TUNE_JSON)"; \
	pdf=; \
	if ! command -v chromium >/dev/null 2>&1 && [ -z "$$CHROMIUM" ]; then \
	    echo "docs: no chromium: HTML only, no PDF (Debian: apt-get install chromium)"; \
	    pdf=--no-pdf; \
	fi; \
	$(INCLINO) docs --out $(DOCS_OUT) --verify-json "$$verify" $$tune $$pdf

# ---------------------------------------------------------------------------
# Virtual device (fw-drivers): the firmware on the host against the simulated
# parts of firmware/hal/host/, its USB terminal on a pseudo-terminal
# (firmware/hal/host/README.md). Links firmware/app/*.c.
# ---------------------------------------------------------------------------

FW_HOST_BIN = $(BUILD)/firmware/inclino-device
FW_HOST_SRCS = $(wildcard firmware/app/*.c) $(wildcard firmware/drivers/*.c) \
               $(wildcard firmware/hal/host/*.c) $(C_SOURCES)
FW_HOST_OBJS = $(patsubst %.c,$(BUILD)/firmware/host/obj/%.o,$(FW_HOST_SRCS))

.PHONY: firmware-host
firmware-host: $(FW_HOST_BIN)

$(FW_HOST_BIN): $(FW_HOST_OBJS)
	$(HOST_CC) $(HOST_CFLAGS) $^ -o $@

$(BUILD)/firmware/host/obj/%.o: %.c
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(C_INCLUDES) -MMD -MP -c $< -o $@

-include $(shell find $(BUILD)/firmware/host -name '*.d' 2>/dev/null)

# The pytest virtual-device test drives the executable (it also runs
# `make firmware-host` itself when started without make).
py-test: firmware-host

# `make retune` rebuilds the virtual device too (see the Retune section; a
# prerequisite line here, since that rule's list is expanded where it stands).
retune-build: firmware-host

include mk/prove.mk
include mk/fuzz.mk
include mk/coverage.mk

# ---------------------------------------------------------------------------

.PHONY: clean distclean
clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV)
