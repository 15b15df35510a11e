# pyhidem -- the two commands: `make demo` and `make test` (both install first).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.pyhidem-installed
SOURCES := $(shell find lammps-plugin pyhidem decks -type f \( -name '*.cpp' -o -name '*.h' -o -name '*.py' -o -name '*.lammps' -o -name '*.liggghts' -o -name 'CMakeLists.txt' \) 2>/dev/null) pyproject.toml
export OMP_NUM_THREADS ?= 1
# the plugin of the .venv is built for this machine's CPU (-march=native); a wheel or
# sdist built with plain pip is portable (pyproject.toml). HIDEM_NATIVE=OFF: portable here too
HIDEM_NATIVE ?= ON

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

.PHONY: install test demo bench clean plugin help print-requirements lint format reproduce

help:
	@echo "make install  - .venv with LAMMPS (PyPI wheel + MPICH), the plugin and pyhidem"
	@echo "                (the plugin built for this CPU; make install HIDEM_NATIVE=OFF: portable)"
	@echo "make test     - install if needed, build/install the other engines (PYHIDEM_ENGINES), run the test suite"
	@echo "                make test PYHIDEM_ENGINES=wheel: only the PyPI wheel (no Open MPI build, no LIGGGHTS)"
	@echo "make lammps-openmpi - LAMMPS 4Feb2025 + Open MPI + the plugin in .lammps-openmpi/"
	@echo "make liggghts - Debian's LIGGGHTS (apt-get install liggghts) when it is missing"
	@echo "make lint     - ruff (check, format --check) and clang-format --dry-run; make test runs it first"
	@echo "make format   - apply ruff format and clang-format"
	@echo "make demo     - install if needed, then run the demo scene"
	@echo "make bench    - benchmarks, results in bench/RESULTS.md"
	@echo "make reproduce - the sea-ice-rate study (about 75 min on 2 cores), report in runs/sea-ice-rate/"
	@echo "make clean    - remove builds and the venv"

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

# What pip installs first, read from pyproject.toml (the one place it is written):
# [build-system].requires, so that the plugin builds without isolation (against the
# very LAMMPS wheel it will be loaded by), [project].dependencies and the test extra.
define READ_REQUIREMENTS
try:
    import tomllib
except ImportError:  # Python < 3.11: the copy pip ships
    from pip._vendor import tomli as tomllib
with open("pyproject.toml", "rb") as f:
    p = tomllib.load(f)
reqs = p["build-system"]["requires"] + p["project"]["dependencies"] + p["project"]["optional-dependencies"]["test"]
print("\n".join(dict.fromkeys(reqs)))
endef
export READ_REQUIREMENTS

$(STAMP): $(PY) $(SOURCES)
	$(PY) -c "$$READ_REQUIREMENTS" > $(VENV)/requirements.txt
	$(PIP) install --quiet -r $(VENV)/requirements.txt
	$(PIP) install --quiet --no-build-isolation --config-settings=cmake.define.HIDEM_NATIVE=$(HIDEM_NATIVE) ".[test]"
	@touch $(STAMP)

# the list, one a line (tests/test_packaging.py checks it against pyproject.toml)
print-requirements: $(PY)
	@$(PY) -c "$$READ_REQUIREMENTS"

install: $(STAMP)

plugin: $(STAMP)

# the style rules: [tool.ruff] of pyproject.toml, lammps-plugin/.clang-format (LAMMPS's style)
CXX_SOURCES := $(wildcard lammps-plugin/src/*.cpp lammps-plugin/src/*.h)
CLANG_FORMAT := $(VENV)/bin/clang-format --style=file:lammps-plugin/.clang-format

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(CLANG_FORMAT) --dry-run -Werror $(CXX_SOURCES)

format: $(STAMP)
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .
	$(CLANG_FORMAT) -i $(CXX_SOURCES)

test: $(STAMP) lint $(ENGINE_TARGETS)
	PYHIDEM_REQUIRE_ENGINES=$(REQUIRED_ENGINES) $(PY) -m pytest -q -rs tests

demo: $(STAMP)
	$(PY) -m pyhidem.demo

# the default study: pyhidem study NAME runs the others (pyhidem/study.py)
reproduce: $(STAMP)
	$(VENV)/bin/pyhidem study sea-ice-rate --out runs/sea-ice-rate --np 2 --jobs 2 --yes \
	  --results docs/reproduction/sea-ice-rate

bench: $(STAMP)
	$(PY) bench/run_all.py

clean:
	rm -rf build $(VENV) *.egg-info .pytest_cache bench/out
include mk/lammps-openmpi.mk mk/liggghts.mk
