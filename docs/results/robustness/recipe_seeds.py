#!/usr/bin/python3
"""How reliable is a training recipe: each seed's policy on the test grid, and three choices made
without the test grid, fixed before the last seeds were scored.

    recipe_seeds.py --dqn build/bin/pendulum-dqn --runs runs/robust --out recipe-seeds RUN...

RUN names run folders under --runs (the seeds of one recipe, trained with `eval.selection`, so
that each summary.json has `best_selection_score`; each with its grid report in
RUN/robustness/, as make.sh writes it). The choices, each made from the summaries alone:
  A: the seed with the best `best_selection_score`;
  B: the ensemble (`--checkpoint` repeated, the sum of Q-values) of the three best by it;
  C: the ensemble of all the seeds.
Each policy and choice is scored on the default (test) grid on the clean plant, and asked whether
it swings up from rest (`eval --json`'s `swings_up_from_rest`). Writes OUT.csv and OUT.md.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ensembles import read_grid, scores  # noqa: E402  (robustness.csv; the grid of an ensemble of best.pb)

TARGET, LOSS, NOMINAL_REFERENCE = 0.85, 0.02, 0.9367  # the quick preset's nominal policy


def starts(dqn, checkpoints):
    args = [dqn, "eval", "--json"]
    for c in checkpoints:
        args += ["--checkpoint", c]
    p = subprocess.run(args, capture_output=True, text=True, check=True)
    return json.loads(p.stdout)["swings_up_from_rest"]


def row(label, rows, swings_up_from_rest, selection=None):
    mismatched = rows[1:]
    below = [r for r in mismatched if float(r["score"]) < TARGET]
    nominal = float(rows[0]["score"])
    omega = next(float(r["score"]) for r in mismatched if r["plant"] == "omega x0.8")
    meets = not below and NOMINAL_REFERENCE - nominal <= LOSS
    return {"policy": label, "best_selection_score": "" if selection is None else f"{selection:.4f}",
            "plants_below": len(below), "worst": f"{min(float(r['score']) for r in mismatched):.4f}",
            "omega_x0.8": f"{omega:.4f}", "nominal": f"{nominal:.4f}",
            "episodes_off_track": sum(int(r["short_episodes"]) for r in mismatched),
            "swings_up_from_rest": swings_up_from_rest, "meets_target": meets and swings_up_from_rest,
            "below": "; ".join(f"{r['plant']} {float(r['score']):.3f}" for r in below)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dqn", required=True, help="the pendulum-dqn program")
    ap.add_argument("--runs", required=True, help="the folder of the run folders")
    ap.add_argument("--out", required=True, help="OUT.csv and OUT.md are written")
    ap.add_argument("runs_", nargs="+", metavar="RUN", help="run folder names (the seeds)")
    a = ap.parse_args()
    pb = {r: os.path.join(a.runs, r, "best.pb") for r in a.runs_}
    sel = {r: json.load(open(os.path.join(a.runs, r, "summary.json")))["best_selection_score"] for r in a.runs_}
    ranked = sorted(a.runs_, key=lambda r: -sel[r])
    # The seeds by what tells them apart (their names' common beginning said once, in OUT.md's title).
    prefix = os.path.commonprefix(a.runs_) if len(a.runs_) > 1 else ""
    prefix = prefix.rstrip("0123456789")  # s11, s12, s13: the seeds' numbers whole
    short = {r: r[len(prefix):] or r for r in a.runs_}
    rows = [row(short[r], read_grid(os.path.join(a.runs, r, "robustness", "robustness.csv")), starts(a.dqn, [pb[r]]), sel[r])
            for r in a.runs_]
    with tempfile.TemporaryDirectory() as work:
        for label, members in ((f"A: best selection score ({short[ranked[0]]})", ranked[:1]),
                               ("B: ensemble of the 3 best (" + " + ".join(short[m] for m in ranked[:3]) + ")",
                                ranked[:3]),
                               (f"C: ensemble of all {len(ranked)}", ranked)):
            rows.append(row(label, scores(a.dqn, a.runs, members, None, work), starts(a.dqn, [pb[m] for m in members])))
    with open(a.out + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    with open(a.out + ".md", "w") as f:
        f.write(f"**{prefix}…** (test grid, clean plant; target: every plant >= {TARGET}, nominal within {LOSS} of "
                f"{NOMINAL_REFERENCE}, and a swing-up from rest)\n\n")
        f.write("| policy | best selection score | plants below 0.85 (of 27) | worst | ω ×0.8 | nominal | "
                "episodes off the track | swings up from rest | meets the target |\n|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(f"| {r['policy']} | {r['best_selection_score'] or '–'} | {r['plants_below']} | {r['worst']} | "
                    f"{r['omega_x0.8']} | {r['nominal']} | {r['episodes_off_track']} | "
                    f"{'yes' if r['swings_up_from_rest'] else 'no'} | {'**yes**' if r['meets_target'] else 'no'} |\n")
    print(open(a.out + ".md").read())


if __name__ == "__main__":
    main()
