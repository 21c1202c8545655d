"""The age model of a delay: it grows by at most ``max_increase`` samples per sample.

A follower acts at sample k on the freshest packet it holds, sent at k − d(k). At k + 1 either a
newer packet has arrived (the delay may drop to anything down to d_min) or not, and the held one
is a sample older. So an acoustic link obeys d(k+1) ≤ d(k) + 1; ``delay.max_increase`` = m
generalizes it to d(k+1) ≤ d(k) + m (a rate: samples per sample, seconds per second). The
paper's model lets d(k) jump anywhere in [d_min, d_max]; it stays the default.

With the age model the delay modes (and, with several topologies, the (topology, delay) modes,
the topology switching freely) are a switched system constrained to the graph of allowed
transitions: mode (σ', d') may follow (σ, d) iff d' ≤ d + m (`transitions`). Its joint spectral
radius over the walks of that graph is at most the unconstrained one. auvform brackets it
(docs/theory.md §10):

* **certified**: a common quadratic function (valid for any sequence, so for these), or one
  quadratic function per delay node, P_d for the delay applied last, with
  R_{σ,d'}ᵀ P_{d'} R_{σ,d'} ⪯ γ² P_d for every allowed d → d' and every topology σ
  (`age_problem`, solved and verified by `auvform.graphcert`);
* **rejected**: a closed walk of the graph (a cycle of modes in which every step, the wrap from
  the last to the first included, raises the delay by at most m) whose product's growth is
  proven (`auvform.switching.growth_proof`) and replayed on the full lift: repeated, it is a
  delay sequence the age model allows. Lower bounds come from closed walks only
  (`search_walks`, `greedy_walk`).

`age_schedule` draws the random delay sequences `simulate` and the confirming runs use.

Example
-------
>>> transitions([1, 2, 3], 1).astype(int).tolist()
[[1, 1, 0], [1, 1, 1], [1, 1, 1]]
>>> respects_age([1, 2, 3, 1], 1), respects_age([1, 3], 1), respects_age([3, 2, 1], 1)
(True, False, False)
>>> respects_age([3, 2, 1], 1, cyclic=False)
True
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np

from auvform import progress
from auvform.effort import advice, scaled
from auvform.graphcert import (
    MAX_GRAPH_WORK,
    GraphCertificate,
    GraphProblem,
    GraphWork,
    graph_certificate,
    graph_round_work,
)
from auvform.growth import _operators
from auvform.products import (
    DEFAULT_PRODUCT_WORK,
    GREEDY_FACTOR,
    PRODUCT_SLACK,
    ProductSearch,
    _batched_norm,
    _batched_rho,
    _canonical,
    _settled_cycle,
)
from auvform.quadcert import QuadraticCertificate, _pnorm_factor
from auvform.skipnotes import search_note
from auvform.switching import Witness, _witness

__all__ = [
    "AgeAnalysis",
    "age_problem",
    "age_schedule",
    "age_schedules",
    "analyze_age",
    "greedy_walk",
    "respects_age",
    "search_walks",
    "transitions",
]


def transitions(delays: Sequence[int], max_increase: int | None) -> np.ndarray:
    """``allowed[a, b]``: mode b may follow mode a, i.e. delays[b] ≤ delays[a] + max_increase
    (every pair when ``max_increase`` is None: the arbitrary model)."""
    d = np.asarray(delays, dtype=np.int64)
    if max_increase is None:
        return np.ones((d.size, d.size), dtype=bool)
    return np.asarray(d[None, :] <= d[:, None] + int(max_increase), dtype=bool)


def respects_age(delays: Sequence[int], max_increase: int | None, cyclic: bool = True) -> bool:
    """Every step of the delay sequence rises by at most ``max_increase``; with ``cyclic`` the
    wrap from the last to the first too (the sequence is repeated). None allows everything."""
    if max_increase is None or len(delays) < 2:
        return True
    d = [int(x) for x in delays]
    pairs = list(itertools.pairwise(d)) + ([(d[-1], d[0])] if cyclic else [])
    return all(b <= a + max_increase for a, b in pairs)


def age_schedule(
    rng: np.random.Generator, lo: int, hi: int, K: int, max_increase: int | None
) -> np.ndarray:
    """K random delays of the age model: d(0) uniform in [lo, hi], then d(k+1) uniform in
    [lo, min(d(k) + max_increase, hi)] (a new packet of any age up to one sample older than the
    held one). ``max_increase`` None: independent uniform draws (the arbitrary model)."""
    row: np.ndarray = age_schedules([rng], lo, hi, K, max_increase)[0]
    return row


def age_schedules(
    rngs: Sequence[np.random.Generator],
    lo: int,
    hi: int,
    K: int,
    max_increase: int | None,
    block: int = 64,
) -> np.ndarray:
    """`age_schedule` for one run per generator, (R, K): each run draws its K uniforms from its
    own generator (so a run's schedule does not depend on the others); the recursion is
    vectorized over blocks of ``block`` runs (a transient of block × K uniforms)."""
    R = len(rngs)
    out = np.empty((R, K), dtype=np.int64)
    if max_increase is None:
        for r, rng in enumerate(rngs):
            out[r] = rng.integers(lo, hi + 1, size=K)
        return out
    for b0 in range(0, R, block):
        part = rngs[b0 : b0 + block]
        U = np.empty((len(part), K))
        for r, rng in enumerate(part):
            U[r] = rng.random(K)
        if not K:
            continue
        d = np.minimum(lo + np.floor(U[:, 0] * (hi - lo + 1)).astype(np.int64), hi)
        rows = out[b0 : b0 + len(part)]
        rows[:, 0] = d
        for k in range(1, K):
            top = np.minimum(d + max_increase, hi)
            d = np.minimum(lo + np.floor(U[:, k] * (top - lo + 1)).astype(np.int64), top)
            rows[:, k] = d
    return out


def age_problem(
    matrices: Sequence[np.ndarray], delays: Sequence[int], max_increase: int
) -> GraphProblem:
    """The age model's graph of delay nodes: node d (the delay applied last) has, for every
    mode a with delay d' ≤ d + m (every topology), the constraint Aₐᵀ P_{d'} Aₐ ⪯ γ² P_d.

    Path-complete for the age model (docs/theory.md §10): along an allowed signal the walk
    v_0 = d_max, v_k = d(k − 1) uses an edge at every step, so V = xᵀP_{v_k}x shrinks by γ².
    """
    values = sorted({int(d) for d in delays})
    index = {d: i for i, d in enumerate(values)}
    cons = tuple(
        (i, index[int(d2)], a)
        for i, d in enumerate(values)
        for a, d2 in enumerate(delays)
        if int(d2) <= d + max_increase
    )
    return GraphProblem(tuple(values), cons, tuple(np.asarray(A, float) for A in matrices))


# --------------------------------------------------------------------------- products on walks


def search_walks(
    matrices: Sequence[np.ndarray],
    allowed: np.ndarray,
    max_depth: int = 8,
    max_work: float = DEFAULT_PRODUCT_WORK,
    max_width: int = 4096,
    rhos: Sequence[float] | None = None,
) -> ProductSearch:
    """`auvform.switching.search_products` restricted to walks of the transition graph.

    A node is a walk (s_1 … s_j) (``allowed[s_i, s_{i+1}]``), extended only along allowed
    transitions. Its ρ(Π)^(1/j) is a lower bound only for a *closed* walk (allowed[s_j, s_1]:
    repeated, it is an allowed signal), so only those count. Upper bound (Gripenberg): every
    infinite allowed signal splits into blocks that are walks (a piece of a walk is a walk, and
    the tree holds the walks from every first mode), each pruned (‖Π‖^(1/j) ≤ θ) or of the
    current depth K, so the constrained JSR ≤ max(θ, max over the nodes at depth K of
    ‖Π‖^(1/K)), lowered only while no node was discarded by the width limit. Work counted as
    there (N³ per product).
    """
    m = len(matrices)
    mats = np.asarray(matrices, dtype=float)
    unit = float(mats.shape[1]) ** 3
    ok = np.asarray(allowed, dtype=bool)
    work = 0.0
    max_width = max(m, min(max_width, int(2e7 // max(1, mats.shape[1] ** 2))))
    seqs = np.arange(m, dtype=np.int64)[:, None]
    prods = mats.copy()
    lower = -1.0
    best_seq: tuple[int, ...] = (0,)
    upper, complete, count, stopped, depth = math.inf, True, 0, "depth", 0
    next_work = math.inf
    for k in range(1, max_depth + 1):
        level = prods.shape[0] * unit * 3.0
        if work + level > max_work and k > 1:
            stopped, next_work = "work", level
            break
        work += level
        progress.tick("product search on allowed transitions", k, max_depth)
        depth = k
        count += prods.shape[0]
        closed = ok[seqs[:, -1], seqs[:, 0]]
        pick = np.nonzero(_canonical(seqs, m) & closed)[0]
        rho = np.zeros(prods.shape[0])
        if k == 1 and rhos is not None:
            rho[:] = np.asarray(rhos, dtype=float)
        else:
            rho[pick] = _batched_rho(prods[pick])
        grow = rho ** (1.0 / k)
        i = int(np.argmax(grow))
        if grow[i] > lower:
            lower, best_seq = float(grow[i]), tuple(int(s) for s in seqs[i])
        nrm = _batched_norm(prods) ** (1.0 / k)
        th = lower
        if complete:
            upper = min(upper, max(th, float(nrm.max()) if nrm.size else th))
        keep = nrm > th
        if not keep.any():
            stopped = "pruned"
            if complete:
                upper = min(upper, th)
            break
        if k == max_depth:
            break
        seqs, prods, grow, nrm = seqs[keep], prods[keep], grow[keep], nrm[keep]
        children = int(ok[seqs[:, -1]].sum())
        if children > max_width:
            complete = False
            score = np.maximum(grow, nrm * 0.999)
            order = np.argsort(-score, kind="stable")
            fan = ok[seqs[order, -1]].sum(axis=1)
            take = max(1, int(np.searchsorted(np.cumsum(fan), max_width, side="right")))
            top = order[:take]
            seqs, prods = seqs[top], prods[top]
        new_seqs, new_prods = [], []
        for j in range(m):
            sel = ok[seqs[:, -1], j]
            if sel.any():
                s = seqs[sel]
                new_seqs.append(np.hstack([s, np.full((s.shape[0], 1), j, dtype=np.int64)]))
                new_prods.append(mats[j] @ prods[sel])
        seqs, prods = np.concatenate(new_seqs), np.concatenate(new_prods)
    if not complete and stopped == "depth":
        stopped = "width"
    return ProductSearch(lower, best_seq, upper, depth, count, complete, stopped, work, next_work)


def greedy_walk(
    matrices: Sequence[np.ndarray],
    allowed: np.ndarray,
    *,
    steps: int = 16384,
    starts: int = 2,
    max_work: float = DEFAULT_PRODUCT_WORK,
    norm_factors: Sequence[np.ndarray] | None = None,
) -> tuple[float, tuple[int, ...]]:
    """`auvform.switching.greedy_cycle` on the walks of the transition graph.

    Every step applies, among the modes allowed after the last one, the one under which the
    state grows most (in the norm ‖L_bᵀ y‖ of the mode's node when ``norm_factors`` gives one
    factor per mode), and renormalizes. The trajectory settles into a periodic tail: its cycle
    is a closed walk (the step into the cycle's first mode was taken from a copy of its last),
    so ρ(Π)^(1/p) is a lower bound on the constrained JSR. Work counted in ``max_work`` as
    there; deterministic. Returns (-1, ()) when nothing settled.
    """
    mats = np.asarray(matrices, dtype=float)
    m, N = mats.shape[0], mats.shape[1]
    ok = np.asarray(allowed, dtype=bool)
    ops, apply_all = _operators(list(mats))
    per_factor = apply_all / m * N
    stacked = None
    if norm_factors is None and not isinstance(ops[0], np.ndarray):
        import scipy.sparse as sp

        stacked = sp.vstack(ops, format="csr")
        per_step = apply_all
    else:
        per_step = 2.0 * m * N * N * (1 if norm_factors is None else 2)
    steps = int(min(steps, 0.5 * max_work / (per_step * max(1, starts))))
    if steps < 64 or m < 2:
        return -1.0, ()
    W = None if norm_factors is None else np.asarray([L.T for L in norm_factors])
    rng = np.random.default_rng(20261213)
    best = -1.0
    best_cycle: tuple[int, ...] = ()
    budget = 0.5 * max_work
    for _ in range(starts):
        x = rng.standard_normal(N)
        seq: list[int] = []
        mask = np.ones(m, dtype=bool)
        for _k in range(steps):
            Y = (stacked @ x).reshape(m, N) if stacked is not None else mats @ x
            g = (
                np.linalg.norm(Y, axis=1)
                if W is None
                else np.linalg.norm(np.einsum("aij,aj->ai", W, Y), axis=1)
            )
            g = np.where(mask, g, -1.0)
            i = int(np.argmax(g))
            if not g[i] > 0 or not math.isfinite(float(g[i])):
                break
            seq.append(i)
            x = Y[i] / g[i]
            mask = ok[i]
        budget, cycle, growth = _settled_cycle(mats, seq, per_factor, N, budget)
        if cycle is not None and growth > best:
            best, best_cycle = growth, cycle
    return best, best_cycle


def is_closed_walk(sequence: Sequence[int], allowed: np.ndarray) -> bool:
    """Every step of the cyclic sequence of mode indices is an allowed transition."""
    k = len(sequence)
    return k > 0 and all(bool(allowed[sequence[i - 1], sequence[i]]) for i in range(k))


# --------------------------------------------------------------------------- the analysis


@dataclass(frozen=True, eq=False)
class AgeAnalysis:
    """Bounds on the joint spectral radius over the walks of the age model's transition graph,
    with a verified certificate (common or per delay node) or a proven closed-walk witness."""

    labels: tuple[Hashable, ...]
    max_increase: int
    rho: tuple[float, ...]
    lower: float
    upper: float
    verdict: str  # "stable", "unstable", "unknown"
    witness: Witness | None
    certificate: QuadraticCertificate | GraphCertificate | None
    upper_method: str
    search: ProductSearch
    solves: int
    seconds: float
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def gamma(self) -> float | None:
        return None if self.certificate is None else self.certificate.gamma


COMMON = "common quadratic Lyapunov function (covers every delay sequence)"
PATH = "quadratic Lyapunov function per delay node on the allowed transitions"


def _certificates(
    mats: Sequence[np.ndarray],
    delays: Sequence[int],
    max_increase: int,
    rhos: Sequence[float],
    lower: float,
    quick: bool,
    notes: list[str],
    symmetries: Sequence[np.ndarray] = (),
) -> tuple[QuadraticCertificate | GraphCertificate | None, str, int]:
    """A common quadratic function first, asked exactly as `auvform.switching.analyze_switching`
    asks it (`auvform.switching._quadratic_bound`: the whole SDP where affordable, else the
    block-triangular assembly, else the structured solver's one-node graph; it is the one-node
    case of the age graph, with one LMI per mode instead of one per edge), and when none is
    proven below one the per-node functions of `age_problem` by the structured solver
    (`auvform.graphcert`), its rounds stopping at the first function proven below one with
    ``quick``, else below lower + ¾(1 − lower) (a rate good enough for the transient bound).
    Returns the best verified candidate, how it was found and the rounds or solves spent."""
    from auvform.switching import _quadratic_bound

    N = mats[0].shape[0]
    best: QuadraticCertificate | GraphCertificate | None = None
    method = ""
    common: list[str] = []
    cert, _upper, _how, solves = _quadratic_bound(
        mats, rhos, lower, (math.inf, ""), True, quick, common, symmetries
    )
    if cert is not None:
        best, method = cert, COMMON
        if cert.gamma < 1.0:
            return best, method, solves
    problem = age_problem(mats, delays, max_increase)
    work = graph_round_work(problem)
    if work > scaled(MAX_GRAPH_WORK):
        notes.append(
            f"quadratic functions per delay node ({len(problem.nodes)} nodes, "
            f"{len(problem.constraints)} LMIs on the {N}-dimensional state) would cost "
            f"{work:.1e} work units per round of the structured solver (at most "
            f"{scaled(MAX_GRAPH_WORK):.1e}), so they were skipped; it "
            + advice(work, MAX_GRAPH_WORK)
        )
        return best, method, solves
    gwork = GraphWork()
    target = 1.0 if quick or lower <= 0 else lower + 0.75 * (1.0 - lower)
    gcert = graph_certificate(problem, gwork, target=target)
    solves += gwork.solves
    if gcert is not None and (best is None or gcert.gamma < best.gamma):
        best, method = gcert, PATH
    return best, method, solves


def _factors(
    cert: QuadraticCertificate | GraphCertificate | None, delays: Sequence[int]
) -> list[np.ndarray] | None:
    """One norm factor per mode (its delay node's, or the common one), for `greedy_walk`."""
    if cert is None:
        return None
    if isinstance(cert, QuadraticCertificate):
        if cert.scale is not None:
            return None
        L = _pnorm_factor(cert.P)
        return None if L is None else [L] * len(delays)
    values = sorted({int(d) for d in delays})
    Ls = [_pnorm_factor(P) for P in cert.P]
    if any(L is None for L in Ls):
        return None
    return [Ls[values.index(int(d))] for d in delays]  # type: ignore[misc]


def analyze_age(
    matrices: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    delays: Sequence[int],
    max_increase: int,
    *,
    tol: float = 1e-9,
    max_depth: int = 8,
    max_work: float = DEFAULT_PRODUCT_WORK,
    replay_matrices: Sequence[np.ndarray] | None = None,
    use_sdp: bool = True,
    quick: bool = False,
    rhos: Sequence[float] | None = None,
    symmetries: Sequence[np.ndarray] = (),
) -> AgeAnalysis:
    """Decide stability of the modes under every signal of the age model (``delays[a]`` is mode
    a's delay; topologies switch freely): ``stable`` needs a verified certificate below
    1 − tol, ``unstable`` a closed walk whose growth above one is proven and replayed on
    ``replay_matrices`` (the full lifts). Steps: products on short walks; a common quadratic
    function, else one per delay node (`_certificates`); greedy closed walks and the deep
    search on walks. ``quick`` asks each SDP one permissive question (screening in sweeps).
    ``symmetries`` split the common function's structured solve (`auvform.symmetry`). Every
    budget counts work; the answer is the same on any machine.
    """
    t0 = time.monotonic()  # reported, never used in a decision
    base_work, max_work = max_work, scaled(max_work)  # --effort (`auvform.effort`)
    mats = [np.asarray(A, dtype=float) for A in matrices]
    allowed = transitions(delays, max_increase)
    rhos = (
        tuple(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in mats)
        if rhos is None
        else tuple(float(r) for r in rhos)
    )
    notes: list[str] = []
    quick_depth = max(1, min(max_depth, int(math.log(4096) / math.log(max(2, len(mats))))))
    search = search_walks(mats, allowed, quick_depth, max_work * 0.2, rhos=rhos)
    lower = search.lower
    upper, upper_method = search.upper + PRODUCT_SLACK, "products on walks in the spectral norm"
    witness: Witness | None = None
    cert: QuadraticCertificate | GraphCertificate | None = None
    solves = 0
    if lower > 1 + tol:
        witness = _witness(mats, labels, search.best_sequence, lower, replay_matrices)
    if witness is None and use_sdp and lower <= 1 + tol:
        cert, method, solves = _certificates(
            mats, delays, max_increase, rhos, lower, quick, notes, symmetries
        )
        if cert is not None and cert.gamma < upper:
            upper, upper_method = cert.gamma, method
    if witness is None and not upper < 1 - tol:
        from auvform._threads import single_blas

        with single_blas():
            g, cycle = greedy_walk(
                mats,
                allowed,
                max_work=GREEDY_FACTOR * max_work,
                norm_factors=_factors(cert, delays),
            )
        if g > lower and cycle:
            assert is_closed_walk(cycle, allowed)
            lower = g
            notes.append(
                f"a greedy trajectory on the allowed transitions settled into a cycle of "
                f"{len(cycle)} steps growing ×{g:.6f} per step (a lower bound)"
            )
            if g > 1 + tol:
                witness = _witness(mats, labels, cycle, g, replay_matrices, "greedy cycle")
        if witness is None:
            deep = search_walks(mats, allowed, max_depth, max_work, rhos=rhos)
            if deep.complete and deep.upper + PRODUCT_SLACK < upper:
                upper = deep.upper + PRODUCT_SLACK
                upper_method = f"products on walks of length ≤ {deep.depth} (Gripenberg)"
            if deep.lower > lower:
                lower, search = deep.lower, deep
            note = search_note(deep, base_work, "the product search on walks")
            if note is not None and not note.startswith("the product search on walks reached"):
                notes.append(note)
            if lower > 1 + tol and deep.lower >= lower:
                witness = _witness(mats, labels, deep.best_sequence, lower, replay_matrices)
    if witness is not None:
        assert is_closed_walk(witness.indices, allowed)
    if upper < 1 - tol:
        verdict = "stable"
    elif witness is not None and witness.proven_growth > 1 + tol:
        verdict = "unstable"
    else:
        verdict, witness = "unknown", None
    return AgeAnalysis(
        labels=tuple(labels),
        max_increase=max_increase,
        rho=rhos,
        lower=lower,
        upper=upper,
        verdict=verdict,
        witness=witness,
        certificate=cert,
        upper_method=upper_method,
        search=search,
        solves=solves,
        seconds=time.monotonic() - t0,
        notes=tuple(notes),
    )
