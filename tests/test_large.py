"""The sparse large-fleet path (auvform.large) against the dense computation on small fleets."""

from __future__ import annotations

import json
import math
import tracemalloc
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.certification import CertifyOptions, certify
from auvform.cli import app
from auvform.config import loads
from auvform.large import (
    Disc,
    SparseTopology,
    disc_stable,
    enclose,
    lambda_star,
    point_stable,
)
from auvform.spectra import quadratic_root_moduli, schur_cohn_stable
from auvform.structure import components
from auvform.topology import Topology, eigenvalues

from .sparsefleets import beta_for, check, decide, ring, sparse_fleet, sparse_of

runner = CliRunner()


@st.composite
def fleets(draw: st.DrawFn, symmetric: bool) -> Topology:
    n = draw(st.integers(2, 8))
    pairs = [(i, j) for i in range(n) for j in range(n) if (i < j if symmetric else i != j)]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs)))
    a = np.zeros((n, n))
    for i, j in chosen:
        a[i, j] = 1
        if symmetric:
            a[j, i] = 1
    b = np.array(draw(st.lists(st.integers(0, 1), min_size=n, max_size=n)), dtype=float)
    return Topology("t", b, a)


gains = st.tuples(
    st.sampled_from([0.05, 0.1, 0.25, 0.5, 1.0, 2.0]),
    st.sampled_from([0.3, 0.6, 0.92, 1.5, 2.5]),
    st.sampled_from([0.05, 0.1, 0.2, 0.5]),
)


# ----------------------------------------------------------------------------- enclosures


def in_enclosure(a, mu: complex) -> bool:
    if any(abs(mu - s) < 1e-7 for s in a.singleton_values):
        return True
    if (
        a.real is not None
        and abs(mu.imag) < 1e-9
        and a.real.lo - 1e-9 <= mu.real <= a.real.hi + 1e-9
    ):
        return True
    if any(abs(mu - z) < 1e-7 for b in a.blocks for z in b.eigenvalues):
        return True  # a small directed block: its own eigenvalues (decided exactly)
    return any(abs(mu - d.centre) <= d.radius + 1e-9 for d in a.discs)


@settings(max_examples=60, deadline=None)
@given(fleets(symmetric=True))
def test_symmetric_enclosure_contains_every_eigenvalue(t: Topology) -> None:
    a = enclose(sparse_of(t))
    lam = np.linalg.eigvalsh(t.M)
    assert a.undirected
    for mu in lam:
        assert in_enclosure(a, complex(mu)), (mu, a)
    if a.real is not None:  # the bounds are rigorous: never inside the true spectrum's hull
        rows = [i for i in range(t.n)]  # symmetric blocks: every non-singleton follower
        assert a.real.rows <= len(rows)
        assert a.real.hi >= lam.max() - 1e-12 or a.singleton_values


@settings(max_examples=60, deadline=None)
@given(fleets(symmetric=False))
def test_directed_enclosure_contains_every_eigenvalue(t: Topology) -> None:
    a = enclose(sparse_of(t))
    for mu in eigenvalues(t):  # block-wise: exact on singletons
        assert in_enclosure(a, complex(mu)), (mu, a)
    assert a.components == len(components(t))


def fleet_yaml(t: Topology, g: tuple[float, float, float]) -> str:
    leader = [int(i) + 1 for i in np.flatnonzero(t.leader_links)]
    edges = [[int(i) + 1, int(j) + 1] for i, j in zip(*np.nonzero(t.adjacency))]
    lt = f"leader: {leader}" if leader else "leader_links: " + str([0] * t.n)
    return (
        f"version: 1\nfollowers: {t.n}\ntopologies:\n  - {lt}\n    edges: {edges}\n"
        f"gains: {{alpha: {g[0]}, beta: {g[1]}, T: {g[2]}}}\n"
    )


@settings(max_examples=40, deadline=None)
@given(st.booleans().flatmap(fleets), gains)
def test_verdict_agrees_with_the_dense_path(t: Topology, g: tuple[float, float, float]) -> None:
    a = decide(sparse_of(t), *g)
    if a.verdict == "inconclusive":
        return
    dense = certify(loads(fleet_yaml(t, g), "t.yaml"), CertifyOptions(simulate=False))
    assert dense.verdict == a.verdict, (a.message, dense.message)
    if a.verdict == "certified":
        true_rate = float(np.max(quadratic_root_moduli(eigenvalues(t), *g)))
        assert a.rate is None or true_rate <= a.rate + 1e-12
        assert a.rate is None or a.rate < 1


def test_most_random_fleets_are_decided() -> None:
    """The enclosure is not vacuous: on symmetric fleets with leaders everywhere it decides."""
    rng = np.random.default_rng(1)
    decided = 0
    for _ in range(30):
        n = 6
        a = np.triu((rng.random((n, n)) < 0.4).astype(float), 1)
        t = Topology("t", np.ones(n), a + a.T)
        decided += decide(sparse_of(t), 0.25, 0.92, 0.2).verdict != "inconclusive"
    assert decided == 30


def test_boundary_of_the_real_enclosure_is_tight() -> None:
    """An even ring with a leader link everywhere: M = 3I − A, spectrum [1, 5] with 5 attained
    and Gershgorin exact, so λ* just above 5 certifies and just below rejects (Rayleigh)."""
    top = ring(16)
    above, below = beta_for(5.000001), beta_for(4.999999)
    assert 5 < lambda_star(0.25, above, 0.2) < 5.00001
    assert 4.99999 < lambda_star(0.25, below, 0.2) < 5
    up = decide(top, 0.25, above, 0.2)
    down = decide(top, 0.25, below, 0.2)
    real = check(up, "symmetric blocks").data
    assert up.verdict == "certified" and up.method == "large enclosure"
    assert real["hi"] == pytest.approx(5.0, abs=1e-12) and real["lo"] == pytest.approx(
        1.0, abs=1e-12
    )
    assert down.verdict == "rejected" and down.witness.proof == "rayleigh"
    assert down.witness.lam.real == pytest.approx(5.0)
    # the rate is the larger endpoint's ρ, proven from above and tight
    rho = max(quadratic_root_moduli([1.0, 5.0], 0.25, above, 0.2).ravel())
    assert up.rate is not None and rho <= up.rate <= rho + 1e-5


def test_singleton_boundary_is_exact() -> None:
    """A directed chain: every eigenvalue is K_ii = 1 (a Jordan block); λ* just above or below
    1 flips the verdict, which floating-point eigenvalues could not decide."""
    n = 50
    top = SparseTopology.from_arrays("chain", n, np.array([0]), np.arange(1, n), np.arange(n - 1))
    assert decide(top, 0.25, beta_for(1.000001), 0.2).verdict == "certified"
    down = decide(top, 0.25, beta_for(0.999999), 0.2)
    assert down.verdict == "rejected" and down.witness.component == (1,)
    assert down.method == "large blocks"


def test_lambda_star_matches_schur_cohn() -> None:
    rng = np.random.default_rng(2)
    for _ in range(200):
        a, b, t = (float(f"{x:.3g}") for x in rng.uniform(0.01, 3, 3))
        star = lambda_star(a, b, t)
        for lam in rng.uniform(0.001, 30, 5):
            lam = float(f"{lam:.4g}")
            if star is not None and abs(lam - float(star)) < 1e-6:
                continue
            inside = star is not None and lam < star
            assert inside == bool(schur_cohn_stable([lam], a, b, t).ravel()[0])
            assert inside == point_stable(Fraction(repr(lam)), a, b, t, Fraction(1))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(0, 4), gains, st.sampled_from([1.0, 0.99, 0.95]))
def test_disc_test_is_sound(c: int, R: int, g: tuple, r: float) -> None:
    d = Disc(c, R, 1)
    if not disc_stable(d, *g, Fraction(r)):
        return
    th = np.linspace(0, 2 * np.pi, 181)
    pts = np.concatenate([c + rad * np.exp(1j * th) for rad in np.linspace(0, R, 7)])
    assert np.max(quadratic_root_moduli(pts, *g)) < r + 1e-12


def test_disc_test_is_not_vacuous() -> None:
    g = (0.25, 0.92, 0.2)
    th = np.linspace(0, 2 * np.pi, 721)
    assert np.max(quadratic_root_moduli(3 + 1.0 * np.exp(1j * th), *g)) < 0.99
    assert disc_stable(Disc(3, 1, 1), *g, Fraction(1))
    assert disc_stable(Disc(3, 1, 1), *g, Fraction(99, 100))
    assert not disc_stable(Disc(1, 1, 1), *g, Fraction(1))  # touches λ = 0


@pytest.mark.parametrize("n", [3, 70])
def test_directed_ring_with_discs(n: int) -> None:
    """A directed n-ring where every follower also hears the leader: eigenvalues 2 − ω^k on
    the circle |λ − 2| = 1. Up to 64 followers the block is decided exactly (largeblocks);
    above, by the disc |λ − 2| ≤ 1."""
    k = np.arange(n)
    top = SparseTopology.from_arrays("ring", n, k, k, (k - 1) % n)
    a = enclose(top)
    if n <= 64:
        assert not a.discs and len(a.blocks) == 1 and a.blocks[0].size == n
    else:
        assert a.discs == (Disc(2, 1, n),) and not a.blocks
    r = decide(top, 0.25, 0.92, 0.2)
    assert r.verdict == "certified"
    lam = 2 - np.exp(2j * np.pi * np.arange(n) / n)
    true = float(np.max(quadratic_root_moduli(lam, 0.25, 0.92, 0.2)))
    assert r.rate is not None and true <= r.rate < 1


@settings(max_examples=40, deadline=None)
@given(fleets(symmetric=False), gains)
def test_small_directed_blocks_are_decided_exactly_either_way(
    t: Topology, g: tuple[float, float, float]
) -> None:
    """Every directed SCC of ≤ 64 followers is decided exactly: never inconclusive for a
    reachable fleet without symmetric blocks, and the same verdict as the dense path."""
    a = enclose(sparse_of(t))
    if a.unreachable or a.real is not None:
        return
    r = decide(sparse_of(t), *g)
    assert not a.discs and r.verdict != "inconclusive", r.checks
    dense = certify(loads(fleet_yaml(t, g), "t.yaml"), CertifyOptions(simulate=False))
    assert dense.verdict == r.verdict, (r.checks, dense.message)
    if r.verdict == "certified":
        true_rate = float(np.max(quadratic_root_moduli(eigenvalues(t), *g)))
        assert r.rate is None or true_rate <= r.rate + 1e-9


# ----------------------------------------------------------------------------- scale


def test_no_dense_matrix_on_the_sparse_path() -> None:
    n = 100_000
    top = ring(n, 100)
    tracemalloc.start()
    a = decide(top, 0.25, 0.92, 0.2)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert a.verdict == "certified" and a.method == "large enclosure"
    assert peak < 60e6, peak  # measured 23 MB; a dense M would be 80 GB: this is O(edges)


def write_ring(d: Path, n: int, every: int, delay: str = "") -> Path:
    i = np.arange(n)
    rows = np.concatenate([i, i]) + 1
    cols = np.concatenate([(i + 1) % n, (i - 1) % n]) + 1
    np.savez(d / "ring.npz", i=rows, j=cols)
    (d / "leader.txt").write_text("".join(f"{k + 1}\n" for k in range(0, n, every)))
    f = d / "ring.yaml"
    f.write_text(
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader_file: leader.txt\n"
        f"    edges_file: ring.npz\ngains: {{alpha: 0.25, beta: 0.92, T: 0.2}}\n{delay}"
    )
    return f


def test_cli_certify_and_topology_on_a_100k_ring(tmp_path: Path) -> None:
    f = write_ring(tmp_path, 100_000, 100)
    r = runner.invoke(app, ["certify", str(f), "--format", "json", "-q"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)["results"][0]
    assert doc["verdict"] == "certified" and doc["method"] == "large enclosure"
    assert {c["method"] for c in doc["checks"]} >= {"graph search"}
    assert 0.99 < doc["convergence"]["rate"] < 1
    r = runner.invoke(app, ["topology", str(f), "--format", "json"])
    assert r.exit_code == 0
    t = json.loads(r.stdout)["topologies"][0]
    assert t["followers"] == 100_000 and t["edges"] == 200_000 and t["components"] == 1
    assert t["leader_links"] == 1000 and t["reachable"] and t["undirected"]
    lo, hi = t["enclosure"]["real"]["lo"], t["enclosure"]["real"]["hi"]
    assert 0 < lo <= 2 - 2 * math.cos(math.pi / 100) + 1e-12 and 4 <= hi <= 5
    r = runner.invoke(app, ["topology", str(f)])
    assert r.exit_code == 0 and "100000" in r.stdout


def test_cli_large_fleet_delay_unreachable_and_other_commands(tmp_path: Path) -> None:
    f = write_ring(tmp_path, 500, 100, "delay: {min: 0, max: 3, varying: true}\n")
    r = runner.invoke(app, ["certify", str(f), "--format", "json", "-q"])
    doc = json.loads(r.stdout)["results"][0]
    assert r.exit_code == 1 and doc["verdict"] == "inconclusive"
    assert "no certificate for controller (17) with delay 0..3 (time-varying)" in doc["message"]
    assert doc["method"] == "undecided"
    # a directed chain cut in two: followers 251.. cannot reach the leader
    n = 500
    d = tmp_path / "cut"
    d.mkdir()
    (d / "e.csv").write_text("".join(f"{k + 1},{k}\n" for k in range(1, n) if k != 250))
    (d / "f.yaml").write_text(
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader: [1]\n    edges_file: e.csv\n"
        "gains: {alpha: 0.25, beta: 0.92, T: 0.2}\n"
    )
    r = runner.invoke(app, ["certify", str(d / "f.yaml"), "--format", "json", "-q"])
    doc = json.loads(r.stdout)["results"][0]
    assert doc["verdict"] == "rejected" and doc["witness"]["kind"] == "unreachable"
    assert doc["witness"]["followers"][0] == 251
    assert doc["method"] == "reachability"


def test_edges_file_fleet_gives_the_same_json_as_inline(tmp_path: Path) -> None:
    inline = tmp_path / "inline.yaml"
    text = (
        "version: 1\nname: ex2\nfollowers: 4\ntopologies:\n  - leader: [1]\n"
        "    EDGES\ngains: {alpha: 0.25, beta: 0.92, T: 0.2}\n"
    )
    inline.write_text(text.replace("EDGES", "edges: [[1, 2], [2, 1], [3, 1], [4, 3]]"))
    (tmp_path / "e.csv").write_text("i,j\n1,2\n2,1\n3,1\n4,3\n")
    filed = tmp_path / "filed.yaml"
    filed.write_text(text.replace("EDGES", "edges_file: e.csv"))
    for cmd in (["certify", "--format", "json", "-q"], ["topology", "--format", "json"]):
        a = runner.invoke(app, [cmd[0], str(inline), *cmd[1:]])
        b = runner.invoke(app, [cmd[0], str(filed), *cmd[1:]])
        assert a.exit_code == b.exit_code == 0
        da, db = json.loads(a.stdout), json.loads(b.stdout)
        text_a = json.dumps(da).replace(str(inline), "F")
        text_b = json.dumps(db).replace(str(filed), "F")
        assert text_a == text_b


# ----------------------------------------------------------------------------- simulation


@pytest.mark.parametrize("d", [0, 2])
def test_sparse_simulation_matches_the_dense_loop(d: int) -> None:
    """simulate_large against the dense closed loop P of (10), or the lifted Φ_d of (17)."""
    from auvform.large import simulate_large
    from auvform.spectra import closed_loop_matrix, lifted_delay_matrix

    t = Topology.from_edges("t", 5, leader=[1, 4], edges=[(2, 1), (3, 2), (1, 3), (5, 4), (4, 5)])
    g = (0.3, 0.9, 0.2)
    steps = 40
    r = simulate_large(sparse_of(t), *g, steps, seed=3, delay=(d, d, False), samples=steps)
    E0 = np.random.default_rng(3).uniform(-10.0, 10.0, 5)
    if d == 0:
        Phi = closed_loop_matrix(t.M, *g)
        z = np.concatenate([E0, np.zeros(5)])
    else:
        Phi = lifted_delay_matrix(t, *g, d)
        z = np.tile(np.concatenate([E0, np.zeros(5)]), d + 1)
    es = [z[:5]]
    for _ in range(steps):
        z = Phi @ z
        es.append(z[:5])
    want = np.array(es)
    assert r.followers == (1, 2, 3, 4, 5)
    assert np.allclose(r.trajectories, want, rtol=1e-9, atol=1e-9)
    assert np.allclose(r.max_error, np.abs(want).max(axis=1))


def test_cli_simulate_large_fleet(tmp_path: Path) -> None:
    f = write_ring(tmp_path, 300, 3)
    r = runner.invoke(app, ["simulate", str(f), "--format", "json", "--duration", "60"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["followers"] == 300 and doc["status"] == "converged"
    assert len(doc["samples"]["t"]) <= 202 and len(doc["samples"]["followers"]) == 8
    r = runner.invoke(app, ["simulate", str(f), "--duration", "1e6"])
    assert r.exit_code == 2 and r.output.count("\n") == 1 and "--duration" in r.output
    r = runner.invoke(app, ["simulate", str(f), "--plant", "remus100"])
    assert r.exit_code == 1 and r.output.startswith("auvform: not supported: ")
    assert r.output.count("\n") == 1 and "--plant remus100" in r.output
    r = runner.invoke(app, ["simulate", str(f), "--runs", "3"])
    assert r.exit_code == 1 and r.output == (
        "auvform: not supported: --runs: a large fleet is simulated once (one run)\n"
    )


@pytest.mark.slow
def test_margins_and_simulate_plot_on_a_3000_follower_fleet(tmp_path: Path) -> None:
    """Issue 25: `margins` and `simulate --plot` take a 3,000-follower fleet (exit 0/1 by
    the answer, never 2); options a sampled run cannot honour say why with exit 1."""
    from .sparsefleets import random_graph, write_fleet

    i, j, lead = random_graph(3000, 3000, 30, 7)
    f = write_fleet(tmp_path, "r", 3000, i, j, lead, "gains: {alpha: 0.25, beta: 0.4, T: 0.2}\n")
    r = runner.invoke(app, ["simulate", str(f), "--plot", str(tmp_path / "fig"), "-f", "json"])
    assert r.exit_code in (0, 1), r.output
    doc = json.loads(r.stdout)
    assert doc["followers"] == 3000 and (r.exit_code == 0) == doc["converged"]
    assert sorted(Path(p).name for p in doc["figures"]) == ["errors.png", "errors.svg"]
    assert (tmp_path / "fig" / "errors.png").stat().st_size > 10_000
    r = runner.invoke(app, ["simulate", str(f), "--save", str(tmp_path / "s.csv"), "-f", "json"])
    assert r.exit_code == 1 and json.loads(r.stdout)["verdict"] == "unsupported"
    assert not (tmp_path / "s.csv").exists()
    r = runner.invoke(app, ["sweep", str(f), "--alpha", "0.2:0.3:3", "--plot", str(tmp_path)])
    assert r.exit_code == 1 and "not supported" in r.output
    r = runner.invoke(app, ["margins", str(f), "--format", "json"])
    assert r.exit_code == 0, r.output
    m = json.loads(r.stdout)
    assert m["verdict"] == "certified", m


# ----------------------------------------------------------------------------- sweep


def test_sweep_on_the_enclosure_equals_the_dense_rate_where_the_enclosure_is_tight() -> None:
    """Even ring, leader links everywhere: the enclosure [1, 5] is the spectrum's hull, so the
    endpoints' ρ (§8.1) must equal ρ(P) from every eigenvalue, at every grid point."""
    from auvform.large import sweep_large

    top = ring(12)
    a = enclose(top)
    al, be, tt = np.array([0.05, 0.25, 1.0]), np.array([0.3, 0.92, 2.0]), np.array([0.05, 0.2])
    s = sweep_large(a, al, be, tt, top=3)
    assert s.exact
    dense = Topology("r", np.ones(12), np.asarray(top.adjacency.todense()))
    lam = np.linalg.eigvalsh(dense.M)
    for i, j, k in np.ndindex(s.rho.shape):
        want = float(np.max(quadratic_root_moduli(lam, al[i], be[j], tt[k])))
        assert s.rho[i, j, k] == pytest.approx(want, abs=1e-12)
    assert s.best and all(b["verdict"] == "certified" for b in s.best)
    assert all(b["rho_estimate"] <= b["rate"] <= b["rho_estimate"] + 1e-5 for b in s.best)


def test_cli_sweep_large_fleet(tmp_path: Path) -> None:
    f = write_ring(tmp_path, 300, 3)
    r = runner.invoke(
        app,
        ["sweep", str(f), "--alpha", "0.1:0.5:5", "--beta", "0.5:2:5", "--T", "0.2", "-f", "json"],
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["points"] == 25 and doc["best"][0]["verdict"] == "certified"
    r = runner.invoke(app, ["sweep", str(f), "--delay", "0:2"])
    assert r.exit_code == 1 and "not supported" in r.output and "without delay" in r.output


def test_exact_point_test_agrees_with_root_moduli_off_the_real_axis() -> None:
    """_point_test (§8.1's N, P, Q) against the roots of Q_λ at complex λ and radii r."""
    from auvform.large import _point_test, _q

    rng = np.random.default_rng(5)
    for _ in range(400):
        g = tuple(float(f"{x:.3g}") for x in rng.uniform(0.02, 2.5, 3))
        x, y = (float(f"{v:.4g}") for v in (rng.uniform(0, 15), rng.uniform(0, 4)))
        r = float(rng.choice([1.0, 0.99, 0.9, 0.7]))
        rho = float(quadratic_root_moduli([complex(x, y)], *g).ravel()[0])
        if abs(rho - r) < 1e-9:
            continue
        got = _point_test(
            Fraction(repr(x)), Fraction(repr(y)), tuple(_q(v) for v in g), Fraction(r)
        )
        assert got == (rho < r), (g, x, y, r, rho)


@settings(max_examples=12, deadline=None)
@given(
    st.lists(st.integers(0, 30), min_size=1, max_size=6),
    gains,
    st.integers(0, 2),
    st.integers(0, 4),
)
def test_constant_delay_on_a_tree_agrees_with_the_dense_path(
    parents: list[int], g: tuple[float, float, float], lo: int, span: int
) -> None:
    """A directed tree (follower k + 2 hears an earlier one), constant delay lo..lo + span:
    every SCC is a singleton, so the sparse path decides exactly; the dense path must agree."""
    n = len(parents) + 1
    edges = [(k + 2, p % (k + 1) + 1) for k, p in enumerate(parents)]
    t = Topology.from_edges("t", n, leader=[1], edges=edges)
    delay = f"delay: {{min: {lo}, max: {lo + span}, varying: false}}\n"
    fleet = loads(fleet_yaml(t, g) + delay, "t.yaml")
    sparse = certify(sparse_fleet(sparse_of(t), g, delay), CertifyOptions(simulate=False))
    if lo + span == 0:
        return
    assert sparse.verdict in ("certified", "rejected")
    dense = certify(fleet, CertifyOptions(simulate=False))
    assert dense.verdict == sparse.verdict, (sparse.message, dense.message)
    if sparse.verdict == "rejected":
        d = sparse.witness.sequence[0]
        assert lo <= d <= lo + span and sparse.witness.growth >= 1 - 1e-9


def test_cli_constant_delay_on_a_large_tree_is_decided(tmp_path: Path) -> None:
    n = 2000
    k = np.arange(2, n + 1)
    np.savez(tmp_path / "t.npz", i=k, j=k // 2)
    f = tmp_path / "t.yaml"
    base = f"version: 1\nfollowers: {n}\ntopologies:\n  - leader: [1]\n    edges_file: t.npz\n"
    f.write_text(
        base + "gains: {alpha: 0.25, beta: 0.92, T: 0.2}\ndelay: {min: 0, max: 3, varying: false}\n"
    )
    doc = json.loads(runner.invoke(app, ["certify", str(f), "-f", "json", "-q"]).stdout)["results"][
        0
    ]
    assert doc["verdict"] == "certified" and doc["method"] == "components"
    f.write_text(
        base + "gains: {alpha: 0.9, beta: 0.92, T: 0.5}\ndelay: {min: 0, max: 8, varying: false}\n"
    )
    doc = json.loads(runner.invoke(app, ["certify", str(f), "-f", "json", "-q"]).stdout)["results"][
        0
    ]
    assert doc["verdict"] == "rejected" and doc["witness"]["kind"] == "delay"


def test_library_certify_dispatches_large_fleets(tmp_path: Path) -> None:
    from auvform.config import load

    fleet = load(write_ring(tmp_path, 400, 4))
    r = certify(fleet, CertifyOptions(simulate=False))
    assert r.verdict == "certified" and r.method == "large enclosure"


@settings(max_examples=10, deadline=None)
@given(
    st.lists(st.integers(0, 30), min_size=1, max_size=5),
    gains,
    st.integers(0, 1),
    st.integers(1, 3),
)
def test_time_varying_delay_on_a_tree_agrees_with_the_dense_path(
    parents: list[int], g: tuple[float, float, float], lo: int, span: int
) -> None:
    """A directed tree with a time-varying delay: one scalar family per K_ii decides the sparse
    path (block-triangular family); wherever both decide, the dense lift must agree, and a
    rejection's delay sequence must grow on the whole fleet's lift."""
    from auvform.spectra import lifted_delay_matrix
    from auvform.switching import replay_growth

    n = len(parents) + 1
    edges = [(k + 2, p % (k + 1) + 1) for k, p in enumerate(parents)]
    t = Topology.from_edges("t", n, leader=[1], edges=edges)
    delay = f"delay: {{min: {lo}, max: {lo + span}, varying: true}}\n"
    fleet = loads(fleet_yaml(t, g) + delay, "t.yaml")
    sparse = certify(sparse_fleet(sparse_of(t), g, delay), CertifyOptions(simulate=False))
    dense = certify(fleet, CertifyOptions(simulate=False))
    if "inconclusive" in (sparse.verdict, dense.verdict):
        return
    assert dense.verdict == sparse.verdict, (sparse.message, dense.message)
    if sparse.verdict == "rejected":
        seq = list(sparse.witness.sequence)
        ds = list(range(lo, lo + span + 1))
        mats = [lifted_delay_matrix(t, *g, d, lo + span) for d in ds]
        assert replay_growth(mats, [ds.index(d) for d in seq]) > 1
    else:  # a JSR bound is at least every constant delay's spectral radius
        assert sparse.rate is not None and sparse.rate < 1
        lifted = next(c for c in dense.checks if c.name == "lifted-delay")
        assert max(lifted.data["rho"].values()) <= sparse.rate + 1e-9


def test_cli_time_varying_delay_on_a_large_tree_is_certified(tmp_path: Path) -> None:
    n = 20_000
    k = np.arange(2, n + 1)
    np.savez(tmp_path / "t.npz", i=k, j=k // 2)
    f = tmp_path / "t.yaml"
    f.write_text(
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader: [1]\n    edges_file: t.npz\n"
        "gains: {alpha: 0.068, beta: 0.272, T: 0.2}\ndelay: {min: 0, max: 10, varying: true}\n"
    )
    doc = json.loads(runner.invoke(app, ["certify", str(f), "-f", "json", "-q"]).stdout)["results"][
        0
    ]
    assert doc["verdict"] == "certified", doc["message"]
    assert 0.99 < doc["convergence"]["rate"] < 1
    assert any(c["name"] == "components" and c["holds"] for c in doc["checks"])


def test_certify_with_a_vehicle_run_on_a_large_fleet_says_why(tmp_path: Path) -> None:
    """`certify --plant remus100` cannot fly a large fleet: inconclusive, exit 1, saying so."""
    f = write_ring(tmp_path, 300, 3)
    r = runner.invoke(
        app, ["certify", str(f), "--plant", "remus100", "-q", "--no-simulate", "-f", "json"]
    )
    assert r.exit_code == 1, r.output
    doc = json.loads(r.stdout)["results"][0]
    assert doc["verdict"] == "inconclusive" and "not supported on a large fleet" in doc["message"]
