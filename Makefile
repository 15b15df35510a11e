# pyhidem -- the two commands: `make demo` and `make test` (both install first).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.pyhidem-installed
SOURCES := $(shell find lammps-plugin pyhidem decks -type f \( -name '*.cpp' -o -name '*.h' -o -name '*.py' -o -name '*.lammps' -o -name '*.liggghts' -o -name 'CMakeLists.txt' \) 2>/dev/null) pyproject.toml
export OMP_NUM_THREADS ?= 1

# Engines `make test` runs the suite on (docs/engines.md): the PyPI wheel (always),
# the Open MPI LAMMPS of .lammps-openmpi/ (built once, see mk/lammps-openmpi.mk) and
# Debian's LIGGGHTS (apt-get install liggghts, see mk/liggghts.mk). Their tests fail,
# not skip, when an engine named here is missing. Opt out with, e.g.,
#   make test PYHIDEM_ENGINES=wheel            (or "wheel liggghts", "wheel openmpi")
PYHIDEM_ENGINES ?= wheel openmpi liggghts
_unknown_engines := $(filter-out wheel openmpi liggghts,$(PYHIDEM_ENGINES))
ifneq ($(_unknown_engines),)
$(error PYHIDEM_ENGINES: unknown engine(s) $(_unknown_engines); known: wheel openmpi liggghts)
endif
_comma := ,
_empty :=
_space := $(_empty) $(_empty)
ENGINE_TARGETS := $(if $(filter openmpi,$(PYHIDEM_ENGINES)),lammps-openmpi) $(if $(filter liggghts,$(PYHIDEM_ENGINES)),liggghts)
REQUIRED_ENGINES := $(subst $(_space),$(_comma),$(strip $(filter openmpi liggghts,$(PYHIDEM_ENGINES))))

.PHONY: install test demo bench clean plugin help

help:
	@echo "make install  - .venv with LAMMPS (PyPI wheel + MPICH), the plugin and pyhidem"
	@echo "make test     - install if needed, build/install the other engines (PYHIDEM_ENGINES), run the test suite"
	@echo "                make test PYHIDEM_ENGINES=wheel: only the PyPI wheel (no Open MPI build, no LIGGGHTS)"
	@echo "make lammps-openmpi - LAMMPS 4Feb2025 + Open MPI + the plugin in .lammps-openmpi/"
	@echo "make liggghts - Debian's LIGGGHTS (apt-get install liggghts) when it is missing"
	@echo "make demo     - install if needed, then run the demo scene"
	@echo "make bench    - benchmarks, results in bench/RESULTS.md"
	@echo "make clean    - remove builds and the venv"

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# the build dependencies go in first so that the plugin builds without isolation
# (against the very LAMMPS wheel it will be loaded by)
$(STAMP): $(PY) $(SOURCES)
	$(PIP) install --quiet "scikit-build-core>=0.10" "lammps[mpi]==2025.7.22.*" "numpy>=1.22" "scipy>=1.8" "pytest>=7" "MDAnalysis>=2.5" "matplotlib>=3.5" "powerlaw>=1.5" "tqdm>=4"
	$(PIP) install --quiet --no-build-isolation ".[test]"
	@touch $(STAMP)

install: $(STAMP)

plugin: $(STAMP)

test: $(STAMP) $(ENGINE_TARGETS)
	PYHIDEM_REQUIRE_ENGINES=$(REQUIRED_ENGINES) $(PY) -m pytest -q -rs tests

demo: $(STAMP)
	$(PY) -m pyhidem.demo

bench: $(STAMP)
	$(PY) bench/run_all.py

clean:
	rm -rf build $(VENV) *.egg-info .pytest_cache bench/out
include mk/lammps-openmpi.mk mk/liggghts.mk
