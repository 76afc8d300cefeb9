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

PY := $(VENV)/bin/python
CMAKE := $(VENV)/bin/cmake
SOURCES := $(shell find cpp python cmake -type f -not -name '*.pyc' 2>/dev/null) CMakeLists.txt pyproject.toml
CPP_TEST_SOURCES := $(shell find tests/cpp examples -type f 2>/dev/null)

.PHONY: report test test-cpp test-python bench stubs system-packages clean

report: $(BUILD)/.installed
	$(PY) -m flexarm report $(REPORT_ARGS)

test: test-cpp test-python

test-cpp: $(BUILD)/cpp/.built
	$(VENV)/bin/ctest --test-dir $(BUILD)/cpp --output-on-failure -j $(JOBS)

test-python: $(BUILD)/.installed
	$(PY) -m pytest -q

bench: $(BUILD)/.installed $(BUILD)/cpp/.built
	$(PY) bench/run.py --build-dir $(BUILD)/cpp

# Regenerate the type stubs of the compiled module after a change to python/bindings/.
stubs: $(BUILD)/.installed
	$(PY) -m pip install -q pybind11-stubgen
	cd $(BUILD) && $(abspath $(PY)) -m pybind11_stubgen flexarm._core -o stubs
	cp $(BUILD)/stubs/flexarm/_core.pyi python/flexarm/_core.pyi

system-packages:
	@bash .ci/system-packages.sh

$(VENV)/.deps: pyproject.toml | system-packages
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "numpy>=1.24" "scipy>=1.10" "matplotlib>=3.7" "pytest>=7.4" \
	  "scikit-build-core>=0.10" "pybind11>=2.12" "cmake>=3.16" ninja "control>=0.10"
	touch $@

# The Python package, built by scikit-build-core into a persistent build directory so that
# a rebuild is incremental.
$(BUILD)/.installed: $(VENV)/.deps $(SOURCES)
	$(PY) -m pip install -q --no-build-isolation --no-deps -Cbuild-dir=$(BUILD)/py .
	@mkdir -p $(BUILD) && touch $@

# The C++ library and its tests, as a top-level CMake project.
$(BUILD)/cpp/.built: $(VENV)/.deps $(SOURCES) $(CPP_TEST_SOURCES)
	$(CMAKE) -S . -B $(BUILD)/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release -DFLEXARM_BUILD_TESTS=ON
	$(CMAKE) --build $(BUILD)/cpp -j $(JOBS)
	touch $@

clean:
	rm -rf $(BUILD) flexarm-report
