#!/usr/bin/python3
"""Learning curves of pendulum-qlearn runs, as the paper's Fig. 4a/c: the moving average over 300
training episodes of the normalised return against cumulative training steps (log x-axis), and
the greedy evaluation score (docs/evaluation.md) as dots.

    /usr/bin/python3 scripts/plot_qlearning.py RUN_DIR [RUN_DIR ...] [--label NAME ...] --out curve.png

learning.csv rows may be blocks of several episodes (qlearning.log_every_episodes); the moving
average weighs each row by the number of episodes in it, so it is over 300 episodes either way.
Prints, per run, the moving average at each decade of steps and the best evaluation score.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_learning(run_dir):
    episodes, returns, steps = [], [], []
    with open(os.path.join(run_dir, "learning.csv"), newline="") as f:
        for r in csv.DictReader(f):
            episodes.append(int(r["episode"]))
            returns.append(float(r["return"]))
            steps.append(float(r["cumulative_steps"]))
    return episodes, returns, steps


def moving_average(episodes, returns, window):
    """Mean over the last `window` episodes, rows weighted by the episodes they hold."""
    out, weights, sums = [], [], []
    prev = 0
    for e, r in zip(episodes, returns):
        n = e - prev
        prev = e
        weights.append(n)
        sums.append(r * n)
    total_w = total_s = 0.0
    lo = 0
    for i in range(len(weights)):
        total_w += weights[i]
        total_s += sums[i]
        while lo < i and total_w - weights[lo] >= window:
            total_w -= weights[lo]
            total_s -= sums[lo]
            lo += 1
        out.append(total_s / total_w)
    return out


def read_inference(run_dir):
    scores = {}
    path = os.path.join(run_dir, "inference.csv")
    if not os.path.exists(path):
        return [], []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            scores.setdefault(int(r["train_step"]), []).append(float(r["return"]))
    steps = sorted(s for s in scores if s > 0)
    return steps, [sum(scores[s]) / len(scores[s]) for s in steps]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="run folders (learning.csv, inference.csv)")
    ap.add_argument("--label", action="append", default=[], help="legend label per run")
    ap.add_argument("--window", type=int, default=300, help="moving-average window in episodes")
    ap.add_argument("--out", required=True, help="PNG file to write")
    ap.add_argument("--title", default="Tabular Q-learning (cf. paper Fig. 4a/c)")
    a = ap.parse_args()

    fig, ax = plt.subplots(figsize=(7.0, 4.2), dpi=110)
    for i, run in enumerate(a.runs):
        label = a.label[i] if i < len(a.label) else os.path.basename(os.path.normpath(run))
        episodes, returns, steps = read_learning(run)
        if not steps:
            sys.exit(f"{run}: learning.csv has no rows")
        ma = moving_average(episodes, returns, a.window)
        line, = ax.plot(steps, ma, lw=1.2, label=f"{label}: training, {a.window}-episode mean")
        es, scores = read_inference(run)
        if es:
            ax.plot(es, scores, "o", ms=2.5, color=line.get_color(), alpha=0.6,
                    label=f"{label}: greedy evaluation")
        marks = []
        decade = 10 ** math.ceil(math.log10(max(steps[0], 1)))
        j = 0
        while decade <= steps[-1]:
            while j + 1 < len(steps) and steps[j + 1] <= decade:
                j += 1
            marks.append(f"1e{round(math.log10(decade))}: {ma[j]:+.3f}")
            decade *= 10
        best = max(scores) if scores else float("nan")
        print(f"{label}: {int(steps[-1])} steps, {episodes[-1]} episodes; moving average at "
              + ", ".join(marks) + f"; final {ma[-1]:+.3f}; best evaluation {best:+.3f}")
    ax.set_xscale("log")
    ax.set_xlabel("cumulative training steps")
    ax.set_ylabel("normalised return (return / 800)")
    ax.set_ylim(-0.6, 1.0)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.grid(True, which="major", alpha=0.3)
    ax.set_title(a.title, fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(a.out)


if __name__ == "__main__":
    main()
