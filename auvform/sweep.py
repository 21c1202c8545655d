"""Gain sweeps: the feasible (α, β, T) region, the paper's region beside it, the best gains.

For every grid point two verdicts are computed, both vectorized and chunked (memory stays
bounded whatever the grid size):

* **the paper's**: Theorem 1 (11)–(13), or Theorem 2 (19)–(21) for every delay d, with the
  functions of `auvform.theorems`;
* **the exact one**: without delay, ρ(P) of (10) per topology from the spectrum itself: the
  roots of Q_λ(s) = s² + (βTλ − 2)s + αT²λ − βTλ + 1 per eigenvalue λ of B + L (the 2×2 blocks
  of P, not the theorem's algebra); with delay, ρ(Φ_d) of the lifted loop of (17) per d and
  topology (batched eigenvalues of the reduced lift).

Without delay, every disagreement between the two away from the boundary (|ρ − 1| > 1e-6) is
counted (``disagreements``; Theorem 1 is exact, so it must be 0). With delay the counts
``theorem_accepts_unstable`` and ``theorem_rejects_stable`` measure how wrong Theorem 2 is.

Smarter mathematics, still a verdict and a ρ for every point: when the spectrum of B + L is real
(an undirected follower graph, or any graph whose M happens to have a real spectrum), both the
theorem's conditions and ρ over λ ∈ [λ_min, λ_max] are decided at the two extreme eigenvalues
(the theorem's inequalities are monotone in λ > 0 and the root modulus of Q_λ is quasi-convex in
λ; both are property-tested against all eigenvalues), and ρ uses real arithmetic:
ρ_λ = (|a1| + √(a1² − 4a0))/2 for real roots, √a0 for complex ones.

Example
-------
>>> import numpy as np
>>> from auvform.sweep import Grid, sweep
>>> from auvform.config import load
>>> fleet = load("configs/paper-example-2.yaml")
>>> r = sweep(fleet, Grid(np.linspace(0.05, 1, 20), np.linspace(0.1, 2, 20), np.array([0.2])))
>>> r.points, r.disagreements
(400, 0)
"""

from __future__ import annotations

import heapq
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from auvform import frontier
from auvform.config import Delay, FleetConfig
from auvform.options import parse_grid_axis
from auvform.pointcerts import block_modes as _block_modes  # noqa: F401  (re-exported: tests)
from auvform.pointcerts import certify_blocks as _certify_blocks  # noqa: F401  (re-exported)
from auvform.pointcerts import is_switched as _is_switched
from auvform.pointcerts import switched_modes as _switched_modes  # noqa: F401  (re-exported)
from auvform.spectra import quadratic_root_moduli
from auvform.sweepbest import (  # the searches (`auvform.sweepbest`); CertifyBudget re-exported
    CertifyBudget,
    RankedPoint,
    _certify_best_direct,
    _certify_best_switched,
    _confirm_by_simulation,
)
from auvform.sweeprows import BOUNDARY  # the rule of both kernels (the row kernel's home)
from auvform.theorems import theorem1_holds, theorem1_holds_real, theorem2_holds
from auvform.topology import Topology, eigenvalues

__all__ = [
    "MAX_SWEEP_WORK",
    "CertifyBudget",
    "Grid",
    "SweepResult",
    "certify_best",
    "grid_work",
    "parse_range",
    "rank_of",
    "ranked_candidates",
    "sweep",
]

MAX_SWEEP_WORK = 1e11
"""Largest `grid_work` of one sweep (a few minutes of batched eigenvalues on this machine): a
larger one is refused before it starts, naming the options that shrink it."""

_HeapItem = tuple[float, float, float, float]
"""(−ρ, α, β, T): an entry of the bounded max-heap of the best points."""


def parse_range(text: str, name: str) -> np.ndarray:
    """``START:STOP:NUM`` (inclusive linspace), ``START:STOP`` (NUM = 50) or a single value.

    The rule is `auvform.options.parse_grid_axis` (the one source of the option rules).
    Raises ValueError (an `auvform.options.OptionError`) with a one-line message naming the
    option.
    """
    start, stop, num = parse_grid_axis(text, f"--{name}")
    return np.linspace(start, stop, num)


@dataclass(frozen=True, eq=False)
class Grid:
    alpha: np.ndarray
    beta: np.ndarray
    T: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.alpha.size, self.beta.size, self.T.size)

    @property
    def points(self) -> int:
        return self.alpha.size * self.beta.size * self.T.size

    def describe(self) -> dict[str, list[float]]:
        def d(x: np.ndarray) -> list[float]:
            return [float(x[0]), float(x[-1]), int(x.size)]

        return {"alpha": d(self.alpha), "beta": d(self.beta), "T": d(self.T)}


@dataclass(frozen=True)
class Candidate:
    rho: float
    alpha: float
    beta: float
    T: float

    @property
    def per_second(self) -> float:
        """ρ^(1/T): the worst-case decay of the error per second (ρ is per sample)."""
        return float(self.rho ** (1.0 / self.T))


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Counts over the grid, the best candidates and (for grids that fit) the arrays."""

    grid: Grid
    delay: Delay | None
    points: int
    feasible: int  # exact: every topology (and delay) has ρ < 1
    theorem_feasible: int
    disagreements: int  # no delay: theorem vs spectrum, away from the boundary
    theorem_accepts_unstable: int
    theorem_rejects_stable: int
    candidates: tuple[Candidate, ...]  # feasible points, smallest worst-case ρ first
    seconds: float  # grid evaluation only
    rho: np.ndarray | None = None  # (Na, Nb, Nt) worst-case exact ρ, float32
    theorem: np.ndarray | None = None  # (Na, Nb, Nt) paper's verdict
    extreme_eigenvalues_only: bool = False
    notes: tuple[str, ...] = field(default_factory=tuple)
    per_second: bool = False  # candidates ranked by ρ^(1/T) (T varies over the grid), not ρ

    @property
    def ranking(self) -> str:
        """How the candidates are ranked, in words (said in the sweep's output)."""
        if self.per_second:
            return "by worst-case decay per second ρ^(1/T) (T varies over the grid)"
        return "by worst-case ρ per sample"


def grid_work(fleet: FleetConfig, points: int, delay: Delay | None) -> float:
    """Work of the exact sweep, from sizes only: points × Σ over topologies, delays and pieces
    of 10·size³ (the eigenvalues of each piece of `auvform.delayblocks.delay_pieces`: one
    reduced mode of n_c(d + 2) per strongly connected component, or n_c companions of d + 2
    when the component splits into families); without delay, points × the eigenvalues kept.

    >>> from auvform.config import load
    >>> fleet = load("configs/paper-example-3.yaml")
    >>> grid_work(fleet, 4800, fleet.delay) < MAX_SWEEP_WORK < grid_work(fleet, 4800 * 10**4, fleet.delay)
    True
    """
    if delay is None:
        return float(points) * sum(2.0 * len(lam) for lam in _spectra(fleet.topologies)[0])
    from auvform.delayblocks import _families
    from auvform.delayblocks import components as delay_components

    per_point = 0.0
    for top in fleet.topologies:
        for c in delay_components(top):
            nc = c.topology.n
            split = bool(c.scalar_K is not None and nc > 1 and _families(c.topology.adjacency))
            for d in delay.values:
                size = (d + 2) if split else nc * (d + 2)
                per_point += (nc if split else 1) * 10.0 * float(size) ** 3
    return float(points) * per_point


def _spectra(topologies: Sequence[Topology]) -> tuple[list[np.ndarray], bool]:
    """Eigenvalues to evaluate per topology: the two extremes when the spectrum is real."""
    out, reduced = [], True
    for t in topologies:
        lam = eigenvalues(t)
        if np.all(np.abs(lam.imag) <= 1e-12 * max(1.0, np.abs(lam).max())) and lam.real.min() > 0:
            out.append(np.array([lam.real.min(), lam.real.max()], dtype=complex))
        else:
            reduced = False
            # unique eigenvalues only (the checks are per eigenvalue)
            out.append(np.unique(np.round(lam, 12)))
    return out, reduced


def _rho2_real(lam: float, a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """ρ² of the 2×2 block of P for one real λ, in real arithmetic (see the module doc).

    With p = βTλ and q = αT²λ, Q_λ(s) = s² + (p − 2)s + (1 − p + q) has discriminant p² − 4q:
    real roots give ρ = (|p − 2| + √(p² − 4q))/2, a complex pair gives ρ² = 1 − p + q. Only the
    sums of an α-part and a β-part are full-size operations.
    """
    p = b * (t * lam)  # (1, kb, kt)
    q = a * (t * t * lam)  # (ka, 1, kt)
    disc = (p * p) - 4.0 * q
    half = 0.5 * (np.abs(p - 2.0) + np.sqrt(np.abs(disc)))
    half *= half
    out: np.ndarray = np.where(disc >= 0, half, q + (1.0 - p))
    return out


def _rho2_real_into(
    lam: float,
    a: np.ndarray,
    b: np.ndarray,
    t: np.ndarray,
    acc: np.ndarray,
    disc: np.ndarray,
    half: np.ndarray,
    comp: np.ndarray,
    mask: np.ndarray,
) -> None:
    """acc = max(acc, ρ²) for one real λ, in place (the arithmetic of `_rho2_real`)."""
    p = b * (t * lam)
    q = a * (t * t * lam)
    np.subtract(p * p, 4.0 * q, out=disc)  # p² − 4q
    np.abs(disc, out=half)
    np.sqrt(half, out=half)
    half += np.abs(p - 2.0)
    np.multiply(half, half, out=half)
    half *= 0.25  # ((|p − 2| + √disc)/2)²
    np.add(q, 1.0 - p, out=comp)  # complex pair: ρ² = 1 − p + q
    np.greater_equal(disc, 0.0, out=mask)
    np.copyto(comp, half, where=mask)
    np.maximum(acc, comp, out=acc)


def _rho2_real_both(
    lams: Sequence[float],
    a: np.ndarray,
    b: np.ndarray,
    t: np.ndarray,
    out: np.ndarray,
    s1: np.ndarray,
    s2: np.ndarray,
) -> None:
    """out = max over λ in ``lams`` of ρ² of Q_λ, for real λ > 0, in few array passes.

    With p = βTλ, q = αT²λ: Q_λ(s) = s² + (p − 2)s + a0, a0 = 1 − p + q, disc = p² − 4q, and

        ρ² = max( ((|p − 2| + √max(disc, 0)) / 2)², a0 ).

    Proof: if disc ≥ 0 the roots are real, ρ = (|p − 2| + √disc)/2, and ρ² ≥ |r₁r₂| = |a0| ≥ a0;
    if disc < 0 they are a complex pair with ρ² = a0, while the first term is (p − 2)²/4 =
    a0 + disc/4 < a0. So no branch mask is needed (property-tested against `_rho2_real`).
    """
    first = True
    for lam in lams:
        p = b * (t * lam)  # β-slice
        h = 0.5 * np.abs(p - 2.0)
        p2 = 0.25 * (p * p)
        q = a * (t * t * lam)  # α-slice
        np.subtract(p2, q, out=s1)  # disc / 4
        np.maximum(s1, 0.0, out=s1)
        np.sqrt(s1, out=s1)
        s1 += h
        np.multiply(s1, s1, out=s1)
        np.add(q, 1.0 - p, out=s2)  # a0
        if first:
            np.maximum(s1, s2, out=out)
            first = False
        else:
            np.maximum(s1, s2, out=s1)
            np.maximum(out, s1, out=out)


@dataclass(frozen=True, eq=False)
class _SweepRun:
    """What every block of one `sweep` shares: the grid, the spectra, the ranking, and the kept
    (T-major) arrays, ``None`` unless kept."""

    grid: Grid
    spectra: list[Any]
    reduced: bool
    limit: float
    top: int
    rho_all: np.ndarray | None
    thm_all: np.ndarray | None
    progress: Callable[[int, int], None] | None


def _delay_free_work(
    run: _SweepRun, sizes: tuple[int, int, int], part: list[tuple[int, int, int]]
) -> tuple[list[int], list[_HeapItem]]:
    """One thread's blocks of a delay-free sweep: counts (feasible, theorem_feasible,
    disagreements) and its best points."""
    grid, spectra, reduced, limit, top = run.grid, run.spectra, run.reduced, run.limit, run.top
    rho_all, thm_all, progress, N = run.rho_all, run.thm_all, run.progress, grid.points
    kt, ka, kb = sizes
    counts = [0, 0, 0]  # feasible, theorem_feasible, disagreements
    local: list[_HeapItem] = []
    full = (kt, ka, kb)
    # scratch arrays reused by every block: no allocation (and no page faults) per block
    f = [np.empty(full) for _ in range(4)]
    m = [np.empty(full, dtype=bool) for _ in range(4)]
    for k0, i0, j0 in part:
        t = grid.T[k0 : k0 + kt, None, None]
        a = grid.alpha[None, i0 : i0 + ka, None]
        b = grid.beta[None, None, j0 : j0 + kb]
        shape = (t.shape[0], a.shape[1], b.shape[2])
        sl = tuple(slice(0, x) for x in shape)
        worst, tmp, s1, s2 = (x[sl] for x in f)
        thm, th, m1, m2 = (x[sl] for x in m)
        single = len(spectra) == 1
        if not single:
            worst.fill(0.0)
            thm.fill(True)
        for lam in spectra:
            r = worst if single else tmp
            if reduced:
                lo, hi = lam[0].real, lam[-1].real
                _rho2_real_both((lo, hi), a, b, t, r, s1, s2)
                np.sqrt(r, out=r)
                # Θ1(λ)/λ = T(αT − 2β)λ + 4 is linear in λ > 0: (11) holds at every
                # λ ∈ [λ_min, λ_max] iff it holds at λ_max (property-tested)
                theorem1_holds_real((hi,), a, b, t, thm if single else th, (s1, s2, m1))
            else:
                np.copyto(r, quadratic_root_moduli(lam, a, b, t).max(axis=-1))
                np.copyto(thm if single else th, theorem1_holds(lam, a, b, t))
            verdict = thm if single else th
            # disagreements away from the boundary: theorem ≠ (ρ < 1) and |ρ − 1| > 1e-6
            # (Theorem 1 is exact: almost always none, so the boundary test is rare)
            np.less(r, 1.0, out=m1)
            if single:
                counts[0] += int(np.count_nonzero(m1))
            np.not_equal(verdict, m1, out=m2)
            if np.count_nonzero(m2):
                np.subtract(r, 1.0, out=s1)
                np.abs(s1, out=s1)
                np.greater(s1, BOUNDARY, out=m1)
                m2 &= m1
                counts[2] += int(np.count_nonzero(m2))
            if not single:
                np.maximum(worst, r, out=worst)
                thm &= th
        if not single:
            np.less(worst, 1.0, out=m1)
            counts[0] += int(np.count_nonzero(m1))
        counts[1] += int(np.count_nonzero(thm))
        _push(local, worst, limit, top, grid, i0, j0, k0, t_major=True)
        if rho_all is not None and thm_all is not None:  # allocated when the arrays are kept
            rho_all[k0 : k0 + kt, i0 : i0 + ka, j0 : j0 + kb] = worst
            thm_all[k0 : k0 + kt, i0 : i0 + ka, j0 : j0 + kb] = thm
        if progress:
            progress(worst.size, N)
    return counts, local


def _sweep_delay_free(run: _SweepRun, chunk: int) -> tuple[list[int], list[_HeapItem]]:
    """The delay-free sweep in blocks on up to two threads: the summed counts (feasible,
    theorem_feasible, disagreements) and the best ``top`` points (a heap)."""
    Na, Nb, Nt = run.grid.shape
    # blocks of T × α × β with at most `chunk` points, β innermost (long, contiguous inner
    # loops); the α-only and β-only parts of the formulas are computed on small slices
    kb = min(Nb, max(1, chunk))
    ka = min(Na, max(1, chunk // kb))
    kt = min(Nt, max(1, chunk // (kb * ka)))
    blocks = [
        (k0, i0, j0)
        for k0 in range(0, Nt, kt)
        for i0 in range(0, Na, ka)
        for j0 in range(0, Nb, kb)
    ]

    def work(part: list[tuple[int, int, int]]) -> tuple[list[int], list[_HeapItem]]:
        return _delay_free_work(run, (kt, ka, kb), part)

    # NumPy releases the GIL inside each array operation: two threads use both cores
    workers = 2 if len(blocks) >= 2 and (os.cpu_count() or 1) >= 2 else 1
    parts = [blocks[w::workers] for w in range(workers)]
    if workers == 1:
        results = [work(parts[0])]
    else:
        with ThreadPoolExecutor(max_workers=workers) as ex:
            results = list(ex.map(work, parts))
    totals = [0, 0, 0]
    heap: list[_HeapItem] = []  # max-heap of the best (−ρ, …)
    for counts, local in results:
        totals[0] += counts[0]
        totals[1] += counts[1]
        totals[2] += counts[2]
        for item in local:
            if len(heap) < run.top:
                heapq.heappush(heap, item)
            elif item[0] > heap[0][0]:
                heapq.heapreplace(heap, item)
    return totals, heap


def _sweep_delayed(
    run: _SweepRun, fleet: FleetConfig, delay: Delay, chunk: int
) -> tuple[list[int], list[_HeapItem]]:
    """The sweep under a delay bound (every constant delay in it, exactly): the counts (feasible,
    theorem_feasible, theorem accepts unstable, theorem rejects stable) and the best points."""
    from auvform.delayblocks import delay_pieces

    grid = run.grid
    Na, Nb, Nt = grid.shape
    ds = delay.values
    # tasks of about a thousand points (α × a slice of β at one T), two threads: LAPACK
    # releases the GIL inside the batched eigenvalue calls
    kb = max(1, min(Nb, min(chunk, 1024) // max(1, Na)))
    pieces = [
        {
            (ti, d): delay_pieces(tp, d, float(T))
            for ti, tp in enumerate(fleet.topologies)
            for d in ds
        }
        for T in grid.T
    ]
    tasks = [(k, j0) for k in range(Nt) for j0 in range(0, Nb, kb)]

    def delay_work(task: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        k, j0 = task
        T = float(grid.T[k])
        A_, B_ = np.meshgrid(grid.alpha, grid.beta[j0 : j0 + kb], indexing="ij")
        a_flat, b_flat = A_.ravel(), B_.ravel()
        worst = np.zeros(a_flat.size)
        thm = np.ones(a_flat.size, dtype=bool)
        for ti, lam in enumerate(run.spectra):
            for d in ds:
                for R0, Ra, Rb in pieces[k][ti, d]:
                    mats = R0 + a_flat[:, None, None] * Ra + b_flat[:, None, None] * Rb
                    r = np.abs(np.linalg.eigvals(mats)).max(axis=-1)
                    np.maximum(worst, r, out=worst)
                thm &= theorem2_holds(lam, a_flat, b_flat, T, d)
        return worst, thm

    from auvform._threads import single_blas

    counts = [0, 0, 0, 0]
    heap: list[_HeapItem] = []  # max-heap of the best (−ρ, …)
    workers = 2 if len(tasks) >= 2 and (os.cpu_count() or 1) >= 2 else 1
    with single_blas(), ThreadPoolExecutor(max_workers=workers) as ex:
        for (k, j0), (worst, thm) in zip(tasks, ex.map(delay_work, tasks)):
            nb = min(kb, Nb - j0)
            ok = worst < 1.0
            counts[0] += int(np.count_nonzero(ok))
            counts[1] += int(np.count_nonzero(thm))
            off = np.abs(worst - 1.0) > BOUNDARY
            counts[2] += int(np.count_nonzero(off & thm & ~ok))
            counts[3] += int(np.count_nonzero(off & ~thm & ok))
            w3 = worst.reshape(Na, nb, 1)
            _push(heap, w3, run.limit, run.top, grid, 0, j0, k)
            if run.rho_all is not None and run.thm_all is not None:  # allocated when kept
                run.rho_all[k, :, j0 : j0 + nb] = w3[:, :, 0]
                run.thm_all[k, :, j0 : j0 + nb] = thm.reshape(Na, nb)
            if run.progress:
                run.progress(worst.size, grid.points)
    return counts, heap


ROW_KERNEL_MIN_ALPHA = 16
"""Shortest α axis for `auvform.sweeprows` (its cost is per row of α, the grid kernel's per point)."""


def _rows_apply(grid: Grid, spectra: list[Any], reduced: bool, keep: bool, margin: float) -> bool:
    """Whether the row kernel gives this sweep's results (it computes no arrays)."""
    if keep or not reduced or margin < 0 or grid.alpha.size < ROW_KERNEL_MIN_ALPHA:
        return False
    vals = np.concatenate([grid.alpha, grid.beta, grid.T])
    return bool(np.all(np.isfinite(vals)) and np.all(vals > 0))


def rank_of(
    fleet: FleetConfig, result: SweepResult, rho: float, T: float | None = None
) -> int | None:
    """1 + the number of grid points ranked before a point of worst-case ρ (at period ``T``):
    a smaller ρ, or with `SweepResult.per_second` a smaller ρ^(1/T) (as the kept float32
    array holds ρ); None when neither the array nor the row kernel can count them."""
    g = result.grid
    if result.per_second and T is None:
        raise ValueError("a ranking per second needs the point's T")
    key = rho ** (1.0 / T) if result.per_second and T is not None else rho
    if result.rho is not None:
        if result.per_second:
            return int(np.count_nonzero(result.rho ** (1.0 / g.T[None, None, :]) < key)) + 1
        return int(np.count_nonzero(result.rho < rho)) + 1
    spectra, reduced = _spectra(fleet.topologies)
    if result.delay is not None or not _rows_apply(result.grid, spectra, reduced, False, 0.0):
        return None
    from auvform.sweeprows import count_below

    pairs = [(float(lam[0].real), float(lam[-1].real)) for lam in spectra]
    if not result.per_second:
        return count_below(g.alpha, g.beta, g.T, pairs, rho) + 1
    # per T slice: ρ^(1/T_k) < key ⇔ ρ < key^(T_k)
    return sum(count_below(g.alpha, g.beta, g.T[k : k + 1], pairs, key ** float(g.T[k]))
               for k in range(g.T.size)) + 1  # fmt: skip


def sweep(
    fleet: FleetConfig,
    grid: Grid,
    delay: Delay | None = None,
    top: int = 10,
    margin: float = 0.0,
    chunk: int = 1 << 16,
    keep_arrays: bool | None = None,
    progress: Callable[[int, int], None] | None = None,
    arrays_needed: bool = True,
    per_second: bool | None = None,
) -> SweepResult:
    """Evaluate the paper's and the exact verdict on every grid point (see the module doc).

    Candidates are ranked by worst-case ρ per sample on a grid of one T, and by the decay per
    second ρ^(1/T) when T varies (``per_second``, default: when the grid has several T): ρ per
    sample compares samples of different length. Exactly: each T slice is swept on its own
    (within one slice both rankings agree), and the best ``top`` of every slice contain the
    best ``top`` of the grid by ρ^(1/T), which the merge keeps.
    """
    delay = delay if delay is not None else fleet.delay
    per_second = grid.T.size > 1 if per_second is None else per_second
    if not per_second:
        return _sweep_grid(
            fleet, grid, delay, top, margin, chunk, keep_arrays, progress, arrays_needed
        )
    spectra, reduced = _spectra(fleet.topologies)
    keep = grid.points <= 20_000_000 if keep_arrays is None else keep_arrays
    if keep_arrays is None and not arrays_needed and delay is None:
        keep = not _rows_apply(grid, spectra, reduced, False, margin)
    if delay is None and _rows_apply(grid, spectra, reduced, keep, margin):
        # the row kernel ranks per second itself (a row has one T: `sweeprows._best`)
        return _sweep_grid(
            fleet, grid, delay, top, margin, chunk, keep, progress, arrays_needed, True
        )
    parts = [
        _sweep_grid(
            fleet, Grid(grid.alpha, grid.beta, grid.T[k : k + 1]), delay, top, margin, chunk,
            keep, progress, arrays_needed,
        )
        for k in range(grid.T.size)
    ]  # fmt: skip
    merged = sorted(
        (c for p in parts for c in p.candidates), key=lambda c: (c.per_second, c.T, c.alpha, c.beta)
    )[:top]
    first = parts[0]
    return replace(
        first,
        grid=grid,
        points=sum(p.points for p in parts),
        feasible=sum(p.feasible for p in parts),
        theorem_feasible=sum(p.theorem_feasible for p in parts),
        disagreements=sum(p.disagreements for p in parts),
        theorem_accepts_unstable=sum(p.theorem_accepts_unstable for p in parts),
        theorem_rejects_stable=sum(p.theorem_rejects_stable for p in parts),
        candidates=tuple(merged),
        seconds=sum(p.seconds for p in parts),
        rho=_stacked([p.rho for p in parts]),
        theorem=_stacked([p.theorem for p in parts]),
        per_second=True,
    )


def _stacked(slices: list[np.ndarray | None]) -> np.ndarray | None:
    """The (Na, Nb, 1) arrays of the T slices side by side, or None when they were not kept."""
    kept = [x for x in slices if x is not None]
    return np.concatenate(kept, axis=2) if kept and len(kept) == len(slices) else None


def _sweep_grid(
    fleet: FleetConfig,
    grid: Grid,
    delay: Delay | None,
    top: int,
    margin: float,
    chunk: int,
    keep_arrays: bool | None,
    progress: Callable[[int, int], None] | None,
    arrays_needed: bool,
    per_second: bool = False,
) -> SweepResult:
    """`sweep` on one kernel: ranked by ρ per sample, or per second (``per_second``, only where
    the row kernel runs; `sweep` splits other grids into T slices).

    ``delay`` overrides the file's; ``margin`` ranks only points with worst-case ρ ≤ 1 − margin;
    ``keep_arrays`` keeps the (float32) ρ grid and the paper's verdict (default: when the grid has
    at most 2·10⁷ points). ``progress(points, total)`` is called after each chunk with the number of
    points just evaluated (possibly from two threads). Without delay, arrays or a complex spectrum,
    the row kernel `auvform.sweeprows` gives the same counts and best points bit for bit from a
    few evaluations per row of α (docs/theory.md §9). ``arrays_needed=False`` (the caller
    writes no grid and draws no figure) lets the default skip the arrays wherever the row kernel
    applies, since `rank_of` then counts without them.
    """
    Na, Nb, Nt = grid.shape
    N = grid.points
    spectra, reduced = _spectra(fleet.topologies)
    keep = N <= 20_000_000 if keep_arrays is None else keep_arrays
    if keep_arrays is None and not arrays_needed and delay is None:
        keep = not _rows_apply(grid, spectra, reduced, False, margin)
    # stored T-major, (Nt, Na, Nb), and returned as an (Na, Nb, Nt) view
    rho_all = np.empty((Nt, Na, Nb), dtype=np.float32) if keep else None
    thm_all = np.empty((Nt, Na, Nb), dtype=bool) if keep else None
    run = _SweepRun(grid, spectra, reduced, 1.0 - margin, top, rho_all, thm_all, progress)
    notes: list[str] = []
    t0 = time.perf_counter()
    if delay is None and _rows_apply(grid, spectra, reduced, keep, margin):
        from auvform.sweeprows import row_sweep  # exact counts from α-intervals per row

        pairs = [(float(lam[0].real), float(lam[-1].real)) for lam in spectra]
        (feasible, theorem_feasible, disagreements), heap = row_sweep(
            grid.alpha, grid.beta, grid.T, pairs, 1.0 - margin, top, per_second
        )
        accepts_unstable = rejects_stable = 0
        if progress:
            progress(N, N)
    elif delay is None:
        (feasible, theorem_feasible, disagreements), heap = _sweep_delay_free(run, chunk)
        accepts_unstable = rejects_stable = 0
    else:
        counts, heap = _sweep_delayed(run, fleet, delay, chunk)
        feasible, theorem_feasible, accepts_unstable, rejects_stable = counts
        disagreements = 0
        if delay.varying:
            notes.append(
                "exact per point: every constant delay in the bound; the best points are then "
                "certified for time-varying delay by verified switched-system certificates"
                + (
                    ""
                    if delay.age is None
                    else f" under the age model (the delay rising at most {delay.age} per "
                    "sample), each point by certify"
                )
            )
    seconds = time.perf_counter() - t0
    cands = tuple(Candidate(-nr, a, b, t) for nr, a, b, t in sorted(heap, key=lambda x: -x[0]))
    if per_second:
        cands = tuple(sorted(cands, key=lambda c: (c.per_second, c.T, c.alpha, c.beta)))
    return SweepResult(
        grid=grid,
        delay=delay,
        points=N,
        feasible=feasible,
        theorem_feasible=theorem_feasible,
        disagreements=disagreements,
        theorem_accepts_unstable=accepts_unstable,
        theorem_rejects_stable=rejects_stable,
        candidates=cands,
        seconds=seconds,
        rho=None if rho_all is None else rho_all.transpose(1, 2, 0),
        theorem=None if thm_all is None else thm_all.transpose(1, 2, 0),
        extreme_eigenvalues_only=reduced,
        notes=tuple(notes),
        per_second=per_second,
    )


def _push(
    heap: list[_HeapItem],
    worst: np.ndarray,
    limit: float,
    top: int,
    grid: Grid,
    i0: int,
    j0: int,
    k0: int,
    t_major: bool = False,
) -> None:
    """Keep the ``top`` smallest worst-case ρ below ``limit`` (a bounded max-heap on −ρ).

    ``worst`` is an (α, β, T) block, or a (T, α, β) block when ``t_major``.
    """
    flat = worst.reshape(-1)
    if len(heap) == top and float(flat.min()) >= -heap[0][0]:
        return  # nothing here beats the current top list
    ok = np.nonzero(flat < limit)[0]
    if ok.size == 0:
        return
    m = min(top, ok.size)
    best = ok[np.argpartition(flat[ok], m - 1)[:m]] if ok.size > m else ok
    for idx in best:
        if t_major:
            k, i, j = np.unravel_index(idx, worst.shape)
        else:
            i, j, k = np.unravel_index(idx, worst.shape)
        item = (
            -float(flat[idx]),
            float(grid.alpha[i0 + i]),
            float(grid.beta[j0 + j]),
            float(grid.T[k0 + k]),
        )
        if len(heap) < top:
            heapq.heappush(heap, item)
        elif item[0] > heap[0][0]:
            heapq.heapreplace(heap, item)


def ranked_candidates(result: SweepResult) -> list[RankedPoint]:
    """The feasible candidates as dicts, best first (`SweepResult.ranking`), with their rank;
    with a ranking per second also ``rho_per_second`` = ρ^(1/T)."""
    out: list[RankedPoint] = []
    for i, c in enumerate(result.candidates):
        point: RankedPoint = {
            "rank": i + 1,
            "alpha": c.alpha,
            "beta": c.beta,
            "T": c.T,
            "rho": c.rho,
        }
        if result.per_second:
            point["rho_per_second"] = c.per_second
        out.append(point)
    return out


def certify_best(
    fleet: FleetConfig,
    result: SweepResult,
    top: int = 5,
    budget: CertifyBudget | int | None = None,
    clock: Callable[[], float] = time.monotonic,
    scheduler: str | None = None,
) -> tuple[list[RankedPoint], RankedPoint | None, list[str]]:
    """Find the best-ranked certified point, spending work units, never seconds.

    ``budget`` is a `CertifyBudget` or a number of SDP solves. Ranking is by worst-case ρ
    (`SweepResult.candidates`); "best" is the certified point of smallest rank found.

    For a mode set that is one switched system (time-varying delay, topology switching) each
    candidate gets, cheapest first: a product witness (ρ(Π)^(1/k) > 1 over short products:
    rejected, replayed on the full lifted matrices), the certificates already found at other
    candidates re-verified on its own block modes, then one SDP per diagonal block of its SCC
    cascade (`_block_modes`). Candidates are taken in rank order for the ``top`` best, then every
    tenth until a first point is certified; after that, among the untried points ranked better
    than the best so far, the one whose modes the known certificates bound most tightly goes
    first (a verified γ slightly above 1 predicts that an SDP will find one below 1), until
    ``patience`` consecutive solves fail or the budget is spent. The best point's bound is then
    tightened by bisection and confirmed by simulation as in `certify`.

    Other fleets (one mode, constant delay) use `certify` itself, one candidate per work unit;
    with ``scheduler`` (a Dask distributed address, `auvform.cluster`) the next candidates of
    the order are certified on the cluster as many at a time as it has worker threads, the
    fleet sent once, and read back in the order, so the result is the one found here. (The
    switched search stays in this process: each of its candidates reuses the certificates
    found before it, so running them at once would change what is found.)
    ``clock`` is only read for the explicit ``time_limit``.

    Returns (ranked candidates with the verdicts found, the best certified point or None, notes).
    """
    if not isinstance(budget, CertifyBudget):
        budget = CertifyBudget() if budget is None else CertifyBudget(solves=int(budget))
    budget = frontier.scaled_budget(budget)  # the counts times --effort (`auvform.effort`)
    ranked = ranked_candidates(result)
    if not ranked:
        return ranked, None, ["no grid point is exactly feasible"]
    deadline = None if budget.time_limit is None else clock() + budget.time_limit
    if not _is_switched(fleet):
        if scheduler is not None:
            from auvform.cluster import Workers

            with Workers(fleet, scheduler=scheduler) as workers:
                return _certify_best_direct(fleet, ranked, top, budget, clock, deadline, workers)
        return _certify_best_direct(fleet, ranked, top, budget, clock, deadline)
    from auvform._threads import single_blas

    with single_blas():  # thousands of 6 × 6 … 24 × 24 matrix operations
        if frontier.heavy(fleet, ranked[0]):  # the structured solver: `auvform.frontier`
            return frontier.search_best(
                fleet, result, ranked, top, (budget.solves, clock, deadline), _confirm_by_simulation
            )
        return _certify_best_switched(fleet, ranked, top, budget, clock, deadline)
