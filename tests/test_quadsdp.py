"""The direct Clarabel SDP: its svec algebra, and certificates that verify (or honestly fail)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auvform.quadsdp import quadratic_certificate, smat, svec, svec_map
from auvform.switching import verify_quadratic_certificate


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6), st.integers(0, 2**31))
def test_svec_algebra(N, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((N, N))
    X = rng.standard_normal((N, N))
    X = X + X.T
    Y = rng.standard_normal((N, N))
    Y = Y + Y.T
    np.testing.assert_allclose(smat(svec(X), N), X)
    assert np.isclose(svec(X) @ svec(Y), np.trace(X @ Y))  # the cone's inner product
    np.testing.assert_allclose(svec_map(A) @ svec(X), svec(A.T @ X @ A), atol=1e-12)


def test_certificate_verifies_for_a_stable_pair_and_not_for_an_unstable_one():
    A1 = np.array([[0.6, 0.5], [0.0, 0.6]])
    A2 = A1.T
    cert = quadratic_certificate([A1, A2], [0.99])
    assert cert is not None and cert.gamma < 1
    again = verify_quadratic_certificate(cert.P, [A1, A2])
    assert again is not None and again.gamma == cert.gamma
    # (1.2·A1)(1.2·A2) has ρ > 1: no common quadratic function below 1 can exist
    B1, B2 = 1.2 * np.array([[0.9, 1.0], [0.0, 0.9]]), 1.2 * np.array([[0.9, 0.0], [1.0, 0.9]])
    assert np.abs(np.linalg.eigvals(B1 @ B2)).max() > 1
    bad = quadratic_certificate([B1, B2], [0.999])
    assert bad is None or bad.gamma >= 1


def test_work_counter_counts_and_caps_solves():
    from auvform.quadsdp import SdpWork

    A1 = np.array([[0.6, 0.5], [0.0, 0.6]])
    work = SdpWork()
    # an unreachable first target (below ρ), then a feasible one: two solves
    cert = quadratic_certificate([A1, A1.T], [0.5, 0.99], work=work)
    assert work.solves == 2 and cert is not None and cert.gamma < 1
    capped = SdpWork()
    first_only = quadratic_certificate([A1, A1.T], [0.5, 0.99], work=capped, max_solves=1)
    assert first_only is None or first_only.gamma >= 1  # γ < ρ(A1) = 0.6 cannot verify
    assert capped.solves == 1


def _chain_modes(n: int, d_max: int) -> list[np.ndarray]:
    from auvform.spectra import reduced_delay_matrix
    from auvform.topology import Topology

    edges = [(i + 1, i) for i in range(1, n)] + [(i, i + 1) for i in range(1, n)]
    top = Topology.from_edges("chain", n, [1], edges)
    return [reduced_delay_matrix(top, 0.068, 0.272, 0.2, d, d_max) for d in range(d_max + 1)]


def test_the_margin_sdp_verifies_on_a_near_marginal_lift_and_refuses_an_unstable_pair():
    """5-follower undirected chain, delay 0..3: every mode within 2·10⁻³ of one. The margin
    SDP's function verifies below one, at least as far from one as the slowest mode (a
    verified γ can never be below a mode's ρ); on an unstable pair nothing verifies."""
    from auvform.quadsdp import SdpWork, margin_certificate

    mats = _chain_modes(5, 3)
    lower = max(float(np.max(np.abs(np.linalg.eigvals(A)))) for A in mats)
    assert 1 - lower < 2e-3
    work = SdpWork()
    cert = margin_certificate(mats, work=work)
    assert work.solves == 1
    assert cert is not None and lower <= cert.gamma < 1
    again = verify_quadratic_certificate(cert.P, mats)
    assert again is not None and again.gamma < 1
    B1, B2 = 1.2 * np.array([[0.9, 1.0], [0.0, 0.9]]), 1.2 * np.array([[0.9, 0.0], [1.0, 0.9]])
    bad = margin_certificate([B1, B2])
    assert bad is None or bad.gamma >= 1


def test_re_centring_starts_from_the_given_function():
    from auvform.quadsdp import margin_certificate

    mats = _chain_modes(4, 2)
    first = margin_certificate(mats)
    assert first is not None and first.gamma < 1
    again = margin_certificate(mats, start=first.P)
    assert again is not None and again.gamma < 1
    assert again.gamma <= first.gamma + 1e-4  # in the box around a verified function
