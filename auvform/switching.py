"""Switched linear systems x(k+1) = A_σ(k) x(k): witnesses and verified Lyapunov certificates.

Modes are closed-loop matrices: P of (10) per topology, the lifted Φ_d of controller (17) per
delay, or one per (topology, delay) pair. Stability under *arbitrary* switching is equivalent to
a joint spectral radius (JSR) below one (design notes §5). auvform brackets the JSR:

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

import math
import time
import warnings
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

__all__ = [
    "DwellResult",
    "QuadraticCertificate",
    "SwitchingAnalysis",
    "Witness",
    "analyze_switching",
    "dwell_time_bound",
    "lyapunov_certificate",
    "product",
    "replay_growth",
    "sdp_certificate",
    "verify_quadratic_certificate",
]

EPS = np.finfo(float).eps
MAX_SDP_DIMENSION = 80  # larger P make the interior-point solve take minutes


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

    @property
    def condition(self) -> float:
        w = np.linalg.eigvalsh(self.P)
        return float(w[-1] / w[0])


def _pnorm_factor(P: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factor of the symmetrized P, or None if P is not positive definite."""
    if not np.all(np.isfinite(P)):
        return None
    S = (P + P.T) / 2.0
    try:
        return np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        return None


def _transform(L: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Lᵀ A L⁻ᵀ: the mode in coordinates where the P-norm is the Euclidean norm."""
    X = L.T @ A
    # G Lᵀ = X  ⇔  L Gᵀ = Xᵀ
    return sla.solve_triangular(L, X.T, lower=True).T


def verify_quadratic_certificate(
    P: np.ndarray, matrices: Sequence[np.ndarray], method: str = "given"
) -> QuadraticCertificate | None:
    """Check a candidate P independently of how it was found.

    Returns None if P is not positive definite. The margin accounts for rounding in the
    Cholesky factorization, the triangular solves and the singular values: it grows with the
    dimension and the condition number of P (a first-order backward-error bound, padded ×64).
    """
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
    margin = 64.0 * N * EPS * cond * max(1.0, gmax) + 1e-12
    return QuadraticCertificate(
        P=S, gamma=gmax + margin, gammas=tuple(gammas), margin=margin, method=method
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
    """A starting quadratic form: the average of normalized per-mode Lyapunov solutions.

    The SDP is solved in the coordinates where this form is the identity, which keeps
    Clarabel's iterates well conditioned for nearly marginal modes.
    """
    N = matrices[0].shape[0]
    acc = np.zeros((N, N))
    for A in matrices:
        rho = float(np.max(np.abs(np.linalg.eigvals(A))))
        r = max(rho, 1e-3) * 1.001 + 1e-6 if rho < 1 else rho * 1.01
        X = _dlyap(A, r)
        if X is None:
            continue
        X = (X + X.T) / 2
        if np.linalg.eigvalsh(X)[0] > 0:
            acc += X / np.trace(X)
    if not np.any(acc):
        return np.eye(N)
    return acc / len(matrices)


def sdp_certificate(
    matrices: Sequence[np.ndarray],
    targets: Sequence[float],
    deadline: float | None = None,
) -> tuple[QuadraticCertificate | None, int]:
    """Search a common quadratic Lyapunov function by SDP, for each target γ in turn.

    For target γ: minimize t subject to I ⪯ P̃ ⪯ t I and γ² P̃ − Ãᵢᵀ P̃ Ãᵢ ⪰ 0, in preconditioned
    coordinates Ãᵢ = Lᵀ Aᵢ L⁻ᵀ. Each candidate is mapped back and verified with
    `verify_quadratic_certificate`; the best verified one is returned with the number of solves.
    """
    import cvxpy as cp  # imported here: it costs about a second and most runs never need it

    P0 = _precondition(matrices)
    L0 = _pnorm_factor(P0)
    if L0 is None:  # pragma: no cover - the average of PD matrices is PD
        L0 = np.eye(matrices[0].shape[0])
    tm = [_transform(L0, A) for A in matrices]
    N = tm[0].shape[0]
    best: QuadraticCertificate | None = None
    solves = 0
    for g in targets:
        if deadline is not None and time.monotonic() > deadline:
            break
        Pt = cp.Variable((N, N), symmetric=True)
        t = cp.Variable()
        cons = [Pt >> np.eye(N), Pt << t * np.eye(N)]
        cons += [g * g * Pt - A.T @ Pt @ A >> 0 for A in tm]
        prob = cp.Problem(cp.Minimize(t), cons)
        solves += 1
        try:
            with warnings.catch_warnings():
                # "solution may be inaccurate": irrelevant, the candidate is verified below
                warnings.simplefilter("ignore")
                prob.solve(solver=cp.CLARABEL)
        except (cp.error.SolverError, ArithmeticError, ValueError):
            continue
        if Pt.value is None:
            continue
        # x̃ = L0ᵀ x, so xᵀ P x = x̃ᵀ P̃ x̃ with P = L0 P̃ L0ᵀ
        P = L0 @ Pt.value @ L0.T
        cert = verify_quadratic_certificate(P, matrices, method="sdp")
        if cert is None:
            continue
        if best is None or cert.gamma < best.gamma:
            best = cert
        if cert.gamma < 1.0:
            break
    return best, solves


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
    x = rng.standard_normal(matrices[0].shape[0])
    x /= np.linalg.norm(x)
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
    return own == best


def _batched_rho(prods: np.ndarray) -> np.ndarray:
    if prods.shape[0] == 0:
        return np.zeros(0)
    return np.max(np.abs(np.linalg.eigvals(prods)), axis=-1)


def _batched_norm(prods: np.ndarray) -> np.ndarray:
    if prods.shape[0] == 0:
        return np.zeros(0)
    return np.linalg.norm(prods, ord=2, axis=(1, 2))


@dataclass(frozen=True)
class ProductSearch:
    """Result of the product search: a lower bound, and an upper bound if the search was complete."""

    lower: float
    best_sequence: tuple[int, ...]
    upper: float
    depth: int
    products: int
    complete: bool
    stopped_by: str  # "depth", "time", "width", "pruned"


def search_products(
    matrices: Sequence[np.ndarray],
    max_depth: int = 8,
    time_budget: float = 5.0,
    norm_matrices: Sequence[np.ndarray] | None = None,
    theta: float | None = None,
    max_width: int = 4096,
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
    """
    m = len(matrices)
    mats = np.asarray(matrices, dtype=float)
    nmats = mats if norm_matrices is None else np.asarray(norm_matrices, dtype=float)
    deadline = time.monotonic() + time_budget
    seqs = np.arange(m, dtype=np.int64)[:, None]
    prods = mats.copy()
    nprods = nmats.copy()
    lower, best_seq = -1.0, (0,)
    upper = math.inf
    complete = True
    count = 0
    stopped = "depth"
    depth = 0
    for k in range(1, max_depth + 1):
        depth = k
        count += prods.shape[0]
        canon = np.nonzero(_canonical(seqs, m))[0]
        rho = np.zeros(prods.shape[0])
        # in slices, so that a level of large matrices cannot overrun the time budget
        step = max(1, int(2e6 // max(1, prods.shape[1] ** 3)))
        out_of_time = False
        for c0 in range(0, canon.size, step):
            sl = canon[c0 : c0 + step]
            rho[sl] = _batched_rho(prods[sl])
            if time.monotonic() > deadline and c0 + step < canon.size:
                out_of_time = True
                break
        grow = rho ** (1.0 / k)
        i = int(np.argmax(grow))
        if grow[i] > lower:
            lower, best_seq = float(grow[i]), tuple(int(s) for s in seqs[i])
        if out_of_time:
            complete, stopped = False, "time"
            break
        nrm = _batched_norm(nprods) ** (1.0 / k)
        th = lower if theta is None else max(theta, lower)
        if complete:
            upper = min(upper, max(th, float(nrm.max()) if nrm.size else th))
        keep = nrm > th
        if not keep.any():
            stopped = "pruned"
            upper = min(upper, th)
            break
        if k == max_depth:
            break
        if time.monotonic() > deadline:
            stopped = "time"
            break
        seqs, prods, nprods, grow = seqs[keep], prods[keep], nprods[keep], grow[keep]
        if seqs.shape[0] * m > max_width:
            complete = False
            # keep the most promising: largest growth (ρ of rotations is shared; use norms too)
            score = np.maximum(grow, nrm[keep] * 0.999)
            top = np.argsort(-score)[: max(1, max_width // m)]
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
    )


# --------------------------------------------------------------------------- dwell time


@dataclass(frozen=True)
class DwellResult:
    """Stability under switching no faster than every ``dwell`` samples."""

    requested: int | None
    certified: bool | None  # None when no dwell was requested
    smallest_certified: int | None
    method: str
    lower: float | None = None  # JSR lower bound of the block set for the requested dwell
    witness: tuple[tuple[int, int], ...] | None = None  # (mode, samples) runs


def _mlf_dwell(matrices: Sequence[np.ndarray], rhos: Sequence[float]) -> int | None:
    """Dwell time from multiple Lyapunov functions: V_i = xᵀX_i x per mode (verified).

    In mode i, V_i shrinks by γ_i² per step; at a switch i → j, V_j ≤ μ_ji V_i with
    μ_ji = λ_max(X_i⁻¹ X_j). A dwell τ with max μ_ji γ_i^(2τ) < 1 makes V decrease at every
    switch, hence asymptotic stability for every switching signal with dwell ≥ τ.
    """
    if any(not r < 1 for r in rhos):
        return None
    best: int | None = None
    for f in (0.1, 0.3, 0.5, 0.7):
        Xs, gs = [], []
        for A, rho in zip(matrices, rhos):
            r = rho + f * (1.0 - rho)
            X = _dlyap(A, r)
            if X is None:
                break
            cert = verify_quadratic_certificate(X, [A], method="lyapunov")
            if cert is None or not cert.gamma < 1:
                break
            Xs.append(cert.P)
            gs.append(cert.gamma)
        else:
            tau = 1
            for i in range(len(Xs)):
                for j in range(len(Xs)):
                    if i == j:
                        continue
                    mu = float(sla.eigh(Xs[j], Xs[i], eigvals_only=True)[-1]) * (1 + 1e-9)
                    if mu <= 1.0:
                        continue
                    need = math.log(mu) / (-2.0 * math.log(gs[i]))
                    tau = max(tau, math.floor(need) + 1)
            best = tau if best is None else min(best, tau)
    return best


def _dwell_blocks(matrices: Sequence[np.ndarray], tau: int) -> tuple[list[np.ndarray], list]:
    blocks, labels = [], []
    for i, A in enumerate(matrices):
        Ak = np.linalg.matrix_power(A, tau)
        for t in range(tau, 2 * tau):
            blocks.append(Ak)
            labels.append((i, t))
            Ak = A @ Ak
    return blocks, labels


def _dwell_lifted_certified(
    matrices: Sequence[np.ndarray], tau: int, deadline: float
) -> tuple[bool, float, tuple[tuple[int, int], ...] | None]:
    """Lifted test: the block set {A_i^t : τ ≤ t ≤ 2τ−1} (design notes §5)."""
    blocks, labels = _dwell_blocks(matrices, tau)
    if len(blocks) > 400:
        return False, -1.0, None
    budget = max(0.1, deadline - time.monotonic())
    s = search_products(blocks, max_depth=4, time_budget=budget / 2, max_width=2048)
    if s.lower > 1.0:
        seq = tuple(labels[b] for b in s.best_sequence)
        return False, s.lower, seq
    if s.upper < 1.0:
        return True, s.lower, None
    cert, _ = sdp_certificate(blocks, [0.999, 1 - 1e-6], deadline=deadline)
    return bool(cert is not None and cert.gamma < 1.0), s.lower, None


def dwell_time_bound(
    matrices: Sequence[np.ndarray],
    requested: int | None,
    time_budget: float = 10.0,
    max_dwell: int = 10_000,
) -> DwellResult:
    """Certify a requested dwell time and report the smallest one this method certifies."""
    deadline = time.monotonic() + time_budget
    rhos = [float(np.max(np.abs(np.linalg.eigvals(A)))) for A in matrices]
    mlf = _mlf_dwell(matrices, rhos)
    smallest = mlf if mlf is not None and mlf <= max_dwell else None
    method = "multiple Lyapunov functions"
    # try to do better than the multiple-Lyapunov bound with the lifted test, by bisection
    if smallest is not None and smallest > 1:
        lo, hi = 1, smallest  # hi is certified; lo = 1 is arbitrary switching (known to fail)
        while hi - lo > 1 and time.monotonic() < deadline:
            mid = (lo + hi) // 2
            ok, _, _ = _dwell_lifted_certified(matrices, mid, deadline)
            if ok:
                hi, method = mid, "lifted blocks A_i^t, τ ≤ t < 2τ"
            else:
                lo = mid
        smallest = hi
    if requested is None:
        return DwellResult(None, None, smallest, method)
    if smallest is not None and requested >= smallest:
        return DwellResult(requested, True, smallest, method)
    ok, lower, witness = _dwell_lifted_certified(matrices, requested, deadline + 5.0)
    return DwellResult(
        requested,
        ok,
        smallest if not ok else min(requested, smallest or requested),
        method if not ok else "lifted blocks A_i^t, τ ≤ t < 2τ",
        lower=lower,
        witness=witness,
    )


# --------------------------------------------------------------------------- analysis


@dataclass(frozen=True)
class Witness:
    """A destabilizing periodic switching sequence, in time order."""

    sequence: tuple[Hashable, ...]
    indices: tuple[int, ...]
    growth: float  # ρ(Π)^(1/k)
    replayed_growth: float  # measured over a long repetition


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


def analyze_switching(
    matrices: Sequence[np.ndarray],
    labels: Sequence[Hashable],
    *,
    tol: float = 1e-9,
    max_depth: int = 8,
    time_budget: float = 20.0,
    replay_matrices: Sequence[np.ndarray] | None = None,
    use_sdp: bool = True,
    quick: bool = False,
) -> SwitchingAnalysis:
    """Decide stability under arbitrary switching among ``matrices`` where the mathematics allows.

    ``stable`` needs a verified upper bound below 1 − tol; ``unstable`` a product whose
    ρ^(1/k) exceeds 1 + tol, replayed on ``replay_matrices`` (default: the same matrices).
    ``quick`` asks the SDP one permissive question (is there any γ < 1?) instead of also
    tightening γ: for screening many candidates, at the price of a looser reported bound.
    """
    t0 = time.monotonic()
    deadline = t0 + time_budget
    mats = [np.asarray(A, dtype=float) for A in matrices]
    rhos = tuple(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in mats)
    notes: list[str] = []
    solves = 0
    # 1. a quick exhaustive look at short products: lower bound, maybe a witness
    quick_depth = max(1, min(max_depth, int(math.log(4096) / math.log(max(2, len(mats))))))
    search = search_products(mats, max_depth=quick_depth, time_budget=max(0.1, time_budget * 0.2))
    cert: QuadraticCertificate | None = None
    upper, upper_method = search.upper, "products in the spectral norm"
    lower = search.lower
    # 2. a common quadratic Lyapunov function
    N = mats[0].shape[0]
    if use_sdp and N > MAX_SDP_DIMENSION:
        use_sdp = False
        notes.append(
            f"the state dimension {N} is too large for the SDP certificate (at most "
            f"{MAX_SDP_DIMENSION}); only product bounds were used"
        )
    if lower <= 1 + tol and use_sdp:
        gap = max(1.0 - lower, 1e-6)
        single = [lyapunov_certificate(A, r) for A, r in zip(mats, rhos)] if len(mats) == 1 else []
        if single and single[0] is not None:
            cert = single[0]
        else:
            if lower >= 1:
                targets = [1.0]
            elif quick:
                targets = [lower + 0.98 * gap]
            else:
                targets = [lower + 0.5 * gap, lower + 0.9 * gap, 1 - 1e-7]
            cert, solves = sdp_certificate(mats, targets, deadline=deadline)
        if cert is not None and cert.gamma < upper:
            upper, upper_method = cert.gamma, "common quadratic Lyapunov function"
    # 3. stronger bound / deeper witness search, in the certificate's norm if there is one
    if not upper < 1 - tol and not lower > 1 + tol and time.monotonic() < deadline:
        norm_mats = None
        if cert is not None:
            L = _pnorm_factor(cert.P)
            if L is not None:
                norm_mats = [_transform(L, A) for A in mats]
        deep = search_products(
            mats,
            max_depth=max_depth,
            time_budget=max(0.1, deadline - time.monotonic()),
            norm_matrices=norm_mats,
            theta=1 - 10 * tol if norm_mats is not None else None,
        )
        if deep.lower > lower:
            lower = deep.lower
            search = deep
        if deep.complete and deep.upper < upper:
            margin = 0.0 if cert is None else cert.margin * deep.depth
            upper = deep.upper + margin
            upper_method = (
                f"products of length ≤ {deep.depth} in the "
                + ("Lyapunov P-norm" if norm_mats is not None else "spectral norm")
                + " (Gripenberg branch and bound)"
            )
        if deep.stopped_by in ("time", "width"):
            notes.append(
                f"the product search stopped at depth {deep.depth} because of its "
                + ("time budget" if deep.stopped_by == "time" else "width limit")
                + ", not because the mathematics settled it"
            )
        search = deep if deep.depth >= search.depth else search
    witness = None
    if lower > 1 + tol:
        seq = search.best_sequence
        replay = replay_growth(replay_matrices or mats, seq)
        witness = Witness(
            sequence=tuple(labels[i] for i in seq),
            indices=tuple(seq),
            growth=lower,
            replayed_growth=replay,
        )
    if upper < 1 - tol:
        verdict = "stable"
    elif witness is not None:
        verdict = "unstable"
    else:
        verdict = "unknown"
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
