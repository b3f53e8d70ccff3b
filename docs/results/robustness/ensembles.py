#!/usr/bin/python3
"""Score every ensemble of 1..4 of the given policies on the validation and the test grid.

    ensembles.py --dqn build/bin/pendulum-dqn --runs runs/robust --out ensembles.csv RUN...

RUN names folders under --runs with a best.pb (same input layout). Each ensemble (`pendulum-dqn
robustness --checkpoint A/best.pb --checkpoint B/best.pb ...`, the sum of the networks' Q-values)
is scored on the clean plant on validation-grid-rest.yaml and on the default (test) grid. One CSV row per
ensemble, in the order a choice made without the test grid would rank them: fewest validation plants
below 0.85, then the best worst validation plant.
"""
import argparse
import csv
import itertools
import os
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def scores(dqn, runs, members, grid, work):
    out = tempfile.mkdtemp(dir=work)
    args = [dqn, "robustness", "--out", out, "--set", "task.measurement_noise_sigma_theta=0"]
    args += ["--grid", grid] if grid else []
    for m in members:
        args += ["--checkpoint", os.path.join(runs, m, "best.pb")]
    subprocess.run(args, capture_output=True, check=True)
    return read_grid(os.path.join(out, "robustness.csv"))


def read_grid(path):
    """The rows of a robustness.csv."""
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dqn", required=True, help="the pendulum-dqn program")
    ap.add_argument("--runs", required=True, help="the folder of the run folders")
    ap.add_argument("--out", required=True, help="the CSV to write")
    ap.add_argument("--max-size", type=int, default=4, help="largest ensemble (default 4)")
    ap.add_argument("members", nargs="+", help="run folder names")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for k in range(1, a.max_size + 1):
            for combo in itertools.combinations(a.members, k):
                v = scores(a.dqn, a.runs, combo, os.path.join(HERE, "validation-grid-rest.yaml"), work)
                t = scores(a.dqn, a.runs, combo, None, work)
                below = [r for r in t[1:] if float(r["score"]) < 0.85]
                rows.append({
                    "members": " + ".join(combo), "size": k,
                    "validation_below": sum(float(r["score"]) < 0.85 for r in v[1:]),
                    "validation_worst": min(float(r["score"]) for r in v),
                    "test_nominal": float(t[0]["score"]), "test_below": len(below),
                    "test_off_track_episodes": sum(int(r["short_episodes"]) for r in t[1:]),
                    "test_plants_below": "; ".join(f"{r['plant']} {float(r['score']):.3f}" for r in below)})
    rows.sort(key=lambda r: (r["validation_below"], -r["validation_worst"]))
    with open(a.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6f}" if isinstance(v, float) else v) for k, v in r.items()})
    print(f"wrote {a.out}: {len(rows)} ensembles, {sum(r['test_below'] == 0 for r in rows)} with no test plant below 0.85")


if __name__ == "__main__":
    main()
