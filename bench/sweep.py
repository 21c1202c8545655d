"""Benchmark: a 10^6-point no-delay (α, β, T) sweep of a 4-follower fleet, and a delay sweep.

Naive baseline: one `np.linalg.eigvals(P)` per point (P of (10) filled in a preallocated array,
plus Theorem 1 from `auvform.theorems`), timed on a random sample of the grid and scaled to the
full grid. auvform: `sweep()`'s grid-evaluation time (`seconds` in the JSON) and the whole
`auvform sweep` process (imports, sweep, certifying the best point, JSON output).
For delay sweeps the lifted spectra dominate: their cost per point is printed beside a naive
per-point eigvals of the full lifted matrices Φ_d (2n(d_max+1) square).

Run: python bench/sweep.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from auvform.config import Delay, load
from auvform.spectra import lifted_delay_matrix
from auvform.sweep import Grid, sweep
from auvform.theorems import theorem1, theorem2
from auvform.topology import eigenvalues

ROOT = Path(__file__).resolve().parent.parent
FILE = ROOT / "configs" / "paper-example-2.yaml"
GRID = ("0.01:1:100", "0.01:2:100", "0.05:0.5:100")


def naive_per_point(
    grid: Grid, M: np.ndarray, lam: np.ndarray, sample: int = 3000, with_theorem: bool = False
) -> float:
    rng = np.random.default_rng(0)
    n = M.shape[0]
    P = np.zeros((2 * n, 2 * n))
    I = np.eye(n)
    pts = [
        (
            grid.alpha[rng.integers(grid.alpha.size)],
            grid.beta[rng.integers(grid.beta.size)],
            grid.T[rng.integers(grid.T.size)],
        )
        for _ in range(sample)
    ]
    t0 = time.perf_counter()
    for a, b, T in pts:
        P[:n, :n] = I
        P[:n, n:] = T * I
        P[n:, :n] = -a * T * M
        P[n:, n:] = I - b * T * M
        rho = np.max(np.abs(np.linalg.eigvals(P)))
        if with_theorem:
            bool(theorem1(lam, a, b, T).holds) and rho < 1
    return (time.perf_counter() - t0) / sample


def naive_delay_per_point(fleet, grid: Grid, delay: Delay, sample: int = 100) -> float:
    rng = np.random.default_rng(1)
    top = fleet.topologies[0]
    lam = eigenvalues(top)
    t0 = time.perf_counter()
    for _ in range(sample):
        a, b, T = (
            grid.alpha[rng.integers(grid.alpha.size)],
            grid.beta[rng.integers(grid.beta.size)],
            grid.T[rng.integers(grid.T.size)],
        )
        for d in delay.values:
            np.max(np.abs(np.linalg.eigvals(lifted_delay_matrix(top, a, b, T, d, delay.max))))
            theorem2(lam, a, b, T, d)
    return (time.perf_counter() - t0) / sample


def main() -> None:
    from auvform.sweep import parse_range

    fleet = load(FILE)
    grid = Grid(*(parse_range(x, n) for x, n in zip(GRID, ("alpha", "beta", "T"))))
    M, lam = fleet.topologies[0].M, eigenvalues(fleet.topologies[0])
    naive = naive_per_point(grid, M, lam)
    naive_thm = naive_per_point(grid, M, lam, with_theorem=True)
    res = min((sweep(fleet, grid) for _ in range(3)), key=lambda r: r.seconds)
    t0 = time.perf_counter()
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "auvform",
            "sweep",
            str(FILE),
            "--alpha",
            GRID[0],
            "--beta",
            GRID[1],
            "--T",
            GRID[2],
            "-f",
            "json",
        ],
        capture_output=True,
        text=True,
    )
    whole = time.perf_counter() - t0
    doc = json.loads(out.stdout)
    naive_total = naive * grid.points
    print(f"no-delay sweep, {grid.points} points, 4 followers:")
    print(f"  naive eigvals(P) per point: {naive * 1e6:.1f} µs -> {naive_total:.1f} s for the grid")
    print(f"  (with Theorem 1 per point as well: {naive_thm * 1e6:.1f} µs)")
    print(
        f"  auvform grid evaluation:    {res.seconds * 1e3:.1f} ms ({res.seconds / grid.points * 1e9:.1f} ns per point)"
    )
    print(f"  ratio (grid evaluation):    {naive_total / res.seconds:.0f}x")
    print(
        f"  auvform whole process:      {whole:.2f} s (reported seconds {doc['seconds'] * 1e3:.1f} ms, best {doc['best']['verdict']})"
    )
    print(f"  ratio (whole process):      {naive_total / whole:.0f}x")
    print(f"  disagreements theorem vs spectrum: {res.disagreements}")

    delay = Delay(1, 4, True)
    dgrid = Grid(
        parse_range("0.01:0.5:40", "alpha"),
        parse_range("0.05:2:40", "beta"),
        parse_range("0.1:0.5:3", "T"),
    )
    dres = sweep(fleet.with_delay(delay), dgrid)
    dnaive = naive_delay_per_point(fleet, dgrid, delay)
    per = dres.seconds / dgrid.points
    print(f"delay sweep d in 1..4, {dgrid.points} points:")
    print(f"  naive full-lift eigvals per point (4 delays): {dnaive * 1e6:.0f} µs")
    print(
        f"  auvform reduced-lift batched eigvals:         {per * 1e6:.0f} µs per point ({dres.seconds:.2f} s)"
    )
    print(
        f"  ratio: {dnaive / per:.1f}x; Theorem 2 accepts {dres.theorem_accepts_unstable} unstable points, rejects {dres.theorem_rejects_stable} stable ones"
    )


if __name__ == "__main__":
    main()
