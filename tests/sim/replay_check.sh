#!/usr/bin/env bash
# replay_check.sh PENDULUM_SIM REFERENCE.csv OUT.csv
set -euo pipefail
"$1" replay --one-step --tolerance 1e-7 "$2" -o "$3"
/usr/bin/python3 - "$2" "$3" <<'PY'
import csv, math, sys
def rows(path):
    with open(path) as f:
        lines = [l for l in f if not l.startswith('#')]
    return list(csv.DictReader(lines))
ref, ours = rows(sys.argv[1]), rows(sys.argv[2])
assert len(ref) == len(ours), f"{len(ours)} rows, reference has {len(ref)}"
worst = 0.0
for r, o in zip(ref, ours):
    assert r['step'] == o['step'] and int(float(r['action'])) == int(o['action']), (r, o)
    for k in ('x', 'xdot', 'thetadot'):
        worst = max(worst, abs(float(r[k]) - float(o[k])))
    d = math.remainder(float(r['theta']) - float(o['theta']), 2 * math.pi)
    worst = max(worst, abs(d))
assert worst < 1e-7, f"max error {worst:.3g}"
print(f"{sys.argv[1]}: {len(ref)} rows, max error {worst:.3g}")
PY
