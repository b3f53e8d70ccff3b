#!/usr/bin/env bash
# The README's main command, the full demo:
# installs and builds what is missing, starts pendulum-lli with the simulated twin, trains
# config/dqn-fast.yaml against it over the network until the paper's protocol scores 0.90,
# evaluates the best checkpoint through the daemon (score table) and writes the curves over the
# authors' (runs/demo/dqn-curves.png). Extra arguments go to `pendulum-dqn train`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/bootstrap.sh"
bin="${PENDULUM_BUILD_DIR:-$root/build}/bin"
out="${PENDULUM_DEMO_OUT:-$root/runs/demo}"
rm -rf "$out"; mkdir -p "$out"
# 1. pendulum-lli serves the simulated twin (lockstep) on a free loopback port.
"$bin/pendulum-lli" --config "$root/config/lli-sim.yaml" --control 'tcp://127.0.0.1:*' \
  --telemetry 'tcp://127.0.0.1:*' --ready-file "$out/lli.ready" --log-level warn > "$out/lli.log" 2>&1 &
lli=$!
trap 'kill $lli 2>/dev/null || true; wait $lli 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -f "$out/lli.ready" ] && break; sleep 0.1; done
endpoint=$(sed -n 's/^control_endpoint=//p' "$out/lli.ready")
# 2. DQN learns the swing-up over the network (stops once the protocol's score reaches 0.90).
"$bin/pendulum-dqn" train --config "$root/config/dqn-fast.yaml" --run-dir "$out/dqn" --env "$endpoint" \
  --set eval.stop_at_target=true "$@"
# 3. The best checkpoint, scored with the paper's protocol through the daemon; the curves.
"$bin/pendulum-dqn" eval --checkpoint "$out/dqn/best.pb" --env "$endpoint"
/usr/bin/python3 "$root/scripts/plot_dqn.py" "$out/dqn" --out "$out/dqn-curves.png"
