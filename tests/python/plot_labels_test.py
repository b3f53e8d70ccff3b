#!/usr/bin/python3
"""The authors' curves in the plots carry a readable legend ("paper, 12 V"), not the authors'
folder name ("tension-perf 12"): scripts/plot_dqn.py's legends (read from the figure it saves) and
the dashboard's curve label. scripts/ is on PYTHONPATH (tests/python/CMakeLists.txt)."""
import os
import sys
import tempfile

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import plot_dqn  # noqa: E402

legends = []
matplotlib.figure.Figure.savefig = lambda fig, *a, **k: legends.extend(
    t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts())
with tempfile.TemporaryDirectory() as run:
    with open(os.path.join(run, "learning.csv"), "w") as f:
        f.write("episode,return,length,cumulative_steps,wall_s,epsilon\n0,-0.5,800,800,1.0,0.17\n")
    with open(os.path.join(run, "inference.csv"), "w") as f:
        f.write("train_step,episode_index,theta0,return,length\n5000,0,0.17,0.1,800\n")
    with open(os.path.join(run, "config.yaml"), "w") as f:
        f.write("model:\n  U: 12.0\n")
    sys.argv = ["plot_dqn.py", run, "--out", os.path.join(run, "x.png")]
    plot_dqn.main()
check("paper, 12 V" in legends, f"plot_dqn.py: the authors' curves are 'paper, 12 V' ({legends})")
check(not any("tension-perf" in t for t in legends), "plot_dqn.py: no legend names the authors' folder")
from paper_labels import paper_label  # noqa: E402
for study, value, label in (("static-friction", "0.5", "paper, f_c = 0.5 m/s²"), ("seeds", "3", "paper, seed 3")):
    check(paper_label(study, value) == label, f"{study} {value} reads '{label}'")

import dashboard  # noqa: E402
curves = dashboard.paper_curves("tension-perf", 12)
check(curves is not None and curves["label"] == "paper, 12 V", "dashboard: the authors' curve is 'paper, 12 V'")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
