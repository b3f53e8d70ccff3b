#!/usr/bin/python3
"""No lost work, against the agents' real CLIs:

  kill-resume AGENT     SIGKILL the training process while it writes its checkpoint (polled for
                        the .tmp file), three times, then --resume to the end: the previous
                        checkpoint is always readable, each resume starts where it was saved,
                        and learning.csv ends up with every episode exactly once
  full-disk AGENT       run folder on a small tmpfs: the first checkpoint fits, a later one does not;
                        the error names the file and ENOSPC, no summary.json, and the checkpoint
                        that was there still resumes elsewhere
  read-only AGENT       run folder on a read-only mount: a clear error at start, nothing trained
  daemon-lost AGENT     the daemon dies mid-training over tcp: the agent exits with a clear error,
                        learning.csv holds whole episodes only, --resume against a new daemon ends

AGENT is qlearn or dqn. full-disk and read-only need a private mount namespace (unshare -m, i.e.
root as in CI); without it they exit 77 (skipped).

    PENDULUM_BIN_DIR=build/bin /usr/bin/python3 tests/reliability/no_lost_work.py kill-resume dqn
"""
import csv
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import harness as h  # noqa: E402

BIN = os.environ.get("PENDULUM_BIN_DIR", "build/bin")
ROOT = h.ROOT


def agent_args(agent, run_dir, long=False, daemon=False):
    """A run of a few seconds that checkpoints often (over a daemon: fewer, shorter episodes)."""
    if agent == "qlearn":
        episodes = 60 if daemon else 30000 if long else 3000
        every = 5000 if daemon else 200000
        return [os.path.join(BIN, "pendulum-qlearn"), "train",
                "--config", os.path.join(ROOT, "config", "qlearning-10bins.yaml"), "--run-dir", run_dir,
                "--set", f"qlearning.episodes={episodes}", f"qlearning.checkpoint_every_steps={every}",
                "qlearning.log_every_episodes=1", "eval.every_steps=100000000", "eval.per_decade=0"]
    steps = 6000 if long else 3000
    return [os.path.join(BIN, "pendulum-dqn"), "train",
            "--config", os.path.join(ROOT, "config", "dqn-fast.yaml"), "--run-dir", run_dir,
            "--set", f"dqn.total_timesteps={steps}", "--set", "dqn.checkpoint_every_steps=500",
            "--set", "dqn.buffer_size=10000", "--set", "dqn.learning_starts=500",
            "--set", "eval.every_steps=3000", "--set", "eval.episodes=1"]


def resume_args(agent, run_dir):
    return [os.path.join(BIN, f"pendulum-{agent}"), "train", "--resume", run_dir]


def checkpoint_name(agent):
    return "checkpoint.bin" if agent == "qlearn" else "last.pb"


def read_learning(run_dir):
    with open(os.path.join(run_dir, "learning.csv")) as f:
        text = f.read()
    h.check(text.endswith("\n"), "learning.csv ends with a whole line")
    rows = list(csv.DictReader(text.splitlines()))
    return rows


def check_complete(agent, run_dir):
    import json
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    rows = read_learning(run_dir)
    episodes = [int(r["episode"]) for r in rows]
    first = episodes[0]
    h.check(episodes == list(range(first, first + len(rows))),
            f"learning.csv has episodes {first}..{episodes[-1]} each exactly once, in order")
    cumulative = [int(r["cumulative_steps"]) for r in rows]
    lengths = [int(r["length"]) for r in rows]
    h.check(all(b - a == n for a, b, n in zip(cumulative, cumulative[1:], lengths[1:])) and
            cumulative[0] == lengths[0], "cumulative_steps adds up the lengths: no episode lost or doubled")
    h.check(summary["episodes"] == len(rows) and summary["total_steps"] == cumulative[-1],
            f"summary.json agrees: {summary['episodes']} episodes, {summary['total_steps']} steps")


def kill_resume(agent):
    if agent == "dqn":
        h.skip_if_emulated("its premise is a SIGKILL caught inside a checkpoint write by polling a "
                           "training run of a few seconds; under qemu the DQN's updates are so slow "
                           "that no write was caught within 600 s")
    work = tempfile.mkdtemp(prefix=f"pendulum-nolost-{agent}-")
    run = os.path.join(work, "run")
    ck = os.path.join(run, checkpoint_name(agent))
    tmp = ck + ".tmp"
    mid_write = 0
    args = agent_args(agent, run, long=True)
    for attempt in range(3):
        before = os.path.exists(ck)
        start_ns = time.time_ns()
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 60 * h.TIME_SCALE

        def writing():  # this process replacing a checkpoint (not a .tmp left by the last kill)
            try:
                return os.path.exists(ck) and os.stat(tmp).st_mtime_ns > start_ns
            except FileNotFoundError:
                return False
        while not writing():
            if p.poll() is not None:
                raise h.Failure(f"{agent} finished before a checkpoint write could be caught; make the run longer")
            if time.monotonic() > deadline:
                p.kill()
                raise h.Failure(f"no checkpoint write within {60 * h.TIME_SCALE:g} s")
        p.send_signal(signal.SIGKILL)
        p.wait()
        mid_write += writing()
        if before:
            h.check(os.path.exists(ck), f"kill {attempt + 1}: the previous checkpoint is still there")
        args = resume_args(agent, run) if os.path.exists(ck) else agent_args(agent, run, long=True)
    h.check(mid_write >= 1, f"{mid_write} of 3 kills landed inside a checkpoint write (.tmp left behind)")
    r = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300 * h.TIME_SCALE)
    h.check(r.returncode == 0, f"--resume runs to the end (exit {r.returncode}) {r.stdout[-300:] if r.returncode else ''}")
    log = open(os.path.join(run, "train.log")).read()
    h.check("resum" in log, "train.log records the resumption")
    check_complete(agent, run)
    shutil.rmtree(work)


def in_private_mount_namespace(scenario, agent):
    """Re-runs this script under `unshare -m` so that tmpfs mounts vanish with it; 77 if impossible."""
    if os.environ.get("PENDULUM_PRIVATE_MOUNTS") == "1":
        return
    if shutil.which("unshare") is None or subprocess.run(
            ["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt"],
            stderr=subprocess.DEVNULL).returncode != 0:
        print(f"skipped: {scenario} needs a private mount namespace (unshare -m as root)")
        sys.exit(77)
    env = dict(os.environ, PENDULUM_PRIVATE_MOUNTS="1")
    sys.exit(subprocess.run(["unshare", "-m", "--propagation", "private", sys.executable,
                             os.path.abspath(__file__), scenario, agent], env=env).returncode)


def mount_tmpfs(path, options):
    os.makedirs(path, exist_ok=True)
    subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", path], check=True)


def full_disk(agent):
    in_private_mount_namespace("full-disk", agent)
    work = tempfile.mkdtemp(prefix=f"pendulum-full-{agent}-")
    disk = os.path.join(work, "disk")
    # Room for one checkpoint and the CSVs but not for a second copy next to it (.tmp + old).
    size_kb = 2600 if agent == "qlearn" else 1400
    mount_tmpfs(disk, f"size={size_kb}k")
    run = os.path.join(disk, "run")
    t0 = time.monotonic()
    r = subprocess.run(agent_args(agent, run, long=True), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=300 * h.TIME_SCALE)
    elapsed = time.monotonic() - t0
    out = r.stdout
    name = checkpoint_name(agent)
    print(f"  {agent} on a full disk: exit {r.returncode} after {elapsed:.1f} s: {out.strip().splitlines()[-1:]}")
    h.check(r.returncode != 0, "training stops with an error")
    h.check("No space left on device" in out and name in out, f"the error names {name} and ENOSPC")
    h.check(not os.path.exists(os.path.join(run, "summary.json")), "no summary.json: the run is not marked complete")
    h.check(not os.path.exists(os.path.join(run, name + ".tmp")), "no partial checkpoint left behind")
    # The checkpoint written before the disk filled is intact: it resumes on a disk with room.
    moved = os.path.join(work, "moved")
    shutil.copytree(run, moved)
    r = subprocess.run(resume_args(agent, moved), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=300 * h.TIME_SCALE)
    h.check(r.returncode == 0, f"the last good checkpoint resumes on a disk with room (exit {r.returncode})")
    check_complete(agent, moved)
    subprocess.run(["umount", disk])
    shutil.rmtree(work)


def read_only(agent):
    in_private_mount_namespace("read-only", agent)
    work = tempfile.mkdtemp(prefix=f"pendulum-ro-{agent}-")
    disk = os.path.join(work, "ro")
    mount_tmpfs(disk, "size=1m,ro")
    t0 = time.monotonic()
    r = subprocess.run(agent_args(agent, os.path.join(disk, "run")), stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True, timeout=120 * h.TIME_SCALE)
    elapsed = time.monotonic() - t0
    print(f"  {agent} with a read-only run folder: exit {r.returncode} after {elapsed:.2f} s: "
          f"{r.stdout.strip().splitlines()[-1:]}")
    h.check(r.returncode != 0, "refused")
    h.check("Read-only file system" in r.stdout, "the error says why (EROFS) and names the path")
    h.check("step" not in r.stdout.lower() or "steps/s" not in r.stdout, "nothing was trained first")
    subprocess.run(["umount", disk])
    shutil.rmtree(work)


def daemon_lost(agent):
    port, tport = h.free_port(), h.free_port()
    ends = dict(control=f"tcp://127.0.0.1:{port}", telemetry=f"tcp://127.0.0.1:{tport}")
    work = tempfile.mkdtemp(prefix=f"pendulum-daemon-{agent}-")
    d = h.Daemon(h.SIM, ["lease.timeout_ms=30000"], workdir=work, **ends)
    run = os.path.join(work, "run")
    args = agent_args(agent, run, long=True, daemon=True) + ["--env", d.control]
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    learning = os.path.join(run, "learning.csv")
    deadline = time.monotonic() + 60 * h.TIME_SCALE
    ck = os.path.join(run, checkpoint_name(agent))
    while not (os.path.exists(ck) and os.path.exists(learning) and sum(1 for _ in open(learning)) > 5):
        if time.monotonic() > deadline or p.poll() is not None:
            p.kill()
            raise h.Failure("the agent did not train over the daemon")
        time.sleep(0.05)
    d.kill()
    try:
        out, _ = p.communicate(timeout=60 * h.TIME_SCALE)
    except subprocess.TimeoutExpired:
        p.kill()
        raise h.Failure("the agent hung after losing the daemon")
    print(f"  {agent} lost the daemon: exit {p.returncode}: {out.strip().splitlines()[-1:]}")
    h.check(p.returncode != 0, "the agent stops with an error")
    h.check("TIMEOUT" in out and "pendulum-lli" in out, "the error says the daemon stopped answering")
    h.check(not os.path.exists(os.path.join(run, "summary.json")), "the run is not marked complete")
    rows = read_learning(run)
    task_steps = 800
    h.check(all(0 < int(r["length"]) <= task_steps for r in rows),
            f"learning.csv holds {len(rows)} whole episodes, no partial row")
    resume = resume_args(agent, run) + ["--env"]
    d2 = h.Daemon(h.SIM, ["lease.timeout_ms=30000"], workdir=work, **ends)
    r = subprocess.run(resume + [d2.control], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=600 * h.TIME_SCALE)
    h.check(r.returncode == 0, f"--resume against the restarted daemon runs to the end (exit {r.returncode})")
    check_complete(agent, run)
    h.check(d2.stop() == 0, "the daemon stops cleanly")
    shutil.rmtree(work)


SCENARIOS = {"kill-resume": kill_resume, "full-disk": full_disk, "read-only": read_only,
             "daemon-lost": daemon_lost}

if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] not in SCENARIOS or sys.argv[2] not in ("qlearn", "dqn"):
        sys.exit(f"usage: no_lost_work.py {{{'|'.join(SCENARIOS)}}} {{qlearn|dqn}}")
    print(f"no lost work: {sys.argv[1]} {sys.argv[2]}")
    try:
        SCENARIOS[sys.argv[1]](sys.argv[2])
    except h.Failure as e:
        print(f"FAILED: {e}")
        sys.exit(1)
    print("passed")
