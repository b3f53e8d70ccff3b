#!/usr/bin/env bash
# The README's main command. Installs what is missing, builds, then runs the demo:
# a simulated swing-up rollout of the full model with the built-in energy-pumping policy.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/bootstrap.sh"
bin="${PENDULUM_BUILD_DIR:-$root/build}/bin"
"$bin/pendulum-sim" rollout --policy bang-bang --steps 800 -o "${PENDULUM_DEMO_OUT:-/dev/null}"
