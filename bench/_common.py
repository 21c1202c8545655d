"""Shared helpers of the benchmarks: a result row and whole-process timing."""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Row:
    """One benchmark line: a naive baseline and auvform, both timed in the same run."""

    benchmark: str
    baseline: str
    baseline_seconds: float
    ours: str
    ours_seconds: float
    note: str = ""

    @property
    def ratio(self) -> float:
        return self.baseline_seconds / self.ours_seconds if self.ours_seconds > 0 else float("inf")


def whole_process(args: list[str], repeat: int = 1) -> tuple[float, subprocess.CompletedProcess]:
    """Best wall time of ``python -m auvform ARGS`` over ``repeat`` runs (imports included)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "auvform", *args], capture_output=True, text=True, cwd=ROOT
        )
        best = min(best, time.perf_counter() - t0)
        out = r
    assert out is not None
    return best, out
