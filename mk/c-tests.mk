# mk/c-tests.mk: the C unit tests: firmware/test/test_<module>.c + <module>.c
# (when the module is not header-only) + Unity, each built twice and run:
#   build/test/host/  gcc, strict warnings as errors
#   build/test/san/   the same plus AddressSanitizer/UBSan, aborting on any report
# and generated/ compiled (not run) with avr-gcc, where int is 16 bits
# as on the PIC24, to catch 16-bit-int mistakes (c-avr-check; mk/firmware.mk
# adds the portable firmware to AVR_OBJS).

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
## c-test: C unit tests (gcc, gcc + ASan/UBSan) and the avr-gcc 16-bit-int check
c-test: debs unity c-test-host c-test-san c-avr-check
TEST_STEPS += c-test
RETUNE_BUILD_TARGETS += c-test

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
test_deps = $(if $(filter test_generated_%,$(1)),$(C_SOURCES),$(if $(call test_deps_file,$(1)),$(wildcard $(shell cat $(call test_deps_file,$(1)))),$(call module_src,$(1))))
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

## c-test-host: build and run the C unit tests (gcc, warnings as errors)
c-test-host: $(HOST_TEST_BINS)
	@$(call run_tests,$^,)

# detect_leaks=0: LeakSanitizer needs ptrace, which containers often deny.
## c-test-san: the same under AddressSanitizer/UndefinedBehaviorSanitizer
c-test-san: $(SAN_TEST_BINS)
	@$(call run_tests,$^,ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1)

# avr-gcc compile check: each source, and each header through a one-line TU;
# -fkeep-inline-functions makes the static inline helpers get compiled in full.
# Later parts append their translation units to AVR_OBJS.
AVR_OBJS += $(patsubst %.c,$(BUILD)/avr/%.o,$(C_SOURCES)) \
            $(patsubst %.h,$(BUILD)/avr/%.h.o,$(C_HEADERS))

## c-avr-check: compile generated/ and the portable firmware with avr-gcc (16-bit int)
c-avr-check:
	@if command -v $(AVR_CC) >/dev/null 2>&1; then \
	    $(MAKE) --no-print-directory avr-objs && \
	    echo "avr-gcc ($(AVR_MCU), 16-bit int): $(words $(AVR_OBJS)) translation units compile cleanly"; \
	else \
	    echo "c-avr-check: SKIPPED, $(AVR_CC) not found (Debian: apt-get install gcc-avr avr-libc)"; \
	    if [ -n "$(STRICT)" ]; then \
	        echo "c-avr-check: INCLINO_STRICT=1: a skipped check is a failure" >&2; exit 1; \
	    fi; \
	fi

.PHONY: avr-objs
## avr-objs: the avr-gcc objects of c-avr-check (AVR_OBJS), without the tool check
avr-objs: $$(AVR_OBJS)
	@:

$(BUILD)/avr/%.o: %.c
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_CFLAGS) $(C_INCLUDES) -MMD -MP -c $< -o $@

$(BUILD)/avr/%.h.o: %.h
	@mkdir -p $(@D)
	printf '#include "%s"\n' $(<F) > $(BUILD)/avr/$*.h.c
	$(AVR_CC) $(AVR_CFLAGS) -fkeep-inline-functions $(C_INCLUDES) -MMD -MP \
	    -c $(BUILD)/avr/$*.h.c -o $@
