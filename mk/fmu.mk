# mk/fmu.mk: FMU co-simulation (level L4): verification/fmu_*.py, verification/cosim.py
#   make fmu          build/fmu/controller.fmu, controller_fmi3.fmu and
#                     plant_smoke.fmu (source FMUs with a binary for this host,
#                     built by fmpy through cmake), checked by fmpy's validate_fmu
#   make fmu-verify   every scenario co-simulated: plant FMU = inclino simulate,
#                     controller FMU (FMI 2.0 and 3.0) = L2, bit for bit

# fmpy compiles source FMUs with cmake
DEBS += cmake
FMU_DIR = $(BUILD)/fmu
FMU_SCENARIOS = $(sort $(basename $(notdir $(wildcard verification/scenarios/*.toml))))

.PHONY: fmu fmu-verify
## fmu: build and validate the controller (FMI 2, FMI 3) and plant FMUs in build/fmu
fmu: setup
	$(INCLINO) fmu --out $(FMU_DIR)

## fmu-verify: co-simulate every scenario, plant FMU -> controller FMU, compared with L2
fmu-verify: setup
	@for s in $(FMU_SCENARIOS); do \
	    $(INCLINO) cosim $$s --fmi3 --fmu-dir $(FMU_DIR) --out $(FMU_DIR)/cosim_$$s.csv --quiet \
	        || exit 1; \
	done

TEST_STEPS += fmu
MAIN_JOB += fmu fmu-verify
