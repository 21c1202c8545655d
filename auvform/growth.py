"""Products of switched modes, their replay, and rigorous proofs of their growth.

A witness of instability is a periodic switching sequence whose product Π = A_{s_k} ⋯ A_{s_1}
has ρ(Π) > 1. Floating-point products are only evidence to *choose* a sequence; its growth is
proven for the exact modes by a periodic Lyapunov function of the second kind, step by step
(`prove_cycle_growth`, docs/theory.md §6), with a labelled fallback on the floating-point
product (`FLOAT_PRODUCT`). Sparse modes are applied as CSR matrices (`SPARSE_DENSITY`,
`_operators`). `auvform.switching` re-exports the public names; the work bounds
(`SPARSE_DENSITY`, `MAX_PROOF_WORK`) are read here, so a test that changes them changes them
in this module.

Example
-------
>>> import numpy as np
>>> from auvform.growth import growth_proof, product
>>> A1 = np.array([[0.9, 1.0], [0.0, 0.9]])
>>> rate, how = growth_proof([A1, A1.T], [0, 1])
>>> bool(1 < rate <= max(abs(np.linalg.eigvals(product([A1, A1.T], [0, 1])))) ** 0.5), how
(True, 'periodic')
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg as sla

from auvform.effort import scaled
from auvform.lmi.graphcert import EPS, MODE_REL_ERROR

__all__ = [
    "FLOAT_PRODUCT",
    "MAX_PROOF_WORK",
    "SPARSE_DENSITY",
    "growth_proof",
    "product",
    "proof_work",
    "prove_cycle_growth",
    "proven_growth",
    "replay_growth",
]


SPARSE_DENSITY = 0.15
"""Modes with at most this fraction of nonzero entries (and N ≥ 48) are applied as sparse
matrices in trajectories and products (`_operators`): a reduced delay lift R_d has about
n(d_max + 4) + 2·|edges| nonzeros out of (n(d_max + 2))², 2 % for 64 followers with delay 0..10.
Only the rounding of the sums changes; products are still formed, and proven, in full."""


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


# --------------------------------------------------------------------------- proofs of growth


SLACK_FACTOR = 1.25
"""Each step of a periodic growth proof gets this many times its estimated rounding bound."""
POWER_STEPS = 4
"""Power iterations per factor for the prefix norms `prove_cycle_growth` spreads its slack by."""
MAX_PROOF_WORK = 1e11
"""Largest work of one rigorous growth proof (`prove_cycle_growth`): k·(N³/3 + 4 N·nnz) for a
cycle of k modes of dimension N with nnz nonzeros each (a Cholesky factorization and four
products per step; the 64-follower chain's 287-step cycle costs 5.4·10¹⁰). A count."""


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
