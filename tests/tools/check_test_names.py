#!/usr/bin/python3
"""Every test follows one name scheme, and every test in the sources runs under ctest.

Names are `component: behaviour` (lower-case component, then ': '). A Catch2 TEST_CASE that is not
registered (a filter character in its name, a test file left out of its executable, an executable
without catch_discover_tests) would silently never run; this check fails on it instead.

usage: check_test_names.py SOURCE_DIR BUILD_DIR
"""
import pathlib
import re
import subprocess
import sys

SCHEME = re.compile(r"^[a-z][a-z0-9-]*: \S")
TEST_CASE = re.compile(r'\bTEST_CASE\(\s*"((?:[^"\\]|\\.)*)"')


def registered(build: pathlib.Path) -> list[str]:
    out = subprocess.run(["ctest", "-N"], cwd=build, check=True, capture_output=True, text=True).stdout
    return [m.group(1) for m in re.finditer(r"^\s*Test\s+#\d+: (.*)$", out, re.M)]


def in_sources(src: pathlib.Path) -> dict[str, str]:
    cases = {}
    for f in sorted((src / "tests").rglob("*.cpp")):
        for m in TEST_CASE.finditer(f.read_text(encoding="utf-8")):
            cases[m.group(1).replace('\\"', '"')] = str(f.relative_to(src))
    return cases


def main() -> int:
    src, build = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    names = registered(build)
    problems = [f"registered test does not follow 'component: behaviour': {n!r}" for n in names
                if not SCHEME.match(n)]
    for case, where in in_sources(src).items():
        if any(c in case for c in ";[]\\,"):
            problems.append(f"{where}: TEST_CASE {case!r} has a character ctest or Catch treats as a filter")
        if not any(n.endswith(": " + case) or n.endswith(case) and SCHEME.match(n) for n in names):
            problems.append(f"{where}: TEST_CASE {case!r} is not registered with ctest")
    for p in problems:
        print(p, file=sys.stderr)
    print(f"{len(names)} registered tests checked; {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
