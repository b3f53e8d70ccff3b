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

# Every step of the greedy episodes (Fig. 4d): the daemon's (GenericEnv) and the fast twin's
# (FastTwin, state and voltage taken beside its step) are the same rows, and each episode's rewards
# add up to the return eval reports.
"$qlearn" eval --checkpoint "$tmp/remote/checkpoint.bin" --env "$endpoint" --trajectory "$tmp/traj-remote.csv" \
  > "$tmp/eval-traj.json" || lli_fail "eval --trajectory through the daemon"
"$qlearn" eval --checkpoint "$tmp/remote/checkpoint.bin" --env local --trajectory "$tmp/traj-local.csv" \
  > /dev/null || lli_fail "eval --trajectory on the local twin"
cmp -s "$tmp/traj-remote.csv" "$tmp/traj-local.csv" || lli_fail "daemon and local trajectories differ"
/usr/bin/python3 - "$tmp/eval-traj.json" "$tmp/traj-local.csv" <<'PY' || lli_fail "trajectory does not match eval's returns"
import csv, json, sys
ev = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
assert len(rows) == sum(int(n) + 1 for n in ev["lengths"]), (len(rows), ev["lengths"])
for k, (ret, n) in enumerate(zip(ev["returns"], ev["lengths"])):
    ep = [r for r in rows if int(r["episode_index"]) == k]
    assert int(ep[0]["step"]) == 0 and float(ep[0]["theta"]) == ev["theta0"][k]
    assert abs(sum(float(r["reward"]) for r in ep) / 800 - ret) < 1e-12, (k, ret)
    assert {float(r["voltage"]) for r in ep[1:]} <= {-8.47, 0.0, 8.47}
PY

# A table trained on drawn plants (in-process only) is evaluated on the daemon's one plant.
"$qlearn" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/rand" "${sets[@]}" \
  --set 'model.randomize.factor=[0.8,1.2]' > /dev/null 2>&1 || lli_fail "randomised local train"
"$qlearn" eval --checkpoint "$tmp/rand/checkpoint.bin" --env "$endpoint" > "$tmp/rand-eval.json" \
  || lli_fail "eval of a randomised table through the daemon"
grep -q '"score"' "$tmp/rand-eval.json" || lli_fail "randomised eval printed no score"
echo "daemon ok"
