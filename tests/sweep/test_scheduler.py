"""An exported study run through real schedulers: a one-node Slurm cluster (munge, slurmctld,
slurmd on localhost, started here on free ports in a temporary folder) and GNU parallel, with the
real pendulum-dqn on a tiny study (a few thousand steps). Each part is skipped, with the reason
printed, where its scheduler cannot start (not root, package missing: scripts/bootstrap.sh
installs slurm-wlm, munge and parallel).
"""
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
from pathlib import Path

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SWEEP = str(ROOT / "scripts" / "sweep.py")
BIN = Path(os.environ.get("PENDULUM_BIN_DIR", ROOT / "build" / "bin"))

# Two values, one seed, 3000 steps of the quick preset with two evaluations: ~10 s a job.
STUDY = """\
name: tiny
title: "tiny voltage study"
agent: dqn
config: config/dqn-fast.yaml
parameter: model.U
label: "U [V]"
values: [12.0, 5.9]
seeds: [3]
steps: 3000
set: {dqn.learning_starts: 500, dqn.batch_size: 64, eval.every_steps: 1500, eval.episodes: 2}
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate, seconds, what):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.3)
    raise TimeoutError(what)


class StudyCase(unittest.TestCase):
    def setUp(self):
        if not (BIN / "pendulum-dqn").is_file():
            self.skipTest(f"{BIN}/pendulum-dqn is not built")
        self.tmp = Path(tempfile.mkdtemp(prefix="sweep-scheduler-"))
        self.study = self.tmp / "tiny.yaml"
        self.study.write_text(STUDY)
        self.out = self.tmp / "out"
        self.elsewhere = self.tmp / "elsewhere"  # where sbatch / the user stands
        self.elsewhere.mkdir()

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def sweep(self, *args, expect=0):
        r = subprocess.run([sys.executable, SWEEP, *args, "--bin-dir", str(BIN), "--out", str(self.out)],
                           capture_output=True, text=True, cwd=self.elsewhere)
        if expect is not None and r.returncode != expect:
            self.fail(f"sweep {' '.join(args)} exited {r.returncode} (expected {expect}):\n{r.stdout}\n{r.stderr}")
        return r

    def check_complete(self):
        r = self.sweep("merge", str(self.study))
        self.assertIn("2/2 complete", r.stdout)
        for slug in ("U=12", "U=5.9"):
            summary = self.out / "tiny" / slug / "seed3" / "summary.json"
            self.assertTrue(summary.is_file(), summary)
        csv = (self.out / "tiny" / "results.csv").read_text().splitlines()
        self.assertEqual(len(csv), 3)
        self.assertTrue(all(",complete," in line for line in csv[1:]), csv)



class SchedulerCase(StudyCase):
    def test_gnu_parallel(self):
        if shutil.which("parallel") is None:
            self.skipTest("GNU parallel is not installed (Debian package 'parallel')")
        r = self.sweep("merge", str(self.study), expect=1)  # nothing run yet: not a success
        self.assertIn("0/2 complete", r.stdout)
        self.sweep("export", str(self.study), "-j", "2")
        jobs = self.out / "tiny" / "jobs.txt"
        p = subprocess.run(["parallel", "--jobs", "2", "--joblog", str(self.tmp / "joblog"), "--arg-file", str(jobs)],
                           cwd=ROOT, capture_output=True, text=True, timeout=300 * TIME_SCALE)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.check_complete()
        # The same list again skips the complete runs (each line tests for summary.json first).
        before = (self.out / "tiny" / "U=12" / "seed3" / "summary.json").stat().st_mtime_ns
        subprocess.run(["parallel", "--jobs", "2", "--arg-file", str(jobs)], cwd=ROOT, check=True, timeout=60 * TIME_SCALE)
        self.assertEqual((self.out / "tiny" / "U=12" / "seed3" / "summary.json").stat().st_mtime_ns, before)

    def test_slurm(self):
        missing = [p for p in ("slurmctld", "slurmd", "sbatch", "sinfo", "munged") if shutil.which(p) is None
                   and not Path("/usr/sbin", p).exists()]
        if missing:
            self.skipTest(f"{', '.join(missing)} not installed (Debian slurm-wlm, munge)")
        if os.geteuid() != 0:
            self.skipTest("a private Slurm cluster needs root here (slurmd runs the jobs as their user)")
        cluster = Cluster(self.tmp / "slurm")
        try:
            cluster.start()
        except Exception as e:  # noqa: BLE001 - any reason the cluster cannot come up is a skip
            cluster.stop()
            self.skipTest(f"the one-node Slurm cluster did not start: {e}\n{cluster.logs()}")
        try:
            self.sweep("export", str(self.study))
            script = self.out / "tiny" / "slurm.sh"
            # Submitted from a folder that is neither the repository nor the output root.
            r = subprocess.run(["sbatch", "--wait", str(script)], cwd=self.elsewhere, env=cluster.env,
                               capture_output=True, text=True, timeout=300 * TIME_SCALE)
            self.assertEqual(r.returncode, 0, f"{r.stdout}\n{r.stderr}\n{cluster.logs()}")
            self.check_complete()
            # Slurm ran them: its accounting of the array (two tasks, both COMPLETED).
            q = subprocess.run(["scontrol", "show", "job"], env=cluster.env, capture_output=True, text=True)
            self.assertEqual(q.stdout.count("JobState=COMPLETED"), 2, q.stdout)
            outs = sorted((self.out / "tiny" / "logs").glob("slurm_tiny_*.out"))
            self.assertEqual(len(outs), 2, f"the job array's .out files: {outs}")
            self.assertEqual(list(self.elsewhere.iterdir()), [], "nothing lands where sbatch was called")
            # Resubmitting skips the complete runs.
            before = (self.out / "tiny" / "U=5.9" / "seed3" / "summary.json").stat().st_mtime_ns
            r = subprocess.run(["sbatch", "--wait", str(script)], cwd=self.elsewhere, env=cluster.env,
                               capture_output=True, text=True, timeout=120 * TIME_SCALE)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual((self.out / "tiny" / "U=5.9" / "seed3" / "summary.json").stat().st_mtime_ns, before)
        finally:
            cluster.stop()


class ResumeCase(StudyCase):
    def test_an_interrupted_run_is_continued_exactly(self):
        from studies.study import load_study
        jobs = {j.value.label: j for j in load_study(self.study).jobs(self.out, bin_dir=BIN)}
        for label in ("12", "5.9"):  # interrupted after ~1500 steps: last.pb, no summary.json
            p = subprocess.run([*jobs[label].argv, "--stop-after-steps", "1500"], cwd=ROOT,
                               capture_output=True, text=True, timeout=300 * TIME_SCALE)
            self.assertEqual(p.returncode, 0, p.stderr)  # stopped as asked: not an error
            self.assertTrue((self.out / "tiny" / jobs[label].value.slug / "seed3" / "last.pb").is_file())
        # One through the runner's own pool, one through the shell line GNU parallel and Slurm run.
        self.sweep("run", str(self.study), "--values", "12", "-j", "1")
        p = subprocess.run(["bash", "-c", jobs["5.9"].shell_line()], cwd=ROOT, timeout=300 * TIME_SCALE)
        self.assertEqual(p.returncode, 0)
        for label in ("12", "5.9"):
            log = (self.out / "tiny" / jobs[label].value.slug / "seed3" / "train.log").read_text()
            self.assertIn("resuming at step", log, label)
            self.assertFalse((self.out / "tiny" / f"{jobs[label].value.slug}/seed3.partial").exists())
        # The continued run equals one that was never interrupted.
        straight = self.tmp / "straight"
        argv = list(jobs["12"].argv)
        argv[argv.index("--run-dir") + 1] = str(straight)
        subprocess.run(argv, cwd=ROOT, check=True, capture_output=True, timeout=300 * TIME_SCALE)
        run = self.out / "tiny" / "U=12" / "seed3"
        self.assertEqual((run / "inference.csv").read_text(), (straight / "inference.csv").read_text())
        strip = lambda text: [line.rsplit(",", 2)[0] for line in text.splitlines()]  # noqa: E731 (no wall_s)
        self.assertEqual(strip((run / "learning.csv").read_text()), strip((straight / "learning.csv").read_text()))


class Cluster:
    """munged + slurmctld + slurmd for localhost, everything under `root`, on free ports."""

    def __init__(self, root: Path):
        self.root = root
        root.mkdir(mode=0o700)
        self.procs = []
        self.conf = root / "slurm.conf"
        self.socket = root / "munge.socket"
        self.env = dict(os.environ, SLURM_CONF=str(self.conf))

    def start(self):
        r = self.root
        key = r / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o600)
        self._spawn(["munged", "--foreground", "--force", f"--socket={self.socket}", f"--key-file={key}",
                     f"--log-file={r / 'munged.log'}", f"--pid-file={r / 'munged.pid'}",
                     f"--seed-file={r / 'munged.seed'}"], "munged.out")
        wait_for(self.socket.exists, 15, "munged did not create its socket")
        for d in ("state", "spool"):
            (r / d).mkdir()
        self.conf.write_text(textwrap.dedent(f"""\
            ClusterName=pendulumtest
            SlurmctldHost=localhost(127.0.0.1)
            SlurmctldPort={free_port()}
            SlurmdPort={free_port()}
            AuthType=auth/munge
            CredType=cred/munge
            AuthInfo=socket={self.socket}
            SlurmUser=root
            SlurmdUser=root
            ProctrackType=proctrack/linuxproc
            TaskPlugin=task/none
            SelectType=select/cons_tres
            SelectTypeParameters=CR_CPU
            JobAcctGatherType=jobacct_gather/none
            AccountingStorageType=accounting_storage/none
            MpiDefault=none
            ReturnToService=2
            StateSaveLocation={r / 'state'}
            SlurmdSpoolDir={r / 'spool'}
            SlurmctldPidFile={r / 'slurmctld.pid'}
            SlurmdPidFile={r / 'slurmd.pid'}
            SlurmctldLogFile={r / 'slurmctld.log'}
            SlurmdLogFile={r / 'slurmd.log'}
            NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
            PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
            """))
        self._spawn(["slurmctld", "-D", "-i", "-f", str(self.conf)], "slurmctld.out")
        self._spawn(["slurmd", "-D", "-N", "localhost", "-f", str(self.conf)], "slurmd.out")

        def idle():
            p = subprocess.run(["sinfo", "-h", "-o", "%t"], env=self.env, capture_output=True, text=True)
            return p.returncode == 0 and p.stdout.strip() in ("idle", "mix", "alloc")
        wait_for(idle, 40, "the node did not become idle (sinfo)")

    def _spawn(self, argv, out):
        for p in self.procs:
            if p.poll() is not None:
                raise RuntimeError(f"{p.args[0]} exited {p.returncode}")
        with open(self.root / out, "wb") as f:  # the child keeps its own descriptor
            self.procs.append(subprocess.Popen(argv, stdout=f, stderr=subprocess.STDOUT, env=self.env,
                                               stdin=subprocess.DEVNULL, start_new_session=True))

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
        for p in reversed(self.procs):
            try:
                p.wait(timeout=10 * TIME_SCALE)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        self.procs = []

    def logs(self) -> str:
        text = []
        for name in ("munged.out", "munged.log", "slurmctld.out", "slurmctld.log", "slurmd.out", "slurmd.log"):
            p = self.root / name
            if p.is_file():
                text.append(f"--- {name}\n" + "\n".join(p.read_text(errors="replace").splitlines()[-15:]))
        return "\n".join(text)


if __name__ == "__main__":
    unittest.main()
