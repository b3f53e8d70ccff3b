#!/usr/bin/env bash
# The in-process twin's action delay (env.action_delay_s) is the daemon twin's (twin.action_delay_s):
# the same greedy episodes, step for step, through pendulum-lli in lockstep and on the local twin.
set -euo pipefail
dqn="$1"; lli="$2"; root="$3"; tmp="$4"
rm -rf "$tmp"; mkdir -p "$tmp"
source "$root/scripts/lli_daemon.sh"

lli_start "$lli" "$tmp" --config "$root/config/lli-sim.yaml" --set twin.action_delay_s=0.015
endpoint="$LLI_ENDPOINT"

"$dqn" train --config "$root/tests/dqn/data/tiny.yaml" --run-dir "$tmp/run" --set env.action_noise_percent=0 \
  --set dqn.total_timesteps=1000 --set eval.every_steps=500 > /dev/null 2>&1 || lli_fail "train"
ck="$tmp/run/best.pb"
"$dqn" eval --checkpoint "$ck" --env "$endpoint" --trajectory "$tmp/daemon.csv" > /dev/null || lli_fail "eval through the daemon"
"$dqn" eval --checkpoint "$ck" --set env.action_delay_s=0.015 --trajectory "$tmp/local.csv" > /dev/null || lli_fail "local eval"
"$dqn" eval --checkpoint "$ck" --trajectory "$tmp/undelayed.csv" > /dev/null || lli_fail "undelayed eval"
# The state, action and reward columns (the voltage column is what each plant reports as applied).
for f in daemon local undelayed; do cut -d, -f1-9,11 "$tmp/$f.csv" > "$tmp/$f.cut"; done
[ "$(wc -l < "$tmp/local.cut")" -gt 100 ] || lli_fail "short trajectory"
cmp -s "$tmp/daemon.cut" "$tmp/local.cut" || { diff "$tmp/daemon.cut" "$tmp/local.cut" | head >&2; lli_fail "daemon and local delayed twins differ"; }
! cmp -s "$tmp/local.cut" "$tmp/undelayed.cut" || lli_fail "the delay changed nothing"
echo "delay ok"
