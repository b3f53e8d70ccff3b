#!/usr/bin/env bash
# `pendulum-dqn robustness` on a tiny budget: a short randomised training, the default grid and a
# small grid file, the combined table and figure of scripts/plot_robustness.py, and the refusals.
set -euo pipefail
dqn="$1"; root="$2"; tmp="$3"
rm -rf "$tmp"; mkdir -p "$tmp"
tiny="$root/tests/dqn/data/tiny.yaml"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$dqn" train --config "$tiny" --run-dir "$tmp/plain" --set dqn.total_timesteps=1200 2>/dev/null >/dev/null
"$dqn" train --config "$tiny" --run-dir "$tmp/rand" --set dqn.total_timesteps=1200 \
  --set 'model.randomize.factor=[0.8,1.2]' --set 'model.randomize.action_delay_s=[0,0.02]' 2>/dev/null >/dev/null

# The default grid: nominal + 8 parameters x 2 factors + 4 delays + 3 noise levels + 2 start-angle
# ranges + 2 cart starts = 28 plants, each with the protocol's episodes (tiny.yaml: 2).
"$dqn" robustness --checkpoint "$tmp/plain/best.pb" --out "$tmp/plain/rob" --label plain > "$tmp/plain.md"
"$dqn" robustness --checkpoint "$tmp/rand/best.pb" --out "$tmp/rand/rob" > "$tmp/rand.md"
for d in plain rand; do
  csv="$tmp/$d/rob/robustness.csv"
  [ "$(head -1 "$csv")" = "group,plant,score,min_return,short_episodes,episodes" ] || fail "$csv header"
  [ "$(tail -n +2 "$csv" | wc -l)" -eq 28 ] || fail "$csv: $(tail -n +2 "$csv" | wc -l) plants, expected 28"
  awk -F, 'NR > 1 && $6 != 2 { exit 1 }' "$csv" || fail "$csv: every plant runs the protocol's 2 episodes"
  grep -q '| omega x1.2 |' "$tmp/$d/rob/robustness.md" || fail "$d: markdown table"
done
grep -q '^\*\*plain\*\*' "$tmp/plain.md" || fail "--label is the table's title"
# The nominal case is the plain evaluation of the checkpoint (same plant, same noise stream).
score=$("$dqn" eval --checkpoint "$tmp/plain/best.pb" --json | /usr/bin/python3 -c 'import json,sys; print("%.6f" % json.load(sys.stdin)["score"])')
nominal=$(awk -F, '$2 == "nominal" { print $3 }' "$tmp/plain/rob/robustness.csv")
[ "$score" = "$nominal" ] || fail "nominal case $nominal, eval $score"

# A grid file: only what it lists.
cat > "$tmp/grid.yaml" <<'YAML'
parameters: [omega]
factors: [0.9]
action_delay_s: [0.01]
measurement_noise_sigma_theta: []
theta0_deg: [[30, -30]]
start_x: []
YAML
"$dqn" robustness --checkpoint "$tmp/plain/best.pb" --grid "$tmp/grid.yaml" --out "$tmp/small" > /dev/null
[ "$(cut -d, -f2 "$tmp/small/robustness.csv" | tail -n +2 | tr '\n' ';')" = "nominal;omega x0.9;delay 10 ms;theta0 30..-30 deg;" ] \
  || fail "grid file: $(cut -d, -f2 "$tmp/small/robustness.csv" | tr '\n' ';')"

# Refusals: a bad grid key, a daemon, no --out.
echo "factor: [0.8]" > "$tmp/bad.yaml"
set +e
"$dqn" robustness --checkpoint "$tmp/plain/best.pb" --grid "$tmp/bad.yaml" --out "$tmp/x" 2> "$tmp/err1"; rc1=$?
"$dqn" robustness --checkpoint "$tmp/rand/best.pb" --out "$tmp/x" --env tcp://127.0.0.1:9 2> "$tmp/err2"; rc2=$?
"$dqn" robustness --checkpoint "$tmp/plain/best.pb" 2> /dev/null; rc3=$?
set -e
[ $rc1 -eq 2 ] && grep -q "bad.yaml" "$tmp/err1" && grep -q "factor" "$tmp/err1" || fail "bad grid key: rc $rc1, $(cat "$tmp/err1")"
[ $rc2 -eq 2 ] && grep -q "in-process twin only" "$tmp/err2" || fail "daemon: rc $rc2, $(cat "$tmp/err2")"
[ $rc3 -ne 0 ] || fail "--out is required"

# eval.selection: best.pb is the network with the best worst score over the selection plants. The
# selection only adds evaluations (fresh twins), so training is the plain run's, evaluation for
# evaluation; the two runs differ only in which network best.pb is.
sel='eval.selection={parameters: [omega], factors: [0.8, 1.25], action_delay_s: [], measurement_noise_sigma_theta: [], theta0_deg: [], start_x: []}'
"$dqn" train --config "$tiny" --run-dir "$tmp/sel-plain" --set dqn.total_timesteps=8000 > /dev/null 2>&1
"$dqn" train --config "$tiny" --run-dir "$tmp/sel" --set dqn.total_timesteps=8000 --set "$sel" > /dev/null 2>&1
cmp -s "$tmp/sel/inference.csv" "$tmp/sel-plain/inference.csv" || fail "the selection changed the training"
[ "$(cut -d, -f2 "$tmp/sel/selection/robustness.csv" | tail -n +2 | tr '\n' ';')" = "nominal;omega x0.8;omega x1.25;" ] \
  || fail "selection report: $(cut -d, -f2 "$tmp/sel/selection/robustness.csv" | tr '\n' ';')"
# Interrupted and resumed, the run keeps its best selection score: every evaluation after the
# resume keeps or replaces best.pb as the uninterrupted run did, which ends with the same best.pb.
"$dqn" train --config "$tiny" --run-dir "$tmp/sel-resumed" --set dqn.total_timesteps=8000 --set "$sel" \
  --stop-after-steps 4001 > /dev/null 2>&1
set +e
"$dqn" train --resume "$tmp/sel-resumed" --set 'eval.selection.factors=[0.9]' 2> "$tmp/err5"; rc5=$?
set -e
[ $rc5 -eq 2 ] && grep -q "eval.selection differs" "$tmp/err5" || fail "changed selection on resume: rc $rc5, $(cat "$tmp/err5")"
"$dqn" train --resume "$tmp/sel-resumed" > /dev/null 2>&1
steps() { sed -n 's/^\[ *[0-9.]* s\] \(step [0-9]*: .*\)$/\1/p' "$1" | awk -F: '{ split($1, a, " "); if (a[2] > 4000) print }'; }
[ -n "$(steps "$tmp/sel/train.log")" ] && [ "$(steps "$tmp/sel/train.log")" = "$(steps "$tmp/sel-resumed/train.log")" ] \
  || fail "resumed run's evaluations: $(diff <(steps "$tmp/sel/train.log") <(steps "$tmp/sel-resumed/train.log"))"
cmp -s "$tmp/sel/best.pb" "$tmp/sel-resumed/best.pb" || fail "resumed run: another best.pb"
# The build's Python modules of the protocol: BUILD/python beside BUILD/bin/pendulum-dqn.
/usr/bin/python3 - "$tmp" "$root/scripts" "$(dirname "$dqn")/../python" <<'PY'
import csv, json, re, sys
tmp, proto_dir = sys.argv[1], sys.argv[3]
sys.path.insert(0, sys.argv[2])
import dqn_checkpoint
log = open(f"{tmp}/sel/train.log").read()
worst = {int(s): float(w) for s, w in re.findall(r"step (\d+): score \S+, worst of 3 selection plants (\S+)", log)}
assert len(worst) == 8, f"one selection per evaluation: {worst}"
nominal = {}
for r in csv.DictReader(open(f"{tmp}/sel/inference.csv")):
    nominal.setdefault(int(r["train_step"]), []).append(float(r["return"]))
nominal = {s: sum(v) / len(v) for s, v in nominal.items()}
m = dqn_checkpoint.load(f"{tmp}/sel/best.pb", proto_dir).message
best = m.train_step                                   # the log rounds to 4 digits: ties within them
assert worst[best] == max(worst.values()), (best, worst)
assert all(worst[s] < worst[best] for s in worst if s < best), f"an earlier evaluation was as good: {worst}"
assert abs(m.selection_score - worst[best]) <= 5e-5, (m.selection_score, worst[best])
assert abs(m.score - nominal[best]) < 1e-9, (m.score, nominal[best])
rows = list(csv.DictReader(open(f"{tmp}/sel/selection/robustness.csv")))
assert abs(min(float(r["score"]) for r in rows) - m.selection_score) < 1e-6, "report is best.pb's"
s = json.load(open(f"{tmp}/sel/summary.json"))
assert s["best_step"] == best and s["selection_plants"] == 3 and abs(s["best_selection_score"] - m.selection_score) < 1e-12, s
plain = dqn_checkpoint.load(f"{tmp}/sel-plain/best.pb", proto_dir).message
assert not plain.HasField("selection_score")
assert plain.train_step == max(nominal, key=lambda s: (nominal[s], -s)), (plain.train_step, nominal)
print(f"selection: best.pb at step {best} (worst {worst[best]:.4f}); by the nominal score alone step {plain.train_step}")
PY
set +e
"$dqn" train --config "$tiny" --run-dir "$tmp/bad-sel" --set 'eval.selection={factor: [0.8]}' 2> "$tmp/err4"; rc4=$?
set -e
[ $rc4 -eq 2 ] && grep -q "eval.selection.factor" "$tmp/err4" && grep -q "command line" "$tmp/err4" \
  || fail "bad selection key: rc $rc4, $(cat "$tmp/err4")"
# The selection as a grid file: its plants, and the run's configuration holds them.
"$dqn" train --config "$tiny" --run-dir "$tmp/sel-file" --set dqn.total_timesteps=2000 --set "eval.selection=$tmp/grid.yaml" \
  > /dev/null 2>&1 || fail "selection from a grid file"
[ "$(cut -d, -f2 "$tmp/sel-file/selection/robustness.csv" | tail -n +2 | tr '\n' ';')" = "nominal;omega x0.9;delay 10 ms;theta0 30..-30 deg;" ] \
  || fail "selection file's plants: $(cut -d, -f2 "$tmp/sel-file/selection/robustness.csv" | tr '\n' ';')"
/usr/bin/python3 -c 'import sys, yaml; g = yaml.safe_load(open(sys.argv[1]))["eval"]["selection"]; assert g["parameters"] == ["omega"] and g["factors"] == [0.9], g' \
  "$tmp/sel-file/config.yaml" || fail "config.yaml does not hold the selection's plants"
set +e
"$dqn" train --config "$tiny" --run-dir "$tmp/bad-sel4" --set "eval.selection=$tmp/bad.yaml" 2> "$tmp/err8"; rc8=$?
set -e
[ $rc8 -eq 2 ] && grep -q "bad.yaml" "$tmp/err8" && grep -q "factor" "$tmp/err8" || fail "bad selection file: rc $rc8, $(cat "$tmp/err8")"
# A plant the twin cannot be is refused before training, naming it; so is a selection of no plant.
set +e
"$dqn" train --config "$tiny" --run-dir "$tmp/bad-sel2" --set 'eval.selection={parameters: [omega], factors: [0.5], action_delay_s: [5], measurement_noise_sigma_theta: [], theta0_deg: [], start_x: []}' 2> "$tmp/err6"; rc6=$?
"$dqn" train --config "$tiny" --run-dir "$tmp/bad-sel3" --set 'eval.selection={parameters: [], action_delay_s: [], measurement_noise_sigma_theta: [], theta0_deg: [], start_x: []}' 2> "$tmp/err7"; rc7=$?
set -e
[ $rc6 -eq 2 ] && grep -q "eval.selection" "$tmp/err6" && grep -q "delay 5000 ms" "$tmp/err6" && [ ! -e "$tmp/bad-sel2/last.pb" ] \
  || fail "invalid selection plant: rc $rc6, $(cat "$tmp/err6")"
[ $rc7 -eq 2 ] && grep -q "no plant besides" "$tmp/err7" || fail "empty selection: rc $rc7, $(cat "$tmp/err7")"

# The report script: combined table and figure.
/usr/bin/python3 "$root/scripts/plot_robustness.py" --run plain="$tmp/plain/rob" --run randomised="$tmp/rand/rob" \
  --out "$tmp/fig.png" --table "$tmp/table.md" --csv "$tmp/table.csv" > /dev/null
/usr/bin/python3 - "$tmp/fig.png" <<'PY'
import sys
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
assert len(data) > 5000, len(data)
PY
[ "$(head -1 "$tmp/table.csv")" = "group,plant,plain,randomised" ] || fail "combined CSV header"
grep -q "worst mismatched plant" "$tmp/table.md" || fail "combined table"
echo "robustness ok"
