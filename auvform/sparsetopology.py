"""A topology of a large fleet in sparse form: the leader links and the receive graph in CSR.

The loader (`auvform.config`) gives fleets above `auvform.limits.MAX_FOLLOWERS` followers as
`SparseTopology` (no n × n matrix anywhere); `auvform.large` decides them. The class lives in
this small module so that the loader needs nothing of the certifier (`auvform.large` imports
the certification stack, which imports the loader).

Example
-------
>>> import numpy as np
>>> ring = SparseTopology.from_arrays(
...     "ring", 4, np.array([0]), np.array([0, 1, 2, 3]), np.array([3, 0, 1, 2]))
>>> ring.edges, ring.K.tolist()
(4, [2.0, 1.0, 1.0, 1.0])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["SparseTopology"]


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
        import scipy.sparse as sp  # here: loading a fleet file does not pay for SciPy

        b = np.zeros(n, dtype=np.int8)
        b[np.asarray(leader, dtype=np.int64)] = 1
        b.setflags(write=False)
        i = np.asarray(i, dtype=np.int32)
        j = np.asarray(j, dtype=np.int32)
        a = sp.csr_matrix((np.ones(i.size), (i, j)), shape=(n, n))
        a.sum_duplicates()
        a.sort_indices()
        return cls(name, n, b, a)

    @property
    def edges(self) -> int:
        """Number of receive edges."""
        return int(self.adjacency.nnz)

    @property
    def K(self) -> np.ndarray:
        """Diagonal of K = B + D (integers, as float64)."""
        return np.asarray(self.leader_links, dtype=float) + np.diff(self.adjacency.indptr)
