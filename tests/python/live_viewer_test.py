#!/usr/bin/python3
"""scripts/live_viewer.py against a real pendulum-lli (lockstep twin), headless (matplotlib Agg).

A client drives three episodes while the viewer's Telemetry subscribes: one that starts near
upright with speed enough to turn over and over (the wrapped angle the daemon sends jumps by 2 pi
at every turn), one from rest with bang-bang pushes, one turning the other way. The viewer must
mark exactly those episode starts, at the reset replies' times; draw theta in degrees without
any jump inside an episode, equal to the daemon's angle modulo 360 and starting at the reset's
angle; break the line between episodes; and say which episode and step it shows. A rig-like
stream (flags.resetting for some periods, then a daemon restart) is fed by hand. Finally the
script itself runs headless against the daemon while the client keeps driving episodes.

usage: live_viewer_test.py PENDULUM_LLI SOURCE_ROOT WORK_DIR
"""
import math
import os
import shutil
import subprocess
import sys
import time

lli, root, work = sys.argv[1:4]
sys.path.insert(0, os.path.join(root, "tests", "python"))
sys.path.insert(0, os.path.join(root, "scripts"))
sys.path.insert(0, os.path.join(root, "proto", "python"))
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import zmq  # noqa: E402

import live_viewer  # noqa: E402
from daemon import Daemon  # noqa: E402
from pendulum_lli import Client  # noqa: E402

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

failures = []
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def wrapped_deg(theta):
    return math.degrees(live_viewer.wrap(theta))


lli_pb2 = live_viewer.import_protocol(None)
config = os.path.join(root, "config", "lli-sim.yaml")
with Daemon(lli, config) as daemon:
    ctx = zmq.Context.instance()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    sub.setsockopt(zmq.RCVHWM, 100000)
    sub.setsockopt(zmq.LINGER, 0)
    sub.connect(daemon.telemetry)
    tm = live_viewer.Telemetry(lli_pb2, window_s=1e6)

    def drain(until_sequence, timeout_s=20.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if not sub.poll(100):
                if tm.last is not None and tm.last.sequence >= until_sequence:
                    return
                continue
            while True:
                try:
                    tm.feed(sub.recv(zmq.NOBLOCK))
                except zmq.Again:
                    break

    with Client(daemon.control, name="live-viewer-test") as c:
        # A SUB joins asynchronously: step until the viewer hears the daemon.
        c.reset()
        deadline = time.monotonic() + 20 * TIME_SCALE
        while time.monotonic() < deadline and not sub.poll(0):
            c.step(action_index=1)
            time.sleep(0.01)
        last = c.step(action_index=1)
        drain(last.sequence)
        starts_before = tm.episodes
        plan = [((0.0, 0.0, math.pi - 0.05, 9.0), [1] * 160),
                (None, [2] * 12 + [0] * 12 + [2] * 12 + [1] * 40),
                ((0.0, 0.0, -2.9, -9.0), [1] * 120)]
        resets, steps = [], []  # the daemon's replies, per episode
        for start, actions in plan:
            resets.append(c.reset(state=start) if start else c.reset())
            steps.append([c.step(action_index=a) for a in actions])
        drain(steps[-1][-1].sequence)
    sub.close()

    check(tm.gaps == 0, f"the viewer missed no observation ({tm.gaps} missed)")
    new_starts = [(t, n) for t, n in tm.starts if n > starts_before]
    check(tm.episodes - starts_before == 3, f"three episode starts marked ({tm.episodes - starts_before})")
    check([t for t, _ in new_starts] == [r.timestamp_ns * 1e-9 for r in resets],
          "each start is marked at its reset reply's time")
    # What is drawn: plot_series, with NaN between episodes.
    ts, th = live_viewer.plot_series(tm)
    episodes = []
    for t, v in zip(ts, th):
        if v != v:
            episodes.append([])
        elif episodes:
            episodes[-1].append(v)
        else:
            episodes.append([v])
    drawn = episodes[-3:]
    check(len(episodes) >= 3 and [len(e) for e in drawn] == [len(s) + 1 for s in steps],
          f"the line breaks between episodes: one segment per episode, reset + steps "
          f"({[len(e) for e in drawn]} vs {[len(s) + 1 for s in steps]})")
    raw_jumps = max(abs(wrapped_deg(b.state.theta) - wrapped_deg(a.state.theta))
                    for a, b in zip(steps[0], steps[0][1:]))
    check(raw_jumps > 300, f"the daemon's wrapped angle does jump in the spinning episode ({raw_jumps:.0f} deg)")
    for i, (reset, ep_steps, line) in enumerate(zip(resets, steps, drawn)):
        jump = max(abs(b - a) for a, b in zip(line, line[1:]))
        check(jump < 60, f"episode {i + 1}: no jump in the drawn angle (largest step {jump:.1f} deg)")
        check(abs(line[0] - wrapped_deg(reset.state.theta)) < 1e-9,
              f"episode {i + 1}: the line starts at the reset's angle ({line[0]:.2f} deg)")
        sent = [wrapped_deg(o.state.theta) for o in [reset, *ep_steps]]
        off = max(abs(((v - s + 180) % 360) - 180) for v, s in zip(line, sent))
        check(off < 1e-6, f"episode {i + 1}: the drawn angle is the daemon's modulo 360 (off by {off:.2g} deg)")
    check(max(drawn[0]) > 540, f"a pendulum that turns over goes on past 360 deg ({max(drawn[0]):.0f})")
    check(min(drawn[2]) < -360, f"turning the other way goes below -360 deg ({min(drawn[2]):.0f})")

    # The figure (Agg): markers, limits, status line, a PNG.
    tm.window_s = 60.0
    view = live_viewer.View(tm, daemon.telemetry)
    view.draw()
    in_window = [t for t, _ in tm.starts if t >= tm.t[-1] - tm.window_s]
    lines = [m for m in view.markers if isinstance(m, matplotlib.lines.Line2D)]
    labels = [m.get_text().strip() for m in view.markers if isinstance(m, matplotlib.text.Text)]
    check(len(lines) == 2 * len(in_window) and len(in_window) >= 3,
          f"a vertical line on both plots per episode start ({len(lines)} lines, {len(in_window)} starts)")
    check(labels[-3:] == [str(n) for _, n in new_starts], f"the markers are numbered {labels[-3:]}")
    x, y = view.l_theta.get_data()
    check(abs(x[-1]) < 1e-12 and all(v <= 0 for v in x if v == v), "time runs up to 0, the latest observation")
    lo, hi = view.ax_theta.get_ylim()
    check(lo <= min(drawn[2]) and hi >= max(drawn[0]), f"the theta axis holds the whole turn ({lo:.0f}..{hi:.0f})")
    status = view.status()
    check(f"episode {tm.episodes}, step {len(steps[-1])}" in status, f"the status says episode and step: {status!r}")
    png = os.path.join(work, "viewer.png")
    view.fig.savefig(png, dpi=70)
    check(open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "the figure renders to PNG")

    # The script itself, headless, while the client keeps driving episodes.
    frames = os.path.join(work, "frames")
    viewer = subprocess.Popen([sys.executable, os.path.join(root, "scripts", "live_viewer.py"), "--endpoint",
                               daemon.telemetry, "--png-dir", frames, "--frames", "6", "--timeout", "30",
                               "--fps", "20", "--window", "5"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    with Client(daemon.control, name="live-viewer-test") as c:
        deadline = time.monotonic() + 60 * TIME_SCALE
        while viewer.poll() is None and time.monotonic() < deadline:
            c.reset(state=(0.0, 0.0, 0.3, 0.0))
            for _ in range(40):
                c.step(action_index=1)
            time.sleep(0.05)
    out, err = viewer.communicate(timeout=30 * TIME_SCALE)
    check(viewer.returncode == 0, f"live_viewer.py exits 0 ({viewer.returncode}: {err[-300:]})")
    check(len([f for f in os.listdir(frames) if f.endswith(".png")]) == 6, "live_viewer.py wrote 6 frames")
    check(" episode starts" in out and not out.rstrip().endswith(" 0 episode starts"),
          f"live_viewer.py saw episode starts: {out.strip()}")

# A rig's reset takes periods (flags.resetting), and a restarted daemon counts from 0 again.
tm = live_viewer.Telemetry(lli_pb2, window_s=100.0)


def frame(seq, theta, resetting=False):
    env = lli_pb2.Envelope(protocol_version=lli_pb2.PROTOCOL_VERSION_1)
    env.observation.sequence = seq
    env.observation.timestamp_ns = seq * 10_000_000
    env.observation.state.theta = theta
    env.observation.flags.resetting = resetting
    return env.SerializeToString()


for k in range(10):
    tm.feed(frame(k, live_viewer.wrap(math.radians(25 * k))))
for k in range(10, 20):
    tm.feed(frame(k, 0.0, resetting=True))
for k in range(20, 25):
    tm.feed(frame(k, 0.01))
check(tm.episodes == 1 and tm.starts[-1][0] == 0.2, f"the rig's reset ends where flags.resetting falls ({list(tm.starts)})")
check(abs(math.degrees(tm.theta[9]) - 225) < 1e-9, "a turn before the reset is unwrapped (225 deg, not -135)")
check(tm.episode_steps == 4, f"steps are counted from the reset ({tm.episode_steps})")
tm.feed(frame(3, 0.2))
check(len(tm.t) == 1 and not tm.starts, "a restarted daemon (sequence back to 3) starts the plot over")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
