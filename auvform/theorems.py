"""The paper's own stability conditions, vectorized: Theorem 1 (11)–(13) and Theorem 2 (19)–(21).

These are reported *as the paper's*. Theorem 1 is exact for one fixed topology without delay
(it is equivalent to ρ(P) < 1 for P of (10)); Theorem 2 is equivalent to ρ(S) < 1 for the
paper's model (18), which is **not** the closed loop of controller (17) (docs/theory.md §2), so
auvform never certifies on Theorem 2 alone.

All functions broadcast: ``lam`` is an array of eigenvalues of B + L (last axis), and
``alpha``, ``beta``, ``T`` are scalars or arrays of any common shape S; results have shape
S + (n,) per eigenvalue and S for ``holds``.

Example
-------
>>> import numpy as np
>>> from auvform.theorems import theorem1
>>> bool(theorem1(np.array([1, 5, 5, 5]), 0.25, 0.92, 0.2).holds)
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "TheoremResult",
    "failed_inequalities",
    "theorem1",
    "theorem1_holds",
    "theorem1_holds_real",
    "theorem2",
    "theorem2_holds",
]


@dataclass(frozen=True)
class TheoremResult:
    """Terms and inequalities of Theorem 1 (or 2), per eigenvalue (last axis)."""

    theta1: np.ndarray
    theta2: np.ndarray
    theta3: np.ndarray
    theta4: np.ndarray
    first: np.ndarray  # (11) / (19): Θ1 > 0
    second: np.ndarray  # (12) / (20): Θ1 Θ2² Θ3 + Θ4 > 0
    third: np.ndarray  # (13) / (21): Θ2 > 0
    holds: np.ndarray  # all three, for every eigenvalue
    equations: tuple[int, int, int]


def _conditions(
    lam: ArrayLike,
    alpha_eff: ArrayLike,
    beta: ArrayLike,
    T: ArrayLike,
    equations: tuple[int, int, int],
) -> TheoremResult:
    lam = np.asarray(lam, dtype=complex)
    a = np.asarray(alpha_eff, dtype=float)[..., None]
    b = np.asarray(beta, dtype=float)[..., None]
    t = np.asarray(T, dtype=float)[..., None]
    re, im = lam.real, lam.imag
    mod2 = re * re + im * im
    theta1 = t * (a * t - 2.0 * b) * mod2 + 4.0 * re  # Θ1 = T(αT − 2β)|λ|² + 4 Re λ
    theta2 = b - a * t  # Θ2 = β − αT
    theta3 = np.broadcast_to(mod2, theta1.shape)  # Θ3 = |λ|²
    theta4 = np.broadcast_to(-4.0 * a * im * im, theta1.shape)  # Θ4 = −4α Im²(λ)
    first = theta1 > 0
    second = theta1 * theta2 * theta2 * theta3 + theta4 > 0
    third = np.broadcast_to(theta2 > 0, theta1.shape)
    per = first & second & third
    return TheoremResult(
        theta1,
        theta2 * np.ones_like(theta1),
        theta3,
        theta4,
        first,
        second,
        third,
        per.all(axis=-1),
        equations,
    )


def theorem1(lam: ArrayLike, alpha: ArrayLike, beta: ArrayLike, T: ArrayLike) -> TheoremResult:
    """Theorem 1, inequalities (11)–(13), for controller (9) without delay."""
    return _conditions(lam, alpha, beta, T, (11, 12, 13))


def theorem2(
    lam: ArrayLike, alpha: ArrayLike, beta: ArrayLike, T: ArrayLike, d: ArrayLike
) -> TheoremResult:
    """Theorem 2, inequalities (19)–(21), for delay d: Theorem 1 with α replaced by d̂α, d̂ = d + 1.

    Θ1^d = T(d̂αT − 2β)|λ|² + 4 Re λ, Θ2^d = β − d̂αT, Θ3^d = |λ|², Θ4^d = −4d̂α Im²(λ).
    """
    dhat = np.asarray(d, dtype=float) + 1.0
    return _conditions(lam, dhat * np.asarray(alpha, dtype=float), beta, T, (19, 20, 21))


def _holds(lam: ArrayLike, a: ArrayLike, b: ArrayLike, t: ArrayLike) -> np.ndarray:
    """Whether (11)–(13) hold for every eigenvalue: the same inequalities as `theorem1`, written
    to keep temporaries small for sweeps (no per-eigenvalue arrays are kept, real λ stay real)."""
    lam = np.asarray(lam)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    t = np.asarray(t, dtype=float)
    theta2 = b - a * t  # Θ2 = β − αT
    ok = theta2 > 0  # (13)
    c = t * (a * t - 2.0 * b)  # T(αT − 2β)
    theta2sq = theta2 * theta2
    for z in lam.ravel():
        re, im = float(np.real(z)), float(np.imag(z))
        mod2 = re * re + im * im
        theta1 = c * mod2 + 4.0 * re  # Θ1
        ok &= theta1 > 0  # (11)
        if im == 0.0:
            ok &= theta1 * theta2sq * mod2 > 0  # (12) with Θ4 = 0
        else:
            ok &= theta1 * theta2sq * mod2 - 4.0 * a * (im * im) > 0  # (12)
    return np.asarray(ok, dtype=bool)


def theorem1_holds_real(
    lam: Sequence[float],
    alpha: np.ndarray,
    beta: np.ndarray,
    T: np.ndarray,
    out: np.ndarray,
    scratch: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> np.ndarray:
    """Theorem 1's verdict for real eigenvalues λ > 0, in place, for sweeps over broadcast grids.

    For real λ ≠ 0, Θ4 = 0 and Θ3 = λ² > 0, so (12) Θ1Θ2²Θ3 > 0 holds exactly when (11) Θ1 > 0
    holds and Θ2 ≠ 0, which (13) Θ2 > 0 implies: the verdict is (11) ∧ (13) for every λ.
    ``alpha``, ``beta``, ``T`` broadcast to ``out``'s shape; ``scratch`` holds two float arrays
    and one bool array of that shape. Equal to ``theorem1(lam, …).holds`` (property-tested).
    """
    theta, c, mask = scratch
    np.subtract(beta, alpha * T, out=theta)  # Θ2 = β − αT
    np.greater(theta, 0.0, out=out)  # (13)
    np.subtract(alpha * (T * T), 2.0 * beta * T, out=c)  # T(αT − 2β)
    for z in lam:
        np.multiply(c, z * z, out=theta)
        theta += 4.0 * z  # Θ1 = T(αT − 2β)λ² + 4λ
        np.greater(theta, 0.0, out=mask)  # (11)
        out &= mask
    return out


def theorem1_holds(lam: ArrayLike, alpha: ArrayLike, beta: ArrayLike, T: ArrayLike) -> np.ndarray:
    """Theorem 1's verdict only (all of (11)–(13) for every eigenvalue), shape of the gains."""
    return _holds(lam, alpha, beta, T)


def theorem2_holds(
    lam: ArrayLike, alpha: ArrayLike, beta: ArrayLike, T: ArrayLike, d: int
) -> np.ndarray:
    """Theorem 2's verdict only ((19)–(21) for every eigenvalue) for delay d."""
    return _holds(lam, (d + 1) * np.asarray(alpha, dtype=float), beta, T)


def failed_inequalities(result: TheoremResult, index: tuple[int, ...] = ()) -> list[list[int]]:
    """For each eigenvalue, the equation numbers of the inequalities that fail."""
    cols = [result.first[index], result.second[index], result.third[index]]
    n = np.shape(cols[0])[-1]
    return [
        [eq for eq, ok in zip(result.equations, (c[i] for c in cols)) if not ok] for i in range(n)
    ]
