"""Symmetric fleets (auvform.symmetry): the automorphisms found are automorphisms, their lifts
commute with every mode, the blocks split the modes exactly, and the functions found on the
blocks are as good as the best common function of the whole lift, verified whole."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from auvform.config import loads
from auvform.lmi import LyapunovGraph, solve_graph, verify_graph_certificate
from auvform.spectra import reduced_delay_matrix
from auvform.switching import analyze_switching, verify_quadratic_certificate
from auvform.symmetry import (
    fleet_symmetries,
    follower_involutions,
    invariant_blocks,
    state_permutations,
    symmetric_quadratic,
)
from auvform.topology import Topology

GAINS = (0.068, 0.272, 0.2)


def _symmetric_fleet(rng: np.random.Generator, n: int, directed: bool) -> Topology:
    """A random topology closed under a random involution g (edges and leader links)."""
    perm = rng.permutation(n)
    g = np.arange(n)
    for k in range(0, n - 1, 2):
        if rng.random() < 0.7:
            a, b = perm[k], perm[k + 1]
            g[a], g[b] = b, a
    edges = set()
    for i, j in itertools.permutations(range(n), 2):
        if rng.random() < 0.35:
            for e in ((i, j), (int(g[i]), int(g[j]))):
                edges.add(e)
                if not directed:
                    edges.add(e[::-1])
    for i in range(n - 1):  # connected: a path and its image
        for e in ((i, i + 1), (int(g[i]), int(g[i + 1]))):
            edges.add(e)
            edges.add(e[::-1])
    lead = {int(rng.integers(n))}
    lead |= {int(g[v]) for v in lead}
    return Topology.from_edges(
        "t", n, [v + 1 for v in lead], [(i + 1, j + 1) for i, j in sorted(edges)]
    )


def _is_automorphism(top: Topology, g: np.ndarray) -> bool:
    a, b = top.adjacency, top.leader_links
    return bool(np.array_equal(a[np.ix_(g, g)], a) and np.array_equal(b[g], b))


@pytest.mark.parametrize("seed", range(12))
def test_involutions_are_commuting_automorphisms(seed: int) -> None:
    rng = np.random.default_rng(seed)
    top = _symmetric_fleet(rng, int(rng.integers(3, 8)), directed=seed % 2 == 1)
    gens = follower_involutions([top])
    for g in gens:
        assert _is_automorphism(top, g)
        assert np.array_equal(g[g], np.arange(top.n)) and not np.array_equal(g, np.arange(top.n))
    for g, h in itertools.combinations(gens, 2):
        assert np.array_equal(g[h], h[g])


def test_brute_force_finds_every_involution_group() -> None:
    """On small graphs the generators span every involutive automorphism that commutes with
    them (checked against all n! permutations)."""
    rng = np.random.default_rng(7)
    for _ in range(6):
        top = _symmetric_fleet(rng, 5, directed=False)
        gens = follower_involutions([top])
        group = {tuple(range(5))}
        for g in gens:
            group |= {tuple(np.asarray(e)[g]) for e in group}
        for p in itertools.permutations(range(5)):
            q = np.array(p)
            if not _is_automorphism(top, q) or not np.array_equal(q[q], np.arange(5)):
                continue
            if all(np.array_equal(q[g], g[q]) for g in gens):
                assert p in group  # else the greedy choice could have taken one more


def test_search_finds_exactly_the_involutive_automorphisms() -> None:
    """`_involutions` against all n! permutations on small directed and undirected graphs."""
    from auvform.symmetry import _involutions

    rng = np.random.default_rng(11)
    for k in range(40):
        n = int(rng.integers(3, 6))
        top = _symmetric_fleet(rng, n, directed=k % 2 == 0)
        want = {
            p
            for p in itertools.permutations(range(n))
            if p != tuple(range(n))
            and _is_automorphism(top, np.array(p))
            and np.array_equal(np.array(p)[list(p)], np.arange(n))
        }
        got = {tuple(int(x) for x in g) for g in _involutions([top])}
        assert got == want


@pytest.mark.parametrize("seed", range(8))
def test_blocks_split_every_mode_exactly(seed: int) -> None:
    """The lifted permutations commute with every reduced lift, entry for entry, and the
    blocks carry the whole spectrum of every mode."""
    rng = np.random.default_rng(100 + seed)
    top = _symmetric_fleet(rng, int(rng.integers(3, 7)), directed=seed % 2 == 0)
    dmax = int(rng.integers(1, 4))
    mats = [reduced_delay_matrix(top, *GAINS, d, dmax) for d in range(dmax + 1)]
    perms = state_permutations([top], dmax + 2)
    for p in perms:
        for A in mats:
            assert np.array_equal(A[np.ix_(p, p)], A)
    blocks = invariant_blocks(mats, perms)
    if not follower_involutions([top]):
        assert blocks is None
        return
    assert blocks is not None
    Q = np.hstack(blocks)
    N = mats[0].shape[0]
    assert np.allclose(Q.T @ Q, np.eye(N), atol=1e-12)
    for A in mats:
        for U in blocks:
            assert np.abs(A @ U - U @ (U.T @ A @ U)).max() < 1e-12  # U's span is invariant
        want = np.sort_complex(np.linalg.eigvals(A))
        got = np.sort_complex(np.concatenate([np.linalg.eigvals(U.T @ A @ U) for U in blocks]))
        assert np.allclose(want, got, atol=1e-7)


def test_wrong_permutations_are_ignored() -> None:
    A = np.array([[0.5, 0.1], [0.0, 0.4]])
    assert invariant_blocks([A], [np.array([1, 0])]) is None  # does not commute
    assert invariant_blocks([A], [np.array([0, 0])]) is None  # not a permutation


def _full_rate(mats: list[np.ndarray]) -> float:
    graph = LyapunovGraph.common(mats)

    def check(Ps: tuple[np.ndarray, ...]) -> float:
        c = verify_graph_certificate(Ps, graph.edges)
        return c.gamma if c is not None and c.proven else math.inf

    run = solve_graph(graph, check=check)
    return run.checked


@pytest.mark.parametrize(
    "seed", [0, 1, *(pytest.param(k, marks=pytest.mark.slow) for k in range(2, 6))]
)
def test_blocks_lose_nothing_against_the_whole_lift(seed: int) -> None:
    """The function assembled from the blocks verifies on the whole modes (by the separate
    common-quadratic verifier too), at a rate no worse than the best common function found on
    the whole lift."""
    rng = np.random.default_rng(200 + seed)
    top = _symmetric_fleet(rng, int(rng.integers(3, 6)), directed=False)
    if not follower_involutions([top]):
        pytest.skip("no symmetry drawn")
    dmax = int(rng.integers(1, 3))
    mats = [reduced_delay_matrix(top, *GAINS, d, dmax) for d in range(dmax + 1)]
    got = symmetric_quadratic(mats, state_permutations([top], dmax + 2), 1e12, stop_below=0.0)
    assert got is not None
    cert, _rounds, rate = got
    whole = _full_rate(mats)
    if whole < 1.0:
        assert cert is not None and rate < 1.0
        assert rate <= whole + 1e-4
        again = verify_quadratic_certificate(cert.P[0], mats)
        assert again is not None
        assert max(again.gammas) <= rate  # its own norms of the modes, below the proven rate
        # the claim itself: every product of three modes contracts in the P-norm
        L = np.linalg.cholesky(cert.P[0])
        for seq in itertools.product(range(len(mats)), repeat=3):
            Pi = mats[seq[2]] @ mats[seq[1]] @ mats[seq[0]]
            G = np.linalg.solve(L, (L.T @ Pi).T).T
            assert np.linalg.norm(G, 2) <= rate**3 * (1 + 1e-9)


@pytest.mark.slow
def test_symmetric_ring_is_certified_by_its_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    text = "\n".join(
        [
            "version: 1",
            "followers: 6",
            "topologies:",
            "  - leader: [1, 4]",
            "    edges: [[1,2],[2,1],[2,3],[3,2],[3,4],[4,3],[4,5],[5,4],[5,6],[6,5],[6,1],[1,6]]",
            "gains: {alpha: 0.068, beta: 0.272, T: 0.2}",
            "delay: {min: 0, max: 3, varying: true}",
            "",
        ]
    )
    fleet = loads(text)
    perms = fleet_symmetries(fleet)
    assert len(perms) == 2
    top = fleet.topologies[0]
    mats = [reduced_delay_matrix(top, *GAINS, d, 3) for d in range(4)]
    blocks = invariant_blocks(mats, perms)
    assert blocks is not None and sorted(U.shape[1] for U in blocks) == [5, 5, 10, 10]
    import auvform.switching as sw

    monkeypatch.setattr(sw, "MAX_SDP_COST", 0.0)  # the blocks are used where the SDP is not
    sa = analyze_switching(mats, list(range(4)), symmetries=perms)
    assert sa.verdict == "stable" and sa.certificate is not None
    assert "symmetry blocks" in sa.upper_method
    assert verify_quadratic_certificate(sa.certificate.P, mats) is not None
    plain = analyze_switching(mats, list(range(4)))
    assert plain.verdict == "stable" and "symmetry" not in plain.upper_method
