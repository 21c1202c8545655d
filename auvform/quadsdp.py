"""Common quadratic Lyapunov functions by a direct Clarabel SDP (no cvxpy), for gain sweeps.

An SDP built with cvxpy costs about a second to import and a second or more per problem to
canonicalize. A sweep that certifies candidates one after another needs the same SDP many
times, so this module writes it straight into Clarabel's conic form
``min cᵀx  s.t.  A x + s = b,  s ∈ K``:

    find P̃ = P̃ᵀ, t:  minimize t  subject to  P̃ − I ⪰ 0,  t I − P̃ ⪰ 0,
                                              γ² P̃ − Ãᵢᵀ P̃ Ãᵢ ⪰ 0  for every mode i,

in preconditioned coordinates Ãᵢ = L₀ᵀ Aᵢ L₀⁻ᵀ (L₀ from `auvform.quadcert._precondition`, for
every caller: `sdp_certificate`, `quadratic_certificate`). PSD constraints use Clarabel's
``PSDTriangleConeT``: the upper triangle, column by column, off-diagonal entries scaled by √2
(``svec``), so ⟨svec X, svec Y⟩ = tr(XY).

The solver is never evidence: every P it returns is mapped back, P = L₀ P̃ L₀ᵀ, and checked by
`auvform.quadcert.verify_quadratic_certificate` on the caller's own matrices. Clarabel runs
single-threaded (``max_threads = 1``) so that its iterates, and hence the verdicts, do not depend
on thread timing.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from auvform import progress
from auvform.effort import scaled
from auvform.quadcert import (
    MAX_MARGIN_COST,
    MAX_SDP_COST,
    QuadraticCertificate,
    _pnorm_factor,
    _precondition,
    _transform,
    sdp_cost,
    verify_quadratic_certificate,
)

__all__ = [
    "MARGIN_CONDITION",
    "RECENTRED_CONDITION",
    "SdpWork",
    "margin_certificate",
    "quadratic_certificate",
    "sdp_certificate",
    "smat",
    "svec",
    "svec_map",
]


def _svec_index(N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows, columns and √2-scales of svec's entries: upper triangle, column-major."""
    rows, cols = [], []
    for j in range(N):
        for i in range(j + 1):
            rows.append(i)
            cols.append(j)
    r, c = np.array(rows), np.array(cols)
    scale = np.where(r == c, 1.0, math.sqrt(2.0))
    return r, c, scale


def svec(X: np.ndarray) -> np.ndarray:
    """The upper triangle of symmetric X, column by column, off-diagonals times √2."""
    r, c, s = _svec_index(X.shape[0])
    return np.asarray(X[r, c] * s, dtype=float)


def smat(x: np.ndarray, N: int) -> np.ndarray:
    """Inverse of `svec`."""
    r, c, s = _svec_index(N)
    X = np.zeros((N, N))
    X[r, c] = x / s
    X[c, r] = x / s
    return X


def svec_map(A: np.ndarray) -> np.ndarray:
    """The matrix of P ↦ svec(Aᵀ P A) acting on svec(P) (dense, N(N+1)/2 square).

    vec(AᵀPA) = (Aᵀ ⊗ Aᵀ) vec(P) (column-major); svec P ↦ vec P duplicates and unscales.
    """
    N = A.shape[0]
    r, c, s = _svec_index(N)
    m = r.size
    # D: svec -> vec (column-major index i + N j), both (i, j) and (j, i)
    D = np.zeros((N * N, m))
    D[r + N * c, np.arange(m)] = 1.0 / s
    D[c + N * r, np.arange(m)] = 1.0 / s
    K = np.kron(A.T, A.T)  # acts on column-major vec: vec(AᵀPA) = (Aᵀ ⊗ Aᵀ) vec P
    return np.asarray((K @ D)[r + N * c] * s[:, None], dtype=float)


class SdpWork:
    """Counts the SDP solves a caller has spent (work units, not seconds)."""

    def __init__(self) -> None:
        self.solves = 0


def _solve(tm: Sequence[np.ndarray], gamma: float) -> np.ndarray | None:
    """Clarabel on the preconditioned SDP for one target γ; P̃ or None."""

    N = tm[0].shape[0]
    m = N * (N + 1) // 2
    eye = svec(np.eye(N))
    I_m = np.eye(m)
    blocks_A: list[np.ndarray] = []
    blocks_b: list[np.ndarray] = []
    # x = [svec P̃, t]; each PSD constraint is s = b − A x ∈ PSD
    zero_t = np.zeros((m, 1))
    blocks_A.append(np.hstack([-I_m, zero_t]))  # P̃ − I
    blocks_b.append(-eye)
    blocks_A.append(np.hstack([I_m, -eye[:, None]]))  # t I − P̃
    blocks_b.append(np.zeros(m))
    for A in tm:
        G = gamma * gamma * I_m - svec_map(A)
        blocks_A.append(np.hstack([-G, zero_t]))
        blocks_b.append(np.zeros(m))
    return _clarabel(blocks_A, blocks_b, N, len(tm), 1.0)


def _clarabel(
    blocks_A: list[np.ndarray], blocks_b: list[np.ndarray], N: int, lmis: int, sign: float
) -> np.ndarray | None:
    """Minimize ``sign`` times the last unknown over x = [svec X, scalar] with every block
    b − A x in one N × N PSD cone (the two bounds and ``lmis`` LMIs); X or None."""
    import clarabel

    m = N * (N + 1) // 2
    Amat = sp.csc_matrix(np.vstack(blocks_A))
    b = np.concatenate(blocks_b)
    q = np.zeros(m + 1)
    q[-1] = sign
    cones = [clarabel.PSDTriangleConeT(N) for _ in range(2 + lmis)]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_threads = 1
    settings.max_iter = 100
    # the supernodal LDLᵀ factors the dense cone blocks about three times faster than QDLDL;
    # single-threaded it is as deterministic
    settings.direct_solve_method = "faer"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver = clarabel.DefaultSolver(sp.csc_matrix((m + 1, m + 1)), q, Amat, b, cones, settings)
        sol = solver.solve()
    x = np.asarray(sol.x, dtype=float)
    if x.size != m + 1 or not np.all(np.isfinite(x)):
        return None
    return smat(x[:m], N)


def _solve_margin(tm: Sequence[np.ndarray], gamma: float, cond: float) -> np.ndarray | None:
    """Clarabel on the re-centred SDP: maximize λ subject to I ⪯ Q̃ ⪯ cond·I and
    γ² Q̃ − Ãᵢᵀ Q̃ Ãᵢ ⪰ λ I, in coordinates where the best function found so far is the
    identity. Q̃ or None."""

    N = tm[0].shape[0]
    m = N * (N + 1) // 2
    eye = svec(np.eye(N))
    I_m = np.eye(m)
    col = np.zeros((m, 1))
    blocks_A = [np.hstack([-I_m, col]), np.hstack([I_m, col])]  # Q̃ − I, cond·I − Q̃
    blocks_b = [-eye, cond * eye]
    for A in tm:
        G = gamma * gamma * I_m - svec_map(A)
        blocks_A.append(np.hstack([-G, eye[:, None]]))  # G q − λ e ∈ PSD
        blocks_b.append(np.zeros(m))
    return _clarabel(blocks_A, blocks_b, N, len(tm), -1.0)  # maximize λ


MARGIN_CONDITION = 1e5
"""Bound on the condition of Q̃ in the margin SDP (`margin_certificate`), relative to the
preconditioner: loose enough for the slow consensus modes of a near-marginal lift."""


RECENTRED_CONDITION = 1e2
"""The same bound for a second margin SDP re-centred on the first one's function."""


def margin_certificate(
    matrices: Sequence[np.ndarray],
    work: SdpWork | None = None,
    start: np.ndarray | None = None,
) -> QuadraticCertificate | None:
    """One SDP that asks only whether *some* γ < 1 exists, posed so that its answer verifies:
    maximize the margin λ with γ² Q̃ − Ãᵢᵀ Q̃ Ãᵢ ⪰ λ I at γ = 1 and I ⪯ Q̃ ⪯ `MARGIN_CONDITION`·I
    (`_solve_margin`), in the coordinates of the same preconditioner as `quadratic_certificate`.

    Minimizing the condition t at a target γ just below 1 leaves a near-marginal family with an
    iterate on the boundary of feasibility, whose rounding makes it fail verification; a
    maximized margin puts it as deep inside as the box allows. On the 8-follower undirected
    chain with delay 0..3 (40 dimensions, four modes) the target formulation verifies only
    γ = 1.0002, this one γ = 0.99992 in one solve. ``start``, a function found before, is
    used as the preconditioner instead, with the tighter box `RECENTRED_CONDITION` (a
    re-centring step: on the 4-follower ring led at follower 1 with delay 0..7 the first solve
    verifies γ = 1.000078 and the re-centred one 0.999966). The result is verified like any
    other candidate. No solve when it would cost more than `auvform.quadcert.MAX_MARGIN_COST`.
    """
    mats = [np.asarray(A, dtype=float) for A in matrices]
    if sdp_cost(mats[0].shape[0], len(mats)) > scaled(MAX_MARGIN_COST):
        return None
    P0 = _precondition(mats) if start is None else start
    L0 = _pnorm_factor(P0)
    if L0 is None:  # pragma: no cover - the average of PD matrices is PD
        L0 = np.eye(mats[0].shape[0])
    tm = [_transform(L0, A) for A in mats]
    if work is not None:
        work.solves += 1
    progress.tick_item("SDP solves (Clarabel)", 1.0, [1.0])
    cond = MARGIN_CONDITION if start is None else RECENTRED_CONDITION
    Qt = _solve_margin(tm, 1.0, cond)
    if Qt is None:
        return None
    return verify_quadratic_certificate(L0 @ Qt @ L0.T, mats, method="sdp (clarabel, margin)")


def quadratic_certificate(
    matrices: Sequence[np.ndarray],
    targets: Sequence[float],
    work: SdpWork | None = None,
    max_solves: int | None = None,
) -> QuadraticCertificate | None:
    """The best verified common quadratic Lyapunov function found for the targets γ, in order.

    One Clarabel solve per target, counted in ``work``; no solve is started once
    ``work.solves`` reaches ``max_solves``, and none at all when one would cost more than
    `auvform.quadcert.MAX_SDP_COST`. Stops at the first target whose candidate verifies
    below 1. Returns None when nothing verifies (positive definite P); the caller compares
    ``gamma`` with its own tolerance.
    """
    mats = [np.asarray(A, dtype=float) for A in matrices]
    if sdp_cost(mats[0].shape[0], len(mats)) > scaled(MAX_SDP_COST):
        return None
    P0 = _precondition(mats)
    L0 = _pnorm_factor(P0)
    if L0 is None:  # pragma: no cover - the average of PD matrices is PD
        L0 = np.eye(mats[0].shape[0])
    tm = [_transform(L0, A) for A in mats]
    best: QuadraticCertificate | None = None
    for g in targets:
        if work is not None and max_solves is not None and work.solves >= max_solves:
            break
        if work is not None:
            work.solves += 1
        progress.tick_item("SDP solves (Clarabel)", g, targets)
        Pt = _solve(tm, g)
        if Pt is None:
            continue
        cert = verify_quadratic_certificate(L0 @ Pt @ L0.T, mats, method="sdp (clarabel)")
        if cert is None:
            continue
        if best is None or cert.gamma < best.gamma:
            best = cert
        if cert.gamma < 1.0:
            break
    return best


def sdp_certificate(
    matrices: Sequence[np.ndarray],
    targets: Sequence[float],
) -> tuple[QuadraticCertificate | None, int]:
    """Search a common quadratic Lyapunov function by SDP, for each target γ in turn.

    For target γ: minimize t subject to I ⪯ P̃ ⪯ t I and γ² P̃ − Ãᵢᵀ P̃ Ãᵢ ⪰ 0, in preconditioned
    coordinates Ãᵢ = Lᵀ Aᵢ L⁻ᵀ, written straight into Clarabel's conic form
    (`quadratic_certificate`). Each candidate is mapped back and verified with
    `verify_quadratic_certificate`; the best verified one is returned with the number of solves.
    """
    work = SdpWork()
    cert = quadratic_certificate(matrices, targets, work=work)
    return cert, work.solves
