# topocoll — the two commands: `make demo` and `make test` (see README.md).
# Both install what is missing (scripts/bootstrap.sh), build incrementally and are
# fast when nothing changed. One CMake build tree serves C++ and Python: `pip install`
# packages the extension module and the command built there.

BUILD   ?= build/cpp
SANITIZE_BUILD ?= build/sanitize
TSAN_BUILD ?= build/tsan
VENV    ?= .venv
PY      := $(VENV)/bin/python
OUT     ?= out
CMAKE_BUILD_TYPE ?= Release
# ccache keys relative to the checkout: every clone of the repository (a CI clone, a
# worktree) shares the cache entries of the others.
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1
# Extra CMake arguments, e.g. CMAKE_ARGS=-DTOPOCOLL_WERROR=ON (CI).
CMAKE_ARGS ?=
PYTHON_CMAKE_ARGS = -DTOPOCOLL_BUILD_PYTHON=ON -DPython_EXECUTABLE=$(abspath $(PY)) \
                    -Dpybind11_DIR=$$($(PY) -m pybind11 --cmakedir)

.PHONY: all demo test bootstrap configure build ctest pytest python bench check format sanitize tsan clean

all: build

bootstrap:
	@scripts/bootstrap.sh

$(BUILD)/build.ninja: CMakeLists.txt | bootstrap
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE) $(PYTHON_CMAKE_ARGS) $(CMAKE_ARGS)

configure: bootstrap $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD)

ctest: build
	ctest --test-dir $(BUILD) --output-on-failure

# Packages what `build` compiled (no second compilation of the library).
python: build
	$(PY) -m pip install -q --no-build-isolation -C cmake.define.TOPOCOLL_PREBUILT_DIR=$(abspath $(BUILD)) .

pytest: python
	cd tests/python && TOPOCOLL_CLI=$(abspath $(VENV))/bin/topocoll ../../$(PY) -m pytest -q

test: build
	$(MAKE) --no-print-directory ctest
	$(MAKE) --no-print-directory pytest

demo: build python
	$(BUILD)/topocoll demo --out $(OUT)
	$(PY) -m topocoll pictures --out $(OUT)

# The checks CI adds to `make test`: layers, formatting, lint, types.
check: python
	scripts/check.sh

# Rewrites the tree with the formatters that `check` verifies.
format: bootstrap
	scripts/check.sh --fix

# A Debug build with AddressSanitizer and UndefinedBehaviorSanitizer running ctest
# and the pytest suite (the extension module instrumented too).
sanitize: bootstrap
	scripts/sanitize.sh $(SANITIZE_BUILD)

# Python threads on shared complexes under ThreadSanitizer (tests/python/test_threads.py).
tsan: bootstrap
	scripts/tsan.sh $(TSAN_BUILD)

bench: configure python
	$(PY) -m pip install -q -r bench/requirements.txt
	cmake --build $(BUILD) --target benchmarks
	@echo "bench programs are in $(BUILD)/bench/, Python benches in bench/ (see bench/README.md)"

clean:
	rm -rf build $(OUT)
