#!/usr/bin/python3
"""Residual plots of `pendulum-sysid fit --residuals FILE`: per experiment, the measured and the
fitted model's x and theta over the recording, and their differences.

usage: sysid/plot_residuals.py residuals.csv [--out residuals.png]
"""
import argparse
import csv
import math
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def wrap(a):
    return math.remainder(a, 2 * math.pi)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("residuals")
    ap.add_argument("--out", default=None, help="PNG to write (default: next to the CSV)")
    args = ap.parse_args()
    groups = OrderedDict()
    with open(args.residuals) as f:
        for row in csv.DictReader(f):
            groups.setdefault(row["experiment"], []).append(row)
    fig, axes = plt.subplots(4, len(groups), figsize=(7 * len(groups), 10), squeeze=False, sharex="col")
    for col, (experiment, rows) in enumerate(groups.items()):
        # One time axis per experiment: windows one after the other.
        t, offset, last_window, last_t = [], 0.0, None, 0.0
        for r in rows:
            w, tw = r["window"], float(r["t"])
            if last_window is not None and w != last_window:
                offset += last_t + 0.05
            t.append(offset + tw)
            last_window, last_t = w, tw
        x = [float(r["x"]) for r in rows]
        xm = [float(r["x_model"]) for r in rows]
        th = [float(r["theta"]) for r in rows]
        thm = [float(r["theta_model"]) for r in rows]
        ax = axes[0][col]
        ax.plot(t, x, ".", ms=2, label="measured")
        ax.plot(t, xm, "-", lw=0.8, label="model")
        ax.set_ylabel("x [m]")
        ax.set_title(experiment)
        ax.legend(loc="upper right")
        axes[1][col].plot(t, [1e3 * (a - b) for a, b in zip(x, xm)], ".", ms=2)
        axes[1][col].set_ylabel("x - model [mm]")
        axes[2][col].plot(t, th, ".", ms=2)
        axes[2][col].plot(t, thm, "-", lw=0.8)
        axes[2][col].set_ylabel("theta [rad]")
        axes[3][col].plot(t, [1e3 * wrap(a - b) for a, b in zip(th, thm)], ".", ms=2)
        axes[3][col].set_ylabel("theta - model [mrad]")
        axes[3][col].set_xlabel("time in the recording's windows [s]")
    fig.tight_layout()
    out = args.out or args.residuals.rsplit(".", 1)[0] + ".png"
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
