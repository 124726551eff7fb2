# inclino: one Makefile drives the Python pipeline (through `inclino`), the
# compilers and the tests (docs/architecture.md, "Where things live"). It is
# made of parts, mk/*.mk, one per topic; `make help` lists every target.
#
#   make            setup, then the main job (MAIN_JOB)
#   make test       the whole test suite (TEST_STEPS; what CI runs)
#   make help       every target with one line each
#
# How the parts fit together
#   - Each target is defined once, in one part. The targets that gather the
#     work of several parts are defined once too, from lists the parts append
#     to (the order of the `include` lines below is the order of the steps):
#       MAIN_JOB              the steps of `make` (main-job)
#       TEST_STEPS            the steps of `make test`
#       PY_TEST_DEPS          what pytest needs built first (py-test)
#       RETUNE_BUILD_TARGETS  what `make retune` rebuilds (retune-build)
#       DEBS                  the Debian packages `make setup` installs as root
#       AVR_OBJS              what the avr-gcc check compiles (c-avr-check)
#     These rules expand the lists at the end of reading (.SECONDEXPANSION
#     and `$$(LIST)`), so a part may append wherever it is included.
#   - A part may use the variables of the parts included before it.
#
# Adding a part
#   1. write mk/<topic>.mk: a header comment saying what it holds, its
#      variables, `.PHONY: ...`, and for each target a help line right above
#      it, `## <target>: <one line>`, which `make help` prints (a test checks
#      that every .PHONY target has one);
#   2. append to the lists above what the part adds (TEST_STEPS += my-check);
#   3. add one `include mk/<topic>.mk` line at the end of the list below.
#
# GNU make, POSIX sh recipes; works on a fresh Debian 12 machine.

BUILD = build
HOST_CC ?= gcc
AVR_CC ?= avr-gcc
AVR_MCU ?= atmega1284p
# DESIGN: a design file other than models/design.toml (the vectors that
# test_generated_vectors checks; retune passes it on with --design)
DESIGN ?=

# The lists the parts append to (see above).
MAIN_JOB =
TEST_STEPS =
PY_TEST_DEPS =
RETUNE_BUILD_TARGETS =
DEBS =
AVR_OBJS =

.DEFAULT_GOAL := all
.DELETE_ON_ERROR:
.SUFFIXES:
.SECONDEXPANSION:

.PHONY: all main-job test help clean distclean
## all: setup, then the main job (the default goal)
all: setup main-job
## main-job: the main job: the steps of MAIN_JOB (listed below)
main-job: $$(MAIN_JOB)
## test: the whole test suite, what CI runs: the steps of TEST_STEPS (listed below)
test: setup $$(TEST_STEPS)

include mk/setup.mk
include mk/generate.mk
include mk/python.mk
include mk/c-tests.mk
include mk/firmware.mk
include mk/verify.mk
include mk/fmu.mk
include mk/docs.mk
include mk/retune.mk
include mk/bench.mk
include mk/prove.mk
include mk/fuzz.mk
include mk/coverage.mk

## help: this list
help:
	@awk '/^## [^ ]+: / { n = index($$0, ": "); \
	    printf "  %-20s %s\n", substr($$0, 4, n - 4), substr($$0, n + 2) }' \
	    $(filter Makefile mk/%.mk,$(MAKEFILE_LIST))
	@echo "lists the parts append to (Makefile header):"
	@echo "  MAIN_JOB             = $(strip $(MAIN_JOB))"
	@echo "  TEST_STEPS           = $(strip $(TEST_STEPS))"
	@echo "  PY_TEST_DEPS         = $(strip $(PY_TEST_DEPS))"
	@echo "  RETUNE_BUILD_TARGETS = $(strip $(RETUNE_BUILD_TARGETS))"
	@echo "  DEBS                 = $(strip $(DEBS))"

## clean: remove build/
clean:
	rm -rf $(BUILD)

## distclean: remove build/ and .venv/
distclean: clean
	rm -rf $(VENV)
