#!/usr/bin/python3
"""Every --help of every program and subcommand teaches: each option shows its default (CLI11's
"=VALUE", or "default" in its text), or is marked REQUIRED, or is a flag or a repeatable list; the
text ends with one "Example: <program> ..." line; and it mentions every option that the READMEs'
commands (code blocks and inline code) use with that program and subcommand."""
import argparse
import collections
import os
import pathlib
import re
import subprocess
import sys

# Under an emulator (cross build, tests/emulation.cmake) every wait is this many times longer.
TIME_SCALE = max(1.0, float(os.environ.get("PENDULUM_TIME_SCALE", "1")))

ap = argparse.ArgumentParser()
for name in ("dqn", "qlearn", "baseline", "sim", "lli", "sysid", "safe-pins"):
    ap.add_argument(f"--{name}")
ap.add_argument("--source", required=True)
a = ap.parse_args()
root = pathlib.Path(a.source)

SUBCOMMANDS = {"pendulum-dqn": ["train", "eval", "run", "robustness", "bench"], "pendulum-qlearn": ["train", "eval", "robustness", "bench"],
               "pendulum-baseline": ["eval", "bench"], "pendulum-sim": ["rollout", "replay"],
               "pendulum-lli": ["bench", "keygen"], "pendulum-sysid": ["record", "run", "fit"],
               "pendulum-lli-safe-pins": []}
binaries = {f"pendulum-{n}": getattr(a, n) for n in ("dqn", "qlearn", "baseline", "sim", "lli", "sysid") if getattr(a, n)}
if a.safe_pins:
    binaries["pendulum-lli-safe-pins"] = a.safe_pins
READMES = ["README.md", "agents/dqn/README.md", "agents/qlearn/README.md", "agents/baseline/README.md",
           "lli/README.md", "sim/README.md", "config/README.md", "docs/tutorial-python.md", "sysid/README.md",
           "lli/hw/README.md", "scripts/systemd/pendulum-lli.service.in"]
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def readme_options():
    """(program, subcommand or '') -> options used with it in the READMEs' commands."""
    used = collections.defaultdict(set)
    for name in READMES:
        path = root / name
        if not path.exists():
            continue
        text = path.read_text(encoding="utf-8")
        spans = re.findall(r"```[a-z]*\n(.*?)```", text, re.S)
        spans += re.findall(r"`([^`\n]+)`", re.sub(r"```[a-z]*\n.*?```", "", text, flags=re.S))
        spans += re.findall(r"^    (\S.*)$", text, re.M)  # indented code blocks
        if not name.endswith(".md"):
            spans.append(text)  # a unit file: its command lines
        for span in spans:
            for line in span.replace("\\\n", " ").splitlines():
                line = line.split(" #")[0]
                for prog, subs in SUBCOMMANDS.items():
                    for m in re.finditer(r"(?:^|[\s/;(|&\"$])" + re.escape(prog) + r"((?:\s+[^\s;|&)`]+)*)", line):
                        words = m.group(1).split()
                        sub = words[0] if words and words[0] in subs else ""
                        for w in words:
                            o = re.match(r"^--[a-z][a-z0-9-]*", w)
                            if o:
                                used[(prog, sub)].add(o.group(0))
    return used


OPTION_LINE = re.compile(r"^  (-\S+|[a-z][a-z0-9_-]*)(?: ((?:[A-Z]+(?::[A-Z-]+)?)(?:=\S*)?(?: \.\.\.)?))?(?:\s+(.*))?$")

helps = {}
for prog, binary in binaries.items():
    for sub in ["", *SUBCOMMANDS[prog]]:
        args = [binary, *([sub] if sub else []), "--help"]
        p = subprocess.run(args, capture_output=True, text=True, timeout=30 * TIME_SCALE)
        what = f"{prog}{' ' + sub if sub else ''} --help"
        check(p.returncode == 0, f"{what}: exit 0")
        text = p.stdout
        helps[(prog, sub)] = text
        lines = [l for l in text.splitlines() if l.strip()]
        check(lines and lines[-1].startswith(f"Example: {prog} ") and
              sum(l.startswith("Example:") for l in lines) == 1,
              f"{what}: ends with one 'Example: {prog} ...' line")
        in_options = False
        for line in text.splitlines():
            if line.startswith(("Options:", "Positionals:")):
                in_options = True
                continue
            if not line.startswith("  ") or not in_options:
                in_options = in_options and line.startswith("  ")
                continue
            m = OPTION_LINE.match(line)
            if not m or m.group(1) in ("-h,--help", "--help"):
                continue
            name, kind, desc = m.group(1), m.group(2) or "", m.group(3) or ""
            if re.match(r"^[a-z]", name) and prog == "pendulum-sim" or name in SUBCOMMANDS[prog]:
                continue  # a subcommand listed in the top-level help
            shown = ("=" in kind or "REQUIRED" in line or "default" in desc.lower() or kind == "" or
                     kind.endswith("..."))
            check(shown, f"{what}: {name} shows its default or is marked REQUIRED ({line.strip()})")

for (prog, sub), options in sorted(readme_options().items()):
    if (prog, sub) not in helps:
        continue
    text = helps[(prog, sub)]
    for o in sorted(options):
        check(re.search(re.escape(o) + r"\b", text) is not None,
              f"{prog}{' ' + sub if sub else ''} --help mentions {o} (used in the READMEs)")
check(len(readme_options()) >= 5, "the READMEs' commands were found")
check("checkpoint_every_steps" in helps.get(("pendulum-dqn", "train"), ""),
      "pendulum-dqn train --help names checkpoint_every_steps")
for preset in ("dqn-paper.yaml", "dqn-fast.yaml"):
    check("checkpoint_every_steps:" in (root / "config" / preset).read_text(), f"config/{preset} shows checkpoint_every_steps")

# The Python tool's --help is whole (argparse; no sentence cut short).
p = subprocess.run(["/usr/bin/python3", str(root / "scripts" / "dqn_checkpoint.py"), "--help"], capture_output=True,
                   text=True, timeout=60 * TIME_SCALE)
check(p.returncode == 0 and "Example:" in p.stdout and p.stdout.rstrip().endswith((".", ")")),
      "scripts/dqn_checkpoint.py --help: whole, with an example")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
