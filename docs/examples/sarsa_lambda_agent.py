#!/usr/bin/python3
"""Your own agent in Python: tabular SARSA(lambda) with energy shaping, against the twin via PendulumEnv.

    build/bin/pendulum-lli --config config/lli-sim.yaml &      # the twin, lockstep, port 10010
    docs/examples/sarsa_lambda_agent.py --episodes 150          # a few minutes on two cores

Walked through in docs/tutorial-python.md. numpy only.
"""
import argparse
import json
import math
import os
import signal
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "proto", "python"))
from pendulum_lli import LliError, PendulumEnv  # noqa: E402

# ---- hyperparameters (the names of docs/tutorial-python.md) ----
ALPHA = 0.1            # learning rate
GAMMA = 0.98           # discount per 50 ms step (a horizon of ~2.5 s)
LAMBDA = 0.9           # eligibility trace decay: credit reaches back ~40 steps (2 s)
TRACE_LENGTH = 40      # steps kept in the trace ((GAMMA * LAMBDA)^40 < 0.01)
EPSILON_START, EPSILON_END = 0.5, 0.02   # exploration, decayed linearly over the episodes
SHAPING = 5.0          # weight of the energy potential (0: the plain task reward)
ENERGY_CAP = 1.2       # no shaping reward for energy beyond this (1 = upright at rest)
THETA_BINS = 16        # the angle, uniformly over (-pi, pi]
THETADOT_EDGES = np.array([-8.0, -4.0, -2.0, -0.5, 0.5, 2.0, 4.0, 8.0])   # rad/s
X_EDGES = np.array([-0.15, 0.15])                                         # m: left, middle, right
XDOT_EDGES = np.array([-0.3, 0.3])                                        # m/s
EVAL_THETA0_DEG = np.linspace(10.0, -10.0, 10)   # the paper's evaluation starts

SHAPE = (THETA_BINS, len(THETADOT_EDGES) + 1, len(X_EDGES) + 1, len(XDOT_EDGES) + 1)


def cell(obs):
    """The grid cell of an observation (x, xdot, cos theta, sin theta, thetadot)."""
    x, xdot, c, s, thetadot = obs
    theta = math.atan2(s, c)                                  # (-pi, pi], 0 hanging down
    i = min(int((theta + math.pi) / (2 * math.pi) * THETA_BINS), THETA_BINS - 1)
    return (i, int(np.searchsorted(THETADOT_EDGES, thetadot)), int(np.searchsorted(X_EDGES, x)),
            int(np.searchsorted(XDOT_EDGES, xdot)))


def energy(obs, omega):
    """The pendulum's energy over the energy of rest upright: 0 hanging still, 1 upright still."""
    _, _, c, _, thetadot = obs
    return 0.5 * (1.0 - c) + thetadot ** 2 / (4.0 * omega ** 2)


def greedy(q, obs):
    return int(np.argmax(q[cell(obs)]))


def evaluate(env, policy, rng=None):
    """The paper's protocol: greedy episodes from rest at theta0 = +10 ... -10 degrees; the mean
    normalised return (return / 800)."""
    returns = []
    for theta0 in EVAL_THETA0_DEG:
        obs, _ = env.reset(options={"theta0": math.radians(theta0)})
        total, done = 0.0, False
        while not done:
            a = policy(obs) if rng is None else int(rng.integers(3))
            obs, r, terminated, truncated, _ = env.step(a)
            total += r
            done = terminated or truncated
        returns.append(total / env.task.episode_steps)
    return float(np.mean(returns))


def potential(obs, omega):
    return SHAPING * min(energy(obs, omega), ENERGY_CAP)


def train(env, episodes, seed, eval_every, log):
    """SARSA(lambda) (Sutton & Barto 2018, 12.7) on the grid, epsilon-greedy, with the
    potential-based shaping of Ng et al. (1999): the reward gets gamma*phi(s') - phi(s), with phi
    the pendulum's energy, which pays for pumping energy in without changing which policy is
    optimal. Returns the Q-table, the greedy scores along the way and the steps taken."""
    rng = np.random.default_rng(seed)
    q = np.zeros(SHAPE + (3,))
    q_flat = q.reshape(-1)
    omega = env.daemon.model.omega or 4.881653071189049
    decay = (GAMMA * LAMBDA) ** np.arange(TRACE_LENGTH)

    def choose(s, epsilon):
        return int(rng.integers(3)) if rng.random() < epsilon else int(np.argmax(q[s]))

    curve, steps = [], 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
        epsilon = EPSILON_START + (EPSILON_END - EPSILON_START) * episode / max(1, episodes - 1)
        s, phi = cell(obs), potential(obs, omega)
        a = choose(s, epsilon)
        trace = []             # flat indices of the latest (state, action) pairs, newest first
        total, done = 0.0, False
        while not done:
            obs, r, terminated, truncated, _ = env.step(a)
            s2, phi2 = cell(obs), potential(obs, omega)
            a2 = choose(s2, epsilon)
            if terminated:     # off the track: no future (truncation at 800 steps bootstraps)
                target = r - phi
            else:
                target = r + GAMMA * phi2 - phi + GAMMA * q[s2 + (a2,)]
            delta = target - q[s + (a,)]
            trace.insert(0, np.ravel_multi_index(s + (a,), q.shape))
            del trace[TRACE_LENGTH:]
            np.add.at(q_flat, trace, ALPHA * delta * decay[:len(trace)])
            s, a, phi, total = s2, a2, phi2, total + r
            done = terminated or truncated
            steps += 1
        if eval_every and (episode + 1) % eval_every == 0:
            score = evaluate(env, lambda o: greedy(q, o))
            curve.append({"episode": episode + 1, "steps": steps, "score": score})
            log(f"episode {episode + 1:4d}  steps {steps:7d}  epsilon {epsilon:.3f}  "
                f"last return {total / env.task.episode_steps:+.3f}  greedy score {score:+.3f}")
    return q, curve, steps


def stop_on_signal(signum, frame):
    raise KeyboardInterrupt  # SIGTERM stops as Ctrl-C does: the lease is released on the way out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--endpoint", default="tcp://127.0.0.1:10010", help="pendulum-lli's control endpoint")
    ap.add_argument("--episodes", type=int, default=150, help="training episodes (800 steps at most)")
    ap.add_argument("--eval-every", type=int, default=25, help="greedy evaluation every this many episodes")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="write the result here as JSON")
    args = ap.parse_args()

    signal.signal(signal.SIGTERM, stop_on_signal)
    t0 = time.monotonic()
    try:
        env = PendulumEnv(args.endpoint, name="sarsa_lambda_agent.py")
    except LliError as e:
        print(f"sarsa_lambda_agent.py: {e}", file=sys.stderr)
        return 1
    with env:
        print(f"daemon: {env.daemon.build_version}, dt {env.dt} s, U {env.amplitude} V; "
              f"Q-table {np.prod(SHAPE)} cells x 3 actions", flush=True)
        random_score = evaluate(env, None, rng=np.random.default_rng(args.seed))
        print(f"random policy: score {random_score:+.3f}", flush=True)
        try:
            q, curve, steps = train(env, args.episodes, args.seed, args.eval_every,
                                    lambda line: print(line, flush=True))
        except KeyboardInterrupt:
            print("stopped (Ctrl-C)", file=sys.stderr)
            return 130
        score = evaluate(env, lambda o: greedy(q, o))
    wall = time.monotonic() - t0
    best = max([c["score"] for c in curve] + [score])
    print(f"trained {args.episodes} episodes ({steps} steps) in {wall:.0f} s: greedy score {score:+.3f} "
          f"(best {best:+.3f}), random {random_score:+.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"episodes": args.episodes, "steps": steps, "wall_s": wall, "seed": args.seed,
                       "random_score": random_score, "final_score": score, "best_score": best,
                       "curve": curve}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
