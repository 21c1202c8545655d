"""Switched systems: the design notes' examples and property tests of the bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvform.spectra import closed_loop_matrix, lifted_delay_matrix, reduced_delay_matrix
from auvform.switching import (
    analyze_switching,
    dwell_time_bound,
    product,
    replay_growth,
    search_products,
    verify_dwell_certificate,
    verify_quadratic_certificate,
)
from auvform.topology import Topology

from .conftest import EX1, EX2

MODE1 = Topology("mode-1", [1, 0], [[0, 1], [1, 0]])
MODE2 = Topology("mode-2", [1, 1], [[0, 0], [1, 0]])
PAIR_GAINS = (0.67084, 0.81483, 0.69590)


def pair():
    return [closed_loop_matrix(t.M, *PAIR_GAINS) for t in (MODE1, MODE2)]


def test_design_notes_pair_each_stable_switching_unstable():
    mats = pair()
    rho = [np.max(np.abs(np.linalg.eigvals(A))) for A in mats]
    assert abs(rho[0] - 0.9526) < 1e-4 and abs(rho[1] - 0.8705) < 1e-4
    r = analyze_switching(mats, ["mode-1", "mode-2"], max_depth=10)
    assert r.verdict == "unstable"
    assert r.witness is not None and r.witness.growth >= 1.00815
    # the witness recomputed from scratch, in time order
    seq = r.witness.indices
    grow = np.max(np.abs(np.linalg.eigvals(product(mats, seq)))) ** (1 / len(seq))
    assert abs(grow - r.witness.growth) < 1e-12
    assert r.witness.replayed_growth > 1.0
    assert r.lower <= r.upper


def test_design_notes_sequence_grows():
    mats = pair()
    seq = (0, 0, 0, 0, 0, 1, 1)
    grow = np.max(np.abs(np.linalg.eigvals(product(mats, seq)))) ** (1 / 7)
    assert abs(grow - 1.00815) < 1e-5
    assert abs(replay_growth(mats, seq) - grow) < 1e-4


def test_paper_topologies_switching_at_will_certified():
    mats = [closed_loop_matrix(t.M, 0.25, 0.92, 0.2) for t in (EX1, EX2)]
    r = analyze_switching(mats, ["ideal", "degraded"])
    assert r.verdict == "stable" and r.certificate is not None
    again = verify_quadratic_certificate(r.certificate.P, mats)
    assert again is not None and again.gamma < 1


def test_paper_example3_varying_delay_certified():
    mats = [reduced_delay_matrix(EX2, 0.068, 0.272, 0.2, d, 4) for d in range(1, 5)]
    r = analyze_switching(mats, [1, 2, 3, 4])
    assert r.verdict == "stable"
    assert 0.99346 < r.upper < 1.0
    assert r.certificate is not None and r.certificate.gamma == r.upper


def test_delay_counterexample_rejected_with_replay_on_full_lift():
    g = (0.1728, 1.4487, 0.5)
    red = [reduced_delay_matrix(EX2, *g, d, 4) for d in range(1, 5)]
    full = [lifted_delay_matrix(EX2, *g, d, 4) for d in range(1, 5)]
    r = analyze_switching(red, [1, 2, 3, 4], replay_matrices=full)
    assert r.verdict == "unstable" and r.witness.growth > 1.019
    assert r.witness.replayed_growth > 1.0


def test_certificate_forged_is_not_accepted():
    mats = pair()
    assert verify_quadratic_certificate(-np.eye(4), mats) is None
    c = verify_quadratic_certificate(np.eye(4), mats)
    assert c is not None and c.gamma > 1  # identity certifies nothing here


def test_gripenberg_bound_settles_a_non_quadratic_case():
    # a pair whose JSR the branch and bound settles exactly: ρ(AB)^(1/2) = ‖A‖₂
    A = np.array([[0.5, 0.7], [0.0, 0.5]])
    B = np.array([[0.5, 0.0], [0.7, 0.5]])
    s = search_products([A, B], max_depth=12)
    assert s.complete and s.stopped_by == "pruned"
    assert s.lower <= s.upper < s.lower + 1e-9
    assert s.upper < 1 and max(np.abs(np.linalg.eigvals(A))) < s.lower


@st.composite
def mode_sets(draw):
    n = draw(st.integers(2, 3))
    m = draw(st.integers(2, 3))
    scale = draw(st.floats(0.3, 1.3))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    mats = []
    for _ in range(m):
        A = rng.normal(size=(n, n))
        A *= scale / max(1e-9, np.max(np.abs(np.linalg.eigvals(A))))
        mats.append(A)
    return mats


@settings(max_examples=25, deadline=None)
@given(mode_sets())
def test_bounds_are_consistent(mats):
    r = analyze_switching(mats, list(range(len(mats))), max_depth=6)
    assert r.lower <= r.upper * (1 + 1e-9)
    assert r.lower >= max(r.rho) - 1e-12  # single modes are products of length 1
    if r.witness is not None:
        seq = r.witness.indices
        grow = np.max(np.abs(np.linalg.eigvals(product(mats, seq)))) ** (1 / len(seq))
        assert grow > 1 and abs(grow - r.witness.growth) < 1e-9
    if r.certificate is not None:
        c = verify_quadratic_certificate(r.certificate.P, mats)
        assert c is not None and abs(c.gamma - r.certificate.gamma) < 1e-9
        # no product may beat the certified bound
        rng = np.random.default_rng(0)
        for k in range(1, 7):
            for _ in range(10):
                seq = rng.integers(0, len(mats), size=k)
                rho = np.max(np.abs(np.linalg.eigvals(product(mats, seq))))
                assert rho <= c.gamma**k * (1 + 1e-9)
    if r.verdict == "stable":
        assert r.upper < 1


def test_dwell_time_for_the_pair():
    mats = pair()
    groups = [[A] for A in mats]
    d = dwell_time_bound(groups, requested=None)
    assert d.smallest_certified is not None and d.smallest_certified > 1
    tau = d.smallest_certified
    ok = dwell_time_bound(groups, requested=tau)
    assert ok.certified and ok.certificate is not None
    # the certificate is re-verified from its matrices, independently of the search
    again = verify_dwell_certificate(ok.certificate.Ps, groups, tau)
    assert again is not None and again.switch < 1
    # and it does not verify for arbitrary switching (dwell 1): the pair is unstable then
    assert verify_dwell_certificate(ok.certificate.Ps, groups, 1) is None
    # the witness of the notes switches after 5 and 2 samples: dwell 2 is refuted by a witness
    # whose every run is at least 2 samples long, with its growth proven
    bad = dwell_time_bound(groups, requested=2)
    assert bad.certified is False and bad.witness is not None
    assert all(t >= 2 for (_g, _m, t) in bad.witness) and bad.witness_growth > 1
    seq = [g for (g, _m, t) in bad.witness for _ in range(t)]
    k = len(seq)
    rho = max(abs(np.linalg.eigvals(product(mats, seq))))
    assert rho ** (1 / k) >= bad.witness_growth


def _resonant_pair(theta: float = 0.05, a: float = 1.05, r: float = 0.99) -> list[np.ndarray]:
    """Two stable modes (ρ = r) whose switching every quarter turn destabilizes: the cycle is
    hundreds of steps long, far beyond branch and bound's depth."""
    c, s = np.cos(theta), np.sin(theta)
    rot = np.array([[c, -s], [s, c]])
    return [r * rot @ np.diag([a, 1 / a]), r * rot @ np.diag([1 / a, a])]


def test_greedy_cycles_find_the_resonance_branch_and_bound_misses():
    from auvform.switching import greedy_cycle, proven_growth

    mats = _resonant_pair()
    assert search_products(mats, max_depth=8).lower < 1  # nothing within depth 8
    g, cycle = greedy_cycle(mats)
    assert g > 1.005 and len(cycle) > 100
    proven = proven_growth(mats, cycle)
    assert proven is not None and 1 < proven <= g
    r = analyze_switching(mats, ["a", "b"], max_depth=8)
    assert r.verdict == "unstable" and r.witness is not None
    assert len(r.witness.sequence) == len(cycle) and r.witness.replayed_growth > 1


def test_greedy_cycles_respect_the_work_budget_and_stay_lower_bounds():
    from auvform.switching import greedy_cycle

    mats = _resonant_pair()
    assert greedy_cycle(mats, max_work=1e3) == (-1.0, ())  # not even 64 steps affordable
    stable = [0.5 * A for A in mats]
    g, cycle = greedy_cycle(stable)
    if cycle:  # a lower bound: never above a verified upper bound
        cert = verify_quadratic_certificate(np.eye(2), stable)
        assert cert is not None and g <= cert.gamma


def _certify_undirected_chain(n: int, d_max: int):
    """`certify` (no simulation) on an undirected chain led at follower 1, paper gains,
    delay 0..d_max varying."""
    from auvform.certification import CertifyOptions, certify
    from auvform.config import loads

    edges = [[i + 1, i] for i in range(1, n)] + [[i, i + 1] for i in range(1, n)]
    fleet = loads(
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader: [1]\n    edges: {edges}\n"
        "gains: {alpha: 0.068, beta: 0.272, T: 0.2}\n"
        f"delay: {{min: 0, max: {d_max}, varying: true}}\n"
    )
    return certify(fleet, CertifyOptions(simulate=False))


def test_a_resonant_delay_cycle_rejects_a_20_follower_chain():
    """Every constant delay 0..6 is stable on this undirected chain, yet a delay sequence of a
    few thousand samples found by the greedy search destabilizes it, proven and replayed."""
    r = _certify_undirected_chain(20, 6)
    assert r.verdict == "rejected"
    lifted = next(c for c in r.checks if c.name == "lifted-delay")
    assert lifted.holds  # no constant delay is unstable
    switching = next(c for c in r.checks if c.name == "switching")
    assert switching.method == "greedy cycle"
    assert len(r.witness.sequence) > 100 and r.witness.proven_growth > 1


def _undirected_chain_modes(n: int, d_max: int) -> list[np.ndarray]:
    """Reduced delay lifts R_0 … R_dmax of an undirected chain led at follower 1 (sparse)."""
    adj = np.zeros((n, n))
    for i in range(n - 1):
        adj[i, i + 1] = adj[i + 1, i] = 1
    top = Topology("chain", [1] + [0] * (n - 1), adj)
    return [reduced_delay_matrix(top, 0.068, 0.272, 0.2, d, d_max) for d in range(d_max + 1)]


def test_sparse_products_and_replays_agree_with_dense(monkeypatch):
    import auvform.growth as gr

    mats = _undirected_chain_modes(12, 6)  # N = 96, 2 % nonzero
    ops, work = gr._operators(mats)
    assert not isinstance(ops[0], np.ndarray)
    assert work == 2 * sum(np.count_nonzero(A) for A in mats)
    seq = [0] * 40 + [6] * 60 + [3] * 7
    sparse = gr._log_product(mats, seq)
    replay_sparse = replay_growth(mats, seq)
    monkeypatch.setattr(gr, "SPARSE_DENSITY", -1.0)  # everything dense
    assert isinstance(gr._operators(mats)[0][0], np.ndarray)
    dense = gr._log_product(mats, seq)
    assert sparse is not None and dense is not None
    assert abs(sparse[2] - dense[2]) < 1e-9 * len(seq)
    assert np.allclose(sparse[0] * np.exp(sparse[1] - dense[1]), dense[0], atol=1e-10)
    assert abs(replay_growth(mats, seq) - replay_sparse) < 1e-9


def test_greedy_cycle_on_sparse_modes_is_the_dense_one(monkeypatch):
    import auvform.growth as gr
    import auvform.switching as sw

    mats = _undirected_chain_modes(12, 6)
    g_sparse, c_sparse = sw.greedy_cycle(mats)
    monkeypatch.setattr(gr, "SPARSE_DENSITY", -1.0)
    g_dense, c_dense = sw.greedy_cycle(mats, max_work=1e13)  # dense steps cost N² each
    assert g_sparse > 1 and c_sparse == c_dense
    assert abs(g_sparse - g_dense) < 1e-9


def test_without_an_affordable_sdp_the_greedy_cycle_runs_before_the_deep_search(monkeypatch):
    """Every constant delay 0..6 is stable on a 12-follower undirected chain (lift of dimension
    96, whose SDP is out of reach); a resonant delay cycle destabilizes it. The greedy cycle
    runs before branch and bound to full depth, which therefore never starts."""
    import auvform.switching as sw

    depths: list[int] = []
    real = sw.search_products

    def spy(*args, **kwargs):
        depths.append(kwargs["max_depth"])
        return real(*args, **kwargs)

    monkeypatch.setattr(sw, "search_products", spy)
    mats = _undirected_chain_modes(12, 6)
    r = analyze_switching(mats, list(range(7)), max_depth=8)
    assert max(r.rho) < 1 and r.verdict == "unstable"
    assert r.witness is not None and r.witness.found_by == "greedy cycle"
    assert r.witness.proven_growth > 1 and r.witness.replayed_growth > 1
    assert depths == [4]  # only the quick exhaustive look (7 modes: depth 4)
    assert r.witness.proven_growth <= r.lower <= r.witness.growth + 1e-12


@pytest.mark.slow
def test_a_resonant_delay_cycle_rejects_a_64_follower_chain():
    """Delay 0..10 on a 64-follower undirected chain (lift of dimension 768): every constant
    delay is stable, a 287-sample cycle of the sparse greedy search grows; that cycle is too
    non-normal for the periodic proof, and the method says its growth was shown on the
    floating-point product (docs/theory.md §6)."""
    from auvform.switching import FLOAT_PRODUCT

    r = _certify_undirected_chain(64, 10)
    assert r.verdict == "rejected"
    assert next(c for c in r.checks if c.name == "lifted-delay").holds
    method = next(c for c in r.checks if c.name == "switching").method
    assert method == f"greedy cycle; growth shown on {FLOAT_PRODUCT}"
    assert r.witness.proven_growth > 1


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 10**6),
    st.integers(1, 4),
    st.integers(1, 6),
    st.floats(0.3, 1.05),
)
def test_a_proven_cycle_growth_is_never_more_than_the_true_growth(seed, N, k, f):
    """`prove_cycle_growth` against the spectral radius of the product computed on its own:
    whatever r it is asked about, True only when ρ(Π) ≥ r^k; and `proven_growth` proves a
    rate (at most the true one) whenever the product clearly grows."""
    from auvform.switching import prove_cycle_growth, proven_growth

    rng = np.random.default_rng(seed)
    mats = [rng.standard_normal((N, N)) for _ in range(2)]
    seq = [int(i) for i in rng.integers(0, 2, size=k)]
    Pi = product(mats, seq)
    rate = float(np.max(np.abs(np.linalg.eigvals(Pi)))) ** (1.0 / k)
    if not rate > 0.2:
        return
    r = rate * f
    got = prove_cycle_growth(mats, seq, r)
    if got:
        assert rate >= r * (1 - 1e-9)
    if rate >= 1.05:
        proven = proven_growth(mats, seq)
        assert proven is not None and 1 < proven <= rate * (1 + 1e-9)


def test_a_cycle_growth_is_proven_step_by_step_not_from_the_rounded_product(monkeypatch):
    """Planted rounding: when the long product is corrupted, the periodic proof checks the real
    modes at every step, so a growth the true product does not have is never proven."""
    import auvform.growth as gr  # where the proofs look these names up

    A = np.array([[0.9, 0.3], [0.0, 0.8]])  # ρ(A^k) = 0.9^k: never above one
    real = gr._log_product

    def corrupted(mats, seq, partials=None):
        real(mats, seq, partials)
        s = len(seq) * math.log(1.5)  # as if Π had grown ×1.5 per step
        return np.eye(2) / math.sqrt(2.0), s, s

    monkeypatch.setattr(gr, "_log_product", corrupted)
    assert not gr.prove_cycle_growth([A], [0] * 40, 1.001)
    got = gr.growth_proof([A], [0] * 40)  # only the labelled fallback can be fooled
    assert got is None or got[1] == gr.FLOAT_PRODUCT


def test_a_growth_proof_beyond_its_work_bound_is_not_attempted(monkeypatch):
    import auvform.growth as gr  # where the proofs look these names up

    A = np.array([[1.5, 0.0], [0.0, 0.2]])
    assert gr.prove_cycle_growth([A], [0, 0, 0], 1.2)
    assert gr.growth_proof([A], [0, 0, 0])[1] == "periodic"
    monkeypatch.setattr(gr, "MAX_PROOF_WORK", 1.0)
    assert not gr.prove_cycle_growth([A], [0, 0, 0], 1.2)
    assert gr.growth_proof([A], [0, 0, 0])[1] == gr.FLOAT_PRODUCT  # said, not hidden


def test_over_the_target_sdp_budget_the_structured_rounds_decide(monkeypatch):
    """Where the target SDPs are over `MAX_SDP_COST`, the structured margin rounds
    (`auvform.lmi`, within `MAX_LMI_WORK`) still give a verified function: here with the budget
    lowered so that a 5-follower chain's lift (delay 0..3) is "too large" for the target SDPs."""
    import auvform.switching as sw

    edges = [(i + 1, i) for i in range(1, 5)] + [(i, i + 1) for i in range(1, 5)]
    top = Topology.from_edges("chain", 5, [1], edges)
    mats = [reduced_delay_matrix(top, 0.068, 0.272, 0.2, d, 3) for d in range(4)]
    monkeypatch.setattr(sw, "MAX_SDP_COST", 1.0)
    r = sw.analyze_switching(mats, list(range(4)), max_depth=4)
    assert r.verdict == "stable" and 1 <= r.solves <= 2
    assert r.certificate is not None
    assert r.certificate.method == "lmi (structured interior point)"
    assert verify_quadratic_certificate(r.certificate.P, mats).gamma < 1
    monkeypatch.setattr(sw, "MAX_LMI_WORK", 1.0)
    r = sw.analyze_switching(mats, list(range(4)), max_depth=4)
    assert r.verdict == "unknown" and r.solves == 0


@pytest.mark.slow
def test_the_8_follower_chain_with_delay_0_to_3_is_certified():
    """The issue's 8-follower case: a common quadratic function on the 40-dimensional lift
    exists (γ ≈ 0.99992); the margin SDP finds it in one solve (about 30 s)."""
    r = _certify_undirected_chain(8, 3)
    assert r.verdict == "certified"
    assert r.rate is not None and r.rate < 1
