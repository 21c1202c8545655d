"""Benchmark: 1,000 Monte-Carlo runs of the paper's Example 3 (4 followers, 3-D, delays 1-4,
5,200 steps) — a plain per-vehicle Python loop against auvform's vectorized simulator.

The plain loop runs a sample of the runs (its time is linear in the number of runs) and is
scaled to 1,000; auvform runs all 1,000 as a whole process (`auvform simulate --runs 1000`).

Run: python bench/simulate.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
RUNS = 1000
SAMPLE = 3


def plain_loop(runs: int) -> float:
    """Controller (17) vehicle by vehicle, channel by channel, in plain Python."""
    from auvform.config import load
    from auvform.paths import leader_path

    fleet = load(ROOT / "configs" / "paper-example-3.yaml")
    g, top = fleet.gains, fleet.topologies[0]
    n, K = fleet.followers, 5200
    b = top.leader_links.tolist()
    a = top.adjacency.tolist()
    offs = [[0, 20, 0], [20, 0, 0], [0, -20, 0], [-20, 0, 0]]
    t = np.arange(K + 1) * g.T
    lp, lv = leader_path("paper-3d").sample(t)
    lp, lv = lp.tolist(), lv.tolist()
    t0 = time.perf_counter()
    for r in range(runs):
        rng = np.random.default_rng([0, r])
        x = [[[90 + 10 * rng.random(), 10 * rng.random(), rng.random()] for _ in range(n)]]
        v = [[[0.0, 0.0, 0.0] for _ in range(n)]]
        delays = rng.integers(1, 5, size=K).tolist()
        for k in range(K):
            d = delays[k]
            kd = max(k - d, 0)
            xn, vn = [], []
            for i in range(n):
                deg = b[i] + sum(a[i])
                xi, vi = [], []
                for c in range(3):
                    u = g.alpha * b[i] * (lp[kd][c] - (x[k][i][c] - offs[i][c]))
                    u += g.beta * b[i] * (lv[kd][c] - v[k][i][c])
                    for j in range(n):
                        if a[i][j]:
                            u += g.alpha * ((x[kd][j][c] - offs[j][c]) - (x[k][i][c] - offs[i][c]))
                            u += g.beta * (v[kd][j][c] - v[k][i][c])
                    u += g.alpha * d * g.T * deg * v[kd][i][c]
                    xi.append(x[k][i][c] + g.T * v[k][i][c])
                    vi.append(v[k][i][c] + g.T * u)
                xn.append(xi)
                vn.append(vi)
            x.append(xn)
            v.append(vn)
    return time.perf_counter() - t0


def ours(repeat: int = 3) -> float:
    from _common import whole_process

    secs, r = whole_process(
        [
            "simulate",
            str(ROOT / "configs" / "paper-example-3.yaml"),
            "--runs",
            str(RUNS),
            "-f",
            "json",
        ],
        repeat=repeat,
    )
    assert r.returncode == 0, r.stderr
    return secs


def in_process(repeat: int = 3) -> tuple[float, float]:
    """Best wall and CPU seconds of `auvform.simulate.simulate` (no imports, no output)."""
    from auvform.config import load
    from auvform.simulate import simulate, spec_from_fleet

    fleet = load(ROOT / "configs" / "paper-example-3.yaml")
    spec = spec_from_fleet(fleet, runs=RUNS)
    best = (float("inf"), float("inf"))
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        simulate(fleet, spec).summary()
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def run(quick: bool = False) -> list:
    """Rows for bench/run.py (see its docstring)."""
    from _common import Row

    from auvform.simcore import threads

    sample = 1 if quick else SAMPLE
    ours_s = ours(1 if quick else 3)
    lib_s, lib_cpu = in_process(1 if quick else 3)
    plain = plain_loop(sample) / sample * RUNS
    base = f"per-vehicle Python loop ({sample} run{'s' if sample > 1 else ''}, scaled)"
    return [
        Row(
            f"simulate Example 3, {RUNS:,} runs × 5,200 steps (whole process)",
            base,
            plain,
            f"`auvform simulate --runs {RUNS}`" + ("" if quick else ", best of 3"),
            ours_s,
        ),
        Row(
            f"simulate Example 3, {RUNS:,} runs × 5,200 steps (in process)",
            base,
            plain,
            "`simulate()` + `summary()`: one block per free core",
            lib_s,
            f"CPU {lib_cpu:.2f} s for {lib_s:.2f} s wall; {threads()} thread(s) at this load",
        ),
    ]


def main() -> None:
    rows = run(quick="--quick" in sys.argv)
    print(f"{rows[0].baseline}: {rows[0].baseline_seconds:.0f} s for {RUNS} runs")
    for r in rows:
        print(f"{r.ours}: {r.ours_seconds:.2f} s, ratio plain / auvform {r.ratio:.0f}x {r.note}")


if __name__ == "__main__":
    main()
