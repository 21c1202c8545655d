"""Verified common quadratic Lyapunov functions: the certificate, its check, one mode's equation.

A `QuadraticCertificate` holds P ≻ 0 with ‖A_i‖_P ≤ γ for every mode, *verified without the
solver* that proposed P (`verify_quadratic_certificate`: Cholesky P = L Lᵀ, γ = max_i
‖Lᵀ A_i L⁻ᵀ‖₂ plus a rounding margin, then proven rigorously when below one; docs/theory.md §3).
Every search for such a P builds on this module and sits above it: the SDPs of
`auvform.quadsdp`, the block assembly of `auvform.blockcert`, the switching analysis of
`auvform.switching` (which re-exports these names). `sdp_cost` and the SDP budgets
`MAX_SDP_COST`, `MAX_MARGIN_COST` are the method choice those searches share.

Example
-------
>>> import numpy as np
>>> from auvform.quadcert import lyapunov_certificate, verify_quadratic_certificate
>>> A = np.array([[0.5, 1.0], [0.0, 0.5]])
>>> cert = lyapunov_certificate(A)
>>> bool(cert.gamma < 1), verify_quadratic_certificate(cert.P, [A]).gamma == cert.gamma
(True, True)
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from auvform.lmi.graphcert import (
    cholesky_factor,
    edge_transform,
    first_order_margin,
    prove_graph_rate,
)
from auvform.lmi.solve import average_lyapunov

__all__ = [
    "MAX_MARGIN_COST",
    "MAX_SDP_COST",
    "QuadraticCertificate",
    "lyapunov_certificate",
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
