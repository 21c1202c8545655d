"""Common quadratic Lyapunov functions assembled from the diagonal blocks of a triangular family.

When one permutation makes every mode block lower triangular (the union of the modes' sparsity
patterns has several strongly connected components), the joint spectral radius of the family is
the largest joint spectral radius of its diagonal-block families, and a quadratic function per
block, weighted so that upstream blocks dominate the couplings, is a quadratic function for the
whole state (docs/theory.md §3, "Block-triangular families"). The SDPs are then solved on the
blocks only: for the paper's Example 3 (blocks of 12, 6 and 6 in a 24-dimensional lift) one
solve costs about 1/50 of the whole one (`auvform.quadcert.sdp_cost`).

Nothing here is trusted: the assembled P is verified on the full matrices by
`auvform.quadcert.verify_quadratic_certificate`, exactly like a P from the whole SDP, so a
wrong block split or a bad weighting can only fail to certify.

Example
-------
>>> import numpy as np
>>> from auvform.blockcert import block_certificate, triangular_blocks
>>> A1 = np.array([[0.5, 0.0, 0.0], [0.7, 0.6, 0.2], [0.0, -0.3, 0.6]])
>>> A2 = np.array([[0.4, 0.0, 0.0], [0.0, 0.5, 0.3], [0.9, -0.2, 0.5]])
>>> [b.tolist() for b in triangular_blocks([A1, A2])[0]]
[[0], [1, 2]]
>>> cert = block_certificate([A1, A2])
>>> bool(cert is not None and cert.gamma < 1)
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from auvform.quadcert import (
    QuadraticCertificate,
    lyapunov_certificate,
    verify_quadratic_certificate,
)

__all__ = ["WEIGHTS", "block_certificate", "triangular_blocks"]

WEIGHTS = (1.0, 3.0, 10.0, 100.0, 1e3, 1e4, 1e6)
"""Ratios W between the weights of consecutive levels tried when assembling (W^(L − level))."""


def triangular_blocks(
    matrices: Sequence[np.ndarray],
) -> tuple[list[np.ndarray], list[int]] | None:
    """The strongly connected components of the modes' union sparsity pattern, upstream first.

    State i depends on state j when some mode has A[i, j] ≠ 0. Listing the components so that
    every one comes after those it depends on makes every mode block lower triangular. Returns
    the index arrays in that order and each one's level (the longest chain of components it
    depends on), or None when there is only one component.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    N = matrices[0].shape[0]
    pattern = np.zeros((N, N), dtype=bool)
    for A in matrices:
        pattern |= np.asarray(A) != 0
    count, labels = connected_components(csr_matrix(pattern), directed=True, connection="strong")
    if count < 2:
        return None
    rows, cols = np.nonzero(pattern)
    down, up = labels[rows], labels[cols]
    cross = down != up
    feeds: dict[int, set[int]] = {c: set() for c in range(count)}  # c -> components c depends on
    for d, u in zip(down[cross].tolist(), up[cross].tolist()):
        feeds[d].add(u)
    level: dict[int, int] = {}

    def depth(c: int) -> int:  # the condensation is acyclic; iterative to avoid deep recursion
        stack = [c]
        while stack:
            top = stack[-1]
            pending = [u for u in feeds[top] if u not in level]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            level[top] = 1 + max((level[u] for u in feeds[top]), default=-1)
        return level[c]

    first = {c: int(np.argmax(labels == c)) for c in range(count)}
    order = sorted(range(count), key=lambda c: (depth(c), first[c]))
    return [np.nonzero(labels == c)[0] for c in order], [level[c] for c in order]


def _block_function(
    family: Sequence[np.ndarray], max_solves: int, solves: list[int]
) -> tuple[np.ndarray, float] | None:
    """A quadratic function for one diagonal-block family, scaled so that P ⪰ I, and its γ."""
    size = family[0].shape[0]
    if size == 1:
        return np.ones((1, 1)), max(abs(float(A[0, 0])) for A in family)
    if all(not np.any(A) for A in family):
        return np.eye(size), 0.0
    distinct = [
        A for i, A in enumerate(family) if not any(np.array_equal(A, B) for B in family[:i])
    ]
    if len(distinct) == 1:
        cert = lyapunov_certificate(distinct[0])
    else:
        from auvform.quadsdp import SdpWork, quadratic_certificate

        lower = max(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in distinct)
        if not lower < 1.0:
            return None
        gap = 1.0 - lower
        work = SdpWork()
        cert = quadratic_certificate(
            distinct, [lower + 0.5 * gap, lower + 0.9 * gap], work=work, max_solves=max_solves
        )
        solves[0] += work.solves
    if cert is None or not cert.gamma < 1.0:
        return None
    P = cert.P / float(np.linalg.eigvalsh(cert.P)[0])
    return P, cert.gamma


def block_certificate(
    matrices: Sequence[np.ndarray], max_solves: int = 12, solves: list[int] | None = None
) -> QuadraticCertificate | None:
    """A common quadratic Lyapunov function for the whole family, assembled from its blocks.

    Each distinct diagonal-block family gets its own function (one Lyapunov equation when the
    block is the same in every mode, else an SDP on the block); they are put on the diagonal
    with weights W^(L − level) for each W in `WEIGHTS`, and every assembled P is verified on the
    full matrices. Returns the best verified certificate, or None (one component only, a block
    with no function, or nothing verified). ``solves[0]`` counts the SDP solves spent.
    """
    mats = [np.asarray(A, dtype=float) for A in matrices]
    split = triangular_blocks(mats)
    if split is None:
        return None
    blocks, levels = split
    spent = solves if solves is not None else [0]
    found: dict[bytes, tuple[np.ndarray, float]] = {}
    per_block: list[tuple[np.ndarray, float]] = []
    for idx in blocks:
        family = [A[np.ix_(idx, idx)] for A in mats]
        key = np.asarray(family).tobytes() + str(len(idx)).encode()
        if key not in found:
            got = _block_function(family, max_solves - spent[0], spent)
            if got is None:
                return None
            found[key] = got
        per_block.append(found[key])
    top = max(levels)
    N = mats[0].shape[0]
    best: QuadraticCertificate | None = None
    for W in WEIGHTS:
        # P = D P̂ D with D = diag(√W^(L − level)) rounded to powers of two: P̂ stays as well
        # conditioned as the blocks' own functions, and the verification is exact in scale
        d = np.ones(N)
        for idx, lev in zip(blocks, levels):
            d[idx] = 2.0 ** round(0.5 * (top - lev) * np.log2(W))
        if not np.all(np.abs(np.log2(d)) <= 400):
            continue
        Ph = np.zeros((N, N))
        for (Pc, _gamma), idx in zip(per_block, blocks):
            Ph[np.ix_(idx, idx)] = Pc
        cert = verify_quadratic_certificate(
            np.outer(d, d) * Ph,
            mats,
            method="common quadratic Lyapunov function (block-triangular assembly)",
            scale=d,
        )
        if cert is not None and (best is None or cert.gamma < best.gamma):
            best = cert
    return best
