# The two newcomer commands: `make replicate` and `make test`. Both set themselves up.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: setup test bench clean lock

setup: $(STAMP)

# Exact versions from the lock; the project itself is installed editable without deps so
# the lock alone decides what is installed.
$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

test: setup
	$(BIN)/python -m pytest -q tests

bench: setup
	$(BIN)/python -m benchmarks

# Regenerate the lock from the current venv (after changing pyproject.toml's ranges).
lock: setup
	$(BIN)/python -m pip freeze --all --exclude-editable | grep -v -e '^reachbench' -e '^pip==' | sed 's/+cpu$$//' > requirements.lock

clean:
	rm -rf $(VENV) results reports
