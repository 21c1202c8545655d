"""Exact structure (SCC blocks) against the full computation on random small fleets."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvform.exact import charpoly, schur_stable
from auvform.spectra import closed_loop_matrix, reduced_delay_matrix, spectral_radius
from auvform.structure import (
    component_topology,
    components,
    exact_constant_delay,
    exact_no_delay,
    scalar_delay_charpoly,
)
from auvform.topology import Topology, eigenvalues


@st.composite
def fleets(draw, max_n: int = 5):
    n = draw(st.integers(1, max_n))
    A = np.array(
        draw(st.lists(st.lists(st.booleans(), min_size=n, max_size=n), min_size=n, max_size=n)),
        dtype=float,
    )
    np.fill_diagonal(A, 0.0)
    b = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)), dtype=float)
    gains = tuple(
        draw(st.decimals(lo, hi, places=3).map(float))
        for lo, hi in (("0.01", "1"), ("0.01", "2"), ("0.05", "1"))
    )
    return Topology("t", b, A), gains


def test_components_make_M_block_lower_triangular():
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 9))
        A = (rng.random((n, n)) < 0.3).astype(float)
        np.fill_diagonal(A, 0)
        top = Topology("t", (rng.random(n) < 0.5).astype(float), A)
        order = [i - 1 for c in components(top) for i in c.followers]
        assert sorted(order) == list(range(n))
        comp_of = {i - 1: k for k, c in enumerate(components(top)) for i in c.followers}
        for i, j in zip(*np.nonzero(A)):  # i receives from j: j's block is at or before i's
            assert comp_of[int(j)] <= comp_of[int(i)]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fleets())
def test_exact_no_delay_agrees_with_the_spectrum(fleet):
    top, (a, b, T) = fleet
    dec = exact_no_delay(top, a, b, T)
    rho = spectral_radius(closed_loop_matrix(top.M, a, b, T))
    assert dec is not None
    if abs(rho - 1.0) > 1e-6 and min(np.linalg.svd(top.M, compute_uv=False), default=1) > 1e-3:
        assert dec.stable == (rho < 1.0)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fleets(max_n=4), st.integers(0, 3))
def test_exact_constant_delay_agrees_with_the_lifted_spectrum(fleet, d):
    top, (a, b, T) = fleet
    dec = exact_constant_delay(top, a, b, T, d)
    rho = spectral_radius(reduced_delay_matrix(top, a, b, T, d, d))
    if dec is not None and abs(rho - 1.0) > 1e-6:
        assert dec.stable == (rho < 1.0)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 5), st.integers(0, 6))
def test_scalar_delay_polynomial_is_the_charpoly_of_the_lift(k, d):
    one = Topology("s", np.array([float(k)]), np.zeros((1, 1)))
    R = reduced_delay_matrix(
        one, Fraction("0.068"), Fraction("0.272"), Fraction("0.2"), d, d, exact=True
    )
    assert charpoly(np.asarray(R).tolist()) == scalar_delay_charpoly(k, 0.068, 0.272, 0.2, d)


def test_component_blocks_carry_the_whole_degree():
    # 3 receives from 1 (another component) and from 4 (its own): K_33 = 2 stays whole
    top = Topology.from_edges("t", 4, leader=[1], edges=[(2, 1), (3, 1), (3, 4), (4, 3)])
    comps = components(top)
    block = next(c for c in comps if c.size == 2)
    sub = component_topology(top, block)
    np.testing.assert_array_equal(sub.M, top.M[np.ix_([2, 3], [2, 3])])


def test_eigenvalues_exact_on_chains_and_equal_to_numpy_elsewhere():
    chain = Topology.from_edges("c", 12, leader=[1], edges=[(i + 1, i) for i in range(1, 12)])
    assert np.all(eigenvalues(chain) == 1.0)  # exactly, block by block
    from auvform.certification.deciders import Gains3, accurate_rho

    # ρ(P) from the blocks is the true 0.995, where eigvals of P smears the Jordan block
    assert abs(accurate_rho(chain, Gains3(0.990025, 1.0, 1.0)) - 0.995) < 1e-12
    assert spectral_radius(closed_loop_matrix(chain.M, 0.990025, 1.0, 1.0)) > 1.0
    rng = np.random.default_rng(0)
    for _ in range(100):
        n = int(rng.integers(2, 7))
        A = (rng.random((n, n)) < 0.5).astype(float)
        np.fill_diagonal(A, 0)
        top = Topology("t", (rng.random(n) < 0.5).astype(float), A)
        ours = eigenvalues(top)
        ref = np.linalg.eigvals(top.M)
        for z in ref:  # every eigenvalue numpy finds is near one of ours
            assert (
                np.min(np.abs(ours - z)) < 1e-5 * max(1, abs(z)) or np.min(np.abs(ours - z)) < 1e-3
            )


def test_defective_chain_gains_exact_polynomial():
    # (s² − s + 0.990025)ⁿ: ρ = 0.995 exactly, decided for every length
    for n in (2, 5, 40):
        chain = Topology.from_edges("c", n, leader=[1], edges=[(i + 1, i) for i in range(1, n)])
        assert exact_no_delay(chain, 0.990025, 1, 1).stable
        # just past the boundary: 0.990025 → 1.0001 puts the double root outside
        dec = exact_no_delay(chain, 1.0001, 1, 1)
        assert not dec.stable and dec.unstable_component is not None
    assert schur_stable([Fraction(1), Fraction(-1), Fraction("0.990025")])


def test_component_families_agree_with_the_whole_lift(monkeypatch):
    """Time-varying delay decided per strongly connected component vs the whole fleet."""
    from auvform.certification import CertifyOptions, certify
    from auvform.certification.deciders import DECIDERS, component_families
    from auvform.config import loads

    whole = tuple(d for d in DECIDERS if d is not component_families)
    from auvform.certification import deciders as dec

    monkeypatch.setattr(dec, "COMPONENT_LIFT", 0)  # always by components, for the comparison
    rng = np.random.default_rng(2)
    compared = 0
    verdicts: set[str] = set()
    methods: set[str | None] = set()
    for _ in range(12):
        n = int(rng.integers(2, 4))
        edges = [(i, j) for i in range(1, n + 1) for j in range(1, i) if rng.random() < 0.6]
        a, b, T = (
            round(float(x), 3)
            for x in (rng.uniform(0.05, 0.6), rng.uniform(0.2, 1.6), rng.uniform(0.1, 0.6))
        )
        text = (
            f"version: 1\nfollowers: {n}\ntopologies:\n  - {{leader: [1], edges: {[list(e) for e in edges]}}}\n"
            f"gains: {{alpha: {a}, beta: {b}, T: {T}}}\ndelay: {{min: 0, max: 2, varying: true}}\n"
        )
        fleet = loads(text, "f.yaml")
        fast = certify(fleet, CertifyOptions(simulate=False))
        methods.add(fast.method)
        ctx = dec.Context(fleet, dec.Gains3(a, b, T), CertifyOptions(simulate=False))
        full = dec.decide(ctx, whole).decision
        if "inconclusive" in (fast.verdict, full.verdict):
            continue
        compared += 1
        verdicts.add(fast.verdict)
        assert fast.verdict == full.verdict, text
    assert compared >= 5 and verdicts == {"certified", "rejected"} and "components" in methods
