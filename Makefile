# Two commands for a fresh machine with Python 3.11: `make study` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
JOBS   ?= 2
STAMP  := $(VENV)/.installed

.PHONY: study test lint bench validate sensitivity clean help

help:
	@echo "make study   create .venv, install, run the whole study (snakemake -j$(JOBS) all)"
	@echo "make test    create .venv, install, run the test suite"
	@echo "make lint    ruff check"
	@echo "make bench   this machine's WCSPH ceiling, the solver throughput, then the paired"
	@echo "             measurements (two threads over one, fractions of the ceiling)"
	@echo "make validate  tvf and delta against Ghia et al. (Re = 100) and the Stokes reference (Re = 1)"
	@echo "make sensitivity  the sensitivity runs (dt, XSPH, c0), then the report with their section"

$(BIN)/python:
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "$(PYTHON) not found: install Python 3.11 or run 'make PYTHON=/path/to/python3.11 ...'"; exit 1; }
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	@touch $(STAMP)

study: $(STAMP)
	$(BIN)/snakemake -j$(JOBS) all

test: $(STAMP)
	$(BIN)/python -m ruff check .
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/python -m ruff check .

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
