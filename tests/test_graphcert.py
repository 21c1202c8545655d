"""Lyapunov functions on a graph (auvform.graphcert): the verification is independent of the
solver, and what it certifies holds for the products along the graph's walks."""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from auvform.graphcert import (
    MAX_GRAPH_WORK,
    GraphProblem,
    graph_certificate,
    graph_round_work,
    verify_graph_certificate,
)
from auvform.switching import verify_quadratic_certificate


def _walk_norms_hold(cert, problem, length):
    """‖L_{v_k}ᵀ Π L_{v_0}⁻ᵀ‖ ≤ γ^k for every walk of ≤ ``length`` edges: the statement the
    certificate makes, checked on the products themselves (not on the verifier's formula)."""
    Ls = [np.linalg.cholesky(P) for P in cert.P]
    out = {}
    for i, j, a in problem.constraints:
        out.setdefault(i, []).append((j, a))
    worst = 0.0
    frontier = [(v, (), np.eye(problem.dimension)) for v in range(len(problem.nodes))]
    for k in range(1, length + 1):
        nxt = []
        for v0, path, Pi in frontier:
            last = path[-1][0] if path else v0
            for j, a in out.get(last, []):
                Q = problem.matrices[a] @ Pi
                G = Ls[j].T @ Q @ np.linalg.inv(Ls[v0].T)
                worst = max(worst, np.linalg.norm(G, 2) ** (1 / k) / cert.gamma)
                nxt.append((v0, (*path, (j, a)), Q))
        frontier = nxt
    return worst <= 1 + 1e-9, worst


def _two_node_problem():
    rng = np.random.default_rng(4)
    A = []
    for _ in range(3):
        X = rng.standard_normal((3, 3))
        A.append(0.9 * X / np.linalg.norm(X, 2) @ np.array([[1, 2, 0], [0, 1, 0], [0, 0, 1.0]]))
    # node 0 may apply modes 0 and 2, node 1 modes 1 and 2 (a tiny constrained graph)
    cons = ((0, 0, 0), (0, 1, 2), (1, 0, 1), (1, 1, 2))
    return GraphProblem(("a", "b"), cons, tuple(A))


@functools.lru_cache(maxsize=1)
def _fleet_problem():
    """The age model (max increase 1) of a 2-follower fleet with delay 1..4 that has no common
    quadratic function (tests/test_agemodel.py has it as a fleet)."""
    from auvform.agemodel import age_problem
    from auvform.spectra import reduced_delay_matrix
    from auvform.topology import Topology

    top = Topology("t", np.array([1.0, 1.0]), np.array([[0.0, 1.0], [1.0, 0.0]]))
    mats = [reduced_delay_matrix(top, 0.5038, 2.5107, 0.2, d, 4) for d in range(1, 5)]
    return age_problem(mats, [1, 2, 3, 4], 1)


def test_one_node_graph_is_a_common_quadratic_function():
    rng = np.random.default_rng(0)
    A = [0.3 * rng.standard_normal((4, 4)) for _ in range(2)]
    X = rng.standard_normal((4, 4))
    P = X @ X.T + 4 * np.eye(4)
    problem = GraphProblem(("only",), ((0, 0, 0), (0, 0, 1)), tuple(A))
    g = verify_graph_certificate([P], problem)
    q = verify_quadratic_certificate(P, A)
    assert g is not None and q is not None
    assert g.gamma == pytest.approx(q.gamma, rel=1e-9)


@pytest.mark.parametrize("make", [_two_node_problem, _fleet_problem])
def test_solved_certificate_holds_on_walk_products(make):
    problem = make()
    cert = graph_certificate(problem)
    assert cert is not None and cert.gamma < 1
    ok, worst = _walk_norms_hold(cert, problem, 5)
    assert ok, worst


def test_verifier_rejects_planted_errors():
    problem = _fleet_problem()
    cert = graph_certificate(problem)
    assert cert is not None and cert.gamma < 1
    # a node function shrunk: the constraints into that node no longer decrease as claimed
    P = list(cert.P)
    P[1] = 0.01 * P[1]
    bad = verify_graph_certificate(P, problem)
    assert bad is not None and not bad.gamma < 1
    # the nodes swapped: the same matrices in the wrong places
    swapped = verify_graph_certificate(list(reversed(cert.P)), problem)
    assert swapped is None or not swapped.gamma < 1
    # not positive definite, wrong size, not finite: no certificate at all
    assert verify_graph_certificate([*cert.P[:-1], -cert.P[-1]], problem) is None
    assert verify_graph_certificate(list(cert.P[:-1]), problem) is None
    nan = np.full_like(cert.P[0], np.nan)
    assert verify_graph_certificate([*cert.P[:-1], nan], problem) is None


def test_constrained_certificate_can_beat_any_common_function():
    """Two modes whose arbitrary switching grows (A₁A₂ has ρ > 1), on a graph where each mode
    may only repeat itself: one function per node exists, a common one cannot (it would bound
    ρ(A₁A₂) by γ² < 1)."""
    A1 = np.array([[0.9, 2.0], [0.0, 0.9]])
    A2 = A1.T
    both = np.linalg.eigvals(A1 @ A2)
    assert max(abs(both)) > 1  # arbitrary switching is unstable
    problem = GraphProblem(("1", "2"), ((0, 0, 0), (1, 1, 1)), (A1, A2))
    cert = graph_certificate(problem)
    assert cert is not None and cert.gamma < 1
    assert verify_quadratic_certificate(cert.P[0], [A1, A2]).gamma > 1


def test_solver_output_is_only_a_candidate():
    """Whatever the solver returns goes through the verifier: a candidate of the wrong shape,
    one matrix short, or indefinite is not a certificate."""
    from auvform.lmi import solve_graph

    problem = _two_node_problem()
    run = solve_graph(problem.graph())
    assert run.functions is not None
    cand = run.functions
    assert verify_graph_certificate([c[:2, :2] for c in cand], problem) is None
    assert verify_graph_certificate([cand[0]], problem) is None
    shift = max(np.linalg.eigvalsh(c)[-1] for c in cand) + 1
    assert verify_graph_certificate([c - shift * np.eye(3) for c in cand], problem) is None


def test_work_is_counted_before_solving():
    problem = _fleet_problem()
    assert 0 < graph_round_work(problem) <= MAX_GRAPH_WORK
    K, N = 20, 60  # 20 nodes of 60 × 60 functions: a Newton system of 36,600 unknowns
    cons = tuple((i, (i + 1) % K, 0) for i in range(K))
    big = GraphProblem(tuple(range(K)), cons, (0.5 * np.eye(N),))
    assert graph_round_work(big) > MAX_GRAPH_WORK
    assert graph_certificate(big) is None  # refused from its size, before any work


@pytest.mark.parametrize("seed", range(3))
def test_random_graph_certificates_bound_every_walk(seed):
    """Modes S Dᵢ S⁻¹ with ‖Dᵢ‖ < 1 (so some certificate exists) and a non-orthogonal S (so
    the identity is not one): whatever verifies holds on every walk's product."""
    rng = np.random.default_rng(seed)
    N, V = 3, 3
    S = np.eye(N) + 2.0 * rng.standard_normal((N, N))
    A = []
    for _ in range(V):
        D = rng.standard_normal((N, N))
        A.append(S @ (0.95 * D / np.linalg.norm(D, 2)) @ np.linalg.inv(S))
    cons = tuple((i, j, j) for i, j in itertools.product(range(V), repeat=2) if j <= i + 1)
    problem = GraphProblem(tuple(range(V)), cons, tuple(A))
    assert max(np.linalg.norm(X, 2) for X in A) > 1  # the Euclidean norm certifies nothing
    cert = graph_certificate(problem)
    assert cert is not None and cert.gamma < 1
    ok, worst = _walk_norms_hold(cert, problem, 5)
    assert ok, worst
