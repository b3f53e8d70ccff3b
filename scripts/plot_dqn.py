#!/usr/bin/python3
"""Learning and inference curves of pendulum-dqn runs, over the authors' published curves.

    scripts/plot_dqn.py RUN_DIR [RUN_DIR ...] --out curves.png
        [--paper-study tension-perf --paper-value 12]   (default: the voltage study at the run's U)
        [--title TEXT]

Left: normalised return per training episode, 30-episode moving average, against cumulative
training steps (paper Fig. 5/6 style). Right: the inference score (mean normalised return of the
10 greedy episodes from +10° … −10°) every 5000 steps. Authors' data: data/paper/*.csv (README
there says where it comes from). Uses Debian's python3-matplotlib, python3-numpy, python3-yaml.
"""
import argparse
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from paper_labels import paper_label  # noqa: E402
from studies.results import PaperData, moving_average  # noqa: E402

WINDOW = 30  # episodes in the learning curve's moving average


def read_run(d):
    with open(os.path.join(d, "learning.csv")) as f:
        learning = list(csv.DictReader(f))
    scores = defaultdict(list)
    with open(os.path.join(d, "inference.csv")) as f:
        for r in csv.DictReader(f):
            scores[int(r["train_step"])].append(float(r["return"]))
    cfg = {}
    if os.path.exists(os.path.join(d, "config.yaml")):
        with open(os.path.join(d, "config.yaml")) as f:
            cfg = yaml.safe_load(f) or {}
    steps = np.array([int(r["cumulative_steps"]) for r in learning])
    ret = np.array([float(r["return"]) for r in learning])
    ts = sorted(scores)
    return {"steps": steps, "return": ret, "eval_steps": np.array(ts),
            "score": np.array([np.mean(scores[t]) for t in ts]), "config": cfg}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", required=True)
    ap.add_argument("--paper-study", default="tension-perf")
    ap.add_argument("--paper-value", help="default: the first run's model.U")
    ap.add_argument("--title")
    a = ap.parse_args()

    runs = [(d, read_run(d)) for d in a.runs]
    value = a.paper_value
    if value is None:
        value = (runs[0][1]["config"].get("model") or {}).get("U", 12.0)
    paper = PaperData().run(a.paper_study, value)

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    if paper is not None:
        label = paper_label(a.paper_study, value)
        ax1.plot(paper.learning_steps, moving_average(paper.learning_returns, WINDOW), color="0.5", lw=1.5,
                 label=label)
        ax2.plot(list(paper.inference), [np.mean(v) for v in paper.inference.values()], "o-", color="0.5",
                 ms=3, lw=1.5, label=label)
    for d, r in runs:
        name = os.path.basename(os.path.normpath(d))
        ax1.plot(r["steps"], moving_average(list(r["return"]), WINDOW), lw=1.2, label=name)
        ax2.plot(r["eval_steps"], r["score"], "o-", ms=3, lw=1.2, label=f"{name} (best {r['score'].max():.3f})"
                 if len(r["score"]) else name)
    ax1.set_xlabel("training steps")
    ax1.set_ylabel("normalised return (30-episode mean)")
    ax1.set_title("learning")
    ax2.set_xlabel("training steps")
    ax2.set_ylabel("inference score (10 greedy episodes)")
    ax2.set_title("inference, θ0 = +10° … −10°")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.set_ylim(-0.6, 1.0)
        ax.legend(fontsize=8, loc="lower right")
    if a.title:
        fig.suptitle(a.title)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    sys.exit(main())
