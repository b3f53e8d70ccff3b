#!/usr/bin/python3
"""ctest: PendulumEnv (Python) equals the C++ agents' environment over the lockstep twin.

For every case (daemon action noise x reset mode x measurement noise) the same seeded action
sequences are run through the C++ environment (task_trajectory: env::make_environment over
RemotePlant) and through PendulumEnv, against the same pendulum-lli of this build, and every
step's observation, reward, terminated and truncated must be identical to the last bit.

usage: env_equality_test.py DAEMON CONFIG TASK_TRAJECTORY WORKDIR [--episodes N]
"""
import argparse
import os
import random
import subprocess
import time

from daemon import Daemon  # noqa: E402

import pendulum_lli as lli  # noqa: E402

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

MODES = ("experimental", "goal", "random", "random_theta_thetadot")
SIGMAS = (0.0, 0.005)


def actions_for(seed, episodes, steps):
    """Even episodes: sticky random actions (held 1-12 steps), which leave the track sooner or
    later. Odd ones: balanced pulse pairs (+U then -U, or the reverse) between pauses, which keep
    the cart near the middle for all 800 steps. So both episode ends are compared."""
    rng = random.Random(seed)
    lines = []
    for e in range(episodes):
        out = []
        while len(out) < steps:
            if e % 2 == 0:
                out += [rng.choice("012")] * rng.randint(1, 12)
            else:
                a, k = rng.choice("02"), rng.randint(1, 3)
                out += [a] * k + ["2" if a == "0" else "0"] * k + ["1"] * rng.randint(0, 8)
        lines.append("".join(out[:steps]))
    return lines


def read_cpp(path):
    with open(path) as f:
        header = f.readline()
        assert header.startswith("# fused_multiply_add="), header
        fused = header.strip().endswith("1")
        f.readline()
        rows = []
        for line in f:
            p = line.strip().split(",")
            rows.append((int(p[0]), int(p[1]), tuple(float.fromhex(v) for v in p[2:7]),
                         float.fromhex(p[7]), p[8] == "1", p[9] == "1"))
    return fused, rows


def run_python(endpoint, seed, mode, sigma, lines, fused):
    rows = []
    with lli.PendulumEnv(endpoint, reset_mode=mode, measurement_noise_sigma_theta=sigma,
                         fused_multiply_add=fused, name="env_equality_test") as env:
        for episode, line in enumerate(lines):
            obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
            rows.append((episode, 0, tuple(obs), 0.0, False, False))
            for k, a in enumerate(line):
                obs, r, term, trunc, info = env.step(int(a))
                rows.append((episode, k + 1, tuple(obs), r, term, trunc))
                if term or trunc:
                    break
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("daemon")
    ap.add_argument("config")
    ap.add_argument("trajectory")
    ap.add_argument("work")
    ap.add_argument("--episodes", type=int, default=4)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)

    t0 = time.monotonic()
    compared = episodes = terminated = truncated = 0
    fused_seen = set()
    for noise in (0.0, 5.0):
        with Daemon(args.daemon, args.config, f"twin.action_noise_percent={noise}") as d:
            for i, mode in enumerate(MODES):
                for j, sigma in enumerate(SIGMAS):
                    seed = 1000 + 97 * i + 13 * j + int(noise)
                    lines = actions_for(seed, args.episodes, 800)
                    actions = os.path.join(args.work, f"actions-{seed}.txt")
                    with open(actions, "w") as f:
                        f.write("\n".join(lines) + "\n")
                    out = os.path.join(args.work, f"cpp-{seed}.csv")
                    subprocess.run([args.trajectory, d.control, str(seed), mode, repr(sigma), actions, out],
                                   check=True, timeout=300 * TIME_SCALE)
                    fused, cpp = read_cpp(out)
                    fused_seen.add(fused)
                    py = run_python(d.control, seed, mode, sigma, lines, fused)
                    case = f"action noise {noise} %, reset_mode {mode}, sigma_theta {sigma}, seed {seed}"
                    assert len(py) == len(cpp), f"{case}: {len(py)} Python rows, {len(cpp)} C++ rows"
                    for a, b in zip(py, cpp):
                        if a != b:
                            raise AssertionError(f"{case}: episode {a[0]} step {a[1]} differs:\n"
                                                 f"  Python {a}\n  C++    {b}")
                    compared += len(py) - args.episodes  # steps (not counting the reset rows)
                    episodes += args.episodes
                    terminated += sum(r[4] for r in py)
                    truncated += sum(r[5] for r in py)
                    if sigma > 0 and mode == "random" and noise == 0.0:
                        # The comparison sees the last bit: rounding the noise the other way
                        # (a*b + c in two roundings instead of one) must be caught.
                        other = run_python(d.control, seed, mode, sigma, lines, not fused)
                        assert other != cpp, f"{case}: the other rounding of the noise went unnoticed"
                    # The task draws must have been exercised, not just the plant.
                    starts = {r[2] for r in py if r[1] == 0}
                    if mode.startswith("random"):
                        assert len(starts) == args.episodes, f"{case}: reset draws repeat: {starts}"
            assert d.stop() == 0, "pendulum-lli did not exit cleanly"
    assert terminated > 0 and truncated > 0, (terminated, truncated)
    print(f"PendulumEnv == C++ environment: {2 * len(MODES) * len(SIGMAS)} cases, {episodes} episodes, "
          f"{compared} steps, 0 differences ({terminated} terminated, {truncated} truncated; "
          f"C++ fused multiply-add: {sorted(fused_seen)}; {time.monotonic() - t0:.1f} s)")


if __name__ == "__main__":
    main()
