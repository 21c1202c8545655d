"""Large fleets on sparse matrices: topology, sound eigenvalue enclosures of M and the verdict.

Fleets above `auvform.limits.MAX_FOLLOWERS` followers give their graphs in ``edges_file``
(`auvform.edges`); the loader gives them as `SparseTopology` (CSR adjacency, no n × n matrix
anywhere) and the commands dispatch here. The mathematics is docs/theory.md §8:

* Reachability by breadth-first search from a virtual leader node; SCCs by
  `scipy.sparse.csgraph.connected_components` (M is block triangular over them, §4).
* Singleton SCCs give the eigenvalue K_ii of M exactly: decided by the rational Schur–Cohn test
  of `auvform.structure` (a directed tree is decided exactly, either way).
* SCC blocks whose edges are all two-way are symmetric M-matrices: their eigenvalues lie in
  [ℓ, u] with u = max_i (|M|w)_i / w_i (Gershgorin is w = 1) and ℓ = min_i (Mv)_i / v_i
  (Collatz–Wielandt) for positive integer vectors w, v, evaluated exactly (§8.2). With every
  follower reachable the blocks are nonsingular, so their eigenvalues are in (0, u]; for real λ
  the stable set of Q_λ is the interval (0, λ*), λ* = 4 / (T(2β − αT)) when αT < β (§8.1),
  so u < λ* certifies them, and a Rayleigh quotient ≥ λ* (exact, integer vector) rejects;
  where these leave the margin open, Lanczos and a banded Cholesky of σI − M decide
  (`auvform.sparseeig`, §8.5).
* Directed blocks of ≤ 64 followers: exactly, either way (`auvform.largeblocks`). Larger
  ones: Gershgorin discs D(K_ii, R_i), R_i the in-block in-degree; whether a disc lies
  inside the stable set is decided exactly (its centre is stable and no λ of it puts a root of
  Q_λ on the unit circle: a quadratic in cos θ, §8.3). Certified when every disc is inside,
  never rejected on a disc.
* The rate: the smallest r on a fixed ladder for which every piece of the enclosure is shown
  inside {λ : ρ(Q_λ) < r} by the same exact tests — a proven upper bound on ρ(P).

Every budget counts work (iterations of O(edges) each), so a verdict does not depend on the
machine or its load.

Example
-------
>>> import numpy as np
>>> ring = SparseTopology.from_arrays(
...     "ring", 6, np.array([0, 3]), np.array([0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]),
...     np.array([1, 5, 0, 2, 1, 3, 2, 4, 3, 5, 4, 0]))
>>> a = analyze(ring, 0.25, 0.92, 0.2)
>>> a.verdict, a.undirected, a.components
('certified', True, 1)
>>> lam = np.linalg.eigvalsh(np.diag(ring.K) - ring.adjacency.toarray())  # dense, small n only
>>> bool(a.real is not None and a.real.lo <= lam.min() and lam.max() <= a.real.hi)
True
>>> a.rate is not None and a.rate < 1
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

import numpy as np
import scipy.sparse as sp

__all__ = [
    "Disc",
    "LargeAnalysis",
    "RealEnclosure",
    "SparseTopology",
    "analyze",
    "certify_large",
    "disc_stable",
    "enclose",
    "lambda_star",
    "point_stable",
    "reachable_mask",
    "strong_components",
    "topology_summary",
]

_SCALE = float(1 << 24)  # integer weights ≤ 2^24 keep every sum below 2^53: exact in doubles


@dataclass(frozen=True, eq=False)
class SparseTopology:
    """One topology of a large fleet: the leader links and the receive graph in CSR form.

    ``leader_links`` is the 0/1 vector b_i0 (int8), ``adjacency`` the CSR matrix A (float64
    ones; a_ij = 1 when follower i receives from follower j, row = receiver).
    """

    name: str
    n: int
    leader_links: np.ndarray
    adjacency: sp.csr_matrix

    @classmethod
    def from_arrays(
        cls, name: str, n: int, leader: np.ndarray, i: np.ndarray, j: np.ndarray
    ) -> SparseTopology:
        """From 0-based leader followers and receive edges (i ← j), checked elsewhere."""
        b = np.zeros(n, dtype=np.int8)
        b[np.asarray(leader, dtype=np.int64)] = 1
        b.setflags(write=False)
        i = np.asarray(i, dtype=np.int32)
        j = np.asarray(j, dtype=np.int32)
        a = sp.csr_matrix((np.ones(i.size), (i, j)), shape=(n, n))
        a.sum_duplicates()
        return cls(name, n, b, a)

    @property
    def edges(self) -> int:
        """Number of receive edges."""
        return int(self.adjacency.nnz)

    @property
    def K(self) -> np.ndarray:
        """Diagonal of K = B + D (integers, as float64)."""
        return np.asarray(self.leader_links, dtype=float) + np.diff(self.adjacency.indptr)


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


@dataclass(frozen=True)
class RealEnclosure:
    """Every eigenvalue of the symmetric blocks lies in [lo, hi] (lo = 0: no positive bound)."""

    lo: float
    hi: float
    hi_method: str
    lo_method: str
    rows: int


def _ratio_bounds(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rigorous lower and upper bounds of num/den (exact integers below 2^53 in doubles): the
    correctly rounded quotient moved one ulp down or up (docs/theory.md §8.2)."""
    q = num / den
    return np.nextafter(q, -np.inf), np.nextafter(q, np.inf)


def _real_enclosure(
    Kd: np.ndarray, Ain: sp.csr_matrix, rows: np.ndarray, iterations: int, solve: bool
) -> RealEnclosure:
    """Bounds on the spectrum of M_bd = diag(K) − A_in restricted to the (symmetric, block-
    diagonal) rows ``rows``: the rows only see columns of their own blocks."""
    from scipy.sparse.linalg import cg

    sub = Ain if rows.size == Ain.shape[0] else Ain[rows][:, rows].tocsr()
    k = Kd[rows]
    # upper: Gershgorin (w = 1), then w from power iterations of |M| + I (work: iterations·nnz)
    rowsum = np.asarray(sub.sum(axis=1)).ravel()
    hi = float(np.max(_ratio_bounds(k + rowsum, np.ones_like(k))[1]))
    hi_method = "gershgorin"
    w = np.ones_like(k)
    for _ in range(iterations):
        w = k * w + sub @ w + w
        w /= w.max()
    wi = _integer_weights(w)
    hw = float(np.max(_ratio_bounds(k * wi + sub @ wi, wi)[1]))
    if hw < hi:
        hi, hi_method = hw, "weighted-gershgorin"
    # lower: Collatz–Wielandt with v ≈ M⁻¹1 (conjugate gradients, fixed iteration count)
    m = sp.diags(k).tocsr() - sub
    lo, lo_method = 0.0, "none"
    gersh_lo = float(np.min(_ratio_bounds(k - rowsum, np.ones_like(k))[0]))
    if gersh_lo > 0:
        lo, lo_method = gersh_lo, "gershgorin"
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
        lo, lo_method = cw, "collatz-wielandt"
    return RealEnclosure(max(lo, 0.0), hi, hi_method, lo_method, int(rows.size))


def _rayleigh(Kd: np.ndarray, Ain: sp.csr_matrix, rows: np.ndarray, iterations: int) -> Fraction:
    """An exact lower bound on λ_max of the symmetric rows: xᵀMx / xᵀx for an integer x
    from power iterations of M (the Rayleigh quotient of a symmetric matrix is ≤ λ_max)."""
    sub = Ain if rows.size == Ain.shape[0] else Ain[rows][:, rows].tocsr()
    k = Kd[rows]
    x = np.where(np.arange(k.size) % 2 == 0, 1.0, -1.0)
    for _ in range(iterations):
        x = k * x - sub @ x
        x /= np.abs(x).max()
    xi = np.sign(x) * _integer_weights(x)
    mx = k * xi - sub @ xi  # exact: integers below 2^53
    num = int(np.dot(mx.astype(np.int64).astype(object), xi.astype(np.int64).astype(object)))
    den = int(np.dot(xi.astype(np.int64).astype(object), xi.astype(np.int64).astype(object)))
    return Fraction(num, den)


# --------------------------------------------------------------------------- analysis


@dataclass(frozen=True)
class LargeAnalysis:
    """What the sparse path found for one topology (no delay)."""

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
    verdict: Literal["certified", "rejected", "inconclusive"] = "inconclusive"
    rate: float | None = None
    reason: str = ""
    witness_lambda: complex | float | None = None
    witness_proof: str | None = None
    witness_component: tuple[int, ...] | None = None
    checks: tuple[tuple[str, bool | None, str, str], ...] = field(default=())
    blocks: tuple[Any, ...] = ()  # `auvform.largeblocks.ExactBlock`: small directed SCCs


_LADDER = (Fraction(1, 10**6), Fraction(1, 10**4), Fraction(1, 10**3), Fraction(1, 100))


def _rho(lam: float, alpha: float, beta: float, T: float) -> float:
    from auvform.spectra import quadratic_root_moduli

    return float(quadratic_root_moduli(np.array([lam]), alpha, beta, T).ravel()[0])


@dataclass(frozen=True, eq=False)
class _Structure:
    base: dict[str, Any]
    Kd: np.ndarray
    ain: sp.csr_matrix
    single: np.ndarray
    real_rows: np.ndarray
    disc_rows: np.ndarray


def _structure(top: SparseTopology, iterations: int) -> _Structure:
    """Reachability, SCCs, the block split and the enclosures (no gains needed)."""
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
    # symmetric blocks: every in-block edge has its reverse (rows where A_in − A_inᵀ ≠ 0 are
    # in asymmetric blocks)
    diff = (ain - ain.T.tocsr()).tocsr()
    diff.eliminate_zeros()
    asym_blocks = np.unique(label[np.flatnonzero(np.diff(diff.indptr))])
    undirected = bool(inblock.all() and diff.nnz == 0)
    del diff
    single = sizes[label] == 1
    disc_rows = np.isin(label, asym_blocks) & ~single
    real_rows = ~single & ~disc_rows
    singles = np.flatnonzero(single)
    svals = tuple(int(x) for x in np.unique(Kd[singles]))
    real = (
        _real_enclosure(Kd, ain, np.flatnonzero(real_rows), iterations, not unreachable.size)
        if real_rows.any()
        else None
    )
    from auvform.largeblocks import exact_blocks

    blocks, disc_rows = exact_blocks(Kd, ain, label, disc_rows)
    discs: tuple[Disc, ...] = ()
    if disc_rows.any():
        rs = np.diff(ain.indptr)[disc_rows].astype(np.int64)
        ks = Kd[disc_rows].astype(np.int64)
        pairs, counts = np.unique(np.stack([ks, rs], axis=1), axis=0, return_counts=True)
        discs = tuple(Disc(int(p[0]), int(p[1]), int(c)) for p, c in zip(pairs, counts))
    base: dict[str, Any] = {
        "name": top.name,
        "n": n,
        "edges": top.edges,
        "leader_links": int(np.count_nonzero(top.leader_links)),
        "undirected": undirected,
        "components": ncomp,
        "largest_component": int(sizes.max()) if ncomp else 0,
        "unreachable": int(unreachable.size),
        "first_unreachable": tuple(int(i) + 1 for i in unreachable[:20]),
        "singleton_values": svals,
        "real": real,
        "discs": discs,
        "blocks": blocks,
    }
    return _Structure(base, Kd, ain, single, real_rows, disc_rows)


def enclose(top: SparseTopology, *, iterations: int = 30) -> LargeAnalysis:
    """Reachability, components and the spectrum enclosure of one topology (no verdict)."""
    from auvform._threads import single_blas

    with single_blas():
        return LargeAnalysis(**_structure(top, iterations).base)


def _singleton_check(
    svals: tuple[int, ...],
    followers: int,
    alpha: float,
    beta: float,
    T: float,
    checks: list[tuple[str, bool | None, str, str]],
) -> int | None:
    """The first K_ii of a singleton SCC whose Q_λ (λ = K_ii) is not Schur stable, exactly
    (rational Schur–Cohn), or None; the check is appended when there are singletons."""
    from auvform.exact import schur_stable
    from auvform.structure import scalar_delay_charpoly

    bad = next(
        (k for k in svals if not schur_stable(scalar_delay_charpoly(k, alpha, beta, T, 0))), None
    )
    if svals:
        checks.append(
            (
                "singleton components",
                bad is None,
                f"{followers} followers, λ = K_ii ∈ {{{', '.join(map(str, svals[:8]))}"
                + (", …" if len(svals) > 8 else "")
                + "}: "
                + ("all stable" if bad is None else f"λ = {bad} unstable"),
                "scc-exact",
            )
        )
    return bad


def _real_check(
    real: RealEnclosure,
    star: Fraction | None,
    rows: tuple[np.ndarray, sp.csr_matrix, np.ndarray],
    iterations: int,
    checks: list[tuple[str, bool | None, str, str]],
) -> tuple[bool | None, Fraction | None, RealEnclosure]:
    """The symmetric blocks: inside the stable set (0, λ*) by the enclosure (True), outside
    by an exact Rayleigh quotient ≥ λ* (False, with that quotient), or neither (None).

    When the cheap enclosure and the power-iteration quotient leave it open, the Lanczos and
    Cholesky bounds of `auvform.sparseeig` decide (docs/theory.md §8.5); the enclosure they
    prove replaces the cheap one (it also gives the rate)."""
    Kd, ain, real_rows = rows
    ok: bool | None = star is not None and Fraction(real.hi) < star
    witness = None
    how = real.hi_method
    if not ok:
        idx = np.flatnonzero(real_rows)
        rq = _rayleigh(Kd, ain, idx, iterations)
        if rq > 0 and (star is None or rq >= star):
            witness, ok, how = rq, False, "rayleigh"
        else:
            from auvform.sparseeig import symmetric_bounds

            sub = ain if idx.size == ain.shape[0] else ain[idx][:, idx].tocsr()
            sb = symmetric_bounds((sp.diags(Kd[idx]) - sub).tocsr(), star)
            ok = None
            if sb.rejected and sb.rayleigh is not None:
                witness, ok, how = sb.rayleigh, False, "lanczos-rayleigh"
            elif sb.hi is not None:
                lo, lo_how = real.lo, real.lo_method
                if sb.lo is not None and sb.lo > lo:
                    lo, lo_how = sb.lo, "cholesky"
                hi, hi_how = (sb.hi, "cholesky") if sb.hi < real.hi else (real.hi, real.hi_method)
                real = RealEnclosure(lo, hi, hi_how, lo_how, real.rows)
                ok = True if sb.certified else None
                how = "cholesky"
    lam_text = "none" if star is None else f"{float(star):.6g}"
    checks.append(
        (
            "symmetric blocks",
            ok,
            f"{real.rows} followers, eigenvalues in [{real.lo:.6g}, {real.hi:.6g}] "
            f"({real.lo_method} / {real.hi_method}); stable set (0, {lam_text})"
            + (f"; Rayleigh quotient {float(witness):.6g} is outside" if witness else ""),
            how,
        )
    )
    return ok, witness, real


def analyze(
    top: SparseTopology,
    alpha: float,
    beta: float,
    T: float,
    *,
    iterations: int = 30,
) -> LargeAnalysis:
    """Reachability, components, the enclosure and the no-delay verdict of one topology.

    ``iterations`` bounds the power and inverse iterations (each O(edges)): work, never seconds.
    """
    from auvform._threads import single_blas

    with single_blas():  # fixed summation order, no waiting on a busy second core
        st = _structure(top, iterations)
    base, Kd, ain, single, real_rows, disc_rows = (
        st.base,
        st.Kd,
        st.ain,
        st.single,
        st.real_rows,
        st.disc_rows,
    )
    unreachable_count = base["unreachable"]
    first = base["first_unreachable"]
    svals, real, discs = base["singleton_values"], base["real"], base["discs"]
    singles = np.flatnonzero(single)
    checks: list[tuple[str, bool | None, str, str]] = []
    checks.append(
        (
            "reachability",
            not unreachable_count,
            "every follower reaches the leader"
            if not unreachable_count
            else f"{unreachable_count} followers cannot reach the leader (first: "
            + ", ".join(map(str, first[:6]))
            + ")",
            "graph search",
        )
    )
    if unreachable_count:
        return LargeAnalysis(
            **base,
            verdict="rejected",
            reason="unreachable",
            checks=tuple(checks),
        )
    star = lambda_star(alpha, beta, T)
    one = Fraction(1)
    # singletons: exact (rational Schur–Cohn of Q_λ with λ = K_ii)
    bad_single = _singleton_check(svals, int(single.sum()), alpha, beta, T, checks)
    if bad_single is not None:
        i = int(singles[np.flatnonzero(Kd[singles] == bad_single)[0]])
        return LargeAnalysis(
            **base,
            verdict="rejected",
            reason="singleton",
            witness_lambda=float(bad_single),
            witness_proof="exact",
            witness_component=(i + 1,),
            checks=tuple(checks),
        )
    blocks = base["blocks"]
    if blocks:
        from auvform.largeblocks import block_stable

        bad = next((b for b in blocks if not block_stable(b, alpha, beta, T, one)), None)
        checks.append(
            (
                "directed blocks (exact)",
                bad is None,
                f"{sum(b.size * b.count for b in blocks)} followers in {len(blocks)} distinct "
                "strongly connected blocks of ≤ 64: "
                + ("all Schur stable" if bad is None else f"the block of {bad.size} unstable"),
                "scc-exact",
            )
        )
        if bad is not None:
            lams = np.array(bad.eigenvalues)
            worst = lams[int(np.argmax(quadratic_root_moduli_of(lams, alpha, beta, T)))]
            return LargeAnalysis(
                **base,
                verdict="rejected",
                reason="block",
                witness_lambda=complex(worst),
                witness_proof="exact",
                witness_component=bad.followers,
                checks=tuple(checks),
            )
    real_ok: bool | None = True
    if real is not None:
        real_ok, witness, real = _real_check(real, star, (Kd, ain, real_rows), iterations, checks)
        base["real"] = real
        if witness is not None:
            return LargeAnalysis(
                **base,
                verdict="rejected",
                reason="rayleigh",
                witness_lambda=float(witness),
                witness_proof="rayleigh",
                checks=tuple(checks),
            )
    discs_ok: bool | None = True
    if discs:
        discs_ok = all(disc_stable(d, alpha, beta, T, one) for d in discs)
        checks.append(
            (
                "directed blocks",
                True if discs_ok else None,
                f"{int(disc_rows.sum())} followers in {len(discs)} distinct Gershgorin discs "
                + ("inside the stable set" if discs_ok else "not all shown inside the stable set"),
                "gershgorin",
            )
        )
    if not (real_ok and discs_ok):
        return LargeAnalysis(
            **base,
            verdict="inconclusive",
            reason="enclosure",
            checks=tuple(checks),
        )
    rate = _rate(svals, real, discs, alpha, beta, T, blocks)
    return LargeAnalysis(
        **base, verdict="certified", rate=rate, reason="enclosure", checks=tuple(checks)
    )


def quadratic_root_moduli_of(lams: np.ndarray, alpha: float, beta: float, T: float) -> np.ndarray:
    """ρ(Q_λ) for each λ (floating point: estimates only)."""
    from auvform.spectra import quadratic_root_moduli

    return np.asarray(quadratic_root_moduli(lams, alpha, beta, T)).reshape(-1)


def _rate(
    svals: tuple[int, ...],
    real: RealEnclosure | None,
    discs: tuple[Disc, ...],
    alpha: float,
    beta: float,
    T: float,
    blocks: tuple[Any, ...] = (),
) -> float | None:
    """A proven upper bound on ρ(P): the first r of a ladder above the floating-point estimate
    for which every piece is shown inside {ρ(Q_λ) < r} (an exact block: its χ_c Schur stable
    at radius r); None if none below 1 is shown."""
    from auvform.largeblocks import block_stable

    points = [Fraction(k) for k in svals]
    if real is not None:
        if not real.lo > 0:
            return None  # eigenvalues may approach 0, where ρ(Q_λ) → 1
        points += [Fraction(real.lo), Fraction(real.hi)]
    est = max([_rho(float(p), alpha, beta, T) for p in points] + [0.0])
    for b in blocks:
        est = max(
            est, float(np.max(quadratic_root_moduli_of(np.array(b.eigenvalues), alpha, beta, T)))
        )
    if discs:
        from auvform.spectra import quadratic_root_moduli

        th = np.linspace(0.0, math.pi, 257)
        for d in discs:  # log ρ(Q_λ) is subharmonic in λ: the estimate looks at the boundary
            lam = d.centre + d.radius * np.exp(1j * th)
            est = max(est, float(np.max(quadratic_root_moduli(lam, alpha, beta, T))))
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


def _delay_singletons(
    values: tuple[int, ...], alpha: float, beta: float, T: float, d_min: int, d_max: int
) -> tuple[int, int] | None:
    """The first (K_ii, d) whose constant-delay scalar loop is not Schur stable, or None.

    Exact (`auvform.structure.scalar_delay_charpoly`, rational Schur–Cohn): with every SCC a
    singleton, every Φ_d is block triangular with these scalar loops on its diagonal
    (docs/theory.md §4), so a constant unknown delay in d_min..d_max is decided exactly.
    """
    from auvform.exact import schur_stable
    from auvform.structure import scalar_delay_charpoly

    for d in range(d_min, d_max + 1):
        for k in values:
            if not schur_stable(scalar_delay_charpoly(k, alpha, beta, T, d)):
                return k, d
    return None


@dataclass(frozen=True)
class _VaryingSingletons:
    """Time-varying delay on a fleet whose every SCC is one follower (`_varying_singletons`)."""

    stable: bool | None  # None: some value undecided
    upper: float  # JSR ≤ upper when stable
    lower: float
    worst: int  # the K_ii with the largest bound (or the unstable one)
    witness: Any  # switching.Witness of the unstable value, or None
    methods: tuple[str, ...]


def _varying_singletons(
    values: tuple[int, ...], alpha: float, beta: float, T: float, delay: Any, options: Any
) -> _VaryingSingletons:
    """Time-varying delay when every SCC is a single follower, from one scalar family per K_ii.

    Every mode R_d of the fleet is block triangular over its SCCs (docs/theory.md §4) with, for
    a singleton of K_ii = k, the diagonal block R_d(k) of the one-follower loop (size
    d_max + 2): the same block for every follower with the same k. The joint spectral radius of
    a block-triangular family is the largest of its diagonal-block families' (Jungers 2009,
    Prop. 1.5), so the fleet is stable under every delay sequence iff each family {R_d(k)}_d
    is; a product growing on one block grows on the fleet (ρ of a block-triangular product is
    the largest ρ of its diagonal blocks). Each family is decided by
    `auvform.switching.analyze_switching` (verified certificate, or proven witness replayed on
    the full one-follower lift), whatever the number of followers.
    """
    from auvform.certification.evidence import ModeRef
    from auvform.spectra import lifted_delay_matrix, reduced_delay_matrix
    from auvform.switching import analyze_switching
    from auvform.topology import Topology

    upper, lower, worst = -1.0, -1.0, values[0]
    methods: set[str] = set()
    undecided = False
    for k in values:
        one = Topology(f"K={k}", np.array([float(k)]), np.zeros((1, 1)))
        ds = delay.values
        sa = analyze_switching(
            [reduced_delay_matrix(one, alpha, beta, T, d, delay.max) for d in ds],
            [ModeRef(one.name, d) for d in ds],
            tol=getattr(options, "tol", 1e-9),
            max_depth=getattr(options, "search_depth", 8),
            replay_matrices=[lifted_delay_matrix(one, alpha, beta, T, d, delay.max) for d in ds],
        )
        lower = max(lower, sa.lower)
        if sa.verdict == "unstable" and sa.witness is not None:
            return _VaryingSingletons(False, sa.upper, sa.lower, k, sa.witness, (sa.upper_method,))
        if sa.verdict != "stable":
            undecided = True
        elif sa.upper > upper:
            upper, worst = sa.upper, k
        methods.add(sa.upper_method)
    return _VaryingSingletons(
        None if undecided else True, upper, lower, worst, None, tuple(sorted(methods))
    )


@dataclass(frozen=True)
class _DelayStep:
    """What one topology's delay analysis adds: its check, state, and a witness if any."""

    check: Any
    state: Literal["certified", "rejected", "inconclusive"]
    rate: float | None = None
    witness: Any = None
    message: str = ""
    method: str | None = None


def _varying_delay_step(
    top: SparseTopology, a: LargeAnalysis, g: Any, dl: Any, options: Any, many: bool
) -> _DelayStep:
    """Time-varying delay, every SCC one follower: `_varying_singletons`, as a check."""
    from auvform.certification import Check, DelayWitness

    vs = _varying_singletons(a.singleton_values, g.alpha, g.beta, g.T, dl, options)
    summary = (
        f"every follower its own SCC: time-varying delay {dl.min}..{dl.max}, one "
        f"family per K_ii ∈ {{{', '.join(map(str, a.singleton_values[:8]))}}}: "
        + (
            f"stable, JSR ≤ {vs.upper:.6f}"
            if vs.stable
            else (
                f"unstable at K = {vs.worst}"
                if vs.stable is False
                else f"undecided ({vs.lower:.6f} ≤ JSR)"
            )
        )
    )
    how = "scc families: " + "; ".join(vs.methods)
    label = f"{top.name}: time-varying delay" if many else "time-varying delay"
    check = Check(label, vs.stable, summary, {"method": how}, method=how)
    if vs.stable:
        return _DelayStep(check, "certified", vs.upper)
    if vs.stable is None:
        return _DelayStep(check, "inconclusive")
    w = vs.witness
    from auvform.agemodel import respects_age

    if not respects_age([int(ref.delay) for ref in w.sequence], dl.age):
        # the arbitrary model's witness rises faster than the file's age model allows: no
        # rejection (the certificate side of this path is valid for the age model too)
        check = Check(
            label,
            None,
            summary + f" under every delay sequence; its witness rises by more than {dl.age} "
            "per step, which the file's age model does not allow",
            {"method": how},
            method=how,
        )
        return _DelayStep(check, "inconclusive")
    witness = DelayWitness(
        tuple(int(ref.delay) for ref in w.sequence),
        w.growth,
        "lyapunov",
        top.name,
        w.proven_growth,
        w.replayed_growth,
    )
    message = (
        f"the loop of controller (17) grows ×{w.proven_growth:.6f} per step (proven) "
        f"under the delay sequence {', '.join(str(r.delay) for r in w.sequence[:12])}"
        f"{'…' if len(w.sequence) > 12 else ''} on topology {top.name!r}: a follower "
        f"with K = {vs.worst} is a strongly connected component on its own"
    )
    return _DelayStep(check, "rejected", None, witness, message, "scc families")


def _constant_delay_step(
    top: SparseTopology, a: LargeAnalysis, g: Any, dl: Any, many: bool
) -> _DelayStep:
    """A constant unknown delay, every SCC one follower: `_delay_singletons`, as a check."""
    from auvform.certification import Check, DelayWitness
    from auvform.structure import scalar_delay_charpoly

    bad = _delay_singletons(a.singleton_values, g.alpha, g.beta, g.T, dl.min, dl.max)
    summary = (
        f"every follower its own SCC: constant delay {dl.min}..{dl.max} × K_ii ∈ "
        f"{{{', '.join(map(str, a.singleton_values[:8]))}}} "
        + ("all Schur stable (exact)" if bad is None else f"unstable at K = {bad[0]}, d = {bad[1]}")
    )
    label = f"{top.name}: constant delay" if many else "constant delay"
    check = Check(label, bad is None, summary, {"method": "scc-exact"}, method="scc-exact")
    if bad is None:
        return _DelayStep(check, "certified")
    k, d = bad
    coeffs = [float(c) for c in scalar_delay_charpoly(k, g.alpha, g.beta, g.T, d)]
    rho = float(np.max(np.abs(np.roots(coeffs))))
    i = int(np.flatnonzero(top.K == k)[0]) + 1
    message = (
        f"the loop of controller (17) diverges with a constant delay of {d} samples "
        f"on topology {top.name!r}: follower {i} is a strongly connected component "
        f"on its own with K = {k}, and its scalar loop is unstable (exact "
        f"rational Schur–Cohn; ρ ≈ {rho:.6f})"
    )
    return _DelayStep(
        check, "rejected", None, DelayWitness((d,), rho, "exact", top.name), message, "scc-exact"
    )


def _large_verdict(
    fleet: Any, status: list[str], rates: list[float | None], checks: list[Any]
) -> tuple[str, str | None, str | None, float | None]:
    """The fleet's verdict from its topologies' states, with the message and method that
    replace a witness's (None: keep the witness's) and the proven rate when certified."""
    dl = fleet.delay
    delayed = dl is not None and dl.max > 0
    constant = delayed and not dl.varying
    many = len(fleet.sparse) > 1
    if "rejected" in status:
        return "rejected", None, None, None
    if not all(x == "certified" for x in status) or many:
        if delayed and "inconclusive" in status:
            return (
                "inconclusive",
                "delay on a large fleet is decided only when every strongly connected "
                "component is a single follower: the sparse path decides the loop without "
                "delay (the checks below) but has no certificate for controller (17) with "
                f"delay {dl.min}..{dl.max}" + (" (time-varying)" if dl.varying else ""),
                None,
                None,
            )
        if many:
            return (
                "inconclusive",
                "switching among the topologies of a large fleet is not supported: each "
                "topology is decided on its own below, not the switched system",
                None,
                None,
            )
        return (
            "inconclusive",
            "no sparse enclosure of the spectrum of B + L proves stability, and none proves "
            "instability (see the checks)",
            None,
            None,
        )
    rate = rates[0] if rates else None
    parts = sorted({c.method for c in checks if c.method and c.holds})
    if not delayed:
        message = (
            f"every eigenvalue of B + L ({fleet.followers} followers) is enclosed in the "
            "stable set of Theorem 1's Q_λ by the sparse bounds (" + ", ".join(parts) + ")"
        )
    elif constant:
        message = (
            f"every follower of the {fleet.followers} is its own strongly connected "
            f"component and every constant delay {dl.min}..{dl.max} gives Schur-stable "
            "scalar loops (exact)"
        )
    else:
        message = (
            f"every follower of the {fleet.followers} is its own strongly connected "
            f"component, and each one-follower loop is stable under every delay sequence "
            f"in {dl.min}..{dl.max} (verified certificates), so the fleet is (block-"
            f"triangular family): JSR ≤ {rate if rate is not None else float('nan'):.6f}"
        )
    return "certified", message, "sparse " + "+".join(parts), rate


def certify_large(fleet: Any, options: Any = None) -> Any:
    """The `CertifyResult` of a large fleet (``fleet.sparse``): the checks of `analyze`.

    Without delay, one topology: the verdict of `analyze`. A constant unknown delay
    (``varying: false``) is decided exactly when every SCC is a singleton (a directed tree,
    `_delay_singletons`). Otherwise delay, and switching among several topologies, are not
    supported here: the result is inconclusive (saying so) unless some topology alone is
    rejected (unreachable followers fail under any delay; without delay, an unstable topology
    fails when the fleet stays in it).
    """
    from auvform.certification import (
        CertifyResult,
        Check,
        EigenvalueWitness,
        UnreachableWitness,
        complete_gains,
    )

    g = complete_gains(fleet)
    checks: list[Any] = []
    witness: Any = None
    message = ""
    method: str | None = None
    rates: list[float | None] = []
    dl = fleet.delay
    delayed = dl is not None and dl.max > 0
    constant = delayed and not dl.varying
    many = len(fleet.sparse) > 1
    status: list[str] = []
    for top in fleet.sparse:
        a = analyze(top, g.alpha, g.beta, g.T)
        for name, holds, summary, how in a.checks:
            if delayed and name != "reachability":  # the no-delay loop only: says nothing here
                holds, summary = None, "without delay: " + summary
            label = f"{top.name}: {name}" if many else name
            checks.append(Check(label, holds, summary, {"method": how}, method=how))
        state = a.verdict if not delayed or a.reason == "unreachable" else "inconclusive"
        singletons = not a.unreachable and a.real is None and not a.discs and not a.blocks
        rate_here = a.rate if not delayed else None
        if delayed and singletons:
            step = (
                _constant_delay_step(top, a, g, dl, many)
                if constant
                else _varying_delay_step(top, a, g, dl, options, many)
            )
            checks.append(step.check)
            state, rate_here = step.state, step.rate
            if step.witness is not None and witness is None:
                witness, message, method = step.witness, step.message, step.method
        if state == "rejected" and witness is None:
            if a.reason == "unreachable":
                witness = UnreachableWitness(top.name, a.first_unreachable)
                message = (
                    f"{a.unreachable} followers of topology {top.name!r} (first "
                    f"{', '.join(map(str, a.first_unreachable[:6]))}) receive nothing that leads "
                    "back to the leader, so their error never decays"
                )
                method = "graph search"
            else:
                lam = complex(a.witness_lambda or 0.0)
                comp = a.witness_component
                witness = EigenvalueWitness(
                    top.name,
                    lam,
                    float(quadratic_root_moduli_of(np.array([lam]), g.alpha, g.beta, g.T)[0]),
                    a.witness_proof or "exact",
                    comp,
                )
                how = (
                    "the Rayleigh quotient of an integer vector (exact) bounds λ_max below"
                    if not comp
                    else f"follower {comp[0]} is a strongly connected component on its own, so "
                    "λ is an eigenvalue exactly"
                    if len(comp) == 1
                    else f"followers {', '.join(map(str, comp[:6]))}{', …' if len(comp) > 6 else ''}"
                    " form a strongly connected block whose factor of det(sI − P) has a root on "
                    "or outside the unit circle (exact Schur–Cohn); λ is its worst eigenvalue "
                    "in floating point"
                )
                lam_text = f"{lam.real:.6g}" if lam.imag == 0 else f"{lam:.6g}"
                message = (
                    f"topology {top.name!r} is unstable: λ = {lam_text} of B + L has "
                    f"ρ(Q_λ) ≥ 1 ({how})"
                )
                method = "scc-exact" if a.witness_component else "rayleigh"
        status.append(state)
        rates.append(rate_here)
    verdict, told, told_method, rate = _large_verdict(fleet, status, rates, checks)
    if told is not None:
        message, method = told, told_method
    return CertifyResult(
        file=fleet.path,
        name=fleet.name,
        verdict=verdict,  # type: ignore[arg-type]
        checks=tuple(checks),
        witness=witness,
        message=message,
        line=fleet.line_of("gains") if verdict != "rejected" else None,
        rate=rate,
        T=g.T,
        method=method,
        notes=(
            "large fleet: decided on the sparse path (docs/theory.md §8), without a confirming "
            "simulation",
        ),
    )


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


def certify_pieces(
    a: LargeAnalysis, alpha: float, beta: float, T: float
) -> tuple[bool, float | None]:
    """(certified, proven rate) for the enclosure of ``a`` at one gain point, exactly.

    The same tests as `analyze` (singletons by Schur–Cohn, the real interval by its end h < λ*,
    discs by `disc_stable`), without the structure work: a sweep computes the enclosure once.
    """
    from auvform.exact import schur_stable
    from auvform.structure import scalar_delay_charpoly

    if a.unreachable:
        return False, None
    if not all(
        schur_stable(scalar_delay_charpoly(k, alpha, beta, T, 0)) for k in a.singleton_values
    ):
        return False, None
    if a.real is not None:
        star = lambda_star(alpha, beta, T)
        if star is None or not Fraction(a.real.hi) < star:
            return False, None
    if not all(disc_stable(d, alpha, beta, T, Fraction(1)) for d in a.discs):
        return False, None
    from auvform.largeblocks import block_stable

    if not all(block_stable(b, alpha, beta, T, Fraction(1)) for b in a.blocks):
        return False, None
    return True, _rate(a.singleton_values, a.real, a.discs, alpha, beta, T, a.blocks)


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
