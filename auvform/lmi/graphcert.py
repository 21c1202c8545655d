"""Verified quadratic Lyapunov functions on a graph: one P_k ≻ 0 per node, A_eᵀ P_j A_e ⪯ γ² P_i.

A *Lyapunov graph* has nodes 0 … K − 1 and edges e = (i, j, A_e). A switching sequence is
*admitted* when it is a walk i₀ → i₁ → … along edges e₀, e₁, …, the state moving by
x(t + 1) = A_{e_t} x(t). Functions V_k(x) = xᵀ P_k x with P_k ≻ 0 and

    A_eᵀ P_j A_e ⪯ γ² P_i   for every edge e = (i, j, A_e)                               (G)

give V_{i_{t+1}}(x(t + 1)) ≤ γ² V_{i_t}(x(t)) along every admitted walk, hence
‖x(k)‖ ≤ κ γᵏ ‖x(0)‖ with κ² = max_k λ_max(P_k) / min_k λ_min(P_k), and ρ(Π)^(1/k) ≤ γ for the
product Π of every closed walk of length k (docs/theory.md §3, "Quadratic functions on a
graph"). One node with a self-loop per mode is a common quadratic Lyapunov function; one node per
current delay d with an edge d → d′ for every allowed next delay (matrix Φ_{d′}) is the
path-dependent function of the age model of a delay.

Nothing about where the P_k came from is trusted. `verify_graph_certificate` estimates each edge's
rate in floating point, ‖L_jᵀ A_e L_i⁻ᵀ‖₂ with P = L Lᵀ (the norm of A_e from node i's norm to
node j's), and proves a rate γ < 1 rigorously (`prove_graph_rate`): P_k ≻ 0 and
γ̃² P_i − A′ᵀ P_j A′ ≻ 0 for every edge, by the rounding-error-bounded floating-point test of
`auvform.verify.float_positive_definite_arrays`, for every A′ within `MODE_REL_ERROR`·|A_e| of
A_e entrywise (so the claim holds for the exact rational modes the floating-point ones were built
from). `auvform.switching.verify_quadratic_certificate` is the one-node case and shares this
code.

Example
-------
>>> import numpy as np
>>> from auvform.lmi.graphcert import verify_graph_certificate
>>> A = np.array([[0.5, 1.0], [0.0, 0.5]])
>>> cert = verify_graph_certificate([np.diag([1.0, 4.0])], [(0, 0, A)])
>>> round(cert.gamma, 6), cert.proven
(0.809017, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = [
    "EPS",
    "MODE_REL_ERROR",
    "GraphCertificate",
    "cholesky_factor",
    "edge_rates",
    "edge_transform",
    "first_order_margin",
    "prove_graph_rate",
    "verify_graph_certificate",
]

EPS = float(np.finfo(float).eps)
MODE_REL_ERROR = 64 * EPS
"""Entrywise relative distance between a mode built in floating point and the exact rational
mode of the same decimal gains: certificates cover it. The builders of `auvform.spectra` compute
every entry exactly from the decimals and round it once (relative error at most 2⁻⁵³, tested bit
for bit against the verifier's own builder), so this bound holds with a factor 64 to spare,
cancellation included (αT − β, 1 − βT k). (The growth proofs of `auvform.growth` use this one.)"""

GraphEdge = tuple[int, int, np.ndarray]


def cholesky_factor(P: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factor of the symmetrized P, or None if P is not positive definite."""
    if not np.all(np.isfinite(P)):
        return None
    S = (P + P.T) / 2.0
    try:
        return np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        return None


def edge_transform(Li: np.ndarray, Lj: np.ndarray, A: np.ndarray) -> np.ndarray:
    """L_jᵀ A L_i⁻ᵀ: the edge's matrix from coordinates where P_i is the identity to those where
    P_j is (so ‖·‖₂ of it is the norm of A from ‖·‖_{P_i} to ‖·‖_{P_j})."""
    X = Lj.T @ A
    # G L_iᵀ = X  ⇔  L_i Gᵀ = Xᵀ
    G: np.ndarray = sla.solve_triangular(Li, X.T, lower=True, check_finite=False).T
    return G


def first_order_margin(N: int, condition: float, rate: float) -> float:
    """Estimated rounding of a computed rate (Cholesky, triangular solves, singular values):
    a first-order backward-error bound padded ×64. An estimate, never a proof."""
    return 64.0 * N * EPS * condition * max(1.0, rate) + 1e-12


def edge_rates(factors: Sequence[np.ndarray], edges: Sequence[GraphEdge]) -> tuple[float, ...]:
    """‖L_jᵀ A L_i⁻ᵀ‖₂ for every edge (i, j, A), in floating point."""
    return tuple(
        float(np.linalg.norm(edge_transform(factors[i], factors[j], np.asarray(A, float)), 2))
        for (i, j, A) in edges
    )


def prove_graph_rate(
    Ps: Sequence[np.ndarray], edges: Sequence[GraphEdge], candidates: Sequence[float]
) -> float:
    """The first candidate γ (in the order given) proven for (G), rounding included, or inf.

    Proves every P_k ≻ 0, then c·P_i − AᵀP_jA ≻ 0 with c = γ²(1 + 4ε) for every edge, by the
    rigorous floating-point test of `auvform.verify.float_positive_definite_arrays` (rounding of
    forming the matrix and of Cholesky bounded, Higham 2002 §3.5 and Thm 10.3), for every A′
    within `MODE_REL_ERROR`·|A| entrywise. Then ‖A′‖ ≤ √c from P_i's norm to P_j's, and the
    returned value √c·(1 + 2ε) is above √c even after its own rounding.
    """
    from auvform.verify import float_positive_definite_arrays

    mats = [np.asarray(P, dtype=float) for P in Ps]
    for P in mats:
        Z = np.zeros_like(P)
        if not float_positive_definite_arrays(1.0, P, Z, Z)[0]:
            return math.inf
    for g in candidates:
        if not 0.0 < g < math.inf:
            continue
        c = g * g * (1.0 + 4.0 * EPS)
        if all(
            float_positive_definite_arrays(
                c, mats[i], mats[j], np.asarray(A, float), MODE_REL_ERROR
            )[0]
            for (i, j, A) in edges
        ):
            return math.sqrt(c) * (1.0 + 2.0 * EPS)
    return math.inf


@dataclass(frozen=True, eq=False)
class GraphCertificate:
    """Functions P_k on the nodes of a Lyapunov graph and the rate they give.

    With ``proven``, every edge maps node i's norm into node j's with a factor at most
    ``gamma``, rounding and the modes' construction error included (below one: a certificate;
    above one: still a proven bound on the growth along admitted walks). Without it ``gamma``
    is the floating-point estimate plus its first-order margin (never below one), not a proof of
    anything.
    """

    P: tuple[np.ndarray, ...]
    edges: tuple[tuple[int, int], ...]
    gamma: float
    gammas: tuple[float, ...]
    """The floating-point rate of every edge, in order."""
    margin: float
    method: str
    proven: bool

    @property
    def condition(self) -> float:
        """κ² = max_k λ_max(P_k) / min_k λ_min(P_k): ‖x(k)‖ ≤ √condition·γᵏ‖x(0)‖."""
        w = [np.linalg.eigvalsh(P) for P in self.P]
        return float(max(v[-1] for v in w) / min(v[0] for v in w))


def _ladder(rate: float, estimate: float) -> tuple[float, ...]:
    """Rates to try proving for a floating-point rate below one: from just above it up to the
    first-order estimate (or halfway to one), then closer to one."""
    top = estimate if estimate < 1.0 else rate + 0.5 * (1.0 - rate)
    steps = tuple(rate + (top - rate) * f for f in (2.0**-10, 2.0**-6, 2.0**-3, 1.0))
    return (*steps, top + 0.5 * (1.0 - top), top + 0.9 * (1.0 - top))


def verify_graph_certificate(
    Ps: Sequence[np.ndarray], edges: Sequence[GraphEdge], method: str = "given"
) -> GraphCertificate | None:
    """Check candidate functions on a Lyapunov graph independently of how they were found.

    ``edges`` are (i, j, A): A maps a state at node i to one at node j. Returns None when some
    P_k is not positive definite (or not finite), or an edge names a missing node. The rate is
    the floating-point maximum over edges of ‖L_jᵀ A L_i⁻ᵀ‖₂; below one, the smallest of a few
    rates above it that `prove_graph_rate` proves is returned with ``proven`` set; at or above
    one, the estimate plus `first_order_margin`, proven if `prove_graph_rate` proves it. An
    unproven rate is never below one (inf instead).
    """
    if not Ps or not edges:
        return None
    K = len(Ps)
    S = [(np.asarray(P, float) + np.asarray(P, float).T) / 2.0 for P in Ps]
    N = S[0].shape[0]
    if any(P.shape != (N, N) for P in S):
        return None
    if any(not (0 <= i < K and 0 <= j < K) or np.shape(A) != (N, N) for (i, j, A) in edges):
        return None
    factors = []
    conds = []
    for P in S:
        L = cholesky_factor(P)
        if L is None:
            return None
        w = np.linalg.eigvalsh(P)
        if not w[0] > 0:
            return None
        factors.append(L)
        conds.append(float(w[-1] / w[0]))
    gammas = edge_rates(factors, edges)
    estimate = max(
        g + first_order_margin(N, max(conds[i], conds[j]), g)
        for g, (i, j, _A) in zip(gammas, edges)
    )
    rate = max(gammas)
    if rate < 1.0:
        got = prove_graph_rate(S, edges, _ladder(rate, estimate))
    else:  # a bound above one is still a bound (on the growth), when proven
        got = prove_graph_rate(S, edges, (estimate, rate + 2.0 * (estimate - rate)))
    proven = got < math.inf
    # unproven: never a value below one (the estimate if it is not, else inf)
    gamma = got if proven else (estimate if estimate >= 1.0 else math.inf)
    return GraphCertificate(
        P=tuple(S),
        edges=tuple((int(i), int(j)) for (i, j, _A) in edges),
        gamma=gamma,
        gammas=gammas,
        margin=gamma - rate,
        method=method,
        proven=proven,
    )
