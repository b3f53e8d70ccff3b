"""Reading what a study produced (run folders) and what the authors published (data/paper/).

Everything is read from whatever folders exist, so a study run over several machines is merged
by copying its run folders under one output root.
"""
from __future__ import annotations

import csv
import json
import math
import statistics
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from .study import ROOT, Job, Study, values_match

PAPER_DIR = ROOT / "data" / "paper"
EPISODE_STEPS = 800  # the paper's normalisation (return / 800)
SUMMARY_KEYS = ("best_score", "best_step", "total_steps", "wall_s", "episodes")


@dataclass
class RunResult:
    job: Job
    status: str                       # complete | incomplete | missing | bad
    summary: dict = field(default_factory=dict)
    problem: str = ""

    @property
    def best_score(self) -> float | None:
        v = self.summary.get("best_score")
        return float(v) if isinstance(v, (int, float)) else None


def read_run(job: Job, root: Path = ROOT) -> RunResult:
    run = root / job.run_dir
    if not run.is_dir():
        return RunResult(job, "missing")
    s = run / "summary.json"
    if not s.is_file():
        return RunResult(job, "incomplete")
    try:
        summary = json.loads(s.read_text())
    except (OSError, json.JSONDecodeError) as e:
        return RunResult(job, "bad", problem=f"{s}: {e}")
    if not isinstance(summary, dict):
        return RunResult(job, "bad", problem=f"{s}: not a JSON object")
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    if missing:
        return RunResult(job, "bad", summary, f"{s}: missing {', '.join(missing)}")
    return RunResult(job, "complete", summary)


def collect(jobs: list[Job], root: Path = ROOT) -> list[RunResult]:
    return [read_run(j, root) for j in jobs]


def write_merged_csv(results: list[RunResult], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["value", "seed", "status", *SUMMARY_KEYS, "run_dir"])
        for r in results:
            w.writerow([r.job.value.label, "" if r.job.seed is None else r.job.seed, r.status,
                        *[r.summary.get(k, "") for k in SUMMARY_KEYS], str(r.job.run_dir)])


def read_csv(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def learning_curve(run_dir: Path, window: int = 30) -> tuple[list, list]:
    """(cumulative_steps, moving average of the normalised return) from learning.csv."""
    rows = read_csv(run_dir / "learning.csv")
    steps = [float(r["cumulative_steps"]) for r in rows]
    returns = [float(r["return"]) for r in rows]
    return steps, moving_average(returns, window)


def moving_average(xs: list, window: int) -> list:
    """The mean of each value and the (window - 1) before it (fewer at the start)."""
    out, acc = [], 0.0
    for i, x in enumerate(xs):
        acc += x
        if i >= window:
            acc -= xs[i - window]
        out.append(acc / min(i + 1, window))
    return out


def inference_table(run_dir: Path) -> dict:
    """{train_step: [normalised return per episode_index]} from inference.csv."""
    table: dict = defaultdict(dict)
    for r in read_csv(run_dir / "inference.csv"):
        table[int(float(r["train_step"]))][int(r["episode_index"])] = float(r["return"])
    return {s: [e[i] for i in sorted(e)] for s, e in sorted(table.items())}


def plateau_per_angle(table: dict, fraction: float = 1 / 3) -> list:
    """Each start angle's return averaged over the last `fraction` of the checkpoints: the
    converged behaviour, less sensitive to one lucky checkpoint than the best score."""
    if not table:
        return []
    steps = sorted(table)
    tail = steps[-max(1, math.ceil(len(steps) * fraction)):]
    n = min(len(table[s]) for s in tail)
    return [statistics.fmean(table[s][i] for s in tail) for i in range(n)]


@dataclass
class PaperRun:
    inference: dict                   # {train_step: [normalised return per episode_index]}
    learning_steps: list
    learning_returns: list            # normalised, not averaged

    @property
    def best_score(self) -> float | None:
        if not self.inference:
            return None
        return max(statistics.fmean(v) for v in self.inference.values())


class PaperData:
    """The authors' DQN results (dqn_sim_*.csv), by study name and value."""

    def __init__(self, directory: Path = PAPER_DIR):
        self.directory = Path(directory)
        self._inference = read_csv(self.directory / "dqn_sim_inference.csv")
        self._learning = read_csv(self.directory / "dqn_sim_learning.csv")

    def run(self, paper_study: str, value, scale: float = 1.0) -> PaperRun | None:
        """One of the authors' runs: study `paper_study` at `value` (a number, or text such as a
        command-line "12", which matches the authors' 12.0; else compared as text)."""
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                pass
        inf: dict = defaultdict(dict)
        for r in self._inference:
            if r["study"] == paper_study and values_match(value, r["value"], scale):
                inf[int(r["train_step"])][int(r["episode_index"])] = (
                    float(r["episode_return"]) / EPISODE_STEPS)
        if not inf:
            return None
        steps, rets = [], []
        for r in self._learning:
            if r["study"] == paper_study and values_match(value, r["value"], scale):
                steps.append(float(r["cumulative_steps"]))
                rets.append(float(r["episode_return"]) / EPISODE_STEPS)
        return PaperRun({s: [e[i] for i in sorted(e)] for s, e in sorted(inf.items())}, steps, rets)


def paper_score(study: Study, value, paper: PaperData) -> tuple[float | None, PaperRun | None]:
    """The paper's best score for one of the study's values (and the authors' run, if any)."""
    scores = study.paper.get("scores")
    if scores is not None:
        s = scores.get(value.label)
        return (float(s) if isinstance(s, (int, float)) else None), None
    name = study.paper.get("study")
    if not name or value.paper_value is None:
        return None, None
    run = paper.run(name, value.paper_value, float(study.paper.get("scale", 1.0)))
    return (run.best_score if run else None), run


@dataclass
class Row:
    label: str
    number: float | None
    seeds: int
    complete: int
    best: float | None            # best over seeds of each run's best score
    mean: float | None
    spread: float | None          # standard deviation over seeds (0 for one seed)
    paper: float | None
    wall_s: float | None          # mean wall time of a complete run

    @property
    def difference(self) -> float | None:
        if self.best is None or self.paper is None:
            return None
        return self.best - self.paper


def summarise(study: Study, results: list[RunResult], paper: PaperData) -> list[Row]:
    by_value: dict = defaultdict(list)
    for r in results:
        by_value[r.job.value.slug].append(r)
    rows = []
    for v in study.values:
        rs = by_value.get(v.slug, [])
        scores = [r.best_score for r in rs if r.status == "complete" and r.best_score is not None]
        walls = [float(r.summary["wall_s"]) for r in rs if r.status == "complete"]
        p, _ = paper_score(study, v, paper)
        rows.append(Row(
            label=v.label, number=v.number, seeds=len(rs), complete=len(scores),
            best=max(scores) if scores else None,
            mean=statistics.fmean(scores) if scores else None,
            spread=statistics.pstdev(scores) if len(scores) > 1 else (0.0 if scores else None),
            paper=p, wall_s=statistics.fmean(walls) if walls else None))
    return rows


def _f(x, digits=2, signed=False):
    if x is None:
        return "—"
    return f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"


def markdown_table(study: Study, rows: list[Row], compare: tuple | None = None) -> str:
    """compare = (column title, {label: score}) adds one column, e.g. the baseline's scores."""
    extra_h, extra_s = (f" {compare[0]} |", "---|") if compare else ("", "")
    head = (f"| {study.label} | our best | mean ± sd over seeds | runs | paper | ours − paper "
            f"| wall per run [s] |{extra_h}\n|---|---|---|---|---|---|---|{extra_s}\n")
    body = ""
    for r in rows:
        ms = "—" if r.mean is None else f"{r.mean:.2f} ± {r.spread:.2f}"
        runs = f"{r.complete}/{r.seeds}"
        wall = "—" if r.wall_s is None else (f"{r.wall_s:.0f}" if r.wall_s >= 10 else f"{r.wall_s:.2g}")
        extra = f" {_f(compare[1].get(r.label))} |" if compare else ""
        body += (f"| {r.label} | {_f(r.best)} | {ms} | {runs} | {_f(r.paper)} "
                 f"| {_f(r.difference, signed=True)} | {wall} |{extra}\n")
    return head + body
