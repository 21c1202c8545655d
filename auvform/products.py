"""Searches over products of switched modes: lower bounds on the joint spectral radius.

Branch and bound over products in time order (`search_products`, Gripenberg 1996), which also
gives an upper bound when complete; greedy trajectories that settle into a resonant cycle
(`greedy_cycle`); a beam search over products of blocks (`beam_search`). Every sequence found
here is only a candidate: a witness needs its growth proven (`auvform.growth.proven_growth`).
Budgets count work in N³ units, never seconds (docs/theory.md §3). `auvform.switching`
re-exports the public names.

Example
-------
>>> import numpy as np
>>> from auvform.products import search_products
>>> A1 = np.array([[0.9, 1.0], [0.0, 0.9]])
>>> s = search_products([A1, A1.T], max_depth=4)
>>> bool(s.lower > 1), s.best_sequence
(True, (0, 1))
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvform import progress
from auvform.growth import _log_product, _operators

__all__ = [
    "DEFAULT_PRODUCT_WORK",
    "EIG_UNITS",
    "GREEDY_FACTOR",
    "PRODUCT_SLACK",
    "ProductSearch",
    "beam_search",
    "greedy_cycle",
    "search_products",
]


PRODUCT_SLACK = 1e-7
"""Rounding allowance added to a product bound: the norms of products are computed in floating
point (in a P-norm whose Cholesky factor is itself rounded), so a product bound never claims a
joint spectral radius closer to 1 than this."""
DEFAULT_PRODUCT_WORK = 4e9
"""Default work budget of a product search, in N³ units (about 2 s of BLAS on one core)."""
GREEDY_FACTOR = 8.0
"""The greedy cycle search may spend this many times the product budget: its steps are
matrix–vector products (N² units each, against N³ for a matrix product), and the resonant cycles
it finds are thousands of steps long (a 20-follower chain with delay 0..6: 2,723)."""
EIG_UNITS = 10.0
"""Work of the eigenvalues of one N × N matrix, in N³ units (the QR algorithm: about 10 N³
floating-point operations once reduced to Hessenberg form)."""


# --------------------------------------------------------------------------- branch and bound


def _canonical(seqs: np.ndarray, m: int) -> np.ndarray:
    """Mask of sequences that are the smallest of their cyclic rotations (ρ is rotation-invariant)."""
    K, k = seqs.shape
    if k == 1:
        return np.ones(K, dtype=bool)
    weights = m ** np.arange(k - 1, -1, -1, dtype=np.int64)
    own = seqs @ weights
    best = own.copy()
    for r in range(1, k):
        best = np.minimum(best, np.roll(seqs, -r, axis=1) @ weights)
    return np.asarray(own == best, dtype=bool)


def _batched_rho(prods: np.ndarray) -> np.ndarray:
    if prods.shape[0] == 0:
        return np.zeros(0)
    return np.asarray(np.max(np.abs(np.linalg.eigvals(prods)), axis=-1), dtype=float)


def _batched_norm(prods: np.ndarray) -> np.ndarray:
    if prods.shape[0] == 0:
        return np.zeros(0)
    return np.asarray(np.linalg.norm(prods, ord=2, axis=(1, 2)), dtype=float)


@dataclass(frozen=True)
class ProductSearch:
    """Result of the product search: a lower bound, and an upper bound if the search was complete."""

    lower: float
    best_sequence: tuple[int, ...]
    upper: float
    depth: int
    products: int
    complete: bool
    stopped_by: str  # "depth", "work", "width", "pruned", "certificate" (not searched: certified)
    work: float = 0.0  # spent, in the N³ units of max_work; work + next_work reaches depth + 1
    next_work: float = math.inf  # the level not started (stopped by "work" or "depth")


def search_products(
    matrices: Sequence[np.ndarray],
    max_depth: int = 8,
    max_work: float = DEFAULT_PRODUCT_WORK,
    norm_matrices: Sequence[np.ndarray] | None = None,
    theta: float | None = None,
    max_width: int = 4096,
    rhos: Sequence[float] | None = None,
) -> ProductSearch:
    """Branch and bound over products in time order (Gripenberg, Linear Algebra Appl. 1996).

    A node is a sequence (s_1 … s_j) with product Π = A_{s_j} ⋯ A_{s_1}. Its ρ(Π)^(1/j) is a lower
    bound on the JSR. A node whose norm satisfies ‖Π‖^(1/j) ≤ θ is pruned; every long product then
    splits into pruned blocks and blocks that survive to the current depth K, so
    JSR ≤ max(θ, max over survivors of ‖Π‖^(1/K)). When survivors exceed ``max_width`` only the
    ones with the largest ρ are kept: the lower bound stays valid, and the upper bound is the one
    reached before the truncation (``complete`` is False).

    ``norm_matrices`` are the modes in coordinates where the chosen norm is Euclidean (e.g. the
    P-norm of a quadratic certificate); by default the spectral norm of the matrices themselves.
    ``rhos``, the modes' own spectral radii when the caller has them, spare the first level's
    eigenvalues.

    The budget ``max_work`` counts work, not seconds: each product evaluated costs N³ for
    N × N matrices, so the result depends only on the inputs (never on the machine's speed).
    A level that would exceed the budget is not started (``stopped_by`` = "work").

    Soundness of ``upper``: it is lowered only at levels reached while the search is still
    complete (no survivor discarded by the width limit). Once survivors were discarded, an
    "everything pruned" level proves nothing about the discarded ones, so ``upper`` keeps the
    value it had before the truncation.
    """
    m = len(matrices)
    mats = np.asarray(matrices, dtype=float)
    nmats = mats if norm_matrices is None else np.asarray(norm_matrices, dtype=float)
    unit = float(mats.shape[1]) ** 3
    work = 0.0
    # memory: a level holds width × N² numbers three times over; keep it under ~0.5 GB
    max_width = max(m, min(max_width, int(2e7 // max(1, mats.shape[1] ** 2))))
    seqs = np.arange(m, dtype=np.int64)[:, None]
    prods = mats.copy()
    nprods = nmats.copy()
    lower = -1.0
    best_seq: tuple[int, ...] = (0,)
    upper = math.inf
    complete = True
    count = 0
    stopped = "depth"
    depth = 0
    next_work = math.inf
    for k in range(1, max_depth + 1):
        level = prods.shape[0] * unit * 3.0  # eigenvalues of the canonical ones, and norms
        if work + level > max_work and k > 1:
            stopped, next_work = "work", level
            break
        work += level
        progress.tick("switching product search", k, max_depth)
        depth = k
        count += prods.shape[0]
        canon = np.nonzero(_canonical(seqs, m))[0]
        rho = np.zeros(prods.shape[0])
        if k == 1 and rhos is not None:
            rho[:] = np.asarray(rhos, dtype=float)
        else:
            rho[canon] = _batched_rho(prods[canon])
        grow = rho ** (1.0 / k)
        i = int(np.argmax(grow))
        if grow[i] > lower:
            lower, best_seq = float(grow[i]), tuple(int(s) for s in seqs[i])
        nrm = _batched_norm(nprods) ** (1.0 / k)
        th = lower if theta is None else max(theta, lower)
        if complete:
            upper = min(upper, max(th, float(nrm.max()) if nrm.size else th))
        keep = nrm > th
        if not keep.any():
            stopped = "pruned"
            if complete:  # a proof only when nothing was discarded on the way
                upper = min(upper, th)
            break
        if k == max_depth:
            alive = int(keep.sum())  # the next level: every survivor times every mode (below)
            alive = alive if alive * m <= max_width else max(1, max_width // m)
            next_work = alive * m * unit * 3.0
            break
        seqs, prods, nprods, grow = seqs[keep], prods[keep], nprods[keep], grow[keep]
        if seqs.shape[0] * m > max_width:
            complete = False
            # keep the most promising: largest growth (ρ of rotations is shared; use norms too)
            score = np.maximum(grow, nrm[keep] * 0.999)
            top = np.argsort(-score, kind="stable")[: max(1, max_width // m)]
            seqs, prods, nprods = seqs[top], prods[top], nprods[top]
        # extend every survivor by every mode (later in time: left multiplication)
        seqs = np.concatenate(
            [np.hstack([seqs, np.full((seqs.shape[0], 1), j, dtype=np.int64)]) for j in range(m)]
        )
        prods = np.concatenate([mats[j] @ prods for j in range(m)])
        nprods = np.concatenate([nmats[j] @ nprods for j in range(m)])
    # `upper` was only lowered at levels reached without truncation, so it stays valid
    if not complete and stopped == "depth":
        stopped = "width"
    return ProductSearch(
        lower=lower,
        best_sequence=best_seq,
        upper=upper,
        depth=depth,
        products=count,
        complete=complete,
        stopped_by=stopped,
        work=work,
        next_work=next_work if stopped in ("work", "depth") else math.inf,
    )


# --------------------------------------------------------------------------- greedy cycles


def _period(seq: Sequence[int]) -> int | None:
    """The shortest period p ≤ L/2 of the last half (L symbols) of ``seq``, or None.

    >>> _period([5, 5, 0, 1, 1, 0, 1, 1, 0, 1, 1, 0, 1, 1])
    3
    >>> _period([0, 1, 2, 3, 4, 5]) is None
    True
    """
    tail = np.asarray(seq[len(seq) - len(seq) // 2 :])
    for p in range(1, len(tail) // 2 + 1):
        if np.array_equal(tail[p:], tail[:-p]):
            return p
    return None


def greedy_cycle(
    matrices: Sequence[np.ndarray],
    *,
    steps: int = 16384,
    starts: int = 2,
    max_work: float = DEFAULT_PRODUCT_WORK,
    norm_factor: np.ndarray | None = None,
) -> tuple[float, tuple[int, ...]]:
    """A lower bound on the JSR from greedy trajectories, and the periodic sequence behind it.

    From ``starts`` fixed pseudo-random states, every step applies the mode under which the
    state grows most (in the norm ‖Lᵀx‖ when ``norm_factor`` L is given, e.g. the Cholesky
    factor of a Lyapunov function's P), and renormalizes. Such a trajectory settles into a
    periodic mode sequence — the resonance that destabilizes, or the slowest-decaying cycle —
    which branch and bound reaches only at a depth of hundreds. The repeating tail Π of the
    sequence gives ρ(Π)^(1/p) ≤ JSR (returned with the cycle in time order; -1 and () when no
    cycle settled). Only matrix–vector products until a cycle is found, all counted in ``max_work``
    (N² per product, N³ per factor of the cycle and 10 N³ for its eigenvalues); sparse modes
    (`_operators`) cost 2 per nonzero instead, so a lift of dimension 768 with eleven modes
    takes 10⁵ steps in seconds. Deterministic.
    Whatever it returns is a candidate: a witness must still be proven (`proven_growth`).
    """
    mats = np.asarray(matrices, dtype=float)
    m, N = mats.shape[0], mats.shape[1]
    ops, apply_all = _operators(list(mats))
    per_factor = apply_all / m * N  # one factor of the cycle's product: N columns
    stacked: Any = None
    if norm_factor is None and not isinstance(ops[0], np.ndarray):
        import scipy.sparse as sp

        stacked = sp.vstack(ops, format="csr")  # every mode at once: 2 per nonzero
        per_step = apply_all
    else:
        per_step = 2.0 * m * N * N
    steps = int(min(steps, 0.5 * max_work / (per_step * max(1, starts))))
    if steps < 64 or m < 2:
        return -1.0, ()
    rng = np.random.default_rng(20261213)
    W = None if norm_factor is None else norm_factor.T
    best: float = -1.0
    best_cycle: tuple[int, ...] = ()
    budget = 0.5 * max_work
    for _ in range(starts):
        x = rng.standard_normal(N)
        seq: list[int] = []
        for _k in range(steps):
            Y = (stacked @ x).reshape(m, N) if stacked is not None else mats @ x
            g = np.linalg.norm(Y if W is None else Y @ W.T, axis=1)
            i = int(np.argmax(g))
            if not g[i] > 0 or not math.isfinite(float(g[i])):
                break
            seq.append(i)
            x = Y[i] / g[i]
        budget, cycle, growth = _settled_cycle(mats, seq, per_factor, N, budget)
        if cycle is not None and growth > best:
            best, best_cycle = growth, cycle
    return best, best_cycle


# --------------------------------------------------------------------------- beam search


def beam_search(
    blocks: Sequence[np.ndarray],
    steps: Sequence[int],
    *,
    width: int = 48,
    depth: int = 6,
    max_work: float = DEFAULT_PRODUCT_WORK,
) -> tuple[float, tuple[int, ...]]:
    """Best growth per sample ρ(Π)^(1/Σt) over products of blocks, by a beam search.

    ``blocks`` are matrices that each stand for ``steps`` samples (a run A_i^t has t steps).
    Every level extends each kept product by every block and keeps the ``width`` best by growth
    per sample; products are renormalized (their scale kept as a logarithm). A lower-bound
    search only: whatever it returns must still be proven (`proven_growth`). Deterministic.
    """
    nb = len(blocks)
    if nb == 0:
        return -1.0, ()
    mats = np.asarray(blocks, dtype=float)
    N = mats.shape[1]
    # memory: one level holds width × blocks products of N² numbers; keep it under ~0.3 GB
    width = min(width, int(2e7 // (nb * N * N)))
    if width < 1:
        return -1.0, ()
    stp = np.asarray(steps, dtype=float)
    unit = float(N) ** 3
    if nb * EIG_UNITS * unit > max_work:  # not even the first level's eigenvalues
        return -1.0, ()
    seqs: list[tuple[int, ...]] = [(b,) for b in range(nb)]
    prods = mats.copy()
    nrm = np.linalg.norm(prods, axis=(1, 2))
    nrm[nrm == 0] = 1.0
    prods /= nrm[:, None, None]
    logs = np.log(nrm)
    lens = stp.copy()
    best = -1.0
    best_seq: tuple[int, ...] = ()
    work = nb * EIG_UNITS * unit
    for level in range(depth):
        rho = np.max(np.abs(np.linalg.eigvals(prods)), axis=-1)
        with np.errstate(divide="ignore"):
            g = np.exp((np.log(rho) + logs) / lens)
        g[~np.isfinite(g)] = 0.0
        i = int(np.argmax(g))
        if g[i] > best:
            best, best_seq = float(g[i]), seqs[i]
        if level == depth - 1:
            break
        order = np.argsort(-g, kind="stable")
        kept: list[int] = []
        seen: set[tuple[int, ...]] = set()
        for j in order:
            key = min(seqs[j][r:] + seqs[j][:r] for r in range(len(seqs[j])))
            if key in seen:
                continue
            seen.add(key)
            kept.append(int(j))
            if len(kept) >= width:
                break
        cost = len(kept) * nb * unit * (2.0 + EIG_UNITS)
        if work + cost > max_work:
            break
        work += cost
        progress.tick("beam search for a witness", level + 1, depth)
        ks = np.array(kept)
        new = np.einsum("bij,kjl->bkil", mats, prods[ks]).reshape(-1, N, N)
        nn = np.linalg.norm(new, axis=(1, 2))
        nn[nn == 0] = 1.0
        new /= nn[:, None, None]
        logs = (np.log(nn).reshape(nb, len(ks)) + logs[ks][None, :]).reshape(-1)
        lens = (stp[:, None] + lens[ks][None, :]).reshape(-1)
        seqs = [seqs[k] + (b,) for b in range(nb) for k in kept]
        prods = new
    return best, best_seq


def _settled_cycle(
    mats: np.ndarray | Sequence[np.ndarray],
    seq: Sequence[int],
    per_factor: float,
    N: int,
    budget: float,
) -> tuple[float, tuple[int, ...] | None, float]:
    """The cycle a greedy walk ``seq`` settled into (its last period, `_period`), priced: (the
    budget left, the cycle, its growth ρ(Π)^(1/p)), or a None cycle when the walk did not
    settle, the cycle's product and eigenvalues cost more than the budget left (then nothing
    is spent), or the product vanishes or overflows. Shared by `greedy_cycle` and the age
    model's walk search (`auvform.agemodel`)."""
    p = _period(seq)
    if p is None:
        return budget, None, 0.0
    cycle = tuple(seq[-p:])
    cost = p * per_factor + EIG_UNITS * float(N) ** 3
    if cost > budget:
        return budget, None, 0.0
    budget -= cost
    got = _log_product(list(mats), cycle)
    if got is None:
        return budget, None, 0.0
    return budget, cycle, math.exp(got[2] / p)
