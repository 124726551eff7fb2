# ---------------------------------------------------------------------------
# Coverage of the back-to-back tests (gcc --coverage, gcovr):
#
#   make coverage    the L2 library (generated/ on the host, codegen/cbuild.py)
#                    built with --coverage through INCLINO_HOST_CFLAGS while
#                    `inclino verify` runs (COVERAGE_VERIFY_ARGS, default every
#                    scenario, L3 off: it is not host code), the firmware's C
#                    unit tests built with --coverage; then `inclino coverage`
#                    prints line and branch coverage of generated/ and
#                    firmware/app, lists every branch of generated/ never
#                    taken, and writes build/coverage/coverage.json (the
#                    design report's coverage table).
#   make coverage COVERAGE_VERIFY_ARGS=--short   the short scenarios only
# ---------------------------------------------------------------------------

COVERAGE_DIR = $(BUILD)/coverage
COVERAGE_FLAGS = -O0 --coverage
COVERAGE_VERIFY_ARGS ?=

.PHONY: coverage
## coverage: line and branch coverage of generated/ (verify) and firmware/app (C tests)
coverage: setup unity
	rm -rf $(COVERAGE_DIR)
	@mkdir -p $(COVERAGE_DIR)
	INCLINO_HOST_CFLAGS="$(COVERAGE_FLAGS)" $(INCLINO) verify --l3 no $(COVERAGE_VERIFY_ARGS) \
	    --build-dir $(COVERAGE_DIR)/l2 --quiet >$(COVERAGE_DIR)/verify.txt || \
	    { tail -n 20 $(COVERAGE_DIR)/verify.txt; exit 1; }
	@tail -n 1 $(COVERAGE_DIR)/verify.txt
	$(MAKE) --no-print-directory c-test-host BUILD=$(COVERAGE_DIR)/fw UNITY_DIR=$(UNITY) \
	    HOST_CFLAGS="$(HOST_CFLAGS) $(COVERAGE_FLAGS)" >$(COVERAGE_DIR)/c-test.txt 2>&1 || \
	    { tail -n 30 $(COVERAGE_DIR)/c-test.txt; exit 1; }
	$(INCLINO) coverage --l2-dir $(COVERAGE_DIR)/l2 --fw-dir $(COVERAGE_DIR)/fw \
	    --json $(COVERAGE_DIR)/coverage.json --what "inclino verify --l3 no $(COVERAGE_VERIFY_ARGS)"
