"""Block structure of the delay modes: strongly connected components and eigenvalue families.

Every mode Φ_d of controller (17) (design notes §3) is built from three n × n matrices only:
I, K = B + D (diagonal) and the adjacency A. On the reduced lift (`auvform.spectra`, state
r = [E(k), F(k), E(k−1), …, E(k−d_max)]) an eigenvector has E(k−j) = z⁻ʲe, F(k) = (z − 1)e/T,
and the F row of the loop, multiplied by T zᵈ, reads Q_d(z) e = 0 with

    Q_d(z) = p₀(z) I + p_K(z) K + p_A(z) A,
    p₀ = zᵈ (z − 1)²,
    p_K = αT² zᵈ + βT zᵈ (z − 1) − αdT² (z − 1),
    p_A = −αT² − βT (z − 1).

(With d = 0 this is Q_λ of Theorem 1's proof on M = K − A.) Two exact consequences:

**Strongly connected components.** Order the followers so that every strongly connected
component (SCC) of the receive graph comes after the components it receives from. Then A is
block lower triangular, K is diagonal, and so is every block of every Φ_d and of every reduced
mode, *with the same partition for all d*: after the permutation that groups the state by
component (component-major, time block, follower), each mode is block lower triangular and its
c-th diagonal block is the reduced mode of the *virtual topology* (K_c, A_c) — K restricted to
the component (in-degrees still count links from outside it) and A restricted to it. Hence

* spec(R_d) = ∪_c spec(R_d(K_c, A_c)) (the eigenvalues of a block triangular matrix), and
* the joint spectral radius of {R_d} is the largest joint spectral radius of the diagonal-block
  families {R_d(K_c, A_c)}_d (Jungers, *The Joint Spectral Radius*, 2009, Prop. 1.5).

Components with the same (K_c, A_c) up to relabelling (e.g. two followers that each hear one
earlier follower) give identical blocks and are evaluated once.

**Families.** When K_c = κ I (every follower of the component has the same in-degree plus
leader link), Q_d(z) = (p₀ + κ p_K) I + p_A A_c is diagonalised by A_c's eigenvectors, so
det Q_d(z) = Π_μ [p₀(z) + κ p_K(z) + μ p_A(z)] over the eigenvalues μ of A_c: the component's
n_c(d + 2) eigenvalues split into n_c families of d + 2, the roots of one scalar polynomial each.

Both are property-tested against the full lifted spectrum (tests/test_delayblocks.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvform.topology import Topology

__all__ = [
    "Component",
    "components",
    "delay_pieces",
    "family_polynomial",
    "permutation",
    "virtual_topology",
]


@dataclass(frozen=True, eq=False)
class Component:
    """One SCC of the receive graph (0-based follower indices), as a virtual topology."""

    members: tuple[int, ...]
    level: int  # longest chain of components it receives from (0: receives from none)
    topology: Topology  # K_c as leader links, A_c as adjacency: same B + D and A as the block
    multiplicity: int  # identical blocks folded into this one

    @property
    def scalar_K(self) -> float | None:
        """κ when K_c = κ I, else None."""
        k = np.diag(self.topology.B + self.topology.D)
        return float(k[0]) if np.all(k == k[0]) else None


def virtual_topology(top: Topology, members: tuple[int, ...]) -> Topology:
    """The topology whose B + D and A are K and A of ``top`` restricted to ``members`` (0-based):
    `auvform.structure.component_topology`."""
    from auvform.structure import Component as _SCC
    from auvform.structure import component_topology

    return component_topology(top, _SCC(tuple(i + 1 for i in members)))


def _key(t: Topology) -> tuple[bytes, bytes]:
    """A relabelling-invariant key for small blocks (exact for size ≤ 2, otherwise identity)."""
    K = t.leader_links + t.adjacency.sum(axis=1)
    if t.n == 1:
        return (K.tobytes(), b"")
    if t.n == 2 and K[0] > K[1]:
        p = [1, 0]
        return (K[p].tobytes(), t.adjacency[np.ix_(p, p)].tobytes())
    return (K.tobytes(), t.adjacency.tobytes())


def components(top: Topology, fold: bool = True) -> tuple[Component, ...]:
    """The SCCs in an order where each comes after those it receives from.

    With ``fold`` identical blocks (same K_c, A_c up to a swap for pairs) are merged and counted
    in ``multiplicity``; their spectra and joint spectral radii are equal.
    """
    from auvform.structure import components as sccs  # the SCCs, upstream first

    n = top.n
    A = top.adjacency
    comps = sccs(top)
    label = np.empty(n, dtype=np.int64)
    for c, comp in enumerate(comps):
        label[np.array(comp.followers) - 1] = c
    # level: the longest chain of components a component receives from (0: from none); the
    # order of `structure.components` is topological, so one pass in that order suffices
    level = [0] * len(comps)
    for c in range(len(comps)):
        rows = np.array(comps[c].followers) - 1
        src = {int(label[j]) for j in np.nonzero(A[rows].sum(axis=0))[0]} - {c}
        level[c] = 1 + max((level[b] for b in src), default=-1)
    order = sorted(range(len(comps)), key=lambda c: (level[c], min(comps[c].followers)))
    out: list[Component] = []
    seen: dict[tuple[bytes, bytes], int] = {}
    for c in order:
        members = tuple(i - 1 for i in comps[c].followers)
        vt = virtual_topology(top, members)
        k = _key(vt)
        if fold and k in seen:
            j = seen[k]
            old = out[j]
            out[j] = Component(old.members, old.level, old.topology, old.multiplicity + 1)
            continue
        seen[k] = len(out)
        out.append(Component(members, level[c], vt, 1))
    assert sum(len(c.members) * c.multiplicity for c in out) == n
    return tuple(out)


def permutation(top: Topology, d_max: int) -> tuple[np.ndarray, list[slice]]:
    """Index array π and the diagonal-block slices of the component-major reduced state.

    ``R[np.ix_(π, π)]`` is block lower triangular for every reduced mode R of ``top`` (size
    n(d_max + 2)); block c holds component c's followers in every time block, time-block-major,
    which is the state layout of the reduced mode of its virtual topology.
    """
    n = top.n
    comps = components(top, fold=False)
    perm: list[int] = []
    slices: list[slice] = []
    for c in comps:
        start = len(perm)
        for t in range(d_max + 2):
            perm.extend(t * n + i for i in c.members)
        slices.append(slice(start, len(perm)))
    return np.array(perm), slices


def family_polynomial(
    kappa: float, mu: complex, alpha: float, beta: float, T: float, d: int
) -> np.ndarray:
    """Coefficients (highest power first) of p₀ + κ p_K + μ p_A, degree d + 2 (module doc)."""
    p0 = np.zeros(d + 3, dtype=complex)
    p0[0], p0[1], p0[2] = 1.0, -2.0, 1.0  # zᵈ (z − 1)²  → z^{d+2} − 2 z^{d+1} + z^d
    pK = np.zeros(d + 3, dtype=complex)
    # αT² zᵈ + βT z^{d+1} − βT zᵈ − αdT² z + αdT²
    pK[1] += beta * T
    pK[2] += alpha * T * T - beta * T
    pK[d + 1] += -alpha * d * T * T
    pK[d + 2] += alpha * d * T * T
    pA = np.zeros(d + 3, dtype=complex)
    pA[d + 1] += -beta * T  # −βT z
    pA[d + 2] += -alpha * T * T + beta * T
    return p0 + kappa * pK + mu * pA


def _companion_parts(
    kappa: float, mu: complex, T: float, d: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Companion matrix of the monic family polynomial, affine in (α, β): C0 + αCα + βCβ."""

    def comp(a: float, b: float) -> np.ndarray:
        p = family_polynomial(kappa, mu, a, b, T, d)
        N = p.size - 1
        C = np.zeros((N, N), dtype=complex)
        C[0, :] = -p[1:] / p[0]
        C[np.arange(1, N), np.arange(N - 1)] = 1.0
        return C

    C0 = comp(0.0, 0.0)
    Ca, Cb = comp(1.0, 0.0) - C0, comp(0.0, 1.0) - C0
    if abs(complex(mu).imag) == 0.0:
        return C0.real.copy(), Ca.real.copy(), Cb.real.copy()
    return C0, Ca, Cb


def _families(A: np.ndarray) -> list[complex] | None:
    """The distinct eigenvalues of A (one of each conjugate pair), or None if A is not safely
    diagonalizable (eigenvector condition above 1e6: its computed eigenvalues may be off)."""
    if A.shape[0] == 1:
        return [complex(A[0, 0])]
    w, V = np.linalg.eig(A)
    if not np.all(np.isfinite(w)) or np.linalg.cond(V) > 1e6:
        return None
    out: list[complex] = []
    for z in w:
        z = complex(z)
        if z.imag < -1e-12:
            continue  # its conjugate gives the conjugate polynomial: the same moduli
        if not any(abs(z - y) <= 1e-9 * max(1.0, abs(z)) for y in out):
            out.append(z)
    return out


def delay_pieces(
    top: Topology, d: int, T: float, families: bool = True
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Small matrices, affine in (α, β), whose spectra together give ρ of Φ_d (module doc).

    One reduced mode of size n_c(d + 2) per distinct component, or, when K_c = κI (and
    ``families``), one companion matrix of size d + 2 per distinct eigenvalue of A_c. Each piece
    is (R0, Rα, Rβ) with the matrix R0 + αRα + βRβ; ρ(Φ_d) = max over pieces of its ρ.
    """
    from auvform.spectra import reduced_delay_matrix

    out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for c in components(top):
        kappa = c.scalar_K
        mus = _families(c.topology.adjacency) if families and kappa is not None else None
        if kappa is not None and mus is not None and c.topology.n > 1:
            out.extend(_companion_parts(kappa, mu, T, d) for mu in mus)
            continue
        vt = c.topology
        R0 = reduced_delay_matrix(vt, 0.0, 0.0, T, d, d)
        Ra = reduced_delay_matrix(vt, 1.0, 0.0, T, d, d) - R0
        Rb = reduced_delay_matrix(vt, 0.0, 1.0, T, d, d) - R0
        out.append((R0, Ra, Rb))
    return out
