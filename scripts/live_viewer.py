#!/usr/bin/python3
"""Live viewer: animates the cart-pole and plots theta and x from pendulum-lli's telemetry.

  live_viewer.py [--endpoint tcp://127.0.0.1:10011] [--window 20]
  live_viewer.py --png-dir DIR --frames N      (headless: writes N frames as PNG and exits)

It only subscribes (the daemon's PUB socket: one Envelope{observation} per step or tick), so it
can watch while an agent trains or runs, never takes the lease and never commands the motor.

What the plots show:
  - theta in degrees as the paper counts it (0 hanging, +-180 upright), unwrapped within an
    episode: a full turn of the pendulum goes on to +-360 instead of jumping back, so the curve is
    the pendulum's motion and a jump is only ever a new episode;
  - a vertical line where an episode starts (a reset: the daemon answers a reset with the period it
    starts in, so the next observation repeats its sequence number; a reset that takes periods,
    the rig's, ends where flags.resetting falls), numbered since the viewer started;
  - time in seconds before the latest observation, on the daemon's clock: simulated time in
    lockstep, which runs as fast as the agent steps (the status line says how many times real
    time), the wall clock in real-time mode.

The generated protobuf module is looked up in --python-dir, $PENDULUM_PYTHON_DIR, then as the
Python client finds it (proto/python/pendulum_lli: the build folder, else generated with protoc).
"""
from __future__ import annotations

import argparse
import collections
import math
import os
import signal
import sys
import time
from pathlib import Path


def import_protocol(python_dir: str | None):
    for d in [python_dir, os.environ.get("PENDULUM_PYTHON_DIR")]:
        if d and (Path(d) / "pendulum" / "v1" / "lli_pb2.py").is_file():
            sys.path.insert(0, d)
            break
    try:
        from pendulum.v1 import lli_pb2
        return lli_pb2
    except ImportError:
        pass
    try:
        from pendulum_client import lli
        lli_pb2 = lli.lli_pb2
    except ImportError as e:
        sys.exit(f"live_viewer: cannot import pendulum.v1.lli_pb2 ({e}); build the project "
                 f"(cmake writes <build>/python) and pass --python-dir <build>/python")
    return lli_pb2


def wrap(angle: float) -> float:
    """angle in (-pi, pi], as the daemon sends theta."""
    return math.atan2(math.sin(angle), math.cos(angle))


class Telemetry:
    """The last `window` seconds (daemon clock) of observations, decoded from Envelope frames, with
    theta unwrapped within each episode and the episode starts found from sequence and flags."""

    SERIES = ("t", "x", "theta", "voltage", "episode")

    def __init__(self, lli_pb2, window_s: float = 20.0, clock=time.monotonic):
        self.pb = lli_pb2
        self.window_s = window_s
        self.clock = clock
        self.t = collections.deque()
        self.x = collections.deque()
        self.theta = collections.deque()    # rad, unwrapped within its episode
        self.voltage = collections.deque()
        self.episode = collections.deque()  # episode number of each sample (0: begun before we came)
        self.starts = collections.deque()   # (t, episode number) of the episode starts in the window
        self.last = None
        self.received = 0
        self.rejected = 0   # undecodable frames, other protocol versions, bodies that are no observation
        self.gaps = 0       # missed sequence numbers (slow subscriber or daemon overruns)
        self.episodes = 0   # episode starts seen
        self.episode_steps = 0  # observations of the current episode so far
        self._rate = collections.deque()    # (wall s, daemon s) of recent observations
        self._last_wall = None
        self._last_is_start = False

    def _clear(self):
        for name in self.SERIES:
            getattr(self, name).clear()
        self.starts.clear()
        self._rate.clear()

    def _start_episode_at_last(self):
        """The newest sample begins an episode: its theta is taken as sent, not unwrapped on."""
        self.episodes += 1
        self.episode_steps = 0
        self.theta[-1] = wrap(self.last.state.theta)
        self.episode[-1] = self.episodes
        self.starts.append((self.t[-1], self.episodes))
        self._last_is_start = True

    def feed(self, frame: bytes) -> bool:
        env = self.pb.Envelope()
        try:
            env.ParseFromString(frame)
        except Exception:  # a DecodeError: count it, never crash the viewer on bad input
            self.rejected += 1
            return False
        if env.protocol_version != self.pb.PROTOCOL_VERSION_1 or env.WhichOneof("body") != "observation":
            self.rejected += 1
            return False
        o = env.observation
        prev = self.last
        if prev is not None and o.sequence < prev.sequence:  # the daemon restarted: start over
            self._clear()
            prev = None
        if prev is not None and o.sequence > prev.sequence + 1:
            self.gaps += o.sequence - prev.sequence - 1
        # A reset done at once (the twin's) is answered with the period it starts in: the next
        # observation repeats that sequence number, and the previous sample began the episode.
        if prev is not None and o.sequence == prev.sequence and self.t and not self._last_is_start:
            self._start_episode_at_last()
        # A reset that takes periods (the rig re-centring) ends where flags.resetting falls.
        starts_here = prev is not None and prev.flags.resetting and not o.flags.resetting
        t = o.timestamp_ns * 1e-9
        theta = wrap(o.state.theta)
        if prev is None or not self.theta:
            unwrapped = theta
        else:
            unwrapped = self.theta[-1] + wrap(theta - wrap(prev.state.theta))
        self.t.append(t)
        self.x.append(o.state.x)
        self.theta.append(unwrapped)
        self.voltage.append(o.applied_voltage)
        self.episode.append(self.episodes)
        self.last = o
        self.episode_steps += 1
        self._last_is_start = False
        if starts_here:
            self._start_episode_at_last()
        while self.t and self.t[0] < t - self.window_s:
            for name in self.SERIES:
                getattr(self, name).popleft()
        while self.starts and self.starts[0][0] < t - self.window_s:
            self.starts.popleft()
        wall = self.clock()
        self._rate.append((wall, t))
        while len(self._rate) > 2 and self._rate[0][0] < wall - 2.0:
            self._rate.popleft()
        self._last_wall = wall
        self.received += 1
        return True

    def speed(self) -> float | None:
        """Daemon seconds per wall-clock second over the last 2 s (1 in real time; lockstep: as
        fast as the agent steps), 0 when nothing came for a second, None before it is known."""
        if self._last_wall is None:
            return None
        if self.clock() - self._last_wall > 1.0:
            return 0.0
        (w0, t0), (w1, t1) = self._rate[0], self._rate[-1]
        return (t1 - t0) / (w1 - w0) if w1 - w0 > 0.2 else None


def plot_series(tm: Telemetry):
    """(t - latest [s], theta [deg]) with a break (NaN) where an episode starts: the lines the
    viewer draws, so that tests see what a user sees."""
    if not tm.t:
        return [], []
    latest = tm.t[-1]
    ts, th = [], []
    for i, (t, theta, ep) in enumerate(zip(tm.t, tm.theta, tm.episode)):
        if i and ep != tm.episode[i - 1]:
            ts.append(float("nan"))
            th.append(float("nan"))
        ts.append(t - latest)
        th.append(math.degrees(theta))
    return ts, th


class View:
    def __init__(self, telemetry: Telemetry, endpoint: str):
        import matplotlib.pyplot as plt

        from studies.cartpole import CartPoleArtist

        self.tm = telemetry
        self.fig = plt.figure(figsize=(8, 6.5))
        gs = self.fig.add_gridspec(3, 1, height_ratios=[1.4, 1.2, 1])
        self.ax_cart = self.fig.add_subplot(gs[0])
        self.ax_theta = self.fig.add_subplot(gs[1])
        self.ax_x = self.fig.add_subplot(gs[2], sharex=self.ax_theta)
        self.ax_cart.set_title(f"pendulum-lli telemetry: {endpoint}", fontsize=10)
        self.cart = CartPoleArtist(self.ax_cart)
        (self.l_theta,) = self.ax_theta.plot([], [], color="#dd8452")
        for k in range(-15, 16):  # upright at odd multiples of 180, hanging at even ones
            upright = k % 2 != 0
            self.ax_theta.axhline(180 * k, color="#55a868" if upright else "0.6", lw=0.8,
                                  ls="--" if upright else ":")
        self.ax_theta.set(ylabel="θ [deg]\n0 hanging, ±180 up", ylim=(-200, 200))
        self.ax_theta.set_yticks([-180, -90, 0, 90, 180])
        self.ax_theta.set_title("unwrapped: ±360 = one turn", loc="right", fontsize=8, color="0.3")
        self.status_text = self.ax_theta.set_title("", loc="left", fontsize=8, family="monospace")
        (self.l_x,) = self.ax_x.plot([], [], color="#4c72b0")
        for s in (-1, 1):
            self.ax_x.axhline(s * 0.36, color="#c44e52", lw=0.8, ls=":")
        self.ax_x.set(ylabel="x [m]", xlabel="t − latest [s] (the daemon's clock: simulated in lockstep)",
                      ylim=(-0.45, 0.45))
        for a in (self.ax_theta, self.ax_x):
            a.grid(alpha=0.3)
        self.markers = []  # the episode-start lines and labels of the last draw
        self.fig.tight_layout()

    def status(self) -> str:
        tm = self.tm
        o = tm.last
        flags = o.flags
        notes = [n for n, on in [("LIMIT", flags.limit_reached), ("WATCHDOG", flags.watchdog_fired),
                                 ("FAULT", flags.fault_latched), ("resetting", flags.resetting)] if on]
        speed = tm.speed()
        clock = ("paused" if speed == 0.0 else "" if speed is None else
                 "real time" if abs(speed - 1.0) < 0.1 else f"{speed:.3g}x real time")
        episode = (f"episode {tm.episodes}, step {tm.episode_steps}" if tm.episodes else
                   "episode begun before the viewer")
        return (f"{episode}  seq {o.sequence}  V = {o.applied_voltage:+5.1f} V  {clock}  "
                f"{' '.join(notes)}").rstrip()

    def draw(self):
        tm = self.tm
        if tm.last is None:
            self.cart.update(0.0, 0.0, "waiting for telemetry ...")
            return
        s = tm.last.state
        self.cart.update(s.x, s.theta)
        self.status_text.set_text(self.status())
        ts, th = plot_series(tm)
        self.l_theta.set_data(ts, th)
        latest = tm.t[-1]
        self.l_x.set_data([t - latest for t in tm.t], list(tm.x))
        for m in self.markers:
            m.remove()
        self.markers = []
        for t, n in tm.starts:
            for a in (self.ax_theta, self.ax_x):
                self.markers.append(a.axvline(t - latest, color="#8172b3", lw=1.0, alpha=0.8))
            self.markers.append(self.ax_theta.text(t - latest, 0.97, f" {n}", color="#8172b3",
                                                   fontsize=7, va="top",
                                                   transform=self.ax_theta.get_xaxis_transform()))
        finite = [abs(v) for v in th if v == v]
        top = max(200.0, 180.0 * math.ceil(max(finite) / 180.0) + 20.0) if finite else 200.0
        self.ax_theta.set_ylim(-top, top)
        turns = int(top // 180)
        step = 1 if turns <= 2 else 2 * math.ceil(turns / 6)  # at most ~7 ticks, on multiples of 180
        self.ax_theta.set_yticks([180 * k for k in range(-turns, turns + 1) if k % step == 0] +
                                 ([-90, 90] if turns <= 1 else []))
        span = max(1.0, min(tm.window_s, latest - tm.t[0]))
        self.ax_theta.set_xlim(-span, 0.02 * span)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--endpoint", default="tcp://127.0.0.1:10011", help="the daemon's telemetry PUB")
    ap.add_argument("--python-dir", help="where pendulum/v1/lli_pb2.py is (<build>/python)")
    ap.add_argument("--window", type=float, default=20.0, help="seconds of history in the plots")
    ap.add_argument("--fps", type=float, default=20.0)
    ap.add_argument("--png-dir", type=Path, help="headless: write frames here instead of a window")
    ap.add_argument("--frames", type=int, default=0, help="stop after N frames (0: run until closed)")
    ap.add_argument("--timeout", type=float, default=0.0,
                    help="give up after S seconds without any telemetry (0: wait forever)")
    args = ap.parse_args(argv)

    lli_pb2 = import_protocol(args.python_dir)
    import zmq

    import matplotlib
    if args.png_dir:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctx = zmq.Context.instance()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    sub.setsockopt(zmq.RCVHWM, 10000)
    sub.setsockopt(zmq.LINGER, 0)
    sub.connect(args.endpoint)
    tm = Telemetry(lli_pb2, args.window)
    view = View(tm, args.endpoint)
    period = 1.0 / max(1e-3, args.fps)
    started = time.monotonic()

    def drain(wait_s: float) -> int:
        n = 0
        if sub.poll(int(wait_s * 1000)):
            while True:
                try:
                    n += tm.feed(sub.recv(zmq.NOBLOCK))
                except zmq.Again:
                    break
        return n

    def stop(*_):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, stop)  # a plain `kill` ends the viewer as Ctrl-C does

    frame = 0
    try:
        if args.png_dir:
            args.png_dir.mkdir(parents=True, exist_ok=True)
        else:
            plt.ion()
            plt.show(block=False)
        while args.frames == 0 or frame < args.frames:
            got = drain(period)
            if tm.received == 0 and args.timeout and time.monotonic() - started > args.timeout:
                print(f"live_viewer: no telemetry from {args.endpoint} in {args.timeout:g} s",
                      file=sys.stderr)
                return 1
            if args.png_dir:
                if not got:
                    continue  # a headless frame shows new data, not the same picture again
                view.draw()
                view.fig.savefig(args.png_dir / f"frame_{frame:04d}.png", dpi=70)
            else:
                if not plt.fignum_exists(view.fig.number):
                    break
                view.draw()
                view.fig.canvas.draw_idle()
                view.fig.canvas.flush_events()
            frame += 1
    except KeyboardInterrupt:
        pass
    finally:
        sub.close()
    print(f"live_viewer: {tm.received} observations, {tm.gaps} missed, {tm.rejected} rejected, "
          f"{frame} frames, {tm.episodes} episode starts")
    return 0


if __name__ == "__main__":
    sys.exit(main())
