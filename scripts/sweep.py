#!/usr/bin/python3
"""Sweep runner: one study file (config/studies/*.yaml) -> one job per (value, seed).

  sweep.py plan   STUDY            list the jobs and their command lines
  sweep.py run    STUDY [-j N]     run them here, N at a time, skipping complete run folders
  sweep.py export STUDY            write a GNU parallel job list and a Slurm job-array script
  sweep.py merge  STUDY            gather every run folder that exists into results.csv

Jobs run from the repository root; run folders go to <out>/<study name>/<value>/seed<k>/.
"""
from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path


from studies.results import collect, write_merged_csv  # noqa: E402
from studies.runner import (LocalRunner, run_with_parallel, write_parallel_jobs,  # noqa: E402
                            write_slurm_script)
from studies.study import ROOT, StudyError, load_study, select_values  # noqa: E402


def build_jobs(args):
    study = load_study(args.study)
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else None
    jobs = study.jobs(Path(args.out), bin_dir=Path(args.bin_dir), program=args.program,
                      steps=args.steps, extra_set=args.set, env=args.env, seeds=seeds,
                      config=Path(args.config) if args.config else None)
    if args.values:
        chosen = select_values(study, args.values)
        jobs = [j for j in jobs if j.value.slug in chosen]
    return study, jobs


def selection_flags(args) -> str:
    """The options that choose which run folders belong to a command, for the commands we suggest
    (a merge that forgets --seeds or --values would look for other run folders)."""
    flags = [f"--out {shlex.quote(args.out)}"]
    if args.seeds:
        flags.append(f"--seeds {shlex.quote(args.seeds)}")
    if args.values:
        flags.append(f"--values {shlex.quote(args.values)}")
    return " ".join(flags)


def _show(p: Path) -> str:
    """A path as the job lines use it: relative to the repository root when inside it."""
    try:
        return str(Path(p).relative_to(ROOT))
    except ValueError:
        return str(p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("command", choices=["plan", "run", "export", "merge"])
    ap.add_argument("study", help="a study file, e.g. config/studies/voltage.yaml")
    ap.add_argument("--out", default="runs/studies",
                    help="output root, relative to the repository root (default runs/studies)")
    ap.add_argument("--bin-dir", default="build/bin", help="where the agent programs are")
    ap.add_argument("--program", help="run this program instead of the study's agent")
    ap.add_argument("--config", help="agent config for every job instead of the study's, e.g. "
                                     "config/dqn-fast.yaml (relative to the repository root)")
    ap.add_argument("--steps", type=int, help="step budget per job (overrides the study's)")
    ap.add_argument("--seeds", help="comma-separated seeds (overrides the study's)")
    ap.add_argument("--values", help="comma-separated subset of the study's values")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="extra override passed to every job")
    ap.add_argument("--env", help="environment for every job: local or tcp://host:port")
    ap.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1,
                    help="jobs at once (default: the number of cores)")
    ap.add_argument("--nice", type=int, default=0, help="run the jobs at this niceness")
    ap.add_argument("--engine", choices=["local", "parallel"], default="local",
                    help="run: with this runner's own pool, or through GNU parallel")
    ap.add_argument("--slurm-time", default="04:00:00", help="export: Slurm --time per job")
    ap.add_argument("--slurm-cpus", type=int, default=1, help="export: Slurm --cpus-per-task")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error("--jobs must be at least 1")

    try:
        study, jobs = build_jobs(args)
    except StudyError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    base = ROOT / args.out / study.name

    if args.command == "plan":
        print(f"# {study.title}: {len(jobs)} jobs ({len({j.value.slug for j in jobs})} values x "
              f"{len({j.seed for j in jobs})} seeds), run from {ROOT}")
        for j in jobs:
            mark = "complete" if (ROOT / j.run_dir / "summary.json").is_file() else "todo"
            print(f"{j.name}\t{mark}\t{j.shell_line()}")
        if not (ROOT / study.config).is_file():
            print(f"# warning: {study.config} does not exist yet", file=sys.stderr)
        return 0

    if args.command == "export":
        jobs_file, slurm = base / "jobs.txt", base / "slurm.sh"
        write_parallel_jobs(jobs, jobs_file)
        write_slurm_script(jobs, slurm, study.name, time_limit=args.slurm_time,
                           cpus_per_task=args.slurm_cpus, log_dir=base / "logs")
        print(f"{len(jobs)} jobs written:\n"
              f"  GNU parallel: cd {ROOT} && parallel --jobs {args.jobs} --joblog "
              f"{_show(base / 'joblog')} < {_show(jobs_file)}\n"
              f"    (several machines with the repository at the same path and a shared file "
              f"system: add --sshlogin host1,host2 --workdir {ROOT};\n"
              f"     without one, copy the run folders back and merge)\n"
              f"  Slurm:        sbatch {slurm}   (its .out files: {_show(base / 'logs')}/)\n"
              f"  afterwards:   {_show(Path(__file__))} merge {shlex.quote(args.study)} "
              f"{selection_flags(args)}")
        return 0

    if args.command == "run":
        if args.engine == "parallel":
            jobs_file = base / "jobs.txt"
            write_parallel_jobs(jobs, jobs_file)
            rc = run_with_parallel(jobs_file, args.jobs, base / "joblog", nice=args.nice)
        else:
            try:
                report = LocalRunner(args.jobs, nice=args.nice).run(jobs)
            except KeyboardInterrupt:
                return 130
            rc = 1 if report["failed"] else 0
        results = collect(jobs)
        write_merged_csv(results, base / "results.csv")
        done = sum(r.status == "complete" for r in results)
        print(f"{done}/{len(results)} run folders complete; {base / 'results.csv'}")
        return rc if rc else (0 if done == len(results) else 1)

    results = collect(jobs)  # merge
    write_merged_csv(results, base / "results.csv")
    for r in results:
        score = "" if r.best_score is None else f"{r.best_score:.3f}"
        print(f"{r.job.name}\t{r.status}\t{score}\t{r.problem}")
    done = sum(r.status == "complete" for r in results)
    print(f"{done}/{len(results)} complete -> {base / 'results.csv'}")
    if done < len(results):
        print(f"sweep: {len(results) - done} of {len(results)} runs are not complete (run them with "
              f"`{_show(Path(__file__))} run {shlex.quote(args.study)} {selection_flags(args)}`)",
              file=sys.stderr)
        return 1
    return 0


def _main_closing_stdout() -> int:
    """main(), quiet when the reader of stdout goes away (`sweep.py plan | head`)."""
    try:
        rc = main()
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        # Python would report the failed flush at exit once more: point stdout at /dev/null.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + 13  # as a shell reports a program ended by SIGPIPE


if __name__ == "__main__":
    sys.exit(_main_closing_stdout())
