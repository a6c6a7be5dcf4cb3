# The two newcomer commands: `make replicate` and `make test`. Both set themselves up.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: setup test test-fast lint docs bench replicate reference-report clean lock

# `make replicate PROFILE=quick` for a first look in minutes; `paper` is the full replication.
# RESULTS: where the run logs go (keep a long replication's outside the work tree);
# TIME_LIMIT (e.g. 2h30m): start only runs expected to end in time, for a machine lent for
# a while (`reachbench run --time-limit`); call again to go on.
PROFILE ?= paper
JOBS ?=
RESULTS ?= results
TIME_LIMIT ?=
# The paper's results first (a replication under a time limit starts its runs in this order),
# then its proposals, then the project's own; any other suite of suites/paper/ after them.
PAPER_ORDER := $(patsubst %,suites/paper/%.yaml,fig2 fig3 fig4 fig5 fig6 fig7 fig8-planners fig8 beyond sim)
PAPER_SUITES := $(PAPER_ORDER) $(filter-out $(PAPER_ORDER),$(sort $(wildcard suites/paper/*.yaml)))
# The reference replication (the pilot, `paper`, and the confirmatory `confirm`) adds the
# project's model-free baselines (claims B1-B3); a quick first look leaves them out.
REFERENCE_SUITES := $(PAPER_SUITES) suites/baselines.yaml
REFERENCE_PROFILES := paper confirm
SUITES = $(if $(filter $(REFERENCE_PROFILES),$(PROFILE)),$(REFERENCE_SUITES),$(PAPER_SUITES))

setup: $(STAMP)

# Exact versions from the lock; the project itself is installed editable without deps so
# the lock alone decides what is installed.
$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@# The editable build leaves reachbench.egg-info in the repo; with the repo on sys.path its
	@# entry points would shadow the installed ones once pyproject.toml changes.
	rm -rf reachbench.egg-info
	touch $(STAMP)

test: setup
	$(BIN)/python -m pytest -q tests

# Before every commit: the tests marked neither slow, postgres nor render (pyproject.toml).
test-fast: setup
	$(BIN)/python -m pytest -q -m "not slow and not postgres and not render" tests

# ruff's lint and format check (pyproject.toml's [tool.ruff]); `ruff format .` fixes the format.
lint: setup
	$(BIN)/ruff check --quiet .
	$(BIN)/ruff format --check --quiet .

# The manual (mkdocs.yml, docs/) into site/; --strict: a broken link or anchor fails.
docs: setup
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet

# reports/paper is committed (the reference replication): PROFILE=paper (and confirm) renders
# in the form it is committed in, so `git diff reports/paper` compares a rerun with the reference.
REFERENCE_FORM := --no-log-links --no-pictures

# Runs every paper suite (resuming where it stopped), then renders the report even if some
# runs failed, so the failures show as missing; exits non-zero if any run failed.
replicate: setup
	@status=0; \
	$(BIN)/reachbench run $(SUITES) --profile $(PROFILE) --results '$(RESULTS)' $(if $(JOBS),--jobs $(JOBS)) $(if $(TIME_LIMIT),--time-limit '$(TIME_LIMIT)') || status=$$?; \
	$(BIN)/reachbench report $(SUITES) --profile $(PROFILE) --results '$(RESULTS)' --out reports/$(PROFILE) $(if $(filter $(REFERENCE_PROFILES),$(PROFILE)),$(REFERENCE_FORM)) || status=$$?; \
	echo "open reports/$(PROFILE)/index.html"; \
	exit $$status

# The committed reference replication: reports/paper and README's claims table, from the
# paper profile's logs in RESULTS (outside the work tree; `reachbench reference` keeps them in
# main's history, never in its tree: docs/reference.md). No pictures: their GIFs would double
# the report (a quick report with them is 16 MB).
# With CONFIRM_RESULTS (the confirmatory replication's logs) it renders the confirm profile
# from them, the pilot's verdicts (the paper profile's, from RESULTS) beside each claim's.
CONFIRM_RESULTS ?=
REFERENCE_RUNS = $(if $(CONFIRM_RESULTS),--profile confirm --results '$(CONFIRM_RESULTS)' --pilot paper --pilot-results '$(RESULTS)',--profile paper --results '$(RESULTS)')
reference-report: setup
	$(if $(filter command line,$(origin RESULTS)),,$(error reference-report renders the paper profile's logs: give their directory, make reference-report RESULTS=dir))
	@# --fresh: every file under figures/ and data/ is the report's own; a figure no longer drawn must not stay.
	$(BIN)/reachbench report $(REFERENCE_SUITES) $(REFERENCE_RUNS) --out reports/paper $(REFERENCE_FORM) --readme README.md --fresh

bench: setup
	$(BIN)/python -m reachbench.benchmarks

# Regenerate the lock from the current venv (after changing pyproject.toml's ranges).
lock: setup
	$(BIN)/python -m pip list --format=freeze --exclude-editable | grep -v -e '^reachbench=' -e '^pip=' | sed 's/+cpu$$//' > requirements.lock

# Keeps reports/paper, the committed reference replication.
clean:
	rm -rf $(VENV) results $(filter-out reports/paper,$(wildcard reports/*))
