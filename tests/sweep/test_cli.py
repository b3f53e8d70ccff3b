"""The sweep and summary scripts' command lines: value selection, the suggested commands, exit
codes, Slurm's output paths, a closed pipe. No agent runs: run folders are written by hand."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SWEEP = str(ROOT / "scripts" / "sweep.py")
SUMMARIZE = str(ROOT / "scripts" / "summarize_study.py")

STUDY = """\
name: volts
title: "volts"
agent: dqn
config: config/dqn-fast.yaml
parameter: model.U
label: "U [V]"
values: [2.4, 5.9, 12.0]
seeds: [1]
steps: 1000
paper: {study: tension-perf}
"""


class CliCase(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="sweep-cli-"))
        self.study = self.tmp / "volts.yaml"
        self.study.write_text(STUDY)
        self.out = self.tmp / "out"

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_script(self, script, *args, expect=0):
        r = subprocess.run([sys.executable, script, *args], capture_output=True, text=True, cwd=self.tmp)
        if expect is not None:
            self.assertEqual(r.returncode, expect, f"{' '.join(args)}:\n{r.stdout}\n{r.stderr}")
        return r

    def sweep(self, *args, expect=0):
        return self.run_script(SWEEP, *args, "--out", str(self.out), expect=expect)

    def fake_run(self, slug, seed, score):
        run = self.out / "volts" / slug / f"seed{seed}"
        run.mkdir(parents=True)
        (run / "summary.json").write_text(json.dumps(
            {"best_score": score, "best_step": 500, "total_steps": 1000, "wall_s": 3.0, "episodes": 2}))

    def planned(self, *args):
        lines = self.sweep("plan", str(self.study), *args).stdout.splitlines()
        return [line.split("\t")[0] for line in lines if not line.startswith("#")]

    def test_values_are_matched_as_numbers_labels_or_folder_names(self):
        self.assertEqual(self.planned("--values", "12.0,5.9"), ["U=5.9/seed1", "U=12/seed1"])
        self.assertEqual(self.planned("--values", "12"), ["U=12/seed1"])
        self.assertEqual(self.planned("--values", "U=2.4"), ["U=2.4/seed1"])
        r = self.sweep("plan", str(self.study), "--values", "12.0,5.8", expect=2)
        self.assertIn("5.8", r.stderr)
        self.assertIn("not among the values", r.stderr)

    def test_plan_header_counts_the_chosen_values(self):
        r = self.sweep("plan", str(self.study), "--values", "12", "--seeds", "1,2")
        self.assertIn("2 jobs (1 values x 2 seeds)", r.stdout)

    def test_export_suggests_a_merge_with_the_same_selection(self):
        r = self.sweep("export", str(self.study), "--values", "12.0,5.9", "--seeds", "1,2")
        merge = next(line for line in r.stdout.splitlines() if "afterwards" in line)
        self.assertIn("--values 12.0,5.9", merge)
        self.assertIn("--seeds 1,2", merge)
        self.assertIn(f"--out {self.out}", merge)
        # The suggested command works as printed and finds these runs (none complete yet: exit 1).
        for slug in ("U=12", "U=5.9"):
            for seed in (1, 2):
                self.fake_run(slug, seed, 0.9)
        cmd = merge.split("afterwards:", 1)[1].strip()
        p = subprocess.run(cmd, shell=True, cwd=ROOT, capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("4/4 complete", p.stdout)

    def test_merge_fails_unless_every_run_is_complete(self):
        r = self.sweep("merge", str(self.study), "--values", "12", expect=1)
        self.assertIn("0/1 complete", r.stdout)
        self.assertIn("not complete", r.stderr)
        self.fake_run("U=12", 1, 0.93)
        r = self.sweep("merge", str(self.study), "--values", "12")
        self.assertIn("1/1 complete", r.stdout)

    def test_slurm_output_goes_to_the_study_folder(self):
        self.sweep("export", str(self.study))
        script = (self.out / "volts" / "slurm.sh").read_text()
        line = next(s for s in script.splitlines() if s.startswith("#SBATCH --output="))
        path = line.split("=", 1)[1]
        self.assertTrue(os.path.isabs(path), line)
        self.assertEqual(Path(path).parent, self.out / "volts" / "logs")
        self.assertTrue((self.out / "volts" / "logs").is_dir(), "Slurm does not create it itself")

    def test_summarize_reads_the_seeds_the_runs_were_made_with(self):
        self.fake_run("U=12", 1, 0.93)
        self.fake_run("U=12", 2, 0.91)
        docs = self.tmp / "docs"
        r = self.run_script(SUMMARIZE, str(self.study), "--out", str(self.out), "--docs", str(docs),
                            "--seeds", "1,2", "--no-figures")
        row = next(line for line in r.stdout.splitlines() if line.startswith("| 12 "))
        self.assertIn("| 2/2 |", row)
        self.assertIn("0.92 ± 0.01", row)
        r = self.run_script(SUMMARIZE, str(self.study), "--out", str(self.out), "--docs", str(docs),
                            "--seeds", "1,2", "--values", "12", "--no-figures")
        self.assertNotIn("| 2.4 ", r.stdout)
        r = self.run_script(SUMMARIZE, str(self.study), "--out", str(self.out), "--docs", str(docs),
                            "--seeds", "one", expect=2)
        self.assertIn("--seeds", r.stderr)

    def test_a_closed_pipe_is_not_a_traceback(self):
        p = subprocess.run(f"{sys.executable} {SWEEP} plan {self.study} --out {self.out} --seeds "
                           f"{','.join(str(s) for s in range(400))} | head -n 1",
                           shell=True, capture_output=True, text=True, cwd=self.tmp)
        self.assertEqual(len(p.stdout.splitlines()), 1)
        self.assertNotIn("Traceback", p.stderr)
        self.assertNotIn("BrokenPipe", p.stderr)


if __name__ == "__main__":
    unittest.main()
