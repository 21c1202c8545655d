"""Block-triangular assembly of quadratic certificates, against the full computation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvform.blockcert import block_certificate, triangular_blocks
from auvform.switching import product, verify_quadratic_certificate


def _family(seed: int, sizes: list[int], modes: int, coupling: float) -> list[np.ndarray]:
    """Random block lower-triangular modes (stable blocks), then a random common permutation."""
    rng = np.random.default_rng(seed)
    N = sum(sizes)
    offs = np.cumsum([0, *sizes])
    perm = rng.permutation(N)
    out = []
    for _ in range(modes):
        A = np.zeros((N, N))
        for b, s in enumerate(sizes):
            blk = rng.standard_normal((s, s))
            blk *= 0.8 / max(1e-9, float(np.max(np.abs(np.linalg.eigvals(blk)))))
            A[offs[b] : offs[b + 1], offs[b] : offs[b + 1]] = blk
            if b:
                A[offs[b] : offs[b + 1], : offs[b]] = coupling * rng.standard_normal((s, offs[b]))
        out.append(A[np.ix_(perm, perm)])
    return out


@settings(max_examples=40, deadline=None)
@given(
    st.integers(0, 10**6),
    st.lists(st.integers(1, 4), min_size=1, max_size=4),
    st.integers(1, 3),
)
def test_blocks_make_every_mode_block_lower_triangular(seed, sizes, modes):
    mats = _family(seed, sizes, modes, coupling=0.5)
    split = triangular_blocks(mats)
    if split is None:  # one component: nothing to split
        return
    blocks, levels = split
    order = np.concatenate(blocks)
    assert sorted(order.tolist()) == list(range(mats[0].shape[0]))
    ends = np.cumsum([len(b) for b in blocks])
    for A in mats:
        B = A[np.ix_(order, order)]
        start = 0
        for e in ends:
            assert not np.any(B[start:e, e:]), "an entry above the block diagonal"
            start = e
        # the spectrum is the union of the diagonal blocks' spectra
        diag = np.concatenate([np.linalg.eigvals(A[np.ix_(b, b)]) for b in blocks])
        full = np.linalg.eigvals(A)
        assert np.allclose(np.sort_complex(np.round(diag, 8)), np.sort_complex(np.round(full, 8)))
    # a component's level exceeds the level of every component it depends on
    for i, bi in enumerate(blocks):
        for j, bj in enumerate(blocks):
            if i != j and any(np.any(A[np.ix_(bi, bj)]) for A in mats):
                assert levels[i] > levels[j]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**6), st.lists(st.integers(1, 3), min_size=2, max_size=4))
def test_an_assembled_certificate_bounds_every_product(seed, sizes):
    mats = _family(seed, sizes, 2, coupling=2.0)
    cert = block_certificate(mats)
    if cert is None:
        return
    assert cert.scale is not None
    again = verify_quadratic_certificate(cert.P, mats, scale=cert.scale)
    assert again is not None and again.gamma == cert.gamma
    rng = np.random.default_rng(seed)
    for _ in range(20):
        seq = rng.integers(0, len(mats), size=12)
        rho = float(np.max(np.abs(np.linalg.eigvals(product(mats, list(seq))))))
        assert rho <= cert.gamma**12 * (1 + 1e-9)
    # the P-norm bound, computed densely without the scaling
    L = np.linalg.cholesky(cert.P / np.max(cert.P))
    for A in mats:
        G = L.T @ A @ np.linalg.inv(L.T)
        assert np.linalg.norm(G, 2) <= cert.gamma * (1 + 1e-6)


def test_upstream_blocks_must_weigh_more():
    """The weighting W^(L − level) is what makes the couplings small: reversed, it fails."""
    A = np.array([[0.9, 0.0], [50.0, 0.9]])  # state 2 hears state 1 strongly
    cert = block_certificate([A, A.copy() * np.array([[1.0, 0.0], [0.5, 1.0]])])
    assert cert is not None and cert.gamma < 1
    d = cert.scale
    assert d is not None and d[0] > d[1]
    reversed_P = np.diag([d[1] ** 2, d[0] ** 2])
    bad = verify_quadratic_certificate(reversed_P, [A])
    assert bad is not None and bad.gamma > 1


def test_scaled_verification_is_the_unscaled_one_and_refuses_other_scales():
    rng = np.random.default_rng(1)
    A = np.tril(rng.standard_normal((4, 4))) * 0.3
    Ph = np.eye(4) + 0.1 * np.ones((4, 4))
    d = 2.0 ** np.array([6, 3, 0, -2])
    P = np.outer(d, d) * Ph
    scaled = verify_quadratic_certificate(P, [A], scale=d)
    plain = verify_quadratic_certificate(Ph, [d[:, None] * A / d[None, :]])
    assert scaled is not None and plain is not None
    assert scaled.gammas == plain.gammas and scaled.gamma == plain.gamma
    assert verify_quadratic_certificate(P, [A], scale=d * 1.1) is None  # not powers of two
    assert verify_quadratic_certificate(P, [A], scale=2.0 ** np.array([500, 0, 0, 0])) is None


@pytest.mark.parametrize("name", ["sw30"])
def test_switched_topologies_with_delay_are_certified_from_their_blocks(tmp_path, name):
    from auvform.certification import certify
    from auvform.config import loads

    n = 30
    tree = [[i, i // 2] for i in range(2, n + 1)]
    chain = [[i + 1, i] for i in range(1, n)]
    fleet = loads(
        f"version: 1\nname: {name}\nfollowers: {n}\ntopologies:\n"
        f"  - {{name: tree, leader: [1], edges: {tree}}}\n"
        f"  - {{name: chain, leader: [1], edges: {chain}}}\n"
        "gains: {alpha: 0.068, beta: 0.272, T: 0.2}\ndelay: {min: 0, max: 4, varying: true}\n"
    )
    from auvform.certification import CertifyOptions

    r = certify(fleet, CertifyOptions(simulate=False))
    assert r.verdict == "certified"
    assert "block-triangular" in " ".join(c.method or "" for c in r.checks)
