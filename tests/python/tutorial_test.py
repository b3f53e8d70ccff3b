#!/usr/bin/python3
"""ctest: the tutorial's agent (docs/examples/sarsa_lambda_agent.py) on a reduced budget against
a lockstep twin must beat the random policy by MARGIN in the paper's score (mean normalised
return of the greedy episodes from +10 ... -10 degrees).

Margin measured over seeds 1-3 at 60 episodes (docs/tutorial-python.md): final - random was
0.64, 0.55 and 0.59; the test asks for 0.40.

usage: tutorial_test.py DAEMON CONFIG AGENT WORKDIR
"""
import json
import os
import subprocess
import sys

from daemon import Daemon  # noqa: E402

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

MARGIN = 0.40
EPISODES = 60

daemon, config, agent, work = sys.argv[1:5]
os.makedirs(work, exist_ok=True)
result = os.path.join(work, "tutorial.json")
with Daemon(daemon, config) as d:
    subprocess.run([sys.executable, agent, "--endpoint", d.control, "--episodes", str(EPISODES),
                    "--eval-every", "20", "--seed", "1", "--json", result], check=True, timeout=900 * TIME_SCALE)
    assert d.stop() == 0
r = json.load(open(result))
print(f"random {r['random_score']:+.3f}, trained {r['final_score']:+.3f} after {r['steps']} steps "
      f"({r['wall_s']:.0f} s); margin {r['final_score'] - r['random_score']:.3f} (required {MARGIN})")
assert r["final_score"] - r["random_score"] >= MARGIN
assert r["final_score"] > 0.0, "no better than holding 0 V"
