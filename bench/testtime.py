"""How long the tests take: the default suite (`python -m pytest`) and the README's fast subset.

Not a benchmark against a baseline: the README points here for "how long the tests take", and
`bench/run.py` appends this script's output to docs/benchmarks.md in full runs. Wall and CPU
seconds of each whole pytest process, with the load average (a shared machine inflates wall
times; the CPU seconds are the steadier figure).

Run: python bench/testtime.py [--fast-only]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FAST = [
    "tests/test_config.py",
    "tests/test_certify.py",
    "tests/test_cli.py",
    "tests/test_readme.py",
]
"""The README's fast subset (tests/test_readme.py checks the README names these files)."""


def timed(args: list[str]) -> tuple[float, float, int, str]:
    """(wall s, CPU s of the child, exit code, pytest's last line) of one pytest process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    last = (r.stdout.strip().splitlines() or [""])[-1]
    return wall, cpu, r.returncode, last


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast-only", action="store_true", help="time only the fast subset")
    a = ap.parse_args()
    cases = [("fast subset (README)", FAST)]
    if not a.fast_only:
        cases.insert(0, ("default suite: python -m pytest", []))
    print(f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f} at the start")
    code = 0
    for name, args in cases:
        wall, cpu, rc, last = timed(args)
        print(f"{name}: {wall:.0f} s wall, {cpu:.0f} s CPU, exit {rc} ({last})")
        code = code or rc
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return code


if __name__ == "__main__":
    sys.exit(main())
