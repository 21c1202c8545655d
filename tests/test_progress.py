"""Issue 14: progress of long phases on stderr (auvform.progress, auvform.report.progress).

Progress is shown only when asked (``--progress``) or on a terminal, never on stdout, never with
``-q``, and it changes nothing: stdout and the exit code are the same with and without it.
"""

from __future__ import annotations

import json

from typer.testing import CliRunner

from auvform import progress
from auvform.cli import app
from auvform.report.progress import PhaseHandle, PlainLines

from .conftest import CONFIGS, ROOT

runner = CliRunner()
EX = ROOT / "examples"
EX1 = CONFIGS / "paper-example-1.yaml"
EX3 = CONFIGS / "paper-example-3.yaml"


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def without_clock(doc):
    """The document without its wall-clock fields (``seconds`` of a check, ``process_seconds``),
    which differ between any two runs (``microseconds_per_point`` of a sweep too)."""
    if isinstance(doc, dict):
        return {
            k: without_clock(v)
            for k, v in doc.items()
            if k not in ("seconds", "process_seconds", "microseconds_per_point")
        }
    if isinstance(doc, list):
        return [without_clock(v) for v in doc]
    return doc


def progress_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("auvform: progress: ")]


# --------------------------------------------------------------------------- the core API


def test_tick_is_silent_without_a_listener_and_scoped_to_the_block():
    seen: list[tuple[str, float, float | None]] = []
    progress.tick("x", 1, 2)  # nobody listens
    assert not progress.active()
    with progress.reporting(lambda p, d, t: seen.append((p, d, t))):
        assert progress.active()
        progress.tick("a", 1, 4)
        with progress.reporting(None):  # an inner block silences
            progress.tick("b", 1, 4)
        progress.tick("a", 2)
    progress.tick("c", 1, 1)
    assert seen == [("a", 1, 4), ("a", 2, None)]
    assert not progress.active()


def test_a_failing_listener_never_reaches_the_computation():
    def boom(phase, done, total):
        raise RuntimeError("display broke")

    with progress.reporting(boom):
        progress.tick("a", 1, 2)  # swallowed
        PhaseHandle(boom).add("b", 1, 2)


def test_plain_lines_one_per_new_tenth_and_again_on_a_new_run():
    said: list[str] = []
    lines = PlainLines(said.append)
    for k in range(1, 101):
        lines("search", k, 100)
    assert said == [f"auvform: progress: search {p} %" for p in range(0, 101, 10)]
    said.clear()
    lines("search", 5, 100)  # done went down: a new run of the phase
    lines("search", 6, 100)
    lines("other", 3, None)
    lines("other", 4, None)
    assert said == ["auvform: progress: search 0 %", "auvform: progress: other"]


def test_phase_handle_accumulates_increments_from_callbacks():
    seen: list[tuple[str, float, float | None]] = []
    h = PhaseHandle(lambda p, d, t: seen.append((p, d, t)))
    h.add("sim", 64, 200)
    h.add("sim", 64, 200)
    assert seen == [("sim", 64, 200), ("sim", 128, 200)]
    PhaseHandle(None).add("sim", 1, 2)  # off: nothing


def test_the_core_ticks_reach_a_listener_in_the_search_and_sdp():
    import numpy as np

    from auvform.quadsdp import quadratic_certificate
    from auvform.switching import search_products

    seen: list[tuple[str, float, float | None]] = []
    A = [np.array([[0.5, 0.4], [0.0, 0.3]]), np.array([[0.3, 0.0], [0.4, 0.5]])]
    with progress.reporting(lambda p, d, t: seen.append((p, d, t))):
        with_ticks = search_products(A, max_depth=5)
        cert = quadratic_certificate(A, [0.8, 0.95])
    without = search_products(A, max_depth=5)
    assert with_ticks == without  # the same result whether anyone listens
    phases = {p for p, _d, _t in seen}
    assert {"switching product search", "SDP solves (Clarabel)"} <= phases
    levels = [d for p, d, t in seen if p == "switching product search"]
    assert (
        levels == sorted(levels)
        and levels[0] == 1
        and all(t == 5 for p, _d, t in seen if p == "switching product search")
    )
    assert cert is not None


# --------------------------------------------------------------------------- the CLI


def test_certify_progress_on_stderr_only_and_the_same_json():
    plain = invoke("certify", EX3, "-f", "json")
    shown = invoke("certify", EX3, "-f", "json", "--progress")
    quiet = invoke("certify", EX3, "-f", "json", "--progress", "-q")
    assert plain.exit_code == shown.exit_code == quiet.exit_code == 0
    docs = [without_clock(json.loads(r.stdout)) for r in (plain, shown, quiet)]
    assert docs[0] == docs[1] == docs[2]  # identical results
    lines = progress_lines(shown.stderr)
    assert any("switching product search" in ln or "SDP" in ln for ln in lines)  # deciding
    assert any("simulation" in ln for ln in lines)  # the confirming simulation
    assert progress_lines(plain.stderr) == []  # stderr is not a terminal: none by default
    assert quiet.stderr == ""
    assert "progress" not in shown.stdout


def test_simulate_progress_and_the_same_summary():
    args = ("simulate", EX1, "-f", "json", "--duration", "20")
    plain, shown = invoke(*args), invoke(*args, "--progress")
    assert plain.exit_code == shown.exit_code
    assert plain.stdout == shown.stdout
    lines = progress_lines(shown.stderr)
    assert lines and lines[-1].endswith("100 %") and "simulation" in lines[-1]
    assert invoke(*args, "--progress", "-q").stderr == ""


def test_remus_run_reports_simulated_time_as_a_percentage():
    args = ("simulate", EX1, "--plant", "remus100", "-f", "json", "--duration", "3")
    plain, shown = invoke(*args), invoke(*args, "--progress")
    assert plain.stdout == shown.stdout and plain.exit_code == shown.exit_code
    lines = [ln for ln in progress_lines(shown.stderr) if "REMUS 100 runs" in ln]
    assert lines[0].endswith(" 0 %") and lines[-1].endswith("90 %")


def test_sweep_certification_phase_reports_progress():
    args = ("sweep", EX3, "--alpha", "0.1:0.3:3", "--beta", "0.5:1:3", "--T", "0.2", "-f", "json")
    plain, shown = invoke(*args), invoke(*args, "--progress")
    assert plain.exit_code == shown.exit_code == 0
    assert without_clock(json.loads(plain.stdout)) == without_clock(json.loads(shown.stdout))
    assert "auvform: certifying the best points" in shown.stderr
    assert any("certifying sweep points" in ln for ln in progress_lines(shown.stderr))


def test_margins_progress_only_when_asked():
    args = ("margins", EX1, "--steps", "0", "--max-delay", "1", "-f", "json")
    plain, shown, quiet = invoke(*args), invoke(*args, "--progress"), invoke(*args, "-q")
    assert plain.stdout == shown.stdout == quiet.stdout
    assert f"auvform: bisecting the margins of {EX1}" in shown.stderr
    assert "bisecting" not in plain.stderr and quiet.stderr == ""
    # the points are the progress ("point k of at most K", a line per tenth), not the inner
    # phases of each point (issue 26: 556 lines of "switching product search")
    said = progress_lines(shown.stderr)
    assert said and all(ln.startswith("auvform: progress: margins: point ") for ln in said), said
    total = int(said[0].rsplit(" ", 1)[1])
    assert len(said) <= 11 and all(f"of at most {total}" in ln for ln in said)
