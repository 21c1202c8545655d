"""Lyapunov–Krasovskii functionals for interval time-varying delay, checked on the lift.

Controller (17) with a delay d(k) ∈ [d₁, d₂] that may change at every sample is, per topology,

    x(k+1) = A₀ x(k) + A_d(d(k)) x(k − d(k)),        x = (E, F) ∈ ℝ²ⁿ,

with A₀ = [[I, T I], [−αT K, I − βT K]] and A_d(d) = [[0, 0], [αT A, T(βA + αdT K)]], affine in d
(docs/theory.md §2). The functional (docs/theory.md §3, "Lyapunov–Krasovskii functionals")

    V = xᵀPx + Σ_{j=1}^{d₁} ρ^{j−1} x_jᵀQ₁x_j + Σ_{j=d₁+1}^{d₂} ρ^{j−1} x_jᵀQ₂x_j
        + d₁ Σ_{θ=1}^{d₁} Σ_{j=1}^{θ} ρ^{j−1} η_jᵀR₁η_j + d₁₂ Σ_{θ=d₁+1}^{d₂} Σ_{j=1}^{θ} ρ^{j−1} η_jᵀR₂η_j,

x_j = x(k − j), η_j = x_{j−1} − x_j, d₁₂ = d₂ − d₁, decreases as V(k+1) ≤ ρ V(k) along every
delay sequence when one LMI per topology and per *end* of the delay interval holds (the Jensen
and reciprocally convex bounds of the summation terms; Seuret, Gouaisbaut and Fridman 2015).
Those LMIs have the size of a few vehicle states, 10n–12n, whatever d₂: their cost grows like
n⁶, where a common quadratic function on the lift grows like (n·d₂)⁶.

Nothing here is trusted. V is a quadratic form zᵀ𝒫z on the full lift z = (x₀, …, x_{d₂})
(`functional_matrix`); its restriction Vᵀ𝒫V to the reduced lift (V = `reduced_basis`) is handed
to `auvform.switching.verify_quadratic_certificate` with the very modes R_d the rest of the tool
uses. The certificate is that verified form: a derivation error, or a solver's inaccuracy, can
only make the verification fail.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvform.quadcert import QuadraticCertificate, verify_quadratic_certificate
from auvform.spectra import _delay_gains, reduced_basis, reduced_delay_matrix
from auvform.topology import Topology

__all__ = [
    "METHOD",
    "KrasovskiiFunctional",
    "decrease_bound",
    "functional_matrix",
    "functional_value",
    "krasovskii_certificate",
    "krasovskii_cost",
    "loop_maps",
]

METHOD = (
    "Lyapunov–Krasovskii functional (Jensen and reciprocally convex bounds), verified on the lift"
)


@dataclass(frozen=True, eq=False)
class KrasovskiiFunctional:
    """The matrices of the functional above, for the delay interval [d_min, d_max]."""

    P: np.ndarray
    Q1: np.ndarray
    Q2: np.ndarray
    R1: np.ndarray
    R2: np.ndarray
    rho: float
    d_min: int
    d_max: int


def _cone_work(size: int) -> float:
    m = size * (size + 1) // 2
    return float(m) ** 3


def krasovskii_cost(n: int, d_min: int, topologies: int) -> float:
    """Work of one interior-point iteration, in the units of `auvform.switching.sdp_cost`:
    Σ m³ over the PSD cones (m the svec size of a cone), which does not depend on d_max.

    >>> from auvform.switching import MAX_SDP_COST, sdp_cost
    >>> krasovskii_cost(4, 0, 1) < MAX_SDP_COST < sdp_cost(4 * (10 + 2), 11)
    True
    """
    nx = 2 * n
    lmi = (5 if d_min == 0 else 6) * nx
    small = 5 * _cone_work(nx) + _cone_work(2 * nx)
    return 2 * topologies * _cone_work(lmi) + small


def functional_matrix(f: KrasovskiiFunctional) -> np.ndarray:
    """𝒫 with V(z) = zᵀ𝒫z on the full lift z = (x(k), x(k−1), …, x(k − d_max)).

    >>> I = np.eye(2)
    >>> f = KrasovskiiFunctional(I, I, 2 * I, I, I, 0.5, 1, 2)
    >>> z = np.arange(6.0)
    >>> bool(np.isclose(z @ functional_matrix(f) @ z, functional_value(f, z)))
    True
    """
    nx = f.P.shape[0]
    d1, d2 = f.d_min, f.d_max
    d12 = d2 - d1
    N = nx * (d2 + 1)
    out = np.zeros((N, N))

    def blk(j: int) -> slice:
        return slice(nx * j, nx * (j + 1))

    out[blk(0), blk(0)] += f.P
    for j in range(1, d2 + 1):
        w = f.rho ** (j - 1)
        out[blk(j), blk(j)] += w * (f.Q1 if j <= d1 else f.Q2)
        # η_j = x_{j−1} − x_j enters with weight d₁ ρ^{j−1} (d₁ − j + 1) in R₁ (j ≤ d₁) and
        # d₁₂ ρ^{j−1} (d₂ − max(j, d₁ + 1) + 1) in R₂ (j ≤ d₂): the number of θ with j ≤ θ
        R = np.zeros_like(f.P)
        if j <= d1:
            R = R + d1 * w * (d1 - j + 1) * f.R1
        R = R + d12 * w * (d2 - max(j, d1 + 1) + 1) * f.R2
        a, b = blk(j - 1), blk(j)
        out[a, a] += R
        out[b, b] += R
        out[a, b] -= R
        out[b, a] -= R
    sym: np.ndarray = (out + out.T) / 2
    return sym


def functional_value(f: KrasovskiiFunctional, z: np.ndarray) -> float:
    """V(z) summed term by term as written in the module docstring (the reference for tests)."""
    nx = f.P.shape[0]
    d1, d2 = f.d_min, f.d_max
    x = [z[nx * j : nx * (j + 1)] for j in range(d2 + 1)]
    eta = [None] + [x[j - 1] - x[j] for j in range(1, d2 + 1)]
    v = float(x[0] @ f.P @ x[0])
    v += sum(f.rho ** (j - 1) * float(x[j] @ f.Q1 @ x[j]) for j in range(1, d1 + 1))
    v += sum(f.rho ** (j - 1) * float(x[j] @ f.Q2 @ x[j]) for j in range(d1 + 1, d2 + 1))
    for theta in range(1, d1 + 1):
        for j in range(1, theta + 1):
            e = eta[j]
            assert e is not None
            v += d1 * f.rho ** (j - 1) * float(e @ f.R1 @ e)
    for theta in range(d1 + 1, d2 + 1):
        for j in range(1, theta + 1):
            e = eta[j]
            assert e is not None
            v += (d2 - d1) * f.rho ** (j - 1) * float(e @ f.R2 @ e)
    return v


def _system(top: Topology, alpha: float, beta: float, T: float, d: int) -> tuple[np.ndarray, ...]:
    """A₀ and A_d(d) of the module docstring (the blocks of `lifted_delay_matrix`)."""
    n = top.n
    ke, kf, ae, af = (b.build(top, exact=False) for b in _delay_gains(top, alpha, beta, T, d))
    I, Z = np.eye(n), np.zeros((n, n))
    A0 = np.block([[I, T * I], [ke, kf]])
    Ad = np.block([[Z, Z], [ae, af]])
    return A0, Ad


def _precondition(
    tops: Sequence[Topology], alpha: float, beta: float, T: float, d: int
) -> np.ndarray:
    """L with LLᵀ the average normalized Lyapunov function of the loops x(k+1) = (A₀ + A_d(d))x:
    the LMIs are solved for x̃ = Lᵀx, where the slow consensus modes are not ill-scaled."""
    from auvform.quadcert import _precondition as lift_precondition

    mats = []
    for top in tops:
        A0, Ad = _system(top, alpha, beta, T, d)
        mats.append(A0 + Ad)
    P0 = lift_precondition(mats)
    return np.linalg.cholesky((P0 + P0.T) / 2)


def _selectors(nx: int, d1: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """E_x, E_d, E_{d₁}, E_{d₂}: the blocks x(k), x(k − d), x(k − d₁), x(k − d₂) of
    ξ = (x, x_d, [x_{d₁},] x_{d₂}); with d₁ = 0, x(k − d₁) is x(k) itself."""
    k = 3 if d1 == 0 else 4
    sel = []
    for i in range(k):
        E = np.zeros((nx, k * nx))
        E[:, nx * i : nx * (i + 1)] = np.eye(nx)
        sel.append(E)
    return sel[0], sel[1], (sel[0] if d1 == 0 else sel[2]), sel[k - 1]


def decrease_bound(
    m: Mapping[str, Any], d1: int, d2: int, rho: float, bmat: Callable[[Any], Any]
) -> tuple[Any, Any]:
    """(Ω_rest, W) with V(k+1) − ρ V(k) ≤ ξᵀ(Ω_rest + GᵀPG + HᵀWH)ξ for x(k+1) = Gξ and
    η(k) = x(k+1) − x(k) = Hξ (docs/theory.md §3). ``m`` holds P, Q1, Q2, R1, R2 and S
    (numpy arrays, or cvxpy variables with ``bmat = cp.bmat``); the bound needs R₁, R₂ ⪰ 0
    and [[R₂, S], [Sᵀ, R₂]] ⪰ 0.

    Derivation: V(k+1) − ρV(k) telescopes into xᵀQ₁x − ρ^{d₁}x_{d₁}ᵀQ₁x_{d₁} +
    ρ^{d₁}x_{d₁}ᵀQ₂x_{d₁} − ρ^{d₂}x_{d₂}ᵀQ₂x_{d₂} + ηᵀWη − d₁Σ_{j≤d₁}ρʲη_jᵀR₁η_j −
    d₁₂Σ_{d₁<j≤d₂}ρʲη_jᵀR₂η_j plus the P terms. With ρʲ ≥ ρ^{d₁} (resp. ρ^{d₂}) and Jensen's
    inequality m Σ ηᵀRη ≥ (Σ η)ᵀR(Σ η), the first sum is at least ρ^{d₁}(x − x_{d₁})ᵀR₁(x −
    x_{d₁}); the second, split at j = d into runs of d₂ − d and d − d₁ terms whose sums are
    ζ₁ = x_d − x_{d₂} and ζ₂ = x_{d₁} − x_d, is at least ρ^{d₂}[ζ₁; ζ₂]ᵀ[[R₂, S], [Sᵀ, R₂]][ζ₁; ζ₂]
    by the reciprocally convex lemma (an empty run has ζ = 0, where Jensen alone gives it).
    """
    P, Q1, Q2, R1, R2, S = (m[k] for k in ("P", "Q1", "Q2", "R1", "R2", "S"))
    nx = P.shape[0]
    Ex, Ed, E1, E2 = _selectors(nx, d1)
    rd1, rd2 = rho**d1, rho**d2
    Z12 = np.vstack([Ed - E2, E1 - Ed])
    RS = bmat([[R2, S], [S.T, R2]])
    rest = -rho * (Ex.T @ P @ Ex) + rd1 * (E1.T @ Q2 @ E1) - rd2 * (E2.T @ Q2 @ E2)
    rest = rest - rd2 * (Z12.T @ RS @ Z12)
    W = (d2 - d1) ** 2 * R2
    if d1 > 0:
        rest = rest + Ex.T @ Q1 @ Ex - rd1 * (E1.T @ Q1 @ E1)
        rest = rest - rd1 * ((Ex - E1).T @ R1 @ (Ex - E1))
        W = W + d1**2 * R1
    return rest, W


def loop_maps(
    top: Topology, alpha: float, beta: float, T: float, d: int, d1: int
) -> tuple[np.ndarray, np.ndarray]:
    """G and H: x(k+1) = Gξ and η(k) = Hξ for the delay d (in ξ of `decrease_bound`)."""
    A0, Ad = _system(top, alpha, beta, T, d)
    Ex, Ed, _, _ = _selectors(A0.shape[0], d1)
    G = A0 @ Ex + Ad @ Ed
    return G, G - Ex


def _solve(
    tops: Sequence[Topology], alpha: float, beta: float, T: float, d1: int, d2: int, rho: float
) -> KrasovskiiFunctional | None:
    """One SDP (cvxpy + Clarabel): the LMIs of the module docstring at decay ρ, or None.

    Solved for x̃ = Lᵀx (`_precondition`), which maps every term by congruence. With the
    bound of `decrease_bound`, ΔV ≤ 0 is Ω_rest + GᵀPG + HᵀWH ⪯ 0, written as one LMI by a
    Schur complement on blockdiag(P, W). That LMI is affine in G and H, hence in d (A_d(d) is):
    holding at d₁ and d₂, it holds at every delay between.
    """
    import cvxpy as cp

    bmat: Callable[[Any], Any] = cp.bmat  # type: ignore[attr-defined]
    nx = 2 * tops[0].n
    I = np.eye(nx)
    names = ("P", "Q1", "Q2", "R1", "R2")
    var: dict[str, Any] = {k: cp.Variable((nx, nx), symmetric=True) for k in names}
    var["S"] = cp.Variable((nx, nx))
    t = cp.Variable()
    L = _precondition(tops, alpha, beta, T, d1)
    Lt, Lt_inv = L.T, np.linalg.inv(L.T)
    rest, W = decrease_bound(var, d1, d2, rho, bmat)
    P, R2, S = var["P"], var["R2"], var["S"]
    used = ("P", "Q2", "R2") if d1 == 0 else names
    cons = [P >> I, bmat([[R2, S], [S.T, R2]]) >> 0]
    cons += [var[k] >> 0 for k in used[1:]] + [var[k] << t * I for k in used]
    zero = np.zeros((nx, nx))
    k = 3 if d1 == 0 else 4
    C = np.kron(np.eye(k), Lt_inv)  # ξ = C ξ̃
    for top in tops:
        for d in (d1, d2):  # the LMI is affine in d: its two ends cover every delay between
            G, H = loop_maps(top, alpha, beta, T, d, d1)
            G, H = Lt @ G @ C, Lt @ H @ C
            M = bmat([[rest, G.T @ P, H.T @ W], [P @ G, -P, zero], [W @ H, zero, -W]])
            cons.append((M + M.T) / 2 << 0)
    prob = cp.Problem(cp.Minimize(t), cons)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            # one thread: the factorization, and so the functional, is the same on every run
            prob.solve(solver=cp.CLARABEL, max_iter=200, max_threads=1)  # type: ignore[no-untyped-call]
        except (cp.error.SolverError, ArithmeticError, ValueError):
            return None
    if P.value is None or prob.status not in ("optimal", "optimal_inaccurate"):
        return None
    vals = [np.asarray(var[k].value) if k in used else np.zeros((nx, nx)) for k in names]
    vals = [L @ v @ L.T for v in vals]  # back from x̃ = Lᵀx: x̃ᵀ X x̃ = xᵀ(L X Lᵀ)x
    P_, Q1_, Q2_, R1_, R2_ = ((v + v.T) / 2 for v in vals)
    return KrasovskiiFunctional(P_, Q1_, Q2_, R1_, R2_, rho=rho, d_min=d1, d_max=d2)


def krasovskii_certificate(
    tops: Sequence[Topology],
    alpha: float,
    beta: float,
    T: float,
    d_min: int,
    d_max: int,
    targets: Sequence[float],
    values: Sequence[int] | None = None,
) -> tuple[QuadraticCertificate | None, int]:
    """A common quadratic function on the reduced lift, found as a Lyapunov–Krasovskii
    functional and verified there, for each target γ in turn (decay ρ = γ²); the best verified
    one (or None) and the number of SDP solves.

    ``values`` are the delays the modes are built for (default every d in [d_min, d_max]);
    the functional covers the whole interval, the verification these modes.
    """
    if not 0 <= d_min < d_max:
        raise ValueError("need 0 <= d_min < d_max")
    n = tops[0].n
    values = list(range(d_min, d_max + 1)) if values is None else list(values)
    modes = [reduced_delay_matrix(top, alpha, beta, T, d, d_max) for top in tops for d in values]
    V = reduced_basis(n, T, d_max)
    best: QuadraticCertificate | None = None
    solves = 0
    for gamma in targets:
        solves += 1
        f = _solve(tops, alpha, beta, T, d_min, d_max, gamma * gamma)
        if f is None:
            continue
        Pr = V.T @ functional_matrix(f) @ V
        cert = verify_quadratic_certificate(Pr, modes, method=METHOD)
        if cert is None or not cert.gamma < 1:
            continue
        if best is None or cert.gamma < best.gamma:
            best = cert
    return best, solves
