"""Sweeps against certify, against brute force, and against themselves under re-chunking."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.certification import CertifyOptions, certify
from auvform.cli import app
from auvform.config import Delay, load
from auvform.spectra import closed_loop_matrix, quadratic_root_moduli, spectral_radius
from auvform.sweep import Grid, parse_range, sweep
from auvform.theorems import theorem1, theorem1_holds_real
from auvform.topology import Topology, eigenvalues

from .conftest import CONFIGS, topologies

runner = CliRunner()
EX2 = CONFIGS / "paper-example-2.yaml"


def small_grid(na=15, nb=13, nt=4):
    return Grid(np.linspace(0.02, 1.5, na), np.linspace(0.02, 2.5, nb), np.linspace(0.05, 0.6, nt))


def brute(fleet, grid):
    rho = np.empty(grid.shape)
    for i, a in enumerate(grid.alpha):
        for j, b in enumerate(grid.beta):
            for k, T in enumerate(grid.T):
                rho[i, j, k] = max(
                    spectral_radius(closed_loop_matrix(t.M, a, b, T)) for t in fleet.topologies
                )
    return rho


def test_feasible_count_matches_brute_force():
    fleet = load(EX2)
    g = small_grid()
    r = sweep(fleet, g)
    rho = brute(fleet, g)
    np.testing.assert_allclose(r.rho, rho, rtol=2e-6)
    assert r.feasible == int(np.count_nonzero(rho < 1))
    assert r.disagreements == 0
    assert r.extreme_eigenvalues_only


def test_complex_spectrum_path_matches_brute_force():
    # a directed ring has complex eigenvalues: the general per-eigenvalue path is used
    ring = Topology.from_edges("ring", 4, [1], [(2, 1), (3, 2), (4, 3), (1, 4)])
    assert np.abs(eigenvalues(ring).imag).max() > 0.1
    fleet = load(EX2)
    from dataclasses import replace

    fleet = replace(fleet, topologies=(ring,))
    g = small_grid(9, 9, 3)
    r = sweep(fleet, g)
    assert not r.extreme_eigenvalues_only
    rho = brute(fleet, g)
    np.testing.assert_allclose(r.rho, rho, rtol=2e-6)
    assert r.feasible == int(np.count_nonzero(rho < 1)) and r.disagreements == 0


@settings(max_examples=8, deadline=None)
@given(st.sampled_from([1, 7, 64, 1000, 5000, 1 << 16]))
def test_chunking_gives_identical_results(chunk):
    fleet = load(EX2)
    g = small_grid(31, 17, 5)
    ref = sweep(fleet, g)
    r = sweep(fleet, g, chunk=chunk)
    np.testing.assert_array_equal(r.rho, ref.rho)
    np.testing.assert_array_equal(r.theorem, ref.theorem)
    assert (r.feasible, r.theorem_feasible, r.disagreements) == (
        ref.feasible,
        ref.theorem_feasible,
        ref.disagreements,
    )
    assert r.candidates == ref.candidates


def test_delay_chunking_identical():
    fleet = load(CONFIGS / "paper-example-3.yaml")
    g = Grid(np.linspace(0.02, 0.4, 6), np.linspace(0.1, 1.8, 7), np.array([0.2, 0.5]))
    a, b = sweep(fleet, g), sweep(fleet, g, chunk=64)
    np.testing.assert_array_equal(a.rho, b.rho)


@given(
    topologies(n_max=6, directed=False, reachable=True),
    st.floats(0.05, 2),
    st.floats(0.05, 2),
    st.floats(0.05, 0.8),
)
def test_extreme_eigenvalues_decide_real_spectra(top, alpha, beta, T):
    lam = eigenvalues(top).real
    assume(lam.min() > 1e-9)
    # ρ over all eigenvalues (and over a dense λ range) is attained at λ_min or λ_max
    dense = np.linspace(lam.min(), lam.max(), 200)
    all_rho = float(quadratic_root_moduli(dense, alpha, beta, T).max())
    ends = float(quadratic_root_moduli(np.array([lam.min(), lam.max()]), alpha, beta, T).max())
    assert all_rho <= ends * (1 + 1e-12)
    out = np.empty(())
    s = (np.empty(()), np.empty(()), np.empty((), dtype=bool))
    fast = theorem1_holds_real(
        (lam.min(), lam.max()), np.array(alpha), np.array(beta), np.array(T), out.astype(bool), s
    )
    assert bool(fast) == bool(theorem1(lam, alpha, beta, T).holds)


def test_sweep_agrees_with_certify_on_sampled_points():
    fleet = load(EX2)
    g = small_grid(12, 12, 3)
    r = sweep(fleet, g)
    rng = np.random.default_rng(3)
    for _ in range(12):
        i, j, k = rng.integers(0, 12), rng.integers(0, 12), rng.integers(0, 3)
        c = certify(fleet.with_gains(g.alpha[i], g.beta[j], g.T[k]), CertifyOptions(simulate=False))
        rho = c.check("spectral").data["rho"]
        assert abs(rho - r.rho[i, j, k]) < 1e-5
        if abs(rho - 1) > 1e-6:
            assert (c.verdict == "certified") == bool(r.rho[i, j, k] < 1)
            assert c.check("theorem-1").holds == bool(r.theorem[i, j, k])


def test_delay_sweep_agrees_with_certify_constant_delay():
    fleet = load(CONFIGS / "paper-example-3.yaml").with_delay(Delay(1, 4, False))
    g = Grid(np.linspace(0.02, 0.3, 5), np.linspace(0.1, 1.6, 5), np.array([0.2, 0.5]))
    r = sweep(fleet, g)
    for i, j, k in [(0, 1, 0), (4, 4, 1), (2, 3, 1), (1, 0, 0), (3, 2, 1)]:
        c = certify(fleet.with_gains(g.alpha[i], g.beta[j], g.T[k]), CertifyOptions(simulate=False))
        lifted = max(c.check("lifted-delay").data["rho"].values())
        assert abs(lifted - r.rho[i, j, k]) < 1e-5
        assert c.check("theorem-2").holds == bool(r.theorem[i, j, k])


def test_region_contains_paper_gains():
    for name in ("paper-example-1", "paper-example-2", "paper-example-3"):
        fleet = load(CONFIGS / f"{name}.yaml")
        g0 = fleet.gains
        g = Grid(
            np.array([g0.alpha / 2, g0.alpha]), np.array([g0.beta, g0.beta * 1.5]), np.array([g0.T])
        )
        r = sweep(fleet, g)
        assert r.rho[1, 0, 0] < 1 and r.theorem[1, 0, 0], name


def test_theorem2_counterexamples_counted():
    fleet = load(CONFIGS / "paper-example-3.yaml")
    g = Grid(np.array([0.1728]), np.array([1.4487]), np.array([0.5]))
    r = sweep(fleet, g)
    assert r.theorem_accepts_unstable == 1 and r.feasible == 0


@pytest.mark.parametrize("bad", ["1:2:x", "a", "1:2:0", "-1:2:3", "1:2:3:4", "nan:1:3"])
def test_parse_range_errors(bad):
    with pytest.raises(ValueError, match="--alpha"):
        parse_range(bad, "alpha")


def test_parse_range_forms():
    np.testing.assert_array_equal(parse_range("0.1:0.3:3", "alpha"), [0.1, 0.2, 0.3])
    assert parse_range("0.5", "T").tolist() == [0.5]


def test_cli_sweep_json_default_fleet_with_delay():
    r = runner.invoke(
        app,
        [
            "sweep",
            "--delay",
            "1:4",
            "--alpha",
            "0.02:0.3:6",
            "--beta",
            "0.1:1.6:6",
            "--T",
            "0.2",
            "-f",
            "json",
            "--no-certify",
        ],
    )
    assert r.exit_code in (0, 1), r.output
    doc = json.loads(r.stdout)
    for key in (
        "points",
        "feasible",
        "theorem_feasible",
        "disagreements",
        "theorem_accepts_unstable",
        "theorem_rejects_stable",
        "best",
        "grid",
    ):
        assert key in doc
    assert "seconds" not in doc and "timings" not in doc  # --timings only
    assert doc["points"] == 36 and doc["delay"] == {"min": 1, "max": 4, "varying": True}


def test_cli_sweep_certifies_best_and_writes_files(tmp_path):
    r = runner.invoke(
        app,
        [
            "sweep",
            str(EX2),
            "--alpha",
            "0.05:1:20",
            "--beta",
            "0.1:2:20",
            "--T",
            "0.1:0.4:4",
            "-f",
            "json",
            "--out",
            str(tmp_path / "g.csv"),
            "--plot",
            str(tmp_path / "figs"),
        ],
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["best"]["verdict"] == "certified" and doc["best"]["settling_time"] > 0
    assert doc["disagreements"] == 0
    assert doc["file_gains"]["rank"] >= 1
    lines = (tmp_path / "g.csv").read_text().splitlines()
    assert lines[0] == "alpha,beta,T,rho,feasible,theorem" and len(lines) == 1 + 1600
    assert (tmp_path / "figs" / "region.png").stat().st_size > 1000
    assert (tmp_path / "figs" / "region.svg").stat().st_size > 1000


def test_cli_sweep_bad_grid_exit_2():
    r = runner.invoke(app, ["sweep", "--alpha", "1:x"])
    assert r.exit_code == 2 and "--alpha" in r.stderr and "Traceback" not in r.output
    r = runner.invoke(app, ["sweep", "--delay", "4:1"])
    assert r.exit_code == 2 and "--delay" in r.stderr


def test_certify_best_returns_a_certified_point():
    from auvform.sweep import certify_best

    fleet = load(EX2)
    r = sweep(fleet, small_grid(10, 10, 2), top=30)
    ranked, best, _notes = certify_best(fleet, r, top=3, budget=30)
    assert best is not None and best["verdict"] == "certified" and best["rank"] == 1
    assert best["settling_time"] > 0 and [c["rank"] for c in ranked] == list(
        range(1, len(ranked) + 1)
    )


def test_quick_screening_still_certifies_example_3():
    fleet = load(CONFIGS / "paper-example-3.yaml")
    quick = certify(fleet, CertifyOptions(simulate=False, quick=True))
    full = certify(fleet, CertifyOptions(simulate=False))
    assert quick.verdict == full.verdict == "certified"
    assert full.rate <= quick.rate < 1  # the full analysis tightens the bound


# --------------------------------------------------------------------------- certify_best


def _delay_sweep_small():
    from auvform.cli.sweep import _default_fleet

    fleet = load(_default_fleet()).with_delay(Delay(1, 4, True))
    g = Grid(np.linspace(0.12, 0.2, 5), np.linspace(1.6, 2.0, 5), np.array([0.3]))
    return fleet, sweep(fleet, g, top=200)


def _verdicts(ranked):
    return [(c["rank"], c.get("verdict")) for c in ranked if "verdict" in c]


def test_certify_best_does_not_depend_on_the_clock(monkeypatch):
    import time as _time

    from auvform.sweep import CertifyBudget, certify_best

    fleet, r = _delay_sweep_small()
    ranked, best, notes = certify_best(fleet, r, top=3, budget=CertifyBudget(solves=12))
    assert best is not None and best["verdict"] == "certified"
    # a clock that jumps 1000 s per reading: the machine looks 10⁶ times slower
    now = [0.0]

    def slow() -> float:
        now[0] += 1000.0
        return now[0]

    monkeypatch.setattr(_time, "monotonic", slow)
    fleet2, r2 = _delay_sweep_small()
    ranked2, best2, notes2 = certify_best(
        fleet2, r2, top=3, budget=CertifyBudget(solves=12), clock=slow
    )
    assert _verdicts(ranked2) == _verdicts(ranked)
    assert best2 == best and notes2 == notes
    # an explicit wall-clock limit is the only thing the clock can change, and it says so
    _r, best3, notes3 = certify_best(
        fleet2, r2, top=3, budget=CertifyBudget(solves=12, time_limit=1.0), clock=slow
    )
    assert best3 is None and any("explicit time limit of 1 s expired" in n for n in notes3)


def test_certify_best_counts_solves_not_seconds():
    from auvform.sweep import CertifyBudget, certify_best

    fleet, r = _delay_sweep_small()
    ranked, _best, notes = certify_best(fleet, r, top=3, budget=CertifyBudget(solves=1))
    assert "work budget of 1 SDP solves used up; the next one needs --effort 2" in notes
    assert len(_verdicts(ranked)) <= 1
    from auvform.effort import effort

    with effort(2):  # the advice followed: a second solve runs
        _ranked2, _best2, notes2 = certify_best(fleet, r, top=3, budget=CertifyBudget(solves=1))
    assert "work budget of 1 SDP solves used up; the next one needs --effort 2" not in notes2
    assert any("with 2 SDP solves" in n for n in notes2)


def test_certify_best_block_certificates_verify_on_the_points_own_modes():
    from auvform.sweep import _block_modes, _certify_blocks, _switched_modes
    from auvform.switching import verify_quadratic_certificate

    fleet, r = _delay_sweep_small()
    from auvform.sweep import certify_best

    _ranked, best, _notes = certify_best(fleet, r, top=3)
    assert best is not None
    mats = _switched_modes(fleet, best["alpha"], best["beta"], best["T"])
    pt = _block_modes(fleet, mats)
    assert len(pt.blocks) == 3  # {1, 2}, {3}, {4}: the SCC cascade of the paper's topology
    certs, _ = _certify_blocks(pt, [[] for _ in pt.blocks], [0], 10)
    for blk, cert in zip(pt.blocks, certs):
        v = verify_quadratic_certificate(cert.P, blk)
        assert v.gamma < 1 - 1e-9
    # the cascade's blocks bound the whole: every short product of the full modes is below
    # max γ_c to the power of its length (JSR ≤ max γ_c)
    g = max(c.gamma for c in certs)
    for i in range(len(mats)):
        for j in range(len(mats)):
            Pij = mats[j] @ mats[i]
            assert np.abs(np.linalg.eigvals(Pij)).max() <= g**2 + 1e-12
    # a planted defect: the same gains, modes scaled past the unit circle, cannot certify
    bad = _block_modes(fleet, [1.03 * A for A in mats])
    got, _ = _certify_blocks(bad, [[c.P] for c in certs], [0], 10)
    assert got is None


@given(
    st.lists(st.floats(1e-3, 20.0), min_size=1, max_size=3),
    st.floats(1e-3, 3.0),
    st.floats(1e-3, 3.0),
    st.floats(1e-3, 1.0),
)
def test_branch_free_rho_and_theorem_at_lambda_max(lams, alpha, beta, T):
    from auvform.sweep import _rho2_real_both

    a, b, t = np.array([[[alpha]]]), np.array([[[beta]]]), np.array([[[T]]])
    out, s1, s2 = np.empty((1, 1, 1)), np.empty((1, 1, 1)), np.empty((1, 1, 1))
    _rho2_real_both(lams, a, b, t, out, s1, s2)
    # reference: the textbook branches in 50-digit decimal arithmetic on the same doubles
    from decimal import Decimal, localcontext

    worst, tol = 0.0, 0.0
    with localcontext() as ctx:
        ctx.prec = 50
        for lam in lams:
            p = Decimal(beta) * Decimal(T) * Decimal(lam)
            q = Decimal(alpha) * Decimal(T) * Decimal(T) * Decimal(lam)
            disc = p * p - 4 * q
            rho = (abs(p - 2) + disc.sqrt()) / 2 if disc >= 0 else (1 - p + q).sqrt()
            worst = max(worst, float(rho))
            # a double root is ill-conditioned: rounding δ in disc/4 moves it by up to √δ
            tol = max(tol, float((16 * Decimal(2.0**-52) * (p * p / 4 + q)).sqrt()))
    assert abs(np.sqrt(out[0, 0, 0]) - worst) <= tol + 1e-14 * (1 + worst)
    # (11) ∧ (13) at λ_max alone decide them for every λ in [λ_min, λ_max]
    both = theorem1_holds_real(
        (min(lams), max(lams)), a, b, t, np.empty((1, 1, 1), dtype=bool), (s1, s2, out > 0)
    )
    one = theorem1_holds_real(
        (max(lams),), a, b, t, np.empty((1, 1, 1), dtype=bool), (s1, s2, out > 0)
    )
    assert (
        bool(both[0, 0, 0])
        == bool(one[0, 0, 0])
        == bool(theorem1(np.array(lams), alpha, beta, T).holds)
    )


def _grid_kernel_masks(alpha, beta, T, pairs):
    """The grid kernel's float64 ρ and Theorem 1 verdict, point by point (the reference)."""
    from auvform.sweep import _rho2_real_both

    a, b, t = alpha[:, None, None], beta[None, :, None], T[None, None, :]
    shape = (alpha.size, beta.size, T.size)
    worst = np.zeros(shape)
    thm = np.ones(shape, dtype=bool)
    per = []
    for lo, hi in pairs:
        r, s1, s2 = np.empty(shape), np.empty(shape), np.empty(shape)
        _rho2_real_both((lo, hi), a, b, t, r, s1, s2)
        np.sqrt(r, out=r)
        th = theorem1_holds_real((hi,), a, b, t, np.empty(shape, dtype=bool), (s1, s2, r < -1))
        per.append((r.copy(), th.copy()))
        np.maximum(worst, r, out=worst)
        thm &= th
    return worst, thm, per


real_topologies = topologies(n_max=5, directed=False, reachable=True)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(real_topologies, min_size=1, max_size=2),
    st.integers(16, 40),
    st.integers(1, 12),
    st.integers(1, 4),
    st.sampled_from(["ascending", "descending", "shuffled", "duplicates", "boundary"]),
    st.integers(1, 40),
    st.sampled_from([0.0, 0.02, 0.1]),
    st.integers(0, 2**32 - 1),
)
def test_row_kernel_equals_grid_kernel(tops, na, nb, nt, order, top, margin, seed):
    """`auvform.sweeprows` (counts, masks, disagreements, best points) against the grid kernel
    on random grids: bit-identical, the feasibility mask included."""
    from dataclasses import replace

    from auvform.sweep import _spectra
    from auvform.sweeprows import feasible_mask

    n = {t.n for t in tops}
    assume(len(n) == 1)
    fleet = replace(load(EX2), followers=n.pop(), topologies=tuple(tops))
    spectra, reduced = _spectra(fleet.topologies)
    assume(reduced)
    rng = np.random.default_rng(seed)
    alpha = np.linspace(rng.uniform(1e-3, 0.5), rng.uniform(0.5, 4), na)
    alpha = {
        "ascending": alpha,
        "descending": alpha[::-1].copy(),
        "shuffled": rng.permutation(alpha),
        "duplicates": np.repeat(alpha[: (na + 1) // 2], 2)[:na],
        "boundary": alpha,
    }[order]
    beta = rng.uniform(1e-3, 4, nb)
    T = rng.uniform(0.01, 1.5, nt)
    if order == "boundary":  # α on the exact-arithmetic interval ends and a few ulps beside
        hi = max(float(s[-1].real) for s in spectra)
        ends = np.concatenate([beta / T[0], (2 * beta - 4 / (T[0] * hi)) / T[0]])
        ends = ends[ends > 0]
        near = [np.nextafter(ends, ends * s_) for s_ in (0, 2) for _ in range(1)]
        alpha = np.concatenate([ends, *near, np.nextafter(near[0], 0), alpha])[:na]
    grid = Grid(alpha, beta, T)
    pairs = [(float(s[0].real), float(s[-1].real)) for s in spectra]
    worst, thm, per = _grid_kernel_masks(alpha, beta, T, pairs)
    feas, th = feasible_mask(alpha, beta, T, pairs)
    np.testing.assert_array_equal(feas, worst < 1)
    np.testing.assert_array_equal(th, thm)
    disagree = sum(int(np.count_nonzero((t_ != (r < 1)) & (np.abs(r - 1) > 1e-6))) for r, t_ in per)
    from auvform.sweep import _rows_apply

    assert _rows_apply(grid, spectra, reduced, False, margin)  # the row kernel runs below
    # the kernels, ranked per sample (a ranking per second merges slices of these)
    fast = sweep(fleet, grid, top=top, margin=margin, keep_arrays=False, per_second=False)
    full = sweep(fleet, grid, top=top, margin=margin, keep_arrays=True, per_second=False)
    counts = (fast.feasible, fast.theorem_feasible, fast.disagreements)
    assert counts == (full.feasible, full.theorem_feasible, full.disagreements)
    assert counts == (int(feas.sum()), int(thm.sum()), disagree)
    # the best points: the same ρ values; the same points unless ρ ties at the cut
    assert [c.rho for c in fast.candidates] == [c.rho for c in full.candidates]
    vals = np.sort(worst[worst < 1 - margin])
    assert [c.rho for c in fast.candidates] == [float(v) for v in vals[:top]]
    if vals.size <= top or vals[top - 1] != vals[top]:
        assert set(fast.candidates) == set(full.candidates)
    # the rank of any value, counted without the array, as the kept float32 array counts it
    from auvform.sweep import rank_of

    assert full.rho is not None and fast.rho is None
    stored = np.unique(full.rho)
    for c in (*rng.choice(stored, size=min(6, stored.size)), 0.5, 0.999, 1.0):
        assert rank_of(fleet, fast, float(c)) == int(np.count_nonzero(full.rho < c)) + 1
    # ranked per second (each row at its own T: `sweeprows._best` with the key ρ^(1/T))
    ps = sweep(fleet, grid, top=top, margin=margin, keep_arrays=False, per_second=True)
    key = worst ** (1.0 / T[None, None, :])
    want = np.sort(key[worst < 1 - margin])[:top]
    np.testing.assert_allclose([c.per_second for c in ps.candidates], want, rtol=1e-12)


@given(
    st.lists(st.integers(0, 600), min_size=1, max_size=40),
    st.integers(1, 600),
    st.integers(0, 2**32 - 1),
)
def test_first_true_finds_every_boundary(firsts, top, seed):
    """The guess-and-bisect search returns the first true index whatever the guess."""
    from auvform.sweeprows import _first_true

    first = np.array(firsts)
    rng = np.random.default_rng(seed)
    cap = np.minimum(first + rng.integers(0, 5, first.size), top)
    guess = rng.integers(-3, top + 4, first.size)
    got = _first_true(lambda rows, idx: idx >= first[rows], guess, cap)
    np.testing.assert_array_equal(got, np.minimum(first, cap))


def _chain(tmp_path, n: int, delay: str) -> str:
    edges = [[i + 1, i] for i in range(1, n)] + [[i, i + 1] for i in range(1, n)]
    path = tmp_path / f"chain{n}.yaml"
    path.write_text(
        f"version: 1\nfollowers: {n}\ntopologies:\n  - leader: [1]\n    edges: {edges}\n"
        f"gains: {{alpha: 0.068, beta: 0.272, T: 0.2}}\ndelay: {delay}\n"
    )
    return str(path)


def test_a_sweep_beyond_the_work_bound_is_refused_before_it_starts(tmp_path):
    from auvform.sweep import MAX_SWEEP_WORK, grid_work

    fleet = load(_chain(tmp_path, 20, "{min: 0, max: 6, varying: true}"))
    assert grid_work(fleet, 4800, fleet.delay) > MAX_SWEEP_WORK
    out = runner.invoke(app, ["sweep", _chain(tmp_path, 20, "{min: 0, max: 6, varying: true}")])
    assert out.exit_code == 2
    assert "--alpha/--beta/--T/--delay" in out.stderr and "work units" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    # the same fleet on a grid 100 times smaller is within the bound
    assert grid_work(fleet, 48, fleet.delay) <= MAX_SWEEP_WORK


def test_grid_work_counts_families_and_components(tmp_path):
    from auvform.sweep import grid_work

    # a directed chain: singletons of size d + 2; an undirected pair with K = I·2: two families
    directed = load(_chain(tmp_path, 3, "{min: 2, max: 2}").replace("chain3", "chain3"))
    fleet = directed.with_delay(Delay(2, 2))
    per = grid_work(fleet, 1, fleet.delay)
    assert per == pytest.approx(10.0 * (3 * 4) ** 3)  # one SCC of 3 (K = diag(2, 2, 1))


def test_cli_sweep_without_outputs_skips_the_arrays_and_says_the_same(tmp_path, monkeypatch):
    """No --out/--plot: the row kernel and `rank_of` replace the ρ arrays; the document is the
    one the arrays give (timings aside), the file's rank included."""
    import auvform.sweep as S

    kept: list[bool] = []
    real = S.sweep

    def spy(*args, **kwargs):
        r = real(*args, **kwargs)
        if r.points > 1:  # the grid, not the file's own one-point sweep
            kept.append(r.rho is not None)
        return r

    monkeypatch.setattr(S, "sweep", spy)
    cfg = str(CONFIGS / "paper-example-1.yaml")
    plain = runner.invoke(app, ["sweep", cfg, "--format", "json", "--no-certify"])
    out = tmp_path / "grid.npz"
    with_out = runner.invoke(
        app, ["sweep", cfg, "--format", "json", "--no-certify", "--out", str(out)]
    )
    assert plain.exit_code == 0 and with_out.exit_code == 0
    assert kept == [False, True]
    a, b = json.loads(plain.stdout), json.loads(with_out.stdout)
    assert "rank" in a["file_gains"] and a == b


def test_a_grid_over_several_T_is_ranked_per_second():
    """Issue 26: ρ per sample compares samples of different length; with several T the ranking
    is by decay per second ρ^(1/T), exactly (each slice swept, the slices' best merged)."""
    fleet = load(CONFIGS / "paper-example-2.yaml")
    grid = Grid(np.linspace(0.05, 1, 12), np.linspace(0.1, 2, 12), np.array([0.1, 0.25, 0.4]))
    r = sweep(fleet, grid, top=500)
    assert r.per_second and "per second" in r.ranking
    keys = [c.per_second for c in r.candidates]
    assert keys == sorted(keys) and len(keys) == r.feasible  # every feasible point kept here
    assert r.rho is not None
    brute = np.sort((r.rho ** (1 / grid.T[None, None, :]))[r.rho < 1].ravel())
    np.testing.assert_allclose(keys, brute, rtol=1e-6)
    per_sample = sweep(fleet, grid, top=500, per_second=False)
    assert per_sample.feasible == r.feasible and not per_sample.per_second
    assert per_sample.candidates[0] != r.candidates[0]  # the rankings differ on this grid
    # the file's rank agrees with and without the arrays (row kernel), counted per second
    from auvform.sweep import rank_of

    lean = sweep(fleet, grid, top=5, arrays_needed=False)
    g = fleet.gains
    rho = float(
        sweep(fleet, Grid(*(np.array([x]) for x in (g.alpha, g.beta, g.T))), top=1).rho.ravel()[0]
    )
    assert rank_of(fleet, r, rho, g.T) == rank_of(fleet, lean, rho, g.T)
    assert rank_of(fleet, r, rho, g.T) == 1 + int(np.count_nonzero(
        r.rho ** (1 / grid.T[None, None, :]) < rho ** (1 / g.T)))  # fmt: skip


def test_sweep_says_how_it_ranks():
    r = runner.invoke(app, ["sweep", str(CONFIGS / "paper-example-2.yaml"), "--alpha", "0.1:1:5",
                            "--beta", "0.5:2:5", "--T", "0.1:0.3:3", "--no-certify"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "ranked by worst-case decay per second ρ^(1/T)" in r.stdout and "ρ^(1/T)" in r.stdout
