# mk/setup.mk: the Python venv with the package, the Debian tools (as root),
# Unity. Every other part depends on `setup`.

PYTHON ?= python3
# Strict mode (CI: .ci/run sets INCLINO_STRICT=1): every skip is a failure,
# in the make recipes a Debian tool that is missing and a skipped
# c-avr-check; in the Python tests and `inclino verify` see
# verification/strict.py.
STRICT := $(filter-out 0,$(INCLINO_STRICT))
VENV = .venv
INCLINO = $(VENV)/bin/inclino
UNITY_DIR ?=

# Debian packages the firmware levels need (avr-gcc: 16-bit-int proxy build,
# simavr + libsimavr-dev: run it and drive it from a host program, clang-format:
# C formatting). Later parts append what they need (DEBS += ...).
DEBS += gcc-avr avr-libc simavr libsimavr-dev libelf-dev pkg-config clang-format

.PHONY: setup debs unity
## setup: venv + package (editable, dev tools), Debian tools (as root), Unity
setup: debs $(VENV)/.installed unity

# Install missing Debian packages when root; otherwise say what is missing
# and carry on (the tests that need them skip). gcc is added when there is no
# host C compiler, xz-utils when there is no xz (the Unity fetch unpacks a
# .tar.xz), python3-venv when a venv is still to be made and
# $(PYTHON) has no ensurepip.
## debs: install the missing Debian packages of DEBS (as root), else list them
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
	    if [ -n "$(STRICT)" ]; then \
	        echo "setup: INCLINO_STRICT=1: cannot check for the tools the tests need" >&2; exit 1; \
	    fi; \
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
	        if [ -n "$(STRICT)" ]; then \
	            echo "setup: INCLINO_STRICT=1: a missing tool is a failure" >&2; exit 1; \
	        fi; \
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
UNITY_CHECK =
$(UNITY_DEPS): tools/fetch_unity.sh tools/unity.sha256
	sh tools/fetch_unity.sh $(UNITY)
	@touch $@
else
UNITY := $(patsubst %/,%,$(UNITY_DIR))
UNITY_DEPS := $(wildcard $(UNITY)/unity.c $(UNITY)/unity.h $(UNITY)/unity_internals.h)
UNITY_CHECK = @for f in unity.c unity.h; do \
	    if [ ! -f "$(UNITY)/$$f" ]; then \
	        echo "error: UNITY_DIR=$(UNITY_DIR): no $$f there" \
	             "(UNITY_DIR must be Unity's src/ folder, holding unity.c and unity.h)" >&2; \
	        exit 1; \
	    fi; \
	done
endif

## unity: fetch Unity into build/_deps/unity and check it (or check UNITY_DIR=)
unity: $(UNITY_DEPS)
	$(UNITY_CHECK)
