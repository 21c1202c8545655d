"""Exact structure of a topology: exact per-block stability over the strongly connected components.

The components themselves (`Component`, `components`) live in `auvform.topology`, which
`eigenvalues` needs them in; they are re-exported here.

Why it is sound (the derivations are written out in ``docs/theory.md`` §4):

* Order the followers so that every receive edge i ← j goes from a later strongly connected
  component (SCC) of the follower graph to an earlier one or stays inside one. Then the
  adjacency A is block lower triangular and K = B + D is diagonal, so M = K − A is block
  triangular with the SCC blocks M_c = K_c − A_cc on its diagonal.
* No delay. det(sI − P) = det((s − 1)² I + ((s − 1)βT + αT²) M) for P of (10) (the blocks of
  P commute), and a block-triangular polynomial matrix has the product of its diagonal blocks'
  determinants as determinant. So χ_P = Π_c χ_c with χ_c(s) = det((s − 1)² I + r(s) M_c),
  r(s) = βT(s − 1) + αT². A singleton SCC {i} has M_c = (K_ii), an integer: its factor is
  Q_λ of Theorem 1 with λ = K_ii *exactly*, however defective M is. This is why a directed
  chain (one n-fold Jordan block of M, eigenvalues that floating point gets wrong by ε^(1/n))
  is decided exactly here.
* Delay. Every block of the reduced lift R_d (`auvform.spectra.reduced_delay_matrix`) is a
  linear combination of I, K and A, hence block triangular for the same follower order. After
  a permutation that groups the lifted state by SCC, every R_d (all d at once) is block
  triangular with the reduced lifts of the SCC subgraphs (K_c, A_cc) on the diagonal. The
  spectrum of one R_d is the union of the blocks' spectra, and the joint spectral radius of a
  block-triangular family is the largest JSR of its diagonal-block families (Jungers, *The
  joint spectral radius*, 2009, Prop. 1.5). A singleton SCC with K_ii = k has the scalar loop
  z^d (z − 1)² + βkT z^d (z − 1) + αkT² z^d − αdkT² (z − 1) as characteristic polynomial of its
  constant-delay mode (from E(k+1) = E(k) + T F(k) and (17) with A = 0).

All exact computations use `fractions.Fraction` with the gains taken as the decimals they
print as; nothing here is rounded.

Example
-------
>>> import numpy as np
>>> from auvform.topology import Topology
>>> chain = Topology.from_edges("chain", 3, leader=[1], edges=[(2, 1), (3, 2)])
>>> [c.followers for c in components(chain)]
[(1,), (2,), (3,)]
>>> exact_no_delay(chain, 0.990025, 1.0, 1.0).stable
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from auvform.exact import (
    EXACT_MAX_DIMENSION,
    FLINT_MAX_DIMENSION,
    charpoly,
    exact_mode_roots,
    schur_stable,
    schur_stable_integer,
)
from auvform.topology import Component, Topology, components

__all__ = [
    "Component",
    "ExactDecision",
    "certified_block_rho",
    "component_topology",
    "components",
    "exact_constant_delay",
    "exact_no_delay",
    "flint_work",
    "scalar_delay_charpoly",
]

Poly = list[Fraction]  # coefficients, highest degree first


def q(x: float | Fraction) -> Fraction:
    """A gain as the exact decimal it prints as (0.068 means 68/1000, not the nearest double)."""
    return x if isinstance(x, Fraction) else Fraction(repr(float(x)))


def component_topology(top: Topology, comp: Component) -> Topology:
    """The diagonal block of an SCC: its own followers, with K_c = (B + D)_c kept whole.

    Edges from other components move into the leader-link column, so that B' + D' of the block
    equals K restricted to the component (b'_i = b_i0 + edges from outside), and A' = A_cc.
    """
    idx = np.array(comp.followers) - 1
    K = (top.B + top.D)[np.ix_(idx, idx)].diagonal()
    A = top.adjacency[np.ix_(idx, idx)]
    b = K - A.sum(axis=1)
    return Topology(f"{top.name}[{','.join(map(str, comp.followers))}]", b, A)


# --------------------------------------------------------------------------- polynomials


def _mul(a: Poly, b: Poly) -> Poly:
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        if x:
            for j, y in enumerate(b):
                out[i + j] += x * y
    return out


def _add(a: Poly, b: Poly) -> Poly:
    n = max(len(a), len(b))
    a = [Fraction(0)] * (n - len(a)) + a
    b = [Fraction(0)] * (n - len(b)) + b
    return [x + y for x, y in zip(a, b)]


def _pow(a: Poly, k: int) -> Poly:
    out: Poly = [Fraction(1)]
    for _ in range(k):
        out = _mul(out, a)
    return out


def no_delay_charpoly(Mc: np.ndarray, alpha: float, beta: float, T: float) -> Poly:
    """χ_c(s) = det((s − 1)² I + r(s) M_c), r(s) = βT(s − 1) + αT², exactly (module docstring).

    With p(μ) = det(μI − M_c) = Σ_k c_k μ^k, χ_c = Σ_k c_k (−1)^(n−k) (s − 1)^(2k) r(s)^(n−k).
    """
    a, b, t = q(alpha), q(beta), q(T)
    n = Mc.shape[0]
    c = charpoly([[Fraction(round(x)) for x in row] for row in Mc])[::-1]  # c_0 … c_n
    qq: Poly = [Fraction(1), Fraction(-2), Fraction(1)]  # (s − 1)²
    r: Poly = [b * t, a * t * t - b * t]  # βT s + (αT² − βT)
    out: Poly = [Fraction(0)]
    for k in range(n + 1):
        if c[k]:
            term = _mul(_pow(qq, k), _pow(r, n - k))
            sign = -1 if (n - k) % 2 else 1
            out = _add(out, [sign * c[k] * x for x in term])
    return out


def no_delay_charpoly_integer(Mc: np.ndarray, alpha: float, beta: float, T: float) -> Any:
    """`no_delay_charpoly` times a positive integer, as a flint ``fmpz_poly`` (same roots).

    flint's charpoly of the integer M_c gives c_0 … c_n; with r(s) = βT(s − 1) + αT² written
    over the common denominator D of βT and αT² (r = ρ/D, ρ integer), D^n χ_c =
    Σ_k c_k (−1)^(n−k) (s − 1)^(2k) ρ(s)^(n−k) D^k is an integer polynomial.
    """
    import flint

    a, b, t = q(alpha), q(beta), q(T)
    n = Mc.shape[0]
    c = flint.fmpz_mat([[round(float(x)) for x in row] for row in Mc]).charpoly().coeffs()
    r1, r0 = b * t, a * t * t - b * t  # r(s) = r1 s + r0
    D = math.lcm(r1.denominator, r0.denominator)
    rho = flint.fmpz_poly([int(r0 * D), int(r1 * D)])
    sq = flint.fmpz_poly([1, -2, 1])
    out = flint.fmpz_poly([0])
    for k in range(n + 1):
        ck = int(c[k])
        if ck:
            term = sq**k * rho ** (n - k) * (ck * D**k)
            out = out + term if (n - k) % 2 == 0 else out - term
    return out


def scalar_delay_charpoly(k: int, alpha: float, beta: float, T: float, d: int) -> Poly:
    """Characteristic polynomial of a follower with no neighbours and K = k, constant delay d.

    p(z) = z^d (z − 1)² + βkT z^d (z − 1) + αkT² z^d − αdkT² (z − 1), degree d + 2; for d = 0
    it is Q_λ of Theorem 1 with λ = k.
    """
    a, b, t = q(alpha), q(beta), q(T)
    kk = Fraction(k)
    zd: Poly = [Fraction(1)] + [Fraction(0)] * d
    p = _mul(
        zd, [Fraction(1), Fraction(-2) + b * kk * t, Fraction(1) - b * kk * t + a * kk * t * t]
    )
    return _add(p, [-a * d * kk * t * t, a * d * kk * t * t])


# --------------------------------------------------------------------------- decisions


@dataclass(frozen=True)
class ExactDecision:
    """An exact Schur verdict for one mode, with the component that decides it when unstable."""

    stable: bool
    components: int
    largest_component: int
    unstable_component: tuple[int, ...] | None = None  # followers, when not stable


def _blocks_small(comps: Sequence[Component], per: int, limit: int) -> bool:
    return all(c.size * per <= limit or c.size == 1 for c in comps)


def flint_work(top: Topology, d: int | None) -> float:
    """The work of the flint blocks of one mode, Σ N⁴ over SCC blocks of N > 24 dimensions
    (N = s(d + 2), or 2s without delay): flint's charpoly and the recursion grow about so."""
    per = 2 if d is None else d + 2
    return sum(
        float(c.size * per) ** 4 for c in components(top) if c.size * per > EXACT_MAX_DIMENSION
    )


def exact_no_delay(
    top: Topology, alpha: float, beta: float, T: float, *, flint: bool = True
) -> ExactDecision | None:
    """Exact Schur test of P (10), one SCC block at a time; None if an SCC is too large.

    A singleton SCC costs one quadratic; a block of s followers a degree-2s polynomial
    (Fractions for s ≤ 12; with ``flint``, flint for 2s ≤ `FLINT_MAX_DIMENSION`). Distinct
    blocks (same K_c, A_cc) are decided once.
    """
    comps = components(top)
    if not _blocks_small(comps, 2, FLINT_MAX_DIMENSION if flint else EXACT_MAX_DIMENSION):
        return None
    M = top.M
    seen: dict[bytes, bool] = {}
    for c in comps:
        idx = np.array(c.followers) - 1
        Mc = M[np.ix_(idx, idx)]
        key = Mc.tobytes() + bytes(str(Mc.shape), "ascii")
        if key not in seen:
            seen[key] = (
                schur_stable(no_delay_charpoly(Mc, alpha, beta, T))
                if 2 * c.size <= EXACT_MAX_DIMENSION
                else schur_stable_integer(no_delay_charpoly_integer(Mc, alpha, beta, T))
            )
        if not seen[key]:
            return ExactDecision(False, len(comps), max(x.size for x in comps), c.followers)
    return ExactDecision(True, len(comps), max(x.size for x in comps))


def exact_constant_delay(
    top: Topology, alpha: float, beta: float, T: float, d: int, *, flint: bool = True
) -> ExactDecision | None:
    """Exact Schur test of the constant-delay loop Φ_d of (17), one SCC block at a time.

    Singletons use `scalar_delay_charpoly` (any d); larger blocks the exact reduced lift of the
    block (size s(d + 2): `auvform.exact.charpoly` and Schur–Cohn in Fractions up to 24, with ``flint`` flint up to
    `FLINT_MAX_DIMENSION`). None if a block is too large.
    """
    from auvform.spectra import reduced_delay_matrix

    comps = components(top)
    if not _blocks_small(comps, d + 2, FLINT_MAX_DIMENSION if flint else EXACT_MAX_DIMENSION):
        return None
    K = (top.B + top.D).diagonal()
    seen: dict[tuple[object, ...], bool] = {}
    for c in comps:
        if c.size == 1:
            k = round(K[c.followers[0] - 1])
            key: tuple[object, ...] = ("scalar", k)
            if key not in seen:
                seen[key] = schur_stable(scalar_delay_charpoly(k, alpha, beta, T, d))
        else:
            sub = component_topology(top, c)
            key = ("block", sub.leader_links.tobytes(), sub.adjacency.tobytes())
            if key not in seen:
                R = reduced_delay_matrix(sub, q(alpha), q(beta), q(T), d, d, exact=True)  # type: ignore[arg-type]
                if R.shape[0] <= EXACT_MAX_DIMENSION:
                    seen[key] = schur_stable(charpoly(np.asarray(R).tolist()))
                else:
                    got = exact_mode_roots(R)
                    seen[key] = got is not None and got.stable
        if not seen[key]:
            return ExactDecision(False, len(comps), max(x.size for x in comps), c.followers)
    return ExactDecision(True, len(comps), max(x.size for x in comps))


def certified_block_rho(
    top: Topology, alpha: float, beta: float, T: float, d: int | None, followers: tuple[int, ...]
) -> tuple[float, float] | None:
    """Certified bounds (lo, hi) on ρ of the mode's diagonal block of the SCC ``followers``.

    The block's exact reduced lift (d_max = d; d None: the loop (10), dimension 2s) has that
    part of the mode's spectrum (module docstring); its characteristic polynomial is exact and
    every root is isolated in an arb ball (`auvform.exact.exact_mode_roots`). None when the
    block is above `FLINT_MAX_DIMENSION`.
    """
    from auvform.spectra import reduced_delay_matrix

    dd = 0 if d is None else d
    sub = component_topology(top, Component(tuple(followers)))
    if sub.n * (dd + 2) > FLINT_MAX_DIMENSION:
        return None
    R = reduced_delay_matrix(sub, q(alpha), q(beta), q(T), dd, dd, exact=True)  # type: ignore[arg-type]
    got = exact_mode_roots(R, enclose=True)
    if got is None or got.rho_lo is None or got.rho_hi is None:
        return None
    return got.rho_lo, got.rho_hi
