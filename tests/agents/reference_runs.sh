#!/usr/bin/env bash
# Fixed-seed Q-learning runs (the fast twin path, and the sim::Environment path with action
# noise) must reproduce tests/data/agents/*: learning.csv without its wall_s column, inference.csv
# byte for byte. How the files were made: tests/data/agents/README.md.
set -euo pipefail
qlearn="$1"; root="$2"; tmp="$3"
rm -rf "$tmp"; mkdir -p "$tmp"
data="$root/tests/data/agents"
run() {  # name, then --set arguments
  local name="$1"; shift
  "$qlearn" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/$name" "$@" > "$tmp/$name.log" 2>&1 \
    || { cat "$tmp/$name.log" >&2; echo "FAIL: $name did not train" >&2; exit 1; }
  cut -d, -f1-4,6 "$tmp/$name/learning.csv" | cmp - "$data/$name.learning.csv" \
    || { echo "FAIL: $name learning.csv differs from the reference" >&2; exit 1; }
  cmp "$tmp/$name/inference.csv" "$data/$name.inference.csv" \
    || { echo "FAIL: $name inference.csv differs from the reference" >&2; exit 1; }
}
run qlearn-fast --set qlearning.episodes=500 --set qlearning.log_every_episodes=10
run qlearn-noise --set qlearning.episodes=200 --set env.action_noise_percent=2 --set eval.every_steps=5000
echo "reference runs ok"
