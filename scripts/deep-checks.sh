#!/usr/bin/env bash
# The slow checks, kept out of the test command so that it stays within CI's time: the daemon's
# and the sim's tests once more under AddressSanitizer + UndefinedBehaviorSanitizer
# (scripts/sanitizers.sh, build-san/), then a bounded libFuzzer run
# over the daemon's message handling (scripts/fuzz.sh, clang, build-fuzz/). Each installs nothing
# beyond what scripts/bootstrap.sh installs, so run ./scripts/test.sh (or bootstrap.sh) first.
#   scripts/deep-checks.sh               # both; about 10 min on 2 cores with no compiler cache
#   PENDULUM_FUZZ_SECONDS=600 scripts/deep-checks.sh
#   PENDULUM_SANITIZERS=0 / PENDULUM_FUZZ_SECONDS=0 skip one of them.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/bootstrap.sh"   # packages (clang for the fuzzer) and the normal build
if [ "${PENDULUM_SANITIZERS:-1}" != 0 ]; then
  "$root/scripts/sanitizers.sh"
fi
if [ "${PENDULUM_FUZZ_SECONDS:-60}" != 0 ]; then
  "$root/scripts/fuzz.sh" "${PENDULUM_FUZZ_SECONDS:-60}"
fi
