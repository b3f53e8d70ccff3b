#!/usr/bin/env bash
# Soak test (not in CI): pendulum-lli in real time on the twin with a training agent
# (pendulum-qlearn over tcp) and two telemetry observers for MINUTES (default 10); prints the
# daemon's memory growth, overruns, watchdog events and the telemetry messages observers lost.
#   scripts/soak.sh [MINUTES] [--agent steady] [--out figures.json]
# Uses the programs in ${PENDULUM_BUILD_DIR:-build} (run scripts/bootstrap.sh first).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${PENDULUM_BUILD_DIR:-$root/build}"
minutes="${1:-10}"
shift || true
for b in pendulum-lli pendulum-qlearn; do
  [ -x "$build/bin/$b" ] || { echo "soak.sh: $build/bin/$b missing (build first: scripts/bootstrap.sh)" >&2; exit 2; }
done
export PYTHONPATH="$build/python:$root/proto/python"
export PENDULUM_LLI_BIN="$build/bin/pendulum-lli" PENDULUM_SOURCE_ROOT="$root"
exec /usr/bin/python3 "$root/scripts/soak.py" --minutes "$minutes" --bin-dir "$build/bin" "$@"
