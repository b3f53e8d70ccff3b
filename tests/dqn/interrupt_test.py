#!/usr/bin/python3
"""Ctrl-C during `pendulum-dqn train --env tcp://...` against pendulum-lli's lockstep twin, at
several moments (the first instants, inside the first second, later), each followed by --resume,
ends in exactly the run an uninterrupted training gives: the same learning curve (every column but
wall_s), the same evaluations, the same final networks, optimiser, replay buffer and random
streams. Every interrupted attempt exits 130 with the "continue with" line and leaves a folder that
--resume continues; the stop waits for the episode's end (a lockstep plant waits too)."""
import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time

from daemon import Daemon  # tests/python and the generated pendulum/v1 on PYTHONPATH (CMakeLists.txt)
from pendulum.v1 import dqn_checkpoint_pb2

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))
EMULATED = os.environ.get("PENDULUM_EMULATED", "")  # set by ctest in a cross build (tests/emulation.cmake)

ap = argparse.ArgumentParser()
ap.add_argument("--dqn", required=True)
ap.add_argument("--lli", required=True)
ap.add_argument("--source", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def catches_sigint(pid):
    """True once the process has installed its SIGINT handler (SigCgt bit 2)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("SigCgt:"):
                    return bool(int(line.split()[1], 16) & (1 << (signal.SIGINT - 1)))
    except FileNotFoundError:
        pass
    return False


shutil.rmtree(a.work, ignore_errors=True)
os.makedirs(a.work)
tiny = os.path.join(a.source, "tests", "dqn", "data", "tiny.yaml")
# Episodes of up to 200 steps, evaluations every 2000 steps, checkpoints every 3000: interrupts land
# between checkpoints, inside evaluations and inside episodes.
sets = ["--set", "env.action_noise_percent=0", "--set", "dqn.total_timesteps=12000",
        "--set", "eval.every_steps=2000", "--set", "dqn.checkpoint_every_steps=3000"]


def train(endpoint, args, interrupt_after=None):
    """Runs train; with interrupt_after (s after the SIGINT handler exists), sends SIGINT then."""
    p = subprocess.Popen([a.dqn, "train", *args, "--env", endpoint], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    first = ""
    if interrupt_after is not None:
        if EMULATED:
            # qemu-user catches every signal itself, to forward it, so /proc's SigCgt says nothing
            # about the program's own handler: wait for its first line, written after installing it.
            first = p.stderr.readline()
        else:
            deadline = time.monotonic() + 30 * TIME_SCALE
            while not catches_sigint(p.pid) and p.poll() is None and time.monotonic() < deadline:
                time.sleep(0.0005)
        time.sleep(interrupt_after)
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=300 * TIME_SCALE)
    return p.returncode, out, first + err


def learning(rd):
    with open(os.path.join(rd, "learning.csv")) as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def text(path):
    with open(path) as f:
        return f.read()


def state(path):
    """The checkpoint without what depends on the wall clock (times, CSV sizes with wall_s)."""
    ck = dqn_checkpoint_pb2.DqnCheckpoint()
    with open(path, "rb") as f:
        ck.ParseFromString(f.read())
    for field in ("wall_s", "cpu_s", "first_target_wall_s", "learning_csv_bytes"):
        ck.counters.ClearField(field)
    return ck


with Daemon(a.lli, os.path.join(a.source, "config", "lli-sim.yaml")) as daemon:
    ref = os.path.join(a.work, "reference")
    rc, out, err = train(daemon.control, ["--config", tiny, "--run-dir", ref, *sets])
    check(rc == 0, f"uninterrupted run exits 0 (got {rc}: {err.strip()[-300:]})")
    ref_learning = learning(ref)
    check(len(ref_learning) >= 40, f"the reference run has its episodes ({len(ref_learning)})")

    # Each chain: a fresh start interrupted at its first delay, then resumes interrupted at the
    # next ones, then a resume to the end. Delays are seconds after the handler is in place: the
    # first instants, then fractions of the reference run's training time T, adding up to 0.6 T
    # per chain, so that the signals land inside the run on a fast idle machine and a loaded one.
    with open(os.path.join(ref, "summary.json")) as f:
        T = json.load(f)["wall_s"]
    chains = {"a": [0.0, 0.15 * T, 0.2 * T, 0.25 * T], "b": [0.002, 0.1 * T, 0.2 * T, 0.3 * T]}
    print(f"reference run: {T:.2f} s of training; signals at {chains}", flush=True)
    stops = 0
    for name, delays in chains.items():
        rd = os.path.join(a.work, f"chain-{name}")
        for i, delay in enumerate(delays):
            args = ["--config", tiny, "--run-dir", rd, *sets] if i == 0 else ["--resume", rd]
            rc, out, err = train(daemon.control, args, interrupt_after=delay)
            what = f"chain {name}, SIGINT {delay:.3f} s into {'the start' if i == 0 else 'resume ' + str(i)}"
            if rc == 0 and os.path.exists(os.path.join(rd, "summary.json")):
                print(f"note {what}: the run completed before the signal")
                break
            stops += 1
            check(rc == 130, f"{what}: exit 130 (got {rc}: {err.strip()[-300:]})")
            check("continue with: pendulum-dqn train --resume" in err, f"{what}: says how to continue")
            check("Interrupted system call" not in err, f"{what}: no error from the interrupted wait")
            check(os.path.exists(os.path.join(rd, "last.pb")), f"{what}: leaves last.pb")
            rows = learning(rd)
            check(rows == ref_learning[:len(rows)], f"{what}: the curve so far is the reference's "
                  f"({len(rows)} episodes, each whole)")
        if not os.path.exists(os.path.join(rd, "summary.json")):
            rc, out, err = train(daemon.control, ["--resume", rd])
        check(os.path.exists(os.path.join(rd, "summary.json")),
              f"chain {name}: the final resume completes (got {rc}: {err.strip()[-300:]})")
        check(learning(rd) == ref_learning, f"chain {name}: learning.csv equals the uninterrupted run's")
        check(text(os.path.join(rd, "inference.csv")) == text(os.path.join(ref, "inference.csv")),
              f"chain {name}: inference.csv equals the uninterrupted run's")
        check(state(os.path.join(rd, "last.pb")) == state(os.path.join(ref, "last.pb")),
              f"chain {name}: last.pb (networks, optimiser, replay, random streams) equals the reference's")
        check(state(os.path.join(rd, "best.pb")) == state(os.path.join(ref, "best.pb")),
              f"chain {name}: best.pb equals the reference's")
    check(stops >= 6, f"at least 6 of the 8 signals stopped a run ({stops})")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
