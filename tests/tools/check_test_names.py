#!/usr/bin/python3
"""Every test follows one name scheme, and every test in the sources runs under ctest.

Names are `component: behaviour` (lower-case component, then ': '). A Catch2 TEST_CASE that is not
registered (a filter character in its name, a test file left out of its executable, an executable
without catch_discover_tests) would silently never run; this check fails on it instead.

An executable that ctest runs whole (`add_test(... COMMAND target)`, e.g. once per environment)
registers its TEST_CASEs through that test; tests/gpio-sim/ runs only under scripts/gpio-sim/run.sh.

usage: check_test_names.py SOURCE_DIR BUILD_DIR
"""
import pathlib
import re
import subprocess
import sys

SCHEME = re.compile(r"^[a-z][a-z0-9-]*: \S")
# The name may be split into adjacent string literals over several lines.
TEST_CASE = re.compile(r'\bTEST_CASE\(\s*((?:"(?:[^"\\]|\\.)*"\s*)+)')
LITERAL = re.compile(r'"((?:[^"\\]|\\.)*)"')


def registered(build: pathlib.Path) -> list[str]:
    out = subprocess.run(["ctest", "-N"], cwd=build, check=True, capture_output=True, text=True).stdout
    return [m.group(1) for m in re.finditer(r"^\s*Test\s+#\d+: (.*)$", out, re.M)]


def run_whole(src: pathlib.Path) -> set[pathlib.Path]:
    """Sources of executables that an add_test runs as a whole."""
    files = set()
    for cm in (src / "tests").rglob("CMakeLists.txt"):
        text = cm.read_text(encoding="utf-8")
        for m in re.finditer(r"add_executable\((\w+)([^)]*)\)", text):
            target = m.group(1)
            if re.search(r"\bCOMMAND\s+(\$<TARGET_FILE:)?" + target + r"\b", text):
                files |= {cm.parent / w for w in m.group(2).split() if w.endswith(".cpp")}
    return files


def in_sources(src: pathlib.Path) -> dict[str, str]:
    cases = {}
    skip = run_whole(src)
    for f in sorted((src / "tests").rglob("*.cpp")):
        if f in skip or "gpio-sim" in f.parts:
            continue
        for m in TEST_CASE.finditer(f.read_text(encoding="utf-8")):
            name = "".join(LITERAL.findall(m.group(1))).replace('\\"', '"')
            cases[name] = str(f.relative_to(src))
    return cases


def main() -> int:
    src, build = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    names = registered(build)
    problems = [f"registered test does not follow 'component: behaviour': {n!r}" for n in names
                if not SCHEME.match(n)]
    for case, where in in_sources(src).items():
        if any(c in case for c in ";\\"):
            problems.append(f"{where}: TEST_CASE {case!r} has a character ctest or Catch treats as a filter")
        if not SCHEME.match(case):
            problems.append(f"{where}: TEST_CASE {case!r} does not start with 'component: '")
        elif case not in names:
            problems.append(f"{where}: TEST_CASE {case!r} is not registered with ctest")
    for p in problems:
        print(p, file=sys.stderr)
    print(f"{len(names)} registered tests checked; {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
