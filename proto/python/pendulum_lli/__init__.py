"""Python client of pendulum-lli: the pendulum.v1 protocol over ZeroMQ (see proto/README.md), and
PendulumEnv, the Gymnasium-style environment of the swing-up task over the daemon.

Needs Debian's python3-zmq and python3-protobuf (and python3-numpy for PendulumEnv). The generated
module pendulum/v1/lli_pb2.py is found by itself (the build folder, or protoc; see _proto.py).

    with PendulumEnv("tcp://127.0.0.1:10010") as env:      # the task, as the C++ agents see it
        obs, info = env.reset(seed=1)
        obs, reward, terminated, truncated, info = env.step(2)

    with Client("tcp://127.0.0.1:10010") as c:             # the bare protocol
        info = c.hello()
        obs = c.reset()                 # takes the controller lease
        obs = c.step(action_index=2)    # 0 = -U, 1 = 0 V, 2 = +U

CURVE (a daemon with security.curve: true): pass curve=CurveKeys.from_files(server_pub, my_key),
or set PENDULUM_LLI_SERVER_KEY (the daemon's .pub) and PENDULUM_LLI_CLIENT_KEY (our .key from
`pendulum-lli keygen`), which every Client and Observer picks up by default.

A KeyboardInterrupt (Ctrl-C) that lands in any wait for the daemon propagates at once and leaves
the Client consistent: a reply that arrives later is recognised by its request_id and skipped.
"""
import os

import zmq

from ._proto import lli_pb2

PROTOCOL_VERSION = lli_pb2.PROTOCOL_VERSION_1


class LliError(RuntimeError):
    """The daemon answered with an Error (code_name e.g. 'ERROR_CODE_BUSY'), or timed out
    (code -1, 'TIMEOUT')."""

    def __init__(self, code, code_name, message):
        super().__init__(f"{code_name}: {message}")
        self.code = code
        self.code_name = code_name
        self.detail = message


class LeaseBusyError(LliError):
    """ERROR_CODE_BUSY: another client holds the controller lease (observing is still allowed)."""


class LeaseLostError(LliError):
    """ERROR_CODE_NOT_LEASE_HOLDER: no lease (never taken, released, timed out or lost)."""


class FaultError(LliError):
    """ERROR_CODE_FAULT: the backend latched a fault (the motor is off); the message says which."""


_ERRORS = {"ERROR_CODE_BUSY": LeaseBusyError, "ERROR_CODE_NOT_LEASE_HOLDER": LeaseLostError,
           "ERROR_CODE_FAULT": FaultError}


class CurveKeys:
    """The daemon's public key and this client's key pair (Z85 text, pendulum-lli keygen files)."""

    def __init__(self, server_public_key, public_key, secret_key):
        self.server_public_key, self.public_key, self.secret_key = server_public_key, public_key, secret_key

    @staticmethod
    def from_files(server_pub_file, client_key_file):
        server = None
        with open(server_pub_file) as f:
            for line in f:
                words = line.split()
                if words and len(words[0]) == 40:
                    server = words[0]
                    break
        if server is None:
            raise ValueError(f"{server_pub_file}: no CURVE public key (40 Z85 characters) in it")
        pair = {}
        with open(client_key_file) as f:
            for line in f:
                name, eq, value = line.partition("=")
                if eq and name.strip() in ("public", "secret"):
                    pair[name.strip()] = value.strip()
        if len(pair.get("public", "")) != 40 or len(pair.get("secret", "")) != 40:
            raise ValueError(f"{client_key_file}: not a CURVE key pair file (pendulum-lli keygen)")
        return CurveKeys(server, pair["public"], pair["secret"])

    @staticmethod
    def from_environment():
        server = os.environ.get("PENDULUM_LLI_SERVER_KEY", "")
        client = os.environ.get("PENDULUM_LLI_CLIENT_KEY", "")
        if not server and not client:
            return None
        if not server or not client:
            raise ValueError("CURVE: set both PENDULUM_LLI_SERVER_KEY and PENDULUM_LLI_CLIENT_KEY, or neither")
        return CurveKeys.from_files(server, client)

    def apply(self, socket):
        socket.curve_serverkey = self.server_public_key.encode()
        socket.curve_publickey = self.public_key.encode()
        socket.curve_secretkey = self.secret_key.encode()


_FROM_ENVIRONMENT = object()


class Client:
    """One DEALER connection to the daemon's control socket."""

    def __init__(self, endpoint, timeout_ms=5000, name="pendulum-python-client", context=None,
                 curve=_FROM_ENVIRONMENT):
        self.endpoint = endpoint
        self.timeout_ms = timeout_ms
        self.name = name
        self._context = context or zmq.Context.instance()
        self._curve = CurveKeys.from_environment() if curve is _FROM_ENVIRONMENT else curve
        self._next_id = 1
        self._open()

    def _open(self):
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        if self._curve is not None:
            self._curve.apply(self._socket)
        self._socket.connect(self.endpoint)

    def reconnect(self):
        """A fresh connection (after a TIMEOUT, e.g. a daemon restart); send reset next."""
        self._socket.close(0)
        self._open()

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
            name = lli_pb2.ErrorCode.Name(reply.error.code)
            raise _ERRORS.get(name, LliError)(reply.error.code, name, reply.error.message)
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

    def __init__(self, telemetry_endpoint, context=None, curve=_FROM_ENVIRONMENT):
        self._socket = (context or zmq.Context.instance()).socket(zmq.SUB)
        self._socket.setsockopt(zmq.LINGER, 0)
        curve = CurveKeys.from_environment() if curve is _FROM_ENVIRONMENT else curve
        if curve is not None:
            curve.apply(self._socket)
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


# The task, for scripts that drive the Client directly (PendulumEnv does all of this itself).
from . import task  # noqa: E402
from .task import TaskConfig  # noqa: E402

X_MAX = task.TaskConfig.x_max
X0 = task.TaskConfig.x0
EPISODE_STEPS = task.TaskConfig.episode_steps
OUT_OF_TRACK_PENALTY = task.TaskConfig.out_of_track_penalty


def agent_observation(obs):
    """(x, xdot, cos theta, sin theta, thetadot), what the paper's agents see."""
    s = obs.state
    return task.observe_exact((s.x, s.xdot, s.theta, s.thetadot))


def reward(obs):
    """The task's step reward of an Observation (-400 added off the track), and whether the
    episode terminates there."""
    s = obs.state
    r, terminated, _ = task.evaluate(task.TaskConfig(), (s.x, s.xdot, s.theta, s.thetadot), 1)
    return r, terminated


from .env import ENV_ID, PendulumEnv  # noqa: E402
