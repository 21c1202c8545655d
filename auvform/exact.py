"""Schur stability decided in exact rational arithmetic: the last word for one fixed mode.

Floating-point certificates fail where the loop is nearly marginal *and* badly conditioned
(a Jordan block of B + L, e.g. a chain of followers, with ρ within 10⁻⁵ of 1): a Lyapunov
function then has a condition number near 10¹², beyond what its rounding margin can vouch for.
There auvform builds the mode's matrix from the gains as written (decimals, as Fractions),
computes its characteristic polynomial exactly (Berkowitz's division-free algorithm) and decides
whether every root lies strictly inside the unit circle with the Schur–Cohn recursion, all in
`fractions.Fraction`. No rounding is involved, so the answer is a proof either way. It costs
O(N⁴) rational operations, so it is used for small modes only (N ≤ 24).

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
from fractions import Fraction

import numpy as np

from auvform.spectra import reduced_delay_matrix
from auvform.topology import Topology

__all__ = ["EXACT_MAX_DIMENSION", "charpoly", "exact_mode_stable", "schur_stable"]

EXACT_MAX_DIMENSION = 24


def charpoly(A: Sequence[Sequence[Fraction]]) -> list[Fraction]:
    """Coefficients of det(zI − A), highest degree first (Berkowitz, no divisions)."""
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


def exact_mode_stable(
    top: Topology, alpha: float, beta: float, T: float, d: int | None
) -> bool | None:
    """Exact Schur test of P (10) (``d`` None) or of the constant-delay loop Φ_d of (17).

    Returns None when the mode is too large for exact arithmetic (dimension > 24). Φ_d is taken
    on its smallest reduced lift (d_max = d), which has the same non-zero spectrum.
    """
    dd = 0 if d is None else d
    N = top.n * (dd + 2)
    if N > EXACT_MAX_DIMENSION:
        return None
    R = reduced_delay_matrix(top, alpha, beta, T, dd, dd, exact=True)
    return schur_stable(charpoly(np.asarray(R).tolist()))
