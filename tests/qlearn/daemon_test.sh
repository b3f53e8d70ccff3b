#!/usr/bin/env bash
# A short pendulum-qlearn training through pendulum-lli (its simulated twin in lockstep) completes,
# writes its run folder, and learns exactly what the in-process twin learns (lockstep episodes
# equal the in-process twin's, so the two learning.csv files agree but for wall time).
set -euo pipefail
qlearn="$1"; lli="$2"; root="$3"; tmp="$4"
rm -rf "$tmp"; mkdir -p "$tmp"
source "$root/scripts/lli_daemon.sh"

lli_start "$lli" "$tmp" --config "$root/config/lli-sim.yaml" --set twin.model.kind=basic --set twin.model.U=8.47
endpoint="$LLI_ENDPOINT"

sets=(--set qlearning.episodes=300 --set qlearning.log_every_episodes=1 --set eval.every_steps=5000
      --set eval.per_decade=0 --set qlearning.checkpoint_every_steps=4000)
"$qlearn" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/remote" --env "$endpoint" "${sets[@]}" \
  || lli_fail "train through the daemon"
for f in config.yaml learning.csv inference.csv checkpoint.bin train.log summary.json; do
  [ -s "$tmp/remote/$f" ] || lli_fail "missing $f"
done
grep -q "daemon at $endpoint" "$tmp/remote/train.log" || lli_fail "the log does not name the daemon"
grep -q '"environment": "tcp://' "$tmp/remote/summary.json" || lli_fail "summary does not name the daemon"
[ "$(wc -l < "$tmp/remote/learning.csv")" -eq 301 ] || lli_fail "learning.csv should have 300 rows"

"$qlearn" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/local" "${sets[@]}" || lli_fail "local train"
cut -d, -f1-4,6 "$tmp/remote/learning.csv" > "$tmp/remote.cut"
cut -d, -f1-4,6 "$tmp/local/learning.csv" > "$tmp/local.cut"
cmp -s "$tmp/remote.cut" "$tmp/local.cut" || { diff "$tmp/remote.cut" "$tmp/local.cut" | head >&2; lli_fail "remote and local runs differ"; }
cmp -s "$tmp/remote/inference.csv" "$tmp/local/inference.csv" || lli_fail "remote and local evaluations differ"

# eval through the daemon too.
"$qlearn" eval --checkpoint "$tmp/remote/checkpoint.bin" --env "$endpoint" > "$tmp/eval.json" || lli_fail "eval through the daemon"
grep -q '"score"' "$tmp/eval.json" || lli_fail "eval printed no score"
echo "daemon ok"
