#!/usr/bin/env bash
# The sanitizer job: a Debug build with AddressSanitizer and UndefinedBehaviorSanitizer
# (the library, the tests, the CLI and the extension module), then ctest and the
# pytest suite on it. Any report stops the run with a non-zero status.
#   scripts/sanitize.sh [BUILD_DIR]   (default build/sanitize)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build=${1:-build/sanitize}
py="$root/.venv/bin/python"

# Debug (assertions, debug info) at -O1: ASan's recommended level, several times faster
# than -O0 on the long tests (10^6 integrator steps) and still exact in its reports.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
  -DTOPOCOLL_SANITIZE=address,undefined -DCGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE=TRUE \
  -DTOPOCOLL_WERROR=ON -DTOPOCOLL_BUILD_PYTHON=ON -DPython_EXECUTABLE="$py" \
  -Dpybind11_DIR="$("$py" -m pybind11 --cmakedir)"
cmake --build "$build"

export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
# Mesa's own leaks (the off-screen GL the render tests open) are suppressed, ours not.
export LSAN_OPTIONS=suppressions="$root/scripts/lsan.supp":print_suppressions=0
ctest --test-dir "$build" --output-on-failure -j2

# Python is not instrumented: the ASan runtime is preloaded so that it comes first, and
# libstdc++ with it, or ASan's __cxa_throw interceptor finds no real one (python does not
# link libstdc++) and aborts at the first C++ exception. CPython keeps objects alive
# until exit by design, so leaks are not reported there.
asan="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libstdc++.so)"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
(cd tests/python && LD_PRELOAD="$asan" PYTHONPATH="$root/$build/python" TOPOCOLL_CLI="$root/$build/topocoll" \
  "$py" -m pytest -q -p no:cacheprovider)
