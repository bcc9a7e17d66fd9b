# topocoll — the two commands: `make demo` and `make test` (see README.md).
# Both install what is missing (scripts/bootstrap.sh), build incrementally and are
# fast when nothing changed.

BUILD   ?= build/cpp
VENV    ?= .venv
PY      := $(VENV)/bin/python
OUT     ?= out
CMAKE_BUILD_TYPE ?= Release

.PHONY: all demo test bootstrap configure build ctest pytest python bench clean

all: build

bootstrap:
	@scripts/bootstrap.sh

$(BUILD)/build.ninja: CMakeLists.txt | bootstrap
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=$(CMAKE_BUILD_TYPE)

configure: bootstrap $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD)

ctest: build
	ctest --test-dir $(BUILD) --output-on-failure

python: bootstrap
	$(PY) -m pip install -q --no-build-isolation .

pytest: python
	cd tests/python && ../../$(PY) -m pytest -q

test: build
	$(MAKE) --no-print-directory ctest
	$(MAKE) --no-print-directory pytest

demo: build
	$(BUILD)/topocoll demo --out $(OUT)

bench: configure python
	$(PY) -m pip install -q -r bench/requirements.txt
	cmake --build $(BUILD) --target benchmarks
	@echo "bench programs are in $(BUILD)/bench/, Python benches in bench/ (see bench/README.md)"

clean:
	rm -rf build $(OUT)
