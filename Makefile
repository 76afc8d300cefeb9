# The README's commands. Set-up is idempotent: a second run with nothing changed only
# re-checks and re-runs.
#   make report   build and write the report to ./flexarm-report
#   make test     build, then run ctest (C++) and pytest (Python)
#   make bench    run the benchmarks under bench/ (not part of make test)

PYTHON ?= python3
VENV ?= .venv
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
REPORT_ARGS ?=

# The stubs of _core are generated text (make stubs) that make test compares with the module:
# both generators of that text are pinned, so that a fresh clone gives the same stubs.
PYBIND11_VERSION := 3.1.0
STUBGEN_VERSION := 2.5.5

PY := $(VENV)/bin/python
CMAKE := $(VENV)/bin/cmake
SOURCES := $(shell find cpp python cmake -type f -not -name '*.pyc' 2>/dev/null) CMakeLists.txt pyproject.toml
CPP_TEST_SOURCES := $(shell find tests/cpp examples -type f 2>/dev/null)

.PHONY: report test test-cpp test-python bench stubs system-packages optional-packages clean

report: $(BUILD)/.installed $(VENV)/.deps
	$(PY) -m flexarm report $(REPORT_ARGS)

# One make with three jobs: the set-up's downloads (the Python packages the module's build
# does not need, the optional Debian packages) run while the module compiles; pytest needs
# the module and those downloads, not the C++ tests, so the C++ tests compile (at a lower
# priority, their log in $(BUILD)/tests-build.log) while pytest runs: on 2 cores pytest
# leaves most of a core idle.
test:
	@$(MAKE) --no-print-directory -j3 test-cpp test-python

test-cpp: $(BUILD)/.installed
	@echo "flexarm: building the C++ tests (log: $(BUILD)/tests-build.log)"
	@nice -n 10 $(CMAKE) --build $(BUILD)/cpp -j $(JOBS) > $(BUILD)/tests-build.log 2>&1 \
	  || (cat $(BUILD)/tests-build.log; exit 1)
	$(VENV)/bin/ctest --test-dir $(BUILD)/cpp --output-on-failure -j $(JOBS)

test-python: $(BUILD)/.installed $(VENV)/.deps optional-packages
	$(PY) -m pytest -q

bench: $(BUILD)/.installed $(VENV)/.deps
	$(CMAKE) --build $(BUILD)/cpp -j $(JOBS)
	$(PY) bench/run.py --build-dir $(BUILD)/cpp

# Regenerate the type stubs of the compiled module (python/flexarm/_core/, a stub package: the
# module has the submodule limits) after a change to python/bindings/; `make test` checks them
# against the module (tests/python/test_stubs.py).
stubs: $(BUILD)/.installed $(VENV)/.deps
	rm -rf $(BUILD)/stubs
	cd $(BUILD) && $(abspath $(PY)) -m pybind11_stubgen flexarm._core -o stubs
	rm -rf python/flexarm/_core
	cp -r $(BUILD)/stubs/flexarm/_core python/flexarm/_core

system-packages:
	@bash .ci/system-packages.sh

optional-packages: | system-packages
	@bash .ci/system-packages.sh --optional

# The Python packages in two steps: what the module's build needs first, the rest (the
# runtime, the tests' and the optional extras') while the module compiles. The second pip
# adds packages beside the first's and changes none of them.
$(VENV)/.build-deps: pyproject.toml | system-packages
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "scikit-build-core>=0.10" "pybind11==$(PYBIND11_VERSION)" \
	  "cmake>=3.16" ninja
	touch $@

$(VENV)/.deps: $(VENV)/.build-deps
	$(PY) -m pip install -q "numpy>=1.24" "scipy>=1.10" "matplotlib>=3.7" "pytest>=7.4" \
	  "control>=0.10" "dask[distributed]>=2024.8" "pyarrow>=15" "playwright>=1.40" \
	  "nfoursid>=1.0" "pyuff>=2.4" "fmpy>=0.3.20" \
	  "pybind11-stubgen==$(STUBGEN_VERSION)"
	touch $@

# One CMake build tree, $(BUILD)/cpp, compiles the C++ core once for everything:
# scikit-build-core configures it with the C++ tests and examples switched on and builds the
# module (and the FMU library), pip installs them from it; test-cpp and bench build the rest
# in the same tree, and ctest runs in it. A plain `pip install .`
# builds only the module (the tests and install rules are off by default there), and
# `cmake -S . -B dir` still builds the C++ project on its own.
$(BUILD)/.installed: $(VENV)/.build-deps $(SOURCES) $(CPP_TEST_SOURCES)
	@echo "flexarm: building the C++ core and the module in $(BUILD)/cpp (several minutes the first time, seconds after)"
	CMAKE_BUILD_PARALLEL_LEVEL=$(JOBS) $(PY) -m pip install -q --no-build-isolation --no-deps \
	  -Cbuild-dir=$(BUILD)/cpp -Ccmake.define.FLEXARM_BUILD_TESTS=ON \
	  -Ccmake.define.FLEXARM_INSTALL=ON "-Cbuild.targets=_core;flexarm_fmu" .
	@touch $@

clean:
	rm -rf $(BUILD) flexarm-report
