"""The study summary: two fake run folders give the expected table beside the paper's scores."""
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
from studies.results import (PaperData, moving_average, plateau_per_angle,  # noqa: E402
                             inference_table)

STUDY = """\
name: two
title: two voltages
agent: dqn
config: config/baseline.yaml
parameter: model.U
label: "U [V]"
values: [5.9, 12.0, 3.0]
seeds: [1]
steps: 10000
paper: {study: tension-perf}
"""


def write_run(d: Path, best: float, per_angle_last: list):
    d.mkdir(parents=True)
    (d / "summary.json").write_text(
        f'{{"best_score": {best}, "best_step": 10000, "total_steps": 10000, "wall_s": 42.0, '
        f'"episodes": 20}}')
    with open(d / "learning.csv", "w") as f:
        f.write("episode,return,length,cumulative_steps,wall_s,epsilon\n")
        for e in range(40):
            f.write(f"{e},{best * e / 39},250,{250 * (e + 1)},{e},0.178\n")
    with open(d / "inference.csv", "w") as f:
        f.write("train_step,episode_index,theta0,return,length\n")
        for step, scale in [(5000, 0.5), (10000, 1.0)]:
            for i, r in enumerate(per_angle_last):
                f.write(f"{step},{i},{0.1745 - 0.0388 * i},{r * scale},800\n")


class Summary(unittest.TestCase):
    def setUp(self):
        self.tmp = Path(tempfile.mkdtemp(prefix="summary-test-"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_two_run_folders_give_the_expected_table_and_figures(self):
        study = self.tmp / "two.yaml"
        study.write_text(STUDY)
        out = self.tmp / "runs"
        write_run(out / "two" / "U=5.9" / "seed1", 0.80, [0.8] * 10)
        write_run(out / "two" / "U=12" / "seed1", 0.95, [0.9, 1.0] * 5)
        docs = self.tmp / "docs"
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "summarize_study.py"), str(study),
                            "--out", str(out), "--docs", str(docs)],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        md = (docs / "two" / "README.md").read_text()
        # The paper's best scores for 5.9 V and 12 V are 0.817 and 0.936 (data/paper/).
        self.assertIn("| 5.9 | 0.80 | 0.80 ± 0.00 | 1/1 | 0.82 | -0.02 | 42 |", md)
        self.assertIn("| 12 | 0.95 | 0.95 ± 0.00 | 1/1 | 0.94 | +0.01 | 42 |", md)
        # A value without runs nor paper data shows as missing, not as zero.
        self.assertIn("| 3 | — | — | 0/1 | — | — | — |", md)
        self.assertIn("2/3 runs complete", md)
        for png in ["learning.png", "inference.png", "plateau_box.png"]:
            data = (docs / "two" / png).read_bytes()
            self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n", png)
            self.assertGreater(len(data), 5000, png)
            self.assertIn(f"]({png})", md)
        # --compare puts another study's best scores in one more column (here: itself).
        r = subprocess.run([sys.executable, str(ROOT / "scripts" / "summarize_study.py"), str(study),
                            "--out", str(out), "--docs", str(docs), "--no-figures",
                            "--compare", str(study)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        md = (docs / "two" / "README.md").read_text()
        self.assertIn("| wall per run [s] | two |", md)
        self.assertIn("| 12 | 0.95 | 0.95 ± 0.00 | 1/1 | 0.94 | +0.01 | 42 | 0.95 |", md)

    def test_runs_from_two_roots_and_the_archive_in_the_docs(self):
        """A study whose runs are split over two roots (two machines, or runs kept in the docs
        and new ones) gives one table; --archive keeps each run's small files in the docs, from
        which the same table is remade when the run folders are gone."""
        study = self.tmp / "two.yaml"
        study.write_text(STUDY)
        old, new, docs = self.tmp / "old", self.tmp / "new", self.tmp / "docs"
        write_run(old / "two" / "U=5.9" / "seed1", 0.80, [0.8] * 10)
        write_run(new / "two" / "U=12" / "seed1", 0.95, [0.9, 1.0] * 5)
        (new / "two" / "U=5.9" / "seed1").mkdir(parents=True)  # incomplete here, complete in old
        cmd = [sys.executable, str(ROOT / "scripts" / "summarize_study.py"), str(study),
               "--docs", str(docs), "--no-figures"]
        r = subprocess.run(cmd + ["--out", str(new), "--out", str(old), "--archive"],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        table = (docs / "two" / "README.md").read_text()
        self.assertIn("| 5.9 | 0.80 | 0.80 ± 0.00 | 1/1 | 0.82 | -0.02 | 42 |", table)
        self.assertIn("| 12 | 0.95 | 0.95 ± 0.00 | 1/1 | 0.94 | +0.01 | 42 |", table)
        kept = docs / "two" / "U=12" / "seed1"
        self.assertEqual(sorted(p.name for p in kept.iterdir()),
                         ["inference.csv", "learning.csv", "summary.json"])
        shutil.rmtree(old)
        shutil.rmtree(new)
        r = subprocess.run(cmd + ["--out", str(docs)], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual((docs / "two" / "README.md").read_text(), table)

    def test_the_papers_best_scores(self):
        p = PaperData()
        run = p.run("tension-perf", 12.0, 1.0)
        self.assertAlmostEqual(run.best_score, 0.936, delta=0.0015)
        self.assertAlmostEqual(p.run("tension-perf", 2.4, 1.0).best_score, 0.067, delta=0.0015)
        self.assertAlmostEqual(p.run("static-friction", 11.66390864012042, 1.0).best_score, 0.03,
                               delta=0.005)
        self.assertAlmostEqual(p.run("encoder-noise", 0.017453292519943295, 1.0).best_score, 0.731,
                               delta=0.0015)
        self.assertAlmostEqual(p.run("experimental-vs-random", "random", 1.0).best_score, 0.919,
                               delta=0.0015)
        self.assertIsNone(p.run("tension-perf", 13.0, 1.0))
        self.assertEqual(len(run.inference[5000]), 10)
        self.assertGreater(len(run.learning_steps), 100)

    def test_moving_average_and_plateau(self):
        self.assertEqual(moving_average([1, 2, 3, 4], 2), [1, 1.5, 2.5, 3.5])
        table = {5000: [0.0, 0.0], 10000: [0.5, 0.7], 15000: [0.7, 0.9]}
        self.assertEqual(plateau_per_angle(table), [0.7, 0.9])       # last third: 1 checkpoint
        self.assertEqual(plateau_per_angle(table, 2 / 3), [0.6, 0.8])
        self.assertEqual(inference_table(self.tmp), {})


if __name__ == "__main__":
    unittest.main()
