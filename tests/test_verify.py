"""The independent verifier: its mode builder against spectra's, exact and rigorous PD tests,
Schur–Cohn, and certificates that must fail (lowered γ, edited P, changed gain, thin coverage)."""

from __future__ import annotations

import dataclasses
from fractions import Fraction
from types import SimpleNamespace

import flint
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import example, given, settings
from hypothesis import strategies as st

import auvform.verify as V
from auvform.certificate import (
    Certificate,
    CertificateError,
    CertificateRecord,
    FleetData,
    ModeRef,
    RationalMatrix,
    TopologyData,
    decimal_text,
    dumps,
    fleet_data,
    fleet_hash,
    loads,
    read,
)
from auvform.config import load
from auvform.exact import schur_stable as exact_py_schur_stable
from auvform.spectra import closed_loop_matrix, reduced_delay_matrix
from auvform.topology import Topology

from .conftest import CONFIGS, EX2, ROOT, topologies

CERTS = ROOT / "certs"
EX = ROOT / "examples"


def _data(top: Topology, alpha: float, beta: float, T: float, delay=None, dwell=None) -> FleetData:
    return FleetData(
        followers=top.n,
        topologies=(
            TopologyData(
                top.name,
                tuple(int(x) for x in top.leader_links),
                tuple(tuple(int(x) for x in r) for r in top.adjacency),
            ),
        ),
        alpha=Fraction(repr(alpha)),
        beta=Fraction(repr(beta)),
        T=Fraction(repr(T)),
        delay=delay,
        dwell=dwell,
    )


def _fractions(M) -> list[list[Fraction]]:
    return [[Fraction(int(x.p), int(x.q)) for x in row] for row in M.table()]


decimals = st.integers(1, 2000).map(lambda k: k / 1000)


# --------------------------------------------------------------------------- the two builders


@given(
    topologies(n_max=4),
    decimals,
    decimals,
    st.integers(1, 500).map(lambda k: k / 1000),
    st.integers(0, 3),
    st.data(),
)
def test_mode_builder_agrees_with_spectra_exactly(top, alpha, beta, T, d_max, data):
    d = data.draw(st.integers(0, d_max))
    fd = _data(top, alpha, beta, T, delay=(0, d_max, True))
    mine = _fractions(V.mode_matrix(fd, top.name, d, d_max))
    theirs = reduced_delay_matrix(top, alpha, beta, T, d, d_max, exact=True).tolist()
    assert mine == theirs


@given(topologies(n_max=5), decimals, decimals, st.integers(1, 500).map(lambda k: k / 1000))
def test_delay_free_mode_is_P_of_10(top, alpha, beta, T):
    fd = _data(top, alpha, beta, T)
    mine = np.array(_fractions(V.mode_matrix(fd, top.name, None, None)), dtype=float)
    np.testing.assert_allclose(mine, closed_loop_matrix(top.M, alpha, beta, T), atol=1e-12)
    exact = reduced_delay_matrix(top, alpha, beta, T, 0, 0, exact=True).tolist()
    assert _fractions(V.mode_matrix(fd, top.name, None, None)) == exact


# --------------------------------------------------------------------------- positive definiteness


def _qmat(rows) -> flint.fmpq_mat:
    return flint.fmpq_mat(
        [[flint.fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in r] for r in rows]
    )


sym_ints = st.integers(1, 6).flatmap(
    lambda n: st.lists(st.integers(-4, 4), min_size=n * n, max_size=n * n).map(
        lambda v: np.array(v).reshape(n, n) + np.array(v).reshape(n, n).T
    )
)


@given(sym_ints, st.integers(-3, 12))
def test_exact_pd_agrees_with_eigenvalues(M, shift):
    S = M + shift * np.eye(M.shape[0], dtype=int)
    ok, k, piv = V.exact_positive_definite(_qmat(S.tolist()))
    lam = np.linalg.eigvalsh(S.astype(float))[0]
    if abs(lam) > 1e-9:
        assert ok == (lam > 0)
    assert V._ldl_pivots(_qmat(S.tolist()))[0] == ok
    if not ok:
        assert k is not None and piv is not None and piv <= 0


@pytest.mark.parametrize(
    "rows",
    [[[0, 1], [1, 0]], [[0, 0], [0, 1]], [[1, 1], [1, 1]], [[1, 2, 0], [2, 4, 0], [0, 0, 1]]],
)
def test_exact_pd_rejects_singular_leading_minors(rows):
    assert not V.exact_positive_definite(_qmat(rows))[0]


@given(sym_ints, st.integers(-40, 40))
def test_rigorous_float_pd_never_claims_what_exact_denies(M, e):
    """S = MᵀM − 2^e... close to singular: the float test may say no, never a false yes."""
    n = M.shape[0]
    G = M.T @ M
    eps = Fraction(e, 2**50)  # a tiny shift either way across the boundary
    P = _qmat(
        [[Fraction(int(G[i, j])) + (eps if i == j else 0) for j in range(n)] for i in range(n)]
    )
    Z = flint.fmpq_mat(n, n)
    ok_float, lower = V.float_positive_definite(Fraction(1), P, Z, Z)
    ok_exact = V.exact_positive_definite(P)[0]
    assert not (ok_float and not ok_exact)
    if ok_float:
        assert lower > 0


def test_rigorous_float_pd_proves_well_conditioned():
    rng = np.random.default_rng(1)
    X = rng.integers(-3, 4, size=(30, 30))
    P = _qmat((X.T @ X + 30 * np.eye(30, dtype=int)).tolist())
    Z = flint.fmpq_mat(30, 30)
    assert V.float_positive_definite(Fraction(1), P, Z, Z)[0]


# --------------------------------------------------------------------------- Schur–Cohn


@given(st.lists(st.tuples(st.floats(-1.5, 1.5), st.floats(0, 1.5)), min_size=1, max_size=4))
def test_schur_cohn_matches_roots(pairs):
    roots = []
    for re, im in pairs:  # real polynomials: conjugate pairs or real roots
        re, im = Fraction(re).limit_denominator(64), Fraction(im).limit_denominator(64)
        roots += [complex(re, im), complex(re, -im)] if im else [complex(re)]
    coeffs = np.poly(roots).real  # highest first
    frac = [Fraction(c).limit_denominator(1 << 20) for c in coeffs]
    rho = max(abs(np.roots([float(c) for c in frac])))
    stable = V.schur_stable(frac[::-1])
    assert stable == exact_py_schur_stable(frac)
    if abs(rho - 1) > 1e-6:
        assert stable == (rho < 1)
    # with a radius: roots in |z| < r
    r = Fraction(3, 2)
    if abs(rho - 1.5) > 1e-6:
        assert V.schur_stable(frac[::-1], r) == (rho < 1.5)


# --------------------------------------------------------------------------- Example 3


@pytest.fixture(scope="module")
def ex3() -> Certificate:
    return read(CERTS / "paper-example-3.cert.json")


@pytest.fixture(scope="module")
def ex3_fleet() -> FleetData:
    return fleet_data(load(CONFIGS / "paper-example-3.yaml"))


def test_example_3_verifies_exactly(ex3, ex3_fleet):
    v = V.verify_certificate(ex3, ex3_fleet)
    assert v.verified and v.hash_matches and v.method == "exact", v.problems
    assert v.rate is not None and v.rate < 1
    assert [c.description for c, _ in v.claims] == ["time-varying delay 1..4 on degraded"]
    # every d in 1..4 and P itself
    assert len(v.records[0].checks) == 5 and all(c.holds for c in v.records[0].checks)


def test_example_3_verifies_by_rigorous_floating_point(ex3, monkeypatch):
    monkeypatch.setattr(V, "EXACT_MAX_DIMENSION", 0)
    v = V.verify_certificate(ex3)
    assert v.verified and v.method == "interval", v.problems


def _with_record(cert: Certificate, **changes) -> Certificate:
    return dataclasses.replace(cert, records=(dataclasses.replace(cert.records[0], **changes),))


@pytest.mark.parametrize("exact", [True, False])
def test_lowered_gamma_fails_and_names_the_mode(ex3, monkeypatch, exact):
    if not exact:
        monkeypatch.setattr(V, "EXACT_MAX_DIMENSION", 0)
    g = ex3.records[0].gammas[0]
    v = V.verify_certificate(_with_record(ex3, gammas=(g - Fraction(1, 1000),)))
    assert not v.verified
    assert any("degraded@d=" in p and "exceeds the stated" in p for p in v.problems)
    assert any("nothing in the certificate proves" in p for p in v.problems)


def test_gamma_just_above_the_proof_still_verifies_and_just_below_fails(ex3):
    """The verifier decides at the true ‖A‖_P, not at a tolerance: bisect it to 1e-6."""
    P = ex3.records[0].matrices[0].to_float()
    L = np.linalg.cholesky(P)
    est = 0.0
    for m in ex3.records[0].modes:
        A = np.array(_fractions(V.mode_matrix(ex3.fleet, m.topology, m.delay, 4)), dtype=float)
        G = sla.solve_triangular(L, (L.T @ A).T, lower=True).T
        est = max(est, float(np.linalg.norm(G, 2)))
    above = Fraction(est) + Fraction(1, 10**6)
    below = Fraction(est) - Fraction(1, 10**6)
    assert V.verify_certificate(_with_record(ex3, gammas=(above,))).verified
    assert not V.verify_certificate(_with_record(ex3, gammas=(below,))).verified


def test_edited_P_fails_on_the_modes(ex3):
    """Raise one diagonal entry of P by 10⁻³ (of max |P| = 1): still positive definite (P plus
    a semidefinite term), but V = xᵀPx no longer decreases along the modes."""
    M = ex3.records[0].matrices[0]
    rows = [list(r) for r in M.rows]
    rows[0][0] += M.denominator // 1000
    bad = _with_record(ex3, matrices=(RationalMatrix(M.denominator, tuple(map(tuple, rows))),))
    v = V.verify_certificate(bad)
    assert not v.verified
    checks = v.records[0].checks
    assert checks[0].condition == "P ≻ 0" and checks[0].holds  # P itself is fine
    failing = [c.label for c in checks if not c.holds]
    assert failing and all(lab.startswith("degraded@d=") for lab in failing)


def test_changed_gain_fails_by_hash_and_by_the_mathematics(ex3, ex3_fleet):
    changed = dataclasses.replace(ex3_fleet, alpha=Fraction("0.07"))
    v = V.verify_certificate(ex3, changed)
    assert not v.verified and not v.hash_matches and "different fleet" in v.problems[0]
    v = V.verify_certificate(ex3, changed, check_hash=False)
    assert not v.verified and any("exceeds the stated" in p for p in v.problems)


def test_formatting_of_the_fleet_does_not_change_the_hash(ex3, write):
    text = (CONFIGS / "paper-example-3.yaml").read_text()
    text = "# a new comment\n" + text.replace("alpha: 0.068", "alpha: 6.80e-2")
    fleet = load(write(text))
    assert fleet_hash(fleet_data(fleet)) == ex3.fleet_hash
    assert V.verify_certificate(ex3, fleet_data(fleet)).verified


def test_edited_embedded_fleet_data_is_caught(ex3):
    tampered = dataclasses.replace(ex3, fleet=dataclasses.replace(ex3.fleet, T=Fraction("0.21")))
    v = V.verify_certificate(tampered)
    assert not v.verified and "does not match its fleet_hash" in v.problems[0]


def test_per_mode_proofs_do_not_cover_a_varying_delay(ex3):
    """Four Lyapunov functions, one per delay, prove nothing about switching among them."""
    P = ex3.records[0].matrices[0]
    rec = CertificateRecord(
        "per-mode", ex3.records[0].modes, 4, (ex3.records[0].gammas[0],) * 4, (P,) * 4
    )
    v = V.verify_certificate(dataclasses.replace(ex3, records=(rec,)))
    assert v.records[0].verified  # each inequality holds...
    assert not v.verified  # ...but the claim is about every delay sequence
    assert v.problems == ("nothing in the certificate proves time-varying delay 1..4 on degraded",)


def test_exact_schur_record(ex3_fleet):
    """Constant delay on one topology: an exact Schur test per delay covers each claim."""
    data = dataclasses.replace(ex3_fleet, delay=(1, 4, False))
    modes = tuple(ModeRef("degraded", d) for d in range(1, 5))
    cert = Certificate(data, fleet_hash(data), (CertificateRecord("exact-schur", modes, 4, ()),))
    v = V.verify_certificate(cert)
    assert v.verified and len(v.claims) == 4
    # a radius below ρ(Φ_4) = 0.99346 fails for d = 4 only
    tight = Certificate(
        data,
        fleet_hash(data),
        (CertificateRecord("exact-schur", modes, 4, (Fraction("0.9933"),)),),
    )
    v = V.verify_certificate(tight)
    assert not v.verified
    assert [c.label for c in v.records[0].checks if not c.holds] == ["degraded@d=4"]


def test_exact_schur_rejects_an_unstable_mode(ex3_fleet):
    data = dataclasses.replace(
        ex3_fleet,
        delay=(1, 4, False),
        alpha=Fraction("0.1728"),
        beta=Fraction("1.4487"),
        T=Fraction("0.5"),
    )
    modes = tuple(ModeRef("degraded", d) for d in range(1, 5))
    v = V.verify_certificate(
        Certificate(data, fleet_hash(data), (CertificateRecord("exact-schur", modes, 4, ()),))
    )
    # design notes §3: ρ(Φ_3) = 1.0194, ρ(Φ_4) = 1.0155
    assert [c.label for c in v.records[0].checks if not c.holds] == ["degraded@d=3", "degraded@d=4"]


def test_unknown_topology_and_wrong_dimension(ex3):
    rec = dataclasses.replace(ex3.records[0], modes=(ModeRef("nope", 1),))
    v = V.verify_certificate(dataclasses.replace(ex3, records=(rec,)))
    assert not v.verified and "which the fleet does not have" in v.problems[0]
    rec = dataclasses.replace(ex3.records[0], d_max=3, modes=ex3.records[0].modes[:3])
    v = V.verify_certificate(dataclasses.replace(ex3, records=(rec,)))
    assert not v.verified and "the modes are 20×20" in v.problems[0]


# --------------------------------------------------------------------------- dwell


def _dwell_certificate(data: FleetData, tau: int) -> tuple[Certificate, float]:
    """Per-topology Lyapunov functions and the smallest γ they prove for dwell τ (floats)."""
    names = [t.name for t in data.topologies]
    As = [np.array(_fractions(V.mode_matrix(data, t, None, None)), dtype=float) for t in names]
    Ps = []
    for A in As:
        r = max(abs(np.linalg.eigvals(A)))
        s = r + 0.3 * (1 - r)
        Ps.append(sla.solve_discrete_lyapunov((A / s).T, np.eye(A.shape[0])))
    scale = max(float(np.abs(P).max()) for P in Ps)
    Rs = tuple(RationalMatrix.from_floats(P, scale) for P in Ps)
    Pf = [R.to_float() for R in Rs]
    g = 0.0
    for i, A in enumerate(As):
        g = max(g, float(sla.eigh(A.T @ Pf[i] @ A, Pf[i], eigvals_only=True)[-1]) ** 0.5)
        Ak = np.linalg.matrix_power(A, tau)
        for j in range(len(As)):
            if j != i:
                mu = float(sla.eigh(Ak.T @ Pf[j] @ Ak, Pf[i], eigvals_only=True)[-1])
                g = max(g, mu ** (1 / (2 * tau)))
    modes = tuple(ModeRef(t, None) for t in names)
    gam = Fraction(g) + Fraction(1, 10**6)
    rec = CertificateRecord("dwell", modes, None, (gam,), Rs, tau)
    return Certificate(data, fleet_hash(data), (rec,)), g


def test_dwell_certificate_verifies_and_its_limits():
    data = fleet_data(load(EX / "switching-with-dwell.yaml"))  # dwell 40, arbitrary diverges
    cert, g = _dwell_certificate(data, 40)
    assert g < 1
    v = V.verify_certificate(cert)
    assert v.verified, v.problems
    assert v.claims[0][0].description == "switching among 2 topologies, dwell ≥ 40"
    # the same certificate says nothing about a fleet that switches faster (hash bypassed)
    faster = dataclasses.replace(data, dwell=20)
    v = V.verify_certificate(cert, faster, check_hash=False)
    assert not v.verified and "nothing in the certificate proves" in v.problems[-1]
    # ... nor about arbitrary switching
    v = V.verify_certificate(cert, dataclasses.replace(data, dwell=None), check_hash=False)
    assert not v.verified
    # a stated γ below what the switch inequalities allow fails on a switch
    low = dataclasses.replace(
        cert,
        records=(dataclasses.replace(cert.records[0], gammas=(Fraction(g) - Fraction(1, 10**5),)),),
    )
    v = V.verify_certificate(low)
    assert not v.verified and any("→" in p or "γ²P" in p for p in v.problems)


def test_dwell_too_short_cannot_be_proven():
    """At dwell 1 the modes switch arbitrarily; the known witness (design notes §4) diverges, so
    no γ < 1 passes: the switch inequality must fail."""
    data = fleet_data(load(EX / "switching-with-dwell.yaml"))
    cert, g = _dwell_certificate(data, 1)
    assert g > 1
    rec = dataclasses.replace(cert.records[0], gammas=(Fraction("0.999"),))
    v = V.verify_certificate(
        dataclasses.replace(cert, records=(rec,)),
        dataclasses.replace(data, dwell=1),
        check_hash=False,
    )
    assert not v.verified
    assert any("after 1 samples" in c.label for c in v.records[0].checks if not c.holds)


# --------------------------------------------------------------------------- rejections


@pytest.fixture(scope="module")
def witnesses(tmp_path_factory):
    """Witness certificates of the rejected examples, through certify and the adapter."""
    from auvform.certbuild import certificate_from_result
    from auvform.certification import CertifyOptions, certify

    out = {}
    for stem in ("theorem2-counterexample", "unreachable"):  # fast to certify
        fleet = load(EX / f"{stem}.yaml")
        result = certify(fleet, CertifyOptions(simulate=False))
        assert result.verdict == "rejected"
        out[stem] = certificate_from_result(result, fleet)
    # the switching witness of design notes §4 (certify takes seconds to find it), through the
    # same adapter: ring ×5, star ×2 grows ×1.00815 per step
    fleet = load(EX / "switching-counterexample.yaml")
    fake = SimpleNamespace(
        verdict="rejected",
        witness={"kind": "switching", "sequence": ["ring"] * 5 + ["star"] * 2, "growth": 1.00815},
    )
    out["switching-counterexample"] = certificate_from_result(fake, fleet)
    return out


@pytest.mark.parametrize(
    "stem", ["switching-counterexample", "theorem2-counterexample", "unreachable"]
)
def test_witnesses_verify_exactly(witnesses, stem):
    v = V.verify_certificate(witnesses[stem])
    assert v.verified and v.verdict == "rejected" and v.method == "exact", v.problems
    assert v.rate is not None and v.rate >= 1


def test_theorem2_witness_is_the_constant_delay_3(witnesses):
    """Design notes §3: ρ(Φ_3) = 1.0194 for α = 0.1728, β = 1.4487, T = 0.5."""
    cert = witnesses["theorem2-counterexample"]
    assert [m.delay for m in cert.records[0].modes] == [3]
    assert Fraction("1.0193") < cert.records[0].gammas[0] <= Fraction("1.0195")


def test_overstated_growth_fails(witnesses):
    cert = witnesses["switching-counterexample"]
    g = cert.records[0].gammas[0]
    v = V.verify_certificate(_with_record(cert, gammas=(g + Fraction(1, 10**4),)))
    assert not v.verified and "is below the stated growth" in v.problems[0]


def test_unreachable_record_proves_the_eigenvalue_one(witnesses):
    """An unreachable fleet is rejected by its own record kind: the missing path and
    det(A − I) = 0, exactly; the same record against a fleet where everyone reaches the leader
    is not verified."""
    unreachable = witnesses["unreachable"]
    rec = unreachable.records[0]
    assert rec.kind == "unreachable" and rec.gammas == () and unreachable.rate == 1
    v = V.verify_certificate(unreachable)
    assert v.verified and v.verdict == "rejected"
    assert "never decays" in "\n".join(V.result_lines(v))
    t = unreachable.fleet.topologies[0]
    linked = dataclasses.replace(t, leader_links=(1,) * len(t.leader_links))
    healthy = dataclasses.replace(unreachable.fleet, topologies=(linked,))
    v = V.verify_certificate(unreachable, healthy, check_hash=False)
    assert not v.verified and "every follower has a path to the leader" in v.problems[0]


@pytest.mark.parametrize("growth", ["1", "0.5", "0.9999999", "1/2"])
def test_witness_growth_must_exceed_one(witnesses, growth):
    """A witness record claiming a growth of at most 1 per step proves nothing: refused when
    read, and not verified when built in Python (issue 23: a 0.5 claim was accepted)."""
    cert = witnesses["switching-counterexample"]
    text = dumps(cert).replace(f'"{decimal_text(cert.records[0].gammas[0])}"', f'"{growth}"')
    with pytest.raises(CertificateError, match="growth above 1"):
        loads(text)
    v = V.verify_certificate(_with_record(cert, gammas=(Fraction(growth),)))
    assert not v.verified and any("growth above 1" in p for p in v.problems)


def test_witness_must_respect_the_dwell(witnesses):
    """The destabilizing sequence (ring ×5, star ×2) is no signal for a fleet that dwells 40."""
    cert = witnesses["switching-counterexample"]
    dwell_fleet = fleet_data(load(EX / "switching-with-dwell.yaml"))
    assert dwell_fleet.topologies == cert.fleet.topologies and dwell_fleet.alpha == cert.fleet.alpha
    v = V.verify_certificate(cert, dwell_fleet, check_hash=False)
    assert v.records[0].verified  # the growth is real...
    assert not v.verified  # ...but not for switching this slow
    assert v.problems == ("the witness sequence is not a switching signal this fleet allows",)
    # a dwell of 2 admits runs of 5 and 2
    v = V.verify_certificate(cert, dataclasses.replace(dwell_fleet, dwell=2), check_hash=False)
    assert v.verified and v.verdict == "rejected"


@given(st.lists(st.sampled_from("ab"), min_size=1, max_size=12), st.integers(1, 6))
def test_admissible_runs_match_a_direct_count(seq, dwell):
    rec = CertificateRecord("witness", tuple(ModeRef(t, None) for t in seq), None, (Fraction(1),))
    claim = V.Claim("c", (ModeRef("a", None), ModeRef("b", None)), "dwell", dwell)
    # direct: every maximal cyclic run of the doubled sequence, excluding a single-topology cycle
    if len(set(seq)) == 1:
        expected = True
    else:
        runs, k = [], len(seq)
        for i in range(k):
            if seq[i] != seq[i - 1]:
                j = 0
                while seq[(i + j) % k] == seq[i]:
                    j += 1
                runs.append(j)
        expected = min(runs) >= dwell
    assert V._admits(rec, claim) == expected


# --------------------------------------------------------------------------- solver vs verifier


@given(
    topologies(n_max=3, reachable=True),
    st.integers(5, 60).map(lambda k: k / 100),
    st.integers(20, 150).map(lambda k: k / 100),
    st.integers(5, 40).map(lambda k: k / 100),
    st.sampled_from([None, (1, 2, False)]),
)
@example(EX2, 0.25, 0.92, 0.2, None)  # certified (Example 2)
@example(EX2, 0.6, 0.2, 0.4, None)  # rejected: β < αT
@example(EX2, 0.1728, 1.4487, 0.5, (1, 4, False))  # rejected at d = 3 (design notes §3)
@settings(max_examples=12)
def test_every_certify_verdict_gets_a_certificate_that_verifies(top, alpha, beta, T, delay):
    """Random one-topology fleets: whatever certify decides, its certificate (Lyapunov, exact
    Schur or witness) verifies independently, and says the same thing."""
    from auvform.certbuild import certificate_from_result
    from auvform.certification import CertifyOptions, certify
    from auvform.config import Delay, FleetConfig, Gains

    fleet = FleetConfig(
        path="random.yaml",
        name="random",
        followers=top.n,
        topologies=(top,),
        gains=Gains(alpha, beta, T),
        delay=None if delay is None else Delay(*delay),
    )
    result = certify(fleet, CertifyOptions(simulate=False))
    cert = certificate_from_result(result, fleet)
    expected = {0.25: "certified", 0.6: "rejected", 0.1728: "rejected"}
    if top is EX2 and alpha in expected:
        assert result.verdict == expected[alpha]
    if result.verdict not in ("certified", "rejected"):
        assert cert is None
        return
    assert cert is not None and cert.verdict == result.verdict
    v = V.verify_certificate(cert, fleet_data(fleet))
    assert v.verified, (result.verdict, result.message, v.problems)


@given(
    topologies(n_max=3),
    decimals,
    decimals,
    st.integers(1, 500).map(lambda k: k / 1000),
    st.sampled_from([None, 0, 1, 2]),
)
def test_exact_schur_record_agrees_with_the_spectral_radius(top, alpha, beta, T, d):
    """Oracle: ρ from auvform.spectra (floating point), away from the unit circle."""
    from auvform.spectra import spectral_radius

    delay = None if d is None else (d, d, False)
    data = _data(top, alpha, beta, T, delay=delay)
    rec = CertificateRecord("exact-schur", (ModeRef(top.name, d),), d, ())
    v = V.verify_certificate(Certificate(data, fleet_hash(data), (rec,)))
    if d is None:
        rho = spectral_radius(closed_loop_matrix(top.M, alpha, beta, T))
    else:
        rho = spectral_radius(reduced_delay_matrix(top, alpha, beta, T, d, d))
    if abs(rho - 1) > 1e-6:
        assert v.verified == (rho < 1)


def test_large_modes_switch_to_the_rigorous_floating_point_test():
    """8 followers, constant delay 7: 72×72 reduced modes, above the exact limit."""
    top = Topology.from_edges("chain", 8, [1], [(i + 1, i) for i in range(1, 8)])
    data = _data(top, 0.05, 0.5, 0.1, delay=(7, 7, False))
    A = np.array(_fractions(V.mode_matrix(data, "chain", 7, 7)), dtype=float)
    assert A.shape == (72, 72) and 72 > V.EXACT_MAX_DIMENSION
    rho = max(abs(np.linalg.eigvals(A)))
    assert rho < 1
    r = rho + 0.5 * (1 - rho)
    X = sla.solve_discrete_lyapunov((A / r).T, np.eye(72))
    P = RationalMatrix.from_floats(X, float(np.abs(X).max()))
    Pf = P.to_float()
    est = float(sla.eigh(A.T @ Pf @ A, Pf, eigvals_only=True)[-1]) ** 0.5
    mode = (ModeRef("chain", 7),)
    ok = CertificateRecord("per-mode", mode, 7, (Fraction(est) + Fraction(1, 10**4),), (P,))
    v = V.verify_certificate(Certificate(data, fleet_hash(data), (ok,)))
    assert v.verified and v.method == "interval", v.problems
    bad = dataclasses.replace(ok, gammas=(Fraction(est) - Fraction(1, 10**4),))
    v = V.verify_certificate(Certificate(data, fleet_hash(data), (bad,)))
    assert not v.verified and "chain@d=7" in v.problems[0]


def test_the_verifier_imports_nothing_of_the_solver():
    """Independence is structural: auvform/verify.py reads the certificate format and builds its
    own modes (its exact and rigorous tests in auvform/exactcheck.py); neither ever imports the
    solver, the spectra or scipy."""
    import ast

    def imports_of(name: str) -> set[str]:
        tree = ast.parse((ROOT / "auvform" / name).read_text(encoding="utf-8"))
        imported = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                imported |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                imported.add(node.module or "")
        return imported

    forbidden = {
        "auvform.spectra",
        "auvform.switching",
        "auvform.certify",
        "auvform.certification",
        "auvform.exact",
        "auvform.theorems",
        "auvform.topology",
        "auvform.sweep",
        "scipy",
        "scipy.linalg",
        "cvxpy",
    }
    own = {
        "verify.py": {
            "auvform.certificate",
            "auvform.exactcheck",
            "auvform.pathcert",
            "auvform.verifysparse",
        },
        "exactcheck.py": {"auvform.certificate"},
    }
    for name, allowed in own.items():
        imported = imports_of(name)
        assert imported & forbidden == set(), name
        assert {m for m in imported if m.startswith("auvform")} == allowed, name
    # the path-dependent record's inequalities come from a pure-Python module
    tree = ast.parse((ROOT / "auvform" / "pathcert.py").read_text(encoding="utf-8"))
    used = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names} | {
        n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
    }
    assert used <= {"__future__", "collections.abc", "dataclasses", "fractions", "typing"}


def test_the_structural_verifier_imports_nothing_of_the_solver():
    """auvform/verifysparse.py (enclosures, components, block witnesses) recomputes the graph's
    structure itself: it imports the certificate format only, never the sparse solver
    (auvform.large, sparseeig, largeblocks, structure); scipy serves it graph searches, the
    reverse Cuthill–McKee order and LAPACK's banded Cholesky (docs/certificates.md §4)."""
    import ast

    tree = ast.parse((ROOT / "auvform" / "verifysparse.py").read_text(encoding="utf-8"))
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add(node.module or "")
    assert {m for m in imported if m.startswith("auvform")} == {
        "auvform.certificate",
        "auvform.sparsecert",
    }
    assert {m for m in imported if m.startswith("scipy")} <= {
        "scipy.sparse",
        "scipy.sparse.csgraph",
        "scipy.linalg",
    }


def test_the_smallest_breaking_edit_names_the_mode(ex3):
    """Raise P's first diagonal entry by doubling steps until the certificate breaks: P stays
    positive definite, and the first modes to fail are named with their excess."""
    M = ex3.records[0].matrices[0]
    step = M.denominator // 10**9
    for _ in range(40):
        rows = [list(r) for r in M.rows]
        rows[0][0] += step
        edited = RationalMatrix(M.denominator, tuple(map(tuple, rows)))
        v = V.verify_certificate(_with_record(ex3, matrices=(edited,)))
        if not v.verified:
            break
        step *= 2
    assert not v.verified
    checks = v.records[0].checks
    assert checks[0].holds  # P ≻ 0
    failing = [c for c in checks if not c.holds]
    assert failing and len(failing) < len(checks) - 1  # some modes still decrease
    for c in failing:
        assert any(p.startswith(f"record 0 (quadratic): {c.label}: γ²P") for p in v.problems)


@given(sym_ints)
def test_fflu_diagonal_is_the_leading_principal_minors(M):
    """What exact_positive_definite relies on, checked against determinants."""
    Z = flint.fmpz_mat(M.tolist())
    Pm, _L, _D, U = Z.fflu()
    if not Pm.is_one():
        return  # a row exchange: exact_positive_definite falls back to elimination
    for k in range(M.shape[0]):
        minor = flint.fmpz_mat(M[: k + 1, : k + 1].tolist()).det()
        assert U[k, k] == minor


@given(
    topologies(n_max=3),
    decimals,
    decimals,
    st.integers(1, 500).map(lambda k: k / 1000),
    st.integers(0, 3),
    st.data(),
)
def test_reduced_modes_intertwine_with_the_full_loop(top, alpha, beta, T, d_max, data):
    """Φ_d V = V R_d (docs/certificates.md §3), with Φ_d the full lifted loop of (17) and R_d
    from the verifier's own builder: stability and witnesses transfer between the lifts."""
    from auvform.spectra import lifted_delay_matrix, reduced_basis

    d = data.draw(st.integers(0, d_max))
    fd = _data(top, alpha, beta, T, delay=(0, d_max, True))
    R = np.array(_fractions(V.mode_matrix(fd, top.name, d, d_max)), dtype=float)
    Phi = lifted_delay_matrix(top, alpha, beta, T, d, d_max)
    Vb = reduced_basis(top.n, T, d_max)
    np.testing.assert_allclose(Phi @ Vb, Vb @ R, atol=1e-9 * max(1.0, float(np.abs(Vb).max())))


@pytest.fixture(scope="module")
def scaled_certificate():
    """A block-assembled certificate (P = D P̂ D) of a small switched fleet with delay: a tree
    and a chain, each follower hearing an earlier one, so every mode is block triangular."""
    from auvform.blockcert import block_certificate
    from auvform.certbuild import certificate_from_result
    from auvform.certification import CertificateEvidence, CertifyResult, ModeRef
    from auvform.certification.modes import Gains3, build_modes
    from auvform.config import loads

    fleet = loads(
        "version: 1\nfollowers: 4\ntopologies:\n"
        "  - {name: tree, leader: [1], edges: [[2, 1], [3, 1], [4, 2]]}\n"
        "  - {name: chain, leader: [1], edges: [[2, 1], [3, 2], [4, 3]]}\n"
        "gains: {alpha: 0.068, beta: 0.272, T: 0.2}\ndelay: {min: 0, max: 2, varying: true}\n"
    )
    modes = build_modes(fleet, Gains3(0.068, 0.272, 0.2))
    cert = block_certificate([m.matrix for m in modes])
    assert cert is not None and cert.scale is not None and cert.gamma < 1
    ev = CertificateEvidence(
        "all",
        "quadratic",
        tuple(ModeRef(m.topology.name, m.delay) for m in modes),
        tuple(m.matrix for m in modes),
        quadratic=cert,
    )
    result = CertifyResult(
        file="f.yaml",
        name="f",
        verdict="certified",
        checks=(),
        witness=None,
        message="",
        certificates=(ev,),
    )
    out = certificate_from_result(result, fleet)
    assert out is not None and out.records[0].scale is not None
    return out


@pytest.mark.parametrize("exact", [True, False])
def test_a_scaled_quadratic_record_verifies_and_round_trips(scaled_certificate, monkeypatch, exact):
    from auvform.certificate import dumps
    from auvform.certificate import loads as cert_loads

    if not exact:
        monkeypatch.setattr(V, "EXACT_MAX_DIMENSION", 0)
    again = cert_loads(dumps(scaled_certificate))
    assert again.records[0].scale == scaled_certificate.records[0].scale
    v = V.verify_certificate(again)
    assert v.verified, v.problems
    assert v.method == ("exact" if exact else "interval")


def test_a_tampered_scale_fails(scaled_certificate):
    rec = scaled_certificate.records[0]
    flat = tuple(0 for _ in rec.scale)  # P̂ alone: the couplings are not dominated
    v = V.verify_certificate(_with_record(scaled_certificate, scale=flat))
    assert not v.verified
    wrong = tuple(-e for e in rec.scale)  # upstream weighted least
    assert not V.verify_certificate(_with_record(scaled_certificate, scale=wrong)).verified


def test_a_scale_on_another_record_kind_is_refused(scaled_certificate):
    import json

    from auvform.certificate import CertificateError, dumps
    from auvform.certificate import loads as cert_loads

    doc = json.loads(dumps(scaled_certificate))
    doc["records"][0]["scale"] = doc["records"][0]["scale"][:-1]
    with pytest.raises(CertificateError, match="scale"):
        cert_loads(json.dumps(doc))
