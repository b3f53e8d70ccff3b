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
grep -q 'does not swing up from' "$tmp/rob/robustness.md" || fail "the report says the table does not swing up from rest"
# The nominal case is the plain evaluation of the table (same plant, same noise stream).
score=$("$qlearn" eval --checkpoint "$tmp/q10/qtable_best.bin" | /usr/bin/python3 -c 'import json,sys; print("%.6f" % json.load(sys.stdin)["score"])')
nominal=$(awk -F, '$2 == "nominal" { print $3 }' "$csv")
[ "$score" = "$nominal" ] || fail "nominal case $nominal, eval $score"
# The start from rest: eval's rest_returns are episodes from exact rest, +-1 count and +-1 cm
# without noise: the first equals eval's own episode from theta0 = 0 without noise, and the flag
# is "every return >= 0.1". This short table does not swing up; the log of train says so of
# qtable_best.bin.
"$qlearn" eval --checkpoint "$tmp/q10/qtable_best.bin" > "$tmp/rest.json" 2> "$tmp/rest.err"
"$qlearn" eval --checkpoint "$tmp/q10/qtable_best.bin" --set 'eval.theta0_deg=[0,0]' --set eval.episodes=1 \
  --set task.measurement_noise_sigma_theta=0 > "$tmp/rest0.json" 2> /dev/null
/usr/bin/python3 - "$tmp/rest.json" "$tmp/rest0.json" <<'PY' || fail "eval's rest check: $(cat "$tmp/rest.json")"
import json, sys
ev, ev0 = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
r = ev["rest_returns"]
sys.exit(not (len(r) == 5 and r[0] == ev0["returns"][0] and ev["swings_up_from_rest"] == all(x >= 0.1 for x in r)
              and not ev["swings_up_from_rest"]))
PY
grep -q "does not swing up from" "$tmp/rest.err" || fail "eval warns on stderr: $(cat "$tmp/rest.err")"
grep -q "qtable_best.bin: warning: from rest" "$tmp/q10/train.log" || fail "train's log: $(tail -3 "$tmp/q10/train.log")"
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
