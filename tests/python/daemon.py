"""Starting and stopping a real pendulum-lli for the Python tests (free ports, ready file)."""
import os
import signal
import subprocess
import tempfile
import time

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))


class Daemon:
    """pendulum-lli on free loopback ports; `control` and `telemetry` are its endpoints."""

    def __init__(self, binary, config, *sets, log_level="warn", stderr=None):
        self._dir = tempfile.mkdtemp(prefix="pendulum-lli-")
        ready = os.path.join(self._dir, "ready")
        args = [binary, "--config", config, "--control", "tcp://127.0.0.1:*",
                "--telemetry", "tcp://127.0.0.1:*", "--ready-file", ready, "--log-level", log_level]
        for s in sets:
            args += ["--set", s]
        self.process = subprocess.Popen(args, stderr=stderr)
        deadline = time.monotonic() + 30 * TIME_SCALE
        while not os.path.exists(ready):
            if self.process.poll() is not None:
                raise RuntimeError(f"pendulum-lli exited with {self.process.returncode} during start-up")
            if time.monotonic() > deadline:
                self.stop()
                raise RuntimeError(f"pendulum-lli did not become ready within {30 * TIME_SCALE:g} s")
            time.sleep(0.01)
        endpoints = dict(line.strip().split("=", 1) for line in open(ready) if "=" in line)
        self.control = endpoints["control_endpoint"]
        self.telemetry = endpoints["telemetry_endpoint"]

    def stop(self):
        """SIGTERM; returns the exit code (0 expected)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
        try:
            return self.process.wait(timeout=20 * TIME_SCALE)
        except subprocess.TimeoutExpired:
            self.process.kill()
            return self.process.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
