"""Chunks on a Dask cluster equal local chunks; disturbances (current, packet loss)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvform.config import load
from auvform.plants.guidance import (
    Disturbances,
    batched_consensus,
    batched_consensus_held,
    disturbances_from,
    simulate_guided,
)
from auvform.simulate import spec_from_fleet

EX1 = "configs/paper-example-1.yaml"


@pytest.mark.slow
def test_dask_chunks_equal_local_chunks_and_the_whole_batch():
    distributed = pytest.importorskip("distributed")
    fleet = load(EX1)
    spec = spec_from_fleet(fleet, runs=4, duration=6.0)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:  # fmt: skip
        remote = simulate_guided(
            fleet, spec, "fossen", scheduler=cluster.scheduler_address, chunk=2
        )
    local = simulate_guided(fleet, spec, "fossen", chunk=2)
    whole = simulate_guided(fleet, spec, "fossen")
    np.testing.assert_array_equal(remote.error, local.error)
    np.testing.assert_array_equal(remote.followers, local.followers)
    np.testing.assert_allclose(local.error, whole.error, atol=1e-9)
    assert remote.meta["chunks"] == 2 and remote.meta["tracking"] == local.meta["tracking"]


@pytest.mark.slow
def test_unreachable_scheduler_is_one_line():
    pytest.importorskip("distributed")
    fleet = load(EX1)
    with pytest.raises(ValueError, match="no scheduler answers"):
        simulate_guided(
            fleet, spec_from_fleet(fleet, duration=1.0), scheduler="tcp://127.0.0.1:9", chunk=1
        )


@given(st.integers(0, 2**31))
@settings(max_examples=25, deadline=None)
def test_held_copies_without_drops_equal_the_plain_controller(seed):
    rng = np.random.default_rng(seed)
    R, n, c = 2, 4, 3
    links = (rng.uniform(size=(R, n)) < 0.6).astype(float)
    adj = (rng.uniform(size=(R, n, n)) < 0.5).astype(float)
    adj[:, range(n), range(n)] = 0.0
    x, v, xd, vd = (rng.normal(size=(R, n, c)) for _ in range(4))
    x0d, v0d = rng.normal(size=(R, c)), rng.normal(size=(R, c))
    d = rng.integers(0, 4, size=R)
    hx = np.broadcast_to(np.concatenate([x0d[:, None], xd], axis=1)[:, None], (R, n, n + 1, c))
    hv = np.broadcast_to(np.concatenate([v0d[:, None], vd], axis=1)[:, None], (R, n, n + 1, c))
    got = batched_consensus_held(links, adj, 0.3, 0.9, 0.2, x, v, hx, hv, vd, d)
    want = batched_consensus(links, adj, 0.3, 0.9, 0.2, x, v, xd, vd, x0d, v0d, d)
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_disturbance_keys_read_defensively():
    assert disturbances_from({}) == Disturbances()
    d = disturbances_from({"current": [0.1, -0.2], "packet_loss": 0.3, "current_walk": 0.01})
    assert d.current == (0.1, -0.2, 0.0) and d.packet_loss == 0.3 and d.active
    for bad, key in (
        ({"current": "east"}, "simulation.current"),
        ({"current": [1, True]}, "simulation.current"),
        ({"packet_loss": 1.0}, "simulation.packet_loss"),
        ({"current_walk": -1}, "simulation.current_walk"),
    ):
        with pytest.raises(ValueError, match=key):
            disturbances_from(bad)


def test_current_drifts_the_vehicles_and_packet_loss_changes_the_run():
    fleet = load(EX1)
    spec = spec_from_fleet(fleet, duration=4.0)
    calm = simulate_guided(fleet, spec, "fossen")
    drift = simulate_guided(
        fleet, spec, "fossen", disturbances=Disturbances(current=(0.0, 0.3, 0.0))
    )
    # in the first second the followers barely move through the water: the current carries them
    dy = drift.followers[5, :, 1] - calm.followers[5, :, 1]
    np.testing.assert_allclose(dy, 0.3 * 1.0, rtol=0.1)
    lossy = simulate_guided(fleet, spec, "fossen", disturbances=Disturbances(packet_loss=0.5))
    assert not np.allclose(lossy.followers, calm.followers)
    again = simulate_guided(fleet, spec, "fossen", disturbances=Disturbances(packet_loss=0.5))
    np.testing.assert_array_equal(lossy.followers, again.followers)  # seeded


def _tracking_totals(X, V, u, T, lo, hi):
    """The inner-loop shortfall totals of runs lo..hi−1, as `guided_chunk` keeps them."""
    from auvform.plants.guidance import _ChunkTally

    K = X.shape[0] - 1
    tally = _ChunkTally(np.zeros((K, 1, 9)), np.zeros((K, 3)))
    for k in range(K):
        tally.shortfall(X[:, lo:hi], V[:, lo:hi], k, T, u[k, lo:hi])
    return {"eps": (tally.ex_max, tally.ex_ss, tally.ev_max, tally.ev_ss, tally.n_eps)}


@given(st.integers(0, 2**31), st.integers(1, 5))
@settings(max_examples=20, deadline=None)
def test_tracking_rms_does_not_depend_on_the_chunks(seed, size):
    """The shortfall's sums of squares are kept per run and summed once in run order, so the
    RMS a cluster's chunks report is the one batch's, bit for bit (a running float per chunk,
    summed chunk by chunk, differs in the last bits: `simulate --scheduler` printed another
    position_rms than the local run)."""
    from auvform.plants.guidance import _run_total

    rng = np.random.default_rng(seed)
    K, R, n, T = 120, 11, 4, 0.5
    X = rng.normal(size=(K + 1, R, n, 3)) * rng.uniform(1e-3, 1e3, size=(1, R, 1, 1))
    V = rng.normal(size=(K + 1, R, n, 3))
    u = rng.normal(size=(K, R, n, 3))
    whole = [_tracking_totals(X, V, u, T, 0, R)]
    parts = [_tracking_totals(X, V, u, T, a, min(R, a + size)) for a in range(0, R, size)]
    for j in (1, 3):
        assert _run_total(parts, j) == _run_total(whole, j)
    assert _run_total([{"eps": (0.0, 0.0, 0.0, 0.0, 0)}], 1) == 0.0  # a chunk with no sample
