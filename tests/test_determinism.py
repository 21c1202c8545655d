"""Verdicts do not depend on the machine's load: the same JSON beside two busy CPU hogs.

Every budget in auvform is a work count (docs/theory.md §3), so a loaded runner must print
exactly what a quiet one prints, timings aside. The fake-clock tests (tests/test_soundness.py,
tests/test_sweep.py) cover a clock that races; this one runs real processes under real load.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
HOG = "import itertools\nfor _ in itertools.count(): pass\n"


def _untimed(doc: Any) -> Any:
    """The document without its wall-clock fields (``seconds``, ``process_seconds``)."""
    if isinstance(doc, dict):
        return {k: _untimed(v) for k, v in doc.items() if k != "seconds" and k != "process_seconds"}
    if isinstance(doc, list):
        return [_untimed(v) for v in doc]
    return doc


def _certify(*files: Path) -> Any:
    out = subprocess.run(
        [sys.executable, "-m", "auvform", "certify", *map(str, files), "--format", "json"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode in (0, 1), out.stderr
    return json.loads(out.stdout)


@contextmanager
def _hogs(k: int = 2) -> Iterator[None]:
    procs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(k)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def test_untimed_drops_only_timings() -> None:
    doc = {"verdict": "certified", "seconds": 1.0, "checks": [{"seconds": 2, "rho": 0.5}]}
    assert _untimed(doc) == {"verdict": "certified", "checks": [{"rho": 0.5}]}


def test_same_json_alone_and_beside_two_cpu_hogs() -> None:
    # Example 3 takes the longest path: product search, SDP, verification, simulation
    alone = _certify(CONFIGS / "paper-example-3.yaml")
    with _hogs():
        loaded = _certify(CONFIGS / "paper-example-3.yaml")
    assert [r["verdict"] for r in alone["results"]] == ["certified"]
    assert any("seconds" in c for c in alone["results"][0]["checks"])  # timings are there
    assert _untimed(loaded) == _untimed(alone)


@pytest.mark.slow
def test_same_json_beside_hogs_for_every_shipped_config() -> None:
    files = sorted(CONFIGS.glob("*.yaml"))
    alone = _certify(*files)
    with _hogs(4):
        loaded = _certify(*files)
    assert _untimed(loaded) == _untimed(alone)
