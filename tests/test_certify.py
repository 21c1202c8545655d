"""Verdicts: the paper's examples, the design notes' counterexamples, witnesses, marginal cases."""

from __future__ import annotations

import pytest
from hypothesis import assume, given

from auvform.certification import CertifyOptions, certify
from auvform.config import ConfigError, load, loads
from auvform.report.evidence import witness_to_dict
from auvform.spectra import closed_loop_matrix, spectral_radius

from .conftest import CONFIGS, ROOT, gains, topologies

EXAMPLES = ROOT / "examples"
FAST = CertifyOptions(simulate=False)


def run(path, **kw):
    return certify(load(path), CertifyOptions(simulate=False, **kw))


def test_paper_example_1_and_2_certified_with_rho():
    r1 = run(CONFIGS / "paper-example-1.yaml")
    r2 = run(CONFIGS / "paper-example-2.yaml")
    assert (r1.verdict, r2.verdict) == ("certified", "certified")
    assert abs(r1.check("spectral").data["rho"] - 0.941995) < 5e-7
    assert abs(r2.check("spectral").data["rho"] - 0.966198) < 5e-7
    assert r1.check("theorem-1").holds and r1.check("theorem-1").paper
    assert r1.settling_samples == 66 and abs(r1.settling_seconds - 13.2) < 1e-9


def test_paper_example_3_certified_for_varying_delay():
    r = run(CONFIGS / "paper-example-3.yaml")
    assert r.verdict == "certified"
    sw = r.check("switching")
    assert sw.holds and sw.data["upper"] < 1 and sw.data["gamma"] == sw.data["upper"]
    lifted = r.check("lifted-delay").data["rho"]
    assert [round(lifted[str(d)], 5) for d in range(1, 5)] == [0.99104, 0.99192, 0.99273, 0.99346]
    assert r.check("theorem-2").holds


def test_theorem2_counterexample_rejected():
    r = run(EXAMPLES / "theorem2-counterexample.yaml")
    assert r.verdict == "rejected"
    assert r.check("theorem-2").holds  # the paper says yes ...
    assert witness_to_dict(r.witness)["kind"] == "delay" and witness_to_dict(r.witness)[
        "sequence"
    ] == [3]
    assert abs(witness_to_dict(r.witness)["rho"] - 1.0194) < 5e-5
    assert "Theorem 2 holds, but" in r.message


def test_theorem2_counterexample_constant_delay_also_rejected(write):
    text = (
        (EXAMPLES / "theorem2-counterexample.yaml")
        .read_text()
        .replace("varying: true", "varying: false")
    )
    r = certify(load(write(text)), FAST)
    assert r.verdict == "rejected" and witness_to_dict(r.witness)["sequence"] == [3]


def test_example3_constant_delay_exact(write):
    text = (CONFIGS / "paper-example-3.yaml").read_text().replace("varying: true", "varying: false")
    r = certify(load(write(text)), FAST)
    assert r.verdict == "certified" and r.method == "exact" and r.check("exact").holds
    assert len(r.certificates) == 4 and r.kappa is not None and r.kappa > 1  # one per delay 1..4
    assert abs(r.rate - 0.99346) < 1e-5


def test_switching_counterexample_rejected_with_sequence():
    r = run(EXAMPLES / "switching-counterexample.yaml")
    assert r.verdict == "rejected"
    assert witness_to_dict(r.witness)["kind"] == "switching"
    assert (
        witness_to_dict(r.witness)["growth"] >= 1.00815
        and witness_to_dict(r.witness)["replayed_growth"] > 1
    )
    assert set(witness_to_dict(r.witness)["sequence"]) == {"ring", "star"}
    assert "each" in r.message and "diverges" in r.message


def test_dwell_certified():
    r = run(EXAMPLES / "switching-with-dwell.yaml")
    assert r.verdict == "certified"
    assert r.check("dwell").data["smallest_certified_dwell"] <= 40
    # issue 26: no "switching: no" row beside the certified verdict; the analysis of
    # arbitrary switching (which the dwell time excludes) is kept inside the dwell check
    assert r.check("switching") is None
    assert r.check("dwell").data["arbitrary_switching"][0]["lower"] > 1
    assert "arbitrary switching (not allowed)" in r.check("dwell").summary


def test_a_dwell_of_one_sample_is_worded_as_such():
    from auvform.certification.messages import every

    assert every(1) == "every sample" and every(25) == "every 25 samples"


def test_a_missing_gains_section_is_reported_as_such():
    text = "version: 1\nfollowers: 1\ntopologies: [{leader: [1], edges: []}]\n"
    with pytest.raises(ConfigError) as e:
        certify(loads(text, "f.yaml"), CertifyOptions(simulate=False))
    assert e.value.key == "gains" and str(e.value).startswith("f.yaml:1:1: gains: missing")
    with pytest.raises(ConfigError) as e:
        certify(loads(text + "gains: {alpha: 0.2, T: 0.2}\n", "f.yaml"), CertifyOptions())
    assert e.value.key == "gains.beta" and (e.value.line, e.value.column) == (4, 1)


def test_paper_topologies_switching_certified():
    r = run(EXAMPLES / "paper-topologies-switching.yaml")
    assert r.verdict == "certified" and r.check("switching").data["gamma"] < 1


def test_unreachable_rejected_with_named_followers():
    r = run(EXAMPLES / "unreachable.yaml")
    assert r.verdict == "rejected"
    assert witness_to_dict(r.witness) == {
        "kind": "unreachable",
        "topology": "split",
        "followers": [3, 4],
    }


def test_unstable_eigenvalue_witness(write):
    text = (CONFIGS / "paper-example-1.yaml").read_text().replace("beta: 0.92", "beta: 3.0")
    r = certify(load(write(text)), FAST)
    assert r.verdict == "rejected" and witness_to_dict(r.witness)["kind"] == "eigenvalue"
    assert (
        witness_to_dict(r.witness)["lambda"] == [5.0, 0.0] and witness_to_dict(r.witness)["rho"] > 1
    )


def test_marginal_is_never_certified(write):
    # β = αT puts a pair of roots of Q_λ exactly on the unit circle: ρ(P) = 1 up to rounding
    text = (CONFIGS / "paper-example-1.yaml").read_text().replace("beta: 0.92", "beta: 0.05")
    r = certify(load(write(text)), FAST)
    assert r.verdict != "certified"
    assert abs(r.check("spectral").data["rho"] - 1) < 1e-9


def test_missing_gains_is_a_config_error(write):
    text = (
        (CONFIGS / "paper-example-1.yaml")
        .read_text()
        .replace("gains: {alpha: 0.25, beta: 0.92, T: 0.2}", "gains: {alpha: 0.25, beta: 0.92}")
    )
    fleet = load(write(text))
    with pytest.raises(ConfigError, match=r"gains\.T: missing"):
        certify(fleet, FAST)
    assert certify(fleet.with_gains(T=0.2), FAST).verdict == "certified"


@given(topologies(n_max=4, reachable=True), gains)
def test_fixed_topology_verdict_matches_rho(top, g):
    alpha, beta, T = g
    rho = spectral_radius(closed_loop_matrix(top.M, alpha, beta, T))
    assume(abs(rho - 1) > 1e-6)
    edges = ", ".join(f"[{i}, {j}]" for i, j in top.edges)
    text = (
        f"version: 1\nfollowers: {top.n}\ntopologies:\n"
        f"  - leader_links: {[int(x) for x in top.leader_links]}\n    edges: [{edges}]\n"
        f"gains: {{alpha: {alpha!r}, beta: {beta!r}, T: {T!r}}}\n"
    )
    r = certify(loads(text), FAST)
    if r.check("reachability").holds is False:
        assert r.verdict == "rejected"
    else:
        assert r.verdict == ("certified" if rho < 1 else "rejected")


def test_fragile_defective_case_decided_exactly():
    # a chain (Jordan block of B + L) with ρ within 1e-5 of 1: floating-point Lyapunov
    # certificates cannot vouch for it; exact rational arithmetic does
    text = "version: 1\nfollowers: 2\ntopologies:\n  - leader: [2]\n    edges: [[1, 2]]\ngains: {alpha: 1.0, beta: 1.0, T: 0.99999}\n"
    r = certify(loads(text), FAST)
    assert r.verdict == "certified" and r.check("exact").holds
    assert 1 - 1e-5 < r.rate < 1


def test_a_switching_witness_states_the_growth_of_its_own_product():
    """The adversarial run's 'misreported-growth' (bench/adversarial.py, random-0-6): the text
    said "×1.01198 per step" where the product grows ×1.01332, the 0.9-of-the-logarithm bound
    of the proof standing in for the rate. The rate stated is ρ(Π)^(1/k) (here checked against
    the independent replay), the proven bound below it."""
    fleet = loads(
        "version: 1\nname: random-0-6\nfollowers: 2\ntopologies:\n"
        "  - name: t1\n    leader: [1, 2]\n    edges: []\n"
        "  - name: t2\n    leader: [1, 2]\n    edges: [[2, 1]]\n"
        "gains: {alpha: 0.030664, beta: 0.033872, T: 0.81089}\n"
    )
    res = certify(fleet, CertifyOptions(simulate=False))
    assert res.verdict == "rejected"
    w = witness_to_dict(res.witness)
    assert abs(w["growth"] - w["replayed_growth"]) < 1e-6, w
    assert 1 < w["proven_growth"] <= w["growth"]
    assert f"×{w['growth']:.5f} per step" in res.message
