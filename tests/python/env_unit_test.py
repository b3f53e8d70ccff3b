#!/usr/bin/python3
"""ctest: PendulumEnv's API and its reports against real daemons (lockstep and real-time twins):
spaces, task settings, truncation, reset options, voltage actions, a busy and a lost lease, the
watchdog in real time, Ctrl-C landing anywhere in a wait, the generated module found without
PYTHONPATH (and generated with protoc when there is no build), the gymnasium registration.

usage: env_unit_test.py DAEMON SOURCE_ROOT
"""
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from daemon import Daemon  # noqa: E402

import numpy as np  # noqa: E402
import pendulum_lli as lli  # noqa: E402
from pendulum_lli import spaces, task  # noqa: E402

DAEMON, SOURCE = sys.argv[1], sys.argv[2]
CONFIG = os.path.join(SOURCE, "config")


def raises(exc, fn, *args, match=None, **kwargs):
    try:
        fn(*args, **kwargs)
    except exc as e:
        if match is not None and match not in str(e):
            raise AssertionError(f"{exc.__name__} without {match!r}: {e}") from None
        return e
    raise AssertionError(f"{fn.__name__} did not raise {exc.__name__}")


def test_pure():
    g = task.MT19937_64()  # the C++ standard's check: the 10000th output of the default seed
    for _ in range(9999):
        g()
    assert g() == 9981545732273789042
    assert task.fma(1 + 2 ** -30, 1 - 2 ** -30, -1.0) == -2.0 ** -60
    assert (1 + 2 ** -30) * (1 - 2 ** -30) - 1.0 == 0.0  # what two roundings give
    d = spaces.Discrete(3, seed=1)
    assert all(d.contains(d.sample()) for _ in range(100)) and d.n == 3 and d.shape == ()
    assert not d.contains(3) and not d.contains(1.0) and not d.contains(True) and 2 in d
    b = spaces.Box(-np.ones(5), np.ones(5), dtype=np.float64, seed=1)
    assert b.shape == (5,) and b.contains(b.sample()) and not b.contains(np.full(5, 2.0))
    assert not b.contains(np.zeros(4)) and not b.contains(np.full(5, np.nan))
    raises(ValueError, task.TaskConfig(reset_mode="sideways").validate, match="reset_mode")
    raises(ValueError, task.TaskConfig(x_max=-1).validate, match="x_max")
    raises(ValueError, task.TaskConfig(measurement_noise_sigma_theta=math.nan).validate,
           match="measurement_noise_sigma_theta")
    r, term, trunc = task.evaluate(task.TaskConfig(), (0.5, 0.0, math.pi, 0.0), 3)
    assert term and not trunc and abs(r - (1.0 - (0.36 / task.TaskConfig.x0) ** 2 - 400.0)) < 1e-12
    print("pure parts: mt19937_64, fma, spaces, task settings")


def test_lockstep():
    e = raises(lli.LliError, lli.PendulumEnv, "tcp://127.0.0.1:1", timeout_ms=200, match="is the daemon running?")
    assert e.code_name == "TIMEOUT"
    with Daemon(DAEMON, os.path.join(CONFIG, "lli-sim.yaml")) as d:
        raises(TypeError, lli.PendulumEnv, d.control, episode_step=5, match="episode_step")
        with lli.PendulumEnv(d.control, episode_steps=20) as env:
            assert env.action_space.n == 3 and env.observation_space.shape == (5,)
            obs, info = env.reset(seed=7)
            assert obs.shape == (5,) and obs.dtype == np.float64 and env.observation_space.contains(obs)
            assert info["t"] == 0.0 and not info["fault"]
            for k in range(1, 21):
                obs, r, term, trunc, info = env.step(1)
                assert not term and trunc == (k == 20), (k, term, trunc)
                assert abs(info["t"] - k * env.dt) < 1e-12
            assert info["episode"]["l"] == 20
            raises(RuntimeError, env.step, 1, match="reset()")
            obs, _ = env.reset(options={"theta0": 0.3})
            assert obs[2] == math.cos(0.3) and obs[3] == math.sin(0.3)
            raises(ValueError, env.step, 3, match="expected 0")
            raises(ValueError, env.reset, options={"thetaO": 1}, match="options")
            # Another controller is refused while we hold the lease, and gets it after close().
            other = lli.PendulumEnv(d.control, name="other")
            e = raises(lli.LeaseBusyError, other.reset, match="another client")
            assert e.code_name == "ERROR_CODE_BUSY"
        other.reset()
        other.close()
        with lli.PendulumEnv(d.control, action_type="voltage") as env:
            assert env.action_space.shape == (1,) and env.action_space.high[0] == env.daemon.max_voltage
            env.reset(seed=1)
            _, _, _, _, info = env.step(np.array([3.0]))
            assert info["applied_voltage"] == 3.0 and not info["clipped_command"]
            _, _, _, _, info = env.step([1e6])
            assert info["applied_voltage"] == env.daemon.max_voltage and info["clipped_command"]
            raises(ValueError, env.step, [math.nan], match="finite")
        print("lockstep: spaces, truncation, theta0, errors, busy lease, voltage actions")
        test_interrupts(d)
    with Daemon(DAEMON, os.path.join(CONFIG, "lli-sim.yaml"), "lease.timeout_ms=200") as d:
        with lli.PendulumEnv(d.control) as env:
            env.reset(seed=1)
            env.step(2)
            time.sleep(0.6)
            raises(lli.LeaseLostError, env.step, 2, match="call reset()")
            raises(RuntimeError, env.step, 2, match="reset()")
            env.reset()
            env.step(2)
        print("lease loss: LeaseLostError, then reset() recovers")


def test_interrupts(d):
    """SIGINT at random moments of reset/step: KeyboardInterrupt each time, and afterwards the
    environment and its connection are consistent (no late reply taken for a new one)."""
    stop = threading.Event()
    armed = threading.Event()  # set inside the loop's try: no shot lands in t.start() or before
    pid = os.getpid()

    def shooter():
        armed.wait()
        rng = random.Random(3)
        while not stop.is_set():
            time.sleep(rng.uniform(0.0005, 0.02))
            os.kill(pid, signal.SIGINT)

    interrupts, steps = 0, 0
    with lli.PendulumEnv(d.control, reset_mode="random") as env:
        t = threading.Thread(target=shooter, daemon=True)
        t.start()
        try:
            deadline = time.monotonic() + 6
            while time.monotonic() < deadline:
                try:
                    armed.set()
                    obs, info = env.reset(seed=steps)
                    start = info["sequence"]
                    for k in range(1, 60):
                        obs, r, term, trunc, info = env.step(k % 3)
                        steps += 1
                        # The reply belongs to this request: k periods into the episode.
                        assert info["sequence"] == start + k - 1, (info["sequence"], start, k)
                        assert env.elapsed_steps == k
                        if term or trunc:
                            break
                except KeyboardInterrupt:
                    interrupts += 1
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # the last shots may still be in flight
            stop.set()
            armed.set()
            t.join()
            time.sleep(0.05)
            signal.signal(signal.SIGINT, signal.default_int_handler)
        obs, info = env.reset(seed=1)
        assert env.step(1)[4]["sequence"] == info["sequence"]
        assert env.step(1)[4]["sequence"] == info["sequence"] + 1
    assert interrupts >= 20, f"only {interrupts} interrupts landed"
    print(f"Ctrl-C: {interrupts} KeyboardInterrupts at random points of {steps} steps, state consistent")


def test_real_time():
    with Daemon(DAEMON, os.path.join(CONFIG, "lli-sim-rt.yaml")) as d:
        with lli.PendulumEnv(d.control) as env:
            assert not env.lockstep
            obs, info = env.reset(seed=1)
            start = info["sequence"]
            before = env.client.stats().watchdog_fired
            for _ in range(5):
                obs, r, term, trunc, info = env.step(2)
            assert not info["watchdog_fired"]
            time.sleep(0.4)  # 8 ticks: the watchdog (2 ticks) takes the motor to 0 V
            obs, r, term, trunc, info = env.step(1)
            assert info["ticks_skipped"] >= 5 and info["watchdog_fired"], info
            assert env.watchdog_events == 1
            assert abs(info["t"] - (info["sequence"] - start + 1) * env.dt) < 1e-9  # daemon ticks, not wall time
            after = env.client.stats().watchdog_fired
            assert after > before, (before, after)  # the daemon agrees
        print("real time: watchdog reported in info and counted by the daemon")


def test_module_found():
    """No PYTHONPATH beyond proto/python: the package finds the build; with no build and no
    PENDULUM_BUILD_DIR it generates the module with protoc into the cache."""
    py = os.path.join(SOURCE, "proto", "python")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = py
    out = subprocess.run([sys.executable, "-c", "import pendulum_lli as l; print(l.lli_pb2.__file__)"],
                         env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert out.endswith(os.path.join("python", "pendulum", "v1", "lli_pb2.py")), out
    with tempfile.TemporaryDirectory() as tmp:
        # A clone with no build folder: proto/ only.
        shutil.copytree(os.path.join(py, "pendulum_lli"), os.path.join(tmp, "proto", "python", "pendulum_lli"),
                        ignore=shutil.ignore_patterns("__pycache__"))
        os.makedirs(os.path.join(tmp, "proto", "pendulum", "v1"))
        shutil.copy(os.path.join(SOURCE, "proto", "pendulum", "v1", "lli.proto"),
                    os.path.join(tmp, "proto", "pendulum", "v1"))
        env2 = {k: v for k, v in env.items() if k != "PENDULUM_BUILD_DIR"}
        env2.update(PYTHONPATH=os.path.join(tmp, "proto", "python"), XDG_CACHE_HOME=os.path.join(tmp, "cache"))
        for _ in range(2):  # generated once, then found in the cache
            out = subprocess.run([sys.executable, "-c", "import pendulum_lli as l; print(l.lli_pb2.__file__)"],
                                 env=env2, capture_output=True, text=True)
            assert out.returncode == 0, out.stderr
            assert out.stdout.strip().startswith(os.path.join(tmp, "cache", "pendulum-lli")), out.stdout
        env2["PATH"] = tmp  # no protoc either: a clear error
        out = subprocess.run([sys.executable, "-c", "import pendulum_lli"], env=dict(env2, XDG_CACHE_HOME=tmp),
                             capture_output=True, text=True)
        assert out.returncode != 0 and "protobuf-compiler" in out.stderr, out.stderr
    print("generated module: found in the build; without one generated by protoc once; else a clear error")


def test_gymnasium_registration():
    """With a gymnasium importable (here a stand-in package), its spaces are used and the id is
    registered."""
    with tempfile.TemporaryDirectory() as tmp:
        g = os.path.join(tmp, "gymnasium")
        os.makedirs(g)
        with open(os.path.join(g, "__init__.py"), "w") as f:
            f.write("registry = {}\nclass Env:\n    def reset(self, *, seed=None, options=None):\n"
                    "        self.seeded = seed\n"
                    "def register(id, entry_point, **kw):\n    registry[id] = entry_point\n"
                    "from . import spaces\n")
        with open(os.path.join(g, "spaces.py"), "w") as f:
            f.write("from pendulum_lli.spaces import Discrete as _D, Box as _B\n"
                    "class Discrete(_D):\n    pass\nclass Box(_B):\n    pass\n")
        env = dict(os.environ, PYTHONPATH=tmp + os.pathsep + os.environ.get("PYTHONPATH", ""))
        code = ("import gymnasium, pendulum_lli as l\n"
                "assert gymnasium.registry[l.ENV_ID] == 'pendulum_lli.env:PendulumEnv', gymnasium.registry\n"
                "assert issubclass(l.PendulumEnv, gymnasium.Env)\n"
                "import pendulum_lli.env as e\nassert e.spaces is gymnasium.spaces\nprint('ok')\n")
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
        assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
    print(f"gymnasium present: {lli.ENV_ID} registered, its spaces used")


if __name__ == "__main__":
    test_pure()
    test_lockstep()
    test_real_time()
    test_module_found()
    test_gymnasium_registration()
    print("PendulumEnv unit tests passed")
