"""The paper's own stability conditions, vectorized: Theorem 1 (11)–(13) and Theorem 2 (19)–(21).

These are reported *as the paper's*. Theorem 1 is exact for one fixed topology without delay
(it is equivalent to ρ(P) < 1 for P of (10)); Theorem 2 is equivalent to ρ(S) < 1 for the
paper's model (18), which is **not** the closed loop of controller (17) (design notes §3), so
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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["TheoremResult", "failed_inequalities", "theorem1", "theorem2"]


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


def failed_inequalities(result: TheoremResult, index: tuple[int, ...] = ()) -> list[list[int]]:
    """For each eigenvalue, the equation numbers of the inequalities that fail."""
    cols = [result.first[index], result.second[index], result.third[index]]
    n = np.shape(cols[0])[-1]
    return [
        [eq for eq, ok in zip(result.equations, (c[i] for c in cols)) if not ok] for i in range(n)
    ]
