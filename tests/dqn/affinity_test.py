"""DQN threads follow the CPU affinity mask, not the machine's core count: under `taskset -c 0`
(what a 1-CPU Slurm job gets) the batch-1024 update runs one shard, with two CPUs it runs two."""
import json
import os
import shutil
import subprocess
import sys

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

dqn = sys.argv[1]
if shutil.which("taskset") is None:
    print("SKIP: taskset (util-linux) is not installed")
    sys.exit(0)


def bench(cpus: str) -> dict:
    p = subprocess.run(["taskset", "-c", cpus, dqn, "bench", "--seconds", "0.05", "--batch", "1024"],
                       capture_output=True, text=True, timeout=300 * TIME_SCALE)
    if p.returncode != 0:
        sys.exit(f"bench under taskset -c {cpus} exited {p.returncode}: {p.stderr}")
    return json.loads(p.stdout)


failures = 0
allowed = sorted(os.sched_getaffinity(0))
one = bench(str(allowed[0]))
if one["usable_cpus"] != 1 or one["threads"]["1024"] != 1:
    print(f"FAIL: taskset -c {allowed[0]}: usable_cpus {one['usable_cpus']}, threads {one['threads']}")
    failures += 1
if len(allowed) >= 2:
    two = bench(f"{allowed[0]},{allowed[1]}")
    if two["usable_cpus"] != 2 or two["threads"]["1024"] != 2:
        print(f"FAIL: two CPUs: usable_cpus {two['usable_cpus']}, threads {two['threads']}")
        failures += 1
else:
    print("note: one CPU only here, the two-CPU half is not checked")
print(f"{failures} failed")
sys.exit(1 if failures else 0)
