#!/usr/bin/env bash
# The daemon's and the sim's tests once more under AddressSanitizer + UndefinedBehaviorSanitizer
# (+ LeakSanitizer), in ${PENDULUM_SAN_BUILD_DIR:-build-san}. To fit CI's two cores it builds only
# the targets below (sim, lli, the agents' client, the CURVE tests) instead of the whole project;
# the fault-injection scripts then drive the sanitized pendulum-lli. Any report fails the run
# (halt_on_error; a daemon exiting with a leak report fails its "stops cleanly" check).
# Left out here: "no lost work" (agents are not built sanitized) and the hostile-client attacks
# (their RSS and next-tick bounds measure the release build; ASan's quarantine and slowdown make
# them meaningless; fd-reuse, hello-log and reset-theta still run here).
#   scripts/sanitizers.sh [ctest args...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PENDULUM_SAN_BUILD_DIR:-$root/build-san}"
jobs="${PENDULUM_JOBS:-$(nproc)}"
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Debug -DPENDULUM_NATIVE=OFF \
    -DPENDULUM_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
targets=(test_sim pendulum-sim test_lli test_lli_integration pendulum-lli test_reliability_curve
         pendulum_proto_python)
cmake --build "$build" --target "${targets[@]}" -j"$jobs" -- --no-print-directory >/dev/null || \
  cmake --build "$build" --target "${targets[@]}" -j1
cd "$build"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
echo "sanitizers.sh: ASan + UBSan tests in $build" >&2
ctest --output-on-failure -j"$jobs" --timeout 300 \
  -R '^(sim:|lli:|reliability:)' -E 'no lost work|hostile client: (sub-|control-|oversized|flood|churn)' "$@"
