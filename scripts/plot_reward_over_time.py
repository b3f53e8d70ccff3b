#!/usr/bin/python3
"""Fig. 6c: the reward per step of the best policies over one evaluation episode, one line each.

  plot_reward_over_time.py LABEL=TRAJECTORY.csv [LABEL=TRAJECTORY.csv ...] [--episode K] [--out fig.png]

Each TRAJECTORY.csv is what `pendulum-dqn eval --checkpoint RUN/best.pb --trajectory out.csv`
writes (see plot_trajectory.py); LABEL names its line, e.g. "12 V=U12.csv".
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_trajectory import TrajectoryError, read_episodes  # noqa: E402
from studies.results import EPISODE_STEPS  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", metavar="LABEL=TRAJECTORY.csv")
    ap.add_argument("--episode", type=int, default=0, help="episode index in each file (default 0)")
    ap.add_argument("--out", type=Path, default=Path("reward_over_time.png"), help="(default %(default)s)")
    args = ap.parse_args(argv)
    fig, ax = plt.subplots(figsize=(9.5, 4.2))
    try:
        for spec in args.runs:
            label, sep, path = spec.partition("=")
            if not sep or not label or not path:
                ap.error(f"'{spec}': expected LABEL=TRAJECTORY.csv")
            episodes = read_episodes(Path(path))
            if args.episode not in episodes:
                has = ", ".join(str(k) for k in sorted(episodes))
                raise TrajectoryError(f"{path}: no episode_index {args.episode} (has {has})")
            e = episodes[args.episode]
            score = sum(e["reward"]) / EPISODE_STEPS  # the protocol's normalisation
            ax.plot(e["t"], e["reward"], lw=1.2, label=f"{label} (return / {EPISODE_STEPS} = {score:.2f})")
    except TrajectoryError as err:
        print(f"plot_reward_over_time.py: {err}", file=sys.stderr)
        return 2
    ax.set_xlabel("time [s]")
    ax.set_ylabel("reward per step")
    ax.set_ylim(top=1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("best policies, one evaluation episode")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
