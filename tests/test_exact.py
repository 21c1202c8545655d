"""Exact rational arithmetic against floating point, where floating point is reliable."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from auvform.exact import (
    berkowitz_charpoly,
    charpoly,
    exact_mode_roots,
    exact_mode_stable,
    integer_charpoly,
    schur_stable,
    schur_stable_integer,
)
from auvform.spectra import reduced_delay_matrix, spectral_radius
from auvform.topology import Topology

from .conftest import EX2, gains, topologies


@given(st.lists(st.integers(-4, 4), min_size=9, max_size=9))
def test_charpoly_matches_numpy(entries):
    A = np.array(entries).reshape(3, 3)
    cp = charpoly([[Fraction(int(x)) for x in row] for row in A])
    np.testing.assert_allclose([float(c) for c in cp], np.poly(A), atol=1e-9)


@settings(max_examples=150, deadline=None)
@given(
    st.integers(0, 8).flatmap(
        lambda n: st.lists(
            st.tuples(st.integers(-50, 50), st.integers(1, 30)), min_size=n * n, max_size=n * n
        )
    )
)
def test_charpoly_equals_the_berkowitz_reference(entries):
    """flint's charpoly (the fast path) and Berkowitz in plain Fractions give the same rationals."""
    n = round(len(entries) ** 0.5)
    A = [[Fraction(*entries[i * n + j]) for j in range(n)] for i in range(n)]
    assert charpoly(A) == berkowitz_charpoly(A)
    assert all(type(c) is Fraction for c in charpoly(A))


def test_charpoly_on_the_exact_delay_lifts():
    """The matrices exact_constant_delay decides (Example 2's reduced lifts, d = 0..4, with the
    gains as exact decimals): the same polynomial both ways, and its verdict as the float ρ."""
    from auvform.structure import q

    for d in range(5):
        R = reduced_delay_matrix(EX2, q(0.068), q(0.272), q(0.2), d, d, exact=True)
        A = np.asarray(R).tolist()
        assert charpoly(A) == berkowitz_charpoly(A)
        rho = spectral_radius(reduced_delay_matrix(EX2, 0.068, 0.272, 0.2, d, d))
        assert schur_stable(charpoly(A)) == (rho < 1)


def test_charpoly_refuses_a_ragged_matrix():
    with pytest.raises(ValueError):
        charpoly([[Fraction(1), Fraction(2)], [Fraction(3)]])


@given(st.lists(st.floats(-0.99, 0.99), min_size=1, max_size=5), st.floats(1.01, 3))
def test_schur_cohn_on_known_roots(roots, outside):
    inside = np.poly(roots)
    assert schur_stable([Fraction(repr(float(c))) for c in inside]) == bool(
        np.max(np.abs(np.roots(inside))) < 1
    )
    bad = np.poly([*roots, outside])
    assert not schur_stable([Fraction(repr(float(c))) for c in bad])


@given(topologies(n_max=3), gains, st.integers(0, 2))
def test_exact_agrees_with_float_away_from_one(top, g, d):
    alpha, beta, T = g
    rho = spectral_radius(reduced_delay_matrix(top, alpha, beta, T, d, d))
    assume(abs(rho - 1) > 1e-3)
    assert exact_mode_stable(top, alpha, beta, T, d) == (rho < 1)


def test_paper_modes_exact():
    assert exact_mode_stable(EX2, 0.068, 0.272, 0.2, 4) is True
    assert exact_mode_stable(EX2, 0.1728, 1.4487, 0.5, 3) is False
    assert exact_mode_stable(EX2, 0.25, 0.92, 0.2, None) is True


# --------------------------------------------------------------------------- flint, above 24


@settings(max_examples=120, deadline=None)
@given(
    st.lists(st.tuples(st.integers(-6, 6), st.integers(1, 6)), min_size=1, max_size=49),
    st.sampled_from([Fraction(1), Fraction(99, 100), Fraction(3, 2), Fraction(7, 5)]),
)
def test_flint_schur_cohn_agrees_with_the_fraction_recursion(entries, radius):
    """The fraction-free recursion on den^N det(zI − A) decides as the Fraction recursion on
    det(zI − A), also at other radii (verify.schur_stable takes a radius)."""
    from auvform.verify import schur_stable as schur_radius

    N = int(len(entries) ** 0.5)
    A = np.array([Fraction(a, b) / N for a, b in entries[: N * N]], dtype=object).reshape(N, N)
    p = integer_charpoly(A)
    cp = berkowitz_charpoly(A.tolist())  # the reference, independent of flint
    assert [Fraction(int(c)) for c in p.coeffs()][::-1] == [c * int(p.coeffs()[-1]) for c in cp]
    assert schur_stable_integer(p) == schur_stable(cp)
    assert schur_stable_integer(p, radius) == schur_radius(cp[::-1], radius)


@pytest.mark.slow
@settings(max_examples=15, deadline=None)
@given(topologies(n_min=3, n_max=4), gains, st.integers(4, 6))
def test_flint_exact_mode_agrees_with_the_full_lift(top, g, d):
    """Above 24 dimensions (flint): the exact verdict and the certified ρ enclosure against
    the floating-point spectrum of the full lift Φ_d (2n(d + 1) states, not the reduced one;
    a defective M, a chain, smears its eigenvalues by up to ε^(1/m), hence the tolerance)."""
    from auvform.spectra import lifted_delay_matrix

    alpha, beta, T = (Fraction(repr(float(x))) for x in g)
    R = reduced_delay_matrix(top, alpha, beta, T, d, d, exact=True)
    got = exact_mode_roots(R, enclose=True)
    assert got is not None and got.rho_lo is not None and got.rho_hi is not None
    rho = spectral_radius(lifted_delay_matrix(top, *map(float, (alpha, beta, T)), d, d))
    assert got.rho_lo - 1e-3 <= rho <= got.rho_hi + 1e-3
    assert got.rho_hi - got.rho_lo <= 1e-9 * max(1.0, rho)
    if abs(rho - 1) > 1e-2:
        assert got.stable == (rho < 1)
    assert exact_mode_stable(top, *map(float, (alpha, beta, T)), d) == got.stable


@pytest.mark.parametrize("seed", range(3))
def test_flint_exact_mode_agrees_with_the_full_lift_on_fixed_cases(seed):
    rng = np.random.default_rng(seed)
    A = (rng.random((4, 4)) < 0.5).astype(float)
    np.fill_diagonal(A, 0)
    top = Topology("t", np.array([1.0, 0, 1, 0]), A)
    g = (*tuple(float(x) for x in rng.choice([0.1, 0.25, 0.5, 1.5], 2)), 0.2)
    test_flint_exact_mode_agrees_with_the_full_lift.hypothesis.inner_test(top, g, 5)


def test_the_35_state_constant_delay_fleet_is_rejected_with_proven_growth():
    """Issue 25: five followers, constant delay 2..5, ρ(Φ_5) = 1.0000000342; floating point
    cannot prove it (this fleet was 'numerically marginal'); exact arithmetic rejects it."""
    from auvform.certification import CertifyOptions, certify
    from auvform.config import loads

    text = DELAY35 + "gains: {alpha: 0.25, beta: 2.0494718, T: 0.2}\n"
    r = certify(loads(text, "d35.yaml"), CertifyOptions(simulate=False))
    assert r.verdict == "rejected" and r.method == "exact"
    w = r.witness
    assert w.sequence == (5,) and w.proof == "exact"
    assert w.proven_growth is not None and 1.00000003417 < w.proven_growth < 1.00000003418
    assert "1.000000034170" in r.message
    # β 8·10⁻⁷ lower: exactly stable at every delay, certified; ρ printed as far as it differs
    ok = certify(
        loads(DELAY35 + "gains: {alpha: 0.25, beta: 2.049471, T: 0.2}\n", "d.yaml"),
        CertifyOptions(simulate=False),
    )
    assert ok.verdict == "certified" and ok.method in ("exact", "per-mode")
    assert ok.rate is not None and 1 - 1e-6 < ok.rate < 1 and "ρ = 0.99999989" in ok.message


DELAY35 = (
    "version: 1\nname: d35\nfollowers: 5\ntopologies:\n  - leader: [5]\n    edges: [[1, 2], "
    "[1, 3], [1, 5], [2, 3], [3, 1], [3, 2], [3, 4], [4, 2], [5, 3], [5, 4]]\n"
    "delay: {min: 2, max: 5, varying: false}\n"
)


def test_rho_above_one_is_never_called_marginal(monkeypatch):
    """Where neither exact arithmetic (made unavailable here) nor a Lyapunov function of the
    second kind proves ρ > 1 + tol, the verdict says it is not proven either way."""
    import auvform.certification.deciders as deciders
    import auvform.exact as exact
    import auvform.structure as structure
    from auvform.certification import CertifyOptions, certify
    from auvform.config import loads

    monkeypatch.setattr(exact, "FLINT_MAX_DIMENSION", 24)
    monkeypatch.setattr(structure, "FLINT_MAX_DIMENSION", 24)
    monkeypatch.setattr(deciders, "prove_cycle_growth", lambda *a, **k: False)
    text = DELAY35 + "gains: {alpha: 0.25, beta: 2.0494718, T: 0.2}\n"
    r = certify(loads(text, "d35.yaml"), CertifyOptions(simulate=False))
    assert r.verdict == "inconclusive"
    assert "marginal" not in r.message and "not proven either way" in r.message
