#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs every test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/bootstrap.sh"
cd "${PENDULUM_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)" --timeout 600 "$@"
