"""PendulumEnv: the swing-up task over pendulum-lli, with the Gymnasium API.

    from pendulum_lli import PendulumEnv
    with PendulumEnv("tcp://127.0.0.1:10010") as env:
        obs, info = env.reset(seed=1)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The task is the C++ agents' (sim::Environment over agents/env's RemotePlant), step for step: the
same observation (x, xdot, cos theta, sin theta, thetadot), reward, -400 track penalty, 800-step
truncation, reset modes and measurement noise, and the same random streams for the same seed
(tests/python/env_equality_test.py compares the two over the lockstep twin).

Against a real-time daemon (twin or rig) each step is answered at the daemon's next tick, so the
environment keeps the daemon's time: `info["t"]` counts ticks since the reset, `info["ticks_skipped"]`
the ticks that passed since the previous step without a command of ours (the agent was slower than
dt, or the daemon missed deadlines). Watchdog events, faults, the soft limit and a lost lease are
reported, never hidden:
  - info["watchdog_fired"]: the daemon zeroed the motor (our command came more than
    watchdog_ticks ticks late); counted in env.watchdog_events;
  - info["fault"]: the backend latched a fault (0 V); the episode is truncated and the next reset
    tries to clear it (FaultError if it cannot);
  - LeaseLostError from step(): the daemon took our lease (silence longer than its lease timeout,
    a reconnect, a restart); call reset();
  - LeaseBusyError from reset(): another client controls the pendulum.
"""
import math
import os

import numpy as np

from . import task as _task
from . import (Client, LliError, LeaseBusyError, LeaseLostError, FaultError, lli_pb2,
               _FROM_ENVIRONMENT)

try:  # optional: Gymnasium is not a Debian 12 package
    import gymnasium as _gymnasium
    from gymnasium import spaces
    _EnvBase = _gymnasium.Env
except ImportError:
    _gymnasium = None
    from . import spaces
    _EnvBase = object

ENV_ID = "pendulum/CartPendulum-v0"

_OBS_HIGH = np.array([np.inf, np.inf, 1.0, 1.0, np.inf])
_ZERO_STATE = (0.0, 0.0, 0.0, 0.0)


class PendulumEnv(_EnvBase):
    """The cart-pendulum swing-up task of the daemon at `endpoint`.

    action_type: "discrete" (Discrete(3): 0 = -U, 1 = 0 V, 2 = +U, the paper's actions) or
      "voltage" (Box(-max_voltage, max_voltage, (1,)): any voltage, clipped by the daemon).
    task: a TaskConfig, or its fields as keywords (episode_steps, x_max, x0,
      out_of_track_penalty, thetadot_limit, reset_mode, start_state,
      measurement_noise_sigma_theta), named as the YAML `task:` section.
    fused_multiply_add: how the C++ task rounds its noise arithmetic (see
      task.default_fused_multiply_add); only bit-for-bit comparisons with C++ care.
    """

    metadata = {"render_modes": []}

    def __init__(self, endpoint="tcp://127.0.0.1:10010", *, action_type="discrete", task=None,
                 timeout_ms=5000, name="PendulumEnv", fused_multiply_add=None,
                 curve=_FROM_ENVIRONMENT, render_mode=None, **task_settings):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: PendulumEnv draws nothing itself; "
                             "watch it with scripts/dashboard.py")
        self.render_mode = None
        if task is None:
            unknown = sorted(set(task_settings) - set(_task.TaskConfig.__dataclass_fields__))
            if unknown:
                raise TypeError(f"PendulumEnv: unknown task setting(s) {', '.join(unknown)}; "
                                f"known: {', '.join(_task.TaskConfig.__dataclass_fields__)}")
            task = _task.TaskConfig(**task_settings)
        elif task_settings:
            raise TypeError("PendulumEnv: pass either task=TaskConfig(...) or task keywords, not both")
        self.task = task.validate()
        if action_type not in ("discrete", "voltage"):
            raise ValueError(f"action_type {action_type!r}: expected 'discrete' or 'voltage'")
        self.action_type = action_type
        self._fused = fused_multiply_add
        self._client = None
        self._client = Client(endpoint, timeout_ms=timeout_ms, name=name, curve=curve)
        try:
            self.daemon = self._client.hello()
        except BaseException:  # no daemon there (TIMEOUT) or Ctrl-C: leave no socket behind
            self._client.close()
            self._client = None
            raise
        self.dt = self.daemon.dt
        self.amplitude = self.daemon.amplitude
        self.lockstep = self.daemon.mode == lli_pb2.MODE_LOCKSTEP
        if self.task.reset_mode != "experimental" and not self.daemon.arbitrary_reset:
            self.close()
            raise ValueError(f"reset_mode {self.task.reset_mode!r}: the daemon at {endpoint} "
                             f"({lli_pb2.BackendKind.Name(self.daemon.backend)}) resets only from rest; "
                             "use reset_mode='experimental'")
        if action_type == "discrete":
            self.action_space = spaces.Discrete(3)
        else:
            v = self.daemon.max_voltage
            self.action_space = spaces.Box(-v, v, shape=(1,), dtype=np.float64)
        self.observation_space = spaces.Box(-_OBS_HIGH, _OBS_HIGH, dtype=np.float64)
        self._random = None
        self._pending_noise_seed = None
        self._in_episode = False
        self._steps = 0
        self._return = 0.0
        self._start_sequence = self._last_sequence = 0
        self.watchdog_events = 0   # over the environment's life
        self.ticks_skipped = 0
        self.faults = 0

    # ---- Gymnasium API ----

    def reset(self, *, seed=None, options=None):
        """Starts an episode and returns (observation, info).

        seed: reseeds the task's random stream (reset draws, measurement noise) and, on this
          reset, the daemon twin's action noise, exactly as a C++ agent with that seed does.
        options: {"state": (x, xdot, theta, thetadot)} starts there (twin only), {"theta0": rad}
          starts at rest at that angle (the paper's evaluation protocol); otherwise the task's
          reset_mode decides.
        """
        if _gymnasium is not None:
            super().reset(seed=seed)
        if seed is not None or self._random is None:
            if seed is None:
                seed = int.from_bytes(os.urandom(8), "little")
            if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
                raise ValueError(f"seed {seed!r}: expected an integer >= 0")
            self._random = _task.TaskRandom(int(seed), self._fused)
            self._pending_noise_seed = (int(seed) ^ _task.PLANT_SEED_MIX) & 0xFFFFFFFFFFFFFFFF
        options = dict(options or {})
        start = None
        if "state" in options:
            start = tuple(float(v) for v in options.pop("state"))
        elif "theta0" in options:
            start = (0.0, 0.0, float(options.pop("theta0")), 0.0)
        if options:
            raise ValueError(f"reset options {sorted(options)}: expected 'state' or 'theta0'")
        if start is None:
            start = self._random.initial_state(self.task)
        if len(start) != 4 or not all(math.isfinite(v) for v in start):
            raise ValueError(f"start state {start}: expected 4 finite numbers (x, xdot, theta, thetadot)")
        if start != _ZERO_STATE and not self.daemon.arbitrary_reset:
            raise ValueError(f"start state {start}: this daemon resets only from rest")

        self._in_episode = False
        try:
            if start == _ZERO_STATE:  # the reset every backend accepts (as the C++ RemotePlant)
                reply = self._client.reset(noise_seed=self._pending_noise_seed)
            else:
                reply = self._client.reset(state=start, noise_seed=self._pending_noise_seed)
        except LeaseBusyError as e:
            raise LeaseBusyError(e.code, e.code_name,
                                 f"{e.detail}; another client controls the pendulum (you may still "
                                 "observe: scripts/dashboard.py)") from None
        self._pending_noise_seed = None
        self._steps = 0
        self._return = 0.0
        # The reset's observation and the first step's carry the same period number (the
        # period the episode starts in): step k is answered in period start + k - 1 if no tick
        # passed without a command of ours.
        self._start_sequence = reply.sequence
        self._last_sequence = reply.sequence - 1
        state = _state(reply)
        obs = self._random.observe(self.task, state, self.dt)
        self._in_episode = True
        return np.array(obs, dtype=np.float64), self._info(reply, state, 0)

    def step(self, action):
        """One control period: (observation, reward, terminated, truncated, info)."""
        if not self._in_episode:
            raise RuntimeError("PendulumEnv.step: no episode running (call reset() first; an episode "
                               "ends when terminated or truncated, or when a step was interrupted)")
        if self.action_type == "discrete":
            if not self.action_space.contains(action):
                raise ValueError(f"action {action!r}: expected 0 (-U), 1 (0 V) or 2 (+U)")
            command = {"action_index": int(action)}
        else:
            v = np.asarray(action, dtype=np.float64).reshape(-1)
            if v.size != 1 or not math.isfinite(v[0]):
                raise ValueError(f"action {action!r}: expected one finite voltage")
            command = {"voltage": float(v[0])}
        # Until the reply is in, the episode is in an unknown state: an exception or a
        # KeyboardInterrupt leaves it ended (reset next), never half-counted.
        self._in_episode = False
        try:
            reply = self._client.step(**command)
        except LeaseLostError as e:
            raise LeaseLostError(e.code, e.code_name,
                                 f"{e.detail}; the daemon ended our lease (no request for "
                                 f"{self.daemon.lease_timeout_ms} ms, a lost connection or a restart): "
                                 "call reset()") from None
        self._steps += 1
        state = _state(reply)
        reward, terminated, truncated = _task.evaluate(self.task, state, self._steps)
        obs = self._random.observe(self.task, state, self.dt)
        info = self._info(reply, state, self._steps)
        if reply.flags.fault_latched and not terminated:
            truncated = True  # the motor is off: what follows is not the agent's doing
        self._return += reward
        if terminated or truncated:
            info["episode"] = {"r": self._return, "l": self._steps, "t": info["t"]}
        else:
            self._in_episode = True
        return np.array(obs, dtype=np.float64), reward, terminated, truncated, info

    def close(self):
        """Ends the lease (motor to 0 V) and the connection. Safe to call twice."""
        client, self._client = self._client, None
        self._in_episode = False
        if client is None:
            return
        try:
            client.timeout_ms = min(client.timeout_ms, 500)
            client.release()
        except (LliError, OSError):
            pass  # the daemon is gone or the lease was already lost: the motor is off either way
        finally:
            client.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # ---- extras ----

    @property
    def client(self):
        """The protocol Client underneath (stats(), observe(), ...)."""
        return self._client

    @property
    def elapsed_steps(self):
        return self._steps

    @classmethod
    def from_config(cls, config_file, endpoint=None, **kwargs):
        """The `task:` (and `env.endpoint`) of an agent's YAML file (e.g. config/dqn-fast.yaml);
        keyword arguments override. Unknown task keys are refused, naming file and key."""
        import yaml
        with open(config_file) as f:
            doc = yaml.safe_load(f) or {}
        section = doc.get("task") or {}
        known = set(_task.TaskConfig.__dataclass_fields__)
        for key in section:
            if key not in known:
                raise ValueError(f"{config_file}: unknown key 'task.{key}' (known: {', '.join(sorted(known))})")
        settings = dict(section)
        if str(settings.get("thetadot_limit", "")).lower() in ("off", "none"):
            settings["thetadot_limit"] = math.inf
        if "start_state" in settings:
            settings["start_state"] = tuple(settings["start_state"])
        if endpoint is None:
            endpoint = (doc.get("env") or {}).get("endpoint", "tcp://127.0.0.1:10010")
            if endpoint == "local":
                raise ValueError(f"{config_file}: env.endpoint is 'local' (the in-process C++ twin); "
                                 "PendulumEnv needs a daemon: pass endpoint='tcp://...'")
        try:
            task = _task.TaskConfig(**settings).validate()
        except (TypeError, ValueError) as e:
            raise ValueError(f"{config_file}: section 'task': {e}") from None
        return cls(endpoint, task=task, **kwargs)

    def _info(self, reply, state, steps):
        f = reply.flags
        skipped = 0
        if steps:
            skipped = max(0, reply.sequence - self._last_sequence - 1)
            self._last_sequence = reply.sequence
        # Our previous command was applied for at most watchdog_ticks ticks; a longer gap means
        # the watchdog held 0 V in between, even if this tick's flags no longer say so.
        watchdog = f.watchdog_fired or (not self.lockstep and skipped >= max(1, self.daemon.watchdog_ticks))
        self.ticks_skipped += skipped
        self.watchdog_events += int(watchdog)
        self.faults += int(f.fault_latched)
        return {
            "state": state,                          # (x, xdot, theta, thetadot) as the daemon has it
            "applied_voltage": reply.applied_voltage,
            "sequence": reply.sequence,
            "t": (reply.sequence - self._start_sequence + 1) * self.dt if steps else 0.0,  # daemon time
            "ticks_skipped": skipped,
            "watchdog_fired": watchdog,
            "fault": f.fault_latched,
            "limit_reached": f.limit_reached,
            "clipped_command": f.clipped_command,
        }


def _state(observation):
    s = observation.state
    return (s.x, s.xdot, s.theta, s.thetadot)


if _gymnasium is not None and ENV_ID not in _gymnasium.registry:
    _gymnasium.register(id=ENV_ID, entry_point="pendulum_lli.env:PendulumEnv")
