from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvform.krasovskii import (
    METHOD,
    KrasovskiiFunctional,
    decrease_bound,
    functional_matrix,
    functional_value,
    krasovskii_certificate,
    loop_maps,
)
from auvform.spectra import lifted_delay_matrix, reduced_delay_matrix
from auvform.topology import Topology
from tests.conftest import topologies


def _psd(rng: np.random.Generator, nx: int, rank: int | None = None) -> np.ndarray:
    X = rng.standard_normal((nx, rank or nx))
    return X @ X.T


def _functional(rng, nx, d1, d2, rho):
    P, Q1, Q2, R1, R2 = (_psd(rng, nx) for _ in range(5))
    return KrasovskiiFunctional(P, Q1, Q2, R1, R2, rho=rho, d_min=d1, d_max=d2)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 10**6),
    st.integers(1, 3),
    st.integers(0, 3),
    st.integers(1, 4),
    st.floats(0.5, 1.0),
)
def test_the_lift_matrix_is_the_functional_term_by_term(seed, nx, d1, extra, rho):
    rng = np.random.default_rng(seed)
    f = _functional(rng, nx, d1, d1 + extra, rho)
    Pl = functional_matrix(f)
    assert Pl.shape == (nx * (d1 + extra + 1),) * 2
    for _ in range(3):
        z = rng.standard_normal(Pl.shape[0])
        v = functional_value(f, z)
        assert z @ Pl @ z == pytest.approx(v, rel=1e-9, abs=1e-9)


def _window_xi(z: np.ndarray, nx: int, d: int, d1: int, d2: int) -> np.ndarray:
    x = [z[nx * j : nx * (j + 1)] for j in range(d2 + 1)]
    parts = [x[0], x[d]] + ([x[d1]] if d1 > 0 else []) + [x[d2]]
    return np.concatenate(parts)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 10**6),
    topologies(n_min=1, n_max=3),
    st.tuples(st.floats(0.01, 1.0), st.floats(0.01, 2.0), st.floats(0.05, 0.5)),
    st.integers(0, 3),
    st.integers(1, 4),
    st.floats(0.6, 1.0),
)
def test_the_decrease_bound_holds_on_every_window_and_delay(seed, top, g, d1, extra, rho):
    """The derivation itself, against V evaluated term by term on random lifted states: for
    any admissible matrices (not only solver output), every delay d ∈ [d₁, d₂] and every
    window z, V(Φ_d z) − ρ V(z) ≤ ξᵀ(Ω_rest + GᵀPG + HᵀWH)ξ."""
    rng = np.random.default_rng(seed)
    alpha, beta, T = g
    d2 = d1 + extra
    nx = 2 * top.n
    f = _functional(rng, nx, d1, d2, rho)
    R2h = np.linalg.cholesky(f.R2 + 1e-9 * np.eye(nx))
    C = rng.standard_normal((nx, nx))
    C /= max(1.0, float(np.linalg.norm(C, 2)))
    S = R2h @ C @ R2h.T  # ‖C‖ ≤ 1 makes [[R₂, S], [Sᵀ, R₂]] ⪰ 0
    m = {"P": f.P, "Q1": f.Q1, "Q2": f.Q2, "R1": f.R1, "R2": f.R2, "S": S}
    rest, W = decrease_bound(m, d1, d2, rho, np.block)
    Pl = functional_matrix(f)
    for d in range(d1, d2 + 1):
        Phi = lifted_delay_matrix(top, alpha, beta, T, d, d2)
        G, H = loop_maps(top, alpha, beta, T, d, d1)
        Om = rest + G.T @ f.P @ G + H.T @ W @ H
        for _ in range(4):
            z = rng.standard_normal(Pl.shape[0])
            lhs = (Phi @ z) @ Pl @ (Phi @ z) - rho * (z @ Pl @ z)
            xi = _window_xi(z, nx, d, d1, d2)
            assert np.allclose(G @ xi, (Phi @ z)[:nx])
            rhs = xi @ Om @ xi
            assert lhs <= rhs + 1e-8 * (1 + abs(lhs) + abs(rhs))


def _two_followers() -> Topology:
    return Topology.from_edges("pair", 2, [1, 2], [(1, 2), (2, 1)])


def test_a_long_interval_delay_is_certified_on_the_lift():
    """Delay 0..20 on two followers: a lift of 44 dimensions with 21 modes, whose own SDP is
    out of reach; the functional's LMIs are 20 wide. The certificate is re-verified here on
    the reduced lift, independently of the module."""
    from auvform.switching import verify_quadratic_certificate

    top = _two_followers()
    cert, solves = krasovskii_certificate([top], 0.01, 0.2, 0.2, 0, 20, [1 - 1e-6])
    assert cert is not None and solves == 1
    assert cert.gamma < 1 and cert.method == METHOD
    modes = [reduced_delay_matrix(top, 0.01, 0.2, 0.2, d, 20) for d in range(21)]
    again = verify_quadratic_certificate(cert.P, modes)
    assert again is not None and again.gamma < 1
    assert max(np.max(np.abs(np.linalg.eigvals(A))) for A in modes) <= cert.gamma


def test_an_unstable_delay_interval_gets_no_certificate():
    top = _two_followers()
    rho = [
        np.max(np.abs(np.linalg.eigvals(reduced_delay_matrix(top, 0.5, 1.5, 0.2, d, 12))))
        for d in range(13)
    ]
    assert max(rho) > 1  # a constant delay already diverges
    cert, _ = krasovskii_certificate([top], 0.5, 1.5, 0.2, 0, 12, [1 - 1e-6, 0.999])
    assert cert is None


FLEET = """\
version: 1
name: pair-long-delay
followers: 2
topologies:
  - leader: [1, 2]
    edges: [[1, 2], [2, 1]]
gains: {{alpha: 0.01, beta: 0.2, T: 0.2}}
delay: {{min: 0, max: {d_max}, varying: true}}
"""


def test_the_chain_uses_it_only_where_the_lift_is_out_of_reach(write):
    from auvform.certification import CertifyOptions, certify
    from auvform.config import load

    opt = CertifyOptions(simulate=False)
    long = certify(load(write(FLEET.format(d_max=20), "long.yaml")), opt)
    assert long.verdict == "certified"
    assert [c.method for c in long.checks if c.name == "switching"] == [METHOD]
    assert long.certificates and long.certificates[0].kind == "quadratic"
    short = certify(load(write(FLEET.format(d_max=3), "short.yaml")), opt)
    assert short.verdict == "certified"
    assert METHOD not in {c.method for c in short.checks}


def test_its_certificate_file_is_re_verified_exactly(write, tmp_path):
    from typer.testing import CliRunner

    from auvform.cli import app

    fleet = write(FLEET.format(d_max=20))
    cert = tmp_path / "pair.cert.json"
    runner = CliRunner()
    r = runner.invoke(
        app, ["certify", str(fleet), "--no-simulate", "-q", "--save-certificate", str(cert)]
    )
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["verify", str(cert), str(fleet)])
    assert r.exit_code == 0, r.output
    assert "(exact)" in r.output
