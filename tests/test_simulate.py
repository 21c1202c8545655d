"""The simulator against the core: lifted matrices, certified rates, witnesses, formations."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.certification import CertifyOptions, certify
from auvform.cli import app
from auvform.config import load, loads
from auvform.report.evidence import witness_to_dict
from auvform.simulate import simulate, simulate_core, spec_from_fleet
from auvform.spectra import closed_loop_matrix, lifted_delay_matrix
from auvform.switching import lyapunov_certificate

from .conftest import CONFIGS, EX1, EX2, ROOT, gains, topologies

EX = ROOT / "examples"


def line_leader(K, T, v=0.7):
    t = np.arange(K + 1) * T
    return (v * t)[:, None], np.full((K + 1, 1), v)


@settings(max_examples=25, deadline=None)
@given(topologies(n_min=2, n_max=4), gains, st.integers(0, 3), st.integers(0, 2**31))
def test_simulator_matches_lifted_matrices(top, g, dmax, seed):
    """After the first d_max steps (genuine history), the simulated errors follow Φ_d(k)."""
    alpha, beta, T = g
    rng = np.random.default_rng(seed)
    K = 15
    n = top.n
    delays = rng.integers(0, dmax + 1, size=(1, K))
    lx, lv = line_leader(K, T)
    offs = rng.normal(size=(n, 1))
    x0 = rng.normal(size=(1, n, 1)) * 3
    v0 = rng.normal(size=(1, n, 1))
    out = simulate_core(
        top.leader_links[None],
        top.adjacency[None],
        alpha,
        beta,
        T,
        lx,
        lv,
        offs,
        x0,
        v0,
        delays,
        None,
        threshold=1e300,
    )
    E = out["traj_x"][:, :, 0] - offs[:, 0] - lx
    F = out["traj_v"][:, :, 0] - lv
    mats = {d: lifted_delay_matrix(top, alpha, beta, T, d, dmax) for d in range(dmax + 1)}
    z = np.concatenate([np.concatenate([E[dmax - j], F[dmax - j]]) for j in range(dmax + 1)])
    for k in range(dmax, K):
        z = mats[int(delays[0, k])] @ z
        scale = 1 + np.abs(z).max()
        np.testing.assert_allclose(z[:n], E[k + 1], atol=1e-8 * scale)
        np.testing.assert_allclose(z[n : 2 * n], F[k + 1], atol=1e-8 * scale)


def test_simulator_switching_matches_P():
    g = (0.25, 0.92, 0.2)
    K = 60
    rng = np.random.default_rng(1)
    topo = rng.integers(0, 2, size=(1, K))
    lx, lv = line_leader(K, g[2])
    x0 = rng.normal(size=(1, 4, 1))
    v0 = rng.normal(size=(1, 4, 1))
    tops = (EX1, EX2)
    out = simulate_core(
        np.array([t.leader_links for t in tops]),
        np.array([t.adjacency for t in tops]),
        *g,
        lx,
        lv,
        np.zeros((4, 1)),
        x0,
        v0,
        None,
        topo,
    )
    E = out["traj_x"][:, :, 0] - lx
    F = out["traj_v"][:, :, 0] - lv
    P = [closed_loop_matrix(t.M, *g) for t in tops]
    z = np.concatenate([E[0], F[0]])
    for k in range(K):
        z = P[topo[0, k]] @ z
        np.testing.assert_allclose(z[:4], E[k + 1], atol=1e-10)


def test_error_decays_within_certified_bound():
    """‖z(k)‖ ≤ √cond(P) γ^k ‖z(0)‖ with the verified Lyapunov function of the fixed topology."""
    g = (0.25, 0.92, 0.2)
    Pm = closed_loop_matrix(EX2.M, *g)
    cert = lyapunov_certificate(Pm)
    assert cert is not None and cert.gamma < 1
    C = math.sqrt(cert.condition)
    K = 800
    lx, lv = line_leader(K, g[2])
    rng = np.random.default_rng(7)
    out = simulate_core(
        EX2.leader_links[None],
        EX2.adjacency[None],
        *g,
        lx,
        lv,
        np.zeros((4, 1)),
        rng.normal(size=(1, 4, 1)) * 5,
        rng.normal(size=(1, 4, 1)),
        None,
        None,
    )
    Z = np.hstack([out["traj_x"][:, :, 0] - lx, out["traj_v"][:, :, 0] - lv])
    nz = np.linalg.norm(Z, axis=1)
    bound = C * cert.gamma ** np.arange(K + 1) * nz[0]
    assert np.all(nz <= bound * (1 + 1e-9) + 1e-12)
    assert nz[-1] < 1e-6 * nz[0]


def test_rejected_delay_example_diverges_cleanly():
    fleet = load(EX / "theorem2-counterexample.yaml")
    r = simulate(
        fleet, spec_from_fleet(fleet, delay_schedule="constant:3", path="line", duration=3000.0)
    )
    assert r.diverged[0] and r.diverged_at[0] < 3000
    assert not r.converged[0]
    assert np.all(np.isfinite(r.error))
    # design notes §9: random delays hide it, the constant worst case shows it
    rr = simulate(
        fleet, spec_from_fleet(fleet, delay_schedule="random", path="line", duration=400.0)
    )
    assert not rr.diverged[0]


def test_paper_squares_form():
    fleet = load(CONFIGS / "paper-example-1.yaml")
    r = simulate(fleet, spec_from_fleet(fleet))
    rel = r.followers[-1, :, :2] - r.leader[-1, :2]
    np.testing.assert_allclose(rel, [[8, -8], [-8, -8], [8, 8], [-8, 8]], atol=1e-6)
    assert r.converged.all()


def test_straight_line_zero_error_and_arcs_bounded():
    fleet = load(CONFIGS / "paper-example-2.yaml")
    line = simulate(fleet, spec_from_fleet(fleet, path="line", duration=600.0))
    assert line.final_error[0] < 1e-9
    arcs = simulate(fleet, spec_from_fleet(fleet))
    t = arcs.t
    on_arcs = (t > 150) & (t < 250)
    steady = arcs.error[0, on_arcs]
    assert 0.01 < steady.max() < 2.0  # no acceleration feed-forward: a bounded tracking error
    assert arcs.final_error[0] < 1e-3  # and it dies out on the last straight segment


def test_seeds_reproduce_and_runs_are_independent_of_count():
    fleet = load(CONFIGS / "paper-example-3.yaml")
    a = simulate(fleet, spec_from_fleet(fleet, runs=3, duration=100.0))
    b = simulate(fleet, spec_from_fleet(fleet, runs=3, duration=100.0))
    np.testing.assert_array_equal(a.error, b.error)
    np.testing.assert_array_equal(a.followers, b.followers)
    c = simulate(fleet, spec_from_fleet(fleet, runs=70, duration=100.0))  # threaded path
    np.testing.assert_array_equal(a.error, c.error[:3])
    d = simulate(fleet, spec_from_fleet(fleet, runs=3, seed=99, duration=100.0))
    assert not np.array_equal(a.error, d.error)


def test_witness_schedule_replays_switching_divergence():
    fleet = load(EX / "switching-counterexample.yaml")
    res = certify(fleet, CertifyOptions(simulate=False))
    spec = spec_from_fleet(
        fleet,
        path="line",
        duration=4000.0,
        topology_schedule="witness",
        witness=witness_to_dict(res.witness)["sequence"],
    )
    r = simulate(fleet, spec)
    assert r.growth[0] > 1.0 or r.diverged[0]


def test_rotating_offsets_follow_heading():
    text = (
        (CONFIGS / "paper-example-1.yaml")
        .read_text()
        .replace("seed: 1", "seed: 1\n  rotate_offsets: true")
    )
    fleet = loads(text, "rot.yaml")
    r = simulate(fleet, spec_from_fleet(fleet, path="line", duration=200.0))
    assert r.final_error[0] < 1e-6


def test_certify_confirms_every_shipped_config():
    for p in sorted(CONFIGS.glob("*.yaml")):
        r = certify(load(p), CertifyOptions(simulate=True))
        sim = r.check("simulation")
        assert r.verdict == "certified" and sim is not None and sim.holds, (p, sim)


def test_certify_replays_rejections():
    for name in ("theorem2-counterexample", "switching-counterexample", "unreachable"):
        r = certify(load(EX / f"{name}.yaml"), CertifyOptions(simulate=True))
        sim = r.check("simulation")
        assert r.verdict == "rejected" and sim.holds, (name, sim.summary)


runner = CliRunner()


def test_simulate_cli_json_and_files(tmp_path):
    r = runner.invoke(
        app,
        [
            "simulate",
            str(CONFIGS / "paper-example-2.yaml"),
            "-f",
            "json",
            "--plot",
            str(tmp_path / "fig"),
            "--save",
            str(tmp_path / "run.csv"),
        ],
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    for key in (
        "converged",
        "final_error",
        "max_error_after_settling",
        "settling_time",
        "rms_error",
        "diverged_at",
        "runs",
    ):
        assert key in doc
    assert (tmp_path / "fig" / "trajectory.png").stat().st_size > 1000
    assert (tmp_path / "fig" / "errors.svg").exists()
    header = (tmp_path / "run.csv").read_text().splitlines()[0]
    assert header.startswith("t,leader_x")


def test_simulate_cli_diverging_exit_1_no_warnings():
    r = runner.invoke(
        app,
        [
            "simulate",
            str(EX / "theorem2-counterexample.yaml"),
            "--delay-schedule",
            "constant:3",
            "--path",
            "line",
            "--duration",
            "3000",
            "-f",
            "json",
        ],
    )
    assert r.exit_code == 1
    doc = json.loads(r.stdout)
    assert doc["diverged_at"] is not None and not doc["converged"]
    assert "Warning" not in r.stderr and "Traceback" not in r.output


def test_simulate_cli_monte_carlo_spread():
    r = runner.invoke(
        app,
        [
            "simulate",
            str(CONFIGS / "paper-example-3.yaml"),
            "--runs",
            "8",
            "--duration",
            "200",
            "-f",
            "json",
        ],
    )
    doc = json.loads(r.stdout)
    assert doc["runs"] == 8 and "spread" in doc


def test_simulation_section_errors(write):
    p = write(
        (CONFIGS / "paper-example-1.yaml").read_text().replace("path: paper-2d", "path: spiral")
    )
    r = runner.invoke(app, ["simulate", str(p)])
    assert r.exit_code == 2 and "simulation.path" in r.stderr and "Traceback" not in r.output
    p = write(
        (CONFIGS / "paper-example-1.yaml").read_text().replace("[-8, 8]]", "[-8, 8], [1, 1]]")
    )
    r = runner.invoke(app, ["simulate", str(p)])
    assert r.exit_code == 2 and "simulation.offsets" in r.stderr


def _reference_core(links, adj, alpha, beta, T, lx, lv, offsets, x0, v0, delays, topo, threshold):
    """(7) + (17) run by run, step by step, with full histories: the plain reading."""
    R, n, c = x0.shape
    K = lx.shape[0] - 1
    off = offsets if offsets.ndim == 3 else np.broadcast_to(offsets, (K + 1, n, c))
    xt = np.empty((K + 1, R, n, c))  # x̃ = x − Δ(k)
    v = np.empty((K + 1, R, n, c))
    xt[0], v[0] = x0 - off[0], v0
    for k in range(K):
        for r in range(R):
            q = 0 if topo is None else int(topo[r, k])
            b, A = links[q], adj[q]
            deg = b + A.sum(axis=1)
            d = 0 if delays is None else int(delays[r, k])
            kd = max(k - d, 0)
            w_d = alpha * xt[kd, r] + beta * v[kd, r]
            w_now = alpha * xt[k, r] + beta * v[k, r]
            lead = alpha * lx[kd] + beta * lv[kd]
            u = b[:, None] * lead + A @ w_d - deg[:, None] * w_now
            u += alpha * d * T * deg[:, None] * v[kd, r]
            xt[k + 1, r] = xt[k, r] + T * v[k, r] - (off[k + 1] - off[k])
            v[k + 1, r] = v[k, r] + T * u
    pos = min(3, c)
    e = xt[:, :, :, :pos] - lx[:, None, None, :pos]
    err = np.sqrt((e * e).sum(axis=3).max(axis=2)).T  # (R, K+1)
    div = np.full(R, np.nan)
    for r in range(R):
        bad = np.nonzero(~(err[r] < threshold))[0]
        if bad.size:
            div[r] = bad[0] * T
            err[r, bad[0] :] = threshold
    return err, div, xt[:, 0] + off, v[:, 0]


@settings(max_examples=30, deadline=None)
@given(
    st.integers(2, 4),
    st.integers(1, 5),
    st.integers(1, 3),
    st.sampled_from([None, 0, 2, 4]),
    st.booleans(),
    st.booleans(),
    st.integers(0, 2**31),
)
def test_core_matches_plain_reading(n, R, c, dmax, switch, rotate, seed):
    rng = np.random.default_rng(seed)
    K = 40
    m = 2 if switch else 1
    links = (rng.random((m, n)) < 0.6).astype(float)
    adj = (rng.random((m, n, n)) < 0.5).astype(float)
    for q in range(m):
        np.fill_diagonal(adj[q], 0.0)
    alpha, beta, T = rng.uniform(0.05, 0.8), rng.uniform(0.1, 1.5), rng.uniform(0.05, 0.4)
    t = np.arange(K + 1) * T
    lx = np.column_stack([0.7 * t + 0.1 * j for j in range(c)])
    lv = np.full((K + 1, c), 0.7)
    offsets = rng.normal(size=(K + 1, n, c)) if rotate else rng.normal(size=(n, c))
    x0 = rng.normal(size=(R, n, c)) * 3
    v0 = rng.normal(size=(R, n, c))
    delays = None if dmax is None else rng.integers(0, dmax + 1, size=(R, K))
    topo = rng.integers(0, m, size=(R, K)) if switch else None
    threshold = 50.0  # small enough that some runs diverge
    out = simulate_core(
        links, adj, alpha, beta, T, lx, lv, offsets, x0, v0, delays, topo, threshold=threshold
    )
    err, div, tx, tv = _reference_core(
        links, adj, alpha, beta, T, lx, lv, offsets, x0, v0, delays, topo, threshold
    )
    np.testing.assert_array_equal(np.isnan(out["diverged_at"]), np.isnan(div))
    np.testing.assert_allclose(out["diverged_at"], div)
    np.testing.assert_allclose(out["error"], err, rtol=1e-9, atol=1e-9)
    alive = ~np.isnan(out["traj_x"][:, 0, 0])
    np.testing.assert_allclose(out["traj_x"][alive], tx[alive], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out["traj_v"][alive], tv[alive], rtol=1e-9, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(
    st.integers(1, 4),
    st.integers(1, 7),
    st.integers(1, 3),
    st.sampled_from([None, 0, 1, 3]),
    st.booleans(),
    st.booleans(),
    st.sampled_from([(0.4, 0.9), (0.0, 0.9), (0.4, 0.0), (1.2, 0.1)]),
    st.integers(1, 9),
    st.sampled_from([1, 5, 16, 64]),
    st.sampled_from([1, 2]),
    st.integers(0, 2**31),
)
def test_core_blocks_chunks_and_threads_change_no_bit(
    n, R, c, dmax, switch, rotate, ab, block, chunk, workers, seed
):
    """`auvform.simcore` cuts the runs into blocks (run on two threads) and the steps into
    chunks: any cut gives the same bits as one block and the default chunk."""
    from auvform import simcore

    rng = np.random.default_rng(seed)
    K = int(rng.integers(5, 70))
    m = 3 if switch else 1
    links = (rng.random((m, n)) < 0.6).astype(float)
    adj = (rng.random((m, n, n)) < 0.5).astype(float)
    for q in range(m):
        np.fill_diagonal(adj[q], 0.0)
    alpha, beta = ab
    T = rng.uniform(0.05, 0.5)
    lx = np.cumsum(rng.normal(size=(K + 1, c)), axis=0)
    lv = rng.normal(size=(K + 1, c))
    offsets = rng.normal(size=(K + 1, n, c)) if rotate else rng.normal(size=(n, c))
    x0 = rng.normal(size=(R, n, c)) * 3
    v0 = rng.normal(size=(R, n, c))
    delays = None if dmax is None else rng.integers(0, dmax + 1, size=(R, K))
    topo = rng.integers(0, m, size=(R, K)) if switch else None
    args = (links, adj, alpha, beta, T, lx, lv, offsets, x0, v0, delays, topo)
    ref = simulate_core(*args, threshold=30.0, block_columns=10**9, workers=1)
    saved = simcore.CHUNK
    try:
        simcore.CHUNK = chunk
        got = simulate_core(*args, threshold=30.0, block_columns=block, workers=workers)
    finally:
        simcore.CHUNK = saved
    assert set(got) == set(ref)
    for key in ref:
        np.testing.assert_array_equal(got[key], ref[key], err_msg=key)
