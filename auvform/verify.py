"""Independent re-check of a certificate file: exact rational arithmetic, or a rigorous float bound.

`verify_certificate` rebuilds every mode from the fleet's exact rational data (gains are
decimals, so every closed-loop matrix is rational) with its own builder, `mode_matrix`, written
from the loop equations (paper (7), (9), (17); docs/certificates.md, "The modes") and sharing no
code with `auvform.spectra` or the solver, so a bug in one is caught by the other (the tests
compare the two). It then proves, per record kind:

* ``quadratic``: P ≻ 0 and γ²P − AᵢᵀPAᵢ ≻ 0 for every mode Aᵢ, so ‖Aᵢ‖_P < γ;
* ``per-mode``: the same with Pᵢ, γᵢ per mode;
* ``dwell``: Pᵢ ≻ 0, γ²Pᵢ − AᵀPᵢA ≻ 0 for every mode A of topology i, and
  γ^{2τ}Pᵢ − ΠᵀPⱼΠ ≻ 0 for every product Π of τ modes of topology i and every j ≠ i;
* ``path-dependent`` (the age model of a delay, `auvform.pathcert`): P_d ≻ 0 per delay node
  and γ²P_d − AᵀP_{d'}A ≻ 0 for every mode A = (σ, d') with d' ≤ d + max_increase;
* ``exact-schur``: every root of det(zI − A) in |z| < γ (|z| < 1 without γ), on the exact
  characteristic polynomial: its roots isolated in arb balls, or where a ball straddles the
  circle, the Schur–Cohn recursion (fraction-free, in flint integers);
* ``witness`` (a rejection): the product Π of one period of the sequence has an eigenvalue with
  |λ| ≥ g^k (Schur–Cohn fails for radius g^k), and the sequence is a signal the fleet allows.

Positive definiteness is decided exactly (fraction-free LU of the integer-scaled matrix: the
pivots are its leading principal minors, Sylvester's criterion) up to `EXACT_MAX_DIMENSION`
(and `MAX_EXACT_BITS`), and above it by a rigorous floating-point test: an entrywise bound on the rounding error of
forming the matrix, then a Cholesky factorization of a shifted matrix with Demmel's backward
error bound (docs/certificates.md, "Rigorous floating point"). The floating-point numbers
reported beside a failure (‖A‖_P, λ_min) are estimates for the message only; verdicts come from
the exact or rigorous tests.

Finally the records must *cover* what the fleet needs (a fixed mode, a switched mode set, a
dwell time no longer than the fleet's), see `claims`.

Example
-------
>>> from fractions import Fraction as F
>>> from auvform.certificate import FleetData, TopologyData
>>> data = FleetData(1, (TopologyData("solo", (1,), ((0,),)),), F(1, 4), F(23, 25), F(1, 5),
...                  None, None)
>>> mode_matrix(data, "solo", None, None).tolist()
[[1, 1/5], [-1/20, 102/125]]
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

import auvform.verifysparse as vs
from auvform.certificate import (
    Certificate,
    CertificateRecord,
    FleetData,
    ModeRef,
    decimal_text,
    fleet_hash,
)
from auvform.exactcheck import (  # the exact and rigorous tests; the names re-exported here
    _charpoly,
    _f,
    _flint,
    _identity,
    _q,
    _rational,
    _to_float,
    exact_positive_definite,
    float_positive_definite,
    mode_matrix,
    roots_inside,
    schur_stable,
)
from auvform.exactcheck import _gam as _gam  # re-exported (auvform.switching, tests)
from auvform.exactcheck import _ldl_pivots as _ldl_pivots  # re-exported (tests)
from auvform.exactcheck import (
    float_positive_definite_arrays as float_positive_definite_arrays,  # re-exported
)
from auvform.pathcert import check_path_dependent, covers_age, signal_allowed

__all__ = [
    "EXACT_MAX_DIMENSION",
    "WITNESS_MAX_WORK",
    "Claim",
    "ModeCheck",
    "RecordCheck",
    "VerifyResult",
    "claims",
    "exact_positive_definite",
    "float_positive_definite",
    "mode_matrix",
    "result_document",
    "result_lines",
    "schur_stable",
    "verify_certificate",
]

EXACT_MAX_DIMENSION = 64
"""Largest matrix whose positive definiteness is decided in exact rational arithmetic."""
WITNESS_MAX_WORK = 10**8
"""Largest k·N³ of a witness product re-checked in exact arithmetic (its entries' sizes grow
with k: a long resonant cycle on a large lift would take hours)."""
MAX_EXACT_BITS = 2048
"""Largest entry (bits, integer form) decided exactly for a 24×24 matrix, scaled by 24/N; above
it the rigorous floating-point test runs."""
MAX_DWELL = 100_000
"""Longest dwell τ a dwell record may state."""
MAX_DIMENSION = 1200
"""Largest mode a record may be about (the largest lifted loop a fleet file allows)."""
MAX_SCHUR_DIMENSION = 200
"""Largest mode whose characteristic polynomial is computed exactly (exact-schur, witness)."""
MAX_WITNESS_LENGTH = 1000
"""Longest witness sequence."""
MAX_DWELL_PRODUCTS = 4096
"""Most products Π of τ modes a dwell record may require per topology."""


def _pd(c: Fraction, P: Any, Q: Any | None = None, Pi: Any | None = None) -> tuple[bool, str, str]:
    """c·P − ΠᵀQΠ ≻ 0 (or P ≻ 0 when Q is None): (holds, method, detail).

    Exact when the matrix is at most `EXACT_MAX_DIMENSION` wide and its integer form has entries
    of at most `MAX_EXACT_BITS`·24/N bits (long dwell products grow them); rigorous floating
    point otherwise.
    """
    flint = _flint()
    N = P.nrows()
    if N <= EXACT_MAX_DIMENSION:
        S = P * _q(c) if Q is None or Pi is None else P * _q(c) - Pi.transpose() * Q * Pi
        Z, q = S.numer_denom()
        bits = max(int(q).bit_length(), max(abs(int(x)).bit_length() for x in Z.entries()))
        if bits * N <= MAX_EXACT_BITS * 24:
            ok, k, piv = exact_positive_definite(S)
            detail = (
                "" if ok else f"LDLᵀ pivot {k + 1 if k is not None else '?'} is {_f(piv or 0):.3g}"
            )
            return ok, "exact", detail
    if Q is None or Pi is None:
        Q, Pi = flint.fmpq_mat(N, N), flint.fmpq_mat(N, N)
    if not _f(c) > 1e-250 or not math.isfinite(_f(c)):
        return False, "interval", "γ^(2τ) underflows floating point"
    ok, _lower = float_positive_definite(c, P, Q, Pi)
    return ok, "interval", "" if ok else "the rigorous floating-point bound is not positive"


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class ModeCheck:
    """One inequality of a record: which mode(s), whether it holds, by how much (estimate)."""

    label: str
    condition: str
    holds: bool
    method: str  # "exact" or "interval"
    estimate: float | None  # ‖A‖_P, (‖Π‖ P_i→P_j)^{1/τ} or ρ(A): floating point, for messages
    bound: float | None  # the stated γ (or 1)
    detail: str = ""

    @property
    def margin(self) -> float | None:
        """bound − estimate: how much room the inequality has (floating point, informative)."""
        if self.estimate is None or self.bound is None:
            return None
        return self.bound - self.estimate

    @property
    def message(self) -> str:
        s = f"{self.label}: {self.condition} does not hold"
        if self.detail:
            s += f" ({self.detail})"
        if self.estimate is not None and self.bound is not None:
            gap = self.estimate - self.bound
            s += (
                f"; estimate {self.estimate:.7f} exceeds the stated {self.bound:.7f} by {gap:.2e}"
                if gap > 0
                else f"; estimate {self.estimate:.7f} is within rounding of {self.bound:.7f}"
            )
        return s


@dataclass(frozen=True)
class RecordCheck:
    """A record's verdict."""

    index: int
    kind: str
    verified: bool
    checks: tuple[ModeCheck, ...]
    problem: str = ""  # why the record could not be checked at all

    @property
    def method(self) -> str:
        ms = {c.method for c in self.checks}
        return (
            "exact" if ms <= {"exact"} else ("interval" if ms == {"interval"} else "exact+interval")
        )


@dataclass(frozen=True)
class Claim:
    """What the fleet needs proven: stability of ``modes`` under ``switching``.

    ``switching``: "fixed" (one mode), "arbitrary" (any sequence of the modes) or "dwell"
    (topology changes at least ``dwell`` samples apart, delay changes arbitrary).
    """

    description: str
    modes: tuple[ModeRef, ...]
    switching: str
    dwell: int | None = None
    max_increase: int | None = None
    """The age model: the delay rises by at most this per sample (None: any jump)."""


@dataclass(frozen=True)
class VerifyResult:
    """The verdict on a certificate: verified, or the problems that stop it."""

    verified: bool
    hash_matches: bool
    records: tuple[RecordCheck, ...]
    claims: tuple[tuple[Claim, int | None], ...]  # (claim, index of the covering record)
    problems: tuple[str, ...]
    rate: Fraction | None
    verdict: str = "certified"  # what a verified certificate establishes: or "rejected"

    @property
    def method(self) -> str:
        ms = {r.method for r in self.records if r.checks}
        if not ms:
            return "none"
        return ms.pop() if len(ms) == 1 else "exact+interval"


# --------------------------------------------------------------------------- claims


def claims(data: FleetData) -> tuple[Claim, ...]:
    """What a certified verdict for this fleet asserts, as claims to cover."""
    tops = [t.name for t in data.topologies]
    if data.delay is None:
        if len(tops) == 1:
            return (Claim(f"topology {tops[0]}", (ModeRef(tops[0], None),), "fixed"),)
        modes = tuple(ModeRef(t, None) for t in tops)
        if data.dwell is not None:
            return (
                Claim(
                    f"switching among {len(tops)} topologies, dwell ≥ {data.dwell}",
                    modes,
                    "dwell",
                    data.dwell,
                ),
            )
        return (Claim(f"arbitrary switching among {len(tops)} topologies", modes, "arbitrary"),)
    lo, hi, varying = data.delay
    ds = range(lo, hi + 1)
    if varying:
        modes = tuple(ModeRef(t, d) for t in tops for d in ds)
        m = data.max_increase
        what = f"time-varying delay {lo}..{hi}" + (
            "" if m is None else f" (age model, max increase {m})"
        )
        if len(tops) == 1:
            return (Claim(f"{what} on {tops[0]}", modes, "arbitrary", None, m),)
        if data.dwell is not None:
            return (Claim(f"{what}, topology dwell ≥ {data.dwell}", modes, "dwell", data.dwell, m),)
        return (Claim(f"{what}, arbitrary topology switching", modes, "arbitrary", None, m),)
    out = []
    for d in ds:
        if len(tops) == 1:
            out.append(Claim(f"constant delay {d} on {tops[0]}", (ModeRef(tops[0], d),), "fixed"))
        else:
            modes = tuple(ModeRef(t, d) for t in tops)
            if data.dwell is not None:
                out.append(
                    Claim(f"constant delay {d}, dwell ≥ {data.dwell}", modes, "dwell", data.dwell)
                )
            else:
                out.append(Claim(f"constant delay {d}, arbitrary switching", modes, "arbitrary"))
    return tuple(out)


def _covers(rec: CertificateRecord, claim: Claim) -> bool:
    """Does a verified record prove the claim? (docs/certificates.md, "Coverage")."""
    have = set(rec.modes)
    need = set(claim.modes)
    if rec.kind in ("per-mode", "exact-schur", "enclosure"):
        return len(need) == 1 and need <= have
    if rec.kind == "components":  # every diagonal block's own record covers it (§4)
        return need <= have and all(_covers(sub, claim) for _, sub in rec.payload.parts)
    if not need <= have:
        return False
    if rec.kind == "quadratic":
        return True
    if rec.kind == "path-dependent":  # every topology sequence; the delay transitions it holds
        ds = [m.delay for m in need if m.delay is not None]
        if len(need) == 1 or not ds:
            return True  # one mode: its node's self-loop γ²P_d − AᵀP_dA ≻ 0
        return covers_age(rec.max_increase, claim.max_increase, min(ds), max(ds))
    # dwell: within one topology the common P_i covers arbitrary (delay) switching
    if len({m.topology for m in need}) == 1:
        return True
    return (
        claim.switching == "dwell"
        and rec.dwell is not None
        and claim.dwell is not None
        and (claim.dwell >= rec.dwell)
    )


def _admits(rec: CertificateRecord, claim: Claim) -> bool:
    """Is a witness's periodic sequence a switching signal the claim allows?"""
    if not set(rec.modes) <= set(claim.modes):
        return False
    delays = [m.delay for m in rec.modes if m.delay is not None]
    if len(delays) == len(rec.modes) and not signal_allowed(delays, claim.max_increase):
        return False  # the delay rises faster than the age model allows (cyclically)
    if claim.switching == "fixed":
        return len(set(rec.modes)) == 1
    if claim.switching == "arbitrary":
        return True
    tops = [m.topology for m in rec.modes]
    if len(set(tops)) == 1:
        return True
    # cyclic runs of one topology, repeated forever: each at least the dwell
    k = len(tops)
    start = next(i for i in range(k) if tops[i] != tops[i - 1])
    rot = tops[start:] + tops[:start]
    runs, length = [], 1
    for a, b in itertools.pairwise(rot):
        if a == b:
            length += 1
        else:
            runs.append(length)
            length = 1
    runs.append(length)
    return claim.dwell is not None and min(runs) >= claim.dwell


# --------------------------------------------------------------------------- verification


def _norm_estimate(A: Any, P: Any, Q: Any | None = None, power: int = 1) -> float | None:
    """(λ_max of (AᵀQA, P))^{1/(2 power)} in floating point: the P→Q gain, for messages."""
    import numpy as np

    try:
        Pf, Af = _to_float(P), _to_float(A)
        Qf = Pf if Q is None else _to_float(Q)
        with np.errstate(all="ignore"):  # an estimate for the message: inf/nan just say so
            L = np.linalg.cholesky(Pf)
            Li = np.linalg.inv(L)
            X = Li @ Af.T @ Qf @ Af @ Li.T
            lam = float(np.max(np.linalg.eigvalsh((X + X.T) / 2)))
        return float(max(lam, 0.0) ** (1.0 / (2 * power))) if math.isfinite(lam) else None
    except (np.linalg.LinAlgError, ValueError, OverflowError):
        return None


def _record_dimension(data: FleetData, rec: CertificateRecord) -> tuple[int, str | None]:
    """The lifted dimension N of ``rec``'s modes, and why the record cannot be checked against
    this fleet (``None`` when it can): unknown topologies, delays that do not fit the lift, sizes
    beyond the kind's limit, matrices of the wrong shape."""
    n = data.followers
    # the modes must exist in this fleet and fit the lift
    for m in rec.modes:
        if data.topology(m.topology) is None:
            return 0, f"names topology {m.topology!r}, which the fleet does not have"
        if (m.delay is None) != (data.delay is None):
            return 0, (
                f"mode {m.label} {'has' if m.delay is not None else 'lacks'} a delay, the fleet "
                f"{'has none' if data.delay is None else 'has one'}"
            )
        if m.delay is not None and (rec.d_max is None or m.delay > rec.d_max):
            return 0, f"mode {m.label} exceeds the lift d_max = {rec.d_max}"
    if data.delay is None and rec.d_max is not None:
        return 0, "a lift d_max for delay-free modes"
    if rec.kind in vs.STRUCTURAL or (rec.kind == "unreachable" and data.sparse):
        return 0, vs.structural_problem(data, rec, _OPS)  # about the graph: auvform.verifysparse
    N = 2 * n if data.delay is None else n * ((rec.d_max or 0) + 2)
    limit = MAX_SCHUR_DIMENSION if rec.kind in ("exact-schur", "witness") else MAX_DIMENSION
    if N > limit:
        return N, f"modes of {N}×{N} exceed this kind's limit {limit}"
    if rec.kind == "witness" and len(rec.modes) > MAX_WITNESS_LENGTH:
        return N, f"a witness longer than {MAX_WITNESS_LENGTH} modes"
    for M in rec.matrices:
        if M.shape != (N, N):
            return N, f"a matrix is {M.shape[0]}×{M.shape[1]}, the modes are {N}×{N}"
    return N, None


def _pd_check(checks: list[ModeCheck], label: str, P: Any) -> None:
    """Append the exact check P ≻ 0."""
    ok, method, detail = _pd(Fraction(1), P)
    checks.append(ModeCheck(label, "P ≻ 0", ok, method, None, None, detail))


def _decrease_check(
    checks: list[ModeCheck],
    label: str,
    A: Any,
    P: Any,
    g: Fraction,
    Q: Any | None = None,
    power: int = 1,
) -> None:
    """Append the exact check g^(2 power)·P − AᵀQA ≻ 0 (Q = P by default)."""
    c = g ** (2 * power)
    ok, method, detail = _pd(c, P, P if Q is None else Q, A)
    est = _norm_estimate(A, P, Q, power)
    cond = "γ²P − AᵀPA ≻ 0" if Q is None else f"γ^{2 * power}·P_i − ΠᵀP_jΠ ≻ 0"
    checks.append(ModeCheck(label, cond, ok, method, est, _f(g), detail))


def _check_exact_schur(data: FleetData, rec: CertificateRecord, checks: list[ModeCheck]) -> None:
    """Every mode's characteristic polynomial has its roots inside the stated radius."""
    import numpy as np

    radius = rec.gamma if rec.gamma is not None else Fraction(1)
    for m in rec.modes:
        # states E(k − j), j > d, are never read: the lift only adds zero roots
        A = mode_matrix(data, m.topology, m.delay, m.delay)
        cp = A.charpoly()
        ok = roots_inside(cp, radius)
        if ok is None:
            ok = schur_stable([Fraction(int(x.p), int(x.q)) for x in cp.coeffs()], radius)
        est: float | None
        try:
            est = float(np.max(np.abs(np.linalg.eigvals(_to_float(A)))))
        except (OverflowError, np.linalg.LinAlgError):
            est = None
        checks.append(
            ModeCheck(
                m.label,
                f"every root of det(zI − A) in |z| < {decimal_text(radius)}",
                ok,
                "exact",
                est,
                _f(radius),
                "" if ok else "Schur–Cohn fails",
            )
        )


def _check_lyapunov(data: FleetData, rec: CertificateRecord, checks: list[ModeCheck]) -> None:
    """A common quadratic (``quadratic``) or one P per mode (``per-mode``): P ≻ 0 and decrease."""
    Ps = [_rational(M) for M in rec.matrices]
    if rec.kind == "quadratic":
        _pd_check(checks, "P" if rec.scale is None else "P̂", Ps[0])
        for m in rec.modes:
            A = mode_matrix(data, m.topology, m.delay, rec.d_max)
            if rec.scale is not None:  # P = D P̂ D: ‖A‖_P = ‖D A D⁻¹‖_P̂, exactly
                A = _similar(A, rec.scale)
            _decrease_check(checks, m.label, A, Ps[0], rec.gammas[0])
    else:
        for m, P, g in zip(rec.modes, Ps, rec.gammas):
            _pd_check(checks, f"P of {m.label}", P)
            _decrease_check(
                checks, m.label, mode_matrix(data, m.topology, m.delay, rec.d_max), P, g
            )


def _similar(A: Any, exps: tuple[int, ...]) -> Any:
    """D A D⁻¹ with D = diag(2^e), exactly (row i times 2^e_i, column j times 2^−e_j)."""
    flint = _flint()
    n = A.nrows()
    if len(exps) != n:
        raise ValueError("scale has the wrong length")
    out = flint.fmpq_mat(n, n)
    for i in range(n):
        for j in range(n):
            x = A[i, j]
            if x != 0:
                out[i, j] = x * _q(Fraction(2) ** (exps[i] - exps[j]))
    return out


def _check_witness(data: FleetData, rec: CertificateRecord, N: int) -> ModeCheck:
    """The witness product Π of k modes has a root with |z| ≥ g^k (exactly)."""
    g = rec.gammas[0]
    k = len(rec.modes)
    Pi = _identity(N)
    for m in rec.modes:  # time order: the first mode acts first
        Pi = mode_matrix(data, m.topology, m.delay, rec.d_max) * Pi
    # ρ(Π) ≥ g^k ⇔ not every root of det(zI − Π) lies in |z| < g^k
    ok = not schur_stable(_charpoly(Pi), g**k)
    detail = ""
    if not ok:
        import numpy as np

        try:
            rho = float(np.max(np.abs(np.linalg.eigvals(_to_float(Pi)))))
            detail = f"ρ(Π)^(1/{k}) ≈ {rho ** (1 / k):.7f} is below the stated growth {_f(g):.7f}"
        except (OverflowError, np.linalg.LinAlgError):
            detail = f"ρ(Π)^(1/{k}) is below the stated growth {_f(g):.7f}"
    shown = ", ".join(m.label for m in rec.modes[:8]) + (", …" if k > 8 else "")
    return ModeCheck(
        f"sequence {shown}",
        f"a root of det(zI − Π) with |z| ≥ {decimal_text(g)}^{k}",
        ok,
        "exact",
        None,
        None,
        detail,
    )


def _check_dwell(
    data: FleetData, rec: CertificateRecord, N: int, checks: list[ModeCheck]
) -> str | None:
    """One P per topology: P ≻ 0, decrease within each topology, and after ``dwell`` samples in
    topology i the switch to j decreases P_j against P_i. Returns why the record is too large
    to check (``None`` when it was checked)."""
    tau = rec.dwell or 1
    g = rec.gammas[0]
    names = rec.topologies
    Pd = dict(zip(names, (_rational(M) for M in rec.matrices)))
    sets = {
        t: [mode_matrix(data, m.topology, m.delay, rec.d_max) for m in rec.modes if m.topology == t]
        for t in names
    }
    labels = {t: [m.label for m in rec.modes if m.topology == t] for t in names}
    for t in names:
        _pd_check(checks, f"P of {t}", Pd[t])
        for A, lab in zip(sets[t], labels[t]):
            _decrease_check(checks, lab, A, Pd[t], g)
    if tau > MAX_DWELL:
        return f"dwell {tau} exceeds {MAX_DWELL}"
    for i in names:
        count = len(sets[i]) ** tau if len(sets[i]) > 1 else 1
        if len(names) > 1 and count > MAX_DWELL_PRODUCTS:
            return (
                f"topology {i} has {count} products of {tau} modes (at most {MAX_DWELL_PRODUCTS})"
            )
        for seq in itertools.product(range(len(sets[i])), repeat=tau) if len(names) > 1 else ():
            if len(sets[i]) == 1:
                Pi = sets[i][0] ** tau  # repeated squaring
            else:
                Pi = _identity(N)
                for s in seq:  # time order: s_1 acts first
                    Pi = sets[i][s] * Pi
            for j in names:
                if j == i:
                    continue
                lab = f"{i}→{j} after {tau} samples" + (
                    "" if len(sets[i]) == 1 else f" ({', '.join(labels[i][s] for s in seq)})"
                )
                _decrease_check(checks, lab, Pi, Pd[i], g, Pd[j], tau)
    return None


def _check_path(data: FleetData, rec: CertificateRecord, checks: list[ModeCheck]) -> str | None:
    """One P_d per delay node (`auvform.pathcert`, which lists the inequalities from the
    record's modes and max_increase): P_d ≻ 0 and γ²P_d − AᵀP_{d'}A ≻ 0 for every mode
    A = (σ, d') with d' ≤ d + max_increase. Returns why it cannot be checked (None if it was)."""
    modes = [(m.topology, int(m.delay or 0)) for m in rec.modes]
    nodes = sorted({d for _t, d in modes})
    g = rec.gammas[0]
    got, problem = check_path_dependent(
        nodes,
        [_rational(M) for M in rec.matrices],
        g,
        modes,
        rec.max_increase or 0,
        lambda a: mode_matrix(data, modes[a][0], modes[a][1], rec.d_max),
        _pd,
    )
    for c in got:
        est = None if c.A is None else _norm_estimate(c.A, c.P, c.Q)
        checks.append(
            ModeCheck(
                c.label,
                c.condition,
                c.holds,
                c.method,
                est,
                None if c.A is None else float(g),
                c.detail,
            )
        )
    return problem


def _unreachable_followers(data: FleetData, topology: str) -> list[int]:
    """Followers (1-based) with no path of receive edges to a follower that hears the leader."""
    top = data.topology(topology)
    if top is None:  # pragma: no cover - checked by _record_dimension
        return []
    n = data.followers
    reached = {i for i in range(n) if top.leader_links[i]}
    frontier = list(reached)
    while frontier:  # i reaches the leader if it receives from a follower j that does
        j = frontier.pop()
        for i in range(n):
            if top.adjacency[i][j] and i not in reached:
                reached.add(i)
                frontier.append(i)
    return [i + 1 for i in range(n) if i not in reached]


def _check_unreachable(data: FleetData, rec: CertificateRecord, N: int) -> ModeCheck:
    """Some follower has no path to the leader, and the mode has the eigenvalue 1 exactly:
    det(A − I) = 0, so some error never decays (A v = v, v ≠ 0)."""
    m = rec.modes[0]
    lost = _unreachable_followers(data, m.topology)
    A = mode_matrix(data, m.topology, m.delay, rec.d_max)
    singular = (A - _identity(N)).det() == 0
    ok = bool(lost) and singular
    detail = ""
    if not lost:
        detail = "every follower has a path to the leader"
    elif not singular:  # pragma: no cover - M singular makes A − I singular (docs/theory.md)
        detail = "det(A − I) ≠ 0"
    shown = ", ".join(map(str, lost[:8])) + (", …" if len(lost) > 8 else "")
    return ModeCheck(
        m.label,
        f"followers {shown} cannot reach the leader and det(A − I) = 0"
        if lost
        else "det(A − I) = 0",
        ok,
        "exact",
        None,
        None,
        detail,
    )


def _check_record(data: FleetData, rec: CertificateRecord, index: int) -> RecordCheck:
    """Check one record exactly against ``data``: verified when it has checks and all hold."""
    N, problem = _record_dimension(data, rec)
    if problem is not None:
        return RecordCheck(index, rec.kind, False, (), problem)
    checks: list[ModeCheck] = []
    if rec.kind in vs.STRUCTURAL or (rec.kind == "unreachable" and data.sparse):
        found, problem = vs.check_structural(data, rec, _OPS)
        radius = _f(rec.gamma) if rec.gamma is not None and rec.kind != "block-witness" else None
        checks += [ModeCheck(lab, c, ok, how, None, radius, why) for lab, c, ok, how, why in found]
        if problem:
            return RecordCheck(index, rec.kind, False, tuple(checks), problem)
    elif rec.kind == "unreachable":
        checks.append(_check_unreachable(data, rec, N))
    elif rec.kind == "exact-schur":
        _check_exact_schur(data, rec, checks)
    elif rec.kind in ("quadratic", "per-mode"):
        _check_lyapunov(data, rec, checks)
    elif rec.kind == "witness":
        work = len(rec.modes) * N**3
        if work > WITNESS_MAX_WORK:
            return RecordCheck(
                index,
                rec.kind,
                False,
                (),
                f"the witness product of {len(rec.modes)} modes of dimension {N} is too large "
                f"to re-check in exact arithmetic ({len(rec.modes)}·N³ = {work:.1e}, at most "
                f"{WITNESS_MAX_WORK:.0e})",
            )
        checks.append(_check_witness(data, rec, N))
    elif rec.kind == "dwell":
        problem = _check_dwell(data, rec, N, checks)
        if problem is not None:
            return RecordCheck(index, rec.kind, False, tuple(checks), problem)
    elif rec.kind == "path-dependent":
        problem = _check_path(data, rec, checks)
        if problem is not None:
            return RecordCheck(index, rec.kind, False, tuple(checks), problem)
    verified = bool(checks) and all(c.holds for c in checks)
    return RecordCheck(index, rec.kind, verified, tuple(checks))


def _block_schur(data: FleetData, topology: str, radius: Fraction) -> bool:
    """Every root of the delay-free mode of ``topology`` inside |z| < radius (exact-schur)."""
    cp = mode_matrix(data, topology, None, None).charpoly()
    ok = roots_inside(cp, radius)
    return ok if ok is not None else schur_stable(_charpoly_of(cp), radius)


def _charpoly_of(cp: Any) -> list[Fraction]:
    return [Fraction(int(x.p), int(x.q)) for x in cp.coeffs()]


def _sub_record(data: FleetData, rec: CertificateRecord) -> tuple[bool, str]:
    rc = _check_record(data, rec, 0)
    why = rc.problem or next((c.message for c in rc.checks if not c.holds), "")
    return rc.verified, why


def _sub_witness(data: FleetData, rec: CertificateRecord) -> vs.Check:
    N, problem = _record_dimension(data, rec)
    if problem is not None:
        return ("witness on the block", "a root with |z| ≥ g^k", False, "exact", problem)
    c = _check_witness(data, rec, N)
    return (c.label + " (on the block)", c.condition, c.holds, c.method, c.detail)


SCHUR_80 = 3e6
"""Work units of deciding the roots of one 80-state mode's characteristic polynomial in the worst
case, the fraction-free Schur–Cohn recursion (about 1.2 s on this machine; the ball-arithmetic
isolation that usually decides first takes a tenth of that); it grows like N⁴ (degree N,
coefficients of O(N) bits)."""
MAX_VERIFY_WORK = 1.5e8
"""Largest estimated work of one verification (`verification_work`). A unit is one N³ term of
an exact product or positive-definiteness test (about 0.4 µs here), so the cap is about 60 s
of exact arithmetic at worst. A certificate above it is not verified ("too large to re-check")."""


def _record_work(rec: CertificateRecord, N: int, data: FleetData | None = None) -> float:
    """Estimated exact work of checking ``rec`` on modes of dimension N, counted before any is
    done: N³ per mode build, product and positive-definiteness test; `SCHUR_80`·(N/80)⁴ per
    Schur–Cohn test; a dwell product of τ modes τ N³ (1 + (τ/100)²): its entries grow τ-fold.
    The structural kinds (``enclosure``, ``components``, ``block-witness``, and ``unreachable``
    on a large fleet) are estimated from the fleet ``data``'s sizes by
    `auvform.verifysparse.work` (linear in the edges, plus their dense sub-records). A kind
    without an estimate raises ValueError, so a new kind cannot pass unestimated."""
    if rec.kind in vs.STRUCTURAL or (
        rec.kind == "unreachable" and data is not None and data.sparse
    ):
        if data is None:
            raise ValueError(f"a {rec.kind} record's work depends on the fleet data")
        return vs.work(data, rec, _OPS)
    cube = float(N) ** 3
    schur = SCHUR_80 * (N / 80.0) ** 4
    modes = len(rec.modes) if rec.kind == "witness" else len(set(rec.modes))
    if rec.kind in ("quadratic", "per-mode"):
        return (3 * modes + 1) * cube
    if rec.kind == "path-dependent":  # the inequalities of `auvform.pathcert.node_constraints`
        ds = sorted({int(m.delay or 0) for m in rec.modes})
        inc = rec.max_increase or 0
        ineq = sum(1 for d in ds for x in rec.modes if int(x.delay or 0) <= d + inc)
        return (modes + 3 * ineq + len(ds)) * cube
    if rec.kind == "exact-schur":
        return modes * (cube + schur)
    if rec.kind == "witness":
        return modes * 2 * cube + schur
    if rec.kind == "dwell":
        tau = rec.dwell or 1
        per_top: dict[str, int] = {}
        for m in rec.modes:
            per_top[m.topology] = per_top.get(m.topology, 0) + 1
        work = (3 * len(rec.modes) + len(per_top)) * cube
        if len(per_top) > 1:
            for count in per_top.values():
                products = count**tau if count > 1 and tau < 64 else (1 if count == 1 else math.inf)
                if products > MAX_DWELL_PRODUCTS:
                    return math.inf
                # entries of a product of τ modes are τ times as long, and multiplying and
                # testing them costs about the square of that (measured: 2.2 s for τ = 10⁴ on
                # 8 × 8 modes); τ multiplications per product, or log τ squarings of one mode
                grow = 1.0 + (tau / 100.0) ** 2
                steps = tau if count > 1 else 1
                work += products * cube * grow * (steps + 3 * (len(per_top) - 1))
        return work
    if rec.kind == "unreachable":
        return cube  # one mode and one determinant
    raise ValueError(f"no work estimate for record kind {rec.kind!r}")


_OPS = vs.Ops(
    _block_schur,
    _sub_record,
    _sub_witness,
    lambda rec, N: _record_work(rec, N),
    (MAX_SCHUR_DIMENSION, MAX_WITNESS_LENGTH),
)


def verification_work(cert: Certificate, fleet: FleetData | None = None) -> float:
    """Estimated work of `verify_certificate` (units of `MAX_VERIFY_WORK`), from the records'
    kinds, mode counts, dimensions, dwell times and witness lengths alone; identical records
    are checked once. inf for a record whose size is outside every limit."""
    data = cert.fleet if fleet is None else fleet
    seen: set[CertificateRecord] = set()
    total = 0.0
    for rec in cert.records:
        if rec in seen:
            continue
        seen.add(rec)
        N, problem = _record_dimension(data, rec)
        if problem is not None:
            continue  # refused without work
        total += _record_work(rec, N, data)
    return total * _bits_factor(data)


def _bits_factor(data: FleetData) -> float:
    """How much longer exact arithmetic takes on this fleet's gains than on gains of at most 64
    bits (numerators and denominators of α, β and T together), which `_record_work` assumes:
    every entry of a mode is a polynomial in them, and multiplying b-bit integers costs about b²
    (a T of 10⁻⁴⁰⁰ has a 1,329-bit denominator: 430×)."""
    bits = sum(
        abs(x.numerator).bit_length() + x.denominator.bit_length()
        for x in (data.alpha, data.beta, data.T)
    )
    return max(1.0, bits / 64.0) ** 2


def verify_certificate(
    cert: Certificate, fleet: FleetData | None = None, *, check_hash: bool = True
) -> VerifyResult:
    """Verify ``cert`` against ``fleet`` (default: the fleet data stored in the certificate).

    Verified means: the fleet's hash matches (unless ``check_hash`` is False), every record's
    inequalities hold exactly (or by the rigorous floating-point test above
    `EXACT_MAX_DIMENSION`), every stated rate is below 1, and the records cover every claim of
    `claims`.
    """
    problems: list[str] = []
    own = fleet_hash(cert.fleet)
    if own != cert.fleet_hash:
        problems.append(
            "the certificate's own fleet data does not match its fleet_hash (edited after writing?)"
        )
    data = cert.fleet if fleet is None else fleet
    hash_ok = fleet_hash(data) == cert.fleet_hash
    if not hash_ok and fleet is not None and check_hash:
        problems.append(
            f"made for a different fleet: the file hashes to {fleet_hash(data)[:19]}…, the "
            f"certificate is for {cert.fleet_hash[:19]}… (topologies, gains, delay or dwell changed)"
        )
        return VerifyResult(False, False, (), (), tuple(problems), None)
    work = verification_work(cert, data)
    if work > MAX_VERIFY_WORK:
        problems.append(
            f"too large to re-check: its records would take about {work:.1e} work units of "
            f"exact arithmetic (at most {MAX_VERIFY_WORK:.1e})"
        )
        return VerifyResult(False, hash_ok, (), (), tuple(problems), None, cert.verdict)
    done: dict[CertificateRecord, RecordCheck] = {}
    checked = []
    for i, r in enumerate(cert.records):  # a record repeated verbatim is checked once
        if r not in done:
            done[r] = _check_record(data, r, i)
        checked.append(replace(done[r], index=i))
    recs = tuple(checked)
    if cert.verdict == "rejected":
        return _verify_rejection(cert, data, recs, problems, hash_ok)
    for rc, rec in zip(recs, cert.records):
        if rc.problem:
            problems.append(f"record {rc.index} ({rc.kind}): {rc.problem}")
        for c in rc.checks:
            if not c.holds:
                problems.append(f"record {rc.index} ({rc.kind}): {c.message}")
        if rec.gamma is not None and not rec.gamma < 1:
            problems.append(
                f"record {rc.index} ({rc.kind}): the stated rate {decimal_text(rec.gamma)} is not below 1"
            )
    covered: list[tuple[Claim, int | None]] = []
    rates: list[Fraction | None] = []
    for cl in claims(data):
        idx = [
            i
            for i, (rc, rec) in enumerate(zip(recs, cert.records))
            if rc.verified and _covers(rec, cl)
        ]
        if not idx:
            covered.append((cl, None))
            problems.append(f"nothing in the certificate proves {cl.description}")
            continue

        def rate_of(i: int) -> Fraction:
            g = cert.records[i].gamma
            return Fraction(1) if g is None else g

        best = min(idx, key=rate_of)
        covered.append((cl, best))
        rates.append(cert.records[best].gamma)
    rate = (
        None
        if not rates or any(r is None for r in rates)
        else max(r for r in rates if r is not None)
    )
    return VerifyResult(not problems, hash_ok, recs, tuple(covered), tuple(problems), rate)


def _verify_rejection(
    cert: Certificate,
    data: FleetData,
    recs: tuple[RecordCheck, ...],
    problems: list[str],
    hash_ok: bool,
) -> VerifyResult:
    """A witness certificate: the growth is proven and the sequence is one the fleet allows.

    ρ(Π) ≥ g^k for the product Π of one period means an eigenvector of Π grows by at least
    g^k per period under the repeated sequence: for g > 1 the loop diverges, for g = 1 it does
    not converge. Either way the claim it is admissible for is false.
    """
    rc, rec = recs[0], cert.records[0]
    if rc.problem:
        problems.append(f"record 0 ({rec.kind}): {rc.problem}")
    for c in rc.checks:
        if not c.holds:
            problems.append(f"record 0 ({rec.kind}): {c.message}")
    if rec.kind != "unreachable" and not (rec.gamma is not None and rec.gamma > 1):
        problems.append(f"record 0 ({rec.kind}): a witness must claim a growth above 1 per step")
    disproved = [(cl, 0) for cl in claims(data) if _admits(rec, cl)]
    if not disproved:
        problems.append("the witness sequence is not a switching signal this fleet allows")
    return VerifyResult(
        not problems and rc.verified,
        hash_ok,
        recs,
        tuple((cl, i) for cl, i in disproved),
        tuple(problems),
        cert.rate,
        "rejected",
    )


# --------------------------------------------------------------------------- reporting


def result_document(vr: VerifyResult) -> dict[str, Any]:
    """The result as JSON-able data (`auvform verify --format json`)."""
    return {
        "verified": vr.verified,
        "verdict": vr.verdict,
        "hash_matches": vr.hash_matches,
        "method": vr.method,
        "rate": None if vr.rate is None else decimal_text(vr.rate),
        ("disproves" if vr.verdict == "rejected" else "proves"): [
            {"claim": c.description, "record": i} for c, i in vr.claims if i is not None
        ],
        "problems": list(vr.problems),
        "records": [
            {
                "index": r.index,
                "kind": r.kind,
                "verified": r.verified,
                "method": r.method,
                "problem": r.problem or None,
                "checks": [
                    {
                        "mode": c.label,
                        "condition": c.condition,
                        "holds": c.holds,
                        "method": c.method,
                        "estimate": c.estimate,
                        "bound": c.bound,
                        "margin": c.margin,
                    }
                    for c in r.checks
                ],
            }
            for r in vr.records
        ],
    }


def result_lines(vr: VerifyResult) -> list[str]:
    """The result as plain text lines (unescaped: names come from the file)."""
    rejection = vr.verdict == "rejected"
    lines = [
        f"record {r.index} {r.kind}: {sum(c.holds for c in r.checks)} of {len(r.checks)} "
        f"inequalities hold ({r.method})"
        for r in vr.records
    ]
    what = "disproves" if rejection else "proves"
    lines += [f"{what}: {c.description} (record {i})" for c, i in vr.claims if i is not None]
    if vr.rate is not None and vr.verified:
        rate = decimal_text(vr.rate)
        if rejection and vr.rate == 1:
            lines.append("growth: some error never decays (an eigenvalue 1)")
        else:
            lines.append(
                f"growth: some ‖x(k)‖ ≥ c·{rate}^k" if rejection else f"rate: ‖x(k)‖ ≤ C·{rate}^k"
            )
    lines += [f"- {p}" for p in vr.problems]
    return lines
