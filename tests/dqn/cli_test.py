#!/usr/bin/python3
"""pendulum-dqn end to end: train writes a complete run folder, eval prints the protocol's score
and a trajectory, the Python reader's greedy actions equal the C++ ones, resume refuses a finished
run, bench prints one JSON line, bad input fails with a clear message."""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

ap = argparse.ArgumentParser()
ap.add_argument("--bin", required=True)
ap.add_argument("--source", required=True)
ap.add_argument("--python-proto", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(*args, expect=0):
    p = subprocess.run([a.bin, *args], capture_output=True, text=True, timeout=120 * TIME_SCALE)
    if p.returncode != expect:
        print(p.stdout, p.stderr, file=sys.stderr)
    check(p.returncode == expect, f"exit {expect}: pendulum-dqn {' '.join(args)}")
    return p


shutil.rmtree(a.work, ignore_errors=True)
os.makedirs(a.work)
tiny = os.path.join(a.source, "tests", "dqn", "data", "tiny.yaml")
rd = os.path.join(a.work, "run")

run("train", "--config", tiny, "--run-dir", rd, "--set", "dqn.total_timesteps=2000")
for f in ("config.yaml", "learning.csv", "inference.csv", "best.pb", "last.pb", "train.log", "summary.json"):
    check(os.path.exists(os.path.join(rd, f)), f"run folder has {f}")
summary = json.load(open(os.path.join(rd, "summary.json")))
for k in ("best_score", "best_step", "total_steps", "wall_s", "episodes"):
    check(k in summary, f"summary.json has {k}")
check(summary["total_steps"] == 2000, "summary total_steps = 2000")
with open(os.path.join(rd, "learning.csv")) as f:
    rows = list(csv.DictReader(f))
check(list(rows[0].keys()) == ["episode", "return", "length", "cumulative_steps", "wall_s", "epsilon"],
      "learning.csv header")
check(int(rows[-1]["cumulative_steps"]) == 2000, "learning.csv ends at 2000 steps")
# tiny.yaml: 200-step episodes, so the -400 penalty is -2 once normalised.
check(all(-3.0 <= float(r["return"]) <= 1.0 for r in rows), "learning.csv returns are normalised")
with open(os.path.join(rd, "inference.csv")) as f:
    inf = list(csv.DictReader(f))
check(list(inf[0].keys()) == ["train_step", "episode_index", "theta0", "return", "length"], "inference.csv header")
check(sorted({int(r["train_step"]) for r in inf}) == [1000, 2000], "evaluations at 1000 and 2000 steps")
check(abs(float(inf[0]["theta0"]) - 0.17453292) < 1e-6, "first evaluation start is +10 deg in rad")
best_from_csv = max(sum(float(r["return"]) for r in inf if r["train_step"] == s) / 2 for s in ("1000", "2000"))
check(abs(best_from_csv - summary["best_score"]) < 1e-6, "best_score is the best mean of inference.csv")

# eval: the protocol's score equals the one recorded for best.pb, and a trajectory.
best = os.path.join(rd, "best.pb")
traj = os.path.join(a.work, "traj.csv")
p = run("eval", "--checkpoint", best, "--json", "--trajectory", traj)
ev = json.loads(p.stdout)
check(abs(ev["score"] - summary["best_score"]) < 1e-8, "eval score of best.pb equals best_score")
check(len(summary["best_rest_returns"]) == 5 and summary["best_swings_up_from_rest"] == ev["swings_up_from_rest"]
      and all(abs(x - y) < 1e-8 for x, y in zip(summary["best_rest_returns"], ev["rest_returns"])),
      "summary.json's rest check of best.pb is eval's")
with open(traj) as f:
    header = f.readline().strip()
check(header == "episode_index,theta0,step,t,x,xdot,theta,thetadot,action,voltage,reward", "trajectory header")
p = run("eval", "--checkpoint", best, "--theta0-deg", "0,5,170")
# The header, three episodes, the score and what the policy does from rest.
check("score" in p.stdout and p.stdout.count("\n") == 6 and "from rest" in p.stdout,
      "eval with custom start angles prints 3 episodes")

# The Python reader's greedy actions equal the C++ ones along the recorded trajectory.
py = subprocess.run(["/usr/bin/python3", os.path.join(a.source, "scripts", "dqn_checkpoint.py"), best,
                     "--proto-dir", a.python_proto, "--trajectory", traj], capture_output=True, text=True)
print(py.stdout, py.stderr)
check(py.returncode == 0 and " 0 differ" in py.stdout, "python greedy actions match C++")

# An observation history (dqn.observation_history = 3): the checkpoint says so, the Python reader
# stacks the recorded states as the C++ policy does (and a reader that ignores the history does
# not), and the robustness grid's nominal plant scores what eval scores (a reset per episode).
def train_eval_reread(name, sets, kind, reader_says):
    """Trains tiny.yaml with `sets`; eval of best.pb reproduces best_score and the Python reader
    picks the C++ actions along eval's trajectory. Returns (best.pb, trajectory, eval's JSON)."""
    rd = os.path.join(a.work, name)
    run("train", "--config", tiny, "--run-dir", rd, "--set", "dqn.total_timesteps=2000", *sets)
    best_pb, traj_csv = os.path.join(rd, "best.pb"), os.path.join(a.work, f"traj-{name}.csv")
    ev = json.loads(run("eval", "--checkpoint", best_pb, "--json", "--trajectory", traj_csv).stdout)
    check(abs(ev["score"] - json.load(open(os.path.join(rd, "summary.json")))["best_score"]) < 1e-8,
          f"eval score of a {kind} checkpoint equals its best_score")
    py = subprocess.run(["/usr/bin/python3", os.path.join(a.source, "scripts", "dqn_checkpoint.py"), best_pb,
                         "--proto-dir", a.python_proto, "--trajectory", traj_csv], capture_output=True, text=True)
    print(py.stdout, py.stderr)
    check(py.returncode == 0 and " 0 differ" in py.stdout and reader_says in py.stdout,
          f"python greedy actions of a {kind} checkpoint match C++")
    return best_pb, traj_csv, ev


best_h, traj_h, ev_h = train_eval_reread("run-history", ["--set", "dqn.observation_history=3"], "history",
                                         "the last 3 observations")
sys.path.insert(0, os.path.join(a.source, "scripts"))
import dqn_checkpoint  # noqa: E402
pol = dqn_checkpoint.load(best_h, a.python_proto)
check(pol.history == 3 and pol.sizes[0] == 15, "the reader sees 3 stacked observations (15 inputs)")
pol.stack = lambda recent: np.concatenate([np.asarray(list(recent)[0], dtype=np.float32)] * 3)  # current only
_, naive_bad, _ = dqn_checkpoint.compare_trajectory(pol, traj_h)
check(naive_bad > 0, f"a reader that repeats the current observation differs ({naive_bad} actions): the test can fail")
rob = os.path.join(a.work, "rob-history")
run("robustness", "--checkpoint", best_h, "--out", rob)
with open(os.path.join(rob, "robustness.csv")) as f:
    nominal = next(r for r in csv.DictReader(f) if r["group"] == "nominal")
check(abs(float(nominal["score"]) - ev_h["score"]) < 1e-6, "robustness nominal score of a history checkpoint = eval's")

# The last action in the input (dqn.observe_last_action, with a history of 2): the checkpoint says
# so, the Python reader rebuilds each input from the recorded states and actions as the C++ policy
# does, eval reproduces best_score through the tool, and a reader that puts 0 V as every last
# action differs (so the comparison sees the actions).
best_a, traj_a, ev_a = train_eval_reread(
    "run-last-action", ["--set", "dqn.observation_history=2", "--set", "dqn.observe_last_action=true"], "last-action",
    "each with the last action")
ra = os.path.dirname(best_a)
pol = dqn_checkpoint.load(best_a, a.python_proto)
check(pol.last_action and pol.history == 2 and pol.sizes[0] == 12, "the reader sees 2 slots of 6 inputs")
names = list(pol.message.observation.names)
check(names[5] == "last_action" and names[11] == "last_action[t-1]" and len(names) == 12, f"input names {names}")
slot = pol.slot
pol.slot = lambda obs, action_before=1: slot(obs, 1)  # 0 V as every last action
_, naive_bad, _ = dqn_checkpoint.compare_trajectory(pol, traj_a)
check(naive_bad > 0, f"a reader that ignores the last actions differs ({naive_bad} actions): the test can fail")
# An ensemble (--checkpoint repeated): best.pb and last.pb of the same run act together; networks
# of different input layouts are refused, naming the file.
traj_e = os.path.join(a.work, "traj-ensemble.csv")
p = run("eval", "--checkpoint", best_a, "--checkpoint", os.path.join(ra, "last.pb"), "--trajectory", traj_e)
check("ensemble of 2 checkpoints" in p.stdout, "eval of an ensemble says so")
# The Python reader's ensemble picks the C++ ensemble's actions; one member alone does not.
ens = dqn_checkpoint.load_ensemble([best_a, os.path.join(ra, "last.pb")], a.python_proto)
_, ens_bad, _ = dqn_checkpoint.compare_trajectory(ens, traj_e)
_, member_bad, _ = dqn_checkpoint.compare_trajectory(dqn_checkpoint.load(best_a, a.python_proto), traj_e)
check(ens_bad == 0 and member_bad > 0, f"python ensemble = C++ ensemble (one member alone differs in {member_bad})")
# Three members: the sum is in the given order (float addition is not associative), as in C++.
traj_e3 = os.path.join(a.work, "traj-ensemble3.csv")
run("eval", "--checkpoint", os.path.join(ra, "last.pb"), "--checkpoint", best_a, "--checkpoint", best_a,
    "--trajectory", traj_e3)
ens3 = dqn_checkpoint.load_ensemble([os.path.join(ra, "last.pb"), best_a, best_a], a.python_proto)
_, ens3_bad, ens3_ties = dqn_checkpoint.compare_trajectory(ens3, traj_e3, tie=0.0)
check(ens3_bad == 0, "python ensemble of three = C++ ensemble of three, to the bit")
rob_e = os.path.join(a.work, "rob-ensemble")
run("robustness", "--checkpoint", best_a, "--checkpoint", os.path.join(ra, "last.pb"), "--out", rob_e)
rob_md = open(os.path.join(rob_e, "robustness.md")).read()
check("ensemble of" in rob_md, "the ensemble's report names its files")
check("from rest (x = 0" in rob_md, "the report says what the policy does from rest")
p = run("eval", "--checkpoint", best_a, "--checkpoint", best, expect=2)
check("an ensemble needs networks of one layout" in p.stderr and "best.pb" in p.stderr,
      "an ensemble of two input layouts is refused naming the file")
# The start from rest, on two committed policies of the robustness report (seed 4 of the 256x256
# recipe answers 0 V at rest, seed 6 swings up): eval's rest_returns are episodes from exact rest,
# +-1 encoder count and +-1 cm without noise, the first of them eval's own episode from theta0 = 0
# without noise; the flag is "every return >= 0.1"; the table, run and the Python reader agree.
rest_policies = {}
for seed, starts in ((4, False), (6, True)):
    name = f"fast-rand-hist16-act-{'selrest' if starts else 'sel'}-lr3e4-net256-600k-s{seed}"
    pb = rest_policies[starts] = os.path.join(a.source, "docs", "results", "robustness", name, "best.pb")
    rest_csv = os.path.join(a.work, f"rest-{seed}.csv")
    ev_r = json.loads(run("eval", "--checkpoint", pb, "--json").stdout)
    ev_0 = json.loads(run("eval", "--checkpoint", pb, "--json", "--theta0-deg", "0", "--trajectory", rest_csv,
                          "--set", "task.measurement_noise_sigma_theta=0").stdout)
    r = ev_r["rest_returns"]
    check(len(r) == 5 and r[0] == ev_0["episodes"][0]["return"], f"seed {seed}: the rest check's first episode is eval's")
    check(ev_r["swings_up_from_rest"] is starts and all(x >= 0.1 for x in r) is starts,
          f"seed {seed}: swings_up_from_rest = {starts}, returns {r}")
    with open(rest_csv) as f:
        steps = [row for row in csv.DictReader(f) if int(row["step"]) > 0]
    still = all(float(row[k]) == 0.0 for row in steps for k in ("x", "xdot", "theta", "thetadot", "voltage"))
    check(still is not starts and len(steps) == 800, f"seed {seed}: from exact rest it {'moves' if starts else 'never moves'}")
    check(("does not swing up" in run("eval", "--checkpoint", pb).stdout) is not starts,
          f"seed {seed}: eval's table says so")
    p = run("run", "--checkpoint", pb, "--episodes", "1")
    check(("does not swing up" in p.stderr) is not starts, f"seed {seed}: run warns exactly when it does not swing up")
    check(dqn_checkpoint.starts_from_rest(dqn_checkpoint.load(pb, a.python_proto)) is starts,
          f"seed {seed}: the Python reader's greedy action at exact rest agrees")
# An ensemble of the two swings up from rest (C++ and the Python reader).
ev_e = json.loads(run("eval", "--checkpoint", rest_policies[False], "--checkpoint", rest_policies[True], "--json").stdout)
check(ev_e["swings_up_from_rest"] and dqn_checkpoint.starts_from_rest(
    dqn_checkpoint.load_ensemble([rest_policies[False], rest_policies[True]], a.python_proto)),
      "the ensemble of the two swings up from rest, in C++ and in Python")
p = run("train", "--config", tiny, "--run-dir", os.path.join(a.work, "no-eval"), "--set", "dqn.total_timesteps=500",
        "--set", "eval.every_steps=0")
check(not os.path.exists(os.path.join(a.work, "no-eval", "best.pb")) and "best.pb:" not in p.stdout,
      "a run without evaluations (no best.pb) ends normally")

p = run("train", "--config", tiny, "--run-dir", os.path.join(a.work, "bad-a"), "--set", "dqn.observe_last_action=maybe",
        expect=2)
check("dqn.observe_last_action" in p.stderr, "a non-boolean observe_last_action is refused naming the key")

p = run("train", "--config", tiny, "--run-dir", os.path.join(a.work, "bad-h"), "--set", "dqn.observation_history=0",
        expect=2)
check("dqn.observation_history" in p.stderr, "observation_history 0 is refused naming the key")

# The plot script draws the run over the authors' curves.
png = os.path.join(a.work, "curves.png")
pl = subprocess.run(["/usr/bin/python3", os.path.join(a.source, "scripts", "plot_dqn.py"), rd, "--out", png],
                    capture_output=True, text=True)
print(pl.stdout, pl.stderr)
check(pl.returncode == 0 and os.path.getsize(png) > 10000, "plot_dqn.py writes a PNG")

# Resume of a finished run, bad config, bad checkpoint: clear errors, no crash.
p = run("train", "--resume", rd, expect=2)
check("the run is complete" in p.stderr and "--set dqn.total_timesteps=N" in p.stderr,
      "resuming a finished run is refused, saying how to extend it")
p = run("train", "--config", tiny, "--run-dir", os.path.join(a.work, "bad"), "--set", "dqn.gama=0.9", expect=2)
check("--set dqn.gama=0.9 (command line)" in p.stderr and "did you mean 'dqn.gamma'?" in p.stderr,
      "an unknown key given with --set is blamed on the command line, with the nearest key")
p = run("eval", "--checkpoint", os.path.join(rd, "learning.csv"), expect=2)
check("learning.csv" in p.stderr, "a non-checkpoint is refused with its name")
p = run("train", "--config", tiny, "--run-dir", os.path.join(a.work, "r2"), "--env", "bogus://x", expect=2)
check("bogus://x" in p.stderr, "a bad --env is refused with its value")

# bench: one JSON line with the promised fields.
p = run("bench", "--seconds", "0.2", "--batch", "64")
b = json.loads(p.stdout)
check(b["grad_steps_per_s"]["64"] > 0 and b["greedy_actions_per_s"] > 0 and b["gemm_gflops"]["1"] > 0,
      "bench JSON has rates")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
