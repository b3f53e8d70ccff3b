#!/usr/bin/python3
"""Fig. 5 panels of one evaluation episode, and an animation of it.

  plot_trajectory.py TRAJECTORY.csv [--episode K] [--out fig.png] [--gif anim.gif]

TRAJECTORY.csv is what `pendulum-dqn eval --checkpoint F --trajectory out.csv` and
`pendulum-baseline eval ... --trajectory out.csv` write: episode_index, theta0, step, t, x, xdot,
theta, thetadot, action, voltage, reward (one row per step, theta in rad with 0 hanging).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path


import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

from studies.cartpole import CartPoleArtist, display_angle  # noqa: E402
from studies.results import EPISODE_STEPS  # noqa: E402

COLUMNS = ["episode_index", "theta0", "step", "t", "x", "xdot", "theta", "thetadot", "action",
           "voltage", "reward"]


class TrajectoryError(ValueError):
    pass


def read_episodes(path: Path) -> dict:
    """{episode_index: {column: [values]}}; checks the header names every column."""
    try:
        f = open(path, newline="")
    except OSError as e:
        raise TrajectoryError(f"{path}: {e.strerror}") from None
    with f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise TrajectoryError(f"{path}: missing column(s) {', '.join(missing)}")
        episodes: dict = {}
        for n, row in enumerate(reader, start=2):
            try:
                k = int(row["episode_index"])
                e = episodes.setdefault(k, {c: [] for c in COLUMNS})
                for c in COLUMNS:
                    e[c].append(float(row[c]))
            except (TypeError, ValueError):
                raise TrajectoryError(f"{path}:{n}: not a number in {row}") from None
    if not episodes:
        raise TrajectoryError(f"{path}: no rows")
    return episodes


def break_at_wraps(theta: list, *others: list):
    """Copies with a NaN wherever theta jumps by more than pi, so lines do not cross the axis."""
    out = [[] for _ in range(1 + len(others))]
    for i, th in enumerate(theta):
        if i and abs(th - theta[i - 1]) > math.pi:
            for o in out:
                o.append(float("nan"))
        out[0].append(th)
        for o, src in zip(out[1:], others):
            o.append(src[i])
    return out


def panels(e: dict, title: str, path: Path, dpi: int = 80) -> None:
    t = e["t"]
    th0 = [display_angle(v) for v in e["theta"]]
    th, t_th, thd = break_at_wraps(th0, t, e["thetadot"])
    fig, ax = plt.subplots(2, 3, figsize=(11, 5.6))
    ax[0, 0].plot(t, e["x"], color="#4c72b0")
    ax[0, 0].axhline(0.36, color="#c44e52", lw=0.8, ls=":")
    ax[0, 0].axhline(-0.36, color="#c44e52", lw=0.8, ls=":")
    ax[0, 0].set(xlabel="t [s]", ylabel="x [m]", title="cart position")
    ax[0, 1].plot(t_th, th, color="#dd8452")
    ax[0, 1].axhline(math.pi, color="0.5", lw=0.8, ls=":")
    ax[0, 1].set(xlabel="t [s]", ylabel="θ [rad] (π = upright)", title="pendulum angle",
                 ylim=(0, 2 * math.pi))
    ax[0, 2].step(t, e["voltage"], where="pre", color="#55a868", lw=0.8)
    ax[0, 2].set(xlabel="t [s]", ylabel="V [V]", title="applied voltage")
    ax[1, 0].plot(th, thd, color="#dd8452", lw=0.7)
    ax[1, 0].plot(th0[:1], e["thetadot"][:1], "o", color="k", ms=4)
    ax[1, 0].set(xlabel="θ [rad]", ylabel="θ̇ [rad/s]", title="phase portrait (pendulum)",
                 xlim=(0, 2 * math.pi))
    ax[1, 1].plot(e["x"], e["xdot"], color="#4c72b0", lw=0.7)
    ax[1, 1].plot(e["x"][:1], e["xdot"][:1], "o", color="k", ms=4)
    ax[1, 1].set(xlabel="x [m]", ylabel="ẋ [m/s]", title="phase portrait (cart)")
    cum, s = [], 0.0
    for r in e["reward"]:
        s += r
        cum.append(s / EPISODE_STEPS)
    ax[1, 2].plot(t, cum, color="0.3")
    ax[1, 2].set(xlabel="t [s]", ylabel=f"Σ r / {EPISODE_STEPS}", title="normalised return so far")
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def animate(e: dict, title: str, path: Path, stride: int = 2, max_seconds: float | None = None,
            dpi: int = 70) -> int:
    """A GIF in real time (dt * stride per frame). Returns the number of frames."""
    n = len(e["t"])
    if max_seconds is not None:
        n = sum(1 for t in e["t"] if t <= max_seconds) or 1
    frames = list(range(0, n, stride))
    fig, ax = plt.subplots(figsize=(4.2, 4.0))
    ax.set_title(title, fontsize=9)
    art = CartPoleArtist(ax)
    fig.tight_layout()

    def draw(i):
        return art.update(e["x"][i], e["theta"][i],
                          f"t = {e['t'][i]:5.2f} s   V = {e['voltage'][i]:+5.1f} V")

    dt = (e["t"][1] - e["t"][0]) if n > 1 else 0.05
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(str(path), writer=PillowWriter(fps=max(1, round(1 / (dt * stride)))), dpi=dpi)
    plt.close(fig)
    return len(frames)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("trajectory", type=Path)
    ap.add_argument("--episode", type=int, default=0, help="episode_index to draw (default 0)")
    ap.add_argument("--out", type=Path, help="Fig. 5 panels PNG (default <trajectory>_ep<K>.png)")
    ap.add_argument("--gif", type=Path, help="also write an animation of the episode")
    ap.add_argument("--stride", type=int, default=2, help="GIF: one frame every N steps")
    ap.add_argument("--max-seconds", type=float, help="GIF: only the first S seconds")
    ap.add_argument("--title", default="", help="figure title")
    args = ap.parse_args(argv)
    try:
        episodes = read_episodes(args.trajectory)
    except TrajectoryError as e:
        print(f"plot_trajectory: {e}", file=sys.stderr)
        return 2
    if args.episode not in episodes:
        print(f"plot_trajectory: {args.trajectory}: no episode_index {args.episode} "
              f"(has {', '.join(map(str, sorted(episodes)))})", file=sys.stderr)
        return 2
    if args.stride < 1:
        ap.error("--stride must be >= 1")
    e = episodes[args.episode]
    ret = sum(e["reward"]) / EPISODE_STEPS
    title = args.title or (f"{args.trajectory.stem}: episode {args.episode}, θ0 = "
                           f"{math.degrees(e['theta0'][0]):+.1f}°, return/{EPISODE_STEPS} = {ret:.3f}")
    out = args.out or args.trajectory.with_name(f"{args.trajectory.stem}_ep{args.episode}.png")
    panels(e, title, out)
    print(f"wrote {out}")
    if args.gif:
        n = animate(e, title, args.gif, args.stride, args.max_seconds)
        print(f"wrote {args.gif} ({n} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
