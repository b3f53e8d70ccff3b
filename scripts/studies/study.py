"""A study file (config/studies/*.yaml) and its expansion into jobs.

A study names an agent config, one parameter to sweep and its values, the seeds and the step
budget. Each (value, seed) becomes one job: a plain `pendulum-<agent> train ...` command line with
its own run folder, so that the same list can be run here, by GNU parallel or by Slurm.
"""
from __future__ import annotations

import dataclasses
import math
import os
import re
import shlex
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]  # the repository

# The agent programs; a study may also name any program with `program:` (tests use a fake one).
AGENT_PROGRAMS = {"dqn": "pendulum-dqn", "qlearn": "pendulum-qlearn", "baseline": "pendulum-baseline"}
# Where each agent keeps its step budget (the study may override it with `steps_key:`).
DEFAULT_STEPS_KEYS = {"dqn": "dqn.total_timesteps", "qlearn": "qlearning.total_steps", "baseline": None}

STUDY_KEYS = {
    "name", "title", "figure", "agent", "program", "subcommand", "config", "parameter", "label",
    "values", "seeds", "steps", "steps_key", "set", "paper", "display_scale", "notes",
    "expected",
}
VALUE_KEYS = {"label", "set", "paper_value", "config"}
PAPER_KEYS = {"study", "scale", "scores", "source"}


class StudyError(ValueError):
    """A bad study file: the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class Value:
    label: str                 # what the table shows, e.g. "2.4"
    slug: str                  # folder name part, e.g. "U=2.4"
    overrides: tuple           # ((key, yaml text), ...) passed as --set key=value
    number: float | None       # for plotting on an axis, if the value is numeric
    paper_value: Any           # what to look up in the authors' data (None: not in it)
    config: Path | None = None  # this value's own agent config (else the study's)


@dataclasses.dataclass(frozen=True)
class Job:
    study: str
    value: Value
    seed: int | None
    run_dir: Path              # relative to the output root's parent when relative
    log: Path
    argv: tuple                # the agent's command line
    resume_argv: tuple | None = None  # continues an interrupted run folder (last.pb), if the agent can

    @property
    def name(self) -> str:
        return self.value.slug + ("" if self.seed is None else f"/seed{self.seed}")

    def shell_line(self) -> str:
        """One self-contained shell line: skip when complete; continue an interrupted run that can be
        continued (it has last.pb), else keep the partial folder aside and start afresh."""
        r = shlex.quote(str(self.run_dir))
        log = shlex.quote(str(self.log))
        logdir = shlex.quote(str(self.log.parent))
        cmd = " ".join(shlex.quote(a) for a in self.argv)
        fresh = (f"rm -rf {r}.partial; if [ -e {r} ]; then mv {r} {r}.partial; fi; mkdir -p {logdir}; "
                 f"{cmd} > {log} 2>&1;")
        if self.resume_argv is None:
            return f"test -f {r}/summary.json || {{ {fresh} }}"
        resume = " ".join(shlex.quote(a) for a in self.resume_argv)
        return (f"test -f {r}/summary.json || {{ if [ -f {r}/last.pb ]; then mkdir -p {logdir}; "
                f"{resume} >> {log} 2>&1; else {fresh} fi; }}")


@dataclasses.dataclass
class Study:
    path: Path
    name: str
    title: str
    figure: str
    agent: str
    program: str
    subcommand: str
    config: Path
    parameter: str
    label: str
    values: list
    seeds: list
    steps: int | None
    steps_key: str | None
    fixed: dict
    paper: dict
    display_scale: float
    notes: str
    expected: str

    def jobs(self, out_root: Path, bin_dir: Path | None = None, program: str | None = None,
             steps: int | None = None, extra_set: list | None = None,
             env: str | None = None, seeds: list | None = None,
             config: Path | None = None) -> list[Job]:
        """Every (value, seed) job, values outermost, in the file's order."""
        prog = program or self.program
        if bin_dir is not None and os.sep not in prog:
            prog = str(Path(bin_dir) / prog)
        budget = self.steps if steps is None else steps
        base = Path(out_root) / self.name
        chosen_seeds = self.seeds if seeds is None else seeds
        if self.parameter == "seed":
            chosen_seeds = [None]
        jobs = []
        for v in self.values:
            for seed in chosen_seeds:
                run_dir = base / v.slug / ("" if seed is None else f"seed{seed}")
                run_dir = Path(os.path.normpath(run_dir))
                log = base / "logs" / (v.slug + ("" if seed is None else f"_seed{seed}") + ".log")
                # --config replaces the study's config, not a value's own (Fig. 4's grids).
                cfg = v.config or config or self.config
                argv = [prog, self.subcommand, "--config", str(cfg), "--run-dir", str(run_dir)]
                sets = []
                if seed is not None:
                    sets.append(("seed", str(seed)))
                if budget is not None and self.steps_key:
                    sets.append((self.steps_key, str(budget)))
                sets += [(k, t) for k, t in self.fixed.items()]
                sets += list(v.overrides)
                for e in extra_set or []:
                    sets.append(tuple(e.split("=", 1)) if "=" in e else (e, ""))
                for k, t in sets:
                    argv += ["--set", f"{k}={t}"]
                if env:
                    argv += ["--env", env]
                # pendulum-dqn continues a run from its last.pb bit for bit (the same --set again).
                resume = tuple(argv + ["--resume", str(run_dir)]) \
                    if self.agent == "dqn" and self.subcommand == "train" and program is None else None
                jobs.append(Job(self.name, v, seed, run_dir, log, tuple(argv), resume))
        return jobs


def _yaml_text(v: Any) -> str:
    """A value as the agents' --set parser (YAML) reads it back unchanged."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (int, str)):
        return str(v)
    return yaml.safe_dump(v, default_flow_style=True).strip()


def _format(v: Any, scale: float) -> str:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    x = v * scale
    return f"{x:.6g}"


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.=+-]+", "_", text).strip("_")
    return s or "value"


def _repo_path(text: Any, key: str, src: str) -> Path:
    p = Path(str(text))
    if not isinstance(text, str) or p.is_absolute() or ".." in p.parts:
        raise StudyError(f"{src}: key '{key}' must be a path inside the repository, "
                         f"e.g. config/dqn-paper.yaml")
    return p


def load_study(path: str | os.PathLike) -> Study:
    path = Path(path)
    src = str(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise StudyError(f"{src}: no such study file") from None
    except yaml.YAMLError as e:
        raise StudyError(f"{src}: {e}") from None
    if not isinstance(doc, dict):
        raise StudyError(f"{src}: the top level must be a mapping")
    unknown = sorted(set(doc) - STUDY_KEYS)
    if unknown:
        raise StudyError(f"{src}: unknown key(s) {', '.join(repr(k) for k in unknown)}")

    def need(key, types, what):
        if key not in doc:
            raise StudyError(f"{src}: key '{key}' is required")
        if not isinstance(doc[key], types):
            raise StudyError(f"{src}: key '{key}' must be {what}")
        return doc[key]

    name = need("name", str, "a string")
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise StudyError(f"{src}: key 'name' must be a folder name ([A-Za-z0-9_.-]+)")
    agent = doc.get("agent", "dqn")
    if agent not in AGENT_PROGRAMS and "program" not in doc:
        raise StudyError(f"{src}: key 'agent' must be one of {sorted(AGENT_PROGRAMS)} "
                         f"(or give 'program')")
    program = doc.get("program") or AGENT_PROGRAMS[agent]
    # Relative to the repository root: jobs run there, so job lists work on any checkout.
    config = _repo_path(need("config", str, "a path"), "config", src)
    parameter = need("parameter", str, "a dotted key such as model.U")
    scale = doc.get("display_scale", 1.0)
    if not isinstance(scale, (int, float)) or isinstance(scale, bool):
        raise StudyError(f"{src}: key 'display_scale' must be a number")
    short = parameter.split(".")[-1]

    raw_values = need("values", list, "a list")
    if not raw_values:
        raise StudyError(f"{src}: key 'values' must not be empty")
    values, slugs = [], set()
    for i, rv in enumerate(raw_values):
        where = f"values[{i}]"
        if isinstance(rv, dict):
            bad = sorted(set(rv) - VALUE_KEYS)
            if bad:
                raise StudyError(f"{src}: unknown key(s) {', '.join(repr(k) for k in bad)} in '{where}'")
            if "label" not in rv or not isinstance(rv["label"], str):
                raise StudyError(f"{src}: key '{where}.label' is required (a string)")
            sets = rv.get("set", {}) or {}
            if not isinstance(sets, dict) or not (sets or "config" in rv):
                raise StudyError(f"{src}: key '{where}.set' must be a non-empty mapping key: value "
                                 f"(or give '{where}.config')")
            value_config = _repo_path(rv["config"], f"{where}.config", src) if "config" in rv else None
            overrides = tuple((str(k), _yaml_text(x)) for k, x in sets.items())
            label = rv["label"]
            num = None
            paper_value = rv.get("paper_value")
        else:
            value_config = None
            if isinstance(rv, (list, dict)) or rv is None:
                raise StudyError(f"{src}: '{where}' must be a scalar or a mapping with label and set")
            if parameter == "seed" and (not isinstance(rv, int) or isinstance(rv, bool)):
                raise StudyError(f"{src}: '{where}' must be an integer seed")
            overrides = () if parameter == "seed" else ((parameter, _yaml_text(rv)),)
            if parameter == "seed":
                overrides = (("seed", str(rv)),)
            label = _format(rv, scale)
            num = float(rv) if isinstance(rv, (int, float)) and not isinstance(rv, bool) else None
            paper_value = rv
        slug = _slug(f"{short}={label}") if not isinstance(rv, dict) else _slug(label)
        if slug in slugs:
            raise StudyError(f"{src}: '{where}' repeats the value '{label}'")
        slugs.add(slug)
        values.append(Value(label, slug, overrides, num, paper_value, value_config))

    seeds = doc.get("seeds", [1])
    if parameter == "seed":
        if "seeds" in doc:
            raise StudyError(f"{src}: key 'seeds' must be absent when the swept parameter is 'seed'")
        seeds = [None]
    elif (not isinstance(seeds, list) or not seeds
          or not all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)):
        raise StudyError(f"{src}: key 'seeds' must be a non-empty list of integers")
    if parameter != "seed" and len(set(seeds)) != len(seeds):
        raise StudyError(f"{src}: key 'seeds' repeats a seed")

    steps = doc.get("steps")
    if steps is not None and (not isinstance(steps, int) or isinstance(steps, bool) or steps <= 0):
        raise StudyError(f"{src}: key 'steps' must be a positive integer")
    steps_key = doc.get("steps_key", DEFAULT_STEPS_KEYS.get(agent))
    if steps is not None and not steps_key:
        raise StudyError(f"{src}: key 'steps_key' is required with 'steps' for agent '{agent}'")

    fixed = doc.get("set", {}) or {}
    if not isinstance(fixed, dict):
        raise StudyError(f"{src}: key 'set' must be a mapping key: value")
    fixed = {str(k): _yaml_text(v) for k, v in fixed.items()}

    paper = doc.get("paper", {}) or {}
    if not isinstance(paper, dict):
        raise StudyError(f"{src}: key 'paper' must be a mapping")
    bad = sorted(set(paper) - PAPER_KEYS)
    if bad:
        raise StudyError(f"{src}: unknown key(s) {', '.join(repr('paper.' + k) for k in bad)}")
    if "scale" in paper and (not isinstance(paper["scale"], (int, float)) or paper["scale"] == 0):
        raise StudyError(f"{src}: key 'paper.scale' must be a non-zero number")
    if "scores" in paper and not isinstance(paper["scores"], dict):
        raise StudyError(f"{src}: key 'paper.scores' must map a value's label to a score")

    return Study(
        path=path, name=name, title=str(doc.get("title", name)), figure=str(doc.get("figure", "")),
        agent=agent, program=program, subcommand=str(doc.get("subcommand", "train")),
        config=config, parameter=parameter, label=str(doc.get("label", parameter)), values=values,
        seeds=seeds, steps=steps, steps_key=steps_key, fixed=fixed, paper=paper,
        display_scale=float(scale), notes=str(doc.get("notes", "")).strip(),
        expected=str(doc.get("expected", "")).strip(),
    )


def values_match(ours: Any, theirs: str, scale: float) -> bool:
    """Does a value of ours equal the authors' `theirs` (a CSV cell) times `scale`?"""
    if isinstance(ours, bool) or not isinstance(ours, (int, float)):
        return str(ours) == theirs
    try:
        t = float(theirs) * scale
    except ValueError:
        return False
    return math.isclose(float(ours), t, rel_tol=1e-6, abs_tol=1e-12)


def _matches(value: Value, text: str) -> bool:
    """A --values entry names a value by its label, its folder name or (numbers) its number:
    "12.0", "12" and "U=12" all name the value shown as 12."""
    if text in (value.label, value.slug):
        return True
    if value.number is None:
        return False
    try:
        return math.isclose(float(text), value.number, rel_tol=1e-9, abs_tol=1e-12)
    except ValueError:
        return False


def select_values(study: Study, spec: str) -> set:
    """The slugs of the values --values names; every entry must name one (no silent drops)."""
    entries = [e.strip() for e in spec.split(",") if e.strip()]
    if not entries:
        raise StudyError(f"--values {spec!r}: no value given")
    chosen, unknown = set(), []
    for e in entries:
        hits = [v.slug for v in study.values if _matches(v, e)]
        if hits:
            chosen.update(hits)
        else:
            unknown.append(e)
    if unknown:
        raise StudyError(f"--values: {', '.join(unknown)} {'is' if len(unknown) == 1 else 'are'} "
                         f"not among the values of {study.path} "
                         f"({', '.join(v.label for v in study.values)})")
    return chosen
