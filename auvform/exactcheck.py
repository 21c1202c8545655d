"""Exact and rigorous tests behind `auvform.verify`: the modes, positive definiteness, Schur.

The building blocks `auvform.verify.verify_certificate` proves a record with (re-exported
there, where the docs and tests name them):

* `mode_matrix`: a closed-loop mode rebuilt from the fleet's exact rational data (paper (7),
  (9), (17); docs/certificates.md, "The modes"), sharing no code with `auvform.spectra`;
* `exact_positive_definite`: fraction-free LDLᵀ of the integer-scaled matrix (its pivots are
  the leading principal minors: Sylvester's criterion);
* `float_positive_definite`, `float_positive_definite_arrays`: the rigorous floating-point
  test (an entrywise bound on the rounding error of forming the matrix, then Cholesky of a
  shifted matrix with Demmel's backward error bound; docs/certificates.md, "Rigorous floating
  point");
* `schur_stable`: the Schur–Cohn recursion, fraction-free in flint integers;
  `roots_inside`: the roots isolated in arb balls (None where a ball straddles the circle).

Pure functions of their arguments; this module imports nothing of `auvform.verify`.

Example
-------
>>> from fractions import Fraction as F
>>> schur_stable([F(-1, 4), F(0), F(1)])   # z² − 1/4: roots ±1/2
True
>>> schur_stable([F(-1, 4), F(0), F(1)], radius=F(1, 2))
False
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from auvform.certificate import FleetData, RationalMatrix

__all__ = [
    "ISOLATION_MAX_PRECISION",
    "exact_positive_definite",
    "float_positive_definite",
    "float_positive_definite_arrays",
    "mode_matrix",
    "roots_inside",
    "schur_stable",
]


def _f(x: Fraction | int) -> float:
    """``float(x)`` for messages and comparisons, ±inf instead of OverflowError (a record may
    state γ = 10⁴⁰⁰, a pivot may be 2⁸⁰⁰)."""
    try:
        return float(x)
    except OverflowError:
        return math.inf if x > 0 else -math.inf


def _flint() -> Any:
    try:
        import flint
    except ImportError as exc:  # pragma: no cover - a base dependency
        raise RuntimeError("auvform verify needs python-flint (pip install python-flint)") from exc
    return flint


# --------------------------------------------------------------------------- the modes


def _q(x: Fraction | int) -> Any:
    f = Fraction(x)
    return _flint().fmpq(f.numerator, f.denominator)


def mode_matrix(data: FleetData, topology: str, delay: int | None, d_max: int | None) -> Any:
    """The closed-loop matrix of one mode as an exact ``flint.fmpq_mat``.

    Delay-free (``delay`` None): state [E, F], E(k+1) = E + T F,
    F(k+1) = F − αT M E − βT M F with M = B + D − A: P of (10).

    Delay d ≤ d_max (controller (17), design of docs/certificates.md): the reduced state
    r(k) = [E(k), F(k), E(k−1), …, E(k−d_max)] and, with K = B + D,
    F(k+1) = F(k) + T[−αK E(k) − βK F(k) + αA E(k−d) + (βA + αdTK) F(k−d)],
    where a past velocity error is read off the positions, F(k−j) = (E(k−j+1) − E(k−j))/T for
    j ≥ 1 (because E(k+1) = E(k) + T F(k)). The shift rows carry E(k−j) to E(k+1−j).

    Raises
    ------
    KeyError
        If the fleet has no topology of that name.
    ValueError
        If the delay and the lift do not fit (d > d_max, or a delay without a lift).
    """
    flint = _flint()
    top = data.topology(topology)
    if top is None:
        raise KeyError(topology)
    n = data.followers
    alpha, beta, T = data.alpha, data.beta, data.T
    if delay is None:
        lags, d = 0, 0
    else:
        if d_max is None or not 0 <= delay <= d_max:
            raise ValueError(f"delay {delay} does not fit the lift d_max = {d_max}")
        lags, d = d_max, delay
    blocks = lags + 2  # 0: E(k), 1: F(k), j + 1: E(k − j)
    N = n * blocks

    # each signal is a combination of state blocks: {block: coefficient}
    def pos(j: int) -> dict[int, Fraction]:  # E(k − j)
        return {0 if j == 0 else j + 1: Fraction(1)}

    def vel(j: int) -> dict[int, Fraction]:  # F(k − j)
        if j == 0:
            return {1: Fraction(1)}
        out: dict[int, Fraction] = {}
        for b, c in ((0 if j == 1 else j, 1 / T), (j + 1, -1 / T)):
            out[b] = out.get(b, Fraction(0)) + c
        return out

    # n × n gains as sparse {(i, k): coefficient}: K is diagonal and A has one entry per edge
    Gain = dict[tuple[int, int], Fraction]
    adj: Gain = {
        (i, k): Fraction(top.adjacency[i][k])
        for i in range(n)
        for k in range(n)
        if top.adjacency[i][k]
    }
    kdeg = [Fraction(top.leader_links[i] + sum(top.adjacency[i])) for i in range(n)]
    R: dict[tuple[int, int], Fraction] = {}

    def add(row_block: int, gain: Gain, signal: dict[int, Fraction]) -> None:
        for b, c in signal.items():
            for (i, k), g in gain.items():
                key = (row_block * n + i, b * n + k)
                R[key] = R.get(key, Fraction(0)) + c * g

    ident: Gain = {(i, i): Fraction(1) for i in range(n)}
    K: Gain = {(i, i): kdeg[i] for i in range(n) if kdeg[i]}

    def lin(*terms: tuple[Fraction, Gain]) -> Gain:
        out: Gain = {}
        for c, X in terms:
            for key, x in X.items():
                out[key] = out.get(key, Fraction(0)) + c * x
        return {key: x for key, x in out.items() if x}

    # E(k+1) = E(k) + T F(k)
    add(0, ident, pos(0))
    add(0, lin((T, ident)), vel(0))
    # F(k+1)
    add(1, ident, vel(0))
    add(1, lin((-alpha * T, K)), pos(0))
    add(1, lin((-beta * T, K)), vel(0))
    add(1, lin((alpha * T, adj)), pos(d))
    add(1, lin((T * beta, adj), (T * alpha * d * T, K)), vel(d))
    # shift register: E((k+1) − j) = E(k − (j − 1))
    for j in range(1, lags + 1):
        add(j + 1, ident, pos(j - 1))
    out = flint.fmpq_mat(N, N)
    for (r, c), x in R.items():
        if x:
            out[r, c] = flint.fmpq(x.numerator, x.denominator)
    return out


def _identity(N: int) -> Any:
    I = _flint().fmpq_mat(N, N)
    for r in range(N):
        I[r, r] = 1
    return I


def _rational(M: RationalMatrix) -> Any:
    flint = _flint()
    num = flint.fmpz_mat([list(r) for r in M.rows])
    S = flint.fmpq_mat(num) / M.denominator
    return (S + S.transpose()) / 2  # the quadratic form xᵀPx only sees the symmetric part


# --------------------------------------------------------------------------- positive definiteness


def _ldl_pivots(S: Any) -> tuple[bool, int | None, Fraction | None]:
    """Symmetric Gaussian elimination without pivoting in fmpq (slow path, exact)."""
    n = S.nrows()
    a = [[S[i, j] for j in range(n)] for i in range(n)]
    for k in range(n):
        p = a[k][k]
        if p <= 0:
            return False, k, Fraction(int(p.p), int(p.q))
        for i in range(k + 1, n):
            f = a[i][k] / p
            if f != 0:
                for j in range(k + 1, n):
                    a[i][j] -= f * a[k][j]
    return True, None, None


def exact_positive_definite(S: Any) -> tuple[bool, int | None, Fraction | None]:
    """Decide S ≻ 0 exactly for a symmetric ``fmpq_mat``: (holds, first bad pivot, its value).

    S = Z / q with Z integer; the fraction-free LU of Z without row exchanges has the leading
    principal minors Δ₁, …, Δ_N of Z on its diagonal, and S ≻ 0 ⇔ every Δ_k > 0 (Sylvester).
    If flint exchanged rows (a zero leading minor), the exact elimination decides instead.
    The returned value is the LDLᵀ pivot Δ_k / Δ_{k−1} of S.
    """
    n = S.nrows()
    if n == 0:
        return True, None, None
    Z, q = S.numer_denom()
    Pm, _L, _D, U = Z.fflu()
    if not Pm.is_one():
        return _ldl_pivots(S)
    prev = 1
    for k in range(n):
        m = int(U[k, k])
        if m <= 0:
            return False, k, Fraction(m, prev) / int(q)
        prev = m
    return True, None, None


_U = 2.0**-53  # unit roundoff of IEEE binary64, round to nearest


def _gam(k: int) -> float:
    """γ_k = k u / (1 − k u), padded upward for the rounding of this very expression."""
    return k * _U / (1.0 - k * _U) * (1.0 + 4.0 * _U)


def _to_float(S: Any) -> Any:
    """Correctly rounded float copy of an fmpq_mat (Python's int / int division is)."""
    import numpy as np

    n, m = S.nrows(), S.ncols()
    return np.array(
        [[int(S[i, j].p) / int(S[i, j].q) for j in range(m)] for i in range(n)], dtype=float
    )


def float_positive_definite(c: Fraction, P: Any, Q: Any, Pi: Any) -> tuple[bool, float]:
    """Rigorous test of S = c·P − ΠᵀQΠ ≻ 0 in IEEE double precision (P, Q symmetric fmpq_mat).

    1. Round the inputs (correctly), form Ŝ = fl(c̃P̃ − Π̃ᵀ(Q̃Π̃)) and the entrywise bound
       |S − Ŝ| ≤ E = 2γ_{2N+8}(|Π̃|ᵀ|Q̃||Π̃| + c̃|P̃| + |Ŝ|) (standard bounds for rounded inputs and
       dot products, Higham 2002 §3.5; the factor 2 covers the O(u²) terms and E's own rounding),
       so λ_min(S) ≥ λ_min(Ŝ) − ‖E‖_∞.
    2. Shift: H = fl(Ŝ − sI). If floating-point Cholesky of H completes, RᵀR = H + ΔH with
       |ΔH| ≤ γ_{N+1}|Rᵀ||R| (Demmel; Higham Thm 10.3), so ‖ΔH‖₂ ≤ γ_{N+1}‖R‖_F² and
       ‖R‖_F² = tr(H + ΔH) ≤ tr(H)/(1 − γ_{N+1}); hence λ_min(H) ≥ −γ_{N+1}tr(H)/(1 − γ_{N+1}).
    3. λ_min(S) ≥ s − γ_{N+1}tr(H)/(1 − γ_{N+1}) − u·max|H_ii| − ‖E‖_∞ − (underflow) > 0.

    Assumes IEEE binary64 with round to nearest and conventional (not Strassen) BLAS.
    Returns (proved, the lower bound on λ_min(S)).
    """
    try:
        Pf, Qf, Af = _to_float(P), _to_float(Q), _to_float(Pi)
    except OverflowError:
        return False, -math.inf
    return float_positive_definite_arrays(c.numerator / c.denominator, Pf, Qf, Af)


def float_positive_definite_arrays(
    cf: float, Pf: Any, Qf: Any, Af: Any, rel_error: float = 0.0
) -> tuple[bool, float]:
    """`float_positive_definite` for inputs that are already floats (exact as given): a rigorous
    proof that cf·P − AᵀQA ≻ 0 for these very numbers (used by `auvform.switching` too).

    With ``rel_error`` = r the proof covers every A' with |A' − A| ≤ r|A| entrywise (the true
    rational mode of which A is the floating-point build): |A'ᵀQA' − AᵀQA| ≤ (2r + r²)|A|ᵀ|Q||A|
    is added to the entrywise error bound E.

    ``Af`` may be a scipy sparse matrix: its products skip zero terms, so every dot product has
    at most as many terms as the dense one and the same bounds hold."""
    import numpy as np
    import scipy.sparse as sp

    a_data = Af.data if sp.issparse(Af) else Af  # type: ignore[attr-defined]
    if not (np.all(np.isfinite(Pf)) and np.all(np.isfinite(Qf)) and np.all(np.isfinite(a_data))):
        return False, -math.inf
    with np.errstate(all="ignore"):  # an overflow makes a bound non-finite: not proved
        return _float_pd_arrays(cf, Pf, Qf, Af, rel_error)


def _float_pd_arrays(cf: float, Pf: Any, Qf: Any, Af: Any, rel_error: float) -> tuple[bool, float]:
    import numpy as np

    N = Pf.shape[0]
    absA = abs(Af)
    QA = (Af.T @ Qf.T).T  # Q A, as (Aᵀ Qᵀ)ᵀ so that a sparse A is on the left
    S = cf * Pf - np.asarray(Af.T @ QA)
    S = (S + S.T) / 2.0  # symmetrizing: each entry moves by at most u|Ŝ|, inside E's |Ŝ| term
    AQA = np.asarray(absA.T @ (absA.T @ np.abs(Qf).T).T)
    E = 2.0 * _gam(2 * N + 8) * (AQA + abs(cf) * np.abs(Pf) + np.abs(S))
    if rel_error:
        E = E + (2.0 * rel_error + rel_error * rel_error) * AQA * (1.0 + _gam(2 * N + 8))
    e_inf = float(np.max(np.sum(E, axis=1))) * (1.0 + _gam(N + 1))
    g1 = _gam(N + 1)
    tr_guess = float(np.sum(np.abs(np.diag(S))))
    shift = 2.0 * (e_inf + g1 * tr_guess / (1.0 - g1)) + N * 2.0**-1000
    H = S - shift * np.eye(N)
    try:
        np.linalg.cholesky(H)
    except np.linalg.LinAlgError:
        return False, -math.inf
    trH = float(np.sum(np.diag(H))) * (1.0 + _gam(N + 1))
    diag_err = _U * float(np.max(np.abs(np.diag(H)))) * (1.0 + 2 * _U)
    underflow = 4.0 * N * (2 * N + 2) * 2.0**-1074 * 2.0**30  # generous: Demmel's η terms
    lower = shift * (1.0 - 2 * _U) - (g1 * trH / (1.0 - g1) + diag_err + e_inf) * (1.0 + 8 * _U)
    lower -= underflow
    return bool(math.isfinite(lower) and lower > 0.0), lower


# --------------------------------------------------------------------------- Schur–Cohn


def schur_stable(coeffs: Sequence[Fraction], radius: Fraction = Fraction(1)) -> bool:
    """Every root of the real polynomial (coefficients lowest degree first) in |z| < radius.

    With q(z) = p(radius · z) (coefficient c_k radius^k): Schur–Cohn on q, |q_0| < |q_N| and
    (q_N q(z) − q_0 q*(z)) / z Schur stable, where q*(z) = z^N q(1/z). Fraction-free, in flint
    integers: q is scaled to integer coefficients (D·c_k·a^k·b^(N−k) for radius a/b and D the
    common denominator of the c_k), and each new polynomial (its constant term cancels, so it is
    divisible by z) is divided by its positive content, which changes neither its roots nor the
    inequalities. Exact either way.
    """
    flint = _flint()
    c = [Fraction(x) for x in coeffs]
    while c and c[-1] == 0:
        c.pop()
    r = Fraction(radius)
    if not c or r <= 0:
        return False
    N = len(c) - 1
    D = math.lcm(*(x.denominator for x in c))
    a, b = r.numerator, r.denominator
    q = flint.fmpz_poly(
        [x.numerator * (D // x.denominator) * a**k * b ** (N - k) for k, x in enumerate(c)]
    )
    while q.degree() > 0:
        cs = q.coeffs()
        lead, const = cs[-1], cs[0]
        if abs(const) >= abs(lead):
            return False
        q = (lead * q - const * flint.fmpz_poly(cs[::-1])).right_shift(1)  # divisible by z
        g = abs(q.content())
        if g > 1:
            q = q // g
    return True


def _charpoly(A: Any) -> list[Fraction]:
    p = A.charpoly()  # det(zI − A) as fmpq_poly
    return [Fraction(int(x.p), int(x.q)) for x in p.coeffs()]


ISOLATION_MAX_PRECISION = 1024
"""Most bits of working precision the root isolation of `roots_inside` may use. Roots that only
more bits would separate (a fleet whose gains put them within 2⁻¹⁰²⁴ of one another, as a period
T of 10⁻⁴⁰⁰ does) are left to the Schur–Cohn recursion, whose cost `_record_work` bounds."""


def roots_inside(p: Any, radius: Fraction = Fraction(1)) -> bool | None:
    """Every root of the flint ``fmpq_poly`` p in |z| < radius, decided by isolation; None when
    a root's ball straddles the circle, or the roots cannot be isolated within
    `ISOLATION_MAX_PRECISION` bits (then `schur_stable` decides).

    The squarefree factors of p (exact, over the integers) have the same roots as p; arb
    isolates every root of each factor in a ball holding exactly one root
    (``acb_poly.roots``, which raises when it cannot within the precision cap); ball
    comparisons are True only when certain. A DAG's 80-state mode has 8 distinct roots:
    microseconds, where the Schur–Cohn recursion on the degree-80 polynomial takes a second.

    Examples
    --------
    >>> import flint
    >>> roots_inside(flint.fmpq_poly([-1, 0, 4]))      # 4z² − 1: roots ±1/2
    True
    >>> roots_inside(flint.fmpq_poly([-8, 0, 0, 1]))   # z³ − 8: roots of modulus 2
    False
    >>> roots_inside(flint.fmpq_poly([-1, 0, 0, 1])) is None   # z³ − 1: on the circle
    True
    """
    flint = _flint()
    if p.degree() < 1:
        return bool(p.degree() == 0)  # a nonzero constant has no roots
    R = flint.arb(flint.fmpq(Fraction(radius).numerator, Fraction(radius).denominator))
    _content, factors = p.numer().factor_squarefree()  # p = numer / denom, same roots
    moduli = []
    for f, _mult in factors:
        if f.degree() < 1:
            continue
        try:
            roots = flint.acb_poly(f).roots(maxprec=ISOLATION_MAX_PRECISION)
        except ValueError:  # not isolated within the cap: Schur–Cohn decides
            return None
        moduli += [abs(z) for z in roots]
    if all(m < R for m in moduli):
        return True
    if any(m >= R for m in moduli):
        return False
    return None
