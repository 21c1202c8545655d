"""Rigorous extreme eigenvalues of a large symmetric M = B + L: Cholesky inertia and Lanczos.

The symmetric blocks of a large fleet (`auvform.large`, docs/theory.md §8.2) are decided by the
largest eigenvalue of M against the stability limit λ* of Theorem 1 (§8.1). When the cheap
enclosures (Gershgorin, Collatz–Wielandt) leave the margin undecided, this module decides it:

* **Upper bounds, by definiteness (Sylvester).** For a dyadic σ (exact in binary64 together with
  σ − K_ii), H = σI − M is formed without rounding; a floating-point Cholesky factorization of
  H − sI (banded, after a reverse Cuthill–McKee ordering) that runs to completion, with its
  rounding bounded (Higham 2002, Thm 10.3), proves λ_min(H) ≥ ℓ > 0, hence λ_max(M) ≤ σ − ℓ
  (`definite_lower_bound`; docs/theory.md §8.5 writes the bound out). The same test on
  M − σI bounds λ_min(M) from below.
* **Lower bounds on λ_max, exactly.** The Rayleigh quotient xᵀMx / xᵀx of any nonzero vector is
  at most λ_max (M symmetric). x is a Lanczos (ARPACK) eigenvector rounded to integers; the
  quotient is computed in integers, so a quotient ≥ λ* proves an eigenvalue outside the stable
  set (`rayleigh_quotient`).
* Lanczos supplies only the *estimates* that choose σ and x: an inaccurate estimate can make a
  test fail, never make it wrong.

Every budget counts work (flops of the factorization predicted from the bandwidth, matrix-vector
products of the Lanczos iteration), never seconds, so the verdict is the same on any machine.

Example
-------
>>> import numpy as np, scipy.sparse as sp
>>> n = 8  # an even ring with a leader link at every follower: M = 3I − A, spectrum [1, 5]
>>> i = np.arange(n)
>>> A = sp.csr_matrix((np.ones(2 * n), (np.r_[i, i], np.r_[(i + 1) % n, (i - 1) % n])), (n, n))
>>> M = (sp.diags(np.full(n, 3.0)) - A).tocsr()
>>> b = symmetric_bounds(M, star=Fraction(51, 10))
>>> b.hi is not None and 5 <= b.hi < 5 + 1e-6, b.certified
(True, True)
>>> symmetric_bounds(M, star=Fraction(49, 10)).rayleigh >= Fraction(49, 10)
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import numpy as np
import scipy.sparse as sp

from auvform.effort import advice, scaled

__all__ = [
    "FACTOR_ENTRIES",
    "FACTOR_WORK",
    "LANCZOS_WORK",
    "DefiniteBound",
    "SymmetricBounds",
    "cholesky_error_bound",
    "definite_lower_bound",
    "dyadic",
    "lanczos_extreme",
    "rayleigh_quotient",
    "rayleigh_vector",
    "symmetric_bounds",
]

FACTOR_WORK = 6e10
"""Most flops of one banded Cholesky factorization, n(b + 1)² for bandwidth b (≈ 5 s)."""
FACTOR_ENTRIES = 2.6e7
"""Most stored entries of the banded factor, n(b + 1) (208 MB: a dense 5,100-follower block)."""
LANCZOS_WORK = 4e9
"""Most work of one Lanczos run, counted as ncv·(nnz + n) + ncv²·n per restart."""

_U = 2.0**-53  # unit roundoff of IEEE binary64, round to nearest
_BITS = 28  # dyadic shifts are multiples of 2^-28
_DYADIC_MAX = float(1 << 25)  # σ − K_ii exact in binary64 for |σ|, K_ii < 2^25


def _gam(k: int) -> float:
    """γ_k = k u / (1 − k u) (Higham 2002 §3.1), padded upward for its own rounding."""
    return k * _U / (1.0 - k * _U) * (1.0 + 4.0 * _U)


def _up(x: float, terms: int) -> float:
    """An upper bound on a nonnegative quantity computed as ``x`` by sums of at most ``terms``
    nonnegative floating-point terms (each a product of at most two rounded factors)."""
    return float(np.nextafter(x * (1.0 + 2.0 * _gam(terms + 4)), np.inf))


def dyadic(x: Fraction | float, direction: int) -> float:
    """The multiple of 2^-28 nearest to x from below (``direction`` −1) or above (+1).

    Clipped to ±2^25, so that σ − K_ii is exact in binary64 for every integer K_ii < 2^25.
    """
    f = Fraction(x) * (1 << _BITS)
    m = math.floor(f) if direction < 0 else math.ceil(f)
    return float(min(max(Fraction(m, 1 << _BITS), Fraction(-_DYADIC_MAX)), Fraction(_DYADIC_MAX)))


# --------------------------------------------------------------------------- definiteness


@dataclass(frozen=True)
class DefiniteBound:
    """λ_min(H) ≥ ``lower`` (> 0), proven by a banded Cholesky factorization of H − sI."""

    lower: float
    shift: float  # s
    bandwidth: int  # b after the reverse Cuthill–McKee ordering
    error: float  # the bound on ‖R̂ᵀR̂ − fl(H − sI)‖₂ + the rounding of forming H − sI


def factor_shape(H: sp.csr_matrix) -> tuple[np.ndarray, int]:
    """The reverse Cuthill–McKee order of H and the bandwidth b of H in that order."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    n = H.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64), 0
    perm = np.asarray(reverse_cuthill_mckee(H.tocsr(), symmetric_mode=True), dtype=np.int64)
    inv = np.empty(n, dtype=np.int64)
    inv[perm] = np.arange(n)
    coo = H.tocoo()
    b = int(np.max(np.abs(inv[coo.row] - inv[coo.col]))) if coo.nnz else 0
    return perm, b


def cholesky_error_bound(cb: np.ndarray, bandwidth: int, diag: np.ndarray) -> float:
    """A rigorous bound on ‖R̂ᵀR̂ − H_s‖₂ + ‖H − sI − H_s‖₂ for the banded factor ``cb``.

    ``cb`` is the upper band storage of R̂ (``cb[b + i − j, j] = R̂[i, j]``, as LAPACK's dpbtrf
    returns it) of H_s = fl(H − sI), whose diagonal is ``diag``. Every inner product of the
    factorization has at most b + 1 terms, so |R̂ᵀR̂ − H_s| ≤ γ_{b+2}|R̂ᵀ||R̂| (Higham 2002,
    Thm 10.3, for any order of summation) and ‖|R̂ᵀ||R̂|‖₂ ≤ ‖|R̂|‖₂² ≤ min(‖R̂‖_F², ‖R̂‖₁‖R̂‖_∞).
    Forming H_s rounds only the diagonal, by at most u|H_s,ii|/(1 − u) ≤ 2u·max|H_s,ii|.
    Underflow in the factorization adds at most Demmel's η terms, covered generously.
    """
    b = bandwidth
    n = cb.shape[1]
    a = np.abs(cb)
    fro = _up(float(np.sum(a * a)), a.size)
    col = _up(float(np.max(np.sum(a, axis=0))), b + 1) if n else 0.0
    row = np.zeros(n)
    for d in range(b + 1):  # R̂[i, i + d] = cb[b − d, i + d]
        row[: n - d] += a[b - d, d:]
    rowmax = _up(float(np.max(row)), b + 1) if n else 0.0
    norm2 = min(fro, _up(col * rowmax, 1))
    diag_err = 2.0 * _U * float(np.max(np.abs(diag))) if n else 0.0
    underflow = 4.0 * n * (b + 2) * 2.0**-1000
    return _up(_gam(b + 2) * norm2 + diag_err + underflow, 4)


def definite_lower_bound(
    H: sp.csr_matrix,
    *,
    shift: float | None = None,
    max_work: float | None = None,
    max_entries: float = FACTOR_ENTRIES,
) -> DefiniteBound | None:
    """A proven ℓ > 0 with λ_min(H) ≥ ℓ for a symmetric H given exactly, or None.

    None: the factorization would exceed its budget (``n(b + 1)²`` flops, ``n(b + 1)``
    entries), or it breaks down (H − sI is not numerically positive definite), or the bound is
    not positive. The shift s is twice the a-priori estimate γ_{b+2}·tr(H) of the rounding, so
    that ℓ = s − `cholesky_error_bound` is positive whenever λ_min(H) clearly exceeds it
    (``shift`` overrides it: the proof holds for any s).
    """
    import scipy.linalg as sl

    from auvform._threads import single_blas

    n = H.shape[0]
    if n == 0:
        return None
    H = sp.csr_matrix(H)
    data = H.data
    if not np.all(np.isfinite(data)):
        return None
    perm, b = factor_shape(H)
    if max_work is None:
        max_work = scaled(FACTOR_WORK)  # `auvform.effort`: --effort
    if n * float(b + 1) ** 2 > max_work or n * float(b + 1) > max_entries:
        return None
    Hp = H[perm][:, perm].tocoo()
    diag = np.asarray(H.diagonal(), dtype=float)[perm]
    if not np.all(diag > 0):
        return None
    trace = _up(float(np.sum(diag)), n)
    if shift is None:
        shift = 2.0 * (_gam(b + 2) * trace + 2.0 * _U * float(np.max(diag))) + 8.0 * n * 2.0**-1000
    ab = np.zeros((b + 1, n))
    upper = Hp.row <= Hp.col
    ab[b + Hp.row[upper] - Hp.col[upper], Hp.col[upper]] = Hp.data[upper]
    ab[b] = diag - shift  # fl(H_ii − s): the only rounded entries
    hs_diag = ab[b].copy()
    try:
        with single_blas(), np.errstate(all="ignore"):
            cb = sl.cholesky_banded(ab, overwrite_ab=True, lower=False, check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(cb)):
        return None
    err = cholesky_error_bound(cb, b, hs_diag)
    lower = float(np.nextafter(shift * (1.0 - 2.0 * _U) - err, -np.inf))
    if not lower > 0.0:
        return None
    return DefiniteBound(lower, shift, b, err)


# --------------------------------------------------------------------------- Lanczos and Rayleigh


def lanczos_extreme(
    M: sp.csr_matrix, which: Literal["LA", "SA"], *, max_work: float | None = None
) -> tuple[float, np.ndarray] | None:
    """An estimate (θ, x) of the largest (``which`` "LA") or smallest ("SA") eigenpair of M.

    ARPACK's implicitly restarted Lanczos from a fixed start vector (deterministic), restarts
    bounded by ``max_work``; a small M is solved densely. Only an estimate: every use of it is
    checked (`rayleigh_quotient`, `definite_lower_bound`).
    """
    from scipy.sparse.linalg import ArpackNoConvergence, eigsh

    from auvform._threads import single_blas

    n = M.shape[0]
    if n == 0:
        return None
    if n <= 64:
        w, V = np.linalg.eigh(M.toarray())
        j = int(np.argmax(w) if which == "LA" else np.argmin(w))
        return float(w[j]), np.asarray(V[:, j])
    ncv = min(n - 1, 32, max(4, int(2e7 // n)))  # the Krylov basis: at most 160 MB
    per_restart = ncv * (M.nnz + n) + ncv * ncv * n
    if max_work is None:
        max_work = scaled(LANCZOS_WORK)  # `auvform.effort`: --effort
    maxiter = int(max(1, min(10_000, max_work // per_restart)))
    v0 = np.random.default_rng(20250525).standard_normal(n)  # fixed: determinism
    with single_blas(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            w, V = eigsh(M, k=1, which=which, v0=v0, ncv=ncv, maxiter=maxiter, tol=1e-13)
        except ArpackNoConvergence as e:
            if not len(e.eigenvalues):
                return None
            w, V = e.eigenvalues, e.eigenvectors
    if not np.all(np.isfinite(V)):
        return None
    return float(w[0]), np.asarray(V[:, 0])


def rayleigh_quotient(M: sp.csr_matrix, x: np.ndarray) -> Fraction | None:
    """xᵢᵀMxᵢ / xᵢᵀxᵢ exactly, for x rounded to an integer vector xᵢ; ≤ λ_max(M) (M symmetric
    with integer entries). None for a zero or non-finite x.

    xᵢ has entries below 2^s with s chosen so that every partial sum of Mxᵢ stays below 2^62:
    the product is exact in int64; the two inner products are taken in Python integers.
    """
    got = rayleigh_vector(M, x)
    return None if got is None else got[0]


def rayleigh_vector(M: sp.csr_matrix, x: np.ndarray) -> tuple[Fraction, np.ndarray] | None:
    """`rayleigh_quotient` and the integer vector xᵢ it is the quotient of."""
    x = np.asarray(x, dtype=float)
    top = float(np.max(np.abs(x))) if x.size else 0.0
    if not (top > 0 and math.isfinite(top)):
        return None
    absrow = np.asarray(abs(M).sum(axis=1)).ravel()
    bits = math.ceil(math.log2(max(2.0, float(absrow.max())))) + 1
    s = max(1, min(40, 62 - bits))
    xi = np.rint(x * ((1 << s) / top)).astype(np.int64)
    if not np.any(xi):
        return None
    Mi = sp.csr_matrix(
        (np.rint(M.data).astype(np.int64), M.indices, M.indptr), shape=M.shape, dtype=np.int64
    )
    mx: list[int] = np.asarray(Mi @ xi, dtype=np.int64).tolist()
    xs: list[int] = xi.tolist()
    num = sum(a * b for a, b in zip(mx, xs))
    den = sum(a * a for a in xs)
    return Fraction(num, den), xi


# --------------------------------------------------------------------------- the decision


@dataclass(frozen=True, eq=False)
class SymmetricBounds:
    """What the Lanczos + Cholesky path proved about a symmetric M with integer entries.

    ``hi``: λ_max(M) ≤ hi, proven (None: no proof); ``lo``: λ_min(M) ≥ lo, proven (None);
    ``rayleigh``: an exact Rayleigh quotient (≤ λ_max) and ``vector`` its integer vector;
    ``certified``: hi < λ*; ``rejected``: rayleigh ≥ λ*. ``estimate``: Lanczos' λ_max (not
    proven). ``bandwidth``: of the factorization (−1 if none was affordable). ``sigma_hi``,
    ``sigma_lo``: the dyadic shifts whose definiteness proved hi and lo (σI − M ≻ 0, so
    λ_max < σ_hi; M − σI ≻ 0, so λ_min > σ_lo): what a certificate states
    (`auvform.sparsecert.BoundProof`).
    """

    hi: float | None
    lo: float | None
    rayleigh: Fraction | None
    estimate: float | None
    certified: bool
    rejected: bool
    bandwidth: int
    detail: str
    vector: np.ndarray | None = None
    sigma_hi: float | None = None
    sigma_lo: float | None = None


def _prove_upper(M: sp.csr_matrix, sigma: float) -> float | None:
    """λ_max(M) ≤ σ − ℓ proven with H = σI − M (σ dyadic: H exact), or None."""
    H = (sp.diags(np.full(M.shape[0], sigma)) - M).tocsr()
    got = definite_lower_bound(H)
    return None if got is None else float(np.nextafter(sigma - got.lower, np.inf))


def _prove_lower(M: sp.csr_matrix, sigma: float) -> float | None:
    """λ_min(M) ≥ σ + ℓ proven with H = M − σI, or None."""
    H = (M - sp.diags(np.full(M.shape[0], sigma))).tocsr()
    got = definite_lower_bound(H)
    return None if got is None else float(np.nextafter(sigma + got.lower, -np.inf))


def _exact_shift(M: sp.csr_matrix, sigma: float) -> bool:
    """σ − K_ii is exact in binary64 for every diagonal value of M (checked, not assumed)."""
    return all(
        Fraction(sigma - k) == Fraction(sigma) - Fraction(k)
        for k in np.unique(M.diagonal()).tolist()
    )


def symmetric_bounds(
    M: sp.csr_matrix, star: Fraction | None, *, lower: bool = True, rel: float = 1e-7
) -> SymmetricBounds:
    """Decide λ_max(M) against λ* (``star``) and bound the spectrum, rigorously.

    1. Lanczos estimates θ ≈ λ_max with eigenvector x; the exact Rayleigh quotient of x rounded
       rejects when it is ≥ λ* (or positive when the stable set is empty, ``star`` None).
    2. Otherwise H = σI − M is shown positive definite (`definite_lower_bound`) at the dyadic
       σ just above θ (relative margin ``rel``), then, if that fails, at the largest dyadic
       σ ≤ λ*: hi = σ − ℓ < λ* certifies.
    3. With ``lower``, λ_min(M) is bounded below the same way just below Lanczos' estimate of
       it (for the rate, docs/theory.md §8.4).
    """
    M = sp.csr_matrix(M, dtype=float)
    n = M.shape[0]
    top = lanczos_extreme(M, "LA")
    got = rayleigh_vector(M, top[1]) if top is not None else None
    rq, vec = (None, None) if got is None else got
    theta = top[0] if top is not None else None
    if rq is not None and (rq >= star if star is not None else rq > 0):
        return SymmetricBounds(
            None,
            None,
            rq,
            theta,
            False,
            True,
            -1,
            "exact Rayleigh quotient of a Lanczos vector",
            vec,
        )
    _, bw = factor_shape(M)
    flops = n * float(bw + 1) ** 2
    if flops > scaled(FACTOR_WORK) or n * float(bw + 1) > FACTOR_ENTRIES:
        memory = n * float(bw + 1) > FACTOR_ENTRIES  # a memory bound: no effort raises it
        return SymmetricBounds(
            None,
            None,
            rq,
            theta,
            False,
            False,
            -1,
            f"a Cholesky factorization of bandwidth {bw} would exceed its "
            + ("memory bound" if memory else f"budget; it {advice(flops, FACTOR_WORK)}"),
            vec,
        )
    hi, sigma_hi = None, None
    sigmas: list[float] = []
    if theta is not None and math.isfinite(theta):
        sigmas.append(dyadic(Fraction(theta) + Fraction(abs(theta) * rel + 1e-9), +1))
    if star is not None:
        sigmas.append(dyadic(star, -1))
    for sg in sigmas:
        if star is not None and Fraction(sg) > star:
            continue
        if not _exact_shift(M, sg):
            continue
        hi = _prove_upper(M, sg)
        if hi is not None:
            sigma_hi = sg
            break
    lo, sigma_lo = None, None
    if lower and hi is not None:
        bottom = lanczos_extreme(M, "SA")
        if bottom is not None and bottom[0] > 0:
            sg = dyadic(Fraction(bottom[0]) - Fraction(abs(bottom[0]) * rel + 1e-9), -1)
            if sg > 0 and _exact_shift(M, sg):
                lo = _prove_lower(M, sg)
                sigma_lo = sg if lo is not None else None
    certified = hi is not None and star is not None and Fraction(hi) < star
    detail = (
        f"Cholesky of σI − M (bandwidth {bw}) proves λ_max ≤ {hi:.9g}"
        if hi is not None
        else f"no Cholesky proof below λ* (bandwidth {bw})"
    )
    return SymmetricBounds(hi, lo, rq, theta, certified, False, bw, detail, vec, sigma_hi, sigma_lo)
