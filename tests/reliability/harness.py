"""Shared pieces of the fault-injection tests: the real pendulum-lli on free loopback ports
(scripts/lli_process.py, also used by scripts/soak.py), a telemetry recorder, and the safety rules
checked on recorded telemetry.

Every bound is stated in control periods (telemetry sequence numbers), never in wall time, so a
loaded machine makes a test slower but not flaky; each test also has a wall-clock deadline so a
hang fails instead of blocking CI.
"""
import os
import subprocess
import sys
import threading
import time

import pendulum_lli as lli
# TIME_SCALE: under an emulator (cross build, tests/emulation.cmake) wall-clock waits are this
# many times longer.
from lli_process import ROOT, SIM, SIM_RT, TIME_SCALE, Daemon, free_port, rss_kb, steady  # noqa: F401 (for the tests)
EMULATED = os.environ.get("PENDULUM_EMULATED", "")


def skip_if_emulated(reason):
    """A test whose premise is real-time behaviour that emulation cannot hold: skipped (exit 77)."""
    if EMULATED:
        print(f"SKIPPED: under emulation ({EMULATED}): {reason}", flush=True)
        sys.exit(77)


class Failure(AssertionError):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)
    print(f"  ok: {message}")


class Recorder(threading.Thread):
    """Records every telemetry Observation: (sequence, applied_voltage, lease_held, watchdog,
    timestamp_ns), the timestamp on CLOCK_MONOTONIC like Python's time.monotonic_ns()."""

    def __init__(self, endpoint):
        super().__init__(daemon=True)
        self.observer = lli.Observer(endpoint)
        self.samples = []
        self._halt = threading.Event()
        self.start()

    def run(self):
        while not self._halt.is_set():
            o = self.observer.next(100)
            if o is not None:
                self.samples.append((o.sequence, o.applied_voltage, o.flags.lease_held,
                                     o.flags.watchdog_fired, o.timestamp_ns))

    def wait_for(self, predicate, timeout_s, what):
        timeout_s *= TIME_SCALE
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if any(predicate(s) for s in list(self.samples)):
                return
            time.sleep(0.02)
        raise Failure(f"telemetry never showed {what} within {timeout_s} s")

    def stop(self):
        self._halt.set()
        self.join(5)
        self.observer.close()
        return sorted(self.samples)


def watchdog_runs(samples):
    """Maximal runs of one constant non-zero voltage in consecutive periods, as
    (first_seq, last_seq, volts). The agents here never send the same voltage twice in a row, so a
    run is one command. A gap in the sequence (a lost sample or an overrun) splits a run: that can
    only make runs look shorter, never longer, so the check below cannot fail spuriously."""
    runs = []
    for seq, v, *_ in samples:
        if v != 0.0 and runs and runs[-1][2] == v and runs[-1][1] == seq - 1:
            runs[-1][1] = seq
        elif v != 0.0:
            runs.append([seq, seq, v])
    return [tuple(r) for r in runs]


def check_watchdog(samples, watchdog_ticks):
    """The watchdog rule: a command is applied at most watchdog_ticks periods from the first tick
    that applies it. Lost telemetry samples can only make a run look shorter at its start, so the
    check cannot fail spuriously."""
    runs = watchdog_runs(samples)
    worst = max((b - a + 1 for a, b, _ in runs), default=0)
    check(runs, f"{len(runs)} commands seen applied in telemetry")
    check(worst <= watchdog_ticks,
          f"no command applied longer than watchdog.ticks = {watchdog_ticks} periods (longest {worst})")
    return runs


def python_env():
    return dict(os.environ)


def run_agent(endpoint, mode, *args, fifo_priority=0):
    """This test's own agent process (agent_main below), line-buffered stdout; with
    fifo_priority, under SCHED_FIFO at that priority (chrt), as a real-time controller runs."""
    prefix = ["chrt", "-f", str(fifo_priority)] if fifo_priority else []
    return subprocess.Popen(prefix + [sys.executable, os.path.abspath(__file__), mode, endpoint, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
                            env=python_env())


class Lines(threading.Thread):
    """Collects a child's stdout lines without blocking the test."""

    def __init__(self, proc):
        super().__init__(daemon=True)
        self.proc, self.lines = proc, []
        self.start()

    def run(self):
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_count(self, n, timeout_s):
        timeout_s *= TIME_SCALE
        deadline = time.monotonic() + timeout_s
        while len(self.lines) < n:
            if time.monotonic() > deadline:
                raise Failure(f"agent printed {len(self.lines)} of {n} lines in {timeout_s} s: {self.lines[-5:]}")
            if self.proc.poll() is not None and len(self.lines) < n:
                time.sleep(0.1)
                if len(self.lines) < n:
                    raise Failure(f"agent exited early: {self.lines[-5:]}")
            time.sleep(0.01)


def agent_main(argv):
    """Agents run as separate processes so that they can be killed and frozen.
      steady ENDPOINT         lli_process.steady: reset, then one step per tick with voltages
                              that never repeat consecutively; prints each reply's sequence,
                              latency (us) and send time (CLOCK_MONOTONIC ns)
      flood ENDPOINT SECONDS  as many Observe/Stats/garbage requests as it can, 64 in flight
    """
    mode, endpoint = argv[0], argv[1]
    if mode == "steady":
        return steady(endpoint)
    if mode == "flood":
        import zmq
        from pendulum.v1 import lli_pb2
        seconds = float(argv[2])
        s = zmq.Context.instance().socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.connect(endpoint)
        sent = received = 0
        in_flight, rid = 0, 1
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            while in_flight < 64:
                e = lli_pb2.Envelope(protocol_version=1, request_id=rid)
                kind = rid % 3
                if kind == 0:
                    e.observe.SetInParent()
                elif kind == 1:
                    e.stats_request.SetInParent()
                payload = e.SerializeToString() if kind != 2 else b"\x0a\xff garbage"
                s.send(payload)
                rid += 1
                sent += 1
                in_flight += 1
            if s.poll(100):
                while True:
                    try:
                        s.recv(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    received += 1
                    in_flight -= 1
        print("FLOOD", sent, received, flush=True)
        return 0
    raise SystemExit(f"unknown agent mode {mode}")


if __name__ == "__main__":
    sys.exit(agent_main(sys.argv[1:]))
