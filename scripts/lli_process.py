"""pendulum-lli as a child process, for scripts (soak.py) and the reliability tests: the daemon on
free loopback ports (its endpoints from its ready file), its memory, and a steady real-time
controller. Importable from scripts/ (a script's own folder is on its path; tests get scripts/ on
PYTHONPATH from ctest).

PENDULUM_LLI_BIN names the daemon (default: pendulum-lli on PATH), PENDULUM_SOURCE_ROOT the clone
whose config/ is used (default: the one this file is in).
"""
import os
import signal
import socket
import subprocess
import tempfile
import time

import pendulum_lli as lli

ROOT = os.environ.get("PENDULUM_SOURCE_ROOT", os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
LLI_BIN = os.environ.get("PENDULUM_LLI_BIN", "pendulum-lli")
SIM = os.path.join(ROOT, "config", "lli-sim.yaml")
# On a slow host (an emulator: the test suite of a cross build sets it) every wait is this many
# times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))
SIM_RT = os.path.join(ROOT, "config", "lli-sim-rt.yaml")


class DaemonError(RuntimeError):
    """pendulum-lli did not start."""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_kb(pid):
    """The resident memory of process `pid` (VmRSS), kB."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


class Daemon:
    """pendulum-lli as a child process; endpoints from its ready file."""

    def __init__(self, config, sets=(), control=None, telemetry=None, workdir=None):
        self.workdir = workdir or tempfile.mkdtemp(prefix="pendulum-lli-")
        self.ready = os.path.join(self.workdir, f"ready-{time.monotonic_ns()}")
        self.log_path = os.path.join(self.workdir, f"lli-{time.monotonic_ns()}.log")
        args = [LLI_BIN, "--config", config, "--ready-file", self.ready,
                "--control", control or "tcp://127.0.0.1:*",
                "--telemetry", telemetry or "tcp://127.0.0.1:*"]
        for s in sets:
            args += ["--set", s]
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(args, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 20 * TIME_SCALE
        while not os.path.exists(self.ready):
            if self.proc.poll() is not None:
                raise DaemonError(f"pendulum-lli exited during start-up ({self.proc.returncode}): {self.log()}")
            if time.monotonic() > deadline:
                raise DaemonError(f"pendulum-lli did not become ready within {20 * TIME_SCALE:g} s")
            time.sleep(0.01)
        fields = dict(line.split("=", 1) for line in open(self.ready).read().split())
        self.control, self.telemetry = fields["control_endpoint"], fields["telemetry_endpoint"]

    def log(self):
        self._log.flush()
        return open(self.log_path).read()

    def running(self):
        return self.proc.poll() is None

    def kill(self):
        self.proc.kill()
        self.proc.wait()

    def stop(self):
        """SIGTERM; the exit code (the daemon writes 0 V and deactivates on the way out)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                return -1
        return self.proc.returncode


def steady(endpoint):
    """A controller that resets, then steps once per tick with voltages that never repeat
    consecutively, printing each reply's sequence, latency (us) and send time (CLOCK_MONOTONIC ns),
    until the daemon refuses it (returns 3) or it is killed."""
    c = lli.Client(endpoint, timeout_ms=10000, name="steady-agent")
    c.hello()
    c.reset()
    k = 0
    try:
        while True:
            v = (3.0 + (k % 4)) * (1 if k % 2 == 0 else -1)
            t0 = time.monotonic_ns()
            o = c.step(voltage=v)
            print(o.sequence, (time.monotonic_ns() - t0) // 1000, t0, flush=True)
            k += 1
    except lli.LliError as e:
        print("ERROR", e.code_name, flush=True)
        return 3
