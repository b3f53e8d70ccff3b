#!/usr/bin/python3
"""The DQN gradient step of Stable-Baselines3 1.2 (docs/paper-agents.md) in plain PyTorch, timed the way
`pendulum-dqn bench` times its own: one JSON line of median gradient steps per second.

Same update: MLP 5-256-256-3 (ReLU), target network forward on s' (no grad), max over actions,
y = r + (1 - done) * gamma * max Q', Huber (smooth L1) on Q(s, a), clip_grad_norm_(10), Adam 3e-4,
batch sampled uniformly from a 50 000-transition buffer, hard target copy every 1000 steps.
Needs Debian's python3-torch (not part of the project's dependencies).

usage: scripts/torch_reference_bench.py [--batch 64,1024] [--seconds 2] [--threads N]
"""
import argparse
import json
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


def mlp():
    return nn.Sequential(nn.Linear(5, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, 3))


def median_rate(seconds, work):
    for _ in range(3):
        work()
    rates = []
    for _ in range(10):
        t0 = time.perf_counter()
        calls = 0
        while True:
            work()
            calls += 1
            if time.perf_counter() - t0 >= seconds / 10:
                break
        rates.append(calls / (time.perf_counter() - t0))
    rates.sort()
    return rates[5]


def bench(batch, seconds, size=50000):
    torch.manual_seed(0)
    obs = torch.randn(size, 5)
    next_obs = torch.randn(size, 5)
    actions = torch.randint(0, 3, (size, 1))
    rewards = torch.randn(size, 1)
    dones = (torch.arange(size) % 97 == 0).float().unsqueeze(1)
    q_net, q_target = mlp(), mlp()
    q_target.load_state_dict(q_net.state_dict())
    opt = torch.optim.Adam(q_net.parameters(), lr=3e-4)
    gamma = 0.995
    steps = [0]

    def step():
        idx = torch.randint(0, size, (batch,))
        with torch.no_grad():
            next_q, _ = q_target(next_obs[idx]).max(dim=1)
            next_q = next_q.reshape(-1, 1)
            target = rewards[idx] + (1 - dones[idx]) * gamma * next_q
        current = torch.gather(q_net(obs[idx]), dim=1, index=actions[idx].long())
        loss = F.smooth_l1_loss(current, target)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(q_net.parameters(), 10.0)
        opt.step()
        steps[0] += 1
        if steps[0] % 1000 == 0:
            q_target.load_state_dict(q_net.state_dict())

    return median_rate(seconds, step)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", default="64,1024")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--threads", type=int, default=0, help="torch.set_num_threads (0 = PyTorch's default)")
    a = ap.parse_args()
    if a.threads > 0:
        torch.set_num_threads(a.threads)
    rates = {b: round(bench(int(b), a.seconds), 1) for b in a.batch.split(",")}
    print(json.dumps({"implementation": "pytorch", "torch": torch.__version__,
                      "threads": torch.get_num_threads(), "grad_steps_per_s": rates}))


if __name__ == "__main__":
    main()
