#!/usr/bin/python3
"""Summarise a study: a Markdown table beside the paper's scores, and the paper-style figures.

  summarize_study.py config/studies/voltage.yaml [--out runs/studies] [--seeds 1,2] [--docs docs/results/studies]

Writes <docs>/<study>/README.md (the table), learning.png, inference.png and plateau_box.png,
from whatever run folders exist under <out>/<study>/ (missing runs show as "—").
"""
from __future__ import annotations

import argparse
import shutil
import statistics
import sys
from pathlib import Path


from studies.plots import inference_figure, learning_figure, plateau_box_figure  # noqa: E402
from studies.results import PaperData, collect, markdown_table, summarise  # noqa: E402
from studies.study import ROOT, StudyError, load_study, select_values  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("study", nargs="+", help="study files (config/studies/*.yaml)")
    ap.add_argument("--out", action="append",
                    help="where the run folders are (default runs/studies); repeatable: a run is "
                         "taken from the first root where it is complete")
    ap.add_argument("--archive", action="store_true",
                    help="copy each complete run's small files (summary, configs, curves, log) "
                         "into the docs folder, which is itself a root for --out later")
    ap.add_argument("--docs", default="docs/results/studies", help="where to write the summary")
    ap.add_argument("--paper-dir", default=str(ROOT / "data" / "paper"))
    ap.add_argument("--seeds", help="comma-separated seeds the runs were made with (as given to "
                                    "sweep.py; default: the study's)")
    ap.add_argument("--values", help="comma-separated subset of the study's values (as sweep.py)")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--compare", metavar="STUDY",
                    help="add a column with another study's best scores for the same values "
                         "(e.g. config/studies/baseline_voltage.yaml beside the DQN's)")
    ap.add_argument("--command", default="", help="the command that produced the runs, for the README")
    ap.add_argument("--note", default="", help="a paragraph for the README (budget, preset, load)")
    args = ap.parse_args(argv)
    args.out = args.out or ["runs/studies"]
    try:
        seeds = [int(x) for x in args.seeds.split(",")] if args.seeds else None
    except ValueError:
        ap.error(f"--seeds {args.seeds}: expected comma-separated integers, e.g. 1,2")
    paper = PaperData(Path(args.paper_dir))
    status = 0
    compare = None
    if args.compare:
        try:
            other = load_study(args.compare)
        except StudyError as e:
            print(f"summarize_study: {e}", file=sys.stderr)
            return 2
        other_rows = summarise(other, collect_roots(other, args.out, seeds), paper)
        compare = (other.agent if other.agent != "dqn" else other.name,
                   {r.label: r.best for r in other_rows})
    for f in args.study:
        try:
            study = load_study(f)
        except StudyError as e:
            print(f"summarize_study: {e}", file=sys.stderr)
            status = 2
            continue
        try:
            if args.values:
                chosen = select_values(study, args.values)
                study.values = [v for v in study.values if v.slug in chosen]
        except StudyError as e:
            print(f"summarize_study: {e}", file=sys.stderr)
            status = 2
            continue
        results = collect_roots(study, args.out, seeds)
        rows = summarise(study, results, paper)
        table = markdown_table(study, rows, compare)
        docs_root = (ROOT / args.docs) if not Path(args.docs).is_absolute() else Path(args.docs)
        docs = docs_root / study.name
        docs.mkdir(parents=True, exist_ok=True)
        if args.archive:
            archive(study, results, docs_root, seeds)

        complete = [r for r in results if r.status == "complete"]
        budgets = sorted({int(r.summary["total_steps"]) for r in complete})
        walls = [float(r.summary["wall_s"]) for r in complete]
        lines = [f"# {study.title}", ""]
        if study.figure:
            lines += [f"Paper figure: {study.figure}. Study file: `{_rel(study.path)}`.", ""]
        if args.command:
            lines += ["Produced with:", "", "```", args.command, "```", ""]
        if budgets:
            b = ", ".join(f"{x:,}" for x in budgets)
            note = "" if study.steps is None or budgets == [study.steps] else \
                f" (the study file's budget is {study.steps:,}: these runs used a reduced one)"
            lines += [f"Training steps per run: {b}{note}. {len(complete)}/{len(results)} runs "
                      f"complete; total wall time {sum(walls):.0f} s "
                      f"(median {statistics.median(walls):.0f} s per run).", ""]
        else:
            lines += [f"No complete run yet under `{args.out[0]}/{study.name}/`.", ""]
        if args.note:
            lines += [args.note, ""]
        todo = [r for r in results if r.status != "complete"]
        if todo:
            by_value: dict = {}
            for r in todo:
                by_value.setdefault(r.job.value.label, []).append(
                    "" if r.job.seed is None else str(r.job.seed))
            cells = "; ".join(f"{label}" + (f" (seed {', '.join(s)})" if any(s) else "")
                              for label, s in by_value.items())
            lines += [f"**Missing** ({len(todo)} of {len(results)} runs not complete, shown as "
                      f"“—” or counted in “runs”): {cells}.", ""]
        if study.expected:
            lines += [f"Target: {study.expected}.", ""]
        src = study.paper.get("source")
        lines += [table]
        lines += ["“our best” is the best evaluation score of a run (mean normalised return over "
                  "the 10 start angles, paper §3), the best over seeds; “paper” the same for the "
                  "authors' run" + (f" ({src})" if src else " (data/paper/)") + ".", ""]
        if study.notes:
            lines += [study.notes, ""]
        if not args.no_figures:
            figs = []
            if study.agent != "baseline":  # nothing is trained: no curves, one evaluation
                figs += [("learning.png", learning_figure(study, results, paper, docs / "learning.png")),
                         ("inference.png", inference_figure(study, results, paper,
                                                            docs / "inference.png"))]
            figs += [("plateau_box.png", plateau_box_figure(study, results, paper,
                                                            docs / "plateau_box.png"))]
            for name, drawn in figs:
                if drawn:
                    lines += [f"![{name[:-4]}]({name})", ""]
                else:
                    (docs / name).unlink(missing_ok=True)
        (docs / "README.md").write_text("\n".join(lines))
        print(f"## {study.title}\n\n{table}\n-> {_rel(docs / 'README.md')}\n")
    return status


def collect_roots(study, roots: list, seeds) -> list:
    """Each job's result from the first root where that run is complete (else the first root's)."""
    per_root = [collect(study.jobs(Path(r), seeds=seeds)) for r in roots]
    return [next((r for r in alternatives if r.status == "complete"), alternatives[0])
            for alternatives in zip(*per_root)]


ARCHIVED = ("summary.json", "config.yaml", "plant.yaml", "learning.csv", "inference.csv", "train.log")


def archive(study, results: list, docs_root: Path, seeds) -> None:
    """The small files of every complete run, under the docs root in the run folders' layout, so
    the tables and figures can be remade from the repository alone (checkpoints stay out)."""
    for r, kept in zip(results, study.jobs(docs_root, seeds=seeds)):
        src, dst = ROOT / r.job.run_dir, ROOT / kept.run_dir
        if r.status != "complete" or src.resolve() == dst.resolve():
            continue
        dst.mkdir(parents=True, exist_ok=True)
        for name in ARCHIVED:
            if (src / name).is_file():
                shutil.copyfile(src / name, dst / name)


def _rel(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


if __name__ == "__main__":
    sys.exit(main())
