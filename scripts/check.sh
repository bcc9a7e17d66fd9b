#!/usr/bin/env bash
# The checks CI adds to `make test`: the layer check, clang-format on the C++ tree,
# ruff (lint and format) on the Python tree, the _core stub up to date, mypy --strict.
#   scripts/check.sh         check, exit 1 on the first failing check
#   scripts/check.sh --fix   rewrite the tree with the formatters instead
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bin="$root/.venv/bin"
fix=false
[ "${1:-}" = "--fix" ] && fix=true

cxx_files() { git ls-files '*.cpp' '*.hpp' '*.h'; }
py_paths=(python bench examples tests/python scripts)

if $fix; then
  cxx_files | xargs "$bin/clang-format" -i
  "$bin/ruff" check --fix "${py_paths[@]}"
  "$bin/ruff" format "${py_paths[@]}"
  exit 0
fi

echo "check: layers"
"$bin/python" scripts/check_layers.py
echo "check: clang-format"
cxx_files | xargs "$bin/clang-format" --dry-run --Werror
echo "check: ruff"
"$bin/ruff" check "${py_paths[@]}"
"$bin/ruff" format --check "${py_paths[@]}"
echo "check: _core.pyi matches the extension module"
"$bin/python" scripts/stubs.py --check
echo "check: mypy --strict"
"$bin/mypy" --strict python/topocoll examples
echo "check: all passed"
