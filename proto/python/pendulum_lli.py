"""Python client of pendulum-lli: the pendulum.v1 protocol over ZeroMQ (see proto/README.md).

Needs Debian's python3-zmq and python3-protobuf, and the generated module pendulum/v1/lli_pb2.py
(built into <build>/python; put that folder on PYTHONPATH).

    with Client("tcp://127.0.0.1:10010") as c:
        info = c.hello()
        obs = c.reset()                 # takes the controller lease
        obs = c.step(action_index=2)    # 0 = -U, 1 = 0 V, 2 = +U
"""
import math

import zmq

from pendulum.v1 import lli_pb2

PROTOCOL_VERSION = lli_pb2.PROTOCOL_VERSION_1


class LliError(RuntimeError):
    """The daemon answered with an Error (code_name e.g. 'ERROR_CODE_BUSY'), or timed out."""

    def __init__(self, code, code_name, message):
        super().__init__(f"{code_name}: {message}")
        self.code = code
        self.code_name = code_name


class Client:
    """One DEALER connection to the daemon's control socket."""

    def __init__(self, endpoint, timeout_ms=5000, name="pendulum-python-client", context=None):
        self.endpoint = endpoint
        self.timeout_ms = timeout_ms
        self.name = name
        self._context = context or zmq.Context.instance()
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.connect(endpoint)
        self._next_id = 1

    def close(self):
        self._socket.close(0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def request_raw(self, data: bytes) -> bytes:
        """Sends bytes as one frame; returns the reply frame (for protocol tests)."""
        self._socket.send(data)
        return self._receive()

    def _receive(self) -> bytes:
        if not self._socket.poll(self.timeout_ms):
            raise LliError(-1, "TIMEOUT", f"no reply from pendulum-lli at {self.endpoint} within "
                           f"{self.timeout_ms} ms (is the daemon running?)")
        return self._socket.recv()

    def _call(self, fill):
        env = lli_pb2.Envelope(protocol_version=PROTOCOL_VERSION, request_id=self._next_id)
        self._next_id += 1
        fill(env)
        self._socket.send(env.SerializeToString())
        reply = lli_pb2.Envelope()
        reply.ParseFromString(self._receive())
        while 0 < reply.request_id < env.request_id:  # a late reply to a request that timed out
            reply.ParseFromString(self._receive())
        if reply.HasField("error"):
            raise LliError(reply.error.code, lli_pb2.ErrorCode.Name(reply.error.code),
                           reply.error.message)
        return reply

    def hello(self):
        def fill(e):
            e.hello.client_name = self.name
        return self._call(fill).info

    def reset(self, state=None, noise_seed=None):
        """From rest (state None) or exactly state = (x, xdot, theta, thetadot) (twin only)."""
        def fill(e):
            if state is None:
                e.reset.from_rest.SetInParent()
            else:
                e.reset.state.x, e.reset.state.xdot, e.reset.state.theta, e.reset.state.thetadot = state
            if noise_seed is not None:
                e.reset.noise_seed = noise_seed
        return self._call(fill).observation

    def step(self, action_index=None, voltage=None):
        def fill(e):
            if voltage is not None:
                e.step.voltage = voltage
            else:
                e.step.action_index = action_index
        return self._call(fill).observation

    def observe(self):
        return self._call(lambda e: e.observe.SetInParent()).observation

    def release(self):
        self._call(lambda e: e.release.SetInParent())

    def stats(self):
        return self._call(lambda e: e.stats_request.SetInParent()).stats


class Observer:
    """A SUB connection to the telemetry socket."""

    def __init__(self, telemetry_endpoint, context=None):
        self._socket = (context or zmq.Context.instance()).socket(zmq.SUB)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.setsockopt(zmq.SUBSCRIBE, b"")
        self._socket.connect(telemetry_endpoint)

    def next(self, timeout_ms=1000):
        if not self._socket.poll(timeout_ms):
            return None
        env = lli_pb2.Envelope()
        env.ParseFromString(self._socket.recv())
        return env.observation if env.HasField("observation") else None

    def close(self):
        self._socket.close(0)


# The task of paper.md §2, for examples (agents use the C++ sim::Task).
X_MAX = 0.36
X0 = math.sqrt(2.0 / 5.0)
EPISODE_STEPS = 800
OUT_OF_TRACK_PENALTY = -400.0


def agent_observation(obs):
    """(x, xdot, cos theta, sin theta, thetadot), what the paper's agents see."""
    s = obs.state
    return (s.x, s.xdot, math.cos(s.theta), math.sin(s.theta), s.thetadot)


def reward(obs):
    """r = (1 - cos theta)/2 - (x/x0)^2 with x clipped to the track, and whether the episode ends."""
    s = obs.state
    x = max(-X_MAX, min(X_MAX, s.x))
    r = 0.5 * (1.0 - math.cos(s.theta)) - (x / X0) ** 2
    off_track = abs(s.x) > X_MAX
    return (r + OUT_OF_TRACK_PENALTY if off_track else r), off_track
