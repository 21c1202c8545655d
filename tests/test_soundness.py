"""The soundness regressions of issue 10, each with a test that fails if the bug comes back."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvform.certification import CertifyOptions, DwellWitness, certify
from auvform.certification.evidence import ModeRef
from auvform.certification.modes import respects_dwell as _respects_dwell
from auvform.config import loads
from auvform.report.evidence import witness_to_dict
from auvform.switching import (
    dwell_time_bound,
    product,
    prove_cycle_growth,
    proven_growth,
    search_products,
)
from tests.conftest import SLOW

FAST = CertifyOptions(simulate=False)


def exhaustive_lower(mats, depth):
    best = 0.0
    for k in range(1, depth + 1):
        for seq in itertools.product(range(len(mats)), repeat=k):
            best = max(best, max(abs(np.linalg.eigvals(product(mats, seq)))) ** (1 / k))
    return best


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6), st.integers(3, 9))
def test_truncated_product_search_never_claims_an_upper_bound_it_did_not_prove(seed, width):
    rng = np.random.default_rng(seed)
    mats = [rng.normal(size=(3, 3)) / 2.2 for _ in range(3)]
    s = search_products(mats, max_depth=6, max_width=width)
    truth = exhaustive_lower(mats, 6)  # every product's ρ^(1/k) is a lower bound on the JSR
    assert s.upper >= truth * (1 - 1e-12)
    assert s.lower <= truth * (1 + 1e-12)


def test_pruned_after_truncation_keeps_the_earlier_bound():
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(300):
        mats = [rng.normal(size=(2, 2)) / 1.9 for _ in range(3)]
        s = search_products(mats, max_depth=8, max_width=3)
        if not s.complete and s.stopped_by == "pruned":
            hits += 1
            assert (
                s.upper > s.lower or s.upper == float("inf") or s.upper >= exhaustive_lower(mats, 4)
            )
    assert hits > 0  # the branch the false dwell certificate came through is exercised


def chain_yaml(n: int, alpha: float = 0.990025, beta: float = 1, T: float = 1) -> str:
    edges = ", ".join(f"[{i}, {i - 1}]" for i in range(2, n + 1))
    return (
        f"version: 1\nfollowers: {n}\ntopologies:\n  - {{name: chain, leader: [1], edges: [{edges}]}}\n"
        f"gains: {{alpha: {alpha}, beta: {beta}, T: {T}}}\n"
    )


@pytest.mark.parametrize("n", [2, 3, 6, 16, 64, 128])
def test_defective_chains_are_decided_exactly(n):
    r = certify(loads(chain_yaml(n), "chain.yaml"), FAST)
    assert r.verdict == "certified" and r.method == "exact"
    assert abs(r.rate - 0.995) < 1e-12
    spec = r.check("spectral")
    assert "DISAGREES" not in spec.summary and spec.data["agrees_with_theorem"]
    assert r.check("theorem-1").holds  # on exact eigenvalues, the paper's theorem agrees


@pytest.mark.parametrize("n", [3, 16])
def test_the_confirming_simulation_does_not_overrule_an_exact_proof(n):
    r = certify(loads(chain_yaml(n), "chain.yaml"), CertifyOptions(simulate=True))
    assert r.verdict == "certified"
    assert r.check("simulation").holds in (True, None)


@pytest.mark.parametrize("n", [2, 16, 64])
def test_unstable_chains_are_rejected_with_an_exact_witness(n):
    r = certify(loads(chain_yaml(n, alpha=1.0001), "chain.yaml"), FAST)
    assert r.verdict == "rejected"
    w = witness_to_dict(r.witness)
    assert w["kind"] == "eigenvalue" and w["proof"] == "exact" and w["lambda"] == [1.0, 0.0]


def test_no_growth_proof_for_a_stable_jordan_block():
    # an 8-fold Jordan block at 0.995: floating point puts eigenvalues off by about ε^(1/8)
    J = 0.995 * np.eye(8) + np.diag(np.ones(7), 1)
    assert (
        max(abs(np.linalg.eigvals(J + 1e-15 * np.random.default_rng(0).normal(size=(8, 8)))))
        > 0.995
    )
    for r in (0.996, 1.0, 1.001, 1.01):
        assert not prove_cycle_growth([J], [0], r)
        assert not prove_cycle_growth([J], [0] * 5, r)  # nor a power of it, step by step
    assert prove_cycle_growth([1.02 * np.eye(3) + np.diag([1.0, 1.0], 1)], [0], 1.01)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**6))
def test_growth_proofs_hold_on_random_matrices(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(4, 4))
    rho = max(abs(np.linalg.eigvals(A)))
    for r in (0.5 * rho, 0.99 * rho, 1.01 * rho, 2 * rho):
        if prove_cycle_growth([A], [0], r):
            assert rho >= r * (1 - 1e-9)


def test_respects_dwell_counts_runs_cyclically():
    a, b = ModeRef("a"), ModeRef("b")
    assert _respects_dwell([a, a, b, b, b, a], 3)  # the wrap joins a,a and a: runs 3 and 3
    assert not _respects_dwell([a, a, b, b, b, a], 4)
    assert not _respects_dwell([a, b], 2)
    assert _respects_dwell([a, a, a], 10)  # never switches


PAIR = """version: 1
followers: 2
topologies:
  - {name: ring, leader: [1], edges: [[1, 2], [2, 1]]}
  - {name: star, leader: [1, 2], edges: [[2, 1]]}
gains: {alpha: 0.67084, beta: 0.81483, T: 0.69590}
"""


def test_design_notes_pair_with_dwell_is_never_rejected_by_a_fast_witness():
    # arbitrary switching diverges (ring⁵ star²), but not when the dwell is long enough
    free = certify(loads(PAIR, "pair.yaml"), FAST)
    assert free.verdict == "rejected" and free.witness.kind == "switching"
    slow = certify(loads(PAIR + "switching: {dwell: 40}\n", "pair.yaml"), FAST)
    assert slow.verdict == "certified"
    for tau in (2, 8):
        r = certify(loads(PAIR + f"switching: {{dwell: {tau}}}\n", "pair.yaml"), FAST)
        if r.verdict == "rejected":
            assert isinstance(r.witness, DwellWitness) or _respects_dwell(r.witness.sequence, tau)
            if isinstance(r.witness, DwellWitness):
                assert all(run.samples >= tau for run in r.witness.runs)
                assert r.witness.replayed_growth > 1 and r.witness.proven_growth > 1


def _dwell_growth(mats, runs):
    N = mats[0].shape[0]
    P, k, ls = np.eye(N), 0, 0.0
    for i, t in runs:
        P = np.linalg.matrix_power(mats[i], t) @ P
        k += t
        s = np.linalg.norm(P)
        P /= s
        ls += np.log(s)
    return np.exp((np.log(max(abs(np.linalg.eigvals(P)))) + ls) / k)


def test_dwell_verdicts_against_dwell_respecting_products():
    """2 followers, 3 topologies near the boundary: a certified dwell admits no growing
    dwell-respecting product; a refuted one has a witness with runs ≥ dwell that grows."""
    from auvform.spectra import closed_loop_matrix
    from auvform.topology import Topology

    rng = np.random.default_rng(11)
    seen = {True: 0, False: 0, None: 0}
    while sum(seen.values()) < (40 if SLOW else 6):
        tops = []
        while len(tops) < 3:
            A = (rng.random((2, 2)) < 0.5).astype(float)
            np.fill_diagonal(A, 0)
            b = (rng.random(2) < 0.5).astype(float)
            if b.any():
                tops.append(Topology("t", b, A))
        a, be, T = rng.uniform(0.1, 1.5), rng.uniform(0.1, 2), rng.uniform(0.2, 1)
        mats = [closed_loop_matrix(t.M, a, be, T) for t in tops]
        rho = max(max(abs(np.linalg.eigvals(A))) for A in mats)
        if not 0.85 < rho < 0.999:
            continue
        tau = int(rng.integers(2, 16))
        r = dwell_time_bound([[A] for A in mats], tau, sdp_solves=2)
        seen[r.certified] += 1
        if r.certified:
            for _ in range(200):
                k = int(rng.integers(2, 5))
                modes = [int(rng.integers(3))]
                for _ in range(k - 1):
                    modes.append(int((modes[-1] + rng.integers(1, 3)) % 3))
                runs = [(i, int(rng.integers(tau, 3 * tau))) for i in modes]
                assert _dwell_growth(mats, runs) < 1.0
        elif r.certified is False:
            assert all(t >= tau for (_g, _m, t) in r.witness)
            assert _dwell_growth(mats, [(g, t) for (g, _m, t) in r.witness]) > 1.0
            seq = [g for (g, _m, t) in r.witness for _ in range(t)]
            assert proven_growth(mats, seq) is not None
    assert seen[True] > 0


def test_verdicts_do_not_depend_on_the_clock(monkeypatch):
    """The same JSON whether the machine is infinitely fast or a year passes per call."""
    text = PAIR
    base = certify(loads(text, "pair.yaml"), FAST)
    t = [0.0]

    def slow_clock() -> float:
        t[0] += 3.15e7
        return t[0]

    monkeypatch.setattr(time, "monotonic", slow_clock)
    slow = certify(loads(text, "pair.yaml"), FAST)
    assert (slow.verdict, slow.message) == (base.verdict, base.message)
    assert witness_to_dict(slow.witness) == witness_to_dict(base.witness)
