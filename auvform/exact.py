"""Schur stability decided in exact rational arithmetic: the last word for one fixed mode.

Floating-point certificates fail where the loop is nearly marginal *and* badly conditioned
(a Jordan block of B + L, e.g. a chain of followers, with ρ within 10⁻⁵ of 1): a Lyapunov
function then has a condition number near 10¹², beyond what its rounding margin can vouch for.
There auvform builds the mode's matrix from the gains as written (decimals, as Fractions),
computes its characteristic polynomial exactly (`charpoly`: python-flint's ``fmpq_mat.charpoly``,
returned as Fractions; `berkowitz_charpoly`, the division-free algorithm in plain Fractions, is
the independent reference the tests compare it with — the characteristic polynomial is unique, so
the two agree coefficient for coefficient) and decides whether every root lies strictly inside the
unit circle with the Schur–Cohn recursion in `fractions.Fraction`. No rounding is involved, so
the answer is a proof either way. The Fraction recursion is used for small modes (N ≤ 24).

Above that, python-flint does the same exactly and much faster (`integer_charpoly`: flint's
charpoly of the integer matrix den·A, whose roots are den times A's; `schur_stable_integer`:
the same Schur–Cohn recursion, fraction-free, each step divided by its content), up to
`FLINT_MAX_DIMENSION`. `root_modulus_bounds` adds certified root enclosures (arb's isolation
of every root, `fmpq_poly.complex_roots`): a lower bound above 1 on a root's modulus proves
growth, not only the absence of decay.

Example
-------
>>> from fractions import Fraction as F
>>> schur_stable(charpoly([[F(1, 2), F(1)], [F(0), F(-1, 3)]]))
True
>>> schur_stable([F(1), F(0), F(-1)])  # z² − 1: roots on the unit circle
False
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from auvform.spectra import reduced_delay_matrix
from auvform.topology import Topology

__all__ = [
    "EXACT_MAX_DIMENSION",
    "FLINT_MAX_DIMENSION",
    "ExactRoots",
    "berkowitz_charpoly",
    "charpoly",
    "exact_mode_roots",
    "exact_mode_stable",
    "integer_charpoly",
    "root_modulus_bounds",
    "schur_stable",
    "schur_stable_integer",
]

EXACT_MAX_DIMENSION = 24
"""Largest matrix whose characteristic polynomial is taken in `fractions.Fraction` (Berkowitz)."""
FLINT_MAX_DIMENSION = 160
"""Largest matrix decided exactly with python-flint (its charpoly costs about 0.7 s at 160)."""


def charpoly(A: Sequence[Sequence[Fraction]]) -> list[Fraction]:
    """Coefficients of det(zI − A), highest degree first, exact (python-flint's charpoly).

    The same rationals as `berkowitz_charpoly` (the polynomial is unique), about twenty times
    faster on Example 3's 12 × 12 blocks; entries may be Fractions, ints or exact decimals' strings
    of them (anything `fractions.Fraction` takes exactly).
    """
    import flint

    n = len(A)
    if n == 0:
        return [Fraction(1)]
    entries = [Fraction(x) for row in A for x in row]
    if len(entries) != n * n:
        raise ValueError("charpoly: the matrix is not square")
    F = flint.fmpq_mat(n, n, [flint.fmpq(x.numerator, x.denominator) for x in entries])
    c = F.charpoly().coeffs()  # lowest degree first, monic
    return [Fraction(int(x.p), int(x.q)) for x in reversed(c)]


def berkowitz_charpoly(A: Sequence[Sequence[Fraction]]) -> list[Fraction]:
    """Coefficients of det(zI − A), highest degree first (Berkowitz, no divisions, in Fractions).

    The reference `charpoly` is tested against: O(N⁴) rational operations, no library.
    """
    n = len(A)
    if n == 0:
        return [Fraction(1)]
    p = [Fraction(1), -Fraction(A[0][0])]
    for k in range(1, n):
        row = [Fraction(A[k][i]) for i in range(k)]
        col = [Fraction(A[i][k]) for i in range(k)]
        a = Fraction(A[k][k])
        # first column of the Toeplitz factor: 1, −a, −R C, −R A_k C, …, −R A_k^(k−1) C
        t = [Fraction(1), -a]
        v = col
        for _ in range(k):
            t.append(-sum((row[i] * v[i] for i in range(k)), Fraction(0)))
            v = [sum((Fraction(A[i][j]) * v[j] for j in range(k)), Fraction(0)) for i in range(k)]
        p = [
            sum((t[i - j] * p[j] for j in range(min(i, k) + 1) if 0 <= i - j < len(t)), Fraction(0))
            for i in range(k + 2)
        ]
    return p


def schur_stable(coeffs: Sequence[Fraction]) -> bool:
    """Every root of the real polynomial (highest degree first) strictly inside the unit circle.

    Schur–Cohn: with p of degree N, leading a_N and constant a_0, p is Schur stable iff
    |a_0| < |a_N| and (a_N p(z) − a_0 p*(z)) / z is, where p*(z) = z^N p(1/z).
    """
    c = [Fraction(x) for x in coeffs]
    while c and c[0] == 0:
        c.pop(0)
    if not c:
        return False
    while len(c) > 1:
        lead, const = c[0], c[-1]
        if abs(const) >= abs(lead):
            return False
        rev = c[::-1]
        c = [lead * c[i] - const * rev[i] for i in range(len(c) - 1)]
        c = [x / c[0] for x in c]  # monic: keeps the rationals small
    return True


def integer_charpoly(A: Any) -> Any:
    """den^N·det(zI − A) as a flint ``fmpz_poly``, den the common denominator of A's entries.

    With Z = den·A an integer matrix, det(wI − Z) = Σ c_k w^k (flint's charpoly), and
    det(den·z·I − Z) = den^N det(zI − A), so the coefficients are c_k den^k: the roots are
    exactly A's eigenvalues. ``A`` is a square array of Fractions (or integers).
    """
    import flint

    R = np.asarray(A, dtype=object)
    N = R.shape[0]
    F = flint.fmpq_mat(
        N, N, [flint.fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in R.ravel()]
    )
    Z, den = F.numer_denom()
    c = Z.charpoly().coeffs()  # lowest degree first
    d = int(den)
    return flint.fmpz_poly([int(c[k]) * d**k for k in range(len(c))])


def schur_stable_integer(p: Any, radius: Fraction = Fraction(1)) -> bool:
    """Every root of the flint integer polynomial ``p`` strictly inside |z| < ``radius``.

    Schur–Cohn as `schur_stable`, fraction-free: with q(z) = p(radius·z) (scaled to integers),
    |q_0| < |q_N| and (q_N q(z) − q_0 q*(z)) / z Schur stable, q*(z) = z^N q(1/z); each new
    polynomial is divided by its (positive) content, which changes neither its roots nor the
    test. Exact either way.
    """
    import flint

    r = Fraction(radius)
    c = [int(x) for x in p.coeffs()]
    while c and c[-1] == 0:
        c.pop()
    if not c or r <= 0:
        return False
    N = len(c) - 1
    # q(z) = p(r z) · r.den^N: an integer polynomial whose roots are p's divided by r
    q = flint.fmpz_poly([c[k] * r.numerator**k * r.denominator ** (N - k) for k in range(N + 1)])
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


@dataclass(frozen=True)
class ExactRoots:
    """An exact Schur verdict for one matrix, with a certified enclosure of its spectral radius.

    ``stable``: every eigenvalue strictly inside the unit circle (exact). ``rho_lo`` ≤ ρ ≤
    ``rho_hi``: certified (arb ball arithmetic), None when the isolation was not asked for.
    """

    stable: bool
    dimension: int
    rho_lo: float | None = None
    rho_hi: float | None = None


def root_modulus_bounds(p: Any) -> tuple[float, float]:
    """Certified (lower, upper) bounds on the largest root modulus of the flint polynomial ``p``.

    Every distinct root is isolated in an arb ball (`fmpq_poly.complex_roots`: squarefree
    factorization first, then refinement until each ball holds exactly one root); the largest
    lower and upper bounds of |z| over the balls, rounded outward, enclose ρ.
    """
    import flint

    roots: list[Any] = flint.fmpq_poly(p.coeffs()).complex_roots()  # [(acb ball, multiplicity)]
    if not roots:
        return 0.0, 0.0
    lo = max(float(abs(z).lower()) for z, _ in roots)
    hi = max(float(abs(z).upper()) for z, _ in roots)
    return max(float(np.nextafter(lo, -np.inf)), 0.0), float(np.nextafter(hi, np.inf))


def exact_mode_roots(A: Any, enclose: bool = False) -> ExactRoots | None:
    """Exact Schur test of a square matrix of Fractions up to `FLINT_MAX_DIMENSION` (None
    above), with the certified spectral-radius enclosure when ``enclose``."""
    R = np.asarray(A, dtype=object)
    N = R.shape[0]
    if N > FLINT_MAX_DIMENSION:
        return None
    p = integer_charpoly(R)
    stable = schur_stable_integer(p)
    if not enclose:
        return ExactRoots(stable, N)
    lo, hi = root_modulus_bounds(p)
    return ExactRoots(stable, N, lo, hi)


def exact_mode_stable(
    top: Topology, alpha: float, beta: float, T: float, d: int | None
) -> bool | None:
    """Exact Schur test of P (10) (``d`` None) or of the constant-delay loop Φ_d of (17).

    Returns None when the mode is too large for exact arithmetic (dimension above
    `FLINT_MAX_DIMENSION`; Berkowitz in Fractions up to `EXACT_MAX_DIMENSION`, flint above). Φ_d
    is taken on its smallest reduced lift (d_max = d), which has the same non-zero spectrum.
    """
    dd = 0 if d is None else d
    N = top.n * (dd + 2)
    if N > FLINT_MAX_DIMENSION:
        return None
    R = reduced_delay_matrix(top, alpha, beta, T, dd, dd, exact=True)
    if N > EXACT_MAX_DIMENSION:
        got = exact_mode_roots(R)
        return None if got is None else got.stable
    return schur_stable(charpoly(np.asarray(R).tolist()))
