"""The age model of a delay (auvform.agemodel): its bounds against brute-force enumeration of
the allowed delay sequences, its witnesses and its random schedules."""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvform.agemodel import (
    age_schedule,
    age_schedules,
    analyze_age,
    greedy_walk,
    is_closed_walk,
    respects_age,
    search_walks,
    transitions,
)
from auvform.spectra import lifted_delay_matrix, reduced_delay_matrix
from auvform.switching import replay_growth
from auvform.topology import Topology


def _growth(mats, seq):
    P = np.eye(mats[0].shape[0])
    for s in seq:
        P = mats[s] @ P
    return float(np.max(np.abs(np.linalg.eigvals(P)))) ** (1.0 / len(seq))


def brute_closed_walks(mats, allowed, length):
    """max ρ(Π)^(1/k) over every closed walk of k ≤ ``length`` modes: each, repeated, is a
    signal the graph allows, so this is a lower bound on its joint spectral radius."""
    best, arg = 0.0, ()
    for k in range(1, length + 1):
        for seq in itertools.product(range(len(mats)), repeat=k):
            if is_closed_walk(seq, allowed):
                g = _growth(mats, seq)
                if g > best:
                    best, arg = g, seq
    return best, arg


def _fleet(n, b, A, alpha, beta, T, lo, hi):
    top = Topology("t", np.array(b, float), np.array(A, float))
    vals = list(range(lo, hi + 1))
    red = [reduced_delay_matrix(top, alpha, beta, T, d, hi) for d in vals]
    full = [lifted_delay_matrix(top, alpha, beta, T, d, hi) for d in vals]
    return vals, red, full


# small fleets whose age model (max increase 1) is stable, unstable with a climbing witness,
# and one whose arbitrary switching grows by jumps the age model forbids
STABLE = dict(n=2, b=[1, 1], A=[[0, 1], [1, 0]], alpha=0.5038, beta=2.5107, T=0.2, lo=1, hi=4)
CLIMB = dict(n=2, b=[1, 0], A=[[0, 0], [1, 0]], alpha=0.9388, beta=1.0765, T=0.5, lo=0, hi=2)


@functools.lru_cache(maxsize=4)
def _analysis(name):
    spec = {"stable": STABLE, "climb": CLIMB}[name]
    vals, red, full = _fleet(**spec)
    return vals, red, full, analyze_age(red, vals, vals, 1, replay_matrices=full)


def test_transitions_and_respects():
    al = transitions([0, 1, 2, 3], 1)
    assert al[0].tolist() == [True, True, False, False]
    assert al[3].all()  # from the largest delay every delay may follow
    assert transitions([0, 3], None).all()
    assert respects_age([0, 1, 2, 3], 1)  # a sawtooth: the wrap 3 → 0 is a drop
    assert not respects_age([0, 1, 3], 1)
    assert not respects_age([3, 2, 1, 3], 1)  # the step 1 → 3
    assert respects_age([3, 1], 1, cyclic=False)
    assert not respects_age([2, 0, 2], 1)
    assert respects_age([2, 0, 2], 2)


def test_respects_wraps_cyclically():
    # repeated, 3, 1, 2 reads 3 1 2 3 1 2: the step 2 → 3 is allowed, 1 → 3 in (1, 3) is not
    assert respects_age([3, 1, 2], 1)
    assert not respects_age([1, 3], 1)
    assert not respects_age([3, 1], 1)  # the wrap 1 → 3


@settings(max_examples=60, deadline=None)
@given(
    lo=st.integers(0, 5),
    span=st.integers(0, 8),
    m=st.integers(1, 4),
    K=st.integers(0, 300),
    seed=st.integers(0, 2**32 - 1),
)
def test_age_schedule_respects_the_model(lo, span, m, K, seed):
    hi = lo + span
    d = age_schedule(np.random.default_rng(seed), lo, hi, K, m)
    assert d.shape == (K,)
    assert np.all((lo <= d) & (d <= hi))
    assert respects_age(d.tolist(), m, cyclic=False)
    # block by block, runs drawn from their own generators: the same rows as one at a time
    rows = age_schedules([np.random.default_rng(seed + i) for i in range(5)], lo, hi, K, m, 2)
    for i in range(5):
        assert np.array_equal(rows[i], age_schedule(np.random.default_rng(seed + i), lo, hi, K, m))


def test_age_schedule_reaches_every_delay_and_drops():
    d = age_schedule(np.random.default_rng(1), 1, 6, 5000, 1)
    assert set(d.tolist()) == set(range(1, 7))
    assert np.any(np.diff(d) < -1)  # a new packet: the delay may drop by several samples
    assert np.max(np.diff(d)) == 1


@pytest.mark.parametrize("seed", range(6))
def test_walk_search_lower_bound_is_a_closed_walk_below_brute_force(seed):
    rng = np.random.default_rng(seed)
    mats = [0.8 * rng.standard_normal((3, 3)) for _ in range(4)]
    vals = [0, 1, 2, 3]
    al = transitions(vals, 1)
    s = search_walks(mats, al, max_depth=5, max_work=1e9)
    brute, _ = brute_closed_walks(mats, al, 5)
    assert is_closed_walk(s.best_sequence, al)
    assert s.lower == pytest.approx(_growth(mats, s.best_sequence), rel=1e-9)
    assert s.lower <= brute * (1 + 1e-12)
    # the unconstrained best may use a forbidden jump; the constrained one never exceeds it
    free, _ = brute_closed_walks(mats, transitions(vals, None), 5)
    assert brute <= free * (1 + 1e-12)
    if s.complete:  # a complete search's upper bound is above every closed walk's growth
        assert s.upper >= brute * (1 - 1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_greedy_walk_cycles_are_closed_walks(seed):
    rng = np.random.default_rng(10 + seed)
    mats = [rng.standard_normal((4, 4)) / 2.2 for _ in range(5)]
    al = transitions([0, 1, 2, 3, 4], 1)
    g, cycle = greedy_walk(mats, al, steps=2048, max_work=1e8)
    assert cycle and is_closed_walk(cycle, al)
    assert g == pytest.approx(_growth(mats, cycle), rel=1e-6)


def test_stable_fleet_certificate_is_above_every_allowed_product():
    vals, red, _full, sa = _analysis("stable")
    assert sa.verdict == "stable" and sa.upper < 1
    brute, arg = brute_closed_walks(red, transitions(vals, 1), 6)
    assert brute <= sa.upper, (brute, arg, sa.upper)
    assert sa.lower <= sa.upper


def test_per_node_functions_shrink_along_every_allowed_signal():
    """The certificate's claim, on the products of the signals themselves: starting from the
    node d_max (from which every first delay may follow), V = zᵀP_{d(k−1)}z falls by γ² at each
    step of every delay sequence with d(k+1) ≤ d(k) + 1, so ‖L_{d(k−1)}ᵀ Π L_{d_max}⁻ᵀ‖ ≤ γ^k.
    A graph missing an allowed transition would leave the solver free to let V grow there."""
    from auvform.graphcert import GraphCertificate

    vals, red, _full, sa = _analysis("stable")
    cert = sa.certificate
    assert isinstance(cert, GraphCertificate) and cert.gamma < 1
    L = {d: np.linalg.cholesky(P) for d, P in zip(vals, cert.P)}
    start = np.linalg.inv(L[max(vals)].T)
    for k in range(1, 6):
        for seq in itertools.product(range(len(vals)), repeat=k):
            if not respects_age([vals[i] for i in seq], 1, cyclic=False):
                continue
            Pi = np.eye(red[0].shape[0])
            for i in seq:
                Pi = red[i] @ Pi
            g = np.linalg.norm(L[vals[seq[-1]]].T @ Pi @ start, 2)
            assert g <= cert.gamma**k * (1 + 1e-9), (seq, g, cert.gamma**k)


def test_age_problem_has_every_allowed_transition():
    from auvform.agemodel import age_problem

    delays = [0, 1, 2, 3, 0, 1, 2, 3]  # two topologies, topology-major
    mats = [np.eye(2)] * len(delays)
    for m in (1, 2):
        p = age_problem(mats, delays, m)
        assert p.nodes == (0, 1, 2, 3)
        want = {(d, delays[a], a) for d in range(4) for a in range(8) if delays[a] <= d + m}
        assert set(p.constraints) == want


def test_stable_fleet_has_no_common_quadratic_function():
    """The age model is decided where the arbitrary model has no common quadratic function:
    the margin SDP's best common function does not verify below one on these modes."""
    from auvform.quadsdp import margin_certificate

    _vals, red, _full, sa = _analysis("stable")
    assert "per delay node" in sa.upper_method
    common = margin_certificate(red)
    assert common is None or not common.gamma < 1


def test_unstable_fleet_witness_is_an_allowed_sequence_replayed_on_the_full_lift():
    vals, red, full, sa = _analysis("climb")
    assert sa.verdict == "unstable"
    w = sa.witness
    assert w is not None
    delays = [vals[i] for i in w.indices]
    assert respects_age(delays, 1)  # repeated, every step rises by at most one sample
    assert len(set(delays)) > 1  # a climbing cycle, not a constant delay
    assert replay_growth(full, w.indices) > 1
    assert 1 < w.proven_growth <= _growth(red, w.indices) * (1 + 1e-9)
    brute, _ = brute_closed_walks(red, transitions(vals, 1), 7)
    assert sa.lower <= max(brute, _growth(red, w.indices)) * (1 + 1e-9)


@pytest.mark.slow
def test_per_node_functions_over_every_transition_certify_the_arbitrary_model_too():
    """docs/theory.md §10: the fleet without a common quadratic function is certified under the
    arbitrary model as well by one function per delay node once every transition is an edge
    (max increase = d_max − d_min: a graph path-complete for every delay sequence)."""
    from auvform.agemodel import age_problem
    from auvform.graphcert import graph_certificate

    vals, red, _full, _sa = _analysis("stable")
    every = age_problem(red, vals, max(vals) - min(vals))
    assert len(every.constraints) == len(vals) ** 2
    cert = graph_certificate(every)
    assert cert is not None and cert.proven and cert.gamma < 1
