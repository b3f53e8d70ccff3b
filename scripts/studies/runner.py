"""Running a study's jobs: here (a pool of processes), or written out for GNU parallel and Slurm.

Every way of running uses the same jobs and the same rule: a job whose run folder holds
summary.json is complete and skipped (the agents write summary.json last, atomically, so a folder
without it was interrupted). An interrupted pendulum-dqn run with a last.pb is continued from it
(`train --resume`, exact); any other incomplete folder is moved aside to <run>.partial.
"""
from __future__ import annotations

import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .study import ROOT, Job


def _prepare(job: Job, root: Path) -> tuple:
    """The command line for this job: a continuation of an interrupted run when the agent can
    (its last.pb), else a fresh start with the partial folder moved aside."""
    run = root / job.run_dir
    (root / job.log).parent.mkdir(parents=True, exist_ok=True)
    if job.resume_argv is not None and (run / "last.pb").is_file():
        return job.resume_argv
    if run.exists():
        partial = run.with_name(run.name + ".partial")
        shutil.rmtree(partial, ignore_errors=True)
        run.rename(partial)
    return job.argv


class LocalRunner:
    """Runs jobs `jobs_at_once` at a time; Ctrl-C stops the children it started and returns."""

    def __init__(self, jobs_at_once: int, nice: int = 0, root: Path = ROOT, echo=print):
        self.jobs_at_once = max(1, jobs_at_once)
        self.nice = nice
        self.root = Path(root)
        self.echo = echo
        self._children: dict[int, subprocess.Popen] = {}
        self._lock = threading.Lock()
        self._stopping = False

    def _run_one(self, job: Job) -> tuple[Job, int, float]:
        if self._stopping:
            return job, -signal.SIGINT, 0.0
        argv = list(_prepare(job, self.root))
        t0 = time.monotonic()
        with open(self.root / job.log, "ab" if argv == list(job.resume_argv or ()) else "wb") as log:
            if self.nice:
                argv = ["nice", "-n", str(self.nice)] + argv
            # Started with setsid: a Ctrl-C reaches only the runner, which then stops the jobs
            # with SIGTERM (so an agent can close its environment and leave the motor at 0 V).
            p = subprocess.Popen(argv, cwd=self.root, stdout=log, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
            with self._lock:
                self._children[p.pid] = p
            rc = p.wait()
            with self._lock:
                self._children.pop(p.pid, None)
        return job, rc, time.monotonic() - t0

    def stop(self) -> None:
        self._stopping = True
        with self._lock:
            children = list(self._children.values())
        for p in children:  # SIGTERM lets an agent close its environment (motor to 0 V) itself
            try:
                p.send_signal(signal.SIGTERM)
            except ProcessLookupError:
                pass

    def run(self, jobs: list[Job]) -> dict:
        todo = [j for j in jobs if not (self.root / j.run_dir / "summary.json").is_file()]
        skipped = len(jobs) - len(todo)
        self.echo(f"{len(jobs)} jobs: {skipped} already complete, {len(todo)} to run, "
                  f"{self.jobs_at_once} at a time")
        failed, done = [], 0
        pool = ThreadPoolExecutor(max_workers=self.jobs_at_once)
        futures = [pool.submit(self._run_one, j) for j in todo]
        try:
            for f in futures:
                job, rc, wall = f.result()
                if rc == 0 and (self.root / job.run_dir / "summary.json").is_file():
                    done += 1
                    self.echo(f"  done   {job.name}  ({wall:.0f} s)")
                elif rc == -signal.SIGINT:
                    pass
                else:
                    failed.append(job)
                    why = f"exit {rc}" if rc != 0 else "no summary.json"
                    self.echo(f"  FAILED {job.name}  ({why}; log: {job.log})")
        except KeyboardInterrupt:
            self.echo("interrupted: stopping the running jobs (rerun the same command to resume)")
            self.stop()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        return {"total": len(jobs), "skipped": skipped, "done": done, "failed": failed}


def write_parallel_jobs(jobs: list[Job], path: Path) -> None:
    """One shell line per job: `parallel --jobs N < FILE` (from the repository root)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(j.shell_line() + "\n" for j in jobs))


def write_slurm_script(jobs: list[Job], path: Path, study_name: str, root: Path = ROOT,
                       cpus_per_task: int = 1, time_limit: str = "04:00:00",
                       extra_sbatch: list | None = None, log_dir: Path | None = None) -> None:
    """A job-array script: index i runs job i (named in a case arm), nothing else.

    Slurm opens a relative --output path in the directory sbatch was called from, so the .out
    files go to an absolute `log_dir` (default: beside the script), created here because Slurm
    does not create it and would then lose the job's output.
    """
    n = len(jobs)
    log_dir = Path(log_dir) if log_dir is not None else path.parent
    if not log_dir.is_absolute():
        log_dir = Path(root) / log_dir
    log_dir = Path(os.path.abspath(log_dir))
    log_dir.mkdir(parents=True, exist_ok=True)
    lines = [
        "#!/bin/bash",
        f"#SBATCH --job-name={study_name}",
        f"#SBATCH --array=0-{n - 1}",
        f"#SBATCH --cpus-per-task={cpus_per_task}",
        f"#SBATCH --time={time_limit}",
        f"#SBATCH --output={log_dir}/slurm_{study_name}_%A_%a.out",
    ]
    lines += [f"#SBATCH {s}" for s in extra_sbatch or []]
    lines += [
        f"# Study '{study_name}': {n} jobs, one per array index. Written by scripts/sweep.py;",
        "# submit with `sbatch` from anywhere: the jobs run from the repository root below.",
        "# A job whose run folder holds summary.json is skipped, so resubmitting resumes.",
        "set -euo pipefail",
        f"cd \"${{PENDULUM_ROOT:-{shlex.quote(str(root))}}}\"",
        ": \"${SLURM_ARRAY_TASK_ID:?this script is a Slurm job array (sbatch)}\"",
        "case \"$SLURM_ARRAY_TASK_ID\" in",
    ]
    for i, j in enumerate(jobs):
        lines.append(f"  {i})  # {j.name}")
        lines.append(f"    {j.shell_line()} ;;")
    lines += [
        "  *) echo \"no job for array index $SLURM_ARRAY_TASK_ID (0-" + str(n - 1) + ")\" >&2; exit 2 ;;",
        "esac",
        "",
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))
    path.chmod(0o755)


def parallel_command(jobs_file: Path, jobs_at_once: int, joblog: Path) -> list[str]:
    return ["parallel", "--jobs", str(jobs_at_once), "--joblog", str(joblog), "--halt", "never",
            "--arg-file", str(jobs_file)]


def run_with_parallel(jobs_file: Path, jobs_at_once: int, joblog: Path, root: Path = ROOT,
                      nice: int = 0) -> int:
    """Runs the job list through GNU parallel here (the same list spreads over --sshlogin hosts)."""
    if shutil.which("parallel") is None:
        print("GNU parallel is not installed (Debian package 'parallel'; scripts/bootstrap.sh "
              "installs it)", file=sys.stderr)
        return 127
    cmd = parallel_command(jobs_file, jobs_at_once, joblog)
    if nice:
        cmd = ["nice", "-n", str(nice)] + cmd
    return subprocess.call(cmd, cwd=root)
