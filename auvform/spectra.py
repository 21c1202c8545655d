"""Closed-loop matrices and their spectra, computed from the matrices themselves.

* P of (10): the error system of controller (9) without delay.
* S of (18): the paper's model of the delayed loop (not the true loop of (17)).
* Φ_d: the exact lifted closed loop of controller (17) with delay d (docs/theory.md §2),
  on the state z(k) = [E(k), F(k), E(k−1), F(k−1), …, E(k−d_max), F(k−d_max)].
* The reduced lift: Φ_d restricted to its common invariant subspace
  F(k−j) = (E(k−j+1) − E(k−j)) / T, j ≥ 1, of dimension n(d_max + 2) instead of 2n(d_max + 1).
  On the quotient every Φ_d acts as the same nilpotent shift, so the reduced modes have the
  same non-zero spectra and the same joint spectral radius as the full ones; certificates are
  computed there because they are smaller.

Example
-------
>>> import numpy as np
>>> from auvform.spectra import closed_loop_matrix, spectral_radius
>>> M = np.array([[3., -1, -1, -1], [-1, 3, -1, -1], [-1, -1, 3, -1], [-1, -1, -1, 3]]) + np.eye(4)
>>> round(spectral_radius(closed_loop_matrix(M, 0.25, 0.92, 0.2)), 6)
0.941995
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from auvform.topology import Topology

__all__ = [
    "closed_loop_matrix",
    "lifted_delay_matrix",
    "paper_delay_matrix",
    "quadratic_root_moduli",
    "reduced_basis",
    "reduced_delay_matrix",
    "schur_cohn_stable",
    "settling_samples",
    "spectral_radius",
]


def spectral_radius(X: np.ndarray) -> float:
    """ρ(X) = max |eig(X)|."""
    if X.size == 0:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(X))))


def _q(x: Any) -> Fraction:
    """A gain as the exact decimal it prints as (the fleet file's number: `auvform.decimals`)."""
    return x if isinstance(x, Fraction) else Fraction(repr(float(x)))


def _rounded(values: np.ndarray, f: Callable[[Fraction], Fraction]) -> np.ndarray:
    """``f(v)`` for every integer entry v of ``values``, computed exactly and rounded once to
    the nearest double (Fraction → float is correctly rounded): one f per distinct value."""
    uniq, inv = np.unique(np.asarray(values, dtype=np.int64), return_inverse=True)
    table = np.array([float(f(Fraction(int(u)))) for u in uniq], dtype=float)
    out: np.ndarray = table[inv].reshape(np.shape(values))
    return out


def closed_loop_matrix(M: np.ndarray, alpha: float, beta: float, T: float) -> np.ndarray:
    """P = [[I, T I], [−αT M, I − βT M]] of (10), for M = B + L.

    For an integer M (0/1 links) every entry is the exact value of the decimal gains rounded
    once (`_rounded`), so the floating-point P is within one unit roundoff of the rational P,
    entry by entry: the rounding that `auvform.lmi.graphcert.MODE_REL_ERROR` covers, even where
    1 − βT m cancels (docs/theory.md §3).
    """
    n = M.shape[0]
    Mf = np.asarray(M, dtype=float)
    if not np.array_equal(Mf, np.rint(Mf)) or np.abs(Mf).max(initial=0) > 2**31:
        I = np.eye(n)
        return np.block([[I, T * I], [-alpha * T * Mf, I - beta * T * Mf]])
    a, b, t = _q(alpha), _q(beta), _q(T)
    lower = _rounded(Mf, lambda m: -a * t * m)
    right = _rounded(Mf, lambda m: -b * t * m)
    idx = np.arange(n)
    right[idx, idx] = _rounded(np.diag(Mf), lambda m: 1 - b * t * m)
    P = np.zeros((2 * n, 2 * n))
    P[:n, :n] = np.eye(n)
    P[:n, n:] = float(t) * np.eye(n)
    P[n:, :n] = lower
    P[n:, n:] = right
    return P


def paper_delay_matrix(M: np.ndarray, alpha: float, beta: float, T: float, d: int) -> np.ndarray:
    """S = [[I, (d+1) T I], [−αT M, I − βT M]] of the paper's delayed model (18)."""
    n = M.shape[0]
    I = np.eye(n)
    return np.block([[I, (d + 1) * T * I], [-alpha * T * M, I - beta * T * M]])


def _numbers(
    exact: bool,
) -> tuple[Callable[[Any], np.ndarray], Callable[[int], np.ndarray], Callable[[Any], Any]]:
    """(zeros, eye, scalar) for float arithmetic, or exact rational arithmetic (object arrays
    of `fractions.Fraction`, the gains taken as the decimals they print as)."""
    if not exact:
        return np.zeros, np.eye, float

    def zeros(shape: Any) -> np.ndarray:
        return np.full(shape, Fraction(0), dtype=object)

    def eye(n: int) -> np.ndarray:
        E = zeros((n, n))
        for i in range(n):
            E[i, i] = Fraction(1)
        return E

    def scalar(x: Any) -> Any:
        return x if isinstance(x, Fraction) else Fraction(repr(float(x)))

    return zeros, eye, scalar


class _Block:
    """A block a·I + b·K + c·A of the F row (K = B + D, A the adjacency), with exact
    coefficients: blocks that land on the same place are added here, exactly, and rounded
    once when materialized (`_Block.build`), so a floating-point mode is within one rounding of
    the rational one entry by entry (no cancellation between separately rounded terms)."""

    __slots__ = ("a", "b", "c")

    def __init__(
        self, a: Fraction = Fraction(0), b: Fraction = Fraction(0), c: Fraction = Fraction(0)
    ):
        self.a, self.b, self.c = a, b, c

    def __add__(self, o: _Block) -> _Block:
        return _Block(self.a + o.a, self.b + o.b, self.c + o.c)

    def __sub__(self, o: _Block) -> _Block:
        return _Block(self.a - o.a, self.b - o.b, self.c - o.c)

    def scaled(self, x: Fraction) -> _Block:
        return _Block(self.a * x, self.b * x, self.c * x)

    def build(self, top: Topology, exact: bool) -> np.ndarray:
        """The n × n block: exact (object array of Fractions) or correctly rounded floats.
        A has a zero diagonal, so the diagonal is a + b k_i and the rest c a_ij."""
        n = top.n
        k = np.rint(np.diag(top.B) + np.diag(top.D)).astype(np.int64)
        A = np.rint(np.asarray(top.adjacency, dtype=float)).astype(np.int64)
        idx = np.arange(n)
        if exact:
            out = np.full((n, n), Fraction(0), dtype=object)
            out[A != 0] = self.c
            for i in range(n):
                out[i, i] = self.a + self.b * int(k[i])
            return out
        flt: np.ndarray = float(self.c) * A.astype(float)
        flt[idx, idx] = _rounded(k, lambda v: self.a + self.b * v)
        return flt


def _delay_gains(
    top: Topology, alpha: float, beta: float, T: float, d: int
) -> tuple[_Block, _Block, _Block, _Block]:
    """Blocks of the F update of (7) + (17) in error coordinates (docs/theory.md §2).

    F(k+1) = F(k) + T[−α(B+D)E(k) − β(B+D)F(k) + αA E(k−d) + (βA + αdT(B+D)) F(k−d)].
    Returns (−αT K, I − βT K, αT A, T(βA + αdT K)) with K = B + D, exactly (`_Block`).
    """
    a, b, t = _q(alpha), _q(beta), _q(T)
    return (
        _Block(b=-a * t),
        _Block(a=Fraction(1), b=-b * t),
        _Block(c=a * t),
        _Block(b=a * d * t * t, c=t * b),
    )


def lifted_delay_matrix(
    top: Topology, alpha: float, beta: float, T: float, d: int, d_max: int | None = None
) -> np.ndarray:
    """Φ_d: the exact closed loop of controller (17) with delay d, lifted to length d_max + 1.

    The leader moves at constant velocity (8), so the compensation term αdT(b_i0 + Σa_ij)v_i(k−d)
    cancels the leader's displacement over the delay; what remains is linear in the errors.
    Every entry is the rational one rounded once (`_Block`).
    """
    d_max = d if d_max is None else d_max
    if not 0 <= d <= d_max:
        raise ValueError("need 0 <= d <= d_max")
    n = top.n
    N = 2 * n * (d_max + 1)
    ke, kf, ae, af = _delay_gains(top, alpha, beta, T, d)
    Phi = np.zeros((N, N))
    I = np.eye(n)
    Phi[:n, :n] = I
    Phi[:n, n : 2 * n] = float(_q(T)) * I
    if d == 0:  # the delayed blocks fall on the current ones: add exactly, round once
        Phi[n : 2 * n, :n] = (ke + ae).build(top, False)
        Phi[n : 2 * n, n : 2 * n] = (kf + af).build(top, False)
    else:
        c = 2 * n * d
        Phi[n : 2 * n, :n] = ke.build(top, False)
        Phi[n : 2 * n, n : 2 * n] = kf.build(top, False)
        Phi[n : 2 * n, c : c + n] = ae.build(top, False)
        Phi[n : 2 * n, c + n : c + 2 * n] = af.build(top, False)
    for j in range(d_max):  # shift register: block j+1 <- block j
        Phi[2 * n * (j + 1) : 2 * n * (j + 2), 2 * n * j : 2 * n * (j + 1)] = np.eye(2 * n)
    return Phi


def reduced_delay_matrix(
    top: Topology, alpha: float, beta: float, T: float, d: int, d_max: int, exact: bool = False
) -> np.ndarray:
    """Φ_d on the reduced state r(k) = [E(k), F(k), E(k−1), …, E(k−d_max)], size n(d_max + 2).

    Uses F(k−j) = (E(k−j+1) − E(k−j)) / T for j ≥ 1, which holds along every trajectory after
    d_max steps (E(k+1) = E(k) + T F(k)). Satisfies Φ_d V = V R_d with V = reduced_basis().
    With d = d_max = 0 it is P of (10). ``exact`` builds it in rational arithmetic (an object
    array of Fractions) for `auvform.exact`; otherwise every entry is that rational entry
    rounded once to the nearest double (`_Block`), which is what
    `auvform.lmi.graphcert.MODE_REL_ERROR` covers.
    """
    if not 0 <= d <= d_max:
        raise ValueError("need 0 <= d <= d_max")
    zeros, eye, _num = _numbers(exact)
    n = top.n
    N = n * (d_max + 2)
    ke, kf, ae, af = _delay_gains(top, alpha, beta, T, d)
    t = _q(T)
    R = zeros((N, N))
    I = eye(n)

    def blk(i: int) -> slice:  # block 0: E(k), 1: F(k), j + 1: E(k − j) for j >= 1
        return slice(n * i, n * (i + 1))

    R[blk(0), blk(0)] = I
    R[blk(0), blk(1)] = (t if exact else float(t)) * I
    row: dict[int, _Block] = {}  # the F row, block by block, summed exactly

    def put(b: int, x: _Block) -> None:
        row[b] = row[b] + x if b in row else x

    put(0, ke)
    put(1, kf)
    if d == 0:
        put(0, ae)
        put(1, af)
    else:
        af_t = af.scaled(1 / t)  # F(k−d) = (E(k−d+1) − E(k−d)) / T
        e_d = d + 1  # block of E(k − d)
        e_prev = 0 if d == 1 else d  # block of E(k − d + 1)
        put(e_d, ae - af_t)
        put(e_prev, af_t)
    for b, x in row.items():
        R[blk(1), blk(b)] = x.build(top, exact)
    if d_max >= 1:
        R[blk(2), blk(0)] = I
        for j in range(1, d_max):
            R[blk(j + 2), blk(j + 1)] = I
    return np.asarray(R)


def reduced_basis(n: int, T: float, d_max: int) -> np.ndarray:
    """V with z = V r: embeds the reduced state into the full lifted state."""
    Nf, Nr = 2 * n * (d_max + 1), n * (d_max + 2)
    V = np.zeros((Nf, Nr))
    I = np.eye(n)
    V[:n, :n] = I  # E(k)
    V[n : 2 * n, n : 2 * n] = I  # F(k)
    for j in range(1, d_max + 1):
        e_j = slice(n * (j + 1), n * (j + 2))
        e_prev = slice(0, n) if j == 1 else slice(n * j, n * (j + 1))
        row_e = slice(2 * n * j, 2 * n * j + n)
        row_f = slice(2 * n * j + n, 2 * n * (j + 1))
        V[row_e, e_j] = I
        V[row_f, e_prev] += I / T
        V[row_f, e_j] -= I / T
    return V


def quadratic_root_moduli(
    lam: ArrayLike, alpha: ArrayLike, beta: ArrayLike, T: ArrayLike
) -> np.ndarray:
    """max |s| over the roots of Q_λ(s) = s² + (βTλ − 2)s + αT²λ − βTλ + 1, per eigenvalue λ.

    The spectrum of P (10) is the union of these roots over the eigenvalues of B + L (proof of
    Theorem 1), so ρ(P) = max over λ. Broadcasting as in `auvform.theorems`; the roots use the
    cancellation-free form q = −(a1 + sign·√disc)/2, s = {q, a0/q}.
    """
    lam = np.asarray(lam, dtype=complex)
    a = np.asarray(alpha, dtype=float)[..., None]
    b = np.asarray(beta, dtype=float)[..., None]
    t = np.asarray(T, dtype=float)[..., None]
    btl = b * t * lam
    a1 = btl - 2.0
    a0 = a * t * t * lam - btl + 1.0
    sq = np.sqrt(a1 * a1 - 4.0 * a0)
    # choose the sign that avoids cancellation
    flip = (a1.real * sq.real + a1.imag * sq.imag) < 0
    sq = np.where(flip, -sq, sq)
    q = -(a1 + sq) / 2.0
    big = np.abs(q)
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.where(big > 0, np.abs(a0) / np.where(big > 0, big, 1.0), 0.0)
    return np.asarray(np.maximum(big, small), dtype=float)


def schur_cohn_stable(
    lam: ArrayLike, alpha: ArrayLike, beta: ArrayLike, T: ArrayLike
) -> np.ndarray:
    """Schur–Cohn test of Q_λ, an independent criterion for both roots inside the unit circle.

    For s² + a1 s + a0 (complex): stable ⇔ |a0| < 1 and |a1 − a0·conj(a1)| < 1 − |a0|².
    """
    lam = np.asarray(lam, dtype=complex)
    a = np.asarray(alpha, dtype=float)[..., None]
    b = np.asarray(beta, dtype=float)[..., None]
    t = np.asarray(T, dtype=float)[..., None]
    a1 = b * t * lam - 2.0
    a0 = a * t * t * lam - b * t * lam + 1.0
    m0 = np.abs(a0)
    return np.asarray((m0 < 1.0) & (np.abs(a1 - a0 * np.conj(a1)) < 1.0 - m0 * m0), dtype=bool)


def settling_samples(rate: float, fraction: float = 0.02) -> float:
    """Samples k for rate**k to fall to ``fraction`` (2 %): ln(fraction) / ln(rate); inf if rate >= 1."""
    if not rate < 1.0:
        return math.inf
    if rate <= 0.0:
        return 1.0
    return math.ceil(math.log(fraction) / math.log(rate))
