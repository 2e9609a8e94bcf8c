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

CONFIG ?= configs/default.toml
RUN    := $(HVTFC) --config $(CONFIG) --artifacts $(ART)

.PHONY: venv test smoke reproduce bench clean lint status docs dist FORCE

venv: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "hvtfc needs Python 3.11 or newer")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $(STAMP)

# The smoke pipeline first; the report test then reuses its (cached) artifacts. The suite
# runs on TEST_WORKERS processes (pytest-xdist), each test file whole in one of them.
TEST_WORKERS ?= 2
test: venv
	$(MAKE) --no-print-directory smoke
	HVTFC_SMOKE_ARTIFACTS=$(abspath $(ART))/smoke $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

# The pipeline, wired by artifact files. Every target is FORCE'd, so make only
# orders the stages and never skips one on file times: hvtfc decides from the
# stage keys (config sections, input keys, version) whether the artifact on
# disk is current. A run with nothing changed reports every stage as cached;
# one changed config value reruns only the stages that depend on it.
reproduce: $(ART)/report.h5

smoke:
	$(MAKE) --no-print-directory reproduce CONFIG=configs/smoke.toml ART=$(ART)/smoke

$(ART)/mesh.h5: FORCE | venv
	$(RUN) build-mesh
$(ART)/xi.h5: $(ART)/mesh.h5 FORCE
	$(RUN) fit-xi
$(ART)/lookup.h5: FORCE | venv
	$(RUN) build-lookup
$(ART)/compare.h5: $(ART)/xi.h5 $(ART)/lookup.h5 FORCE
	$(RUN) compare
$(ART)/trajectories.h5: $(ART)/xi.h5 $(ART)/lookup.h5 FORCE
	$(RUN) simulate
# solve-ocp solves every variant of solve.variants (thesis and flyable) into ocp.h5
$(ART)/ocp.h5: $(ART)/xi.h5 FORCE
	$(RUN) solve-ocp
$(ART)/carleman.h5: FORCE | venv
	$(RUN) carleman
$(ART)/closed_loop.h5: $(ART)/xi.h5 FORCE
	$(RUN) closed-loop
$(ART)/report.h5: $(ART)/compare.h5 $(ART)/trajectories.h5 $(ART)/ocp.h5 $(ART)/carleman.h5 $(ART)/closed_loop.h5 FORCE
	$(RUN) report

# The documentation site (docs/_build/html). It installs the docs extra into
# .venv once, reuses the smoke artifacts (run first, cached after `make test`),
# runs every gallery example, and treats every Sphinx warning as an error.
DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): pyproject.toml | venv
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test,docs]'
	@touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(MAKE) --no-print-directory smoke
	HVTFC_SMOKE_ARTIFACTS=$(abspath $(ART))/smoke $(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html

# Wheel and sdist into dist/.
dist: $(DOCS_STAMP)
	rm -rf dist
	$(BIN)/python -m build --outdir dist .

status: venv
	$(RUN) status

FORCE:

# The CasADi + IPOPT peer is an optional extra, installed for the benchmarks only.
bench: venv
	$(BIN)/python -c 'import casadi' 2>/dev/null || $(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[bench]'
	$(BIN)/python -m benchmarks --artifacts $(ART)

lint: venv
	$(BIN)/ruff check hvtfc tests benchmarks

clean:
	find $(ART) -mindepth 1 -maxdepth 1 ! -name README.md -exec rm -rf {} +
	rm -rf .pytest_cache .hypothesis docs/_build docs/generated docs/auto_examples docs/api/generated
