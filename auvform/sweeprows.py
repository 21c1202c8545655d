"""Row kernel of the no-delay sweep: exact counts and best points from per-row α-intervals.

`auvform.sweep`'s grid kernel evaluates ρ(P) of (10) and Theorem 1 at every point. When the
arrays are not kept and every spectrum is real (`sweep`'s "extreme eigenvalues" case), the
same counts, disagreements and best points follow from a few evaluations per *row* (one β and
one T, all α), because along α every quantity the kernel computes is monotone **in floating
point**, not only in exact arithmetic.

Why (the kernel's own operations, each a correctly rounded IEEE operation, hence monotone):
with p = β·(Tλ) and q = α·((T·T)·λ), q is nondecreasing in α (a product by a positive constant)
while p, h = |p − 2|/2 and p²/4 do not depend on α. Then

* F_λ = (√max(p²/4 − q, 0) + h)² is nonincreasing in α (subtraction, max, √, +, square of a
  nonnegative number: all monotone), and G_λ = q + (1 − p) is nondecreasing;
* the kernel's ρ² = max_λ max(F_λ, G_λ) = max(F, G) with F = max_λ F_λ, G = max_λ G_λ
  (max is exact), and ρ = √ρ² = max(√F, √G) (√ is monotone), so ρ < 1 ⟺ √F < 1 ∧ √G < 1: a
  suffix of the sorted α's intersected with a prefix — an interval [s, e) per topology;
* Theorem 1 at λ_max (`auvform.theorems.theorem1_holds_real`): Θ2 = β − α·T is nonincreasing
  and Θ1 = (α·(T·T) − (2β)·T)·λ² + 4λ nondecreasing in α: again an interval.

Each interval end is the first index where a monotone predicate turns true; it is found by
evaluating the kernel's exact expression at the closed-form guess (in exact arithmetic ρ < 1 ⟺
(2β − 4/(Tλ_max))/T < α < β/T, the same bounds as Theorem 1) and its neighbour, with a bisection
for the rare rows where rounding moved it. The feasible and theorem counts are sums of interval
lengths; the disagreements (theorem ≠ (ρ < 1), |ρ − 1| > `BOUNDARY`) lie in the symmetric
differences of the two intervals and are evaluated point by point. The best points come from
whole rows evaluated in increasing order of the row's lower bound √(h²) ≤ ρ (√F ≥ √(h·h) in
floating point too, F being the square of a sum of h and a nonnegative number), stopping once
the ``top``-th best value is at most the next row's bound. Every value reported is computed
with the kernel's operations in the kernel's order, so the results are bit-identical
(property-tested against the full kernel on random grids in tests/test_sweep.py); only ties in
ρ at the ``top``-th place may pick different, equally good points.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["BOUNDARY", "RowCounts", "count_below", "feasible_mask", "row_sweep"]

BOUNDARY = 1e-6
"""|ρ − 1| below this is "on the boundary": not counted as a disagreement (by this kernel and
`auvform.sweep`'s grid kernel alike; defined here so that this module imports nothing of
`auvform.sweep`, which imports it)."""

RowCounts = tuple[int, int, int]
"""(feasible, theorem_feasible, disagreements)."""

_Pred = Callable[[np.ndarray, np.ndarray], np.ndarray]


class _Rows:
    """Per row (one β, one T), the α-free parts of the kernel's expressions for every topology
    and λ, computed once with the kernel's operations: p = β·(Tλ), h = |p − 2|/2, p²/4,
    (T·T)·λ and 1 − p. Then q = α·((T·T)·λ), F_λ and G_λ cost a few operations per point."""

    def __init__(
        self, A: np.ndarray, br: np.ndarray, tr: np.ndarray, spectra: Sequence[tuple[float, float]]
    ) -> None:
        self.A = A
        self.parts: list[list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]] = []
        for pair in spectra:
            per = []
            for lam in pair:
                p = br * (tr * lam)
                per.append((tr * tr * lam, 0.25 * (p * p), 0.5 * np.abs(p - 2.0), 1.0 - p))
            self.parts.append(per)

    def F(self, rows: np.ndarray, idx: np.ndarray, tops: Sequence[int]) -> np.ndarray:
        """max over the topologies ``tops`` and their λ of F_λ = (√max(p²/4 − q, 0) + h)²."""
        a = self.A[idx]
        out = np.empty(0)
        for n, (ttl, p2, h, _) in enumerate(x for t in tops for x in self.parts[t]):
            s1 = p2[rows] - a * ttl[rows]
            np.maximum(s1, 0.0, out=s1)
            np.sqrt(s1, out=s1)
            s1 += h[rows]
            np.multiply(s1, s1, out=s1)
            out = s1 if n == 0 else np.maximum(out, s1)
        return out

    def G(self, rows: np.ndarray, idx: np.ndarray, tops: Sequence[int]) -> np.ndarray:
        """max over the topologies ``tops`` and their λ of G_λ = q + (1 − p)."""
        a = self.A[idx]
        out = np.empty(0)
        for n, (ttl, _, _, omp) in enumerate(x for t in tops for x in self.parts[t]):
            s2 = a * ttl[rows] + omp[rows]
            out = s2 if n == 0 else np.maximum(out, s2)
        return out

    def rho(self, rows: np.ndarray, idx: np.ndarray, tops: Sequence[int]) -> np.ndarray:
        """The kernel's worst-case ρ over ``tops``: max_t √max(F_t, G_t) = √max(F, G)."""
        out: np.ndarray = np.sqrt(np.maximum(self.F(rows, idx, tops), self.G(rows, idx, tops)))
        return out


def _first_true(pred: _Pred, guess: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """Per row r, the first index i in [0, cap_r) where the monotone (False…True) ``pred(r, i)``
    holds, or cap_r if none: checked at the guess and its left neighbour, bisected otherwise."""
    rows = np.arange(guess.size)
    g = np.clip(guess, 0, cap)
    out: np.ndarray = g.copy()
    left_true = np.zeros(g.size, dtype=bool)
    here_false = np.zeros(g.size, dtype=bool)
    m = g > 0
    if m.any():
        left_true[m] = pred(rows[m], g[m] - 1)
    m = g < cap
    if m.any():
        here_false[m] = ~pred(rows[m], g[m])
    lo = np.where(here_false, g + 1, 0)
    hi = np.where(left_true, g - 1, cap)
    todo = np.nonzero(left_true | here_false)[0]
    lo, hi = lo[todo], hi[todo]
    done = lo >= hi
    out[todo[done]] = lo[done]
    todo, lo, hi = todo[~done], lo[~done], hi[~done]
    while todo.size:  # invariant: the answer is in [lo, hi]
        mid = (lo + hi) // 2
        ok = pred(todo, mid)
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid + 1)
        done = lo >= hi
        out[todo[done]] = lo[done]
        keep = ~done
        todo, lo, hi = todo[keep], lo[keep], hi[keep]
    return out


def _segments(s1: np.ndarray, e1: np.ndarray, s2: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """(row, index) pairs of the symmetric difference of [s1, e1) and [s2, e2) per row."""
    e1 = np.maximum(e1, s1)
    e2 = np.maximum(e2, s2)
    parts = [
        (s1, np.minimum(e1, s2)),  # [s1, e1) left of [s2, e2)
        (np.maximum(s1, e2), e1),  # … right of it
        (s2, np.minimum(e2, s1)),
        (np.maximum(s2, e1), e2),
    ]
    rows_l, idx_l = [], []
    for lo, hi in parts:
        n = np.maximum(hi - lo, 0)
        if not n.any():
            continue
        r = np.repeat(np.arange(lo.size), n)
        starts = np.repeat(lo, n)
        first = np.repeat(np.cumsum(n) - n, n)
        rows_l.append(r)
        idx_l.append(starts + np.arange(r.size) - first)
    if not rows_l:
        return np.empty((2, 0), dtype=np.int64)
    return np.vstack([np.concatenate(rows_l), np.concatenate(idx_l)])


def _intervals(
    rw: _Rows, br: np.ndarray, tr: np.ndarray, spectra: Sequence[tuple[float, float]]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Per row: the feasible α-indices [s, e) (every topology ρ < 1), Theorem 1's [ts, te) (every
    topology), and the number of disagreements (see the module doc). ``rw.A`` is sorted."""
    A = rw.A
    Na = A.size
    n_rows = tr.size
    cap = np.full(n_rows, Na)

    def at(rows: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return A[idx], br[rows], tr[rows]

    def g_out(ti: int) -> _Pred:  # √G ≥ 1: false … true along α
        def p(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
            # F ≥ 0, so max(F, G) = max(F, max(G, 0)): √ of the second part
            return np.asarray(np.sqrt(np.maximum(rw.G(rows, idx, (ti,)), 0.0)) >= 1.0)

        return p

    def f_in(ti: int) -> _Pred:  # √F < 1
        def p(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
            return np.asarray(np.sqrt(rw.F(rows, idx, (ti,))) < 1.0)

        return p

    def th2_out(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:  # not (13)
        a, b, t = at(rows, idx)
        return np.asarray(~(b - a * t > 0.0))

    def th1_in(z: float) -> _Pred:  # (11) at λ_max
        def p(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
            a, b, t = at(rows, idx)
            c = a * (t * t) - 2.0 * b * t
            theta = c * (z * z)
            theta += 4.0 * z
            return np.asarray(theta > 0.0)

        return p

    # closed-form guesses of the interval ends (exact arithmetic; fixed up in floating point)
    g_end = np.searchsorted(A, br / tr, side="left")
    th_e = _first_true(th2_out, g_end, cap)
    feas_s = np.zeros(n_rows, dtype=np.int64)
    feas_e = cap.copy()
    th_s = np.zeros(n_rows, dtype=np.int64)
    disagreements = 0
    for ti, (_lo, hi) in enumerate(spectra):
        s_guess = np.searchsorted(A, (2.0 * br - 4.0 / (tr * hi)) / tr, side="right")
        e = _first_true(g_out(ti), g_end, cap)
        s = _first_true(f_in(ti), s_guess, e)  # only [0, e) matters: empty beyond
        ts = _first_true(th1_in(hi), s_guess, th_e)
        feas_s = np.maximum(feas_s, s)
        feas_e = np.minimum(feas_e, e)
        th_s = np.maximum(th_s, ts)
        rows, idx = _segments(s, e, ts, th_e)
        if rows.size:
            r = rw.rho(rows, idx, (ti,))
            disagreements += int(np.count_nonzero(np.abs(r - 1.0) > BOUNDARY))
    return feas_s, feas_e, th_s, th_e, disagreements


def _rows(
    alpha: np.ndarray, beta: np.ndarray, T: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The sorting permutation of α, sorted α, and β and T of every row (T-major)."""
    order = np.argsort(alpha, kind="stable")
    return order, alpha[order], np.tile(beta, T.size), np.repeat(T, beta.size)


def feasible_mask(
    alpha: np.ndarray, beta: np.ndarray, T: np.ndarray, spectra: Sequence[tuple[float, float]]
) -> tuple[np.ndarray, np.ndarray]:
    """(ρ < 1 for every topology, Theorem 1 for every topology) as (Na, Nb, Nt) masks, built from
    the row intervals (the masks the grid kernel computes point by point)."""
    order, A, br, tr = _rows(alpha, beta, T)
    s, e, ts, te, _ = _intervals(_Rows(A, br, tr, spectra), br, tr, spectra)
    i = np.arange(A.size)[:, None]
    masks = []
    for lo, hi in ((s, e), (ts, te)):
        sorted_mask = (i >= lo[None, :]) & (i < hi[None, :])  # (Na, rows)
        m = np.empty_like(sorted_mask)
        m[order] = sorted_mask
        masks.append(m.reshape(A.size, T.size, beta.size).transpose(0, 2, 1))
    return masks[0], masks[1]


def count_below(
    alpha: np.ndarray,
    beta: np.ndarray,
    T: np.ndarray,
    spectra: Sequence[tuple[float, float]],
    c: float,
) -> int:
    """How many grid points have a worst-case ρ, rounded to float32 as the kept ρ array holds
    it, below float32(c): the rank a point of value c gets in that array, without the array.

    Rounding to float32 is monotone and commutes with max, so fl32(ρ) = max(fl32(√F),
    fl32(√max(G, 0))) (F ≥ 0, so a negative G never sets the max) and {fl32(ρ) < c} = {fl32(√F) < c} ∩ {fl32(√G) < c}: a suffix (F is nonincreasing in α)
    intersected with a prefix (G nondecreasing), one interval per row (module doc).
    """
    _order, A, br, tr = _rows(alpha, beta, T)
    rw = _Rows(A, br, tr, spectra)
    tops = range(len(spectra))
    c32 = np.float32(c)
    cap = np.full(br.size, A.size)
    mid = np.full(br.size, A.size // 2)

    def f_below(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.sqrt(rw.F(rows, idx, tops)).astype(np.float32) < c32
        return out

    def g_not_below(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
        # G may be negative; then max(F, G) = F (F ≥ 0), which the F side already bounds
        g = np.maximum(rw.G(rows, idx, tops), 0.0)
        out: np.ndarray = ~(np.sqrt(g).astype(np.float32) < c32)
        return out

    lo = _first_true(f_below, mid, cap)
    hi = _first_true(g_not_below, mid, cap)
    return int(np.maximum(hi - lo, 0).sum())


def row_sweep(
    alpha: np.ndarray,
    beta: np.ndarray,
    T: np.ndarray,
    spectra: Sequence[tuple[float, float]],
    limit: float,
    top: int,
    per_second: bool = False,
) -> tuple[RowCounts, list[tuple[float, float, float, float]]]:
    """Counts and best points of the no-delay sweep for real spectra (see the module doc).

    ``spectra`` holds (λ_min, λ_max) of B + L per topology, all positive; the grid values must
    be finite and positive and ``limit`` at most 1 (`auvform.sweep.sweep` checks). Returns the
    counts and up to ``top`` heap items (−ρ, α, β, T) with ρ < ``limit``, best first: smallest
    ρ, or with ``per_second`` smallest ρ^(1/T) (a row has one T, so along a row the two orders
    agree and `_best`'s row arguments hold for either key).
    """
    _order, A, br, tr = _rows(alpha, beta, T)
    rw = _Rows(A, br, tr, spectra)
    s, e, ts, te, disagreements = _intervals(rw, br, tr, spectra)
    feasible = int(np.maximum(e - s, 0).sum())
    theorem_feasible = int(np.maximum(te - ts, 0).sum())
    best = _best(rw, br, tr, spectra, s, e, limit, top, per_second)
    return (feasible, theorem_feasible, disagreements), best


def _best(
    rw: _Rows,
    br: np.ndarray,
    tr: np.ndarray,
    spectra: Sequence[tuple[float, float]],
    s: np.ndarray,
    e: np.ndarray,
    limit: float,
    top: int,
    per_second: bool = False,
) -> list[tuple[float, float, float, float]]:
    """The ``top`` smallest worst-case ρ < limit over the feasible intervals [s, e) per row
    (with ``per_second`` the ``top`` smallest ρ^(1/T), each row at its own T).

    Along a row, ρ = max(√F, √G) (every topology's F and G maxed) falls while G < F and rises
    from the first index where G ≥ F: its minimum is at that crossing or just before it, and
    {ρ ≤ c} is an interval for every c. So: the exact minimum of each row in increasing order of
    the row's lower bound, until the ``top``-th smallest minimum c is below the next bound; then
    every point with ρ ≤ c (at least ``top`` of them) from the rows whose minimum is ≤ c. The key
    ρ^(1/T) is increasing in ρ on a row (one T), so the same holds for it: bounds and minima are
    taken to the power 1/T of their row, and the key threshold c is ρ ≤ c^T on a row.
    """
    if top <= 0:
        return []
    inv = 1.0 / tr if per_second else np.ones(tr.size)  # the key's exponent, per row
    A = rw.A
    tops = range(len(spectra))
    bound = np.zeros(br.size)
    for per in rw.parts:
        for _ttl, _p2, h, _omp in per:
            np.maximum(bound, np.sqrt(h * h), out=bound)  # ≤ √F ≤ ρ, in floating point
    cand = np.nonzero((e > s) & (bound < limit))[0]
    bkey = bound**inv  # a lower bound on every key of the row
    cand = cand[np.argsort(bkey[cand], kind="stable")]

    def fg(rows: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return rw.F(rows, idx, tops), rw.G(rows, idx, tops)

    def worst(rows: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return rw.rho(rows, idx, tops)

    cross = np.zeros(cand.size, dtype=np.int64)
    mins = np.full(cand.size, np.inf)
    pos, batch = 0, max(2 * top, 64)
    c = math.inf
    while pos < cand.size:
        if pos >= top:
            c = float(np.partition(mins[:pos], top - 1)[top - 1])
            if bkey[cand[pos]] > c:
                break  # no later row has a point ≤ c
        sl = slice(pos, min(cand.size, pos + batch))
        rows = cand[sl]
        lo, hi = s[rows], e[rows]

        def crossed(r: np.ndarray, i: np.ndarray, rows: np.ndarray = rows) -> np.ndarray:
            F, G = fg(rows[r], i)
            return np.asarray(G >= F)

        x = _first_true(crossed, (lo + hi) // 2, hi)
        cross[sl] = x
        w1 = worst(rows, np.clip(x - 1, lo, hi - 1))
        w2 = worst(rows, np.clip(x, lo, hi - 1))
        mins[sl] = np.minimum(w1, w2) ** inv[rows]
        pos = sl.stop
        batch *= 2
    if pos >= top:
        c = float(np.partition(mins[:pos], top - 1)[top - 1])
    keep = np.nonzero(mins[:pos] <= c)[0]
    rows, x = cand[keep], cross[keep]
    lo, hi = s[rows], e[rows]
    if math.isfinite(c):  # {ρ ≤ c} ∩ [s, e): √F ≤ c from its start, √G > c from its end
        # the key's threshold as a ρ per row; per second c^T, widened by 10⁻¹² so that the
        # rounding of (ρ^(1/T))^T drops no point (the extra ones are sorted out below)
        thr = np.full(rows.size, c) if not per_second else c ** tr[rows] * (1 + 1e-12)

        def f_le(r: np.ndarray, i: np.ndarray) -> np.ndarray:
            return np.asarray(np.sqrt(fg(rows[r], i)[0]) <= thr[r])

        def g_gt(r: np.ndarray, i: np.ndarray) -> np.ndarray:
            return np.asarray(np.sqrt(np.maximum(fg(rows[r], i)[1], 0.0)) > thr[r])

        lo = np.maximum(lo, _first_true(f_le, x, hi))
        hi = _first_true(g_gt, x, hi)
    n = np.maximum(hi - lo, 0)
    r = np.repeat(rows, n)
    idx = np.repeat(lo, n) + np.arange(r.size) - np.repeat(np.cumsum(n) - n, n)
    w = worst(r, idx)
    ok = np.nonzero(w < limit)[0]
    ok = ok[np.argsort(w[ok] ** inv[r[ok]], kind="stable")[:top]]
    return [(-float(w[i]), float(A[idx[i]]), float(br[r[i]]), float(tr[r[i]])) for i in ok.tolist()]
