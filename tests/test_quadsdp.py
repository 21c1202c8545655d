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
