"""Benchmark: `auvform margins` reusing certificates across points vs one certify per point.

In one run, in process (imports excluded), on the same fleet file and options:

* naive baseline: the code before issue 26, `auvform/margins.py` as of `BASELINE` (read from
  git and imported beside the current one): every point tested is a `certify(simulate=False)`
  call, the delay bound searched by doubling;
* auvform: `margins(fleet)`: the certificates found at earlier points re-verified at each new
  point, an SDP per diagonal block only when none verifies (`auvform/margins.py`);

and the whole `auvform margins FILE` process (imports included). Both searches must state the
same margins (checked: the statements are compared, and a difference is printed and fails the
run); wall and CPU seconds are printed, with the load average, since a shared machine inflates
wall times.

Run: python bench/margins.py [FILE] [--steps N] [--max-delay D]; `bench/run.py` calls `run`
(Example 3 in full, a shorter search with --quick).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
EX3 = ROOT / "configs" / "paper-example-3.yaml"
BASELINE = "8efeed5"
"""The commit whose `auvform/margins.py` is the baseline (main before issue 26)."""


def baseline_module() -> Any:
    """`auvform/margins.py` of `BASELINE`, imported as a module of its own."""
    import importlib.util
    import tempfile

    text = subprocess.run(
        ["git", "show", f"{BASELINE}:auvform/margins.py"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    path = Path(tempfile.mkdtemp()) / "margins_baseline.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("margins_baseline", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["margins_baseline"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    # fields added since the baseline, which today's `report.margins.statements` reads, take
    # their "absent" value: the age model's max_increase (None: the paper's arbitrary model)
    if not hasattr(mod.DelayMargin, "max_increase"):
        mod.DelayMargin.max_increase = None
    return mod


def _timed(fn: Any) -> tuple[Any, float, float]:
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def compare(file: Path, steps: int, max_delay: int) -> dict[str, Any]:
    """Both searches on ``file``: their margins, times and counts."""
    sys.path.insert(0, str(ROOT))
    from auvform.config import load
    from auvform.margins import margins
    from auvform.report.margins import statements

    fleet = load(file)
    base = baseline_module()
    new, new_wall, new_cpu = _timed(lambda: margins(fleet, steps=steps, max_delay=max_delay))
    old, old_wall, old_cpu = _timed(lambda: base.margins(fleet, steps=steps, max_delay=max_delay))
    t0 = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(
        [sys.executable, "-m", "auvform", "margins", str(file), "--steps", str(steps),
         "--max-delay", str(max_delay)],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    whole = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    whole_cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {
        "same": statements(new) == statements(old),
        "new": new,
        "old": old,
        "new_wall": new_wall,
        "new_cpu": new_cpu,
        "old_wall": old_wall,
        "old_cpu": old_cpu,
        "whole_wall": whole,
        "whole_cpu": whole_cpu,
        "whole_exit": proc.returncode,
    }


def _report(file: Path, c: dict[str, Any]) -> str:
    from auvform.report.margins import statements

    new, old = c["new"], c["old"]
    lines = [
        f"{file.name}: load average {os.getloadavg()[0]:.1f}",
        f"  baseline (certify at every point): {c['old_wall']:.1f} s wall, {c['old_cpu']:.1f} s "
        f"CPU, {old.certify_calls} certify calls (one per point)",
        f"  auvform (certificates reused): {c['new_wall']:.1f} s wall, {c['new_cpu']:.1f} s CPU, "
        f"{len(new.points)} points: {new.reused} by a reused certificate, {new.solves} SDP "
        f"solves, {new.certify_calls} certify calls",
        f"  whole process `auvform margins`: {c['whole_wall']:.1f} s wall, {c['whole_cpu']:.1f} s "
        f"CPU (exit {c['whole_exit']})",
        f"  ratio: ×{c['old_wall'] / c['new_wall']:.1f} wall, ×{c['old_cpu'] / c['new_cpu']:.1f} CPU",
        f"  same margins: {'yes' if c['same'] else 'NO'}",
    ]
    if not c["same"]:
        for a, b in zip(statements(old), statements(new)):
            if a != b:
                lines += [f"    baseline: {a}", f"    auvform:  {b}"]
    return "\n".join(lines)


def run(quick: bool) -> list[Any]:
    """One row for `bench/run.py`: Example 3 (full search; --quick: 1 bisection step, delay
    search up to 5)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from _common import Row

    steps, max_delay = (1, 5) if quick else (5, 8)
    c = compare(EX3, steps, max_delay)
    print(_report(EX3, c))
    assert c["same"], "the margins differ from the baseline's"
    new, old = c["new"], c["old"]
    return [
        Row(
            f"margins Example 3 (--steps {steps} --max-delay {max_delay})",
            f"certify at each of {old.certify_calls} points",
            c["old_wall"],
            f"{new.reused} points by reused certificates, {new.solves} SDP solves",
            c["new_wall"],
            note=f"same margins; CPU {c['old_cpu']:.1f} s vs {c['new_cpu']:.1f} s; whole "
            f"process {c['whole_wall']:.1f} s; load average {os.getloadavg()[0]:.1f}",
        )
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", nargs="?", default=str(EX3))
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--max-delay", type=int, default=8)
    a = ap.parse_args()
    c = compare(Path(a.file), a.steps, a.max_delay)
    print(_report(Path(a.file), c))
    return 0 if c["same"] else 1


if __name__ == "__main__":
    sys.exit(main())
