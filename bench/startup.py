"""Benchmark: start-up time of the `auvform` command (whole process), against `python -c pass`.

Runs each command several times as a fresh process and prints the median and the minimum wall
time, the interpreter's own start-up as the baseline, and what auvform adds on top of it. The
eager baseline is `python -c "import auvform.certification, auvform.cli"`: what every command paid
before the imports were made lazy (numpy, scipy, cvxpy through auvform/__init__.py).

Run: python bench/startup.py [--runs N] [--before DIR]   (DIR: a checkout of the code before,
e.g. ``git worktree add /tmp/before <commit>``; its ``--version`` is timed from there)
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "auvform"]

CASES = [
    ("python -c pass (baseline)", [sys.executable, "-c", "pass"]),
    ("auvform --version", [*CLI, "--version"]),
    ("auvform --help", [*CLI, "--help"]),
    ("auvform schema", [*CLI, "schema"]),
    ("auvform certify --help", [*CLI, "certify", "--help"]),
    (
        "eager imports (what main paid)",
        [sys.executable, "-c", "import auvform.certification, auvform.cli"],
    ),
]


def wall(cmd: list[str], cwd: Path = ROOT) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one process."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    t = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return t, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--before", type=Path, default=None)
    args = ap.parse_args()
    runs = args.runs
    cases = [(name, cmd, ROOT) for name, cmd in CASES]
    if args.before is not None:
        cases.append(("auvform --version (before)", [*CLI, "--version"], args.before))
    rows = []
    for name, cmd, cwd in cases:
        wall(cmd, cwd)  # warm the file cache
        runs_ = [wall(cmd, cwd) for _ in range(runs)]
        times = [w for w, _ in runs_]
        cpu = [c for _, c in runs_]
        rows.append((name, statistics.median(times), min(times), statistics.median(cpu)))
    base = rows[0][1]
    print(
        f"{'command':34} {'median s':>9} {'min s':>7} {'CPU s':>7} {'over python':>12} "
        f"{'× python':>9}"
    )
    for name, med, lo, cpu_ in rows:
        print(f"{name:34} {med:9.3f} {lo:7.3f} {cpu_:7.3f} {med - base:12.3f} {med / base:9.1f}")
    print(f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    version = rows[1][1]
    for name, med, _, _ in rows[5:]:
        print(f"--version is {med / version:.1f}× faster than {name}")


if __name__ == "__main__":
    main()
