# pamident — the two commands of the README: `make demo` and `make test`.
# Each creates .venv on first use and installs the pinned requirements and the package.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PAM    := $(VENV)/bin/pamident
STAMP  := $(VENV)/.installed

.PHONY: demo test lint report bench docs venv clean firmware firmware-timing

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(PAM) fit data/pam_forces.csv --json reports/fit.json --plot reports/fit.png
	$(PAM) simulate --excitation EM5 --controller atmega328p --muscle reports/fit.json --duration 60 --seed 1 --json reports/simulate_EM5.json
	$(PAM) report --out reports

# the checks of docs/architecture.md#checks first (seconds), then the suite (minutes)
test: lint
	$(PY) -m pytest -q

# lint rules and types, configured in pyproject.toml (why not `ruff format`: docs/architecture.md#checks)
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

report: $(STAMP)
	$(PAM) report --out reports

bench: $(STAMP)
	$(PY) benchmarks/run.py

# the Atmega328p firmware (needs gcc-avr avr-libc simavr libsimavr-dev; docs/firmware.md)
firmware: $(STAMP)
	$(MAKE) -C firmware BUILD=$(CURDIR)/firmware/build PYTHON=$(CURDIR)/$(PY)

# re-measure the firmware in simavr and rewrite the timing the atmega328p profile reads
firmware-timing: $(STAMP)
	$(PAM) firmware --steps 20000 --timing src/pamident/firmware/atmega328p_timing.json
# docs/_build/html/index.html; every warning is an error
docs: $(STAMP)
	$(VENV)/bin/sphinx-build -W --keep-going -q -b html docs docs/_build/html

clean:
	rm -rf $(VENV) docs/_build docs/api/generated reports/*.html reports/*.json reports/*.png reports/figures reports/published reports/.cache
