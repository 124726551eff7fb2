# mk/docs.mk: the design report: build/docs/index.html, index.pdf, screenshot.png
#   make docs   uses build/verify.json when present (make verify), else runs
#               verify on the short scenarios; build/tune.json (inclino tune
#               --json, remade when design.toml changes); then `inclino docs`.
# Headless Chromium prints the PDF and checks the page (Debian: chromium).

DOCS_DEBS = chromium
DEBS += $(DOCS_DEBS)
DOCS_OUT = $(BUILD)/docs
DOCS_VERIFY_JSON = $(BUILD)/verify.json
DOCS_VERIFY_SHORT_JSON = $(BUILD)/verify-short.json
DOCS_TUNE_JSON = $(BUILD)/tune.json

.PHONY: docs verify-short-json
## verify-short-json: the short scenarios verified into build/verify-short.json
verify-short-json: setup
	@mkdir -p $(BUILD)
	$(INCLINO) verify --short --json $(DOCS_VERIFY_SHORT_JSON)

# The crossover study the report plots (analytic + Monte Carlo, ~15 s): made
# again whenever the design changes.
$(DOCS_TUNE_JSON): models/design.toml | setup
	@mkdir -p $(BUILD)
	$(INCLINO) tune --json $@

## docs: the design report: build/docs/index.html and index.pdf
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

# the main job ends with the report (after verify: it reads build/verify.json)
MAIN_JOB += docs
