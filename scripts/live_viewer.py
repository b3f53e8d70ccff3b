#!/usr/bin/python3
"""Live viewer: animates the cart-pole and plots theta and x from pendulum-lli's telemetry.

  live_viewer.py [--endpoint tcp://127.0.0.1:10011] [--window 20]
  live_viewer.py --png-dir DIR --frames N      (headless: writes N frames as PNG and exits)

It only subscribes (the daemon's PUB socket: one Envelope{observation} per step or tick), so it
can watch while an agent trains or runs, never takes the lease and never commands the motor.
The generated protobuf module is looked up in --python-dir, $PENDULUM_PYTHON_DIR, then
build/python (cmake writes <build>/python/pendulum/v1/lli_pb2.py).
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

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))


def import_protocol(python_dir: str | None):
    for d in [python_dir, os.environ.get("PENDULUM_PYTHON_DIR"), str(ROOT / "build" / "python")]:
        if d and (Path(d) / "pendulum" / "v1" / "lli_pb2.py").is_file():
            sys.path.insert(0, d)
            break
    try:
        from pendulum.v1 import lli_pb2
    except ImportError as e:
        sys.exit(f"live_viewer: cannot import pendulum.v1.lli_pb2 ({e}); build the project "
                 f"(cmake writes <build>/python) and pass --python-dir <build>/python")
    return lli_pb2


class Telemetry:
    """The last `window` seconds of observations, decoded from Envelope frames."""

    def __init__(self, lli_pb2, window_s: float = 20.0):
        self.pb = lli_pb2
        self.window_s = window_s
        self.t = collections.deque()
        self.x = collections.deque()
        self.theta = collections.deque()
        self.voltage = collections.deque()
        self.last = None
        self.received = 0
        self.rejected = 0   # undecodable frames, other protocol versions, bodies that are no observation
        self.gaps = 0       # missed sequence numbers (slow subscriber or daemon overruns)
        self._seq = None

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
        if self._seq is not None and o.sequence > self._seq + 1:
            self.gaps += o.sequence - self._seq - 1
        if self._seq is not None and o.sequence < self._seq:  # daemon restarted: start over
            for d in (self.t, self.x, self.theta, self.voltage):
                d.clear()
        self._seq = o.sequence
        t = o.timestamp_ns * 1e-9
        self.t.append(t)
        self.x.append(o.state.x)
        self.theta.append(o.state.theta)
        self.voltage.append(o.applied_voltage)
        while self.t and self.t[0] < t - self.window_s:
            for d in (self.t, self.x, self.theta, self.voltage):
                d.popleft()
        self.last = o
        self.received += 1
        return True


class View:
    def __init__(self, telemetry: Telemetry, endpoint: str):
        import matplotlib.pyplot as plt

        from studies.cartpole import CartPoleArtist

        self.tm = telemetry
        self.fig = plt.figure(figsize=(8, 6))
        gs = self.fig.add_gridspec(3, 1, height_ratios=[1.4, 1, 1])
        self.ax_cart = self.fig.add_subplot(gs[0])
        self.ax_theta = self.fig.add_subplot(gs[1])
        self.ax_x = self.fig.add_subplot(gs[2], sharex=self.ax_theta)
        self.ax_cart.set_title(f"pendulum-lli telemetry: {endpoint}", fontsize=10)
        self.cart = CartPoleArtist(self.ax_cart)
        (self.l_theta,) = self.ax_theta.plot([], [], color="#dd8452")
        self.ax_theta.axhline(math.pi, color="0.5", lw=0.8, ls=":")
        self.ax_theta.set(ylabel="θ [rad] (π up)", ylim=(0, 2 * math.pi))
        (self.l_x,) = self.ax_x.plot([], [], color="#4c72b0")
        for s in (-1, 1):
            self.ax_x.axhline(s * 0.36, color="#c44e52", lw=0.8, ls=":")
        self.ax_x.set(ylabel="x [m]", xlabel="t [s]", ylim=(-0.45, 0.45))
        for a in (self.ax_theta, self.ax_x):
            a.grid(alpha=0.3)
        self.fig.tight_layout()

    def draw(self):
        tm = self.tm
        if tm.last is None:
            self.cart.update(0.0, 0.0, "waiting for telemetry ...")
            return
        s = tm.last.state
        flags = tm.last.flags
        notes = [n for n, on in [("LIMIT", flags.limit_reached), ("WATCHDOG", flags.watchdog_fired),
                                 ("FAULT", flags.fault_latched), ("resetting", flags.resetting)] if on]
        self.cart.update(s.x, s.theta,
                         f"seq {tm.last.sequence}  V = {tm.last.applied_voltage:+5.1f} V  "
                         f"{' '.join(notes)}")
        t = list(tm.t)
        th = [v % (2 * math.pi) for v in tm.theta]
        for i in range(1, len(th)):  # no line across the axis where theta passes hanging
            if abs(th[i] - th[i - 1]) > math.pi:
                th[i - 1] = float("nan")
        self.l_theta.set_data(t, th)
        self.l_x.set_data(t, list(tm.x))
        if t:
            lo = max(t[0], t[-1] - tm.window_s)
            self.ax_theta.set_xlim(lo, max(lo + 1.0, t[-1]))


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
          f"{frame} frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())
