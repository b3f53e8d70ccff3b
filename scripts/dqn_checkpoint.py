#!/usr/bin/python3
"""Load a pendulum-dqn checkpoint (best.pb / last.pb) with Debian's python3-protobuf and numpy, and
run its greedy policy.

    scripts/dqn_checkpoint.py RUN/best.pb [--proto-dir BUILD/python]
        prints the network's shape, training step and score
    scripts/dqn_checkpoint.py RUN/best.pb --trajectory traj.csv
        re-computes every action of `pendulum-dqn eval --trajectory traj.csv` from the recorded
        states and exits 1 if one differs from the C++ policy's (ties within 1e-4 excepted)

As a library: `policy = load(path)`; `policy.q(obs)` (obs = x, xdot, cos θ, sin θ, θdot),
`policy.greedy(obs)` -> 0 (-U), 1 (0 V), 2 (+U). A network trained with dqn.observation_history
= k takes the last k observations, newest first (`policy.history`, from the checkpoint's
observation.history): `policy.stack([obs_t, obs_t-1, ...])` builds its input, repeating the
oldest given observation as the C++ code does at an episode's start. A network trained with
dqn.observe_last_action (`policy.last_action`) has each observation followed by the action whose
step led to it: `policy.slot(obs, action_before)` (action index 0/1/2, 1 at an episode's start)
gives the entry to pass to `stack`.

Several checkpoints (`load_ensemble(paths)`, or several paths on the command line) act as
`pendulum-dqn eval --checkpoint A --checkpoint B ...` does: on the sum of their Q-values (float32,
in the given order; the first of equal maxima). `starts_from_rest(policy)` says whether the greedy
action from exact rest (x = xdot = theta = thetadot = 0) is a voltage: from there 0 V never moves
anything, so a policy that answers 0 V never starts.
"""
import argparse
import csv
import math
import os
import sys

import numpy as np


def _import_proto(proto_dir):
    candidates = [proto_dir] if proto_dir else []
    candidates += [os.environ.get("PENDULUM_PYTHON_PROTO", "")]
    here = os.path.dirname(os.path.abspath(__file__))
    candidates += [os.path.join(here, "..", "build", "python")]
    for d in candidates:
        if d and os.path.exists(os.path.join(d, "pendulum", "v1", "dqn_checkpoint_pb2.py")):
            sys.path.insert(0, d)
            break
    from pendulum.v1 import dqn_checkpoint_pb2  # noqa: E402
    return dqn_checkpoint_pb2


class Policy:
    def __init__(self, message):
        self.message = message
        self.layers = []
        for layer in message.network.layers:
            w = np.array(layer.weight, dtype=np.float32).reshape(layer.outputs, layer.inputs)
            b = np.array(layer.bias, dtype=np.float32)
            if layer.activation not in ("relu", "identity"):
                raise ValueError(f"unknown activation {layer.activation!r}")
            self.layers.append((w, b, layer.activation))
        self.history = max(1, message.observation.history)
        self.last_action = message.observation.last_action
        width = 6 if self.last_action else 5
        if not self.layers or self.layers[0][0].shape[1] != width * self.history:
            raise ValueError(f"the network's input ({self.layers[0][0].shape[1] if self.layers else 0}) is not "
                             f"{self.history} observation(s) of {width}")

    def slot(self, obs, action_before=1):
        """One entry of the input: the observation, and with last_action the action index whose
        step led to it as -1, 0 or +1 (1, i.e. 0 V, at an episode's start)."""
        o = [float(v) for v in obs]
        return np.asarray(o + [float(action_before - 1)] if self.last_action else o, dtype=np.float32)

    def stack(self, recent):
        """The network's input from observations newest first (at least one); missing older ones
        repeat the oldest given, as at an episode's start."""
        recent = list(recent)[:self.history]
        recent += [recent[-1]] * (self.history - len(recent))
        return np.concatenate([np.asarray(o, dtype=np.float32) for o in recent])

    @property
    def sizes(self):
        return [self.layers[0][0].shape[1]] + [w.shape[0] for w, _, _ in self.layers]

    def q(self, obs):
        """Q-values for one input (its `stack`: 5 values without a history or the last action) or a
        batch of them (n, inputs), in float32 as the C++ code."""
        a = np.asarray(obs, dtype=np.float32)
        for w, b, act in self.layers:
            a = a @ w.T + b
            if act == "relu":
                a = np.maximum(a, np.float32(0))
        return a

    def greedy(self, obs):
        return int(np.argmax(self.q(obs)))


class Ensemble:
    """Policies of one input layout acting on the sum of their Q-values (the C++ ensemble)."""

    def __init__(self, policies):
        if not policies:
            raise ValueError("an ensemble needs at least one policy")
        first = policies[0]
        for p in policies[1:]:
            if (p.history, p.last_action, p.sizes[0], p.sizes[-1]) != \
                    (first.history, first.last_action, first.sizes[0], first.sizes[-1]):
                raise ValueError("an ensemble needs networks of one input layout")
            if p.message.observation.amplitude_V != first.message.observation.amplitude_V:
                raise ValueError("an ensemble needs one amplitude")
        self.policies = policies
        self.history, self.last_action = first.history, first.last_action
        self.slot, self.stack = first.slot, first.stack

    def q(self, obs):
        total = self.policies[0].q(obs).copy()
        for p in self.policies[1:]:
            total += p.q(obs)
        return total

    def greedy(self, obs):
        return int(np.argmax(self.q(obs)))


def starts_from_rest(policy):
    """False if the greedy action at exact rest (an episode's first input there) is 0 V."""
    return policy.greedy(policy.stack([policy.slot([0.0, 0.0, 1.0, 0.0, 0.0], 1)])) != 1


def load(path, proto_dir=None):
    pb = _import_proto(proto_dir)
    msg = pb.DqnCheckpoint()
    with open(path, "rb") as f:
        msg.ParseFromString(f.read())
    if msg.format_version != 1:
        raise ValueError(f"{path}: checkpoint format version {msg.format_version}, this script reads 1")
    return Policy(msg)


def load_ensemble(paths, proto_dir=None):
    """One checkpoint's Policy, or the Ensemble of several."""
    policies = [load(p, proto_dir) for p in paths]
    return policies[0] if len(policies) == 1 else Ensemble(policies)


def compare_trajectory(policy, path, tie=1e-4):
    """Every row k >= 1 of a trajectory holds the action chosen from the state of row k-1."""
    checked = mismatched = ties = 0
    prev = None
    recent = []  # this episode's observations, newest first
    with open(path) as f:
        for row in csv.DictReader(f):
            step = int(row["step"])
            if step == 0:
                recent = []
            if step > 0 and prev is not None:
                x, xdot, th, thdot = (float(prev[k]) for k in ("x", "xdot", "theta", "thetadot"))
                # prev's own action led to prev's state (none, -1, at an episode's first row)
                before = int(prev["action"]) if int(prev["step"]) > 0 else 1
                recent.insert(0, policy.slot([x, xdot, math.cos(th), math.sin(th), thdot], before))
                del recent[policy.history:]
                q = policy.q(policy.stack(recent))
                mine, theirs = int(np.argmax(q)), int(row["action"])
                checked += 1
                if mine != theirs:
                    if abs(q[mine] - q[theirs]) <= tie:
                        ties += 1
                    else:
                        mismatched += 1
                        print(f"episode {row['episode_index']} step {step}: python {mine} (q={q.tolist()}), "
                              f"C++ {theirs}", file=sys.stderr)
            prev = row
    return checked, mismatched, ties


def main():
    ap = argparse.ArgumentParser(
        description="Load a pendulum-dqn checkpoint (best.pb / last.pb) with python3-protobuf and numpy, print "
                    "its network shape, training step and score, and optionally re-check a trajectory's actions.",
        epilog="Example: scripts/dqn_checkpoint.py runs/paper-12V/best.pb --trajectory traj.csv (exit 1 if an "
               "action differs from the C++ policy's, ties within 1e-4 excepted).")
    ap.add_argument("checkpoint", nargs="+", help="RUN/best.pb or RUN/last.pb; several: their ensemble")
    ap.add_argument("--proto-dir", help="folder holding pendulum/v1/dqn_checkpoint_pb2.py (default: BUILD/python "
                                        "found beside the script, else the installed module)")
    ap.add_argument("--trajectory", help="CSV from `pendulum-dqn eval --trajectory` whose actions to re-compute "
                                         "(default: none)")
    a = ap.parse_args()
    policy = load_ensemble(a.checkpoint, a.proto_dir)
    for path, member in zip(a.checkpoint, getattr(policy, "policies", [policy])):
        m = member.message
        print(f"{path}: {m.kind} checkpoint, network {'-'.join(map(str, member.sizes))}, "
              f"train step {m.train_step}, score {m.score:.4f}, U = {m.observation.amplitude_V} V"
              + (f", input: the last {member.history} observations" if member.history > 1 else "")
              + (", each with the last action" if member.last_action else "")
              + (f", worst selection plant {m.selection_score:.4f}" if m.HasField("selection_score") else ""))
    print(("the ensemble" if len(a.checkpoint) > 1 else "the policy") + " "
          + ("starts from rest" if starts_from_rest(policy) else "never starts from rest (its action there is 0 V)"))
    if a.trajectory:
        checked, bad, ties = compare_trajectory(policy, a.trajectory)
        print(f"{a.trajectory}: {checked} actions compared, {bad} differ, {ties} ties within 1e-4")
        if checked == 0 or bad:
            sys.exit(1)


if __name__ == "__main__":
    main()
