#!/usr/bin/env bash
# pendulum-dqn trains through pendulum-lli (its simulated twin in lockstep) for a few episodes,
# writes a complete run folder, and learns exactly what it learns on the in-process twin (without
# noise, lockstep episodes equal the local twin's); eval and run work through the daemon too.
set -euo pipefail
dqn="$1"; lli="$2"; root="$3"; tmp="$4"
rm -rf "$tmp"; mkdir -p "$tmp"
source "$root/scripts/lli_daemon.sh"

lli_start "$lli" "$tmp" --config "$root/config/lli-sim.yaml"
endpoint="$LLI_ENDPOINT"

sets=(--set env.action_noise_percent=0 --set dqn.total_timesteps=1500 --set eval.every_steps=500)
"$dqn" train --config "$root/tests/dqn/data/tiny.yaml" --run-dir "$tmp/remote" --env "$endpoint" "${sets[@]}" \
  || lli_fail "train through the daemon"
for f in config.yaml learning.csv inference.csv best.pb last.pb train.log summary.json; do
  [ -s "$tmp/remote/$f" ] || lli_fail "missing $f"
done
grep -q "environment: daemon at tcp://" "$tmp/remote/train.log" || lli_fail "the log does not name the daemon"
grep -q '"env": "tcp://' "$tmp/remote/summary.json" || lli_fail "summary does not name the daemon"
[ "$(wc -l < "$tmp/remote/learning.csv")" -gt 3 ] || lli_fail "learning.csv has fewer than 3 episodes"

"$dqn" train --config "$root/tests/dqn/data/tiny.yaml" --run-dir "$tmp/local" "${sets[@]}" || lli_fail "local train"
cut -d, -f1-4,6 "$tmp/remote/learning.csv" > "$tmp/remote.cut"
cut -d, -f1-4,6 "$tmp/local/learning.csv" > "$tmp/local.cut"
cmp -s "$tmp/remote.cut" "$tmp/local.cut" || { diff "$tmp/remote.cut" "$tmp/local.cut" | head >&2; lli_fail "remote and local runs differ"; }
cmp -s "$tmp/remote/inference.csv" "$tmp/local/inference.csv" || lli_fail "remote and local evaluations differ"

"$dqn" eval --checkpoint "$tmp/remote/best.pb" --env "$endpoint" --json > "$tmp/eval.json" || lli_fail "eval through the daemon"
grep -q '"score"' "$tmp/eval.json" || lli_fail "eval printed no score"
"$dqn" run --checkpoint "$tmp/remote/best.pb" --env "$endpoint" --episodes 2 > "$tmp/run.json" || lli_fail "run through the daemon"
grep -q '"episodes": 2' "$tmp/run.json" || lli_fail "run did not report 2 episodes"
grep -q '"inference_us": {"median": ' "$tmp/run.json" || lli_fail "run did not report inference time"
# A policy trained on drawn plants and chosen on a selection grid (both only in-process) runs on
# the daemon's one plant: its checkpoint's training-only keys do not apply to using it. Its input
# stacks two observations, each with the last action (eval and run build it as training did).
"$dqn" train --config "$root/tests/dqn/data/tiny.yaml" --run-dir "$tmp/rand" --set dqn.total_timesteps=1000 \
  --set 'model.randomize.factor=[0.8,1.2]' --set dqn.observation_history=2 --set dqn.observe_last_action=true \
  --set 'eval.selection={parameters: [omega], factors: [0.9], action_delay_s: [], measurement_noise_sigma_theta: [], theta0_deg: [], start_x: []}' \
  > /dev/null 2>&1 || lli_fail "randomised local train"
"$dqn" eval --checkpoint "$tmp/rand/best.pb" --env "$endpoint" --json --set env.action_noise_percent=0 \
  > "$tmp/rand-eval.json" || lli_fail "eval of a randomised policy through the daemon"
grep -q '"score"' "$tmp/rand-eval.json" || lli_fail "randomised eval printed no score"
"$dqn" eval --checkpoint "$tmp/rand/best.pb" --json --set env.action_noise_percent=0 > "$tmp/rand-eval-local.json" \
  || lli_fail "local eval of the randomised policy"
cmp -s "$tmp/rand-eval.json" "$tmp/rand-eval-local.json" \
  || lli_fail "the daemon's and the local twin's eval of the last-action policy differ: $(cat "$tmp/rand-eval.json" "$tmp/rand-eval-local.json")"
"$dqn" run --checkpoint "$tmp/rand/best.pb" --env "$endpoint" --episodes 1 > "$tmp/rand-run.json" \
  || lli_fail "run of a randomised policy through the daemon"
grep -q '"episodes": 1' "$tmp/rand-run.json" || lli_fail "randomised run did not report 1 episode"
echo "daemon ok"
