"""The swing-up task of the C++ side (sim::TaskConfig, sim::evaluate, sim::TaskRandom), in Python.

Reward, termination, truncation, reset draws and measurement noise follow sim/src/task.cpp number
for number, including its random streams: std::mt19937_64 and libstdc++'s uniform_real_distribution
and normal_distribution (Marsaglia's polar method) are reproduced exactly, so a Python episode over
the daemon equals the C++ agents' episode for the same seed (tests/python checks it bit for bit).

Pure Python on purpose: no numpy needed to score an episode.
"""
import math
from dataclasses import dataclass
from fractions import Fraction

RESET_MODES = ("experimental", "goal", "random", "random_theta_thetadot", "explicit")
_RESET_ALIASES = {"random_theta_thetaDot": "random_theta_thetadot", "explicit_state": "explicit"}

# make_environment's mix: the plant's (daemon twin's) action-noise stream is decorrelated from
# the task's (resets, measurement noise). Same constant as agents/env.
PLANT_SEED_MIX = 0x9E3779B97F4A7C15
_MASK64 = (1 << 64) - 1


@dataclass
class TaskConfig:
    """The task's settings, named as the C++ TaskConfig and the YAML `task:` section."""

    episode_steps: int = 800
    x_max: float = 0.36                     # m, track limit: beyond it the episode terminates
    x0: float = 0.6324555320336759          # m, reward position scale sqrt(2/5)
    out_of_track_penalty: float = -400.0    # added to the step reward when |x| > x_max
    thetadot_limit: float = math.inf        # rad/s; off by default
    reset_mode: str = "experimental"
    start_state: tuple = (0.0, 0.0, 0.0, 0.0)  # for reset_mode "explicit"
    measurement_noise_sigma_theta: float = 0.0  # rad; the other components scaled from it

    def validate(self):
        """Raises ValueError naming the setting, as sim::validate."""
        self.reset_mode = _RESET_ALIASES.get(self.reset_mode, self.reset_mode)
        if self.reset_mode not in RESET_MODES:
            raise ValueError(f"task setting 'reset_mode' = {self.reset_mode!r}: expected one of "
                             + ", ".join(RESET_MODES))
        if not isinstance(self.episode_steps, int) or self.episode_steps <= 0:
            raise ValueError(f"task setting 'episode_steps' = {self.episode_steps!r}: must be an integer > 0")
        for name in ("x_max", "x0"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"task setting '{name}' = {v!r}: must be a finite number > 0")
        if not math.isfinite(self.out_of_track_penalty):
            raise ValueError(f"task setting 'out_of_track_penalty' = {self.out_of_track_penalty!r}: must be finite")
        if not self.thetadot_limit > 0:
            raise ValueError(f"task setting 'thetadot_limit' = {self.thetadot_limit!r}: must be > 0 (or inf: off)")
        s = self.measurement_noise_sigma_theta
        if not (math.isfinite(s) and s >= 0):
            raise ValueError(f"task setting 'measurement_noise_sigma_theta' = {s!r}: must be finite and >= 0")
        if len(self.start_state) != 4 or not all(math.isfinite(v) for v in self.start_state):
            raise ValueError(f"task setting 'start_state' = {self.start_state!r}: must be 4 finite numbers "
                             "(x, xdot, theta, thetadot)")
        self.start_state = tuple(float(v) for v in self.start_state)
        return self


def reward(task, x, cos_theta):
    """r = (1 - cos theta)/2 - (x/x0)^2, with x clipped to +-x_max."""
    xs = max(-task.x_max, min(task.x_max, x)) / task.x0
    return 0.5 * (1.0 - cos_theta) - xs * xs


def evaluate(task, state, step_index):
    """(reward, terminated, truncated) of the state reached by step `step_index` (from 1)."""
    x, _, theta, thetadot = state
    off_track = abs(x) > task.x_max
    terminated = off_track or abs(thetadot) > task.thetadot_limit
    r = reward(task, x, math.cos(theta))
    if off_track:
        r += task.out_of_track_penalty
    return r, terminated, (not terminated) and step_index >= task.episode_steps


def observe_exact(state):
    """(x, xdot, cos theta, sin theta, thetadot): what the paper's agents see."""
    x, xdot, theta, thetadot = state
    return (x, xdot, math.cos(theta), math.sin(theta), thetadot)


def fma(a, b, c):
    """a*b + c rounded once (Python 3.11 has no math.fma): exact rational arithmetic, then one
    correctly rounded conversion, as the FMA instruction."""
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    exact = Fraction(a) * Fraction(b) + Fraction(c)
    if exact == 0:
        return a * b + c  # the sign of a zero as the hardware gives it
    return float(exact)


def default_fused_multiply_add():
    """Whether the C++ task of this machine's default build rounds a*b + c once.

    The default build is -march=native, and GCC then contracts a*b + c into one FMA instruction
    wherever the CPU has one (x86-64 with FMA3, every aarch64); the portable build
    (-DPENDULUM_NATIVE=OFF) on x86-64 does not. It changes only the last bit of noisy
    observations and, rarely, which draw of a reset is accepted; PENDULUM_TASK_FMA=0/1 overrides.
    """
    import os
    import platform
    forced = os.environ.get("PENDULUM_TASK_FMA")
    if forced in ("0", "1"):
        return forced == "1"
    machine = platform.machine()
    if machine in ("aarch64", "arm64"):
        return True
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return " fma " in f" {line.split(':', 1)[1].strip()} "
    except OSError:
        pass
    return False


class MT19937_64:
    """std::mt19937_64, bit for bit."""

    _N, _M = 312, 156
    _UPPER, _LOWER = 0xFFFFFFFF80000000, 0x7FFFFFFF
    _A = 0xB5026F5AA96619E9

    def __init__(self, seed=5489):
        mt = [seed & _MASK64]
        for i in range(1, self._N):
            prev = mt[-1]
            mt.append((6364136223846793005 * (prev ^ (prev >> 62)) + i) & _MASK64)
        self._mt = mt
        self._index = self._N

    def _twist(self):
        mt, n, m, a = self._mt, self._N, self._M, self._A
        upper, lower = self._UPPER, self._LOWER
        for i in range(n):
            y = (mt[i] & upper) | (mt[(i + 1) % n] & lower)
            mt[i] = mt[(i + m) % n] ^ (y >> 1) ^ (a if y & 1 else 0)
        self._index = 0

    def __call__(self):
        if self._index >= self._N:
            self._twist()
        y = self._mt[self._index]
        self._index += 1
        y ^= (y >> 29) & 0x5555555555555555
        y ^= (y << 17) & 0x71D67FFFEDA60000
        y ^= (y << 37) & 0xFFF7EEE000000000
        y ^= y >> 43
        return y & _MASK64


_ONE_BELOW_ONE = 1.0 - 2.0 ** -53


def generate_canonical(engine):
    """libstdc++'s std::generate_canonical<double, 53> over a 64-bit engine: one draw."""
    u = float(engine()) / 18446744073709551616.0  # int -> float rounds to nearest, as cvtusi2sd
    return _ONE_BELOW_ONE if u >= 1.0 else u


class NormalDistribution:
    """libstdc++'s std::normal_distribution<double>(0, 1): the polar method, keeping the second value."""

    def __init__(self, fused):
        self._fused = fused
        self._saved = None

    def reset(self):
        self._saved = None

    def __call__(self, engine):
        if self._saved is not None:
            v, self._saved = self._saved, None
            return v
        while True:
            x = 2.0 * generate_canonical(engine) - 1.0
            y = 2.0 * generate_canonical(engine) - 1.0
            r2 = fma(x, x, y * y) if self._fused else x * x + y * y
            if not (r2 > 1.0 or r2 == 0.0):
                break
        mult = math.sqrt(-2.0 * math.log(r2) / r2)
        self._saved = x * mult
        return y * mult


class TaskRandom:
    """Everything random in the task, seeded as the C++ TaskRandom: reset draws, measurement noise."""

    def __init__(self, seed, fused_multiply_add=None):
        self._fused = default_fused_multiply_add() if fused_multiply_add is None else bool(fused_multiply_add)
        self._engine = MT19937_64(seed)
        self._normal = NormalDistribution(self._fused)

    def _unit(self):
        return 2.0 * generate_canonical(self._engine) - 1.0  # uniform_real_distribution(-1, 1)

    def initial_state(self, task):
        mode = task.reset_mode
        if mode == "experimental":
            return (0.0, 0.0, 0.0, 0.0)
        if mode == "goal":
            return (0.0, 0.0, math.pi, 0.0)
        if mode == "random":
            x = 0.5 * task.x_max * self._unit()
            xdot = 0.5 * self._unit()
            theta = math.pi * self._unit()
            return (x, xdot, theta, math.pi * self._unit())
        if mode == "random_theta_thetadot":
            theta = math.pi * self._unit()
            return (0.0, 0.0, theta, math.pi * self._unit())
        return tuple(task.start_state)

    def observe(self, task, state, dt):
        """The agent's observation of `state`: exact, or with the encoder-scaled noise of the task
        (x: 6e-3 m/rad, velocities: one count per dt). The reward always uses the exact state."""
        st = task.measurement_noise_sigma_theta
        if st == 0.0:
            return observe_exact(state)
        x, xdot, theta, thetadot = state
        n = self._normal
        e = self._engine
        add = fma if self._fused else (lambda a, b, c: a * b + c)
        k = 6e-3 * st
        x = add(k, n(e), x)
        xdot = add(k / dt, n(e), xdot)
        theta = add(st, n(e), theta)
        thetadot = add(st / dt, n(e), thetadot)
        return (x, xdot, math.cos(theta), math.sin(theta), thetadot)


def wrap_angle(theta):
    """To (-pi, pi], as sim::wrap_angle (the daemon reports wrapped angles)."""
    w = math.remainder(theta, 2.0 * math.pi)
    return math.pi if w == -math.pi else w
