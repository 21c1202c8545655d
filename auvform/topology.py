"""Communication topologies: B, A, D, L, M = B + L (paper §2.2), reachability, SCCs, eigenvalues.

Conventions (docs/theory.md §1): ``leader_links`` b_i0 ∈ {0, 1} form B = diag(b_i0);
``adjacency`` a_ij = 1 when follower i receives from follower j (row = receiver);
D = diag(Σ_j a_ij) is the in-degree matrix; the ``laplacian`` is L = D − A.

Example
-------
>>> import numpy as np
>>> from auvform.topology import Topology, eigenvalues
>>> ex2 = Topology.from_edges("degraded", 4, leader=[1], edges=[(1, 2), (2, 1), (3, 1), (4, 3)])
>>> np.round(eigenvalues(ex2).real, 3).tolist()
[0.382, 1.0, 1.0, 2.618]
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Component",
    "Topology",
    "TopologyAnalysis",
    "analyze_topology",
    "components",
    "eigenvalues",
    "unreachable_followers",
]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Topology:
    """One communication topology: the leader links G_B and the follower graph G."""

    name: str
    leader_links: np.ndarray
    adjacency: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "leader_links", _frozen(self.leader_links))
        object.__setattr__(self, "adjacency", _frozen(self.adjacency))
        n = self.leader_links.shape[0]
        if self.adjacency.shape != (n, n):
            raise ValueError("adjacency must be n x n with n = len(leader_links)")

    @classmethod
    def from_edges(
        cls,
        name: str,
        n: int,
        leader: Iterable[int],
        edges: Iterable[Sequence[int]],
    ) -> Topology:
        """Build from 1-based follower ids: ``leader`` receive from AUV_0, edge (i, j): i ← j."""
        b = np.zeros(n)
        b[[i - 1 for i in leader]] = 1.0
        a = np.zeros((n, n))
        for i, j in edges:
            a[i - 1, j - 1] = 1.0
        return cls(name, b, a)

    @property
    def n(self) -> int:
        """Number of followers."""
        return int(self.leader_links.shape[0])

    @property
    def B(self) -> np.ndarray:
        """B = diag(b_10, …, b_n0), the leader-link matrix."""
        return np.diag(self.leader_links)

    @property
    def D(self) -> np.ndarray:
        """In-degree matrix D = diag(Σ_j a_ij)."""
        return np.diag(self.adjacency.sum(axis=1))

    @property
    def laplacian(self) -> np.ndarray:
        """L = D − A."""
        return np.asarray(self.D - self.adjacency, dtype=float)

    @property
    def M(self) -> np.ndarray:
        """M = B + L, the matrix whose eigenvalues enter Theorems 1 and 2."""
        return np.asarray(self.B + self.laplacian, dtype=float)

    @property
    def edges(self) -> list[tuple[int, int]]:
        """Receive edges (i, j), 1-based: follower i receives from follower j."""
        return [(int(i) + 1, int(j) + 1) for i, j in zip(*np.nonzero(self.adjacency))]

    @property
    def leader(self) -> list[int]:
        """Followers (1-based) that receive the leader's state."""
        return [int(i) + 1 for i in np.nonzero(self.leader_links)[0]]


def unreachable_followers(topology: Topology) -> tuple[int, ...]:
    """Followers (1-based) with no path of receive-edges back to the leader.

    Breadth-first search from the followers with b_i0 = 1 along reversed receive edges:
    if j is informed and a_ij = 1 then i is informed. M = B + L is nonsingular exactly
    when this returns an empty tuple (docs/theory.md §1).
    """
    n = topology.n
    informed = topology.leader_links > 0
    queue = deque(int(i) for i in np.nonzero(informed)[0])
    receivers = [np.nonzero(topology.adjacency[:, j])[0] for j in range(n)]
    while queue:
        j = queue.popleft()
        for i in receivers[j]:
            if not informed[i]:
                informed[i] = True
                queue.append(int(i))
    return tuple(int(i) + 1 for i in np.nonzero(~informed)[0])


@dataclass(frozen=True)
class Component:
    """One strongly connected component of the follower graph, followers 1-based."""

    followers: tuple[int, ...]

    @property
    def size(self) -> int:
        return len(self.followers)


def components(top: Topology) -> tuple[Component, ...]:
    """SCCs of the receive graph in an order that makes M block lower triangular.

    Components come upstream first: every edge i ← j has j's component at or before i's, so
    in this follower order A is block lower triangular.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    n = top.n
    # edge j → i (information flows from j to i when i receives from j)
    rows, cols = np.nonzero(top.adjacency.T)
    g = csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
    ncomp, label = connected_components(g, directed=True, connection="strong")
    members: list[list[int]] = [[] for _ in range(ncomp)]
    for i in range(n):
        members[int(label[i])].append(i)
    # condensation DAG, topological order (Kahn, smallest label first: deterministic)
    succ: list[set[int]] = [set() for _ in range(ncomp)]
    indeg = [0] * ncomp
    for jj, ii in zip(rows, cols):
        a, b = int(label[jj]), int(label[ii])
        if a != b and b not in succ[a]:
            succ[a].add(b)
            indeg[b] += 1
    ready = sorted(c for c in range(ncomp) if indeg[c] == 0)
    order: list[int] = []
    while ready:
        c = ready.pop(0)
        order.append(c)
        for b in sorted(succ[c]):
            indeg[b] -= 1
            if indeg[b] == 0:
                ready.append(b)
        ready.sort()
    return tuple(Component(tuple(i + 1 for i in members[c])) for c in order)


def eigenvalues(topology: Topology) -> np.ndarray:
    """Eigenvalues of M = B + L, sorted by real then imaginary part (complex array).

    M is block triangular over the strongly connected components of the follower graph
    (`components`; docs/theory.md §4), so its spectrum is the union of the blocks' spectra: a singleton
    block gives its diagonal entry exactly (a directed chain or tree has all its eigenvalues
    exact, where a dense solver smears an n-fold Jordan block by ε^(1/n)); a symmetric block
    uses the symmetric solver, so its spectrum is exactly real.
    """
    M = topology.M
    parts: list[np.ndarray] = []
    for comp in components(topology):
        idx = np.array(comp.followers) - 1
        block = M[np.ix_(idx, idx)]
        if comp.size == 1:
            parts.append(block.reshape(1).astype(complex))
        elif np.array_equal(block, block.T):
            parts.append(np.linalg.eigvalsh(block).astype(complex))
        else:
            parts.append(np.linalg.eigvals(block).astype(complex))
    lam = np.concatenate(parts) if parts else np.zeros(0, dtype=complex)
    order = np.lexsort((lam.imag, lam.real))
    return lam[order]


@dataclass(frozen=True)
class TopologyAnalysis:
    """What `auvform topology` reports for one topology."""

    name: str
    followers: int
    leader: tuple[int, ...]
    edges: tuple[tuple[int, int], ...]
    unreachable: tuple[int, ...]
    eigenvalues: tuple[complex, ...]
    undirected: bool

    @property
    def reachable(self) -> bool:
        return not self.unreachable


def analyze_topology(topology: Topology) -> TopologyAnalysis:
    """Links, reachability and the spectrum of B + L for one topology."""
    a = topology.adjacency
    return TopologyAnalysis(
        name=topology.name,
        followers=topology.n,
        leader=tuple(topology.leader),
        edges=tuple(topology.edges),
        unreachable=unreachable_followers(topology),
        eigenvalues=tuple(complex(x) for x in eigenvalues(topology)),
        undirected=bool(np.array_equal(a, a.T)),
    )
