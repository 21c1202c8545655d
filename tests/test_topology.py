"""Topologies: the paper's eigenvalues, and reachability by graph search vs singularity of M."""

from __future__ import annotations

import numpy as np
from hypothesis import given

from auvform.topology import Topology, analyze_topology, eigenvalues, unreachable_followers

from .conftest import EX1, EX2, topologies


def test_paper_example_eigenvalues():
    np.testing.assert_allclose(eigenvalues(EX1).real, [1, 5, 5, 5], atol=1e-12)
    np.testing.assert_allclose(
        eigenvalues(EX2).real, [(3 - 5**0.5) / 2, 1, 1, (3 + 5**0.5) / 2], atol=1e-7
    )
    np.testing.assert_allclose(eigenvalues(EX2).imag, 0, atol=1e-7)


def test_matrices_follow_the_paper():
    L = np.array([[1, -1, 0, 0], [-1, 1, 0, 0], [-1, 0, 1, 0], [0, 0, -1, 1]], dtype=float)
    np.testing.assert_array_equal(EX2.laplacian, L)
    np.testing.assert_array_equal(EX2.B, np.diag([1.0, 0, 0, 0]))
    np.testing.assert_array_equal(EX2.M, EX2.B + L)
    assert EX2.edges == [(1, 2), (2, 1), (3, 1), (4, 3)]


def test_unreachable_named():
    t = Topology.from_edges("broken", 4, [1], [(2, 1), (3, 4), (4, 3)])
    assert unreachable_followers(t) == (3, 4)
    a = analyze_topology(t)
    assert not a.reachable and a.unreachable == (3, 4)


def test_chain_is_reachable_through_the_middle():
    # 3 <- 2 <- 1 <- leader: direction matters
    t = Topology.from_edges("chain", 3, [1], [(2, 1), (3, 2)])
    assert unreachable_followers(t) == ()
    backwards = Topology.from_edges("chain", 3, [1], [(1, 2), (2, 3)])
    assert unreachable_followers(backwards) == (2, 3)


@given(topologies(n_max=7))
def test_reachability_iff_M_nonsingular(top):
    # independent check: rank of M (exact integer matrix, small n)
    singular = np.linalg.matrix_rank(top.M) < top.n
    assert singular == bool(unreachable_followers(top))
