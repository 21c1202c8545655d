"""Symmetries of a fleet: common quadratic functions found block by block, verified whole.

A follower permutation g is an *automorphism* of a topology when it keeps the leader links and
the receive graph: b_{g(i)} = b_i and a_{g(i) g(j)} = a_ij. Every block of every mode — P of
(10) and the reduced lift R_d of controller (17) on r = [E(k), F(k), E(k−1), …, E(k−d_max)]
(`auvform.spectra.reduced_delay_matrix`) — is a linear combination of I, K = B + D and the
adjacency A (`auvform.delayblocks`), each of which commutes with g's permutation matrix G. So the
state permutation Ĝ = I_b ⊗ G (the same follower permutation in each of the b time blocks)
commutes with every mode: Ĝ A_d = A_d Ĝ (`state_permutations`; the callee re-checks it entrywise
on the floating-point modes, `invariant_blocks`).

For commuting involutions Ĝ_1 … Ĝ_r (symmetric orthogonal matrices), their joint ±1 eigenspaces
V_χ (χ a sign pattern) are orthogonal, span the state, and are invariant under every mode, since
each mode commutes with every Ĝ_s. In an orthonormal basis Q = [Q_χ] adapted to them every mode
is block diagonal, A_d^χ = Q_χᵀ A_d Q_χ. If P_χ is a quadratic function of block χ with
‖A_d^χ‖_{P_χ} ≤ γ for every d, then P = Σ_χ Q_χ P_χ Q_χᵀ gives ‖A_d‖_P = max_χ ‖A_d^χ‖_{P_χ} ≤ γ
(block diagonal in an orthonormal basis), and conversely averaging any common function over the
group (P ↦ |G|⁻¹ Σ_g Ĝᵀ P Ĝ, convex in the LMIs, so no worse a rate) gives one of this form: the
blocks lose nothing (docs/theory.md §3, "Symmetric fleets"). The blocks are far smaller: a
two-way ring of 10 with leader links at 1 and 6 has a group of order 4 and its 80-dimensional
lift splits into blocks of 24, 16, 24 and 16 states.

None of this is evidence: `symmetric_quadratic` solves the blocks (`auvform.lmi.solve_graph`),
assembles P and verifies it on the very modes with `auvform.lmi.graphcert.verify_graph_certificate`
(the one-node proof of `auvform.switching.verify_quadratic_certificate`, tried at rates closer
to the computed one) — an ordinary common quadratic certificate, stored and re-checked as any
other.

Example
-------
>>> from auvform.topology import Topology
>>> ring = Topology.from_edges("r", 4, [1, 3], [(1, 2), (2, 1), (2, 3), (3, 2), (3, 4), (4, 3),
...     (4, 1), (1, 4)])
>>> [p.tolist() for p in follower_involutions([ring])]
[[0, 3, 2, 1], [2, 1, 0, 3]]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from auvform.lmi import GraphCertificate, LyapunovGraph, solve_graph, verify_graph_certificate

if TYPE_CHECKING:
    from auvform.config import FleetConfig
    from auvform.topology import Topology

__all__ = [
    "MAX_GENERATORS",
    "SEARCH_NODES",
    "fleet_symmetries",
    "follower_involutions",
    "invariant_blocks",
    "state_permutations",
    "symmetric_quadratic",
]

SEARCH_NODES = 20_000
"""Most pairings v ↔ w the backtracking search for involutive automorphisms tests against the
pairs already made (a count, never a clock: the same symmetries on any machine; about 0.2 s
of numpy)."""

MAX_GENERATORS = 6
"""Most commuting involutions used (a group of order up to 64)."""


def _compatible(tops: Sequence[Topology]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Per-follower colours (leader links and in/out degrees of every topology) and the
    adjacencies."""
    cols = []
    for t in tops:
        a = np.asarray(t.adjacency, float)
        cols.extend([np.asarray(t.leader_links, float), a.sum(axis=1), a.sum(axis=0)])
    _u, colour = np.unique(np.array(cols).T, axis=0, return_inverse=True)
    return np.asarray(colour).reshape(-1), [np.asarray(t.adjacency, float) for t in tops]


def _involutions(tops: Sequence[Topology]) -> list[np.ndarray]:
    """Every non-identity involutive automorphism common to ``tops``, in a fixed search order,
    until `SEARCH_NODES` pairings were tested (possibly not all of them)."""
    n = tops[0].n
    colour, adj = _compatible(tops)
    out: list[np.ndarray] = []
    g = np.full(n, -1)
    visited = 0

    def consistent(v: int, w: int) -> bool:
        # every pair already mapped keeps its links both ways, in every topology
        nonlocal visited
        visited += 1
        done = np.nonzero(g >= 0)[0]
        img = g[done]
        return all(
            np.array_equal(a[v, done], a[w, img]) and np.array_equal(a[done, v], a[img, w])
            for a in adj
        )

    def search(v: int) -> None:
        if visited >= SEARCH_NODES:
            return
        if v == n:
            if np.any(g != np.arange(n)):
                out.append(g.copy())
            return
        if g[v] >= 0:
            search(v + 1)
            return
        for w in range(v, n):  # an involution pairs v with itself or with a later free w
            if g[w] >= 0 or colour[w] != colour[v]:
                continue
            g[v], g[w] = w, v
            ok = consistent(v, w) and (w == v or consistent(w, v))
            if ok:
                search(v + 1)
            g[v] = g[w] = -1
            if visited >= SEARCH_NODES:
                return

    search(0)
    return out


def follower_involutions(tops: Sequence[Topology]) -> tuple[np.ndarray, ...]:
    """Commuting involutive automorphisms common to every topology (0-based follower
    permutations), independent: none is a product of the others. Taken greedily in the search
    order, at most `MAX_GENERATORS`. Empty when there are none (or the fleet is too large for
    the search's budget to find them)."""
    if not tops or any(t.n != tops[0].n for t in tops):
        return ()
    n = tops[0].n
    ident = tuple(range(n))
    group = {ident}
    chosen: list[np.ndarray] = []
    for g in _involutions(tops):
        if len(chosen) >= MAX_GENERATORS:
            break
        key = tuple(int(x) for x in g)
        if key in group or any(not np.array_equal(g[h], h[g]) for h in chosen):
            continue
        chosen.append(g)
        group |= {tuple(int(x) for x in np.asarray(e)[g]) for e in group}
    return tuple(chosen)


def state_permutations(tops: Sequence[Topology], blocks: int) -> tuple[np.ndarray, ...]:
    """The follower involutions lifted to a state of ``blocks`` time blocks of n followers
    (block-major: 2 for P of (10), d_max + 2 for the reduced lift): index permutations π of
    the state with A[π][:, π] = A for every mode, by the module docstring's argument."""
    n = tops[0].n if tops else 0
    return tuple(
        np.concatenate([b * n + g for b in range(blocks)]) for g in follower_involutions(tops)
    )


def fleet_symmetries(fleet: FleetConfig) -> tuple[np.ndarray, ...]:
    """`state_permutations` of the fleet's modes: 2 time blocks without delay (P of (10)),
    d_max + 2 with one (the reduced lift)."""
    blocks = 2 if fleet.delay is None else fleet.delay.max + 2
    return state_permutations(fleet.topologies, blocks)


def invariant_blocks(
    matrices: Sequence[np.ndarray], perms: Sequence[np.ndarray]
) -> list[np.ndarray] | None:
    """Orthonormal bases Q_χ (N × n_χ) of the joint ±1 eigenspaces of the permutations that
    commute exactly with every matrix (A[π][:, π] equal to A entry by entry; the others are
    ignored), or None when no permutation does or the blocks would not be smaller."""
    N = matrices[0].shape[0]
    good = []
    for p in perms:
        p = np.asarray(p)
        if p.shape != (N,) or not np.array_equal(np.sort(p), np.arange(N)):
            continue
        if not np.array_equal(p[p], np.arange(N)):
            continue
        if all(np.array_equal(A[np.ix_(p, p)], A) for A in matrices):
            good.append(p)
    if not good:
        return None
    bases = [np.eye(N)]
    for p in good:
        G = np.eye(N)[p]
        nxt = []
        for U in bases:
            M = U.T @ G @ U
            w, V = np.linalg.eigh((M + M.T) / 2.0)
            for sel in (w < 0, w > 0):
                if np.any(sel):
                    nxt.append(U @ V[:, sel])
        bases = nxt
    if len(bases) < 2:
        return None
    return bases


def symmetric_quadratic(
    matrices: Sequence[np.ndarray],
    perms: Sequence[np.ndarray],
    max_work: float,
    stop_below: float = 1.0,
) -> tuple[GraphCertificate | None, int, float] | None:
    """A common quadratic function found block by block (`invariant_blocks`) and verified on
    the whole modes by `auvform.lmi.graphcert.verify_graph_certificate`.

    Returns None when the permutations give no blocks; else (the certificate if it is proven
    below one, else None; the structured rounds spent; the smallest rate proven on the whole
    modes, inf if none — above one it still bounds the growth). Each block's rounds
    (`auvform.lmi.solve.solve_graph`, one node) stop at the first block function whose
    floating-point rate is proven below ``stop_below``; the blocks share ``max_work``.
    """
    mats = [np.asarray(A, dtype=float) for A in matrices]
    bases = invariant_blocks(mats, perms)
    if bases is None:
        return None
    rounds = 0
    left = max_work
    parts = []
    for Q in bases:
        sub = [Q.T @ A @ Q for A in mats]
        graph = LyapunovGraph.common(sub)

        def check(Ps: tuple[np.ndarray, ...], graph: LyapunovGraph = graph) -> float:
            c = verify_graph_certificate(Ps, graph.edges)
            return c.gamma if c is not None and c.proven else math.inf

        run = solve_graph(graph, check=check, stop_below=stop_below, max_work=left)
        rounds += len(run.rounds)
        left -= run.work
        if run.functions is None:
            return None, rounds, math.inf
        P = run.functions[0]
        w = np.linalg.eigvalsh(P)
        parts.append((Q, P / math.sqrt(w[0] * w[-1])))  # κ of the whole: the worst block's
    N = mats[0].shape[0]
    full = np.zeros((N, N))
    for Q, P in parts:
        full += Q @ P @ Q.T
    g = verify_graph_certificate([(full + full.T) / 2.0], LyapunovGraph.common(mats).edges)
    if g is None or not g.proven:
        return None, rounds, math.inf
    if not g.gamma < 1.0:
        return None, rounds, g.gamma
    return g, rounds, g.gamma
