"""Run every benchmark against its naive baseline and write the table the README shows.

Every ``bench/*.py`` module with a ``run(quick: bool) -> list[Row]`` function (``Row`` from
``bench/_common.py``, or any object with the same attributes) is a benchmark; each row times a
naive baseline and auvform *in the same run* and the table prints their ratio. A benchmark
script without ``run`` (e.g. ``startup.py``) is run as ``python bench/NAME.py`` in full runs and
its own output is appended verbatim (``headline.py``, the commands of issue 27, also in quick
runs, with its ``--quick``); ``fuzz.py`` is a fuzzer, not a benchmark, and is skipped.
``certfuzz.py`` (crafted certificates, issue 23) runs its quick profile with ``--quick`` (its
counts are appended; a finding fails the run) and is skipped in full runs (10,000 cases take
about an hour: run ``python bench/certfuzz.py`` on its own).
The table goes to ``docs/benchmarks.md`` and to stdout.

    python bench/run.py            # the full benchmarks (a few minutes)
    python bench/run.py --quick    # smaller samples, under a minute, no file: for CI
    python bench/run.py --only sweep,simulate
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import subprocess
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
NOT_BENCHMARKS = {"fuzz", "fuzz_cli"}  # fuzzers: long by design, no timing
QUICK_CHECKS = {"certfuzz": ["--quick"]}  # fuzzers whose quick profile --quick runs
SCRIPT_ARGS = {"remus": ["configs/paper-example-1.yaml", "--runs", "10"]}  # scripts needing a file
# scripts (no run(quick)) that also have a quick profile: run with these arguments by --quick
SCRIPT_QUICK_ARGS = {"headline": ["--quick"]}
sys.path.insert(0, str(ROOT))


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"bench_{path.stem}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up while the class is built
    spec.loader.exec_module(mod)
    return mod


def _fmt_s(x: float) -> str:
    if x >= 100:
        return f"{x:.0f} s"
    if x >= 1:
        return f"{x:.2f} s"
    if x >= 1e-3:
        return f"{x * 1e3:.1f} ms"
    return f"{x * 1e6:.1f} µs"


def table(rows, quick: bool, seconds: float) -> str:
    head = [
        "# Benchmarks",
        "",
        "Written by `python bench/run.py" + (" --quick" if quick else "") + "`; every row times a "
        "naive baseline and auvform in the same run, on the same machine "
        f"({platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"load average {os.getloadavg()[0]:.1f} at the end; {seconds:.0f} s in all).",
        "",
        "| benchmark | naive baseline | time | auvform | time | ratio |",
        "|---|---|---:|---|---:|---:|",
    ]
    body = [
        f"| {r.benchmark} | {r.baseline} | {_fmt_s(r.baseline_seconds)} | {r.ours} | "
        f"{_fmt_s(r.ours_seconds)} | {r.ratio:,.1f}× |"
        for r in rows
    ]
    notes = [f"- {r.benchmark}: {r.note}" for r in rows if r.note]
    return "\n".join(head + body + (["", *notes] if notes else [])) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller samples (CI, < 60 s)")
    ap.add_argument("--only", default="", help="comma-separated module names")
    ap.add_argument(
        "--out",
        default=None,
        help="markdown file to write (default: docs/benchmarks.md for full runs; "
        "--quick writes none unless asked, so CI never overwrites the README's numbers)",
    )
    args = ap.parse_args(argv)
    only = {x for x in args.only.split(",") if x}
    t0 = time.perf_counter()
    rows, failed = [], []
    raw: list[tuple[str, str]] = []
    for path in sorted((ROOT / "bench").glob("*.py")):
        if path.stem.startswith("_") or path.stem == "run" or (only and path.stem not in only):
            continue
        if path.stem in NOT_BENCHMARKS:
            continue
        if path.stem in QUICK_CHECKS:
            if not args.quick:
                print(f"bench/{path.name}: quick profile only (--quick)", file=sys.stderr)
                continue
            t1 = time.perf_counter()
            r = subprocess.run(
                [sys.executable, str(path), *QUICK_CHECKS[path.stem]],
                capture_output=True,
                text=True,
                cwd=ROOT,
                timeout=1800,
            )
            if r.returncode != 0:
                failed.append(path.stem)
            raw.append((path.name, (r.stdout + r.stderr).rstrip()))
            print(
                f"bench/{path.name}: quick profile in {time.perf_counter() - t1:.1f} s",
                file=sys.stderr,
            )
            continue
        mod = _load(path)
        run = getattr(mod, "run", None)
        if run is None:
            if args.quick and path.stem not in SCRIPT_QUICK_ARGS:
                print(f"bench/{path.name}: no run(quick); full runs only", file=sys.stderr)
                continue
            script_args = (
                SCRIPT_QUICK_ARGS[path.stem] if args.quick else SCRIPT_ARGS.get(path.stem, [])
            )
            t1 = time.perf_counter()
            r = subprocess.run(
                [sys.executable, str(path), *script_args],
                capture_output=True,
                text=True,
                cwd=ROOT,
                timeout=1800,
            )
            if r.returncode != 0:
                failed.append(path.stem)
                print(r.stdout + r.stderr, file=sys.stderr)
                continue
            raw.append((path.name, r.stdout.rstrip()))
            print(f"bench/{path.name}: script in {time.perf_counter() - t1:.1f} s", file=sys.stderr)
            continue
        t1 = time.perf_counter()
        try:
            got = list(run(args.quick))
        except Exception:  # a broken benchmark must not hide the others
            failed.append(path.stem)
            traceback.print_exc()
            continue
        rows += got
        print(
            f"bench/{path.name}: {len(got)} rows in {time.perf_counter() - t1:.1f} s",
            file=sys.stderr,
        )
    text = table(rows, args.quick, time.perf_counter() - t0)
    for name, output in raw:
        text += f"\n## bench/{name} (its own output)\n\n```\n{output}\n```\n"
    out = (
        args.out
        if args.out is not None
        else (None if args.quick else str(ROOT / "docs" / "benchmarks.md"))
    )
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text, encoding="utf-8")
    print(text)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
