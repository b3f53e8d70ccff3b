#!/usr/bin/python3
"""Hostile clients against the real pendulum-lli, written from lli.proto alone. One scenario per
ctest; `all` runs every one and prints the table of figures for the README.

Each attack runs for a few seconds in its own process while a well-behaved real-time controller
(harness "steady" agent: one step per tick) and a telemetry recorder run. Checked for every
attack, in control periods (sequence numbers and the daemon's own tick timestamps), not wall time:
  - the controller's steps are answered by the first tick after they were sent (>= 95 %, none
    later than the 3rd), and the watchdog rule holds on the telemetry;
  - the daemon's RSS stays under RSS_BOUND_KB above its size before the attack;
  - SIGTERM during the attack ends the daemon within 1 s (exit code 0).
Attacks:
  sub-1mb        one 1 MB telemetry subscription (closes that connection, never reaches the trie)
  sub-100k       100 000 distinct small subscriptions (restarts the telemetry socket past the cap)
  sub-64mb       one 64 MB frame on the telemetry socket (XSUB), also against the lockstep daemon
  control-64mb   one 64 MB frame on the control socket, also against the lockstep daemon
  oversized      64 KiB requests (ERROR_CODE_OVERSIZED, counted) and 2 MiB ones (closed unanswered)
  flood          as many small requests as possible, 64 in flight
  churn          connect, Hello, close, as fast as possible (the next-tick share is a figure here)
  churn-rt       the same against the daemon at realtime.priority 50, as the rig's config runs it,
                 and the controller at SCHED_FIFO 40: the next-tick bound holds (skipped, exit 77,
                 where SCHED_FIFO is refused)
Single checks:
  fd-reuse       a closed lease holder's disconnect is never applied to a newcomer on its
                 descriptor: under a flooding client, the holder resets and closes, a newcomer
                 resets at once and gets the lease (12 rounds)
  hello-log      1000 Hellos with an empty and 1000 with a 200-character name: 2 log lines
  reset-theta    ResetRequest with theta = 1e300: INVALID_ARGUMENT naming theta

    PYTHONPATH=build/python:proto/python:tests/reliability PENDULUM_LLI_BIN=build/bin/pendulum-lli \\
        /usr/bin/python3 tests/reliability/hostile.py all

`--set KEY=VALUE` (repeatable, before the scenarios) passes a setting to the real-time daemon,
e.g. `--set realtime.priority=50` to run it as the rig's config does (SCHED_FIFO: root, or the
unit's LimitRTPRIO).
"""
import os
import subprocess
import sys
import threading
import time

import harness as h  # noqa: E402
import pendulum_lli as lli  # noqa: E402

WATCHDOG = 2
RT = ["twin.action_delay_s=0", f"watchdog.ticks={WATCHDOG}", "log.stats_interval_s=0"]
ATTACK_S = 4.0
RSS_BOUND_KB = 16 * 1024  # growth during any one attack
# Against a daemon at a real-time priority the controller runs real-time too (below the daemon),
# as a controller on the rig would: its send time is taken before its own libzmq I/O thread writes
# the request, and at normal priority on a loaded machine that thread alone can be late by ticks.
CONTROLLER_FIFO = 40


class RssSampler(threading.Thread):
    def __init__(self, pid):
        super().__init__(daemon=True)
        self.pid, self.peak, self._halt = pid, 0, threading.Event()
        self.start()

    def run(self):
        while not self._halt.is_set():
            try:
                self.peak = max(self.peak, h.rss_kb(self.pid))
            except OSError:
                return
            time.sleep(0.02)

    def stop(self):
        self._halt.set()
        self.join(2)
        return self.peak


# ---- the attacks (each runs in its own process: `hostile.py attack NAME CONTROL TELEMETRY S`) ----

def zmtp_connect(endpoint, socket_type):
    """A raw ZMTP 3.0 peer (NULL mechanism) over TCP: what a hostile client needs, no libzmq (a
    libzmq SUB given a 1 MB topic overflows its own stack in its recursive trie when closed)."""
    import socket as so
    import struct
    host, port = endpoint[len("tcp://"):].rsplit(":", 1)
    s = so.create_connection((host, int(port)), timeout=5 * h.TIME_SCALE)
    s.sendall(b"\xff" + b"\0" * 8 + b"\x7f" + b"\x03\x00" + b"NULL".ljust(20, b"\0") + b"\0" * 32)
    greeting = b""
    while len(greeting) < 64:
        chunk = s.recv(64 - len(greeting))
        if not chunk:
            raise OSError("closed during the greeting")
        greeting += chunk
    body = b"\x05READY" + b"\x0bSocket-Type" + struct.pack(">I", len(socket_type)) + socket_type
    s.sendall(bytes([0x04, len(body)]) + body)
    return s


def zmtp_send_frame_header(s, size):
    """Announces one frame of `size` bytes (a long frame); the caller streams the body."""
    import struct
    s.sendall(b"\x02" + struct.pack(">Q", size))


def zmtp_send_big(s, first_byte, size, seconds):
    """Sends a frame of `size` bytes starting with first_byte, streamed in 1 MiB chunks, until
    the daemon closes the connection (what a frame over ZMQ_MAXMSGSIZE gets) or time is up."""
    zmtp_send_frame_header(s, size)
    chunk = bytes([first_byte]) + b"x" * ((1 << 20) - 1)
    sent, end = 0, time.monotonic() + seconds
    try:
        while sent < size and time.monotonic() < end:
            s.sendall(chunk[: min(len(chunk), size - sent)])
            sent += len(chunk)
            chunk = b"x" * (1 << 20)
    except OSError:
        return sent, True
    return sent, False


def attack_main(name, control, telemetry, seconds):
    import zmq
    from pendulum.v1 import lli_pb2
    ctx = zmq.Context.instance()
    end = time.monotonic() + seconds
    count = 0

    def envelope(rid, fill):
        e = lli_pb2.Envelope(protocol_version=1, request_id=rid)
        fill(e)
        return e.SerializeToString()

    if name in ("sub-1mb", "sub-64mb", "control-64mb"):
        # One big frame per connection, a new connection each second: a subscription of 1 MB or
        # 64 MB (first byte 1) on the telemetry socket, a 64 MB request on the control socket.
        size = (1 << 20) if name == "sub-1mb" else (64 << 20)
        endpoint, kind = (control, b"DEALER") if name == "control-64mb" else (telemetry, b"SUB")
        closed = 0
        while time.monotonic() < end:
            t0 = time.monotonic()
            try:
                s = zmtp_connect(endpoint, kind)
                sent, was_closed = zmtp_send_big(s, 1, size, 1.0)
                closed += was_closed
                s.close()
            except OSError:
                closed += 1
            count += 1
            time.sleep(max(0.0, 1.0 - (time.monotonic() - t0)))
        print("CLOSED_BY_DAEMON", closed, flush=True)
    elif name == "sub-100k":
        # Raw ZMTP: a libzmq SUB drops subscriptions beyond its high-water mark, we do not. Each
        # second a new connection subscribes to 100 000 new distinct topics.
        conns, k = [], 0
        while time.monotonic() < end and k < (10_000_000 if seconds >= 30 else 1_000_000):
            t0 = time.monotonic()
            try:
                s = zmtp_connect(telemetry, b"SUB")
                frames = []
                for _ in range(100_000):
                    topic = b"\x01topic-%d" % k
                    frames.append(bytes([0, len(topic)]) + topic)
                    k += 1
                s.sendall(b"".join(frames))
                conns.append(s)
                count += 100_000
            except OSError:
                pass
            time.sleep(max(0.0, 1.0 - (time.monotonic() - t0)))
        for s in conns:
            s.close()
    elif name == "oversized":
        s = ctx.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.RCVTIMEO, 2000)
        s.connect(control)
        answered = 0
        for rid in range(1, 1000):
            if time.monotonic() > end:
                break
            s.send(envelope(rid, lambda e: e.hello.__setattr__("client_name", "x" * (64 << 10))))
            try:
                r = lli_pb2.Envelope()
                r.ParseFromString(s.recv())
                answered += r.error.code == lli_pb2.ERROR_CODE_OVERSIZED
            except zmq.Again:
                break
            count += 1
        print("OVERSIZED_ANSWERED", answered, flush=True)
        big = ctx.socket(zmq.DEALER)
        big.setsockopt(zmq.LINGER, 0)
        big.setsockopt(zmq.RCVTIMEO, 1000)
        big.connect(control)
        big.send(b"\x0a" * (2 << 20))
        try:
            big.recv()
            print("HUGE_ANSWERED 1", flush=True)
        except zmq.Again:
            print("HUGE_ANSWERED 0", flush=True)
        time.sleep(max(0.0, end - time.monotonic()))
    elif name in ("flood", "flood-deep"):
        depth = 64 if name == "flood" else 2000  # deep: the daemon always has a full batch
        s = ctx.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.setsockopt(zmq.SNDHWM, 10000)
        s.connect(control)
        in_flight, rid = 0, 1
        while time.monotonic() < end:
            while in_flight < depth:
                s.send(envelope(rid, lambda e: e.observe.SetInParent()))
                rid += 1
                in_flight += 1
            if s.poll(100):
                while True:
                    try:
                        s.recv(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    count += 1
                    in_flight -= 1
    elif name == "churn":
        while time.monotonic() < end:
            try:
                s = ctx.socket(zmq.DEALER)
            except zmq.ZMQError:  # EMFILE: this process's I/O thread has not closed the last ones yet
                time.sleep(0.001)
                continue
            s.setsockopt(zmq.LINGER, 0)
            s.connect(control)
            s.send(envelope(1, lambda e: e.hello.__setattr__("client_name", "churn")))
            s.close()
            count += 1
    else:
        raise SystemExit(f"unknown attack {name}")
    print("ATTACK", name, count, flush=True)


def start_attack(name, d, seconds=ATTACK_S):
    proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), "attack", name, d.control,
                             d.telemetry, str(seconds)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, bufsize=1, env=h.python_env())
    return proc, h.Lines(proc)


def sigterm_seconds(d):
    """How long the daemon took to exit on SIGTERM, and its exit code (10 s, -9: killed)."""
    t0 = time.monotonic()
    code = d.stop()
    return (10.0, -9) if code == -1 else (time.monotonic() - t0, code)


def check_sigterm(d, stop_s, code):
    """SIGTERM during the attack ended the daemon cleanly and in time; if not, its last words."""
    if code != 0:
        print("  the daemon's log, last lines:\n    " + "\n    ".join(d.log().splitlines()[-8:]))
    h.check(code == 0 and stop_s <= 1.0, f"SIGTERM during the attack: exit {code} in {stop_s:.2f} s (bound 1 s)")


RESULTS = []


def real_time_attack(name, settings=(), label=None, bounded=True):
    """The attack against the real-time twin with a steady controller: figures and checks."""
    h.skip_if_emulated(f"{label or name} is a real-time attack: its premise is a steady controller "
                       "answered at the next 50 ms tick (>= 95 %) and SIGTERM honoured within 1 s while the "
                       "attacker runs; under emulation the daemon is ten times slower, so the bounds "
                       "measure the emulator, not the daemon")
    import fault_injection as fi
    d = h.Daemon(h.SIM_RT, RT + list(settings) + ["lease.timeout_ms=30000"])
    if "SCHED_FIFO refused" in d.log():
        d.stop()
        print(f"SKIPPED: {label or name} needs SCHED_FIFO (root, or the unit's LimitRTPRIO); "
              "the daemon was refused it")
        sys.exit(77)
    rec = h.Recorder(d.telemetry)
    agent = h.run_agent(d.control, "steady", fifo_priority=CONTROLLER_FIFO if settings else 0)
    lines = h.Lines(agent)
    lines.wait_count(41, 30)
    with lli.Client(d.control, name="hostile-probe") as c:
        st0 = c.stats()
    rss0 = h.rss_kb(d.proc.pid)
    sampler = RssSampler(d.proc.pid)
    n_base = len(lines.lines)
    attacker, attack_lines = start_attack(name, d)
    time.sleep(ATTACK_S - 0.5)
    n_end = len(lines.lines)
    with lli.Client(d.control, name="hostile-probe", timeout_ms=5000) as c:
        st = c.stats()
    # SIGTERM while the attack is still going on.
    stop_s, code = sigterm_seconds(d)
    peak = sampler.stop()
    agent.kill()
    agent.wait()
    attacker.wait(30 * h.TIME_SCALE)
    samples = rec.stop()
    ticks = [(s[0], s[4]) for s in samples]
    during, lat = fi.step_delays(lines.lines[n_base + 2:n_end - 1], ticks)
    overruns = st.overruns - st0.overruns
    periods = st.ticks - st0.ticks
    growth = peak - rss0
    on_time = sum(x == 1 for x in during) / max(1, len(during))
    RESULTS.append((label or name, "real time", len(during), on_time, max(during, default=0), overruns, periods,
                    st.max_tick_latency_ns / 1e6, rss0, peak, stop_s, attack_lines.lines[-1:]))
    print(f"  {name}: {attack_lines.lines[-3:]}; controller steps {len(during)}, "
          f"{100 * on_time:.1f} % at the next tick, worst {max(during, default=0)} ticks; overruns "
          f"{overruns} of {periods} periods; max tick lateness {st.max_tick_latency_ns / 1e6:.1f} ms "
          f"(whole run); RSS {rss0} -> peak {peak} kB; telemetry dropped {st.telemetry_dropped}, "
          f"restarts {st.telemetry_restarts}; SIGTERM -> exit in {stop_s * 1000:.0f} ms")
    h.check(len(during) >= 20, f"the controller kept stepping during the attack ({len(during)} steps)")
    # Connection handshakes share libzmq's one I/O thread with the controller's requests. At
    # normal priority, on two cores shared with the attacker, a request may then reach the loop
    # after the tick it was meant for (90-97 % at the next tick at load average 15, 81 % at 35):
    # for plain churn that is a figure, not a bound. With realtime.priority, as the rig's config
    # runs, the loop and the I/O thread (one below it) come first, the controller runs
    # real-time too, and the bound holds: that is churn-rt. RSS, watchdog and SIGTERM checks hold for every attack.
    if bounded:
        h.check(on_time >= 0.95, f"{100 * on_time:.1f} % of its steps answered at the next tick (bound 95 %)")
        h.check(max(during) <= 3, f"no step answered later than the 3rd tick (worst {max(during)})")
    h.check_watchdog(samples, WATCHDOG)
    h.check(growth <= RSS_BOUND_KB, f"RSS grew {growth} kB (bound {RSS_BOUND_KB} kB)")
    check_sigterm(d, stop_s, code)
    return attack_lines.lines


def lockstep_attack(name):
    """The attack against the lockstep twin: steps keep being answered, RSS, SIGTERM."""
    d = h.Daemon(h.SIM, ["log.stats_interval_s=0"])
    c = lli.Client(d.control, timeout_ms=5000, name="lockstep-agent")
    c.reset()
    rss0 = h.rss_kb(d.proc.pid)
    sampler = RssSampler(d.proc.pid)
    attacker, attack_lines = start_attack(name, d)
    worst, steps = 0.0, 0
    end = time.monotonic() + ATTACK_S - 0.5
    while time.monotonic() < end:
        t0 = time.monotonic()
        c.step(action_index=steps % 3)
        worst = max(worst, time.monotonic() - t0)
        steps += 1
        if steps % 200 == 0:
            c.reset()
    stop_s, code = sigterm_seconds(d)
    peak = sampler.stop()
    attacker.wait(30 * h.TIME_SCALE)
    c.close()
    RESULTS.append((name, "lockstep", steps, None, worst * 1000, None, None, None, rss0, peak, stop_s,
                    attack_lines.lines[-1:]))
    print(f"  {name} (lockstep): {steps} steps during the attack, slowest {worst * 1000:.1f} ms; "
          f"RSS {rss0} -> peak {peak} kB; SIGTERM -> exit in {stop_s * 1000:.0f} ms")
    h.check(steps >= 100, f"the lockstep client kept stepping ({steps} steps)")
    h.check(peak - rss0 <= RSS_BOUND_KB, f"RSS grew {peak - rss0} kB (bound {RSS_BOUND_KB} kB)")
    check_sigterm(d, stop_s, code)


def scenario_attack(name, lockstep=False, settings=(), label=None, bounded=True):
    def run():
        out = real_time_attack(name, settings, label, bounded)
        if name == "oversized":
            answered = [l for l in out if l.startswith("OVERSIZED_ANSWERED")]
            huge = [l for l in out if l.startswith("HUGE_ANSWERED")]
            h.check(answered and int(answered[0].split()[1]) >= 10,
                    f"64 KiB requests answered with ERROR_CODE_OVERSIZED ({answered})")
            h.check(huge == ["HUGE_ANSWERED 0"],
                    "a 2 MiB frame (over Info.max_message_bytes) closes its connection unanswered")
        if name == "sub-100k":
            pass
        if lockstep:
            lockstep_attack(name)
    return run


def fd_reuse():
    # Lockstep publishes telemetry after every request, so the old daemon processed the
    # subscription flood right in the middle of its batch of requests: the window in which the
    # holder's close and the newcomer's first requests arrive together.
    d = h.Daemon(h.SIM, ["lease.timeout_ms=30000", "log.stats_interval_s=0"])
    flooder, _ = start_attack("flood-deep", d, seconds=60)
    subscriber, _ = start_attack("sub-100k", d, seconds=60)
    try:
        with lli.Client(d.control, name="probe") as c:  # wait until the flood is on
            first = c.stats().requests
            deadline = time.monotonic() + 20 * h.TIME_SCALE
            while c.stats().requests - first < 5000:
                if time.monotonic() > deadline:
                    raise h.Failure("the flooding client never got going")
                time.sleep(0.05)
        import zmq
        from pendulum.v1 import lli_pb2
        ctx = zmq.Context.instance()

        def envelope(rid, fill):
            e = lli_pb2.Envelope(protocol_version=1, request_id=rid)
            fill(e)
            return e.SerializeToString()

        def reply(sock):
            if not sock.poll(5000):
                raise h.Failure("no reply within 5 s")
            r = lli_pb2.Envelope()
            r.ParseFromString(sock.recv())
            return r

        for round_ in range(12):
            a = ctx.socket(zmq.DEALER)
            a.setsockopt(zmq.LINGER, 0)
            a.connect(d.control)
            a.send(envelope(1, lambda e: e.reset.from_rest.SetInParent()))
            r = reply(a)
            if r.HasField("error"):
                raise h.Failure(f"round {round_}: the holder got {r.error.message}")
            # A 1 MB subscription: the old daemon spent 300-600 ms on it inside its loop, the
            # window in which the holder's close and the newcomer's requests arrive together.
            try:
                sub = zmtp_connect(d.telemetry, b"SUB")
                zmtp_send_big(sub, 1, 1 << 20, 1.0)
            except OSError:
                sub = None
            time.sleep(0.05)
            a.close()
            time.sleep(0.01)  # the close reaches the daemon first: the newcomer gets its descriptor
            # The newcomer at once (its descriptor is likely the holder's): Hello, then Reset,
            # pipelined. The holder's close may still be on its way when the newcomer asks:
            # BUSY is right for a moment. Bound: 40 periods (2 s); the lease timeout is 30 s.
            b = ctx.socket(zmq.DEALER)
            b.setsockopt(zmq.LINGER, 0)
            b.connect(d.control)
            b.send(envelope(1, lambda e: e.hello.__setattr__("client_name", f"newcomer-{round_}")))
            rid, busy, deadline = 2, 0, time.monotonic() + 2.0 * h.TIME_SCALE
            b.send(envelope(rid, lambda e: e.reset.from_rest.SetInParent()))
            reply(b)  # Info
            while True:
                r = reply(b)
                if not r.HasField("error"):
                    break
                if r.error.code != lli_pb2.ERROR_CODE_BUSY or time.monotonic() > deadline:
                    raise h.Failure(f"round {round_}: the newcomer was refused for 2 s "
                                    f"({r.error.message}): the closed holder kept the lease")
                busy += 1
                time.sleep(0.05)
                rid += 1
                b.send(envelope(rid, lambda e: e.reset.from_rest.SetInParent()))
            rid += 1
            b.send(envelope(rid, lambda e: e.release.SetInParent()))
            reply(b)
            b.close()
            if sub is not None:
                sub.close()
            print(f"  round {round_}: the newcomer got the lease after {busy} BUSY replies")
        h.check(True, "12 of 12 newcomers took the lease within 2 s of the holder's close (lease timeout 30 s)")
    finally:
        for p in (flooder, subscriber):
            p.kill()
            p.wait()
    h.check(d.stop() == 0, "the daemon stops cleanly")


def hello_log():
    d = h.Daemon(h.SIM, ["log.level=info", "log.stats_interval_s=0"])
    with lli.Client(d.control, name="") as c:
        for _ in range(1000):
            c.hello()
    with lli.Client(d.control, name="n" * 200) as c:
        for _ in range(1000):
            c.hello()
    time.sleep(0.2)
    lines = [l for l in d.log().splitlines() if " connected" in l]
    h.check(len(lines) == 2, f"2000 Hellos from 2 connections logged {len(lines)} 'connected' lines (bound 2)")
    h.check(d.stop() == 0, "the daemon stops cleanly")


def reset_theta():
    d = h.Daemon(h.SIM)
    with lli.Client(d.control, name="theta") as c:
        for theta in (1e300, -1e300, float("nan")):
            try:
                o = c.reset(state=(0.0, 0.0, theta, 0.0))
                raise h.Failure(f"theta = {theta} accepted, reported {o.state.theta}")
            except lli.LliError as e:
                h.check(e.code_name == "ERROR_CODE_INVALID_ARGUMENT" and "theta" in str(e),
                        f"theta = {theta}: {e.code_name} naming the field ({e})")
        o = c.reset(state=(0.0, 0.0, 3.0, 0.0))
        h.check(o.state.theta == 3.0, "a sane start is still accepted")
        info = c.hello()
        h.check(info.max_request_bytes > 0 and info.max_message_bytes > info.max_request_bytes and
                info.max_subscription_bytes > 0 and info.max_subscriptions > 0,
                f"Info states the limits (request {info.max_request_bytes} B, frame "
                f"{info.max_message_bytes} B, subscription {info.max_subscription_bytes} B, "
                f"{info.max_subscriptions} subscriptions)")
    h.check(d.stop() == 0, "the daemon stops cleanly")


SCENARIOS = {
    "sub-1mb": scenario_attack("sub-1mb"),
    "sub-100k": scenario_attack("sub-100k"),
    "sub-64mb": scenario_attack("sub-64mb", lockstep=True),
    "control-64mb": scenario_attack("control-64mb", lockstep=True),
    "oversized": scenario_attack("oversized"),
    "flood": scenario_attack("flood"),
    "churn": scenario_attack("churn", bounded=False),
    "churn-rt": scenario_attack("churn", settings=["realtime.priority=50"], label="churn-rt"),
    "fd-reuse": fd_reuse,
    "hello-log": hello_log,
    "reset-theta": reset_theta,
}


def print_table():
    print("\n| attack | daemon | controller steps | at next tick | worst (ticks / ms) | overruns | "
          "RSS before → peak (MB) | SIGTERM → exit |")
    print("|---|---|---|---|---|---|---|---|")
    for name, mode, steps, on_time, worst, overruns, periods, _, rss0, peak, stop_s, _ in RESULTS:
        if mode == "real time":
            print(f"| {name} | real time | {steps} | {100 * on_time:.1f} % | {worst} ticks | "
                  f"{overruns} / {periods} | {rss0 / 1024:.1f} → {peak / 1024:.1f} | {stop_s * 1000:.0f} ms |")
        else:
            print(f"| {name} | lockstep | {steps} | | slowest step {worst:.1f} ms | | "
                  f"{rss0 / 1024:.1f} → {peak / 1024:.1f} | {stop_s * 1000:.0f} ms |")


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "attack":
        attack_main(sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5]))
        sys.exit(0)
    names = sys.argv[1:]
    while len(names) >= 2 and names[0] == "--set":  # e.g. realtime.priority=50, as on the rig
        RT.append(names[1])
        names = names[2:]
    names = list(SCENARIOS) if names == ["all"] else names
    if not names or any(n not in SCENARIOS for n in names):
        sys.exit(f"usage: hostile.py [--set KEY=VALUE ...] {{all|{'|'.join(SCENARIOS)}}} ...")
    failed, skipped = [], []
    for n in names:
        print(f"hostile client: {n}")
        try:
            SCENARIOS[n]()
        except h.Failure as e:
            print(f"FAILED: {e}")
            failed.append(n)
        except SystemExit as e:
            if e.code != 77:
                raise
            skipped.append(n)
    if RESULTS:
        print_table()
    if failed:
        print("failed:", " ".join(failed))
        sys.exit(1)
    if skipped:
        print("skipped:", " ".join(skipped))
        if len(skipped) == len(names):
            sys.exit(77)
    print("passed")
