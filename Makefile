# hvtfc: two commands on a fresh machine: `make reproduce` and `make test`.
# Every target that needs Python depends on `venv`, which builds .venv once.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
ART    ?= artifacts
HVTFC  := $(BIN)/hvtfc

# The numerical kernels are small matrices: one BLAS thread per process is
# faster and far steadier on a shared 2-core machine (override from the shell).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: venv test smoke reproduce bench clean lint

venv: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "hvtfc needs Python 3.11 or newer")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $(STAMP)

test: venv
	$(BIN)/python -m pytest -q
	$(MAKE) --no-print-directory smoke

smoke: venv
	$(HVTFC) --config configs/smoke.toml --artifacts $(ART)/smoke run

reproduce: venv
	$(HVTFC) --config configs/default.toml --artifacts $(ART) run

bench: venv
	$(BIN)/python -m benchmarks --artifacts $(ART)

lint: venv
	$(BIN)/ruff check hvtfc tests benchmarks

clean:
	find $(ART) -mindepth 1 ! -name README.md -exec rm -rf {} +
	rm -rf .pytest_cache .hypothesis
