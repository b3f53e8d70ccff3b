#!/usr/bin/python3
"""A pendule_pi-style client, written like the authors' simple_client.py (SUB conflated on the
state port, PUB of ASCII PWM integers on the command port), against pendulum-lli running the
simulated rig in real time with rig.legacy enabled. The legacy client is one more controller: it
drives only while nobody else holds the lease. Usage: legacy_client.py PENDULUM_LLI CONFIG
(PYTHONPATH: the generated pendulum/v1 modules and proto/python, for the protocol client)"""
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

import zmq

import pendulum_lli

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    lli, config = sys.argv[1], sys.argv[2]
    state_port, command_port = free_port(), free_port()
    tmp = tempfile.mkdtemp()
    ready = os.path.join(tmp, "ready")
    daemon = subprocess.Popen([
        lli, "--config", config, "--mode", "real_time",
        "--set", "rig.legacy.enabled=true",
        "--set", f"rig.legacy.state_port={state_port}",
        "--set", f"rig.legacy.command_port={command_port}",
        # A well-damped pendulum: the start-up homing (which now runs in real time, in the
        # daemon's ticks) waits only seconds for it to hang still.
        "--set", "rig.simulated.model.k_nu=0.7",
        "--set", "rig.homing.hold_s=0.5",
        "--set", "lease.timeout_ms=1000",
        "--control", "tcp://127.0.0.1:*", "--telemetry", "tcp://127.0.0.1:*",
        "--ready-file", ready, "--log-level", "warn"])
    failures = []
    try:
        deadline = time.monotonic() + 15 * TIME_SCALE
        while not os.path.exists(ready):
            assert daemon.poll() is None, "pendulum-lli exited early"
            assert time.monotonic() < deadline, "pendulum-lli did not become ready"
            time.sleep(0.05)
        with open(ready) as f:
            control = next(l.split("=", 1)[1].strip() for l in f if l.startswith("control_endpoint="))
        # The daemon answers at once while it homes; wait for the homing to end.
        with pendulum_lli.Client(control, timeout_ms=2000, name="legacy-test-observer") as c:
            deadline = time.monotonic() + 60 * TIME_SCALE
            while c.observe().flags.resetting:
                assert time.monotonic() < deadline, "homing did not end within 60 s"
                time.sleep(0.1)
        ctx = zmq.Context()
        pub = ctx.socket(zmq.PUB)
        pub.connect(f"tcp://localhost:{command_port}")
        sub = ctx.socket(zmq.SUB)
        sub.set(zmq.CONFLATE, 1)
        sub.connect(f"tcp://localhost:{state_port}")
        sub.subscribe("")

        def state(timeout=2.0 * TIME_SCALE):
            if not sub.poll(int(timeout * 1000)):
                raise AssertionError("no state on the legacy port")
            t, x, theta, xdot, thetadot = map(float, sub.recv_string().split())
            return t, x, theta, xdot, thetadot

        def drive(pwm, seconds, holder=None):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                pub.send_string(str(pwm))
                if holder is not None:
                    holder.observe()  # a request: the holder keeps its lease (lease.timeout_ms 1000)
                time.sleep(0.02)
            return state()

        t0, x0, theta0, _, _ = state(5.0)
        if abs(x0) > 0.02 or abs(theta0) > 0.05:
            failures.append(f"not homed at rest: x={x0} theta={theta0}")
        _, x1, _, _, _ = drive(100, 1.0)
        if not x1 > x0 + 0.03:
            failures.append(f"PWM +100 did not move the cart right: {x0} -> {x1}")
        pub.send_string("hello")  # the original crashed on this
        _, x2, _, _, _ = drive(-100, 1.0)
        if not x2 < x1 - 0.03:
            failures.append(f"PWM -100 did not move the cart left: {x1} -> {x2}")
        if daemon.poll() is not None:
            failures.append("pendulum-lli died on a malformed command")
        time.sleep(0.5)  # silent client: the daemon's watchdog zeroes it after 2 ticks
        _, x3, _, xdot3, _ = state()
        if abs(xdot3) > 0.02:
            failures.append(f"the cart still moves {xdot3} m/s after the client went silent")
        # While a protocol client holds the lease, legacy commands do not drive the motor.
        time.sleep(1.5)  # the silent legacy client's lease times out (lease.timeout_ms 1000)
        with pendulum_lli.Client(control, timeout_ms=30000, name="legacy-test-controller") as c:
            c.reset()
            _, x5, _, _, _ = state()
            _, x6, _, xdot6, _ = drive(100, 1.0, holder=c)
            if abs(x6 - x5) > 0.01 or abs(xdot6) > 0.02:
                failures.append(f"a legacy command moved the cart while another client held the lease: {x5} -> {x6}")
            c.release()
        sub.close(0)
        pub.close(0)
        ctx.term()
    finally:
        daemon.send_signal(signal.SIGTERM)
        rc = daemon.wait(timeout=10 * TIME_SCALE)
    if rc != 0:
        failures.append(f"pendulum-lli exit status {rc} after SIGTERM")
    for f in failures:
        print("FAILED:", f)
    print(f"{1 - bool(failures)} passed, {int(bool(failures))} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
