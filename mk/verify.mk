# mk/verify.mk: the signal flow through the plant and the models.
#   simulate-<scenario>   plant + float model (L0): build/<scenario>.csv + summary
#   verify                back-to-back L0, L1, L2, L3 on every scenario
#   verify-short          the short scenarios only (part of `make test`)

SIM_SCENARIOS = smoke slow_two_turns

.PHONY: $(addprefix simulate-,$(SIM_SCENARIOS)) verify verify-short
## simulate-%: plant + float model on a scenario of SIM_SCENARIOS: build/<scenario>.csv
$(addprefix simulate-,$(SIM_SCENARIOS)): simulate-%: setup
	@mkdir -p $(BUILD)
	$(INCLINO) simulate $* --out $(BUILD)/$*.csv

# Back-to-back verification: every scenario at L0, L1, L2 and L3 (simavr).
## verify: every scenario through L0, L1, L2, L3: table + build/verify.json
verify: setup
	@mkdir -p $(BUILD)
	$(INCLINO) verify --json $(BUILD)/verify.json
MAIN_JOB += $(addprefix simulate-,$(SIM_SCENARIOS)) verify

## verify-short: the short scenarios through L0..L3 (part of make test)
verify-short: setup
	$(INCLINO) verify --short
TEST_STEPS += verify-short
