#!/usr/bin/env bash
# pendulum-qlearn as a user meets it: --help on every subcommand, clear refusals (exit code 2,
# message naming file and key), bench prints one JSON line.
set -euo pipefail
bin="$1"; root="$2"; tmp="$3"
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL: $*" >&2; exit 1; }

for sub in "" train eval bench; do
  "$bin" $sub --help > "$tmp/help.txt" || fail "--help for '$sub'"
  grep -q "Usage" "$tmp/help.txt" || fail "no usage text for '$sub'"
done

expect_refusal() {  # expect_refusal WHAT PATTERN ARGS...
  local what="$1" pattern="$2"; shift 2
  set +e; "$bin" "$@" > "$tmp/out.txt" 2> "$tmp/err.txt"; local rc=$?; set -e
  [ "$rc" -eq 2 ] || fail "$what: exit code $rc, expected 2"
  grep -q -- "$pattern" "$tmp/err.txt" || { cat "$tmp/err.txt" >&2; fail "$what: message lacks '$pattern'"; }
}
printf 'qlearning:\n  alpha: 0.1\n  epsilonmin: 0.1\n' > "$tmp/typo.yaml"
expect_refusal "unknown key" "typo.yaml: unknown key(s) 'qlearning.epsilonmin'" train --config "$tmp/typo.yaml" --run-dir "$tmp/r1"
expect_refusal "bad value" "qlearning.gamma" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/r2" --set qlearning.gamma=1.5
expect_refusal "bad override" "qlearning.bins.theta" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/r3" --set qlearning.bins.theta=5
expect_refusal "missing file" "nothere.yaml" train --config "$tmp/nothere.yaml" --run-dir "$tmp/r4"
expect_refusal "missing checkpoint" "nothere.bin" eval --checkpoint "$tmp/nothere.bin"
expect_refusal "bad endpoint" "tcp:/x" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/r5" --env tcp:/x
[ ! -e "$tmp/r1" ] && [ ! -e "$tmp/r2" ] || fail "a refused run left a folder"

"$bin" bench --basic-steps 200000 --full-steps 2000 --repeats 1 > "$tmp/bench.json"
/usr/bin/python3 - "$tmp/bench.json" <<'PY'
import json, sys
lines = open(sys.argv[1]).read().splitlines()
assert len(lines) == 1, lines
b = json.loads(lines[0])
for k in ("basic_steps_per_s", "full_steps_per_s", "full_integrator_only_steps_per_s", "full_rhs_per_step"):
    assert b[k] > 0, (k, b)
assert b["basic_steps_per_s"] > 10 * b["full_steps_per_s"], b
# The breakdown by kind of step covers every step and adds up to the overall count of right-hand
# sides; crossing the friction band costs more than a step outside it.
kinds = b["full_integrator_by_kind"]
assert set(kinds) == {"outside", "reversal", "breakaway", "stop", "held"}, kinds
assert abs(sum(k["share"] for k in kinds.values()) - 1) < 1e-3, kinds
total = sum(k["share"] * k["rhs_per_step"] for k in kinds.values())
assert abs(total - b["full_rhs_per_step"]) < 1e-3 * b["full_rhs_per_step"], (total, b)
assert kinds["reversal"]["share"] > 0 and kinds["reversal"]["rhs_per_step"] > 2 * kinds["outside"]["rhs_per_step"], kinds
assert all(k["substeps_per_step"] >= 1 for k in kinds.values() if k["share"] > 0), kinds
PY
echo "cli ok"
