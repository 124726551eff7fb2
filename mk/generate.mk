# mk/generate.mk: models -> generated/ (committed; never edited by hand).

.PHONY: generate check-generated
## generate: models -> generated/ (fixed-point C, manifest.json)
generate: setup
	$(INCLINO) generate
MAIN_JOB += generate

# Regenerate into a temporary folder and compare with the committed files.
## check-generated: regenerate into a temp folder, fail with the diff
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
TEST_STEPS += check-generated
