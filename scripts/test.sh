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

# The sanitizer and fuzz runs are slower than CI allows: scripts/deep-checks.sh runs them.
