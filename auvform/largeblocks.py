"""Small directed strongly connected blocks of a large fleet, decided exactly.

M = B + L is block triangular over the strongly connected components (SCCs) of the receive
graph (docs/theory.md §4), so det(sI − P) = Π_c χ_c(s) with χ_c(s) = det((s − 1)²I + r(s)M_c),
r(s) = βT(s − 1) + αT². `auvform.large` encloses a directed (not symmetric) block by
Gershgorin discs, which can only certify. A block of at most `BLOCK_MAX` followers is decided
here instead, exactly either way: flint's characteristic polynomial of the integer M_c, χ_c
scaled to integers (`auvform.structure.no_delay_charpoly_integer`) and the fraction-free
Schur–Cohn recursion (`auvform.exact.schur_stable_integer`), at radius 1 for the verdict and at
the radii of the rate ladder for the rate (docs/theory.md §8.3). Identical blocks (the same
K_c and A_cc in follower order) are decided once; the total work is bounded by `BLOCK_WORK`
(Σ s³ over the distinct blocks), counted before any of it.

Example
-------
>>> import numpy as np, scipy.sparse as sp
>>> ain = sp.csr_matrix((np.ones(3), ([0, 1, 2], [2, 0, 1])), shape=(3, 3))  # a directed 3-ring
>>> blocks, rest = exact_blocks(np.array([2.0, 2, 2]), ain, np.zeros(3, dtype=int), np.ones(3, bool))
>>> [(b.followers, b.count) for b in blocks], bool(rest.any())
([((1, 2, 3), 1)], False)
>>> from fractions import Fraction
>>> block_stable(blocks[0], 0.25, 0.92, 0.2, Fraction(1))
True
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import scipy.sparse as sp

from auvform.effort import scaled

__all__ = ["BLOCK_MAX", "BLOCK_WORK", "ExactBlock", "block_stable", "exact_blocks"]

BLOCK_MAX = 64
"""Largest directed SCC (followers) decided exactly: χ_c has degree at most 128."""
BLOCK_WORK = 4e6
"""Most Σ s³ over the distinct blocks decided exactly (about a dozen blocks of 64)."""
BLOCK_COUNT = 20_000
"""Most small directed blocks grouped (each costs a sparse slice before deduplication)."""


@dataclass(frozen=True)
class ExactBlock:
    """A directed SCC block M_c = K_c − A_cc (integers), its first followers (1-based), how many
    blocks are identical to it, and its floating-point eigenvalues (estimates, messages)."""

    followers: tuple[int, ...]
    count: int
    matrix: tuple[tuple[int, ...], ...]
    eigenvalues: tuple[complex, ...]

    @property
    def size(self) -> int:
        return len(self.followers)


def exact_blocks(
    Kd: np.ndarray, ain: sp.csr_matrix, label: np.ndarray, rows: np.ndarray
) -> tuple[tuple[ExactBlock, ...], np.ndarray]:
    """The distinct directed blocks among the SCCs of ``rows`` (a mask) small enough to decide
    exactly, and the mask of the rows left to the discs (larger blocks, or all of them when
    the budget does not allow the exact decisions)."""
    idx = np.flatnonzero(rows)
    if not idx.size:
        return (), rows
    order = idx[np.argsort(label[idx], kind="stable")]
    _, starts, counts = np.unique(label[order], return_index=True, return_counts=True)
    small = counts <= BLOCK_MAX
    if not small.any() or int(small.sum()) > BLOCK_COUNT:
        return (), rows
    seen: dict[bytes, int] = {}
    firsts: list[np.ndarray] = []
    mats: list[np.ndarray] = []
    mult: list[int] = []
    work = 0.0
    left = rows.copy()
    for start, cnt in zip(starts[small], counts[small]):
        members = np.sort(order[start : start + cnt])
        Mc = np.diag(Kd[members]) - ain[members][:, members].toarray()
        key = Mc.astype(np.int64).tobytes() + bytes(str(Mc.shape), "ascii")
        left[members] = False
        if key in seen:
            mult[seen[key]] += 1
            continue
        work += float(cnt) ** 3
        if work > scaled(BLOCK_WORK):  # `auvform.effort`: --effort
            return (), rows
        seen[key] = len(firsts)
        firsts.append(members)
        mats.append(Mc)
        mult.append(1)
    blocks = tuple(
        ExactBlock(
            tuple(int(i) + 1 for i in members),
            count,
            tuple(tuple(round(float(x)) for x in row) for row in Mc),
            tuple(complex(z) for z in np.linalg.eigvals(Mc)),
        )
        for members, count, Mc in zip(firsts, mult, mats)
    )
    return blocks, left


def block_stable(b: ExactBlock, alpha: float, beta: float, T: float, r: Fraction) -> bool:
    """Every root of χ_c in |s| < r, exactly (module docstring)."""
    from auvform.exact import schur_stable_integer
    from auvform.structure import no_delay_charpoly_integer

    p = no_delay_charpoly_integer(np.array(b.matrix, dtype=float), alpha, beta, T)
    return schur_stable_integer(p, r)
