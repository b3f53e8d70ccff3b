#!/usr/bin/env bash
# Starts pendulum-lli on the lockstep twin (free loopback ports), drives one episode with the
# Python bang-bang example, stops the daemon with SIGTERM. Usage: scripts/lli_demo.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-${PENDULUM_BUILD_DIR:-$root/build}}"
ready="$(mktemp -u)"
if [ ! -x "$build/bin/pendulum-lli" ]; then
  echo "lli_demo.sh: $build/bin/pendulum-lli not found; build first (./scripts/test.sh or ./scripts/demo.sh)" >&2
  exit 2
fi
"$build/bin/pendulum-lli" --config "$root/config/lli-sim.yaml" --control 'tcp://127.0.0.1:*' \
  --telemetry 'tcp://127.0.0.1:*' --ready-file "$ready" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null || true; wait $daemon || true; rm -f "$ready"' EXIT
for _ in $(seq 200); do
  [ -f "$ready" ] && break
  kill -0 $daemon 2>/dev/null || { echo "lli_demo.sh: pendulum-lli exited before it was ready (see above)" >&2; exit 1; }
  sleep 0.05
done
[ -f "$ready" ] || { echo "lli_demo.sh: pendulum-lli did not become ready within 10 s" >&2; exit 1; }
control="$(sed -n 's/^control_endpoint=//p' "$ready")"
PYTHONPATH="$build/python:$root/proto/python" /usr/bin/python3 "$root/proto/python/lli_bang_bang.py" \
  --endpoint "$control"
