#!/usr/bin/python3
"""Robustness report: policies side by side on the grid of mismatched plants.

Reads the robustness.csv that `pendulum-dqn robustness` / `pendulum-qlearn robustness` write
(one per policy) and writes a combined table (CSV and Markdown) and a figure:

    scripts/plot_robustness.py --run nominal=runs/nominal/robustness --run randomised=runs/rand/robustness \
        --out robustness.png --table robustness.md --csv robustness.csv [--target 0.85]

The Markdown table has one score column per policy and, below it, per policy: the worst score on
a mismatched plant, how many plants score below --target, and the score on the nominal plant.
"""
import argparse
import csv
import os
import sys


def read_scores(path):
    if os.path.isdir(path):
        path = os.path.join(path, "robustness.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "plant" not in rows[0] or "score" not in rows[0]:
        sys.exit(f"{path}: not a robustness.csv (columns group,plant,score,...)")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="append", required=True, metavar="LABEL=PATH",
                    help="a policy's robustness folder or CSV, with its label (repeat)")
    ap.add_argument("--out", required=True, help="figure (PNG)")
    ap.add_argument("--table", help="combined Markdown table")
    ap.add_argument("--csv", help="combined CSV table")
    ap.add_argument("--target", type=float, default=0.85, help="score every mismatched plant should reach")
    args = ap.parse_args()

    labels, tables = [], []
    for r in args.run:
        if "=" not in r:
            sys.exit(f"--run {r}: expected LABEL=PATH")
        label, path = r.split("=", 1)
        labels.append(label)
        tables.append(read_scores(path))
    plants = [(row["group"], row["plant"]) for row in tables[0]]
    for label, t in zip(labels, tables):
        if [(row["group"], row["plant"]) for row in t] != plants:
            sys.exit(f"--run {label}: its grid differs from the first run's")
    scores = [[float(row["score"]) for row in t] for t in tables]

    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["group", "plant"] + labels)
            for i, (g, p) in enumerate(plants):
                w.writerow([g, p] + [f"{s[i]:.4f}" for s in scores])

    if args.table:
        mismatched = [i for i, (g, _) in enumerate(plants) if g != "nominal"]
        nominal = [i for i, (g, _) in enumerate(plants) if g == "nominal"]
        lines = ["| plant | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
        for i, (_, p) in enumerate(plants):
            cells = [f"**{s[i]:.3f}**" if s[i] < args.target else f"{s[i]:.3f}" for s in scores]
            lines.append(f"| {p} | " + " | ".join(cells) + " |")
        worst = [min(s[i] for i in mismatched) for s in scores]
        below = [sum(s[i] < args.target for i in mismatched) for s in scores]
        lines.append("| worst mismatched plant | " + " | ".join(f"{w:.3f}" for w in worst) + " |")
        lines.append(f"| plants below {args.target:g} (of {len(mismatched)}) | " + " | ".join(map(str, below)) + " |")
        if nominal:
            lines.append("| nominal plant | " + " | ".join(f"{s[nominal[0]]:.3f}" for s in scores) + " |")
        with open(args.table, "w") as f:
            f.write(f"Scores below {args.target:g} in bold.\n\n" + "\n".join(lines) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(plants)
    fig, ax = plt.subplots(figsize=(8, 0.28 * n + 1.8))
    height = 0.8 / len(labels)
    for k, (label, s) in enumerate(zip(labels, scores)):
        ax.barh([i + (k - (len(labels) - 1) / 2) * height for i in range(n)], s, height=height, label=label)
    ax.axvline(args.target, color="k", ls="--", lw=1, label=f"target {args.target:g}")
    ax.set_yticks(range(n))
    ax.set_yticklabels([p for _, p in plants], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(min(0.0, min(min(s) for s in scores)), 1.0)
    ax.set_xlabel("score (mean normalised return, evaluation protocol)")
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=min(3, len(labels) + 1), fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110, bbox_inches="tight")
    print(f"wrote {args.out}" + (f", {args.table}" if args.table else "") + (f", {args.csv}" if args.csv else ""))


if __name__ == "__main__":
    main()
