#!/usr/bin/env bash
# The MGS front-end fuzzer: builds tests/fuzz/fuzz_mgs.cpp (lexer, parser, checker and
# lowering, no runner) with clang, libFuzzer, ASan and UBSan into build/fuzz, then
# fuzzes it for SECONDS (default 60) from the example programs, the error corpus and
# the inputs kept in tests/fuzz/corpus. New inputs go to a temporary folder; a crash,
# a leak or a timeout is saved in build/fuzz/artifacts/ and the status is non-zero.
#   scripts/fuzz_mgs.sh [SECONDS] [extra libFuzzer args, e.g. -runs=1000000]
# Environment: FUZZ_CXX (default clang++-16), FUZZ_BUILD_JOBS (default nproc).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
seconds=${1:-60}
shift || true
build=build/fuzz
cxx=${FUZZ_CXX:-clang++-16}
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1

if ! command -v "$cxx" >/dev/null; then
  echo "fuzz_mgs: $cxx not found (scripts/bootstrap.sh installs clang-16, lld-16, llvm-16, libclang-rt-16-dev)" >&2
  exit 1
fi
launcher=""
if command -v ccache >/dev/null; then launcher=ccache; fi

# What the lowering needs and nothing more: the front end (src/lang but the runner,
# run.cpp), the IR constructors (rewrite/expr, the rule and patch builders in
# rewrite/compile), record types and field types. The rest of these files (plans over
# a Complex, building a GBF) is dead here: --gc-sections with lld drops it and its
# references; a live reference to anything else fails the link.
lang_sources=()
for f in src/lang/*.cpp; do
  [ "$f" = src/lang/run.cpp ] || lang_sources+=("$f")
done
sources=(
  tests/fuzz/fuzz_mgs.cpp "${lang_sources[@]}"
  src/rewrite/expr.cpp src/rewrite/compile/compile_transformation.cpp
  src/rewrite/compile/compile_patch.cpp
  src/values/record.cpp src/values/field_type.cpp src/core/error.cpp
)

mkdir -p "$build"
flags="-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
-ffunction-sections -fdata-sections -Iinclude -Isrc -I/usr/include/eigen3"
# A generated makefile: objects are rebuilt when a source, a header it includes or
# the flags change; ccache shares them with other clones of the repository.
{
  echo "CXX := $launcher $cxx"
  echo "FLAGS := $flags"
  echo "OBJS := ${sources[*]/#/$build/obj/}"
  echo 'OBJS := $(OBJS:.cpp=.o)'
  echo "$build/fuzz_mgs: \$(OBJS)"
  echo "	\$(CXX) -fsanitize=fuzzer,address,undefined -fuse-ld=lld -Wl,--gc-sections \$(OBJS) -o \$@"
  echo "$build/obj/%.o: %.cpp $build/fuzz.mk"
  echo "	@mkdir -p \$(@D)"
  echo "	\$(CXX) \$(FLAGS) -MMD -MP -c \$< -o \$@"
  echo '-include $(OBJS:.o=.d)'
} >"$build/fuzz.mk.new"
if cmp -s "$build/fuzz.mk.new" "$build/fuzz.mk"; then rm "$build/fuzz.mk.new"; else mv "$build/fuzz.mk.new" "$build/fuzz.mk"; fi
start=$SECONDS
make --no-print-directory -f "$build/fuzz.mk" -j"${FUZZ_BUILD_JOBS:-$(nproc)}" "$build/fuzz_mgs"
echo "fuzz_mgs: build $((SECONDS - start)) s"

# Seeds are copied so that libFuzzer writes only into the temporary corpus.
tmp=$(mktemp -d "${TMPDIR:-/tmp}/fuzz_mgs.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/corpus" "$tmp/seeds" "$build/artifacts"
shopt -s nullglob
for f in examples/mgs/*.mgs tests/cpp/lang/errors/*.mgs tests/fuzz/corpus/*; do
  [ -f "$f" ] && cp "$f" "$tmp/seeds/$(echo "$f" | tr / _)"
done
shopt -u nullglob
echo "fuzz_mgs: $(ls "$tmp/seeds" | wc -l) seed inputs, $seconds s"

symbolizer=$(command -v llvm-symbolizer-16 || command -v llvm-symbolizer || true)
if [ -n "$symbolizer" ]; then export ASAN_SYMBOLIZER_PATH="$symbolizer"; fi
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# The whole log is kept in build/fuzz/last.log; the console skips the NEW and REDUCE
# lines (one per corpus input found, and the new functions) and keeps the pulses, the reports and the stats.
log="$build/last.log"
status=0
"$build/fuzz_mgs" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -max_len=4096 \
  -dict=tests/fuzz/mgs.dict -artifact_prefix="$build/artifacts/" -print_final_stats=1 \
  "$@" "$tmp/corpus" "$tmp/seeds" 2>&1 | tee "$log" |
  grep --line-buffered -Ev '^(#[0-9]+[[:space:]]+(NEW|REDUCE) |[[:space:]]+NEW_FUNC)' ||
  status=${PIPESTATUS[0]}

done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1 || true)
rate=$(grep -E '^stat::average_exec_per_sec:' "$log" | awk '{print $2}' || true)
echo "fuzz_mgs: ${done_line:-no DONE line}; ${rate:-?} exec/s; $(ls "$tmp/corpus" | wc -l) new corpus inputs"
if [ "$status" -ne 0 ]; then
  echo "fuzz_mgs: FAILED (status $status); inputs in $build/artifacts/:" >&2
  ls -t "$build/artifacts" | head -5 >&2
fi
exit "$status"
