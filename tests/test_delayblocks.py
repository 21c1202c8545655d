"""The SCC cascade and eigenvalue families of the delay modes against the full lifted spectrum."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from auvform.delayblocks import (
    components,
    delay_pieces,
    family_polynomial,
    permutation,
)
from auvform.spectra import lifted_delay_matrix, reduced_delay_matrix
from auvform.topology import Topology

from .conftest import EX1, EX2, topologies

gain = st.tuples(st.floats(0.02, 1.5), st.floats(0.02, 2.5), st.floats(0.05, 0.8))


def moduli(z: np.ndarray) -> np.ndarray:
    return np.sort(np.abs(z))[::-1]


def assert_spectrum_matches(ref: np.ndarray, full: np.ndarray, norm: float) -> None:
    """The moduli of ``full`` above 0.1 are those of ``ref`` (accurate), to rounding.

    An eigenvalue of multiplicity m of the full matrix may sit in a Jordan block (identical
    components in a cascade, repeated eigenvalues of A): rounding ε‖Φ‖ then moves it by up to
    (ε‖Φ‖)^(1/m) (Lidskii), so the allowed error grows the same way. The full matrix's zero
    eigenvalues (nilpotent blocks) come out as a cloud of size ε^(1/k) below 0.05.
    """
    ref = ref[np.argsort(-np.abs(ref))]
    big = np.abs(ref)
    assume(not np.any((big > 0.05) & (big < 0.2)))
    keep = big >= 0.1
    got = moduli(full)
    assert np.count_nonzero(got >= 0.1) == np.count_nonzero(keep)
    mult = np.array([np.count_nonzero(np.abs(ref - z) <= 1e-5 * max(1.0, abs(z))) for z in ref])
    tol = 10.0 * (1e-15 * (1.0 + norm)) ** (1.0 / mult) + 1e-9
    assert np.all(np.abs(got[: keep.sum()] - big[keep]) <= tol[keep])


def test_paper_topology_components():
    comps = components(EX2)
    # {1, 2} (hears the leader and each other), then 3 (hears 1) and 4 (hears 3): same block
    assert [c.members for c in comps] == [(0, 1), (2,)]
    assert [c.multiplicity for c in comps] == [1, 2]
    assert [c.level for c in comps] == [0, 1]
    assert comps[0].scalar_K is None and comps[1].scalar_K == 1.0
    # the complete graph of Example 1: one component with K = 4 I, A's eigenvalues 3, −1
    (c,) = components(EX1)
    assert c.scalar_K == 4.0 and c.members == (0, 1, 2, 3)


@settings(max_examples=80, deadline=None)
@given(topologies(n_max=5), gain, st.integers(0, 4), st.integers(0, 2))
def test_permuted_modes_are_block_lower_triangular(top, g, d, extra):
    a, b, T = g
    dm = d + extra
    R = reduced_delay_matrix(top, a, b, T, d, dm)
    perm, slices = permutation(top, dm)
    assert sorted(perm.tolist()) == list(range(R.shape[0]))
    Rp = R[np.ix_(perm, perm)]
    for i, si in enumerate(slices):
        for sj in slices[i + 1 :]:
            assert not np.any(Rp[si, sj])
        # each diagonal block is the reduced mode of the component's virtual topology
    unfolded = components(top, fold=False)
    for c, s in zip(unfolded, slices):
        np.testing.assert_array_equal(Rp[s, s], reduced_delay_matrix(c.topology, a, b, T, d, dm))


@settings(max_examples=120, deadline=None)
@given(topologies(n_max=5), gain, st.integers(0, 4))
def test_pieces_give_the_full_lifted_spectrum(top, g, d):
    a, b, T = g
    full = np.linalg.eigvals(lifted_delay_matrix(top, a, b, T, d, d))
    ev = []
    comps = components(top)
    for c in comps:
        e = np.linalg.eigvals(reduced_delay_matrix(c.topology, a, b, T, d, d))
        ev += list(e) * c.multiplicity
    ev = np.array(ev)
    assert ev.size == top.n * (d + 2)
    # the non-zero spectrum of Φ_d is the union of the components' spectra. Φ_d also has
    # 2n(d+1) − n(d+2) zero eigenvalues in nilpotent Jordan blocks, which floating point returns
    # as a cloud of size ε^(1/k) (up to ~0.03 here): compare the moduli above 0.1, away from it
    Phi = lifted_delay_matrix(top, a, b, T, d, d)
    norm = float(np.abs(Phi).sum(axis=1).max())
    assert_spectrum_matches(ev, full, norm)
    # ρ from the pieces the sweep uses (families where K_c = κI) is ρ(Φ_d)
    piece_ev = np.concatenate(
        [np.linalg.eigvals(R0 + a * Ra + b * Rb) for R0, Ra, Rb in delay_pieces(top, d, T)]
    )

    # every piece eigenvalue is one of the components' (so ρ is the same), with the same
    # multiplicities up to folding (identical components and eigenvalue families count once)
    def tol(z: complex) -> float:  # multiplicity-aware, as in assert_spectrum_matches
        m = np.count_nonzero(np.abs(ev - z) <= 1e-5 * max(1.0, abs(z)))
        return 10.0 * (1e-15 * (1.0 + norm)) ** (1.0 / max(m, 1)) + 1e-9

    for z in piece_ev:
        assert np.min(np.abs(ev - z)) <= tol(z)
    top_ev = ev[np.argmax(np.abs(ev))]
    assert abs(np.abs(piece_ev).max() - abs(top_ev)) <= tol(top_ev)


@settings(max_examples=80, deadline=None)
@given(st.integers(2, 5), st.floats(0.0, 3.0), gain, st.integers(0, 4), st.data())
def test_families_split_scalar_K(n, extra, g, d, data):
    # K = κ I: a regular-in-degree graph plus leader links making every row sum equal
    a, b, T = g
    bits = data.draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))
    A = np.array(bits, dtype=float).reshape(n, n)
    np.fill_diagonal(A, 0.0)
    deg = A.sum(axis=1)
    kappa = deg.max() + round(extra)
    top = Topology("scalar-K", kappa - deg, A)
    full = np.linalg.eigvals(lifted_delay_matrix(top, a, b, T, d, d))
    roots = np.concatenate(
        [np.roots(family_polynomial(kappa, mu, a, b, T, d)) for mu in np.linalg.eigvals(A)]
    )
    assert roots.size == n * (d + 2)
    Phi = lifted_delay_matrix(top, a, b, T, d, d)
    assert_spectrum_matches(roots, full, float(np.abs(Phi).sum(axis=1).max()))
