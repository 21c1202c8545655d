"""Exact rational arithmetic against floating point, where floating point is reliable."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from auvform.exact import charpoly, exact_mode_stable, schur_stable
from auvform.spectra import reduced_delay_matrix, spectral_radius

from .conftest import EX2, gains, topologies


@given(st.lists(st.integers(-4, 4), min_size=9, max_size=9))
def test_charpoly_matches_numpy(entries):
    A = np.array(entries).reshape(3, 3)
    cp = charpoly([[Fraction(int(x)) for x in row] for row in A])
    np.testing.assert_allclose([float(c) for c in cp], np.poly(A), atol=1e-9)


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
