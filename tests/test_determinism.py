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

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
HOG = "import itertools\nfor _ in itertools.count(): pass\n"


def _certify(*files: Path, timings: bool = False) -> str:
    out = subprocess.run(
        [sys.executable, "-m", "auvform", "certify", *map(str, files), "--format", "json"]
        + (["--timings"] if timings else []),
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode in (0, 1), out.stderr
    return out.stdout


@contextmanager
def _hogs(k: int = 2) -> Iterator[None]:
    procs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(k)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def test_same_json_bytes_twice_and_beside_two_cpu_hogs() -> None:
    """Identical input, identical output: the JSON document, byte for byte, alone, again and
    beside two CPU hogs (issue 23: ``seconds`` made two runs differ). Wall-clock times appear
    only with ``--timings``, in their own field."""
    # Example 3 takes the longest path: product search, SDP, verification, simulation
    alone = _certify(CONFIGS / "paper-example-3.yaml")
    again = _certify(CONFIGS / "paper-example-3.yaml")
    with _hogs():
        loaded = _certify(CONFIGS / "paper-example-3.yaml")
    assert json.loads(alone)["results"][0]["verdict"] == "certified"
    assert '"seconds":' not in alone and '"timings":' not in alone
    assert alone == again == loaded
    timed = json.loads(_certify(CONFIGS / "paper-example-3.yaml", timings=True))
    assert timed["timings"]["files"][0]["seconds"] > 0
    del timed["timings"]
    assert json.dumps(timed, indent=2) == alone.rstrip("\n")


def test_sweep_json_bytes_identical_twice() -> None:
    """`sweep` JSON had ``seconds``, ``microseconds_per_point`` and ``process_seconds``; they
    are now under ``timings``, with --timings only."""
    args = [sys.executable, "-m", "auvform", "sweep", str(CONFIGS / "paper-example-2.yaml")]
    args += ["--alpha", "0.1:0.4:4", "--beta", "0.5:1.5:4", "--T", "0.2", "-f", "json"]
    a, b = (subprocess.run(args, capture_output=True, text=True, timeout=120) for _ in range(2))
    assert a.returncode == 0 and a.stdout == b.stdout and '_seconds"' not in a.stdout
    timed = subprocess.run([*args, "--timings"], capture_output=True, text=True, timeout=120)
    t = json.loads(timed.stdout)["timings"]
    assert set(t) == {"grid_seconds", "microseconds_per_point", "process_seconds"}


def test_the_age_models_switching_check_has_no_wall_clock_field() -> None:
    """The age model's switching check carried the analysis' ``seconds`` in its detail, so
    two runs of examples/age-model.yaml differed; its detail is now the arbitrary model's
    (`auvform.certification.age.analysis_detail`) plus the model's own two keys."""
    example = CONFIGS.parent / "examples" / "age-model.yaml"
    first, second = _certify(example), _certify(example)
    assert '"seconds":' not in first and first == second
    (res,) = json.loads(first)["results"]
    sw = next(c for c in res["checks"] if c["name"] == "switching")
    assert sw["delay_model"] == "age, max increase 1" and "lower" in sw and "notes" in sw
