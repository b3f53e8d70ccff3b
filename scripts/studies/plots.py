"""Figures in the style of the paper's panels: ours on the left, the authors' on the right."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: works headless, in CI and over ssh
import matplotlib.pyplot as plt  # noqa: E402

from .results import (PaperData, inference_table, learning_curve, moving_average,  # noqa: E402
                      paper_score, plateau_per_angle)
from .study import ROOT, Study  # noqa: E402

DPI = 80  # small PNGs: they are committed


def _colours(n):
    cmap = plt.get_cmap("viridis")
    return [cmap(i / max(1, n - 1) * 0.9) for i in range(n)]


def _first_complete(results, value):
    for r in results:
        if r.job.value.slug == value.slug and r.status == "complete":
            return ROOT / r.job.run_dir
    return None


def _pair(title, study, ylabel):
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    axes[0].set_title(f"{title}: this work", fontsize=10)
    axes[1].set_title(f"{title}: paper (authors' data)", fontsize=10)
    for ax in axes:
        ax.set_xlabel("training steps")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(ylabel)
    fig.suptitle(study.title, fontsize=11)
    return fig, axes


def _finish(fig, axes, path):
    handles, labels = axes[0].get_legend_handles_labels()
    h2, l2 = axes[1].get_legend_handles_labels()
    if len(l2) > len(labels):
        handles, labels = h2, l2
    if labels:
        fig.legend(handles, labels, loc="center right", fontsize=8, title=None)
        fig.tight_layout(rect=(0, 0, 0.86, 1))
    else:
        fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def learning_figure(study: Study, results, paper: PaperData, path: Path, window: int = 30) -> bool:
    """30-episode moving average of the normalised return against cumulative steps."""
    fig, axes = _pair("learning", study, f"return / 800 ({window}-episode mean)")
    drawn = False
    for v, c in zip(study.values, _colours(len(study.values))):
        run = _first_complete(results, v)
        if run is not None:
            steps, avg = learning_curve(run, window)
            if steps:
                axes[0].plot(steps, avg, color=c, lw=1.2, label=f"{study.label} = {v.label}")
                drawn = True
        _, pr = paper_score(study, v, paper)
        if pr is not None and pr.learning_steps:
            axes[1].plot(pr.learning_steps, moving_average(pr.learning_returns, window), color=c,
                         lw=1.2, ls="--", label=f"{study.label} = {v.label}")
            drawn = True
    _finish(fig, axes, path)
    return drawn


def inference_figure(study: Study, results, paper: PaperData, path: Path) -> bool:
    """The evaluation score (mean over the 10 start angles) at every checkpoint."""
    fig, axes = _pair("inference", study, "mean return / 800 over 10 start angles")
    drawn = False
    for v, c in zip(study.values, _colours(len(study.values))):
        run = _first_complete(results, v)
        if run is not None:
            t = inference_table(run)
            if t:
                axes[0].plot(list(t), [sum(e) / len(e) for e in t.values()], color=c, lw=1.2,
                             marker="." if len(t) < 40 else None, label=f"{study.label} = {v.label}")
                drawn = True
        _, pr = paper_score(study, v, paper)
        if pr is not None:
            axes[1].plot(list(pr.inference), [sum(e) / len(e) for e in pr.inference.values()],
                         color=c, lw=1.2, ls="--", label=f"{study.label} = {v.label}")
            drawn = True
    _finish(fig, axes, path)
    return drawn


def plateau_box_figure(study: Study, results, paper: PaperData, path: Path) -> bool:
    """Fig. 6d style: per value, the plateau return of each of the 10 start angles (ours and
    the authors' side by side). Plateau = the mean over the last third of the checkpoints."""
    ours, theirs = [], []
    for v in study.values:
        run = _first_complete(results, v)
        ours.append(plateau_per_angle(inference_table(run)) if run is not None else [])
        _, pr = paper_score(study, v, paper)
        theirs.append(plateau_per_angle(pr.inference) if pr is not None else [])
    if not any(ours) and not any(theirs):
        return False
    n = len(study.values)
    fig, ax = plt.subplots(figsize=(max(5, 1.0 * n + 2), 3.6))
    pos_o = [i * 3 + 0.6 for i in range(n)]
    pos_p = [i * 3 + 1.4 for i in range(n)]
    kw = dict(widths=0.7, patch_artist=True, manage_ticks=False)
    if any(ours):
        b = ax.boxplot([o or [float("nan")] for o in ours], positions=pos_o, **kw)
        for p in b["boxes"]:
            p.set_facecolor("#4c72b0")
    if any(theirs):
        b = ax.boxplot([t or [float("nan")] for t in theirs], positions=pos_p, **kw)
        for p in b["boxes"]:
            p.set_facecolor("#dd8452")
    ax.set_xticks([i * 3 + 1 for i in range(n)], [v.label for v in study.values],
                  rotation=30 if n > 6 else 0)
    ax.set_xlabel(study.label)
    ax.set_ylabel("plateau return / 800 per start angle")
    ax.grid(alpha=0.3, axis="y")
    ax.legend([plt.Rectangle((0, 0), 1, 1, fc="#4c72b0"), plt.Rectangle((0, 0), 1, 1, fc="#dd8452")],
              ["this work", "paper"], fontsize=8, loc="upper left")
    ax.set_title(study.title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True
