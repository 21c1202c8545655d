"""The paper's theorems against the spectra: Theorem 1 ⇔ ρ(P) < 1 ⇔ Schur–Cohn ⇔ roots of Q_λ."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from auvform.spectra import (
    closed_loop_matrix,
    paper_delay_matrix,
    quadratic_root_moduli,
    schur_cohn_stable,
    spectral_radius,
)
from auvform.theorems import failed_inequalities, theorem1, theorem2
from auvform.topology import eigenvalues

from .conftest import EX1, EX2, gains, topologies


def test_paper_examples_hold():
    for top in (EX1, EX2):
        assert bool(theorem1(eigenvalues(top), 0.25, 0.92, 0.2).holds)
    for d in range(1, 5):
        assert bool(theorem2(eigenvalues(EX2), 0.068, 0.272, 0.2, d).holds)


def test_paper_rho_values():
    assert abs(spectral_radius(closed_loop_matrix(EX1.M, 0.25, 0.92, 0.2)) - 0.941995) < 5e-7
    assert abs(spectral_radius(closed_loop_matrix(EX2.M, 0.25, 0.92, 0.2)) - 0.966198) < 5e-7


def test_failed_inequality_reported():
    # β < αT: (13) fails for every eigenvalue
    r = theorem1(eigenvalues(EX1), 1.0, 0.1, 0.2)
    assert not r.holds
    assert all(13 in f for f in failed_inequalities(r))
    # large βT: (11) fails for the large eigenvalue 5 only
    r = theorem1(eigenvalues(EX1), 0.25, 2.5, 0.2)
    fails = failed_inequalities(r)
    assert fails[0] == [] and all(11 in f for f in fails[1:])


def test_vectorized_over_gain_arrays():
    lam = eigenvalues(EX2)
    alpha = np.linspace(0.05, 1.0, 7)[:, None]
    beta = np.linspace(0.1, 2.0, 5)[None, :]
    r = theorem1(lam, alpha, beta, 0.2)
    assert r.holds.shape == (7, 5) and r.theta1.shape == (7, 5, 4)
    for i in range(7):
        for j in range(5):
            assert r.holds[i, j] == theorem1(lam, alpha[i, 0], beta[0, j], 0.2).holds


@given(topologies(n_max=6), gains)
def test_theorem1_iff_spectral_radius_iff_schur_cohn(top, g):
    alpha, beta, T = g
    lam = eigenvalues(top)
    rho = spectral_radius(closed_loop_matrix(top.M, alpha, beta, T))
    assume(abs(rho - 1.0) > 1e-6)
    stable = rho < 1.0
    assert bool(theorem1(lam, alpha, beta, T).holds) == stable
    assert bool(schur_cohn_stable(lam, alpha, beta, T).all()) == stable
    roots = float(quadratic_root_moduli(lam, alpha, beta, T).max())
    assert abs(roots - rho) < 1e-5 * max(1.0, rho)


@given(topologies(n_max=5, directed=False, reachable=True), gains)
def test_undirected_closed_form(top, g):
    # design notes §2: real λ > 0: stable ⇔ β > αT and λ_max T (2β − αT) < 4
    alpha, beta, T = g
    lam = eigenvalues(top).real
    assume(lam.min() > 1e-9)
    rho = spectral_radius(closed_loop_matrix(top.M, alpha, beta, T))
    assume(abs(rho - 1.0) > 1e-6)
    closed = beta > alpha * T and lam.max() * T * (2 * beta - alpha * T) < 4
    assert closed == (rho < 1.0)


@given(topologies(n_max=5), gains, st.integers(0, 5))
def test_theorem2_iff_rho_S(top, g, d):
    alpha, beta, T = g
    rho = spectral_radius(paper_delay_matrix(top.M, alpha, beta, T, d))
    assume(abs(rho - 1.0) > 1e-6)
    assert bool(theorem2(eigenvalues(top), alpha, beta, T, d).holds) == (rho < 1.0)


def test_theorem2_with_zero_delay_is_theorem1():
    lam = eigenvalues(EX2)
    a = theorem1(lam, 0.3, 0.8, 0.3)
    b = theorem2(lam, 0.3, 0.8, 0.3, 0)
    np.testing.assert_array_equal(a.theta1, b.theta1)
    assert a.holds == b.holds
