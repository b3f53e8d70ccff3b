"""The sweep runner: study expansion, resume, GNU parallel job lists, Slurm array scripts.

Runs against tests/studies/fake_agent.py, which follows the agents' CLI and run-folder contract.
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
from studies.study import StudyError, load_study  # noqa: E402

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

PY = sys.executable
SWEEP = str(ROOT / "scripts" / "sweep.py")
FAKE = str(HERE / "fake_agent.py")

TOY = """\
name: toy
title: toy study
agent: dqn
config: config/baseline.yaml
parameter: model.U
label: "U [V]"
values: [2.4, 12.0]
seeds: [0, 1]
steps: 10000
set: {env.action_noise_percent: 0}
"""


class StudyCase(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="sweep-test-"))
        self.out = self.tmp / "out"
        self.log = self.tmp / "invocations.txt"

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def study_file(self, text=TOY, name="toy.yaml"):
        p = self.tmp / name
        p.write_text(textwrap.dedent(text))
        return p

    def sweep(self, *args, check=True, env_extra=None):
        env = dict(os.environ, FAKE_AGENT_LOG=str(self.log), **(env_extra or {}))
        r = subprocess.run([PY, SWEEP, *args], capture_output=True, text=True, env=env, cwd=self.tmp)
        if check and r.returncode != 0:
            self.fail(f"sweep {' '.join(args)} exited {r.returncode}:\n{r.stdout}\n{r.stderr}")
        return r

    def invocations(self):
        return self.log.read_text().split() if self.log.exists() else []


class Expansion(StudyCase):
    def test_values_times_seeds_in_order_with_their_folders_and_commands(self):
        study = load_study(self.study_file())
        jobs = study.jobs(self.out, bin_dir=Path("build/bin"))
        self.assertEqual([j.name for j in jobs],
                         ["U=2.4/seed0", "U=2.4/seed1", "U=12/seed0", "U=12/seed1"])
        j = jobs[1]
        self.assertEqual(j.run_dir, self.out / "toy" / "U=2.4" / "seed1")
        self.assertEqual(j.argv[:6], ("build/bin/pendulum-dqn", "train", "--config",
                                      "config/baseline.yaml", "--run-dir", str(j.run_dir)))
        sets = [j.argv[i + 1] for i, a in enumerate(j.argv) if a == "--set"]
        self.assertEqual(sets, ["seed=1", "dqn.total_timesteps=10000",
                                "env.action_noise_percent=0", "model.U=2.4"])
        self.assertEqual(len({x.run_dir for x in jobs}), 4)

    def test_overrides_from_the_command_line(self):
        study = load_study(self.study_file())
        jobs = study.jobs(self.out, program=FAKE, steps=500, seeds=[7], env="tcp://127.0.0.1:5555",
                          extra_set=["task.x_max=0.3"], config=Path("config/studies/voltage.yaml"))
        self.assertEqual([j.name for j in jobs], ["U=2.4/seed7", "U=12/seed7"])
        argv = jobs[0].argv
        self.assertEqual(argv[0], FAKE)
        self.assertEqual(argv[3], "config/studies/voltage.yaml")
        self.assertIn("dqn.total_timesteps=500", argv)
        self.assertIn("task.x_max=0.3", argv)
        self.assertEqual(argv[-2:], ("--env", "tcp://127.0.0.1:5555"))

    def test_seed_study_and_labelled_values(self):
        seeds = load_study(self.study_file(
            "name: s\nconfig: config/baseline.yaml\nparameter: seed\nvalues: [0, 3]\n", "s.yaml"))
        jobs = seeds.jobs(self.out)
        self.assertEqual([j.name for j in jobs], ["seed=0", "seed=3"])
        self.assertIn("seed=3", jobs[1].argv)
        grids = load_study(self.study_file(textwrap.dedent("""\
            name: g
            agent: qlearn
            config: config/baseline.yaml
            parameter: qlearning.bins
            values:
              - {label: "10 bins", set: {qlearning.bins: [10, 10, 10, 10, 10], model.kind: basic}}
              - {label: "50 bins", config: config/studies/voltage.yaml}
            """), "g.yaml"))
        g = grids.jobs(self.out)
        self.assertEqual([j.name for j in g], ["10_bins/seed1", "50_bins/seed1"])
        self.assertIn("qlearning.bins=[10, 10, 10, 10, 10]", g[0].argv)
        self.assertIn("model.kind=basic", g[0].argv)
        self.assertEqual(g[1].argv[3], "config/studies/voltage.yaml")

    def test_bad_study_files_name_the_file_and_the_key(self):
        cases = {
            "valeus: [1]\n": "'valeus'",
            "values: []\n": "'values'",
            "values: [1, 1]\n": "repeats",
            "values: [1]\nseeds: [a]\n": "'seeds'",
            "values: [1]\nsteps: -5\n": "'steps'",
            "values: [1]\nconfig: /etc/passwd\n": "'config'",
        }
        for extra, needle in cases.items():
            text = "name: bad\nparameter: model.U\n" + ("" if "config:" in extra else
                                                         "config: config/baseline.yaml\n") + extra
            p = self.study_file(text, "bad.yaml")
            with self.subTest(extra=extra):
                with self.assertRaises(StudyError) as cm:
                    load_study(p)
                self.assertIn("bad.yaml", str(cm.exception))
                self.assertIn(needle, str(cm.exception))
        r = self.sweep("plan", str(self.study_file("name: x\n", "x.yaml")), check=False)
        self.assertEqual(r.returncode, 2)
        self.assertIn("x.yaml: key 'config' is required", r.stderr)

    def test_every_shipped_study_loads_and_names_an_existing_config(self):
        files = sorted((ROOT / "config" / "studies").glob("*.yaml"))
        self.assertGreaterEqual(len(files), 8)
        names = set()
        for f in files:
            with self.subTest(study=f.name):
                s = load_study(f)
                self.assertNotIn(s.name, names)
                names.add(s.name)
                jobs = s.jobs(self.out)
                self.assertEqual(len(jobs), len(s.values) * (1 if s.parameter == "seed" else len(s.seeds)))
                for j in jobs:
                    self.assertTrue((ROOT / j.argv[3]).is_file(), f"{j.argv[3]} does not exist")
        # Every panel of Figs. 6 and 7 and Fig. 4 has a study.
        for n in ["voltage", "static_friction", "viscous_friction", "measurement_noise",
                  "action_noise", "seeds", "reset_mode", "qlearning_grids"]:
            self.assertIn(n, names)


class LocalRunAndResume(StudyCase):
    def test_run_completes_every_job_then_resume_skips_them(self):
        study = self.study_file()
        self.sweep("run", str(study), "--out", str(self.out), "--program", FAKE, "-j", "2")
        self.assertEqual(len(self.invocations()), 4)
        for name in ["U=2.4/seed0", "U=2.4/seed1", "U=12/seed0", "U=12/seed1"]:
            self.assertTrue((self.out / "toy" / name / "summary.json").is_file(), name)
        merged = (self.out / "toy" / "results.csv").read_text().splitlines()
        self.assertEqual(len(merged), 5)
        self.assertTrue(all(",complete," in line for line in merged[1:]))

        r = self.sweep("run", str(study), "--out", str(self.out), "--program", FAKE)
        self.assertIn("4 already complete, 0 to run", r.stdout)
        self.assertEqual(len(self.invocations()), 4)

        # An interrupted job: its folder has no summary.json. Only it is rerun, and the partial
        # folder is kept aside rather than deleted or overwritten.
        (self.out / "toy" / "U=12" / "seed1" / "summary.json").unlink()
        r = self.sweep("run", str(study), "--out", str(self.out), "--program", FAKE)
        self.assertIn("3 already complete, 1 to run", r.stdout)
        self.assertEqual(self.invocations()[4:], [str(self.out / "toy" / "U=12" / "seed1")])
        self.assertTrue((self.out / "toy" / "U=12" / "seed1.partial" / "learning.csv").is_file())
        self.assertTrue((self.out / "toy" / "U=12" / "seed1" / "summary.json").is_file())

    def test_a_failing_job_is_reported_and_the_run_fails(self):
        r = self.sweep("run", str(self.study_file()), "--out", str(self.out), "--program", FAKE,
                       "--values", "12", "--set", "fake.fail=true", check=False)
        self.assertEqual(r.returncode, 1)
        self.assertIn("FAILED U=12/seed0", r.stdout)
        self.assertIn("0/2 run folders complete", r.stdout)
        self.assertTrue((self.out / "toy" / "logs" / "U=12_seed0.log").is_file())

    def test_ctrl_c_stops_the_running_jobs_with_sigterm_and_a_rerun_resumes(self):
        study = self.study_file(TOY.replace("seeds: [0, 1]", "seeds: [0]"))
        env = dict(os.environ, FAKE_AGENT_LOG=str(self.log))
        runner = subprocess.Popen([PY, SWEEP, "run", str(study), "--out", str(self.out), "--program",
                                   FAKE, "-j", "2", "--set", "fake.sleep=30"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        deadline = time.monotonic() + 15 * TIME_SCALE
        while len(self.invocations()) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertEqual(len(self.invocations()), 2, "the two jobs did not start")
        time.sleep(0.3)  # let the fake agents install their SIGTERM handlers
        runner.send_signal(signal.SIGINT)
        out, _ = runner.communicate(timeout=15 * TIME_SCALE)
        self.assertEqual(runner.returncode, 130, out)
        self.assertEqual(sorted(x for x in self.invocations() if x.startswith("SIGTERM:")),
                         sorted(f"SIGTERM:{self.out / 'toy' / v / 'seed0'}" for v in ["U=12", "U=2.4"]))
        self.assertEqual(list(self.out.glob("toy/*/seed0/summary.json")), [])
        self.sweep("run", str(study), "--out", str(self.out), "--program", FAKE)
        self.assertEqual(len(list(self.out.glob("toy/*/seed0/summary.json"))), 2)

    def test_merge_reads_whatever_folders_exist(self):
        study = self.study_file()
        self.sweep("run", str(study), "--out", str(self.out), "--program", FAKE, "--values", "2.4")
        r = self.sweep("merge", str(study), "--out", str(self.out), check=False)
        self.assertEqual(r.returncode, 1, "merge fails while runs are missing")  # and still writes the CSV
        self.assertIn("2/4 complete", r.stdout)
        rows = (self.out / "toy" / "results.csv").read_text().splitlines()
        self.assertEqual(sum(",complete," in x for x in rows), 2)
        self.assertEqual(sum(",missing," in x for x in rows), 2)
        self.assertIn("2.4,1,complete,0.121", rows[2])


class ClusterEngines(StudyCase):
    def two_job_study(self):
        return self.study_file(TOY.replace("seeds: [0, 1]", "seeds: [5]"))

    def test_gnu_parallel_runs_the_job_list(self):
        self.assertIsNotNone(shutil.which("parallel"),
                             "GNU parallel is missing (Debian package 'parallel', see scripts/bootstrap.sh)")
        study = self.two_job_study()
        self.sweep("export", str(study), "--out", str(self.out), "--program", FAKE)
        jobs = (self.out / "toy" / "jobs.txt").read_text().splitlines()
        self.assertEqual(len(jobs), 2)
        # The list is plain shell lines, run from the repository root exactly as documented.
        r = subprocess.run(["parallel", "--jobs", "2", "--arg-file", str(self.out / "toy" / "jobs.txt")],
                           cwd=ROOT, capture_output=True, text=True,
                           env=dict(os.environ, FAKE_AGENT_LOG=str(self.log)))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(self.invocations()),
                         sorted(str(self.out / "toy" / v / "seed5") for v in ["U=2.4", "U=12"]))
        # Rerunning the same list skips the complete jobs.
        subprocess.run(["parallel", "--jobs", "2", "--arg-file", str(self.out / "toy" / "jobs.txt")],
                       cwd=ROOT, check=True, env=dict(os.environ, FAKE_AGENT_LOG=str(self.log)))
        self.assertEqual(len(self.invocations()), 2)
        # And the runner's own --engine parallel path.
        shutil.rmtree(self.out)
        self.sweep("run", str(study), "--out", str(self.out), "--program", FAKE, "--engine", "parallel")
        self.assertEqual(len(list((self.out / "toy").glob("*/seed5/summary.json"))), 2)
        self.assertTrue((self.out / "toy" / "joblog").is_file())

    def test_slurm_script_is_valid_bash_with_one_job_per_array_index(self):
        study = self.study_file()
        self.sweep("export", str(study), "--out", str(self.out), "--program", FAKE)
        script = self.out / "toy" / "slurm.sh"
        subprocess.run(["bash", "-n", str(script)], check=True)
        text = script.read_text()
        self.assertIn("#SBATCH --array=0-3\n", text)
        self.assertIn("#SBATCH --job-name=toy\n", text)
        names = ["U=2.4/seed0", "U=2.4/seed1", "U=12/seed0", "U=12/seed1"]
        for i, name in enumerate(names):
            self.assertIn(f"  {i})  # {name}\n", text)
        # Index 2 runs exactly job 2, wherever it is started from.
        env = dict(os.environ, FAKE_AGENT_LOG=str(self.log), SLURM_ARRAY_TASK_ID="2")
        subprocess.run(["bash", str(script)], check=True, env=env, cwd=self.tmp)
        self.assertEqual(self.invocations(), [str(self.out / "toy" / "U=12" / "seed0")])
        self.assertTrue((self.out / "toy" / "U=12" / "seed0" / "summary.json").is_file())
        # Resubmitting skips it; an index past the end is an error, not a silent success.
        subprocess.run(["bash", str(script)], check=True, env=env, cwd=self.tmp)
        self.assertEqual(len(self.invocations()), 1)
        r = subprocess.run(["bash", str(script)], env=dict(env, SLURM_ARRAY_TASK_ID="4"),
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no job for array index 4", r.stderr)


if __name__ == "__main__":
    unittest.main()
