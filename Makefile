# Two commands for a fresh machine with Python 3.11: `make study` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
JOBS   ?= 2
STAMP  := $(VENV)/.installed

.PHONY: study test lint lock bench validate sensitivity clean help

help:
	@echo "make study   create .venv, install, run the whole study (snakemake -j$(JOBS) all)"
	@echo "make test    create .venv, install, run the test suite"
	@echo "make lint    ruff check, snakefmt --check, snakemake --lint"
	@echo "make lock    refresh requirements.lock (newest versions within pyproject.toml's ranges)"
	@echo "make bench   this machine's WCSPH ceiling, the solver throughput, then the paired"
	@echo "             measurements (two threads over one, fractions of the ceiling)"
	@echo "make validate  tvf and delta against Ghia et al. (Re = 100) and the Stokes reference (Re = 1)"
	@echo "make sensitivity  the sensitivity runs (dt, XSPH, c0), then the report with their section"

$(BIN)/python:
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "$(PYTHON) not found: install Python 3.11 or run 'make PYTHON=/path/to/python3.11 ...'"; exit 1; }
	$(PYTHON) -m venv $(VENV)

# exactly the locked versions (hashes checked), then the package itself without dependencies
$(STAMP): pyproject.toml requirements.lock | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet --require-hashes -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps -e .
	$(BIN)/python -m pip check
	@touch $(STAMP)

lock: | $(BIN)/python
	$(BIN)/python -m pip install --quiet uv
	$(BIN)/uv pip compile pyproject.toml --extra test --generate-hashes --python-version 3.11 \
	    --python-platform x86_64-unknown-linux-gnu --annotation-style line \
	    --custom-compile-command "make lock" -o requirements.lock

study: $(STAMP)
	$(BIN)/snakemake -j$(JOBS) all

test: lint
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/python -m ruff check .
	$(BIN)/snakefmt --check Snakefile workflow/rules
	$(BIN)/snakemake --lint --quiet all

bench: $(STAMP)
	$(BIN)/python -m benchmarks.ceiling
	$(BIN)/python -m benchmarks.throughput
	$(BIN)/python -m benchmarks.paired_speed

sensitivity: $(STAMP)
	$(BIN)/snakemake -j$(JOBS) sensitivity
	$(BIN)/snakemake -j$(JOBS) all

validate: $(STAMP)
	$(BIN)/python validation/validate.py --scheme tvf
	$(BIN)/python validation/validate.py --scheme delta

clean:
	rm -rf results .snakemake logs
