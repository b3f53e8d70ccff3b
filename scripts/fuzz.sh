#!/usr/bin/env bash
# Fuzzes the daemon's message handling (lli/fuzz) under ASan + UBSan + LSan for a bounded time.
#   scripts/fuzz.sh [SECONDS] [libFuzzer flags...]     default 60 s; e.g. scripts/fuzz.sh 0 -runs=10000000
# Builds in ${PENDULUM_FUZZ_BUILD_DIR:-build-fuzz} with clang; keeps the grown corpus there
# (corpus/), seeds it from pendulum-lli-fuzz-corpus and lli/fuzz/regressions/ (past findings).
# Exits non-zero on any crash, leak, sanitizer report, timeout or safety-rule violation; the
# reproducer is left in artifacts/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PENDULUM_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${1:-60}"
shift || true
jobs="${PENDULUM_JOBS:-2}"

command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (scripts/bootstrap.sh installs clang)" >&2; exit 2; }
flags="-fsanitize=address,undefined,fuzzer-no-link -fsanitize-coverage-ignorelist=$root/lli/fuzz/coverage-ignore.txt -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DPENDULUM_FUZZ=ON -DPENDULUM_NATIVE=OFF -DPENDULUM_BUILD_TESTS=OFF \
    -DPENDULUM_BUILD_BENCHMARKS=OFF >/dev/null
fi
cmake --build "$build" --target pendulum-lli-fuzz pendulum-lli-fuzz-corpus -j"$jobs" -- --no-print-directory >/dev/null

mkdir -p "$build/corpus" "$build/seeds" "$build/artifacts"
"$build/bin/pendulum-lli-fuzz-corpus" "$build/seeds" >/dev/null
rm -f "$build"/artifacts/*
log="$build/fuzz.log"
time_flag=()
[ "$seconds" != 0 ] && time_flag=(-max_total_time="$seconds")
span="for $seconds s"; [ "$seconds" = 0 ] && span="until the given limit"
echo "fuzz.sh: fuzzing pendulum-lli's message handling $span (log: $log)" >&2
set +e
UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
  "$build/bin/pendulum-lli-fuzz" "$build/corpus" "$build/seeds" "$root/lli/fuzz/regressions" \
    "${time_flag[@]}" -max_len=2048 -timeout=10 -rss_limit_mb=2048 -detect_leaks=1 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/" "$@" >"$log" 2>&1
status=$?
set -e
grep -E "^(stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb)|^#[0-9]+ *DONE" "$log" >&2 || true
if [ $status -ne 0 ] || ls "$build"/artifacts/* >/dev/null 2>&1 || \
   grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|safety rule violated" "$log"; then
  echo "fuzz.sh: FAILED (exit $status); see $log and $build/artifacts/" >&2
  grep -E "ERROR|runtime error|safety rule" "$log" | head -5 >&2 || true
  exit 1
fi
echo "fuzz.sh: no finding" >&2
