#!/usr/bin/python3
"""pendulum-sysid record: the telemetry of another controller, to a recording.

A lockstep twin; `pendulum-sysid record` subscribes while `pendulum-sysid run` drives cart steps at
two amplitudes. Every row the experiment recorded (its replies) must be in the telemetry recording
with the same state and applied voltage, in order, without gaps, and each reset must start a new
segment there. Then the telemetry recording alone is fitted (the cart's parameters).

usage: test_record.py PENDULUM_LLI PENDULUM_SYSID SOURCE_ROOT
"""
import csv
import os
import signal
import subprocess
import sys
import tempfile
import time

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def main():
    lli, sysid, root = sys.argv[1:4]
    with tempfile.TemporaryDirectory(prefix="pendulum-sysid-record-") as d:
        ready = os.path.join(d, "ready")
        daemon = subprocess.Popen([lli, "--config", os.path.join(root, "config", "lli-sim.yaml"), "--control",
                                   "tcp://127.0.0.1:*", "--telemetry", "tcp://127.0.0.1:*", "--ready-file", ready,
                                   "--log-level", "warn"])
        try:
            deadline = time.monotonic() + 30 * TIME_SCALE
            while not os.path.exists(ready):
                assert daemon.poll() is None, "pendulum-lli exited during start-up"
                assert time.monotonic() < deadline, "pendulum-lli not ready within 30 s"
                time.sleep(0.01)
            control = dict(l.strip().split("=", 1) for l in open(ready) if "=" in l)["control_endpoint"]
            telemetry = os.path.join(d, "telemetry.csv")
            recorder = subprocess.Popen([sysid, "record", "--endpoint", control, "--out", telemetry])
            time.sleep(1.0)  # the subscription reaches the publisher
            subprocess.run([sysid, "run", "--endpoint", control, "--out", d, "--experiments", "cart_steps",
                            "--voltages", "6,12"], check=True, stderr=subprocess.DEVNULL)
            time.sleep(0.5)
            recorder.send_signal(signal.SIGINT)  # Ctrl-C ends a recording cleanly
            assert recorder.wait(timeout=20 * TIME_SCALE) == 0, "pendulum-sysid record failed"
        finally:
            daemon.send_signal(signal.SIGTERM)
            daemon.wait(timeout=20 * TIME_SCALE)
        experiment, recorded = rows(os.path.join(d, "cart_steps.csv")), rows(telemetry)
        assert len(experiment) > 100, f"only {len(experiment)} rows in the experiment"
        key = lambda r: (r["sequence"], r["x"], r["theta"], r["applied_voltage"])
        pos = {}
        for i, r in enumerate(recorded):
            pos.setdefault(key(r), i)
        # A SUB socket joins late (its subscription reaches the publisher asynchronously, and in
        # lockstep nothing is published before the experiment's first step), so on a loaded
        # machine the first few rows may precede the recording. From the first row recorded on,
        # every row must be there.
        first = next((i for i, r in enumerate(experiment) if key(r) in pos), None)
        assert first is not None, "no experiment row is in the telemetry"
        assert first <= 10, f"the recording joined {first} rows into the experiment"
        missing = [r for r in experiment[first:] if key(r) not in pos]
        assert not missing, f"{len(missing)} of {len(experiment)} experiment rows are not in the telemetry, first {missing[0]}"
        experiment = experiment[first:]
        order = [pos[key(r)] for r in experiment]
        assert order == sorted(order), "the telemetry recording is not in the experiment's order"
        assert all(r["gap"] == "0" for r in recorded), "gaps in a lockstep telemetry recording"
        segments = {r["segment"] for r in recorded}
        assert len(segments) == 2, f"2 resets should give 2 segments, got {sorted(segments)}"
        fit = subprocess.run([sysid, "fit", telemetry, "--parameters", "inv_tau,kU_over_tau,f_c,f_d"],
                             check=True, capture_output=True, text=True).stdout
        for name in ("inv_tau", "kU_over_tau", "f_c", "f_d"):
            line = next(l for l in fit.splitlines() if l.startswith(name + " "))
            error = float(line.split()[-1].rstrip("%"))
            assert abs(error) < 0.1, f"{name} off by {error} % from the telemetry recording:\n{fit}"
        print(f"{len(experiment)} experiment rows, all in the {len(recorded)}-row telemetry recording; fit:\n{fit}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
