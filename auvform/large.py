"""Large fleets on sparse matrices: topology, structure and sound enclosures of M's spectrum.

Fleets above `auvform.limits.MAX_FOLLOWERS` followers give their graphs in ``edges_file``
(`auvform.edges`); the loader gives them as `SparseTopology` (CSR adjacency, no n × n matrix
anywhere). This module is numerics only: the verdicts are the deciders'
(`auvform.certification.sparse`, in the same chain as dense fleets), the certificates the
records of `auvform.sparsecert`. The mathematics is docs/theory.md §8:

* Reachability by breadth-first search from a virtual leader node; SCCs by
  `scipy.sparse.csgraph.connected_components` (M is block triangular over them, §4).
* Singleton SCCs give the eigenvalue K_ii of M exactly.
* SCC blocks whose edges are all two-way are symmetric M-matrices: their eigenvalues lie in
  [ℓ, u] with u = max_i (|M|w)_i / w_i (Gershgorin is w = 1) and ℓ = min_i (Mv)_i / v_i
  (Collatz–Wielandt) for positive integer vectors w, v, evaluated exactly (§8.2); the vectors
  are kept, so a certificate re-checks them in time linear in the edges. Where these leave the
  margin open, Lanczos and a banded Cholesky of σI − M decide (`auvform.sparseeig`, §8.5).
* Directed blocks of ≤ 64 followers are grouped for an exact decision (`auvform.largeblocks`);
  larger ones get Gershgorin discs D(K_ii, R_i), R_i the in-block in-degree, whose inclusion
  in the stable set is decided exactly (§8.3).
* The rate: the smallest r on a fixed ladder for which every piece of the enclosure is shown
  inside {λ : ρ(Q_λ) < r} by the same exact tests — a proven upper bound on ρ(P).

Every budget counts work (iterations of O(edges) each), so nothing depends on the machine or
its load.

Example
-------
>>> import numpy as np
>>> ring = SparseTopology.from_arrays(
...     "ring", 6, np.array([0, 3]), np.array([0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]),
...     np.array([1, 5, 0, 2, 1, 3, 2, 4, 3, 5, 4, 0]))
>>> a = enclose(ring)
>>> a.undirected, a.components
(True, 1)
>>> lam = np.linalg.eigvalsh(np.diag(ring.K) - ring.adjacency.toarray())  # dense, small n only
>>> bool(a.real is not None and a.real.lo <= lam.min() and lam.max() <= a.real.hi)
True
>>> certify_pieces(a, 0.25, 0.92, 0.2)[0]
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.sparse as sp

from auvform.sparsetopology import SparseTopology

__all__ = [
    "Disc",
    "LargeAnalysis",
    "LargeSimulation",
    "LargeSweep",
    "RealEnclosure",
    "SparseTopology",
    "Structure",
    "certify_pieces",
    "disc_stable",
    "enclose",
    "lambda_star",
    "pieces_rate",
    "pieces_verdict",
    "point_stable",
    "reachable_mask",
    "simulate_large",
    "strong_components",
    "structure",
    "sweep_large",
    "tight_enclosure",
    "topology_summary",
]

_SCALE = float(1 << 24)  # integer weights ≤ 2^24 keep every sum below 2^53: exact in doubles


def reachable_mask(top: SparseTopology) -> np.ndarray:
    """Followers informed by the leader: BFS from a virtual node n along j → i when a_ij = 1."""
    from scipy.sparse.csgraph import breadth_first_order

    n = top.n
    a = top.adjacency.tocoo()
    lead = np.flatnonzero(top.leader_links).astype(np.int32)
    rows = np.concatenate([a.col.astype(np.int32), np.full(lead.size, n, dtype=np.int32)])
    cols = np.concatenate([a.row.astype(np.int32), lead])
    g = sp.csr_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(n + 1, n + 1))
    order = breadth_first_order(g, n, directed=True, return_predecessors=False)
    mask = np.zeros(n + 1, dtype=bool)
    mask[np.asarray(order)] = True
    return mask[:n]


def strong_components(top: SparseTopology) -> tuple[int, np.ndarray]:
    """(count, label per follower) of the strongly connected components of the receive graph."""
    from scipy.sparse.csgraph import connected_components

    count, labels = connected_components(top.adjacency, directed=True, connection="strong")
    return int(count), np.asarray(labels)


# --------------------------------------------------------------------------- exact tests


def _q(x: float | Fraction) -> Fraction:
    """A gain as the exact decimal it prints as (as `auvform.structure.q`)."""
    return x if isinstance(x, Fraction) else Fraction(repr(float(x)))


def lambda_star(alpha: float, beta: float, T: float) -> Fraction | None:
    """The right end of the real stable set (0, λ*) of Q_λ, or None if it is empty (αT ≥ β).

    docs/theory.md §8.1: for real λ > 0 the Jury conditions of Q_λ reduce to αT < β and
    λ T (2β − αT) < 4.
    """
    a, b, t = _q(alpha), _q(beta), _q(T)
    if not a * t < b:
        return None
    return 4 / (t * (2 * b - a * t))


def _point_test(
    x: Fraction, y: Fraction, g: tuple[Fraction, Fraction, Fraction], r: Fraction
) -> bool:
    """Both roots of Q_λ, λ = x + iy, in |s| < r: Schur–Cohn, exactly (docs/theory.md §8.1).

    For the monic s² + b1 s + b0 with b1 = a1/r, b0 = a0/r² (the roots of Q_λ(rs)/r²), stable
    ⇔ |b0| < 1 and |b1 − b0·conj(b1)| < 1 − |b0|². With u = βT, q = βT − αT²
    (a1 = uλ − 2, a0 = 1 − qλ) these read N > 0 and r²(P² + Q²) < N² for
    N = r⁴ − (1 − qx)² − q²y², P = (r² − 1)(ux − 2) + qu(x² + y²) − 2qx, Q = y(u(r² + 1) − 2q).
    """
    a, b, t = g
    u, q = b * t, b * t - a * t * t
    r2 = r * r
    n = r2 * r2 - (1 - q * x) ** 2 - q * q * y * y
    if not n > 0:
        return False
    p = (r2 - 1) * (u * x - 2) + q * u * (x * x + y * y) - 2 * q * x
    qq = y * (u * (r2 + 1) - 2 * q)
    return r2 * (p * p + qq * qq) < n * n


def point_stable(lam: Fraction, alpha: float, beta: float, T: float, r: Fraction) -> bool:
    """Both roots of Q_λ in |s| < r, for a real rational λ, decided exactly."""
    return _point_test(lam, Fraction(0), (_q(alpha), _q(beta), _q(T)), r)


@dataclass(frozen=True)
class Disc:
    """A Gershgorin disc of M: centre K_ii (real), radius R_i, and how many rows share it."""

    centre: int
    radius: int
    rows: int


def disc_stable(d: Disc, alpha: float, beta: float, T: float, r: Fraction) -> bool:
    """Every λ of the closed disc d has ρ(Q_λ) < r, decided exactly (docs/theory.md §8.3).

    The centre must pass `point_stable`, and no λ of the disc may put a root of Q_λ on the
    circle |s| = r: with s = r·e^{iθ}, that is f(z) = A z² + B z + C > 0 on z = cos θ ∈ [−1, 1],
    where f = |p(s)|² − R²|u s + αT² − u|², p(s) = s² + (cu − 2)s + 1 − cu + cαT², u = βT.
    The roots move continuously with λ and the disc is connected, so together these are
    equivalent to the disc lying inside the stable set.
    """
    a, b, t = _q(alpha), _q(beta), _q(T)
    c, R = Fraction(d.centre), Fraction(d.radius)
    if not _point_test(c, Fraction(0), (a, b, t), r):
        return False
    if R == 0:
        return True
    u, e = b * t, a * t * t
    p1, p0 = c * u - 2, 1 - c * u + c * e
    d0 = e - u
    A = 4 * p0 * r * r
    B = 2 * p1 * r**3 + 2 * p1 * p0 * r - 2 * R * R * u * d0 * r
    C = r**4 + p1 * p1 * r * r + p0 * p0 - 2 * p0 * r * r - R * R * (u * u * r * r + d0 * d0)
    candidates = [Fraction(-1), Fraction(1)]
    if A > 0 and -2 * A < -B < 2 * A:
        candidates.append(-B / (2 * A))
    return all(A * z * z + B * z + C > 0 for z in candidates)


# --------------------------------------------------------------------------- enclosures


def _integer_weights(x: np.ndarray) -> np.ndarray:
    """Positive integer-valued weights ≤ 2^24 proportional to |x| (any positive vector is valid)."""
    x = np.abs(np.nan_to_num(np.asarray(x, dtype=float), nan=0.0, posinf=0.0))
    top = float(x.max()) if x.size else 0.0
    if not top > 0:
        return np.ones_like(x)
    return np.maximum(np.rint(x * (_SCALE / top)), 1.0)


@dataclass(frozen=True, eq=False)
class RealEnclosure:
    """Every eigenvalue of the symmetric blocks lies in [lo, hi] (lo = 0: no positive bound).

    How each end is proven, so that a certificate can say it (`auvform.sparsecert.BoundProof`):
    ``hi_weights`` (positive integers, one per row) for hi = max_i (|M|w)_i / w_i, or
    ``hi_sigma``, a dyadic σ with σI − M proven positive definite (Cholesky, §8.5; then
    hi = σ); likewise ``lo_weights`` (Collatz–Wielandt) or ``lo_sigma`` (M − σI ≻ 0), both
    None when lo = 0.
    """

    lo: float
    hi: float
    hi_method: str
    lo_method: str
    rows: int
    hi_weights: np.ndarray | None = None
    lo_weights: np.ndarray | None = None
    hi_sigma: float | None = None
    lo_sigma: float | None = None
    bandwidth: int | None = None  # of the Cholesky factorization, when one proved an end


def _ratio_bounds(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rigorous lower and upper bounds of num/den (exact integers below 2^53 in doubles): the
    correctly rounded quotient moved one ulp down or up (docs/theory.md §8.2)."""
    q = num / den
    return np.nextafter(q, -np.inf), np.nextafter(q, np.inf)


def _real_enclosure(
    k: np.ndarray, sub: sp.csr_matrix, iterations: int, solve: bool
) -> RealEnclosure:
    """Bounds on the spectrum of M_bd = diag(k) − sub, the symmetric block-diagonal rows (each
    row only sees columns of its own block)."""
    from scipy.sparse.linalg import cg

    ones = np.ones_like(k)
    # upper: Gershgorin (w = 1), then w from power iterations of |M| + I (work: iterations·nnz)
    rowsum = np.asarray(sub.sum(axis=1)).ravel()
    hi = float(np.max(_ratio_bounds(k + rowsum, ones)[1]))
    hi_method, hi_w = "gershgorin", ones
    w = np.ones_like(k)
    for _ in range(iterations):
        w = k * w + sub @ w + w
        w /= w.max()
    wi = _integer_weights(w)
    hw = float(np.max(_ratio_bounds(k * wi + sub @ wi, wi)[1]))
    if hw < hi:
        hi, hi_method, hi_w = hw, "weighted-gershgorin", wi
    # lower: Collatz–Wielandt with v ≈ M⁻¹1 (conjugate gradients, fixed iteration count)
    m = sp.diags(k).tocsr() - sub
    lo, lo_method, lo_w = 0.0, "none", None
    gersh_lo = float(np.min(_ratio_bounds(k - rowsum, ones)[0]))
    if gersh_lo > 0:
        lo, lo_method, lo_w = gersh_lo, "gershgorin", ones
    pre = sp.diags(1.0 / np.maximum(k, 1.0))
    v = np.ones_like(k)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a singular block (unreachable followers) breaks CG
        for _ in range(3 if solve else 0):  # M⁻¹1, then two steps of inverse iteration
            v, _ = cg(m, v / v.max(), rtol=1e-10, maxiter=max(50, 20 * iterations), M=pre)
            v = np.maximum(np.nan_to_num(v, nan=0.0, posinf=0.0, neginf=0.0), 0.0)
            if not v.max() > 0:
                v = np.ones_like(k)
                break
    vi = _integer_weights(np.maximum(v, 0.0))
    cw = float(np.min(_ratio_bounds(k * vi - sub @ vi, vi)[0]))
    if cw > lo:
        lo, lo_method, lo_w = cw, "collatz-wielandt", vi
    if not lo > 0:
        lo, lo_method, lo_w = 0.0, "none", None
    return RealEnclosure(lo, hi, hi_method, lo_method, int(k.size), hi_w, lo_w)


def _rayleigh(k: np.ndarray, sub: sp.csr_matrix, iterations: int) -> tuple[Fraction, np.ndarray]:
    """An exact lower bound on λ_max of the symmetric rows, and its integer vector x: xᵀMx / xᵀx
    for x from power iterations of M (the Rayleigh quotient of a symmetric matrix is ≤ λ_max)."""
    x = np.where(np.arange(k.size) % 2 == 0, 1.0, -1.0)
    for _ in range(iterations):
        x = k * x - sub @ x
        x /= np.abs(x).max()
    xi = np.sign(x) * _integer_weights(x)
    mx = k * xi - sub @ xi  # exact: integers below 2^53
    num = int(np.dot(mx.astype(np.int64).astype(object), xi.astype(np.int64).astype(object)))
    den = int(np.dot(xi.astype(np.int64).astype(object), xi.astype(np.int64).astype(object)))
    return Fraction(num, den), xi.astype(np.int64)


# --------------------------------------------------------------------------- structure


@dataclass(frozen=True, eq=False)
class LargeAnalysis:
    """The structure and spectrum enclosure of one topology (no gains, no verdict)."""

    name: str
    n: int
    edges: int
    leader_links: int
    undirected: bool
    components: int
    largest_component: int
    unreachable: int
    first_unreachable: tuple[int, ...]
    singleton_values: tuple[int, ...]  # distinct K_ii of singleton SCCs
    real: RealEnclosure | None
    discs: tuple[Disc, ...]
    blocks: tuple[Any, ...] = ()  # `auvform.largeblocks.ExactBlock`: small directed SCCs


@dataclass(frozen=True, eq=False)
class Structure:
    """One topology's structure, with the arrays the deciders need beside the enclosure.

    ``Kd`` the diagonal of K, ``ain`` the in-block edges only (M is block triangular over the
    SCCs, and M_bd = diag(K) − ain has the same spectrum), ``label`` the SCC of each follower,
    ``single`` / ``real_rows`` / ``disc_rows`` the masks of singleton, symmetric and disc rows.
    """

    top: SparseTopology
    analysis: LargeAnalysis
    Kd: np.ndarray
    ain: sp.csr_matrix
    label: np.ndarray
    single: np.ndarray
    real_rows: np.ndarray
    disc_rows: np.ndarray

    def symmetric(self) -> tuple[np.ndarray, sp.csr_matrix]:
        """(K, in-block A) restricted to the symmetric rows, in follower order."""
        idx = np.flatnonzero(self.real_rows)
        sub = self.ain if idx.size == self.ain.shape[0] else self.ain[idx][:, idx].tocsr()
        return self.Kd[idx], sub

    def rayleigh(self, iterations: int = 30) -> tuple[Fraction, np.ndarray]:
        """An exact Rayleigh quotient of the symmetric rows and its integer vector (`_rayleigh`)."""
        return _rayleigh(*self.symmetric(), iterations)


def structure(top: SparseTopology, iterations: int = 30, *, real: bool = True) -> Structure:
    """Reachability, SCCs, the block split and the enclosures (no gains needed).

    ``real`` False leaves out the symmetric blocks' enclosure (a delay fleet does not use it).
    ``iterations`` bounds the power and inverse iterations (each O(edges)): work, never seconds.
    """
    from auvform._threads import single_blas
    from auvform.largeblocks import exact_blocks

    with single_blas():  # fixed summation order, no waiting on a busy second core
        n = top.n
        Kd = top.K
        reach = reachable_mask(top)
        unreachable = np.flatnonzero(~reach)
        ncomp, label = strong_components(top)
        sizes = np.bincount(label, minlength=ncomp)
        coo = top.adjacency.tocoo()
        inblock = label[coo.row] == label[coo.col]
        ri, ci = coo.row[inblock], coo.col[inblock]
        del coo
        ain = sp.csr_matrix((np.ones(ri.size), (ri, ci)), shape=(n, n))
        # symmetric blocks: every in-block edge has its reverse (rows where A_in − A_inᵀ ≠ 0
        # are in asymmetric blocks)
        diff = (ain - ain.T.tocsr()).tocsr()
        diff.eliminate_zeros()
        asym_blocks = np.unique(label[np.flatnonzero(np.diff(diff.indptr))])
        undirected = bool(inblock.all() and diff.nnz == 0)
        del diff
        single = sizes[label] == 1
        disc_rows = np.isin(label, asym_blocks) & ~single
        real_rows = ~single & ~disc_rows
        svals = tuple(int(x) for x in np.unique(Kd[np.flatnonzero(single)]))
        enc = None
        if real and real_rows.any():
            idx = np.flatnonzero(real_rows)
            sub = ain if idx.size == n else ain[idx][:, idx].tocsr()
            enc = _real_enclosure(Kd[idx], sub, iterations, not unreachable.size)
        blocks, disc_rows = exact_blocks(Kd, ain, label, disc_rows)
        discs: tuple[Disc, ...] = ()
        if disc_rows.any():
            rs = np.diff(ain.indptr)[disc_rows].astype(np.int64)
            ks = Kd[disc_rows].astype(np.int64)
            pairs, counts = np.unique(np.stack([ks, rs], axis=1), axis=0, return_counts=True)
            discs = tuple(Disc(int(p[0]), int(p[1]), int(c)) for p, c in zip(pairs, counts))
    a = LargeAnalysis(
        name=top.name,
        n=n,
        edges=top.edges,
        leader_links=int(np.count_nonzero(top.leader_links)),
        undirected=undirected,
        components=ncomp,
        largest_component=int(sizes.max()) if ncomp else 0,
        unreachable=int(unreachable.size),
        first_unreachable=tuple(int(i) + 1 for i in unreachable[:20]),
        singleton_values=svals,
        real=enc,
        discs=discs,
        blocks=blocks,
    )
    return Structure(top, a, Kd, ain, label, single, real_rows, disc_rows)


def enclose(top: SparseTopology, *, iterations: int = 30) -> LargeAnalysis:
    """Reachability, components and the spectrum enclosure of one topology (no verdict)."""
    return structure(top, iterations).analysis


def tight_enclosure(st: Structure, star: Fraction | None) -> tuple[LargeAnalysis, Any]:
    """The enclosure with the symmetric blocks bounded by Lanczos and Cholesky (§8.5), and the
    `auvform.sparseeig.SymmetricBounds` found (None without symmetric blocks).

    A proven Cholesky end replaces the cheap one when it is tighter; its bound is σ itself
    (σI − M ≻ 0 proves λ_max < σ), which is what a certificate states. ``star`` is λ* of the
    gains (None: any; σ is then tried just above Lanczos' λ_max only).
    """
    from auvform.sparseeig import symmetric_bounds

    a, real = st.analysis, st.analysis.real
    if real is None:
        return a, None
    k, sub = st.symmetric()
    sb = symmetric_bounds((sp.diags(k) - sub).tocsr(), star)
    if sb.rejected or sb.sigma_hi is None:
        return a, sb
    lo, lo_how, lo_w, lo_s = real.lo, real.lo_method, real.lo_weights, None
    if sb.sigma_lo is not None and sb.sigma_lo > lo:
        lo, lo_how, lo_w, lo_s = sb.sigma_lo, "cholesky", None, sb.sigma_lo
    hi, hi_how, hi_w, hi_s = real.hi, real.hi_method, real.hi_weights, None
    if sb.sigma_hi < hi:
        hi, hi_how, hi_w, hi_s = sb.sigma_hi, "cholesky", None, sb.sigma_hi
    tight = RealEnclosure(lo, hi, hi_how, lo_how, real.rows, hi_w, lo_w, hi_s, lo_s, sb.bandwidth)
    return replace(a, real=tight), sb


# --------------------------------------------------------------------------- rate and verdicts


_LADDER = (Fraction(1, 10**6), Fraction(1, 10**4), Fraction(1, 10**3), Fraction(1, 100))


def quadratic_root_moduli_of(lams: np.ndarray, alpha: float, beta: float, T: float) -> np.ndarray:
    """ρ(Q_λ) for each λ (floating point: estimates only)."""
    from auvform.spectra import quadratic_root_moduli

    return np.asarray(quadratic_root_moduli(lams, alpha, beta, T)).reshape(-1)


def pieces_rate(a: LargeAnalysis, alpha: float, beta: float, T: float) -> float | None:
    """A proven upper bound on ρ(P): the first r of a ladder above the floating-point estimate
    for which every piece is shown inside {ρ(Q_λ) < r} (an exact block: its χ_c Schur stable
    at radius r); None if none below 1 is shown."""
    from auvform.largeblocks import block_stable

    real, discs, blocks = a.real, a.discs, a.blocks
    points = [Fraction(k) for k in a.singleton_values]
    if real is not None:
        if not real.lo > 0:
            return None  # eigenvalues may approach 0, where ρ(Q_λ) → 1
        points += [Fraction(real.lo), Fraction(real.hi)]
    est = max(
        [float(quadratic_root_moduli_of(np.array([float(p)]), alpha, beta, T)[0]) for p in points]
        + [0.0]
    )
    for b in blocks:
        est = max(
            est, float(np.max(quadratic_root_moduli_of(np.array(b.eigenvalues), alpha, beta, T)))
        )
    th = np.linspace(0.0, math.pi, 257)
    for d in discs:  # log ρ(Q_λ) is subharmonic in λ: the estimate looks at the boundary
        lam = d.centre + d.radius * np.exp(1j * th)
        est = max(est, float(np.max(quadratic_root_moduli_of(lam, alpha, beta, T))))
    base = Fraction(est)
    for step in _LADDER:
        r = base + (1 - base) * step if base < 1 else Fraction(1)
        if r >= 1:
            return None
        if (
            all(point_stable(p, alpha, beta, T, r) for p in points)
            and all(disc_stable(d, alpha, beta, T, r) for d in discs)
            and all(block_stable(b, alpha, beta, T, r) for b in blocks)
        ):
            return float(r)
    return None


def certify_pieces(
    a: LargeAnalysis, alpha: float, beta: float, T: float
) -> tuple[bool, float | None]:
    """(certified, proven rate) for the enclosure of ``a`` at one gain point, exactly.

    Singletons by Schur–Cohn, the real interval by its end h < λ*, discs by `disc_stable`,
    small directed blocks by their χ_c: a sweep or a margin search computes the enclosure once
    and tests every gain point on it.
    """
    from auvform.largeblocks import block_stable

    one = Fraction(1)
    if a.unreachable:
        return False, None
    if not all(point_stable(Fraction(k), alpha, beta, T, one) for k in a.singleton_values):
        return False, None
    if a.real is not None:
        star = lambda_star(alpha, beta, T)
        if star is None or not Fraction(a.real.hi) < star:
            return False, None
    if not all(disc_stable(d, alpha, beta, T, one) for d in a.discs):
        return False, None
    if not all(block_stable(b, alpha, beta, T, one) for b in a.blocks):
        return False, None
    return True, pieces_rate(a, alpha, beta, T)


def pieces_verdict(
    a: LargeAnalysis, lower: Fraction | None, alpha: float, beta: float, T: float
) -> str:
    """The verdict the enclosure proves at one gain point: "certified" (`certify_pieces`),
    "rejected" (some follower unreachable, a singleton or small block exactly unstable, or
    ``lower`` — an exact Rayleigh quotient, a lower bound on λ_max of the symmetric blocks —
    at or above λ*), else "inconclusive"."""
    from auvform.largeblocks import block_stable

    one = Fraction(1)
    if a.unreachable:
        return "rejected"
    if not all(point_stable(Fraction(k), alpha, beta, T, one) for k in a.singleton_values):
        return "rejected"
    if not all(block_stable(b, alpha, beta, T, one) for b in a.blocks):
        return "rejected"
    if certify_pieces(a, alpha, beta, T)[0]:
        return "certified"
    star = lambda_star(alpha, beta, T)
    if a.real is not None and lower is not None and lower > 0 and (star is None or lower >= star):
        return "rejected"
    return "inconclusive"


# --------------------------------------------------------------------------- results


def topology_summary(a: LargeAnalysis) -> dict[str, Any]:
    """The JSON form of `auvform topology` for one large topology."""
    enclosure: dict[str, Any] = {
        "singleton_eigenvalues": list(a.singleton_values),
        "real": None
        if a.real is None
        else {
            "lo": a.real.lo,
            "hi": a.real.hi,
            "followers": a.real.rows,
            "method": [a.real.lo_method, a.real.hi_method],
        },
        "discs": [{"centre": d.centre, "radius": d.radius, "rows": d.rows} for d in a.discs],
        "exact_blocks": [
            {"size": b.size, "count": b.count, "followers": list(b.followers[:8])} for b in a.blocks
        ],
    }
    return {
        "name": a.name,
        "followers": a.n,
        "edges": a.edges,
        "leader_links": a.leader_links,
        "undirected": a.undirected,
        "components": a.components,
        "largest_component": a.largest_component,
        "reachable": a.unreachable == 0,
        "unreachable_count": a.unreachable,
        "unreachable": list(a.first_unreachable),
        "enclosure": enclosure,
    }


# --------------------------------------------------------------------------- simulation


@dataclass(frozen=True, eq=False)
class LargeSimulation:
    """A sampled simulation of one axis of the error system (§2) on a sparse topology.

    Only samples are kept: every ``stride``-th step the largest and RMS position error over
    all followers, and the errors of the ``followers`` watched (1-based), never the whole
    n × steps array.
    """

    n: int
    steps: int
    T: float
    delay: str
    stride: int
    times: np.ndarray
    max_error: np.ndarray
    rms_error: np.ndarray
    followers: tuple[int, ...]
    trajectories: np.ndarray  # (len(times), len(followers))
    tolerance: float
    diverged: bool

    @property
    def final_error(self) -> float:
        return float(self.max_error[-1])

    @property
    def growing(self) -> bool:
        """The largest error at the end is above its value at 90 % of the run."""
        k = int(0.9 * (self.max_error.size - 1))
        return bool(self.max_error[-1] > self.max_error[k] * (1 + 1e-9))

    @property
    def converged(self) -> bool:
        return not self.diverged and self.final_error <= self.tolerance and not self.growing


def simulate_large(
    top: SparseTopology,
    alpha: float,
    beta: float,
    T: float,
    steps: int,
    *,
    seed: int = 0,
    delay: tuple[int, int, bool] = (0, 0, False),
    samples: int = 200,
    watch: int = 8,
    tolerance: float | None = None,
) -> LargeSimulation:
    """Simulate E, F of controller (9), or (17) with delay, by CSR products: O(edges) per step.

    E(k+1) = E + T F; F(k+1) = F + T[−αK E − βK F + αA E(k−d) + (βA + αdT K) F(k−d)]
    (docs/theory.md §2; d = 0 is (10)). Initial position errors uniform in [−10, 10] m (seeded),
    velocity errors 0, the history before k = 0 equal to the initial state. ``delay`` is
    (min, max, varying): a fresh delay in min..max each sample when varying (seeded), else the
    constant max. The tolerance defaults to 2 % of the initial largest error.
    """
    n = top.n
    rng = np.random.default_rng(seed)
    E = rng.uniform(-10.0, 10.0, n)
    F = np.zeros(n)
    K = top.K
    A = top.adjacency
    dmin, dmax, varying = delay
    hist_e = np.repeat(E[None, :], dmax + 1, axis=0) if dmax else None
    hist_f = np.zeros((dmax + 1, n)) if dmax else None
    stride = max(1, -(-steps // max(1, samples)))  # ceil: at most ``samples`` + 2 samples
    idx = np.unique(np.linspace(0, n - 1, min(watch, n)).round().astype(np.int64))
    times, mx, rms, traj = (
        [0.0],
        [float(np.abs(E).max())],
        [float(np.sqrt(np.mean(E * E)))],
        [E[idx]],
    )
    tol = 0.02 * mx[0] if tolerance is None else tolerance
    diverged = False
    for k in range(steps):
        if dmax:
            assert hist_e is not None and hist_f is not None
            d = int(rng.integers(dmin, dmax + 1)) if varying else dmax
            slot = k % (dmax + 1)
            hist_e[slot], hist_f[slot] = E, F
            old = (k - d) % (dmax + 1)
            Ed, Fd = hist_e[old], hist_f[old]
            dF = -alpha * K * E - beta * K * F + alpha * (A @ Ed)
            dF += beta * (A @ Fd) + alpha * d * T * K * Fd
        else:
            dF = -alpha * (K * E - A @ E) - beta * (K * F - A @ F)
        E = E + T * F
        F = F + T * dF
        if (k + 1) % stride == 0 or k + 1 == steps:
            m = float(np.abs(E).max())
            times.append((k + 1) * T)
            mx.append(m)
            rms.append(float(np.sqrt(np.mean(E * E))))
            traj.append(E[idx])
            if not m < 1e8:
                diverged = True
                break
    what = "none" if not dmax else (f"random {dmin}..{dmax}" if varying else f"constant {dmax}")
    return LargeSimulation(
        n,
        steps,
        T,
        what,
        stride,
        np.array(times),
        np.array(mx),
        np.array(rms),
        tuple(int(i) + 1 for i in idx),
        np.array(traj),
        tol,
        diverged,
    )


# --------------------------------------------------------------------------- sweep


@dataclass(frozen=True, eq=False)
class LargeSweep:
    """ρ estimated over the enclosure on an (α, β, T) grid, and the best points certified.

    Without discs the enclosure is a set of points and one interval, and by the quasiconvexity
    of ρ(Q_λ) in real λ (docs/theory.md §8.1) its largest ρ is attained at the singleton values
    and the interval's two ends: ``rho`` is then ρ over the enclosure (in floating point), an
    upper bound on ρ(P). With discs their boundary is sampled (``exact`` False): an estimate that
    only ranks the points; every reported best point is certified by the exact tests.
    """

    alpha: np.ndarray
    beta: np.ndarray
    T: np.ndarray
    rho: np.ndarray
    exact: bool
    best: tuple[dict[str, Any], ...]


def sweep_large(
    a: LargeAnalysis, alpha: np.ndarray, beta: np.ndarray, T: np.ndarray, top: int = 5
) -> LargeSweep:
    """Evaluate the enclosure of ``a`` on the grid, then certify the ``top`` best points."""
    from auvform.spectra import quadratic_root_moduli

    pts: list[complex] = [complex(k) for k in a.singleton_values]
    if a.real is not None:
        pts += [complex(max(a.real.lo, 0.0)), complex(a.real.hi)]
    th = np.linspace(0.0, math.pi, 65)
    for d in a.discs:
        pts += list(d.centre + d.radius * np.exp(1j * th))
    for b in a.blocks:
        pts += list(b.eigenvalues)
    lam = np.array(pts or [0j])
    rho = np.empty((alpha.size, beta.size, T.size))
    for i, al in enumerate(alpha):  # one α at a time: memory β·T·points
        rho[i] = quadratic_root_moduli(
            lam, np.full((beta.size, T.size), al), beta[:, None], T[None, :]
        ).max(axis=-1)
    if a.unreachable:
        rho[:] = 1.0
    order = np.argsort(rho, axis=None, kind="stable")
    best: list[dict[str, Any]] = []
    for flat in order[: max(top * 4, top)]:
        if len(best) >= top or not rho.flat[flat] < 1:
            break
        i, j, k = np.unravel_index(flat, rho.shape)
        g = (float(alpha[i]), float(beta[j]), float(T[k]))
        ok, rate = certify_pieces(a, *g)
        best.append(
            {
                "alpha": g[0],
                "beta": g[1],
                "T": g[2],
                "rho_estimate": float(rho.flat[flat]),
                "verdict": "certified" if ok else "inconclusive",
                "rate": rate,
            }
        )
    return LargeSweep(alpha, beta, T, rho, not a.discs and not a.blocks, tuple(best))
