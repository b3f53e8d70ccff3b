"""Minimal stand-ins for gymnasium.spaces.Discrete and Box, used when gymnasium is not installed
(it is not a Debian 12 package). Same attributes and methods that agents use: n, start, shape,
dtype, low, high, sample(), contains(), seed(), `in`.
"""
import numpy as np


class Space:
    def __init__(self, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class Discrete(Space):
    """{start, ..., start + n - 1}."""

    def __init__(self, n, seed=None, start=0):
        if int(n) <= 0:
            raise ValueError(f"Discrete: n = {n} must be > 0")
        self.n = int(n)
        self.start = int(start)
        super().__init__((), np.int64, seed)

    def sample(self, mask=None):
        if mask is not None:
            mask = np.asarray(mask, dtype=np.int8)
            if mask.shape != (self.n,):
                raise ValueError(f"Discrete.sample: mask shape {mask.shape}, expected ({self.n},)")
            allowed = np.flatnonzero(mask)
            if allowed.size == 0:
                return self.start
            return int(self.start + self.np_random.choice(allowed))
        return int(self.start + self.np_random.integers(self.n))

    def contains(self, x):
        if isinstance(x, (bool, np.bool_)):
            return False
        if isinstance(x, (int, np.integer)):
            v = int(x)
        elif isinstance(x, np.ndarray) and x.shape == () and np.issubdtype(x.dtype, np.integer):
            v = int(x)
        else:
            return False
        return self.start <= v < self.start + self.n

    def __repr__(self):
        return f"Discrete({self.n})" if self.start == 0 else f"Discrete({self.n}, start={self.start})"

    def __eq__(self, other):
        return isinstance(other, Discrete) and other.n == self.n and other.start == self.start


class Box(Space):
    """The box low <= x <= high (bounds may be infinite), of a fixed shape."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.low = np.broadcast_to(np.asarray(low, dtype=dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=dtype), shape).copy()
        if np.any(self.low > self.high):
            raise ValueError(f"Box: some low > high ({self.low} > {self.high})")
        super().__init__(shape, dtype, seed)

    def is_bounded(self):
        return bool(np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high)))

    def sample(self):
        """Uniform where bounded on both sides, exponential beyond a single bound, normal where
        unbounded (as gymnasium)."""
        rng = self.np_random
        out = np.empty(self.shape, dtype=np.float64)
        lo, hi = self.low.astype(np.float64), self.high.astype(np.float64)
        both = np.isfinite(lo) & np.isfinite(hi)
        only_lo = np.isfinite(lo) & ~np.isfinite(hi)
        only_hi = ~np.isfinite(lo) & np.isfinite(hi)
        none = ~np.isfinite(lo) & ~np.isfinite(hi)
        out[both] = rng.uniform(lo[both], hi[both])
        out[only_lo] = lo[only_lo] + rng.exponential(size=only_lo.sum())
        out[only_hi] = hi[only_hi] - rng.exponential(size=only_hi.sum())
        out[none] = rng.normal(size=none.sum())
        return out.astype(self.dtype)

    def contains(self, x):
        try:
            a = np.asarray(x, dtype=self.dtype)
        except (TypeError, ValueError):
            return False
        return a.shape == self.shape and bool(np.all(a >= self.low) and np.all(a <= self.high))

    def __repr__(self):
        return f"Box({self.low}, {self.high}, {self.shape}, {self.dtype})"

    def __eq__(self, other):
        return (isinstance(other, Box) and other.shape == self.shape and np.array_equal(other.low, self.low)
                and np.array_equal(other.high, self.high))
