#!/usr/bin/env bash
# The README's main command, the full demo:
# installs and builds what is missing, starts pendulum-lli with the simulated twin, trains
# config/dqn-fast.yaml against it over the network until the paper's protocol scores 0.90,
# evaluates the best checkpoint through the daemon (score table) and writes the curves over the
# authors' (runs/demo/dqn-curves.png). Extra arguments go to `pendulum-dqn train`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The demo needs two programs (and what they link), not the tests and benchmarks.
PENDULUM_BUILD_TARGETS="${PENDULUM_BUILD_TARGETS-pendulum-lli pendulum-dqn}"
source "$root/scripts/bootstrap.sh"
bin="${PENDULUM_BUILD_DIR:-$root/build}/bin"
out="${PENDULUM_DEMO_OUT:-$root/runs/demo}"
rm -rf "$out"; mkdir -p "$out"
# 1. pendulum-lli serves the simulated twin (lockstep) on a free loopback port.
source "$root/scripts/lli_daemon.sh"
lli_start "$bin/pendulum-lli" "$out" --config "$root/config/lli-sim.yaml"
endpoint="$LLI_ENDPOINT"
say "pendulum-lli serves the twin on $endpoint; training config/dqn-fast.yaml against it until the score reaches 0.90"
# 2. DQN learns the swing-up over the network (stops once the protocol's score reaches 0.90).
"$bin/pendulum-dqn" train --config "$root/config/dqn-fast.yaml" --run-dir "$out/dqn" --env "$endpoint" \
  --set eval.stop_at_target=true "$@"
# 3. The best checkpoint, scored with the paper's protocol through the daemon; the curves.
say "evaluating the best checkpoint through the daemon (10 episodes from +10° to -10°)"
"$bin/pendulum-dqn" eval --checkpoint "$out/dqn/best.pb" --env "$endpoint"
/usr/bin/python3 "$root/scripts/plot_dqn.py" "$out/dqn" --out "$out/dqn-curves.png"
rel() { realpath --relative-to="$PWD" "$1"; }
cat >&2 <<TXT

pendulum: done. Where to look next:
  the curves (ours over the authors'):  $(rel "$out/dqn-curves.png")
  the run folder (config, learning.csv, inference.csv, checkpoints, log):  $(rel "$out/dqn")
Commands to try next:
  $(rel "$bin")/pendulum-dqn eval --checkpoint $(rel "$out/dqn")/best.pb --trajectory traj.csv
  $(rel "$bin")/pendulum-dqn train --config config/dqn-paper.yaml --run-dir runs/paper-12V     # the paper's preset, a few minutes
  $(rel "$bin")/pendulum-lli --config config/lli-sim.yaml          # a daemon in one terminal, then in another:
  $(rel "$bin")/pendulum-dqn train --config config/dqn-fast.yaml --run-dir runs/remote --env tcp://127.0.0.1:10010
  scripts/dashboard.py --endpoint tcp://127.0.0.1:10010 --run-dir runs/remote   # and a third: the live pendulum and the curves in a browser
TXT
