#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs every test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# PENDULUM_ARCH=arm64: the Raspberry Pi's architecture, cross-built and tested under qemu.
if [ -n "${PENDULUM_ARCH:-}" ] && [ "$PENDULUM_ARCH" != "$(dpkg --print-architecture)" ]; then
  [ -x "$root/scripts/cross/$PENDULUM_ARCH.sh" ] || { echo "no cross build for '$PENDULUM_ARCH' (scripts/cross/)" >&2; exit 2; }
  exec "$root/scripts/cross/$PENDULUM_ARCH.sh" test "$@"
fi
source "$root/scripts/bootstrap.sh"
cd "${PENDULUM_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)" --timeout 600 "$@"

# After the normal run: the daemon's tests again under ASan + UBSan (a reduced set of
# targets, see scripts/sanitizers.sh), then a bounded fuzz run that fails on any finding.
# PENDULUM_SANITIZERS=0 / PENDULUM_FUZZ_SECONDS=0 skip them (e.g. when iterating on one test).
if [ "${PENDULUM_SANITIZERS:-1}" != 0 ]; then
  "$root/scripts/sanitizers.sh"
fi
if [ "${PENDULUM_FUZZ_SECONDS:-60}" != 0 ]; then
  "$root/scripts/fuzz.sh" "${PENDULUM_FUZZ_SECONDS:-60}"
fi
