#!/usr/bin/python3
"""Choose a checkpoint by its robustness on a validation grid, not by its nominal score.

    select_snapshot.py --dqn build/bin/pendulum-dqn --grid validation-grid.yaml SNAPSHOT.pb... [--target 0.85] [--set K=V]

Runs `pendulum-dqn robustness --grid GRID` on every snapshot (into SNAPSHOT-validation/), prints
one line per snapshot (nominal score, worst mismatched plant, mean, plants below --target) and,
last, the chosen one: fewest plants below the target, then the best worst plant. Its path is the
only thing printed on stdout's last line, for scripts.
"""
import argparse
import csv
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dqn", required=True, help="the pendulum-dqn program")
    ap.add_argument("--grid", required=True, help="the validation grid (a --grid YAML)")
    ap.add_argument("--target", type=float, default=0.85)
    ap.add_argument("--set", action="append", default=[], help="a configuration override for the grid (repeat)")
    ap.add_argument("snapshots", nargs="+", help="checkpoints (best.pb / last.pb files)")
    a = ap.parse_args()
    results = []
    for pb in a.snapshots:
        out = os.path.splitext(pb)[0] + "-validation"
        p = subprocess.run([a.dqn, "robustness", "--checkpoint", pb, "--grid", a.grid, "--out", out]
                           + [x for kv in a.set for x in ("--set", kv)],
                           capture_output=True, text=True)
        if p.returncode:
            sys.exit(f"{pb}: {p.stderr.strip()}")
        with open(os.path.join(out, "robustness.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        nominal = float(rows[0]["score"])
        s = [float(r["score"]) for r in rows if r["group"] != "nominal"]
        below = sum(x < a.target for x in s)
        results.append((below, -min(s), pb))
        print(f"{pb}: nominal {nominal:.3f}, worst {min(s):.3f}, mean {sum(s) / len(s):.3f}, "
              f"{below} of {len(s)} below {a.target}", file=sys.stderr)
    best = min(results)
    print(f"chosen: {best[2]} ({best[0]} below {a.target}, worst {-best[1]:.3f})", file=sys.stderr)
    print(best[2])


if __name__ == "__main__":
    main()
