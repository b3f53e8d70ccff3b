#!/usr/bin/env bash
# `pendulum-qlearn robustness` on a tiny budget: the default grid (28 plants), its nominal case
# equal to `eval` of the same table, a grid file, and the refusals; the combined report of
# scripts/plot_robustness.py reads it as it reads the DQN's.
set -euo pipefail
qlearn="$1"; root="$2"; tmp="$3"
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$qlearn" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/q10" \
  --set qlearning.episodes=300 > /dev/null 2>&1
"$qlearn" robustness --checkpoint "$tmp/q10/qtable_best.bin" --out "$tmp/rob" --label q10 > "$tmp/q10.md"
csv="$tmp/rob/robustness.csv"
[ "$(head -1 "$csv")" = "group,plant,score,min_return,short_episodes,episodes" ] || fail "$csv header"
[ "$(tail -n +2 "$csv" | wc -l)" -eq 28 ] || fail "$csv: $(tail -n +2 "$csv" | wc -l) plants, expected 28"
awk -F, 'NR > 1 && $6 != 10 { exit 1 }' "$csv" || fail "$csv: every plant runs the protocol's 10 episodes"
grep -q '^\*\*q10\*\*' "$tmp/q10.md" || fail "--label is the table's title"
grep -q '| omega x1.2 |' "$tmp/rob/robustness.md" || fail "markdown table"
# The nominal case is the plain evaluation of the table (same plant, same noise stream).
score=$("$qlearn" eval --checkpoint "$tmp/q10/qtable_best.bin" | /usr/bin/python3 -c 'import json,sys; print("%.6f" % json.load(sys.stdin)["score"])')
nominal=$(awk -F, '$2 == "nominal" { print $3 }' "$csv")
[ "$score" = "$nominal" ] || fail "nominal case $nominal, eval $score"
# From exact rest (theta0 = 0, no measurement noise) the episode's first action is eval's
# rest_action, and the cart moves exactly when eval says the table starts from rest.
"$qlearn" eval --checkpoint "$tmp/q10/qtable_best.bin" --trajectory "$tmp/rest.csv" --set 'eval.theta0_deg=[0,0]' \
  --set eval.episodes=1 --set task.measurement_noise_sigma_theta=0 > "$tmp/rest.json"
/usr/bin/python3 - "$tmp/rest.json" "$tmp/rest.csv" <<'PY' || fail "eval's starts_from_rest disagrees with the episode from rest"
import csv, json, sys
ev = json.load(open(sys.argv[1]))
steps = [r for r in csv.DictReader(open(sys.argv[2])) if int(r["step"]) > 0]
moved = any(float(r[k]) != 0.0 for r in steps for k in ("x", "xdot", "theta", "thetadot"))
print(ev["rest_action"], ev["starts_from_rest"], steps[0]["action"], moved)
sys.exit(not (ev["rest_action"] == int(steps[0]["action"]) - 1 and ev["starts_from_rest"] == moved))
PY
# The mismatched plants make a difference somewhere.
[ "$(awk -F, 'NR > 1 { print $3 }' "$csv" | sort -u | wc -l)" -gt 1 ] || fail "every plant scores the same"

cat > "$tmp/grid.yaml" <<'YAML'
parameters: [omega]
factors: [0.9]
action_delay_s: [0.01]
measurement_noise_sigma_theta: []
theta0_deg: []
start_x: [0.05]
YAML
"$qlearn" robustness --checkpoint "$tmp/q10/qtable_best.bin" --grid "$tmp/grid.yaml" --out "$tmp/small" > /dev/null
[ "$(cut -d, -f2 "$tmp/small/robustness.csv" | tail -n +2 | tr '\n' ';')" = "nominal;omega x0.9;delay 10 ms;x0 +0.05 m;" ] \
  || fail "grid file: $(cut -d, -f2 "$tmp/small/robustness.csv" | tr '\n' ';')"

set +e
"$qlearn" robustness --checkpoint "$tmp/q10/qtable_best.bin" --out "$tmp/x" --set env.endpoint=tcp://127.0.0.1:9 2> "$tmp/err1"; rc1=$?
echo "factor: [0.8]" > "$tmp/bad.yaml"
"$qlearn" robustness --checkpoint "$tmp/q10/qtable_best.bin" --grid "$tmp/bad.yaml" --out "$tmp/x" 2> "$tmp/err2"; rc2=$?
"$qlearn" robustness --checkpoint "$tmp/q10/qtable_best.bin" 2> /dev/null; rc3=$?
set -e
[ $rc1 -eq 2 ] && grep -q "in-process twin only" "$tmp/err1" || fail "daemon: rc $rc1, $(cat "$tmp/err1")"
[ $rc2 -eq 2 ] && grep -q "bad.yaml" "$tmp/err2" && grep -q "factor" "$tmp/err2" || fail "bad grid key: rc $rc2, $(cat "$tmp/err2")"
[ $rc3 -eq 2 ] || fail "--out is required (rc $rc3)"

/usr/bin/python3 "$root/scripts/plot_robustness.py" --run q10="$tmp/rob" --out "$tmp/fig.png" --table "$tmp/table.md" \
  --csv "$tmp/table.csv" > /dev/null
[ "$(head -1 "$tmp/table.csv")" = "group,plant,q10" ] || fail "combined CSV header: $(head -1 "$tmp/table.csv")"
echo "qlearn robustness ok"
