#!/usr/bin/env bash
# The thread-safety job: the library and the extension module built with
# ThreadSanitizer, then the Python threads stress test (tests/python/test_threads.py)
# on it. Any race report stops the run with a non-zero status.
#   scripts/tsan.sh [BUILD_DIR]   (default build/tsan)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build=${1:-build/tsan}
py="$root/.venv/bin/python"

cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
  -DTOPOCOLL_SANITIZE=thread -DCGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE=TRUE \
  -DTOPOCOLL_BUILD_PYTHON=ON -DPython_EXECUTABLE="$py" -Dpybind11_DIR="$("$py" -m pybind11 --cmakedir)"
cmake --build "$build" --target _core topocoll_python_sources

# Python is not instrumented: the TSan runtime is preloaded so that it comes first. It
# still sees every lock and thread (it intercepts pthreads), so the GIL's hand-overs
# order what the instrumented code does; CPython's and numpy's own accesses go unchecked.
export TSAN_OPTIONS="halt_on_error=1:abort_on_error=1:second_deadlock_stack=1:suppressions=$root/scripts/tsan.supp"
(cd tests/python && LD_PRELOAD="$(gcc -print-file-name=libtsan.so)" PYTHONPATH="$root/$build/python" \
  "$py" -m pytest -q -p no:cacheprovider test_threads.py)
