"""Switching with a dwell time: multiple Lyapunov functions, and witnesses made of runs.

`dwell_time_bound` certifies (or refutes) that groups of modes (one per topology) switching no
faster than every τ samples are stable: multiple Lyapunov functions verified independently of
how they were found (`verify_dwell_certificate`, docs/theory.md §5), else a dwell-respecting
witness made of runs (`run_witness`) whose growth is proven (`auvform.growth.proven_growth`).
`run_witness` with runs of one sample also serves arbitrary switching
(`auvform.switching.analyze_switching`). `auvform.switching` re-exports the public names.

Example
-------
>>> import numpy as np
>>> from auvform.dwell import dwell_time_bound
>>> A1 = np.array([[0.9, 1.0], [0.0, 0.9]])
>>> r = dwell_time_bound([[A1], [A1.T]], 40)
>>> r.certified, r.smallest_certified is not None and r.smallest_certified <= 40
(True, True)
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from auvform import progress
from auvform.effort import scaled
from auvform.growth import proven_growth
from auvform.lmi.graphcert import EPS
from auvform.products import DEFAULT_PRODUCT_WORK, EIG_UNITS, beam_search, search_products
from auvform.quadcert import (
    MAX_SDP_COST,
    _dlyap,
    _pnorm_factor,
    sdp_cost,
    verify_quadratic_certificate,
)

__all__ = [
    "DwellCertificate",
    "DwellResult",
    "dwell_cycles",
    "dwell_time_bound",
    "run_witness",
    "verify_dwell_certificate",
]


# --------------------------------------------------------------------------- witnesses made of runs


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
            from auvform.quadsdp import sdp_certificate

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
    from auvform.quadsdp import sdp_certificate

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
