# mk/retune.mk: `make retune CROSSOVER_HZ=0.2` runs `inclino retune`, which
# writes design.toml (tomlkit, comments kept), regenerates generated/, runs
# `make retune-build`, `verify --short` and `inclino docs`, and prints what
# changed. RETUNE_BUILD_TARGETS are the builds it remakes: each part appends
# its own (mk/c-tests.mk: c-test, mk/firmware.mk: firmware-host).

CROSSOVER_HZ ?=

.PHONY: retune retune-build tune-quick
## retune: make retune CROSSOVER_HZ=0.2: set the crossover, regenerate, rebuild, verify, report
retune: setup
	@if [ -z "$(CROSSOVER_HZ)" ]; then \
	    echo "retune: no crossover given: make retune CROSSOVER_HZ=0.2 (Hz)" >&2; exit 2; \
	fi
	$(INCLINO) retune --crossover-hz $(CROSSOVER_HZ) $(if $(DESIGN),--design $(DESIGN))

## retune-build: the builds retune remakes (RETUNE_BUILD_TARGETS)
retune-build: $$(RETUNE_BUILD_TARGETS)

# The crossover study in seconds (few seeds, short scenarios, coarse grid).
## tune-quick: the crossover study, quick: build/tune.json (inclino tune --quick)
tune-quick: setup
	@mkdir -p $(BUILD)
	$(INCLINO) tune --quick --json $(BUILD)/tune.json
