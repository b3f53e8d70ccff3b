#!/usr/bin/python3
"""ctest: start the real pendulum-lli, run the Python example against it, check the Python
client's error handling (busy lease, garbage), stop the daemon with SIGTERM and expect exit 0.

usage: run_python_example.py DAEMON CONFIG EXAMPLE WORKDIR   (PYTHONPATH must reach the modules)
"""
import os
import re
import signal
import subprocess
import sys
import time

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

daemon_bin, config, example, workdir = sys.argv[1:5]
os.makedirs(workdir, exist_ok=True)
ready = os.path.join(workdir, f"ready-{os.getpid()}")
if os.path.exists(ready):
    os.remove(ready)
daemon = subprocess.Popen([daemon_bin, "--config", config, "--control", "tcp://127.0.0.1:*",
                           "--telemetry", "tcp://127.0.0.1:*", "--ready-file", ready,
                           "--log-level", "warn"])
try:
    deadline = time.monotonic() + 20 * TIME_SCALE
    while not os.path.exists(ready):
        assert daemon.poll() is None, "pendulum-lli exited during start-up"
        assert time.monotonic() < deadline, "pendulum-lli did not become ready"
        time.sleep(0.01)
    endpoints = dict(line.strip().split("=", 1) for line in open(ready) if "=" in line)
    control = endpoints["control_endpoint"]

    out = subprocess.run([sys.executable, example, "--endpoint", control], capture_output=True,
                         text=True, timeout=120 * TIME_SCALE)
    print(out.stdout, out.stderr)
    assert out.returncode == 0, f"example exited with {out.returncode}"
    m = re.search(r"normalised return: (-?[0-9.]+)", out.stdout)
    assert m, "the example printed no return"
    ret = float(m.group(1))
    steps = int(re.search(r"steps: (\d+)", out.stdout).group(1))
    assert -0.5 - 1e-9 <= ret <= 1.0, ret
    assert steps == 800, f"the bang-bang episode ended early after {steps} steps"

    import pendulum_lli as lli
    a, b = lli.Client(control, name="a"), lli.Client(control, name="b")
    obs = a.reset(state=(0.0, 0.0, 0.5, 0.0))
    assert obs.state.theta == 0.5
    try:
        b.reset()
        raise AssertionError("second client got the lease")
    except lli.LliError as e:
        assert e.code_name == "ERROR_CODE_BUSY", e
    assert b.observe().state.theta == 0.5
    for garbage in (b"\xff" * 10, b"", lli.lli_pb2.Envelope(protocol_version=9).SerializeToString()):
        reply = lli.lli_pb2.Envelope()
        reply.ParseFromString(b.request_raw(garbage))
        assert reply.HasField("error"), garbage
    assert a.step(action_index=2).applied_voltage == 12.0
    a.release()
    b.reset()
    a.close()
    b.close()
    print("python client checks passed")
finally:
    if daemon.poll() is None:
        daemon.send_signal(signal.SIGTERM)
    code = daemon.wait(timeout=20 * TIME_SCALE)
assert code == 0, f"pendulum-lli exited with {code} after SIGTERM"
