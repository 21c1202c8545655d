"""Adversarial suite: auvform's verdicts against the independent oracle of tests/oracle.py.

Three groups (docs/adversarial.md):

* the oracle checked against itself and against the numbers of the design notes, so that a
  wrong oracle cannot pass a wrong auvform;
* regression fleets of every soundness bug found so far (false dwell certificate, false
  eigenvalue rejections of defective chains, witnesses that break the file's dwell);
* a deterministic random CI profile (fixed seed), one test per fleet so that each failure
  prints its YAML; a larger profile is marked ``slow``. bench/adversarial.py runs ≥ 1,000.
"""

from __future__ import annotations

import dataclasses
import functools
import random
from fractions import Fraction

import numpy as np
import pytest
from flint import fmpq, fmpq_poly
from hypothesis import given, settings
from hypothesis import strategies as st

from tests import oracle as O

CI_SEED = 20261213
CI_COUNT = 60
SLOW_COUNT = 240


def _fail_message(out: O.Outcome) -> str:
    bad = [f for f in out.findings if f.kind in O.KINDS]
    lines = [f"auvform says {out.verdict}: {out.message}"]
    lines += [f"  {f.kind}: {f.detail}" for f in bad]
    lines += ["fleet:", out.spec.to_yaml()]
    return "\n".join(lines)


CI_OPTIONS = {"time_budget": 2.0}
"""Smaller auvform budgets for CI (dropped by `oracle.certify_options` if the option is renamed)."""


def assert_sound(spec: O.Spec) -> O.Outcome:
    out = O.examine(spec, CI_OPTIONS)
    assert not [f for f in out.findings if f.kind in O.KINDS], _fail_message(out)
    return out


# --------------------------------------------------------------------------- the oracle itself


def _rand_spec(seed: int, n_max: int = 5) -> O.Spec:
    rng = random.Random(seed)
    n = rng.randint(1, n_max)
    t = O.random_topology(n, "t", rng, reachable=rng.random() < 0.8)
    a, b, T = (
        f"{rng.uniform(0.01, 2):.4f}",
        f"{rng.uniform(0.01, 3):.4f}",
        f"{rng.uniform(0.05, 1):.3f}",
    )
    return O.Spec("r", n, (t,), a, b, T)


@settings(max_examples=40, derandomize=True, deadline=None)
@given(st.integers(0, 10**9))
def test_block_charpoly_equals_direct(seed: int) -> None:
    """det(sI − P) from the commuting-block identity equals flint's direct charpoly of P."""
    s = _rand_spec(seed)
    t = s.topologies[0]
    assert O.charpoly_p_blocks(s, t) == O.p_matrix(s, t).charpoly()


@settings(max_examples=60, derandomize=True, deadline=None)
@given(st.integers(0, 10**9))
def test_schur_cohn_agrees_with_roots(seed: int) -> None:
    """The exact Schur–Cohn test against numpy's roots, away from the unit circle."""
    rng = np.random.default_rng(seed)
    deg = int(rng.integers(1, 7))
    roots = []
    while len(roots) < deg:
        r, th = rng.uniform(0.2, 1.3), rng.uniform(0, np.pi)
        if abs(r - 1) < 1e-3:
            continue
        if len(roots) + 2 <= deg and rng.random() < 0.6:
            roots += [r * np.exp(1j * th), r * np.exp(-1j * th)]
        else:
            roots.append(r * (1 if rng.random() < 0.5 else -1))
    c = np.real(np.poly(roots))[::-1]  # lowest degree first
    p = fmpq_poly([fmpq(Fraction(float(x)).numerator, Fraction(float(x)).denominator) for x in c])
    expect = max(abs(z) for z in roots) < 1
    assert O.schur_stable(p) == expect
    lo, hi = O.root_moduli(p)
    assert lo - 1e-9 <= max(abs(z) for z in roots) <= hi + 1e-9


def test_schur_cohn_boundary_and_multiplicity() -> None:
    x = fmpq_poly([0, 1])
    assert not O.schur_stable(x * x - 1)  # roots ±1
    assert not O.schur_stable(x * x + 1)  # roots ±i
    q = x * x - x + fmpq(990025, 10**6)  # |roots| = 0.995
    assert O.schur_stable(q**40)
    assert not O.schur_stable((x * x - x + 1) ** 3)  # |roots| = 1, repeated


@pytest.mark.parametrize("n", [2, 5, 16, 128])
def test_chain_is_jordan_block_exactly(n: int) -> None:
    """The directed chain: det(sI − P) = (s² − s + α)ⁿ with β = T = 1, so ρ = √α exactly."""
    s = O.Spec("c", n, (O.chain(n),), "0.990025", "1", "1")
    x = fmpq_poly([0, 1])
    assert O.charpoly_p(s, s.topologies[0]) == (x * x - x + fmpq(990025, 10**6)) ** n
    mt = O.mode_truth(s, s.topologies[0], None)
    assert mt.stable and mt.rho_lo <= 0.995 <= mt.rho_hi and mt.rho_hi - mt.rho_lo < 1e-12


def test_design_note_numbers() -> None:
    """The oracle's matrices reproduce design notes §2–§4 (Examples 1–3, §3, §4)."""
    full = O.Topo(
        "ideal", (1, 2, 3, 4), tuple((i, j) for i in range(1, 5) for j in range(1, 5) if i != j)
    )
    for t, rho in ((full, 0.941995), (O.EX2, 0.966198)):
        s = O.Spec("ex", 4, (t,), "0.25", "0.92", "0.2")
        mt = O.mode_truth(s, t, None)
        assert abs(mt.rho_hi - rho) < 1e-6 and mt.stable
    s3 = O.Spec("th2", 4, (O.EX2,), "0.1728", "1.4487", "0.5", delay=(1, 4, True))
    r3 = O.mode_truth(s3, O.EX2, 3)
    r4 = O.mode_truth(s3, O.EX2, 4)
    assert not r3.stable and abs(r3.rho_hi - 1.0194) < 1e-4
    assert not r4.stable and abs(r4.rho_hi - 1.0155) < 1e-4
    e3 = O.Spec("ex3", 4, (O.EX2,), "0.068", "0.272", "0.2", delay=(1, 4, True))
    for d, rho in zip((1, 2, 3, 4), (0.99104, 0.99192, 0.99273, 0.99346)):
        mt = O.mode_truth(e3, O.EX2, d)
        assert mt.stable and abs(mt.rho_hi - rho) < 1e-5
    # the full lift d_max has the same non-zero spectrum as the lift d
    m = O.Modes(e3)
    _lo, hi, _ = O.product_rho(m, [O.Letter(0, 2)])
    assert abs(hi - O.mode_truth(e3, O.EX2, 2).rho_hi) < 1e-9


def test_pair_witness_found_and_proven() -> None:
    """§4: ring⁵ star² grows ×1.00815 per step; the oracle finds a product at least that good."""
    s = O.Spec("pair", 2, O.RING_STAR, *O.PAIR_GAINS)
    assert all(m.stable for m in O.single_modes(s))
    seq = [O.Letter(0, None)] * 5 + [O.Letter(1, None)] * 2
    lo, hi = O.growth_bounds(O.Modes(s), seq)
    assert 1.00815 < lo <= hi < 1.00816
    r = O.search_witness(s)
    assert r.witness is not None and r.witness_growth is not None
    assert r.witness_growth[0] >= 1.00815


def test_pair_with_long_dwell_has_no_witness() -> None:
    s = O.Spec("pair", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=40)
    r = O.search_witness(s)
    assert r.witness is None and r.best_growth < 1


def test_dwell_respected_counts_cyclically() -> None:
    assert O.dwell_respected([0] * 5 + [1] * 5, 5)
    assert not O.dwell_respected([0] * 5 + [1] * 4, 5)
    # the last and first runs join when the schedule repeats: 2 + 3 samples of topology 0
    assert O.dwell_respected([0, 0, 0, 1, 1, 1, 1, 1, 0, 0], 5)
    assert not O.dwell_respected([0, 0, 1, 1, 1, 1, 1, 0, 0], 5)
    assert O.dwell_respected([2, 2], 100)


def test_witness_checks_reject_what_they_should() -> None:
    s = O.Spec("pair", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=8)
    w = {"kind": "switching", "sequence": ["ring"] * 5 + ["star"] * 2, "growth": 1.00815}
    wc = O.check_witness(s, w)
    assert wc.replays and not wc.respects_file  # grows, but runs of 5 and 2 < dwell 8
    s0 = dataclasses.replace(s, dwell=None)
    assert O.check_witness(s0, w).respects_file
    assert not O.check_witness(
        s0, {"kind": "switching", "sequence": ["ring", "tree"]}
    ).respects_file
    stable = {"kind": "switching", "sequence": ["ring"] * 40 + ["star"] * 40}
    assert not O.check_witness(s, stable).replays
    chain = O.Spec("c", 8, (O.chain(8),), "0.990025", "1", "1")
    w2 = {"kind": "eigenvalue", "topology": "chain", "lambda": [1, 0], "rho": 1.0013}
    assert not O.check_witness(chain, w2).replays
    d = O.Spec("th2", 4, (O.EX2,), "0.1728", "1.4487", "0.5", delay=(1, 4, False))
    assert O.check_witness(d, {"kind": "delay", "sequence": [3], "rho": 1.0194}).replays
    assert not O.check_witness(d, {"kind": "delay", "sequence": [3, 4]}).respects_file
    assert not O.check_witness(d, {"kind": "delay", "sequence": [5]}).respects_file


def test_yaml_round_trip() -> None:
    for s in O.generate(25, seed=7, max_chain=16, edge_dwell=False):
        back = O.spec_from_yaml(s.to_yaml(), s.family)
        assert dataclasses.replace(back, name=s.name) == s


def test_generator_is_deterministic_and_near_the_boundary() -> None:
    a = O.generate(30, seed=3, max_chain=16, edge_dwell=False)
    assert a == O.generate(30, seed=3, max_chain=16, edge_dwell=False)
    # the dwell-threshold search is seeded too
    plan = [it for it in O.plan(60, seed=3) if it[0] == "dwell3"][:2]
    assert [O.build(it, 3) for it in plan] == [O.build(it, 3) for it in plan]
    rhos = [max(m.rho_hi for m in O.single_modes(s)) for s in a if s.family == "random"]
    assert rhos and sum(0.93 <= r <= 1.04 for r in rhos) >= 0.8 * len(rhos)


# --------------------------------------------------------------------------- regressions


REGRESSIONS = {
    # issue 10: a stable chain (ρ = 0.995 exactly) rejected with an eigenvalue witness
    "chain-8-0.995": O.Spec("chain8", 8, (O.chain(8),), "0.990025", "1", "1", family="chain"),
    "chain-32-0.99": O.Spec("chain32", 32, (O.chain(32),), "0.9801", "1", "1", family="chain"),
    "chain-128-1-1e-6": O.Spec(
        "chain128", 128, (O.chain(128),), "0.999998000001", "1", "1", family="chain"
    ),
    # issue 10: stable for dwell 8, rejected with runs of 5 and 2 samples
    "pair-dwell-8": O.Spec("pair8", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=8, family="pair"),
    "pair-dwell-8-delay-0": O.Spec(
        "pair8d", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=8, delay=(0, 0, True), family="pair"
    ),
    "pair-dwell-40-delay-0": O.Spec(
        "pair40d", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=40, delay=(0, 0, True), family="pair"
    ),
    # found by the adversarial hunt on 0.1.0: certified for dwell 13 ("smallest certified
    # dwell: 13"), yet runs of 15, 17, 15 and 16 samples grow ×1.000836 per step (proven)
    "dwell3-13-false-certificate": O.Spec(
        "fc13",
        2,
        (
            O.Topo("t1", (2,), ((1, 2),)),
            O.Topo("t2", (1,), ((1, 2), (2, 1))),
            O.Topo("t3", (1, 2), ((1, 2), (2, 1))),
        ),
        "2.2614",
        "1.4375",
        "0.5016",
        dwell=13,
        family="dwell3",
    ),
    # the examples that must stay right
    "pair": O.Spec("pair", 2, O.RING_STAR, *O.PAIR_GAINS, family="pair"),
    "pair-dwell-40": O.Spec("pair40", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=40, family="pair"),
    "theorem2": O.Spec(
        "th2", 4, (O.EX2,), "0.1728", "1.4487", "0.5", delay=(1, 4, True), family="theorem2"
    ),
    "theorem2-constant": O.Spec(
        "th2c", 4, (O.EX2,), "0.1728", "1.4487", "0.5", delay=(1, 4, False), family="theorem2"
    ),
}


@pytest.mark.parametrize("name", sorted(REGRESSIONS))
def test_regression(name: str) -> None:
    out = assert_sound(REGRESSIONS[name])
    if name.startswith("chain"):
        assert out.verdict == "certified", _fail_message(out)


# --------------------------------------------------------------------------- random profiles


CI_FLEETS = O.generate(CI_COUNT, seed=CI_SEED, max_chain=32, edge_dwell=False)


@pytest.mark.parametrize("spec", CI_FLEETS, ids=[s.name for s in CI_FLEETS])
def test_ci_profile(spec: O.Spec) -> None:
    assert_sound(spec)


def test_ci_profile_covers_the_families() -> None:
    fams = {s.family for s in CI_FLEETS}
    assert {"random", "dwell3", "chain", "pair"} <= fams
    assert any(s.dwell for s in CI_FLEETS) and any(s.delay for s in CI_FLEETS)


@functools.lru_cache(maxsize=1)
def _slow_fleets() -> tuple[O.Spec, ...]:
    """Generated on first use (the dwell-threshold searches take a minute), not at collection."""
    return tuple(O.generate(SLOW_COUNT, seed=CI_SEED + 1))


@pytest.mark.slow
@pytest.mark.parametrize("index", range(SLOW_COUNT))
def test_slow_profile(index: int) -> None:
    assert_sound(_slow_fleets()[index])


def test_certificate_recheck_catches_a_planted_bad_certificate() -> None:
    """check_certificates: a Lyapunov P of the mode passes, the identity (‖P‖₂ > 1) does not."""
    import types

    import scipy.linalg as sla

    s = O.Spec("ex2", 4, (O.EX2,), "0.25", "0.92", "0.2")
    A = O.Modes(s).float(O.Letter(0, None))
    good = sla.solve_discrete_lyapunov(A.T / 0.98, np.eye(8))
    for P, bad in ((good, False), (np.eye(8), True)):
        cert = types.SimpleNamespace(quadratic=types.SimpleNamespace(P=P), matrices=(A,))
        found = O.check_certificates(s, types.SimpleNamespace(certificates=(cert,)))
        assert bool(found) == bad


def test_judge_catches_planted_false_verdicts() -> None:
    """A planted wrong verdict turns into a finding of the right kind."""
    pair2 = O.Spec("pair2", 2, O.RING_STAR, *O.PAIR_GAINS, dwell=2)  # ring×5 star×2 is allowed
    found, _ = O.judge(pair2, "certified", None)
    assert [f.kind for f in found] == ["false-certificate"]
    assert [f.kind for f in O.judge_dwell_claim(dataclasses.replace(pair2, dwell=40), 2)] == [
        "false-certificate"
    ]
    chain = O.Spec("c", 6, (O.chain(6),), "1.002001", "1", "1")  # ρ = 1.001 exactly
    assert [f.kind for f in O.judge(chain, "certified", None)[0]] == ["false-certificate"]
    assert [f.kind for f in O.judge(chain, "inconclusive", None)[0]] == ["exact-undecided"]
    w = {"kind": "switching", "sequence": ["ring"] * 5 + ["star"] * 2, "growth": 1.0081513}
    assert [f.kind for f in O.judge(pair2, "rejected", w)[0]] == []
    pair8 = dataclasses.replace(pair2, dwell=8)
    assert [f.kind for f in O.judge(pair8, "rejected", w)[0]] == ["witness-breaks-file"]
    dw = {
        "kind": "dwell",
        "runs": [
            {"topology": "ring", "delay": None, "samples": 40},
            {"topology": "star", "delay": None, "samples": 40},
        ],
    }
    assert [f.kind for f in O.judge(pair8, "rejected", dw)[0]] == ["false-rejection"]
