# mk/python.mk: the Python checks: ruff and pytest.

.PHONY: lint py-test
## lint: ruff check .
lint: setup
	$(VENV)/bin/ruff check .

# PY_TEST_DEPS: what the Python tests need built first (the parts append,
# e.g. mk/firmware.mk: the virtual device).
## py-test: pytest (after PY_TEST_DEPS)
py-test: setup $$(PY_TEST_DEPS)
	$(VENV)/bin/pytest

TEST_STEPS += lint py-test
