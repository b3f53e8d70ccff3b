#!/usr/bin/python3
"""Example: connect to pendulum-lli, reset, run a bang-bang swing-up policy for one episode and
print the normalised return (episode return / 800, the paper's plotted quantity).

    /usr/bin/python3 proto/python/lli_bang_bang.py \
        --endpoint tcp://127.0.0.1:10010
"""
import argparse
import sys

import pendulum_lli as lli


def policy(o):
    """Pump energy (push against the swing), but keep the cart near the centre."""
    x, _, cos_t, _, thetadot = o
    if x > 0.1:
        return 0
    if x < -0.1:
        return 2
    return 0 if thetadot * cos_t > 0.0 else 2


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--endpoint", default="tcp://127.0.0.1:10010")
    parser.add_argument("--steps", type=int, default=lli.EPISODE_STEPS)
    parser.add_argument("--timeout-ms", type=int, default=5000)
    args = parser.parse_args()

    with lli.Client(args.endpoint, args.timeout_ms, name="lli_bang_bang.py") as client:
        info = client.hello()
        mode = "lockstep" if info.mode == lli.lli_pb2.MODE_LOCKSTEP else "real time"
        print(f"pendulum-lli {info.build_version}: {lli.lli_pb2.BackendKind.Name(info.backend)}, "
              f"{mode}, dt {info.dt} s, U {info.amplitude} V")
        obs = client.reset()
        total, steps = 0.0, 0
        for steps in range(1, args.steps + 1):
            obs = client.step(action_index=policy(lli.agent_observation(obs)))
            r, done = lli.reward(obs)
            total += r
            if done:
                break
        client.release()
    print(f"steps: {steps}")
    print(f"normalised return: {total / lli.EPISODE_STEPS:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
