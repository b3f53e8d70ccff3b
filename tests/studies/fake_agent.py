#!/usr/bin/python3
"""Stands in for pendulum-dqn / pendulum-qlearn in the study tests: the same CLI and run-folder
contract, no learning. best_score = 0.05 * model.U + 0.001 * seed, so each job's result is known.

  fake_agent.py train --config F --run-dir D [--set k=v ...] [--env E]
--set fake.fail=true exits 3 after writing a partial folder (no summary.json).
--set fake.sleep=S waits S seconds before finishing; SIGTERM then ends it (exit 143).
Every invocation appends "<run-dir>" to $FAKE_AGENT_LOG when that is set (and "SIGTERM <run-dir>"
when it is stopped).
"""
import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

ap = argparse.ArgumentParser()
ap.add_argument("command", choices=["train", "eval"])
ap.add_argument("--config", required=True)
ap.add_argument("--run-dir", required=True)
ap.add_argument("--set", action="append", default=[])
ap.add_argument("--env")
a = ap.parse_args()
sets = dict(s.split("=", 1) for s in a.set)
if not Path(a.config).is_file():
    sys.exit(f"fake_agent: {a.config}: no such config")
if os.environ.get("FAKE_AGENT_LOG"):
    with open(os.environ["FAKE_AGENT_LOG"], "a") as f:
        f.write(a.run_dir + "\n")
run = Path(a.run_dir)
if run.exists():
    sys.exit(f"fake_agent: {run} exists (the real agents refuse to overwrite a run too)")
run.mkdir(parents=True)
U = float(sets.get("model.U", 12))
seed = int(sets.get("seed", 1))
steps = int(sets.get("dqn.total_timesteps", 20000))
score = 0.05 * U + 0.001 * seed
with open(run / "learning.csv", "w") as f:
    f.write("episode,return,length,cumulative_steps,wall_s,epsilon\n")
    for e in range(steps // 800):
        f.write(f"{e},{score * e / max(1, steps // 800 - 1):.6f},800,{800 * (e + 1)},{0.01 * e},0.178\n")
with open(run / "inference.csv", "w") as f:
    f.write("train_step,episode_index,theta0,return,length\n")
    for k in range(1, steps // 5000 + 1):
        for i in range(10):
            theta0 = 0.17453292519943295 * (1 - 2 * i / 9)
            f.write(f"{5000 * k},{i},{theta0},{score * k / (steps // 5000) - 0.001 * i},800\n")
if "fake.sleep" in sets:
    def on_term(*_):
        with open(os.environ["FAKE_AGENT_LOG"], "a") as f:
            f.write(f"SIGTERM:{a.run_dir}\n")
        sys.exit(143)
    signal.signal(signal.SIGTERM, on_term)
    time.sleep(float(sets["fake.sleep"]))
if sets.get("fake.fail") == "true":
    sys.exit(3)
(run / "summary.json").write_text(json.dumps({
    "best_score": score, "best_step": steps, "total_steps": steps, "wall_s": 1.5,
    "episodes": steps // 800}))
