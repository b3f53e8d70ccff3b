#!/usr/bin/python3
"""The programs as a user meets them: one exit-code convention (0 ok, 1 runtime failure, 2 usage
or configuration error, 130 interrupted) and error messages that blame the right thing (the
command line for a --set value, the file for the file's keys, with "did you mean"; folders that
are not runs or checkpoints; finished runs with how to extend them; malformed endpoints; who
holds the daemon's lease)."""
import argparse
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time

ap = argparse.ArgumentParser()
for name in ("dqn", "qlearn", "baseline", "sim", "lli", "sysid", "safe-pins"):
    ap.add_argument(f"--{name}")
ap.add_argument("--source", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()
sys.path.insert(0, os.path.join(a.source, "tests", "python"))
from daemon import Daemon  # noqa: E402

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

failures = []
root = a.source
cfg = lambda *p: os.path.join(root, *p)  # noqa: E731
shutil.rmtree(a.work, ignore_errors=True)
os.makedirs(a.work)
work = lambda *p: os.path.join(a.work, *p)  # noqa: E731


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def run(binary, *args, expect, contains=(), absent=(), first=None, timeout=120 * TIME_SCALE):
    """`first`: what the first line of the output must begin with (the message a user reads)."""
    p = subprocess.run([binary, *args], capture_output=True, text=True, timeout=timeout)
    text = p.stdout + p.stderr
    what = f"{os.path.basename(binary)} {' '.join(args)}"
    ok = p.returncode == expect and all(c in text for c in contains) and not any(c in text for c in absent)
    ok = ok and (first is None or text.startswith(first))
    if not ok:
        print(f"--- exit {p.returncode}, output:\n{text[-1500:]}", file=sys.stderr)
    check(ok, f"exit {expect}{', says ' + ' / '.join(map(repr, contains)) if contains else ''}"
          f"{', first ' + repr(first) if first else ''}"
          f"{', not ' + ' / '.join(map(repr, absent)) if absent else ''}: {what}")
    return p


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


tiny = cfg("tests", "dqn", "data", "tiny.yaml")
typo = work("typo.yaml")
with open(tiny) as f, open(typo, "w") as g:
    g.write(f.read().replace("  batch_size: 64", "  batch_size: 64\n  learnig_rate: 1.0e-3"))
nobody = f"tcp://127.0.0.1:{free_port()}"  # nothing listens there

# ---- Every program: --help 0, unknown option 2, unknown subcommand 2 (with "did you mean").
programs = {"dqn": ["train", "eval", "run", "robustness", "bench"], "qlearn": ["train", "eval", "robustness", "bench"],
            "baseline": ["eval", "bench"], "sim": ["rollout", "replay"], "lli": ["bench", "keygen"],
            "sysid": ["record", "run", "fit"], "safe_pins": []}
for name, subs in programs.items():
    binary = getattr(a, name)
    if not binary:
        continue
    run(binary, "--help", expect=0, contains=["Example:"])
    for sub in subs:
        run(binary, sub, "--help", expect=0, contains=["Example:"])
    # (a subcommand without a required option, so that the unknown one is what is reported)
    sub = {"lli": [], "safe_pins": [], "sim": ["rollout"], "sysid": ["fit", tiny]}.get(name, ["bench"])
    run(binary, *sub, "--bogus-option", expect=2, contains=["--bogus-option"])
    prog = f"pendulum-{name}"
    if subs and name != "lli":
        run(binary, expect=2, first=f"{prog}: a subcommand is required ({', '.join(subs)})")
    if subs:
        # A mistyped subcommand: our message alone, first, with the list and "did you mean";
        # not CLI11's "A subcommand is required" / "not expected" before it.
        for word, guess in [(subs[0][:-1] + subs[0][-1] * 2, subs[0]), ("bogus", None)]:
            run(binary, word, expect=2, first=f"{prog}: '{word}' is not a subcommand ({', '.join(subs)})",
                contains=[f"did you mean '{guess}'?"] if guess else [],
                absent=["subcommand is required", "not expected", "did you mean"] if not guess else
                ["subcommand is required", "not expected"])
run(a.dqn, "trian", expect=2, first="pendulum-dqn: 'trian' is not a subcommand", contains=["did you mean 'train'?"])
run(a.qlearn, "evl", expect=2, first="pendulum-qlearn: 'evl' is not a subcommand", contains=["did you mean 'eval'?"])
run(a.sim, "rolout", expect=2, first="pendulum-sim: 'rolout' is not a subcommand", contains=["did you mean 'rollout'?"])

# ---- A wrong --set blames the command line, a wrong file key blames the file; did you mean.
run(a.dqn, "train", "--config", tiny, "--run-dir", work("d1"), "--set", "dqn.learnig_rate=1e-3", expect=2,
    contains=["--set dqn.learnig_rate=1e-3 (command line)", "did you mean 'dqn.learning_rate'?"],
    absent=["tiny.yaml"])
run(a.dqn, "train", "--config", tiny, "--run-dir", work("d2"), "--set", "model.U=abc", expect=2,
    contains=["--set model.U=abc (command line)", "'model.U'", "wrong type"], absent=["tiny.yaml"])
run(a.dqn, "train", "--config", tiny, "--run-dir", work("d3"), "--set", "nosuch.key=1", expect=2,
    contains=["--set nosuch.key=1"], absent=["tiny.yaml"])
run(a.dqn, "train", "--config", typo, "--run-dir", work("d4"), expect=2,
    contains=["typo.yaml: unknown key(s) 'dqn.learnig_rate' (did you mean 'dqn.learning_rate'?)"])
q10 = cfg("config", "qlearning-10bins.yaml")
run(a.qlearn, "train", "--config", q10, "--run-dir", work("q1"), "--set", "qlearning.epsilonmin=0.1", expect=2,
    contains=["--set qlearning.epsilonmin=0.1 (command line)", "did you mean 'qlearning.epsilon_min'?"],
    absent=["qlearning-10bins.yaml"])
run(a.baseline, "eval", "--config", cfg("config", "baseline.yaml"), "--set", "eval.episods=3", expect=2,
    contains=["--set eval.episods=3 (command line)", "did you mean 'eval.episodes'?"])
run(a.sim, "rollout", "--set", "U=abc", expect=2, contains=["'abc' is not a number"])
run(a.sim, "rollout", "--set", "Uu=1", expect=2, contains=["no parameter 'Uu'", "f_c"])
if a.lli:
    lli_sim = cfg("config", "lli-sim.yaml")
    run(a.lli, "--config", lli_sim, "--mode", "realtime", expect=2,
        contains=["--mode realtime (command line)", "'mode'"], absent=["lli-sim.yaml"])
    run(a.lli, "--config", lli_sim, "--set", "lease.timeout=3", expect=2,
        contains=["--set lease.timeout=3 (command line)", "did you mean 'lease.timeout_ms'?"])
    run(a.lli, "--config", lli_sim, "--control", "18030", expect=2,
        contains=["'18030' is not an endpoint", "tcp://ADDRESS:PORT"], absent=["loopback"])
    run(a.lli, "--config", lli_sim, "--control", "tcp://127.0.0.1:99999", expect=2, contains=["1 .. 65535"])
    run(a.lli, expect=2, contains=["--config FILE is required"])
    # A port that is taken: a runtime failure, 1.
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        run(a.lli, "--config", lli_sim, "--control", f"tcp://127.0.0.1:{taken.getsockname()[1]}",
            "--telemetry", "tcp://127.0.0.1:*", expect=1, contains=["cannot bind the control socket"])

# ---- pendulum-sysid: input errors 2 (named), no daemon 1.
if a.sysid:
    run(a.sysid, "run", "--endpoint", nobody, "--out", work("s1"), "--voltages", "4,abc", expect=2,
        contains=["--voltages: 'abc' is not a positive number of volts"])
    run(a.sysid, "run", "--endpoint", nobody, "--out", work("s1"), "--experiments", "swing,cart_step", expect=2,
        contains=["unknown experiment 'cart_step'", "swing, cart_steps"], absent=["no reply"])
    run(a.sysid, "run", "--endpoint", nobody, "--out", work("s1"), "--timeout-ms", "300", expect=1,
        contains=["pendulum-sysid: the daemon:", "no reply from pendulum-lli"])
    run(a.sysid, "record", "--endpoint", nobody, "--out", work("s1.csv"), "--timeout-ms", "300", expect=1,
        contains=["no reply from pendulum-lli"])
    run(a.sysid, "fit", work("no-such-recording.csv"), expect=2, contains=["no-such-recording.csv"])
    run(a.sysid, "fit", tiny, expect=2, contains=["tiny.yaml: not a pendulum-sysid recording"])
    initial = work("initial.yaml")
    with open(initial, "w") as f:
        f.write("model:\n  omgea: 4.9\n")
    run(a.sysid, "fit", tiny, "--initial", initial, expect=2,
        contains=["initial.yaml: unknown key(s) 'model.omgea' (did you mean 'model.omega'?)"])

# ---- pendulum-lli-safe-pins: no pins for a twin 0, the rig's pins printed 0, pins it cannot drive 1.
if a.safe_pins:
    run(a.safe_pins, "--config", cfg("config", "lli-sim.yaml"), expect=0, contains=["no motor pins"])
    run(a.safe_pins, "--config", cfg("config", "lli-rig.yaml"), "--print", expect=0, contains=["enable", "direction"])
    run(a.safe_pins, "--config", expect=2, contains=["--config"])
    unusable = work("rig-without-pins.yaml")
    os.makedirs(work("no-pwm"))
    with open(unusable, "w") as f:
        f.write(f"backend: rig\nrig:\n  hardware: gpio\n  pins:\n    chip: no-such-gpiochip\n"
                f"  pwm:\n    sysfs_root: {work('no-pwm')}\n")
    run(a.safe_pins, "--config", unusable, expect=1,
        contains=["cannot open no-such-gpiochip", "FAILED: check the motor by hand"])

# ---- Runtime failures (no daemon there): 1, for every agent.
short = ["--set", "env.timeout_ms=300"]
run(a.dqn, "train", "--config", tiny, "--run-dir", work("d5"), "--env", nobody, *short, expect=1,
    contains=["no reply from pendulum-lli"])
run(a.qlearn, "train", "--config", q10, "--run-dir", work("q2"), "--env", nobody, *short, expect=1,
    contains=["no reply from pendulum-lli"])
run(a.baseline, "eval", "--config", cfg("config", "baseline.yaml"), "--env", nobody, *short, expect=1,
    contains=["no reply from pendulum-lli"])
run(a.sim, "replay", cfg("tests", "data", "reference", "sim", "frictionless_random.csv"), "--integrator",
    "dormand-prince", "--tolerance", "1e-300", "-o", work("replay.csv"), expect=1, contains=["exceeds the tolerance"])

# ---- Run folders and checkpoints: say what the folder is and what to do.
done = work("done")
run(a.dqn, "train", "--config", tiny, "--run-dir", done, "--set", "dqn.total_timesteps=600", expect=0)
run(a.dqn, "train", "--config", tiny, "--run-dir", done, expect=2,
    contains=["already holds a complete run", f"--resume {done}", "dqn.total_timesteps=N"])
run(a.dqn, "train", "--resume", done, expect=2,
    contains=["the run is complete", f"pendulum-dqn train --resume {done} --set dqn.total_timesteps=N",
              "another --run-dir"])
run(a.dqn, "train", "--resume", done, "--set", "dqn.total_timesteps=800", expect=0)
# A run that has all its steps but lost its summary (killed between the last checkpoint and the
# summary) is finished by --resume, not refused: the same summary, no further step.
def resume_without_summary(binary, run_dir, keys):
    with open(os.path.join(run_dir, "summary.json")) as f:
        before = json.load(f)
    os.remove(os.path.join(run_dir, "summary.json"))
    run(binary, "train", "--resume", run_dir, expect=0)
    with open(os.path.join(run_dir, "summary.json")) as f:
        after = json.load(f)
    check(all(after[k] == before[k] for k in keys),
          f"{os.path.basename(binary)}: --resume of a run without its summary writes the same summary")


resume_without_summary(a.dqn, done, ("total_steps", "episodes", "best_score", "evaluations"))
os.makedirs(work("not-a-run"))
run(a.dqn, "train", "--resume", work("not-a-run"), expect=2, contains=["not a run folder"],
    absent=["config.yaml: cannot read"])
run(a.dqn, "train", "--resume", work("no-such-folder"), expect=2, contains=["no such folder"])
run(a.dqn, "eval", "--checkpoint", done, expect=2, contains=["a folder, not a checkpoint", "best.pb"])
open(work("empty.pb"), "w").close()
run(a.dqn, "eval", "--checkpoint", work("empty.pb"), expect=2, contains=["empty file"], absent=["version 0"])
run(a.dqn, "eval", "--checkpoint", tiny, expect=2, contains=["tiny.yaml"], absent=["version 0"])
qdone = work("qdone")
run(a.qlearn, "train", "--config", q10, "--run-dir", qdone, "--set", "qlearning.episodes=3", expect=0)
run(a.qlearn, "train", "--resume", qdone, expect=2,
    contains=["is complete", f"--resume {qdone} --set qlearning.episodes=N"])
resume_without_summary(a.qlearn, qdone, ("total_steps", "episodes", "best_score", "final_score"))
run(a.qlearn, "train", "--resume", work("not-a-run"), expect=2, contains=["not a resumable run folder"])

# ---- pendulum-baseline prints the start angles in degrees, as pendulum-dqn eval does.
p = run(a.baseline, "eval", "--config", cfg("config", "baseline.yaml"), expect=0, contains=["°"])
check(" rad " not in p.stdout, "pendulum-baseline: no start angle in radians")

# ---- Interrupted: 130 (Q-learning; pendulum-dqn has its own test through the daemon).
qlong = work("qlong")
proc = subprocess.Popen([a.qlearn, "train", "--config", q10, "--run-dir", qlong, "--set", "qlearning.episodes=1e9",
                         "--set", "qlearning.total_steps=0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
deadline = time.monotonic() + 60 * TIME_SCALE
while not os.path.exists(os.path.join(qlong, "train.log")) and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(0.5)
proc.send_signal(signal.SIGINT)
out, err = proc.communicate(timeout=120 * TIME_SCALE)
check(proc.returncode == 130, f"pendulum-qlearn train: Ctrl-C gives 130 (got {proc.returncode}: {err[-300:]})")

# ---- The daemon: localhost accepted; BUSY names the holder and says one may observe.
if a.lli:
    port = free_port()
    with Daemon(a.lli, cfg("config", "lli-sim.yaml")) as daemon:
        holder_dir = work("holder-run")
        holder = subprocess.Popen([a.dqn, "train", "--config", tiny, "--run-dir", holder_dir, "--env", daemon.control,
                                   "--set", "dqn.total_timesteps=100000000", "--set", "eval.every_steps=0"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60 * TIME_SCALE
        learning = os.path.join(holder_dir, "learning.csv")
        while time.monotonic() < deadline and not (os.path.exists(learning) and open(learning).read().count("\n") > 2):
            time.sleep(0.05)
        run(a.dqn, "eval", "--checkpoint", os.path.join(done, "last.pb"), "--env", daemon.control, expect=1,
            contains=["held by 'pendulum-dqn train holder-run'", "You may observe"])
        run(a.baseline, "eval", "--config", cfg("config", "baseline.yaml"), "--env", daemon.control, expect=1,
            contains=["held by 'pendulum-dqn train holder-run'"])
        holder.send_signal(signal.SIGINT)
        holder.communicate(timeout=120 * TIME_SCALE)
        check(holder.returncode == 130, f"the lease holder stops with 130 (got {holder.returncode})")
    # pendulum-sysid run: Ctrl-C ends the experiment at its next period, 130, the lease released.
    if a.sysid:
        with Daemon(a.lli, cfg("config", "lli-sim.yaml")) as daemon:
            out_dir = work("sysid-interrupted")
            proc = subprocess.Popen([a.sysid, "run", "--endpoint", daemon.control, "--out", out_dir,
                                     "--experiments", "swing", "--swing-seconds", "1e6"],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            swing = os.path.join(out_dir, "swing.csv")
            deadline = time.monotonic() + 60 * TIME_SCALE
            while not os.path.exists(swing) and time.monotonic() < deadline and proc.poll() is None:
                time.sleep(0.05)
            time.sleep(0.5)
            proc.send_signal(signal.SIGINT)
            try:
                out, err = proc.communicate(timeout=20 * TIME_SCALE)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, err = proc.communicate()
            check(proc.returncode == 130 and "interrupted" in err,
                  f"pendulum-sysid run: Ctrl-C gives 130 within 20 s (got {proc.returncode}: {err[-300:]})")
            rows = sum(1 for line in open(swing) if line[:1].isdigit()) if os.path.exists(swing) else 0
            check(rows > 10, f"pendulum-sysid run: the interrupted recording keeps its rows ({rows})")
            run(a.baseline, "eval", "--config", cfg("config", "baseline.yaml"), "--env", daemon.control,
                "--set", "eval.episodes=1", expect=0)  # the lease is free again at once
    ready = work("ready")
    d = subprocess.Popen([a.lli, "--config", cfg("config", "lli-sim.yaml"), "--control", f"tcp://localhost:{port}",
                          "--telemetry", "tcp://localhost:*", "--ready-file", ready, "--log-level", "warn"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30 * TIME_SCALE
    while not os.path.exists(ready) and d.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    check(os.path.exists(ready) and f"127.0.0.1:{port}" in open(ready).read(),
          "pendulum-lli --control tcp://localhost:PORT binds 127.0.0.1:PORT")
    if os.path.exists(ready):
        run(a.dqn, "eval", "--checkpoint", os.path.join(done, "last.pb"), "--env", f"tcp://localhost:{port}",
            "--theta0-deg", "10", expect=0, contains=["score"])
    d.send_signal(signal.SIGTERM)
    d.communicate(timeout=30 * TIME_SCALE)
    check(d.returncode == 0, f"pendulum-lli: SIGTERM is its normal stop, 0 (got {d.returncode})")

# ---- --version names the program, the version and the commit it was built from (one of the
# source's commits, or "unknown" outside a git checkout); run folders record the same.
def built_from(version):
    commit = version.split("+", 1)[-1].removesuffix("-dirty")
    if commit == "unknown":
        return subprocess.run(["git", "-C", a.source, "rev-parse", "HEAD"], capture_output=True).returncode != 0
    return subprocess.run(["git", "-C", a.source, "merge-base", "--is-ancestor", commit, "HEAD"],
                          capture_output=True).returncode == 0


versions = {}
for name in ("dqn", "qlearn", "baseline", "lli", "sysid"):
    binary = getattr(a, name)
    if binary:
        p = run(binary, "--version", expect=0)
        versions[name] = p.stdout.strip().removeprefix(f"pendulum-{name} ")
        check(re.fullmatch(r"pendulum-" + name + r" \d+\.\d+\.\d+\+[0-9a-z]+(-dirty)?", p.stdout.strip()) is not None
              and built_from(versions[name]),
              f"pendulum-{name} --version: the program, the version and a commit of the source ({p.stdout.strip()!r})")
with open(os.path.join(done, "summary.json")) as f:
    recorded = json.load(f).get("program_version", "")
check(recorded == versions.get("dqn"), f"summary.json records the version of the program that wrote it ({recorded!r})")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
