"""Switched linear systems x(k+1) = A_σ(k) x(k): witnesses and verified Lyapunov certificates.

Modes are closed-loop matrices: P of (10) per topology, the lifted Φ_d of controller (17) per
delay, or one per (topology, delay) pair. Stability under *arbitrary* switching is equivalent to
a joint spectral radius (JSR) below one (docs/theory.md §3). auvform brackets the JSR:

* **lower bound and witness**: max ρ(Π)^(1/k) over products Π of length k. A product above one
  is a destabilizing periodic sequence, reported in time order (first element acts first) and
  replayed on the matrices to measure its growth.
* **upper bound and certificate**: a common quadratic Lyapunov function P ≻ 0 with
  A_iᵀ P A_i ⪯ γ² P, found by SDP (cvxpy + Clarabel) and then *verified without the solver*:
  Cholesky P = L Lᵀ, γ = max_i ‖Lᵀ A_i L⁻ᵀ‖₂ plus a rounding margin. The solver's status is never
  evidence. Where no quadratic function works, the branch-and-bound of Gripenberg (1996) over
  products in the P-norm gives a sharper bound.

Between the bounds the honest answer is "inconclusive".

Example
-------
>>> import numpy as np
>>> from auvform.switching import analyze_switching
>>> A1 = np.array([[0.9, 1.0], [0.0, 0.9]])
>>> A2 = A1.T
>>> r = analyze_switching([A1, A2], ["a", "b"], max_depth=8)
>>> r.verdict, r.witness.sequence if r.witness else None
('unstable', ('a', 'b'))
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla

from auvform import progress, skipnotes
from auvform.effort import scaled
from auvform.lmi.graphcert import (
    EPS,
    MODE_REL_ERROR,
    cholesky_factor,
    edge_transform,
    first_order_margin,
    prove_graph_rate,
    verify_graph_certificate,
)
from auvform.lmi.ipm import iteration_work
from auvform.lmi.solve import MAX_ITERATIONS, LyapunovGraph, average_lyapunov, solve_graph

__all__ = [
    "FLOAT_PRODUCT",
    "MAX_LMI_WORK",
    "MAX_MARGIN_COST",
    "MAX_PROOF_WORK",
    "MAX_SDP_COST",
    "DwellResult",
    "QuadraticCertificate",
    "SwitchingAnalysis",
    "Witness",
    "analyze_switching",
    "cheap_certificate",
    "dwell_time_bound",
    "growth_proof",
    "lyapunov_certificate",
    "product",
    "prove_cycle_growth",
    "proven_growth",
    "replay_growth",
    "sdp_certificate",
    "sdp_cost",
    "verify_quadratic_certificate",
]

MAX_SDP_COST = 1.5e9
"""Largest work of one SDP solve, in the units of `sdp_cost` (about 5 s of Clarabel with its
supernodal factorization on one core of a 2-core machine; a 40-dimensional lift with four modes
costs 3.3e9 and takes half a minute to several minutes). A count, never a clock."""


MAX_MARGIN_COST = 4e9
"""Largest work of the one margin SDP (`auvform.quadsdp.margin_certificate`) asked when the
target SDPs are over `MAX_SDP_COST` or failed: about 30 s of Clarabel on one core of this
2-core machine (the 8-follower chain with delay 0..3: 40 dimensions, four modes, 3.3e9)."""


MAX_LMI_WORK = 2e12
"""Largest work of the structured margin rounds (`auvform.lmi.solve.solve_graph`) asked where
the whole SDP is over `MAX_SDP_COST`, in `auvform.lmi.ipm.iteration_work` units (floating-point
operations up to a constant): at most four rounds for an 80-dimensional lift with seven modes,
one up to about 100 dimensions, none for 120 (bench/lmi.py: the 10-follower ring's one round,
80 dimensions, spent 2.3e11 in 13 s of one core). A count, never a clock."""


RECENTRE_BELOW = 1.01
"""A margin SDP whose function verifies between 1 and this is re-centred once (one more solve):
close enough that the next function is likely to verify below one."""


def sdp_cost(N: int, lmis: int) -> float:
    """Work of one interior-point iteration of an SDP with ``lmis`` N × N LMIs (plus the two
    bounds on P), in floating-point operations up to a constant.

    Clarabel's KKT system holds one dense block of the cone's svec size m = N(N + 1)/2 per
    PSD constraint, and factoring it costs m³: the work is (lmis + 2)·m³, whatever the number
    of unknowns. This is why a common quadratic function on a lift of dimension N costs
    like N⁶ (docs/theory.md §3).

    >>> sdp_cost(24, 4) < MAX_SDP_COST < sdp_cost(40, 4)
    True
    """
    m = N * (N + 1) // 2
    return float(lmis + 2) * float(m) ** 3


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
SPARSE_DENSITY = 0.15
"""Modes with at most this fraction of nonzero entries (and N ≥ 48) are applied as sparse
matrices in trajectories and products (`_operators`): a reduced delay lift R_d has about
n(d_max + 4) + 2·|edges| nonzeros out of (n(d_max + 2))², 2 % for 64 followers with delay 0..10.
Only the rounding of the sums changes; products are still formed, and proven, in full."""


# --------------------------------------------------------------------------- certificates


@dataclass(frozen=True, eq=False)
class QuadraticCertificate:
    """A verified quadratic Lyapunov function V(x) = xᵀ P x common to every mode.

    ``gamma`` bounds ‖A_i‖_P for every mode, rounding margin included, so every product of
    length k satisfies ρ(Π) ≤ ‖Π‖_P ≤ gamma**k and the JSR is at most gamma.
    """

    P: np.ndarray
    gamma: float
    gammas: tuple[float, ...]
    margin: float
    method: str
    scale: np.ndarray | None = None
    """Powers of two d with P = D P̂ D (D = diag d) and P̂ well conditioned, or None: P was
    verified as P̂ against the modes D A D⁻¹ (`verify_quadratic_certificate`)."""

    @property
    def condition(self) -> float:
        """cond(P), or for a scaled P = D P̂ D the bound cond(P̂)·(max d / min d)² (from
        λ_min(P) ≥ λ_min(P̂) min d², λ_max(P) ≤ λ_max(P̂) max d²), so √condition is a valid
        transient constant κ either way."""
        if self.scale is None:
            w = np.linalg.eigvalsh(self.P)
            return float(w[-1] / w[0])
        d = self.scale
        w = np.linalg.eigvalsh(self.P / np.outer(d, d))
        return float(w[-1] / w[0]) * float(d.max() / d.min()) ** 2


_pnorm_factor = cholesky_factor
"""Lower Cholesky factor of the symmetrized P, or None if P is not positive definite."""


def _transform(L: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Lᵀ A L⁻ᵀ: the mode in coordinates where the P-norm is the Euclidean norm (the one-node
    case of `auvform.lmi.graphcert.edge_transform`)."""
    return edge_transform(L, L, A)


def _powers_of_two(d: np.ndarray) -> bool:
    m, e = np.frexp(d)
    return bool(np.all(m == 0.5) and np.all(np.abs(e) <= 400))


def verify_quadratic_certificate(
    P: np.ndarray,
    matrices: Sequence[np.ndarray],
    method: str = "given",
    scale: np.ndarray | None = None,
) -> QuadraticCertificate | None:
    """Check a candidate P independently of how it was found.

    Returns None if P is not positive definite. The margin accounts for rounding in the
    Cholesky factorization, the triangular solves and the singular values: it grows with the
    dimension and the condition number of P (a first-order backward-error bound, padded ×64).

    ``scale``, powers of two d (|log₂ d| ≤ 400), verifies a badly scaled P = D P̂ D as P̂ against
    the modes D A D⁻¹: ‖A‖_P = ‖D A D⁻¹‖_P̂, and dividing or multiplying by powers of two is
    exact in floating point (no entry may come near the subnormal range), so the proof is the
    same while the margin depends on cond(P̂), not cond(P) (docs/theory.md §3).
    """
    if scale is not None:
        d = np.asarray(scale, dtype=float)
        if d.shape != (P.shape[0],) or not _powers_of_two(d):
            return None
        Ph = np.asarray(P, dtype=float) / np.outer(d, d)
        scaled = [d[:, None] * np.asarray(A, dtype=float) / d[None, :] for A in matrices]
        tiny = 2.0**-960
        if any(np.any((X != 0) & (np.abs(X) < tiny)) for X in [Ph, *scaled]):
            return None
        cert = verify_quadratic_certificate(Ph, scaled, method)
        if cert is None:
            return None
        S = (P + P.T) / 2.0
        return QuadraticCertificate(S, cert.gamma, cert.gammas, cert.margin, method, d)
    L = _pnorm_factor(np.asarray(P, dtype=float))
    if L is None:
        return None
    S = (P + P.T) / 2.0
    w = np.linalg.eigvalsh(S)
    if w[0] <= 0:
        return None
    cond = float(w[-1] / w[0])
    N = S.shape[0]
    gammas = []
    for A in matrices:
        G = _transform(L, A)
        g = float(np.linalg.norm(G, 2))
        gammas.append(g)
    gmax = max(gammas)
    gamma = gmax + first_order_margin(N, cond, gmax)
    if gamma < 1.0:
        gamma = _rigorous_gamma(S, matrices, gamma)
    return QuadraticCertificate(
        P=S, gamma=gamma, gammas=tuple(gammas), margin=gamma - gmax, method=method
    )


def _rigorous_gamma(P: np.ndarray, matrices: Sequence[np.ndarray], gamma: float) -> float:
    """The estimate γ < 1 proven, or the smallest proven value between it and 1 (else inf).

    The first-order margin of `verify_quadratic_certificate` is an estimate; this proves
    c·P − AᵢᵀPAᵢ ≻ 0 with c = γ² for every mode by the rigorous floating-point test of
    `auvform.verify.float_positive_definite_arrays` (rounding of forming the matrix and of
    Cholesky bounded, Higham 2002 §3.5 and Thm 10.3), for these very matrices, and P ≻ 0 too.
    Then ‖Aᵢ‖_P ≤ γ. The proof covers every matrix within ``MODE_REL_ERROR``·|Aᵢ| of Aᵢ,
    entrywise, so it holds for the exact rational modes the floating-point ones were built from
    (gains as decimals, each entry a few roundings away). Tries γ, then closer to 1; returns inf
    if none is proven. The one-node case of `auvform.lmi.graphcert.prove_graph_rate`.
    """
    edges = [(0, 0, np.asarray(A, float)) for A in matrices]
    return prove_graph_rate(
        [P], edges, (gamma, gamma + 0.5 * (1.0 - gamma), gamma + 0.9 * (1.0 - gamma))
    )


def _dlyap(A: np.ndarray, r: float) -> np.ndarray | None:
    """X with (A/r)ᵀ X (A/r) − X = −I, or None; the solver's conditioning warnings are moot
    because every candidate is verified afterwards."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            X = sla.solve_discrete_lyapunov((A / r).T, np.eye(A.shape[0]))
        except (np.linalg.LinAlgError, ValueError):
            return None
    return X if np.all(np.isfinite(X)) else None


def lyapunov_certificate(A: np.ndarray, rho: float | None = None) -> QuadraticCertificate | None:
    """A verified Lyapunov function for one Schur matrix from the discrete Lyapunov equation.

    Solves (A/r)ᵀ X (A/r) − X = −I for a few r between ρ(A) and 1 and keeps the best verified
    bound. Returns None when ρ(A) ≥ 1 or nothing verifies below 1.
    """
    rho = float(np.max(np.abs(np.linalg.eigvals(A)))) if rho is None else rho
    if not rho < 1.0:
        return None
    best: QuadraticCertificate | None = None
    for f in (0.5, 0.2, 0.05):
        r = rho + f * (1.0 - rho)
        X = _dlyap(A, r)
        if X is None:
            continue
        cert = verify_quadratic_certificate(X, [A], method="lyapunov")
        if cert is not None and (best is None or cert.gamma < best.gamma):
            best = cert
    return best


def _precondition(matrices: Sequence[np.ndarray]) -> np.ndarray:
    """A starting quadratic form: the average of normalized per-mode Lyapunov solutions
    (`auvform.lmi.solve.average_lyapunov`).

    The SDP is solved in the coordinates where this form is the identity, which keeps
    Clarabel's iterates well conditioned for nearly marginal modes.
    """
    return average_lyapunov(matrices)


def sdp_certificate(
    matrices: Sequence[np.ndarray],
    targets: Sequence[float],
) -> tuple[QuadraticCertificate | None, int]:
    """Search a common quadratic Lyapunov function by SDP, for each target γ in turn.

    For target γ: minimize t subject to I ⪯ P̃ ⪯ t I and γ² P̃ − Ãᵢᵀ P̃ Ãᵢ ⪰ 0, in preconditioned
    coordinates Ãᵢ = Lᵀ Aᵢ L⁻ᵀ, written straight into Clarabel's conic form
    (`auvform.quadsdp`). Each candidate is mapped back and verified with
    `verify_quadratic_certificate`; the best verified one is returned with the number of solves.
    """
    from auvform.quadsdp import SdpWork, quadratic_certificate

    work = SdpWork()
    cert = quadratic_certificate(matrices, targets, work=work)
    return cert, work.solves


# --------------------------------------------------------------------------- products


def product(matrices: Sequence[np.ndarray], sequence: Sequence[int]) -> np.ndarray:
    """A_{s_k} ⋯ A_{s_1} for the sequence (s_1, …, s_k) in time order (s_1 acts first)."""
    N = matrices[0].shape[0]
    out = np.eye(N)
    for s in sequence:
        out = matrices[s] @ out
    return out


def replay_growth(
    matrices: Sequence[np.ndarray], sequence: Sequence[int], steps: int = 4000, seed: int = 0
) -> float:
    """Average growth per step of ‖x(k)‖ when the sequence is repeated for about ``steps`` steps.

    Starts from a seeded random state and renormalizes each period, so no overflow.
    """
    rng = np.random.default_rng(seed)
    matrices = _operators(matrices)[0]
    x: np.ndarray = np.asarray(rng.standard_normal(matrices[0].shape[0]), dtype=float)
    x = x / float(np.linalg.norm(x))
    k = len(sequence)
    periods = max(2, steps // k)
    burn = periods // 4
    logsum = 0.0
    for p in range(periods):
        for s in sequence:
            x = matrices[s] @ x
        nrm = float(np.linalg.norm(x))
        if nrm == 0.0 or not math.isfinite(nrm):
            return 0.0 if nrm == 0.0 else math.inf
        if p >= burn:
            logsum += math.log(nrm)
        x /= nrm
    return math.exp(logsum / ((periods - burn) * k))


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


# --------------------------------------------------------------------------- proofs of growth


def _float_growth_above(A: np.ndarray, r: float) -> bool:
    """True when ρ(A) ≥ r is shown for this floating-point A by a Lyapunov function of the
    second kind, with first-order rounding margins (the test before `prove_cycle_growth`; used
    only as its labelled fallback, docs/theory.md §6).

    Let B = A / r and X solve Bᵀ X B − X = I. If ρ(B) < 1, the unique solution is
    X = −Σ_k (Bᵀ)^k B^k ≺ 0. So a computed X for which Bᵀ X B − X ≻ 0 is *verified* (its smallest
    eigenvalue above a rounding margin) and which has a direction with xᵀ X x > 0 (beyond the
    same margin) shows ρ(B) ≥ 1, i.e. ρ(A) ≥ r. The margins are first-order bounds on the
    rounding of forming Bᵀ X B − X and of the symmetric eigenvalue solver, padded ×64, as in
    `verify_quadratic_certificate`. Near-defective eigenvalues close to r make X huge and the
    margin with it, so a floating-point artefact (a Jordan block's eigenvalues smeared by
    ε^(1/n)) is not "proven".
    """
    if not (r > 0 and np.all(np.isfinite(A))):
        return False
    B = np.asarray(A, dtype=float) / r
    N = B.shape[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            X = sla.solve_discrete_lyapunov(B.T, -np.eye(N))
        except (np.linalg.LinAlgError, ValueError):
            return False
    if not np.all(np.isfinite(X)):
        return False
    X = (X + X.T) / 2.0
    S = B.T @ X @ B - X
    S = (S + S.T) / 2.0
    nX = float(np.linalg.norm(X, 2))
    nB = float(np.linalg.norm(B, 2))
    margin = 64.0 * N * EPS * (nB * nB + 1.0) * nX + 1e-300
    return bool(np.linalg.eigvalsh(S)[0] > margin and np.linalg.eigvalsh(X)[-1] > margin)


def _operators(matrices: Sequence[np.ndarray]) -> tuple[list[Any], float]:
    """The modes as operators for products (CSR when sparse, `SPARSE_DENSITY`), and the work
    of applying every one of them to one vector (2 per nonzero, or 2 N² each when dense).

    >>> import numpy as np
    >>> ops, work = _operators([np.eye(64), 2 * np.eye(64)])
    >>> type(ops[0]).__name__, work
    ('csr_matrix', 256.0)
    """
    mats = [np.asarray(A, dtype=float) for A in matrices]
    N = mats[0].shape[0]
    nnz = sum(int(np.count_nonzero(A)) for A in mats)
    if N >= 48 and nnz <= SPARSE_DENSITY * len(mats) * N * N:
        import scipy.sparse as sp

        return [sp.csr_matrix(A) for A in mats], 2.0 * nnz
    return list(mats), 2.0 * len(mats) * N * N


def _log_product(
    matrices: Sequence[np.ndarray],
    sequence: Sequence[int],
    partials: list[float] | None = None,
) -> tuple[np.ndarray, float, float] | None:
    """The product of ``sequence`` renormalized at every factor: (Π / e^s, s, log ρ(Π)), or
    None when it vanishes or overflows. Sparse modes are applied as sparse matrices.
    ``partials``, when given, receives an estimate of log ‖A_{s_i} ⋯ A_{s_1}‖₂ after every
    factor (a few power iterations, warm-started from the previous factor's vector: only a
    choice of `prove_cycle_growth`, which verifies whatever it chose)."""
    if len(sequence) > 1:
        matrices = _operators(matrices)[0]
    N = matrices[0].shape[0]
    Pi = np.eye(N)
    logscale = 0.0
    v = np.ones(N) / math.sqrt(N)
    for s in sequence:
        Pi = matrices[s] @ Pi
        nrm = float(np.linalg.norm(Pi))
        if nrm == 0.0 or not math.isfinite(nrm):
            return None
        Pi /= nrm
        logscale += math.log(nrm)
        if partials is not None:
            est = 0.0
            for _ in range(POWER_STEPS):
                w = Pi.T @ (Pi @ v)
                est = float(np.linalg.norm(w))
                if est == 0.0:
                    v = np.ones(N) / math.sqrt(N)
                    break
                v = w / est
            partials.append(logscale + 0.5 * math.log(max(est, 1e-300)))
    rho_scaled = float(np.max(np.abs(np.linalg.eigvals(Pi))))
    if rho_scaled <= 0.0:
        return None
    return Pi, logscale, math.log(rho_scaled) + logscale


SLACK_FACTOR = 1.25
"""Each step of a periodic growth proof gets this many times its estimated rounding bound."""
POWER_STEPS = 4
"""Power iterations per factor for the prefix norms `prove_cycle_growth` spreads its slack by."""
MAX_PROOF_WORK = 1e11
"""Largest work of one rigorous growth proof (`prove_cycle_growth`): k·(N³/3 + 4 N·nnz) for a
cycle of k modes of dimension N with nnz nonzeros each (a Cholesky factorization and four
products per step; the 64-follower chain's 287-step cycle costs 5.4·10¹⁰). A count."""


def proof_work(matrices: Sequence[np.ndarray], k: int) -> float:
    """The work `prove_cycle_growth` spends on a cycle of ``k`` of these modes."""
    _ops, work = _operators(matrices)
    N = matrices[0].shape[0]
    return float(k) * (float(N) ** 3 / 3.0 + 2.0 * float(N) * work / len(matrices))


def prove_cycle_growth(matrices: Sequence[np.ndarray], sequence: Sequence[int], r: float) -> bool:
    """True only when ρ(Π) ≥ r^k is proven, rigorously, for the product Π = A_{s_k} ⋯ A_{s_1}
    of the *exact* modes (every matrix within `MODE_REL_ERROR` of these, entrywise).

    A periodic Lyapunov function of the second kind (docs/theory.md §6): Y_0, …, Y_k = Y_0 with
    A_{s_i}ᵀ Y_i A_{s_i} − r² Y_{i−1} ≻ 0 for every step and xᵀY_0x > 0 for some x. Along x_i =
    A_{s_i} x_{i−1} then x_iᵀY_ix_i > r² x_{i−1}ᵀY_{i−1}x_{i−1}, so V(Π^m x) > r^{2km} V(x) > 0
    and ‖Π^m‖ grows like r^{km}: ρ(Π) ≥ r^k. Every step is checked by the rigorous
    floating-point test `auvform.verify.float_positive_definite_arrays` on one mode, so the
    rounding of the long product never enters the proof (the product is used only to *choose*
    Y_0). Y_0 = X solves BᵀXB − X = I for B = Π/r^k; Y_{i−1} = (A_{s_i}ᵀY_iA_{s_i} − q_iI)/r²
    backwards from Y_k = X, each q_i a few times the rounding bound of its own step's test, as
    long as the sum of what they take away over the cycle leaves the first step half of its
    slack r²I. Returns False beyond `MAX_PROOF_WORK` or when any step fails.

    >>> A = np.array([[1.2, 5.0], [0.0, 0.5]])
    >>> prove_cycle_growth([A], [0], 1.1), prove_cycle_growth([A], [0], 1.3)
    (True, False)
    """
    from auvform._threads import single_blas

    k = len(sequence)
    if k == 0 or not (r > 0 and math.isfinite(r)):
        return False
    if proof_work(matrices, k) > scaled(MAX_PROOF_WORK):
        return False
    with single_blas():  # k small steps: BLAS threads would only wait on each other
        partials: list[float] = []
        got = _log_product(matrices, sequence, partials)
        if got is None:
            return False
        return _prove_from_product(
            _proof_operators(matrices, k), sequence, r, got[0], got[1], partials
        )


def _proof_operators(matrices: Sequence[np.ndarray], k: int) -> list[Any]:
    """The modes as the steps of a growth proof apply them (CSR when sparse and k > 1)."""
    return _operators(matrices)[0] if k > 1 else [np.asarray(A, float) for A in matrices]


def _prove_from_product(
    ops: Sequence[Any],
    sequence: Sequence[int],
    r: float,
    Pi: np.ndarray,
    logscale: float,
    partials: list[float],
) -> bool:
    """`prove_cycle_growth` once the product (Π/e^s, s, the prefix logarithms) is formed."""
    k = len(sequence)
    N = Pi.shape[0]
    log_r = math.log(r)
    # log(‖A_{s_i} ⋯ A_{s_1}‖_F / r^i) for i = 0 … k − 1
    log_pref = [0.0] + [p - (i + 1) * log_r for i, p in enumerate(partials[:-1])]
    B = Pi * math.exp(logscale - k * log_r)
    if not np.all(np.isfinite(B)):
        return False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            X = sla.solve_discrete_lyapunov(B.T, -np.eye(N))  # BᵀXB − X = I
        except (np.linalg.LinAlgError, ValueError):
            return False
    if not np.all(np.isfinite(X)):
        return False
    X = (X + X.T) / 2.0
    # a direction with xᵀXx > 0, its rounding bounded (Higham 2002 §3.5)
    v = np.linalg.eigh(X)[1][:, -1]
    val = float(v @ (X @ v))
    bound = 2.0 * (N + 2) * EPS * float(np.abs(v) @ (np.abs(X) @ np.abs(v)))
    if not val > bound:
        return False
    return _periodic_steps(ops, sequence, r, X, log_pref)


def _periodic_steps(
    ops: Sequence[Any], sequence: Sequence[int], r: float, X: np.ndarray, log_pref: list[float]
) -> bool:
    """The steps of `prove_cycle_growth`, from Y_k = X backwards, each proven rigorously.

    Each step's slack q_i is what its own proof needs: a few times the rounding bound of the
    test, estimated from |A|ᵀ|Y_i||A| (row sums by matrix–vector products). The first step's
    slack r²(I − Σ_{i≥2} q_i Π_{i−1}ᵀΠ_{i−1}/r^{2i}) pays for all of them; the running sum is
    tracked with the estimated prefix norms to stop early, and the first step's own proof
    decides."""
    from auvform.verify import _gam, float_positive_definite_arrays

    k, N = len(sequence), X.shape[0]
    log_r = math.log(r)
    r2 = r * r
    gam = _gam(2 * N + 8)
    ones = np.ones(N)
    spent = 0.0
    Y = X
    for i in range(k, 0, -1):  # step i: A_{s_i}ᵀ Y_i A_{s_i} − r² Y_{i−1} ≻ 0
        A = ops[sequence[i - 1]]
        if i == 1:
            prev = X
        else:
            absA = abs(A)
            rows = np.asarray(absA.T @ (np.abs(Y) @ (absA @ ones)))
            need = float(np.max(rows)) * (8.0 * gam + 4.0 * MODE_REL_ERROR)
            q = SLACK_FACTOR * need + 1e-300
            spent += q * math.exp(2.0 * (log_pref[i - 1] - i * log_r))
            if spent > 0.95:  # the first step's proof would fail: stop early
                return False
            AYA = np.asarray(A.T @ (A.T @ Y.T).T)
            prev = (AYA - q * np.eye(N)) / r2
            prev = (prev + prev.T) / 2.0
            if not np.all(np.isfinite(prev)):
                return False
        if not float_positive_definite_arrays(-r2, prev, -Y, A, MODE_REL_ERROR)[0]:
            return False
        Y = prev
    return True


FLOAT_PRODUCT = "the floating-point product (its rounding not bounded)"
"""How a growth was shown when the rigorous periodic proof failed (`growth_proof`)."""


def growth_proof(
    matrices: Sequence[np.ndarray], sequence: Sequence[int]
) -> tuple[float, str] | None:
    """A lower bound (> 1) on ρ(Π)^(1/k) for the product of ``sequence`` and how it was shown,
    or None.

    The product is formed with renormalization (its scale kept as a logarithm), its ρ estimated,
    and ρ(Π) ≥ r^k proven rigorously for the exact modes (`prove_cycle_growth`, "periodic") for
    r at 0.9, 0.5 and 0.1 of the estimate's logarithm. Where that proof fails (a long,
    strongly non-normal cycle: the slack each step can be given falls below the rounding bound)
    or is over `MAX_PROOF_WORK`, the second-kind Lyapunov test on the floating-point product
    itself with first-order margins (`_float_growth_above`, `FLOAT_PRODUCT`): the product's own
    rounding is then not bounded, and the witness says so.
    """
    k = len(sequence)
    if k == 0:
        return None
    from auvform._threads import single_blas

    with single_blas():
        partials: list[float] = []
        got = _log_product(matrices, sequence, partials)
        if got is None:
            return None
        Pi, logscale, log_rho = got
        if log_rho <= 0.0:
            return None
        rates = [math.exp(f * log_rho / k) for f in (0.9, 0.5, 0.1)]
        if proof_work(matrices, k) <= scaled(MAX_PROOF_WORK):
            ops = _proof_operators(matrices, k)  # once for every rate tried
            for r in rates:
                if r > 1.0 and _prove_from_product(ops, sequence, r, Pi, logscale, partials):
                    return r, "periodic"
        for f in (0.9, 0.5, 0.1):
            log_r = f * log_rho
            if log_r > 0 and _float_growth_above(Pi, math.exp(log_r - logscale)):
                return math.exp(log_r / k), FLOAT_PRODUCT
    return None


def proven_growth(matrices: Sequence[np.ndarray], sequence: Sequence[int]) -> float | None:
    """The rate of `growth_proof`, however it was shown."""
    got = growth_proof(matrices, sequence)
    return None if got is None else got[0]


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
        p = _period(seq)
        if p is None:
            continue
        cycle = tuple(seq[-p:])
        cost = p * per_factor + EIG_UNITS * float(N) ** 3
        if cost > budget:
            continue
        budget -= cost
        got = _log_product(list(mats), cycle)
        if got is None:
            continue
        growth = math.exp(got[2] / p)
        if growth > best:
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


def _run_lengths(lo: int, hi: int, count: int = 8) -> list[int]:
    """Up to ``count`` run lengths spread over [lo, hi] (all of them when few)."""
    if hi - lo + 1 <= count:
        return list(range(lo, hi + 1))
    return sorted({lo + round(k * (hi - lo) / (count - 1)) for k in range(count)})


DWELL_WINDOW = 72
"""Most extra samples k of the runs τ … τ + k tried exhaustively for two-run dwell cycles (also
k ≤ max(τ − 1, 8), and what the work budget affords)."""
DWELL_WINDOW3 = 12
"""Run lengths τ … τ + k per run of the three-run cycles."""
DWELL_PROOFS = 6
"""Most candidate cycles whose growth `proven_growth` is asked to prove."""

Runs = tuple[tuple[int, int, int], ...]  # (group, member, samples) in time order


def _powers(A: np.ndarray, lo: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    """A^t for t = lo … lo + count − 1, each divided by its largest entry, and the logs."""
    P = np.linalg.matrix_power(A, lo)
    out = np.empty((count, *A.shape))
    logs = np.zeros(count)
    acc = 0.0
    for k in range(count):
        if k:
            P = A @ P
        s = float(np.max(np.abs(P)))
        if s > 0 and math.isfinite(s):
            P = P / s
            acc += math.log(s)
        out[k], logs[k] = P, acc
    return out, logs


def _growth(prods: np.ndarray, logs: np.ndarray, lens: np.ndarray) -> np.ndarray:
    """ρ(Π)^(1/len) of normalized products (scale exp(log)), 0 where not finite."""
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(prods), axis=(1, 2))
        rho = np.zeros(prods.shape[0])
        if ok.any():
            rho[ok] = np.max(np.abs(np.linalg.eigvals(prods[ok])), axis=-1)
        g: np.ndarray = np.exp((np.log(rho) + logs) / lens)
    g[~np.isfinite(g)] = 0.0
    return g


def dwell_cycles(
    groups: Sequence[Sequence[np.ndarray]], tau: int, *, max_work: float, keep: int = 4
) -> list[tuple[float, Runs]]:
    """The best short dwell-respecting cycles by floating-point growth per step (estimates).

    Two-run cycles A^a B^b for every pair of members of two different groups and *every*
    a, b ∈ [τ, τ + k] (k ≤ `DWELL_WINDOW`, max(τ − 1, 8) and what ``max_work`` affords); three-run
    cycles over three groups (each adjacent pair different, cyclically) with runs in
    [τ, τ + `DWELL_WINDOW3`]. A growing product t1^a t2^b with a, b just above τ lies between
    any sparse grid of run lengths; here no such length is skipped. Every run is ≥ τ, and
    repeated cyclically the runs stay ≥ τ (the cycle alternates groups). Only candidates: a
    witness needs `proven_growth`. Work: N³ units per product and `EIG_UNITS` per eigenvalue
    problem, decided from sizes before the work.
    """
    members = [(gi, mi, A) for gi, g in enumerate(groups) for mi, A in enumerate(g)]
    if not members or len(groups) < 2:
        return []
    N = members[0][2].shape[0]
    unit = float(N) ** 3
    pairs = sum(len(g) * len(h) for i, g in enumerate(groups) for h in groups[i + 1 :])
    per = pairs * unit * (2.0 + EIG_UNITS)
    k = min(DWELL_WINDOW, max(tau - 1, 8), int(math.sqrt(max(max_work / 2, 0.0) / per)) - 1)
    found: list[tuple[float, Runs]] = []
    if k >= 0:
        cnt = k + 1
        pw = {(gi, mi): _powers(A, tau, cnt) for gi, mi, A in members}
        lens = (tau + np.arange(cnt))[:, None] + (tau + np.arange(cnt))[None, :]
        for (gi, mi, _), (gj, mj, _) in itertools.combinations(members, 2):
            if gi == gj:
                continue
            (Pa, la), (Pb, lb) = pw[(gi, mi)], pw[(gj, mj)]
            for a in range(cnt):  # B^b A^a for every b at once: memory cnt·N²
                g = _growth(Pb @ Pa[a], la[a] + lb, lens[a].astype(float))
                b = int(np.argmax(g))
                found.append((float(g[b]), ((gi, mi, tau + a), (gj, mj, tau + b))))
    if len(groups) >= 3:
        c3 = DWELL_WINDOW3 + 1
        idx = range(len(members))
        triples = [  # one rotation of each cycle: the smallest member first
            (x, y, z)
            for x, y, z in itertools.permutations(idx, 3)
            if x < y and x < z and len({members[i][0] for i in (x, y, z)}) == 3
        ]
        if triples and len(triples) * c3**3 * unit * (2.0 + EIG_UNITS) <= max_work / 2:
            pw3 = [_powers(A, tau, c3) for _, _, A in members]
            t3 = 3 * tau + np.arange(c3, dtype=float)
            for x, y, z in triples:
                (Px, lx), (Py, ly), (Pz, lz) = pw3[x], pw3[y], pw3[z]
                for a, b in itertools.product(range(c3), repeat=2):
                    g = _growth(Pz @ (Py[b] @ Px[a]), lx[a] + ly[b] + lz, t3 + a + b)
                    c = int(np.argmax(g))
                    runs = tuple(
                        (members[i][0], members[i][1], tau + t) for i, t in ((x, a), (y, b), (z, c))
                    )
                    found.append((float(g[c]), runs))
    found.sort(key=lambda t: -t[0])
    return found[:keep]


def _prove_runs(groups: Sequence[Sequence[np.ndarray]], runs: Runs) -> tuple[float, Runs] | None:
    """The proven growth per step of the cycle of ``runs`` (`proven_growth`), or None."""
    flat = [A for group in groups for A in group]
    offs = np.cumsum([0] + [len(gp) for gp in groups])
    expanded = [int(offs[gi] + mi) for gi, mi, t in runs for _ in range(t)]
    proven = proven_growth(flat, expanded)
    return None if proven is None else (proven, runs)


def run_witness(
    groups: Sequence[Sequence[np.ndarray]],
    min_run: int,
    *,
    width: int = 48,
    depth: int = 6,
    max_work: float = DEFAULT_PRODUCT_WORK,
) -> tuple[float, Runs] | None:
    """A proven destabilizing sequence made of runs: (group, member, samples) triples.

    Each run holds one member matrix of one group for ``samples`` ≥ ``min_run`` steps, so the
    sequence respects a dwell time of ``min_run`` on the groups (consecutive runs of the same
    group only make a longer run), even when repeated cyclically. With a dwell (``min_run`` >
    1) the short cycles of `dwell_cycles` (every run length τ … τ + k) come first, then a beam
    search over runs of τ … τ + 7 and a spread of longer runs up to 2τ − 1, which concatenates
    runs and cycles. Candidates above one are proven in order of growth (at most
    `DWELL_PROOFS`). Returns the proven growth per step and the runs in time order, or None.
    """
    blocks: list[np.ndarray] = []
    steps: list[int] = []
    meta: list[tuple[int, int, int]] = []
    candidates: list[tuple[float, Runs]] = []
    if min_run == 1:  # arbitrary switching: short runs, and a few long ones
        lengths = [1, 2, 3, 4, 5, 6, 8, 11, 16]
    else:  # runs of τ … 2τ − 1 samples make every dwell-respecting signal
        candidates = dwell_cycles(groups, min_run, max_work=max_work / 2)
        max_work /= 2
        near = range(min_run, min_run + min(8, min_run))
        lengths = sorted(set(near) | set(_run_lengths(min_run, 2 * min_run - 1, 10)))
    count = sum(len(g) for g in groups) * len(lengths)
    N = groups[0][0].shape[0]
    # the powers (≤ 2 log₂ t products each) and one eigenvalue round must fit the budget, and
    # one beam level must fit in memory (`beam_search`): decided from sizes, before any work
    power_work = count * 2.0 * math.log2(max(lengths) + 1) * float(N) ** 3
    if count * N * N <= 2e7 and power_work + count * EIG_UNITS * float(N) ** 3 <= max_work:
        for gi, group in enumerate(groups):
            for mi, A in enumerate(group):
                for t in lengths:
                    blocks.append(np.linalg.matrix_power(A, t))
                    steps.append(t)
                    meta.append((gi, mi, t))
        g, seq = beam_search(blocks, steps, width=width, depth=depth, max_work=max_work)
        if g > 1.0 and seq:
            candidates.append((g, tuple(meta[b] for b in seq)))
    tried: set[Runs] = set()
    for g, runs in sorted(candidates, key=lambda t: -t[0]):
        if not g > 1.0 or runs in tried or len(tried) >= DWELL_PROOFS:
            continue
        tried.add(runs)
        got = _prove_runs(groups, runs)
        if got is not None:
            return got
    return None


# --------------------------------------------------------------------------- dwell time


@dataclass(frozen=True, eq=False)
class DwellCertificate:
    """Multiple Lyapunov functions proving stability when groups switch no faster than ``tau``.

    One P_i per group (a topology; its members are the delay modes it may switch among freely).
    Verified conditions, each with a rounding margin:

    * ‖A‖_{P_i} ≤ gammas[i] < 1 for every member A of group i (V_i = xᵀP_i x decreases at
      every step spent in group i, whatever the member);
    * ‖Π‖_{P_i → P_j} ≤ switch < 1 for every i ≠ j and every product Π of τ members of group i,
      bounded by ‖L_jᵀ A^τ L_i⁻ᵀ‖₂ when group i has one member and by
      ‖L_jᵀ L_i⁻ᵀ‖₂ · gammas[i]^τ otherwise (P = L Lᵀ).

    Then along any signal whose runs last ≥ τ samples, V_j after a run of group i is at most
    switch² times V_i at the run's start (the steps beyond τ only shrink V_i), so the active
    V decreases geometrically from switch to switch: asymptotic stability (docs/theory.md §5).
    """

    tau: int
    Ps: tuple[np.ndarray, ...]
    gammas: tuple[float, ...]
    switch: float
    method: str


def verify_dwell_certificate(
    Ps: Sequence[np.ndarray],
    groups: Sequence[Sequence[np.ndarray]],
    tau: int,
    method: str = "given",
) -> DwellCertificate | None:
    """Check multiple Lyapunov functions for dwell ``tau`` independently of how they were found."""
    Ls = []
    conds = []
    gammas = []
    for P, group in zip(Ps, groups):
        c = verify_quadratic_certificate(P, group)
        if c is None or not c.gamma < 1.0:
            return None
        L = _pnorm_factor(c.P)
        if L is None:
            return None
        Ls.append(L)
        conds.append(c.condition)
        gammas.append(c.gamma)
    worst = 0.0
    for i, group in enumerate(groups):
        N = group[0].shape[0]
        power = np.linalg.matrix_power(group[0], tau) if len(group) == 1 else None
        for j in range(len(groups)):
            if i == j:
                continue
            if power is not None:
                X = Ls[j].T @ power
                G = sla.solve_triangular(Ls[i], X.T, lower=True, check_finite=False).T
                c_ij = float(np.linalg.norm(G, 2))
                c_ij += 64.0 * N * EPS * (conds[i] + conds[j]) * tau * max(1.0, c_ij)
            else:
                G = sla.solve_triangular(Ls[i], Ls[j], lower=True, check_finite=False).T
                mu = float(np.linalg.norm(G, 2))
                mu += 64.0 * N * EPS * (conds[i] + conds[j]) * max(1.0, mu)
                c_ij = mu * gammas[i] ** tau
            worst = max(worst, c_ij)
            if not worst < 1.0:
                return None
    return DwellCertificate(
        tau, tuple(Ls[i] @ Ls[i].T for i in range(len(Ls))), tuple(gammas), worst, method
    )


def _group_functions(groups: Sequence[Sequence[np.ndarray]], f: float) -> list[np.ndarray] | None:
    """One Lyapunov function per group: the discrete Lyapunov solution for a single member, a
    common quadratic function by SDP for several (None when a group has none)."""
    Ps = []
    for group in groups:
        if len(group) == 1:
            A = group[0]
            rho = float(np.max(np.abs(np.linalg.eigvals(A))))
            if not rho < 1.0:
                return None
            X = _dlyap(A, rho + f * (1.0 - rho))
            if X is None:
                return None
            Ps.append((X + X.T) / 2.0)
        else:
            cert, _ = sdp_certificate(list(group), [1.0 - 1e-7])
            if cert is None or not cert.gamma < 1.0:
                return None
            Ps.append(cert.P)
    return Ps


def _mlf_dwell(groups: Sequence[Sequence[np.ndarray]], max_dwell: int) -> DwellCertificate | None:
    """The smallest dwell that multiple Lyapunov functions from per-group solutions certify.

    For each of a few Lyapunov-equation radii, the dwell the norm bound μ γ^τ < 1 needs is the
    starting point; then the smallest τ whose conditions verify is found by bisection (each
    accepted τ is verified by `verify_dwell_certificate`, so bisection only affects how small
    the reported dwell is, never soundness).
    """
    best: DwellCertificate | None = None
    for f in (0.1, 0.3, 0.5, 0.7):
        Ps = _group_functions(groups, f)
        if Ps is None:
            continue
        # a dwell the plain bound certifies: μ_ij^(1/2) γ_i^τ < 1
        tau_hi = 1
        ok = True
        for i, group in enumerate(groups):
            ci = verify_quadratic_certificate(Ps[i], group)
            if ci is None or not ci.gamma < 1.0:
                ok = False
                break
            for j in range(len(groups)):
                if i != j:
                    mu = float(sla.eigh(Ps[j], Ps[i], eigvals_only=True)[-1]) * (1 + 1e-6)
                    if mu > 1.0:
                        need = 0.5 * math.log(mu) / -math.log(ci.gamma)
                        tau_hi = max(tau_hi, math.floor(need) + 2)
        if not ok or tau_hi > max_dwell:
            continue
        cert = verify_dwell_certificate(Ps, groups, tau_hi, "multiple Lyapunov functions")
        if cert is None:
            continue
        lo = 0
        while tau_hi - lo > 1:
            mid = (lo + tau_hi) // 2
            c = verify_dwell_certificate(Ps, groups, mid, "multiple Lyapunov functions")
            if c is not None:
                tau_hi, cert = mid, c
            else:
                lo = mid
        if best is None or cert.tau < best.tau:
            best = cert
    return best


def _gc_dwell(groups: Sequence[Sequence[np.ndarray]], tau: int) -> DwellCertificate | None:
    """Geromel–Colaneri multiple Lyapunov functions for dwell ``tau`` by one SDP (one-member
    groups): P_i ⪰ I, A_iᵀP_iA_i ⪯ (1 − ε)P_i, (A_i^τ)ᵀP_jA_i^τ ⪯ (1 − ε)P_i; then verified."""
    import cvxpy as cp

    if any(len(g) != 1 for g in groups):
        return None
    mats = [g[0] for g in groups]
    N = mats[0].shape[0]
    m = len(mats)
    if sdp_cost(N, m * (m + 1)) > scaled(MAX_SDP_COST):
        return None
    powers = [np.linalg.matrix_power(A, tau) for A in mats]
    Pv = [cp.Variable((N, N), symmetric=True) for _ in range(m)]
    t = cp.Variable()
    eps = 1e-7
    cons = []
    for i in range(m):
        cons += [Pv[i] >> np.eye(N), Pv[i] << t * np.eye(N)]
        cons.append((1 - eps) * Pv[i] - mats[i].T @ Pv[i] @ mats[i] >> 0)
        for j in range(m):
            if i != j:
                cons.append((1 - eps) * Pv[i] - powers[i].T @ Pv[j] @ powers[i] >> 0)
    prob = cp.Problem(cp.Minimize(t), cons)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver=cp.CLARABEL, max_threads=1)  # type: ignore[no-untyped-call]
    except (cp.error.SolverError, ArithmeticError, ValueError):
        return None
    if any(P.value is None for P in Pv):
        return None
    return verify_dwell_certificate(
        [np.asarray(P.value) for P in Pv], groups, tau, "mode-dependent Lyapunov functions (SDP)"
    )


def _lifted_dwell(groups: Sequence[Sequence[np.ndarray]], tau: int) -> bool:
    """Lifted test: every dwell-respecting signal is a concatenation of runs A_i^t with
    τ ≤ t ≤ 2τ − 1, so a verified common quadratic function for those blocks (one-member groups,
    at most 400 blocks) proves dwell ``tau``. A product search counts only when complete."""
    if any(len(g) != 1 for g in groups):
        return False
    blocks = []
    for g in groups:
        Ak = np.linalg.matrix_power(g[0], tau)
        for _ in range(tau, 2 * tau):
            blocks.append(Ak)
            Ak = g[0] @ Ak
    if len(blocks) > 400:
        return False
    s = search_products(blocks, max_depth=4, max_width=2048)
    if s.complete and s.upper < 1.0:
        return True
    if sdp_cost(blocks[0].shape[0], len(blocks)) > scaled(MAX_SDP_COST):
        return False
    cert, _ = sdp_certificate(blocks, [0.999, 1 - 1e-6])
    return bool(cert is not None and cert.gamma < 1.0)


@dataclass(frozen=True, eq=False)
class DwellResult:
    """Stability when the groups switch no faster than every ``requested`` samples."""

    requested: int | None
    certified: bool | None  # None when no dwell was requested or it is undecided
    smallest_certified: int | None
    method: str
    certificate: DwellCertificate | None = None
    witness: tuple[tuple[int, int, int], ...] | None = None  # runs (group, member, samples)
    witness_growth: float | None = None  # proven growth per step of the witness

    @property
    def rejected(self) -> bool:
        return self.witness is not None


def dwell_time_bound(
    groups: Sequence[Sequence[np.ndarray]],
    requested: int | None,
    max_dwell: int = 10_000,
    sdp_solves: int = 6,
) -> DwellResult:
    """Certify (or refute) a requested dwell time; report the smallest dwell certified.

    Certificates, cheapest first: multiple Lyapunov functions from per-group solutions
    (`_mlf_dwell`), the Geromel–Colaneri SDP at the requested dwell, the lifted block test.
    When none proves the requested dwell, a dwell-respecting witness is searched (`run_witness`)
    and returned only with a proven growth above one. Budgets are counts (SDP solves), never
    time. ``groups`` are lists of mode matrices per topology (delay modes switch freely inside).
    """
    mlf = _mlf_dwell(groups, max_dwell)
    smallest = mlf.tau if mlf is not None else None
    method = "multiple Lyapunov functions"
    best_cert = mlf
    # a few SDP solves to bring the smallest certified dwell down (bisection below the MLF one)
    if smallest is not None and smallest > 1 and all(len(g) == 1 for g in groups):
        lo, hi, solves = 1, smallest, 0
        while hi - lo > 1 and solves < sdp_solves:
            mid = (lo + hi) // 2
            c = _gc_dwell(groups, mid)
            solves += 1
            progress.tick("dwell-time SDP bisection", solves, sdp_solves)
            if c is not None:
                hi, best_cert, method = mid, c, c.method
            else:
                lo = mid
        smallest = hi
    if requested is None:
        return DwellResult(None, None, smallest, method, best_cert)
    if best_cert is not None and requested >= best_cert.tau:
        cert = verify_dwell_certificate(best_cert.Ps, groups, requested, best_cert.method)
        if cert is not None:
            return DwellResult(requested, True, smallest, cert.method, cert)
    cert = _gc_dwell(groups, requested)
    if cert is not None:
        return DwellResult(
            requested, True, min(requested, smallest or requested), cert.method, cert
        )
    if _lifted_dwell(groups, requested):
        return DwellResult(
            requested,
            True,
            min(requested, smallest or requested),
            "lifted blocks A_i^t, τ ≤ t < 2τ",
        )
    w = run_witness(groups, requested)
    if w is not None:
        return DwellResult(requested, False, smallest, method, witness=w[1], witness_growth=w[0])
    return DwellResult(requested, None, smallest, method)


# --------------------------------------------------------------------------- analysis


@dataclass(frozen=True)
class Witness:
    """A destabilizing periodic switching sequence, in time order, with its growth proven."""

    sequence: tuple[Hashable, ...]
    indices: tuple[int, ...]
    growth: float  # ρ(Π)^(1/k), floating point
    proven_growth: float  # a lower bound on ρ(Π)^(1/k) > 1 proven by `proven_growth`
    replayed_growth: float  # measured over a long repetition on the replay matrices
    found_by: str = "product search"  # or "greedy cycle", "runs (beam search)"


@dataclass(frozen=True, eq=False)
class SwitchingAnalysis:
    """Bounds on the joint spectral radius of a mode set, with witness or certificate."""

    labels: tuple[Hashable, ...]
    rho: tuple[float, ...]
    lower: float
    upper: float
    verdict: str  # "stable", "unstable", "unknown"
    witness: Witness | None
    certificate: QuadraticCertificate | None
    upper_method: str
    search: ProductSearch
    solves: int
    seconds: float
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def gamma(self) -> float | None:
        return None if self.certificate is None else self.certificate.gamma


def _witness(
    mats: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    seq: Sequence[int],
    growth: float,
    replay: Sequence[np.ndarray] | None,
    found_by: str = "product search",
) -> Witness | None:
    from auvform._threads import single_blas

    got = growth_proof(mats, seq)
    if got is None:
        return None
    proven, how = got
    with single_blas():  # a replay is thousands of matrix–vector products
        replayed = replay_growth(replay or mats, seq)
    return Witness(
        sequence=tuple(labels[i] for i in seq),
        indices=tuple(int(i) for i in seq),
        growth=growth,
        proven_growth=proven,
        replayed_growth=replayed,
        found_by=found_by if how == "periodic" else f"{found_by}; growth shown on {how}",
    )


CHEAP = "common quadratic Lyapunov function"


def cheap_certificate(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    hints: Sequence[tuple[np.ndarray, np.ndarray | None]] = (),
    tol: float = 1e-9,
) -> QuadraticCertificate | None:
    """The cheapest sufficient common quadratic function, tried before any SDP on the whole state.

    In order, each verified on *every* mode by `verify_quadratic_certificate` and kept only when
    its γ is below 1 − ``tol``: the discrete Lyapunov equation of the slowest mode (largest ρ;
    a few milliseconds), the given ``hints`` ((P, scale) pairs, scale None or the powers of
    two of `verify_quadratic_certificate`: candidate forms, e.g. the functions of similar
    fleets kept by `auvform.certcache`: a form that verifies is a proof whatever its origin),
    then the block-triangular assembly of `auvform.blockcert` when the modes' union pattern is
    block triangular (SDPs on the diagonal blocks only: for the paper's Example 3 a 12- and a
    6-dimensional block instead of the 24-dimensional lift). None when none verifies; the
    caller then asks the SDP on the whole state. No candidate is trusted, so the order can
    change only how tight the verified bound is, never what is certified (docs/theory.md §3).
    """
    if len(mats) < 2:
        return None
    N = mats[0].shape[0]
    worst = int(np.argmax(rhos))
    rho = float(rhos[worst])
    if rho < 1.0:
        for f in (0.5, 0.2):
            X = _dlyap(mats[worst], rho + f * (1.0 - rho))
            if X is None:
                continue
            cert = verify_quadratic_certificate(
                X, mats, method=f"{CHEAP} (Lyapunov equation of the slowest mode)"
            )
            if cert is not None and cert.gamma < 1.0 - tol:
                return cert
    for P, scale in hints:
        P = np.asarray(P, dtype=float)
        if P.shape != (N, N) or not np.all(np.isfinite(P)):
            continue
        if scale is not None and np.shape(scale) != (N,):
            continue
        cert = verify_quadratic_certificate(
            P, mats, method=f"{CHEAP} (a similar fleet's)", scale=scale
        )
        if cert is not None and cert.gamma < 1.0 - tol:
            return cert
    from auvform.blockcert import block_certificate

    cert = block_certificate(mats)
    if cert is not None and cert.gamma < 1.0 - tol:
        return cert
    return None


def _quadratic_upper(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    lower: float,
    quick: bool,
) -> tuple[QuadraticCertificate | None, int]:
    """A verified common quadratic Lyapunov function: the Lyapunov equation for one mode, SDPs
    for several (targets between the product lower bound and 1; one permissive one if quick);
    `analyze_switching` has tried `cheap_certificate` before."""
    if len(mats) == 1:
        single = lyapunov_certificate(mats[0], rhos[0])
        if single is not None:
            return single, 0
    gap = max(1.0 - lower, 1e-6)
    if lower >= 1:
        targets = [1.0]
    elif quick:
        targets = [lower + 0.98 * gap]
    else:
        targets = [lower + 0.5 * gap, lower + 0.9 * gap, 1 - 1e-7]
    return sdp_certificate(mats, targets)


def _margin_upper(
    mats: Sequence[np.ndarray], best: QuadraticCertificate | None, solves: int
) -> tuple[QuadraticCertificate | None, int]:
    """The margin SDP (`auvform.quadsdp.margin_certificate`), re-centred once on its function
    when that verified within `RECENTRE_BELOW` of one but not below it; its function if it
    verified below one, else ``best`` unchanged, and the solves spent."""
    from auvform.quadsdp import SdpWork, margin_certificate

    work = SdpWork()
    cert = margin_certificate(mats, work=work)
    if cert is not None and 1.0 <= cert.gamma < RECENTRE_BELOW and cert.scale is None:
        again = margin_certificate(mats, work=work, start=cert.P)
        if again is not None and again.gamma < cert.gamma:
            cert = again
    if cert is not None and cert.gamma < 1.0:  # only a certificate: a failed margin function
        best = cert  # would change the norm later witness searches run in
    return best, solves + work.solves


def _quadratic_bound(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    lower: float,
    bound: tuple[float, str],
    use_sdp: bool,
    quick: bool,
    notes: list[str],
    symmetries: Sequence[np.ndarray] = (),
) -> tuple[QuadraticCertificate | None, float, str, int]:
    """A verified common quadratic function and the upper bound it gives, with the SDP solves
    spent: the whole SDP when its cost (`sdp_cost`) is within `MAX_SDP_COST`, else the
    block-triangular assembly (`auvform.blockcert`), else the structured margin rounds
    (`_lmi_upper`, within `MAX_LMI_WORK`; a proven rate above one still bounds the growth),
    else nothing (said in ``notes``). ``symmetries`` (`auvform.symmetry`) come first there."""
    upper, upper_method = bound
    if not use_sdp:
        return None, upper, upper_method, 0
    N = mats[0].shape[0]
    cost = sdp_cost(N, len(mats))
    if cost <= MAX_SDP_COST:
        cert, solves = _quadratic_upper(mats, rhos, lower, quick)
        if not (cert is not None and cert.gamma < 1.0) and len(mats) > 1 and lower < 1.0:
            cert, solves = _margin_upper(mats, cert, solves)
        if cert is not None and cert.gamma < upper:
            return cert, cert.gamma, CHEAP, solves
        return cert, upper, upper_method, solves
    spent = [0]
    if symmetries and len(mats) > 1 and lower < 1.0:  # a symmetric fleet: block by block
        from auvform.symmetry import symmetric_quadratic

        got = symmetric_quadratic(mats, symmetries, MAX_LMI_WORK)
        if got is not None and got[0] is not None:
            g, how = got[0], "common quadratic Lyapunov function (symmetry blocks)"
            return (
                QuadraticCertificate(g.P[0], g.gamma, g.gammas, g.margin, how),
                g.gamma,
                how,
                got[1],
            )
    if (
        len(mats) > 1
    ):  # the whole SDP is out of reach; a block-triangular family's blocks may not be
        from auvform.blockcert import block_certificate

        cert = block_certificate(mats, solves=spent)
        if cert is not None and cert.gamma < upper:
            return cert, cert.gamma, cert.method, spent[0]
    lmi_cost = _lmi_round_work(N, len(mats))
    fits = lmi_cost <= scaled(MAX_LMI_WORK) and skipnotes.lmi_memory(N) <= skipnotes.LMI_MEMORY
    if fits and len(mats) > 1 and lower < 1.0:
        cert, solves, norm_bound = _lmi_upper(mats, spent[0])
        if cert is not None and cert.gamma < upper:
            return cert, cert.gamma, "common quadratic Lyapunov function", solves
        if norm_bound < upper:  # no Lyapunov function, but a quadratic norm bounds the growth
            return None, norm_bound, "a common quadratic norm, its rate above one", solves
        return None, upper, upper_method, solves
    if len(mats) > 1 and lower < 1.0:  # the knob that runs it, or why none does
        notes.append(skipnotes.lmi_skip_note(N, len(mats), lmi_cost, MAX_LMI_WORK))
    return None, upper, upper_method, spent[0]


def _lmi_round_work(N: int, modes: int) -> float:
    """Worst-case work of one round of `auvform.lmi.solve.solve_graph` on a common function."""
    return iteration_work(1, N, modes) * MAX_ITERATIONS


def _lmi_upper(
    mats: Sequence[np.ndarray], solves: int
) -> tuple[QuadraticCertificate | None, int, float]:
    """A common quadratic function by the structured margin rounds (`auvform.lmi`), each
    candidate verified by `auvform.lmi.graphcert.verify_graph_certificate` on the one-node
    graph (the proof of `verify_quadratic_certificate`, tried at rates closer to the computed
    one); stops at the first one proven below one. Returns its certificate (only one below one:
    a failed function would change the norm later witness searches run in), the solves spent
    (rounds) and the smallest rate proven for any candidate (inf if none; above one it still
    bounds the joint spectral radius)."""
    graph = LyapunovGraph.common(mats)
    found: list[QuadraticCertificate] = []
    bound = [math.inf]

    def check(Ps: tuple[np.ndarray, ...]) -> float:
        g = verify_graph_certificate(Ps, graph.edges)
        if g is None or not g.proven:
            return math.inf
        bound[0] = min(bound[0], g.gamma)
        if g.gamma < 1.0 and (not found or g.gamma < found[0].gamma):
            method = "lmi (structured interior point)"
            found[:] = [QuadraticCertificate(g.P[0], g.gamma, g.gammas, g.margin, method)]
        return g.gamma

    progress.tick_item("structured LMI solves", 1.0, [1.0])
    run = solve_graph(graph, check=check, stop_below=1.0, max_work=scaled(MAX_LMI_WORK))
    return (found[0] if found else None), solves + len(run.rounds), bound[0]


def _late_witness(
    mats: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    cert: QuadraticCertificate | None,
    lower: float,
    tol: float,
    max_work: float,
    replay_matrices: Sequence[np.ndarray] | None,
    notes: list[str],
) -> tuple[Witness | None, float]:
    """Witnesses branch and bound cannot reach: a greedy trajectory's resonant cycle
    (hundreds of steps, `greedy_cycle`), then products made of runs (`run_witness`). Returns
    the proven witness or None, and the lower bound raised by what was found."""
    from auvform._threads import single_blas

    usable = cert is not None and cert.scale is None  # a well-scaled P-norm only
    factor = _pnorm_factor(cert.P) if usable and cert is not None else None
    with single_blas():  # matrix–vector steps: BLAS threads would only wait on each other
        g, cycle = greedy_cycle(mats, max_work=GREEDY_FACTOR * max_work, norm_factor=factor)
    if g > lower:
        lower = g
        notes.append(
            f"a greedy trajectory settled into a cycle of {len(cycle)} steps growing "
            f"×{g:.6f} per step (a lower bound)"
        )
    if g > 1 + tol:
        witness = _witness(mats, labels, cycle, g, replay_matrices, "greedy cycle")
        if witness is not None:
            return witness, lower
    rw = run_witness([[A] for A in mats], 1, max_work=max_work)
    if rw is not None and rw[0] > 1 + tol:
        seq = tuple(i for (i, _m, t) in rw[1] for _ in range(t))
        witness = _witness(mats, labels, seq, rw[0], replay_matrices, "runs (beam search)")
        if witness is not None:
            return witness, max(lower, witness.proven_growth)
    return None, lower


def _deep_bounds(
    mats: Sequence[np.ndarray],
    rhos: Sequence[float],
    cert: QuadraticCertificate | None,
    lower: float,
    upper: float,
    upper_method: str,
    max_depth: int,
    max_work: float,
    tol: float,
) -> tuple[ProductSearch, float, float, str]:
    """Branch and bound to full depth, in the certificate's P-norm when there is one: a higher
    lower bound, and an upper bound only from a complete search (rounding margin added)."""
    norm_mats = None
    if cert is not None and cert.scale is None:  # a scaled P's own factor would be inaccurate
        L = _pnorm_factor(cert.P)
        if L is not None:
            norm_mats = [_transform(L, A) for A in mats]
    deep = search_products(
        mats,
        max_depth=max_depth,
        max_work=max_work,
        norm_matrices=norm_mats,
        theta=1 - PRODUCT_SLACK * 10 if norm_mats is not None else None,
        rhos=rhos,
    )
    lower = max(lower, deep.lower)
    margin = (0.0 if cert is None else cert.margin * deep.depth) + PRODUCT_SLACK
    if deep.complete and deep.upper + margin < upper:
        upper = deep.upper + margin
        upper_method = (
            f"products of length ≤ {deep.depth} in the "
            + ("Lyapunov P-norm" if norm_mats is not None else "spectral norm")
            + " (Gripenberg branch and bound)"
        )
    return deep, lower, upper, upper_method


def analyze_switching(
    matrices: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    *,
    tol: float = 1e-9,
    max_depth: int = 8,
    max_work: float = DEFAULT_PRODUCT_WORK,
    replay_matrices: Sequence[np.ndarray] | None = None,
    use_sdp: bool = True,
    quick: bool = False,
    rhos: Sequence[float] | None = None,
    hints: Sequence[tuple[np.ndarray, np.ndarray | None]] = (),
    symmetries: Sequence[np.ndarray] = (),
) -> SwitchingAnalysis:
    """Decide stability under arbitrary switching among ``matrices`` where the mathematics allows.

    ``stable`` needs a verified upper bound below 1 − tol; ``unstable`` a product whose growth
    above one is *proven* (`proven_growth`), replayed on ``replay_matrices`` (default: the same
    matrices). ``quick`` asks the SDP one permissive question (is there any γ < 1?) instead of
    also tightening γ. ``rhos``, the modes' spectral radii when the caller has them (from
    smaller matrices with the same nonzero spectrum), spare their eigenvalues. ``hints`` are
    candidate quadratic forms tried (and verified) before any SDP (`cheap_certificate`).
    ``symmetries``, state permutations commuting with every mode, split the structured solve
    into blocks (`auvform.symmetry`; re-checked there, the result verified whole). All
    budgets are work counts: the answer is the same on any machine. ``max_work`` is the
    product budget at effort 1: it is multiplied by the current `auvform.effort` factor, like
    every other budget here.
    """
    import time

    t0 = time.monotonic()  # reported, never used in a decision
    base_work = max_work
    max_work = scaled(max_work)
    mats = [np.asarray(A, dtype=float) for A in matrices]
    rhos = (
        tuple(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in mats)
        if rhos is None
        else tuple(float(r) for r in rhos)
    )
    notes: list[str] = []
    solves = 0
    # 0. the cheapest sufficient certificate, before any product: when one verifies, no witness
    # can exist and the modes' own ρ is the lower bound (the search statistics say so)
    lower0 = max(rhos)
    if (
        use_sdp
        and len(mats) > 1
        and lower0 < 1.0 - tol
        and sdp_cost(mats[0].shape[0], len(mats)) <= MAX_SDP_COST
    ):
        cheap = cheap_certificate(mats, rhos, hints, tol)
        if cheap is not None:
            worst = int(np.argmax(rhos))
            return SwitchingAnalysis(
                labels=tuple(labels),
                rho=rhos,
                lower=lower0,
                upper=cheap.gamma,
                verdict="stable",
                witness=None,
                certificate=cheap,
                upper_method=cheap.method,
                search=ProductSearch(lower0, (worst,), math.inf, 1, len(mats), True, "certificate"),
                solves=0,
                seconds=time.monotonic() - t0,
                notes=(),
            )
    # 1. a quick exhaustive look at short products: lower bound, maybe a witness
    quick_depth = max(1, min(max_depth, int(math.log(4096) / math.log(max(2, len(mats))))))
    search = search_products(mats, max_depth=quick_depth, max_work=max_work * 0.2, rhos=rhos)
    cert: QuadraticCertificate | None = None
    upper, upper_method = search.upper, "products in the spectral norm"
    lower = search.lower
    # 2. a common quadratic Lyapunov function
    cert, upper, upper_method, solves = _quadratic_bound(
        mats,
        rhos,
        lower,
        (upper, upper_method),
        use_sdp and lower <= 1 + tol,
        quick,
        notes,
        symmetries,
    )
    # 3. without any quadratic function (the whole SDP unaffordable), the greedy cycle first:
    # it costs matrix–vector products, where the deep search below costs N³ per product
    witness = None
    early = cert is None and sdp_cost(mats[0].shape[0], len(mats)) > MAX_SDP_COST
    if early and not upper < 1 - tol and not lower > 1 + tol and len(mats) > 1:
        witness, lower = _late_witness(
            mats, labels, cert, lower, tol, max_work, replay_matrices, notes
        )
    # 4. stronger bound / deeper witness search, in the certificate's norm if there is one
    if witness is None and not upper < 1 - tol and not lower > 1 + tol:
        deep, lower, upper, upper_method = _deep_bounds(
            mats, rhos, cert, lower, upper, upper_method, max_depth, max_work, tol
        )
        if deep.lower >= lower:
            search = deep if deep.depth >= search.depth or deep.lower > search.lower else search
        note = skipnotes.search_note(deep, base_work)
        if note is not None:
            notes.append(note)
    if witness is None and lower > 1 + tol:
        witness = _witness(mats, labels, search.best_sequence, lower, replay_matrices)
        if witness is None:
            notes.append(
                f"a product grows ×{lower:.6f} per step in floating point, but its growth could "
                "not be proven (numerically fragile)"
            )
    # 5. undecided: greedy cycles, then products made of runs (beyond branch and bound's reach)
    if witness is None and not early and not upper < 1 - tol and len(mats) > 1:
        witness, lower = _late_witness(
            mats, labels, cert, lower, tol, max_work, replay_matrices, notes
        )
    if upper < 1 - tol:
        verdict = "stable"
    elif witness is not None and witness.proven_growth > 1 + tol:
        verdict = "unstable"
    else:
        verdict = "unknown"
        witness = None
    return SwitchingAnalysis(
        labels=tuple(labels),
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
