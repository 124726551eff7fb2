# ---------------------------------------------------------------------------
# Fuzzing (libFuzzer, clang): fuzz/fuzz_<name>.c, one file per harness.
#
#   make fuzz                   every harness for FUZZ_SECONDS (default 600) each
#   make fuzz FUZZ_SECONDS=60   shorter
#   make fuzz-short             every harness for FUZZ_TEST_SECONDS (20): in `make test`
#   make fuzz-build             only build them (build/fuzz/<name>)
#
# A harness links fuzz/fuzz_support.c, the test doubles fuzz/app.deps lists,
# firmware/app/*.c and generated/*.c (the firmware against the doubles), unless
# fuzz/fuzz_<name>.deps lists others (paths or wildcards from the repository
# root; the FMU harnesses take the sources build/fmu/<fmu>/sources/inclino_*.c its
# modelDescription.xml lists, rendered by
# `make fmu`, with the FMU's GUID and resources passed in). Seeds are in
# fuzz/corpus/<name>/ (kept in the repository); what the fuzzer adds goes to
# build/fuzz/corpus/<name>/, crashes to build/fuzz/artifacts/. A line
# "fuzz-args: ..." in the harness's first comment adds libFuzzer options.
# Each run prints execs, execs/s (wall) and execs per CPU second; any crash, leak-free abort or
# sanitizer report fails the target (summary: build/fuzz/summary.txt).
# ---------------------------------------------------------------------------

# clang with libFuzzer and the sanitizer runtimes (Debian: clang, libclang-rt-dev);
# time: the CPU seconds of each run (execs per CPU second, the machine being shared)
DEBS += clang libclang-rt-dev time
FUZZ_CC ?= clang
FUZZ_SECONDS ?= 600
FUZZ_TEST_SECONDS ?= 20
FUZZ_DIR = fuzz
FUZZ_BUILD = $(BUILD)/fuzz
FUZZ_NAMES = $(sort $(patsubst $(FUZZ_DIR)/fuzz_%.c,%,$(filter-out $(FUZZ_DIR)/fuzz_support.c,\
               $(wildcard $(FUZZ_DIR)/fuzz_*.c))))
FUZZ_BINS = $(addprefix $(FUZZ_BUILD)/,$(FUZZ_NAMES))
FUZZ_CFLAGS = -std=c99 -g -O1 -Wall -Wextra -fno-omit-frame-pointer \
              -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
FUZZ_ENV = ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
# the FMI headers fmpy ships (the FMU harnesses)
FMI_INCLUDE = $(firstword $(wildcard $(VENV)/lib/python3*/site-packages/fmpy/c-code))

fuzz_deps_file = $(wildcard $(FUZZ_DIR)/fuzz_$(1).deps)
fuzz_srcs = $(FUZZ_DIR)/fuzz_$(1).c $(if $(call fuzz_deps_file,$(1)),\
              $(foreach p,$(shell cat $(call fuzz_deps_file,$(1))),$(wildcard $(p))),\
              $(FUZZ_DIR)/fuzz_support.c $(shell cat $(FUZZ_DIR)/app.deps) \
              $(sort $(wildcard firmware/app/*.c)) $(C_SOURCES))
# build/fmu/<fmu>/ of a harness whose .deps names it, else nothing
fuzz_fmu = $(if $(call fuzz_deps_file,$(1)),$(patsubst %/sources/,%,$(dir $(firstword \
              $(filter $(BUILD)/fmu/%,$(shell cat $(call fuzz_deps_file,$(1))))))))
fuzz_fmu_flags = $(if $(call fuzz_fmu,$(1)),-I$(call fuzz_fmu,$(1))/sources -I$(FMI_INCLUDE) \
    -DFMU_GUID='"$(call fuzz_guid,$(call fuzz_fmu,$(1)))"' \
    $(if $(wildcard $(call fuzz_fmu,$(1))/resources),-DFMU_RESOURCES='"file://$(abspath $(call fuzz_fmu,$(1))/resources)"'))
fuzz_guid = $(shell sed -n 's/.*guid="\([^"]*\)".*/\1/p' $(1)/modelDescription.xml 2>/dev/null | head -n 1)
fuzz_args = $(shell sed -n 's/.*fuzz-args: *//p' $(FUZZ_DIR)/fuzz_$(1).c | head -n 1)

.PHONY: fuzz fuzz-short fuzz-build fuzz-tools fuzz-bins
## fuzz-tools: check that clang (libFuzzer) is there
fuzz-tools: debs
	@command -v $(FUZZ_CC) >/dev/null 2>&1 || \
	    { echo "fuzz: $(FUZZ_CC) not found (Debian: apt-get install clang libclang-rt-dev)" >&2; exit 1; }

# a second make: the FMU sources a harness links exist only after `make fmu`
## fuzz-build: build every libFuzzer harness (build/fuzz/<name>)
fuzz-build: fuzz-tools fmu
	@$(MAKE) --no-print-directory fuzz-bins

## fuzz-bins: the harness binaries alone (after make fmu)
fuzz-bins: $(FUZZ_BINS)

define fuzz_rules
$(FUZZ_BUILD)/$(1): $(call fuzz_srcs,$(1)) $(wildcard $(FUZZ_DIR)/*.h) | fuzz-tools
	@mkdir -p $$(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -I$(FUZZ_DIR) $(C_INCLUDES) $(call fuzz_fmu_flags,$(1)) \
	    $(call fuzz_srcs,$(1)) -lm -o $$@
endef
$(foreach n,$(FUZZ_NAMES),$(eval $(call fuzz_rules,$(n))))

# Run each harness $(1) seconds; print and collect its execs, execs/s and result.
fuzz_run = \
	mkdir -p $(FUZZ_BUILD)/artifacts; : > $(FUZZ_BUILD)/summary.txt; rc=0; \
	for n in $(FUZZ_NAMES); do \
	    mkdir -p $(FUZZ_BUILD)/corpus/$$n $(FUZZ_DIR)/corpus/$$n; \
	    args=$$(sed -n 's/.*fuzz-args: *//p' $(FUZZ_DIR)/fuzz_$$n.c | head -n 1); \
	    echo "== fuzz $$n: $(1) s $$args"; \
	    $(FUZZ_ENV) /usr/bin/time -f '%U %S' -o $(FUZZ_BUILD)/$$n.cpu \
	        $(FUZZ_BUILD)/$$n -max_total_time=$(1) -timeout=10 -print_final_stats=1 \
	        -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$n- $$args \
	        $(FUZZ_BUILD)/corpus/$$n $(FUZZ_DIR)/corpus/$$n >$(FUZZ_BUILD)/$$n.log 2>&1; \
	    st=$$?; \
	    execs=$$(sed -n 's/^stat::number_of_executed_units: *//p' $(FUZZ_BUILD)/$$n.log); \
	    rate=$$(sed -n 's/^stat::average_exec_per_sec: *//p' $(FUZZ_BUILD)/$$n.log); \
	    cpu=$$(awk 'NF == 2 && $$1 ~ /^[0-9.]+$$/ {print $$1 + $$2}' $(FUZZ_BUILD)/$$n.cpu | tail -n 1); \
	    cpurate=$$(awk -v e="$${execs:-0}" -v c="$${cpu:-0}" 'BEGIN {if (c > 0) printf "%.0f", e / c; else print "?"}'); \
	    if [ $$st -eq 0 ]; then res=ok; else res="FAILED (exit $$st, log $(FUZZ_BUILD)/$$n.log)"; rc=1; \
	        grep -E 'ERROR|SUMMARY|fuzz check failed|runtime error' $(FUZZ_BUILD)/$$n.log | head -n 5; fi; \
	    printf '%-16s %5s s  execs %10s  execs/s %7s  cpu %6s s  execs/cpu-s %7s  %s\n' \
	        "$$n" "$(1)" "$${execs:-?}" "$${rate:-?}" "$${cpu:-?}" "$$cpurate" "$$res" \
	        | tee -a $(FUZZ_BUILD)/summary.txt; \
	done; \
	echo "fuzz summary ($(FUZZ_BUILD)/summary.txt):"; cat $(FUZZ_BUILD)/summary.txt; \
	exit $$rc

## fuzz: run every harness FUZZ_SECONDS (600) s: execs, execs/s, 0 crashes required
fuzz: fuzz-build
	@$(call fuzz_run,$(FUZZ_SECONDS))

## fuzz-short: every harness FUZZ_TEST_SECONDS (20) s, part of make test
fuzz-short: fuzz-build
	@$(call fuzz_run,$(FUZZ_TEST_SECONDS))

TEST_STEPS += fuzz-short
