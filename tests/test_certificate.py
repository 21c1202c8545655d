"""Certificate files: format round trip, canonical hash, malformed files, and the CLI
(`auvform verify`, `certify --save-certificate`, `certify --certificates DIR`)."""

from __future__ import annotations

import importlib
import json
import shutil
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.certificate import (
    CertificateError,
    decimal_text,
    dumps,
    fleet_data,
    fleet_hash,
    loads,
    read,
    round_up,
)
from auvform.cli import app
from auvform.config import load

from .conftest import CONFIGS, ROOT

CERTS = ROOT / "certs"
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


# --------------------------------------------------------------------------- format


@pytest.mark.parametrize("stem", ["paper-example-1", "paper-example-2", "paper-example-3"])
def test_round_trip_and_hash_of_the_shipped_certificates(stem):
    cert = read(CERTS / f"{stem}.cert.json")
    assert loads(dumps(cert)) == cert
    assert cert.fleet_hash == fleet_hash(fleet_data(load(CONFIGS / f"{stem}.yaml")))


@pytest.mark.parametrize(
    ("x", "text"),
    [
        (Fraction(17, 250), "0.068"),
        (Fraction(1, 5), "0.2"),
        (Fraction(-3, 8), "-0.375"),
        (Fraction(7), "7"),
        (Fraction(1, 3), "1/3"),
        (Fraction(9967531, 10**7), "0.9967531"),
    ],
)
def test_decimal_text_is_exact(x, text):
    assert decimal_text(x) == text and Fraction(text) == x


@pytest.mark.parametrize("x", [0.1, 0.9967530269699357, 0.5, 1e-9])
def test_round_up_never_rounds_down(x):
    r = round_up(x)
    assert r >= Fraction(x) and r - Fraction(x) < Fraction(1, 10**7)


BASE = """
version: 1
followers: 3
topologies:
  - {name: a, leader: [1], edges: [[2, 1], [3, 2]]}
gains: {alpha: 0.1, beta: 0.5, T: 0.2}
delay: {min: 1, max: 2, varying: true}
"""


@pytest.mark.parametrize(
    ("old", "new", "same"),
    [
        ("alpha: 0.1", "alpha: 1.0e-1", True),
        ("version: 1", "# comment\nversion: 1", True),
        ("followers: 3", "name: renamed\nfollowers: 3", True),
        ("alpha: 0.1", "alpha: 0.11", False),
        ("T: 0.2", "T: 0.25", False),
        ("[3, 2]", "[3, 1]", False),
        ("leader: [1]", "leader: [1, 2]", False),
        ("max: 2", "max: 3", False),
        ("varying: true", "varying: false", False),
        ("{name: a,", "{name: b,", False),
    ],
)
def test_hash_is_canonical(write, old, new, same):
    a = fleet_hash(fleet_data(load(write(BASE, "a.yaml"))))
    b = fleet_hash(fleet_data(load(write(BASE.replace(old, new), "b.yaml"))))
    assert (a == b) is same


def test_hash_covers_dwell(write):
    text = (
        "version: 1\nfollowers: 3\ntopologies:\n"
        "  - {name: a, leader: [1], edges: [[2, 1], [3, 2]]}\n"
        "  - {name: b, leader: [1, 2], edges: [[3, 1]]}\n"
        "gains: {alpha: 0.1, beta: 0.5, T: 0.2}\n"
    )
    h = [
        fleet_hash(fleet_data(load(write(text + extra, f"d{i}.yaml"))))
        for i, extra in enumerate(["", "switching: {dwell: 5}\n", "switching: {dwell: 6}\n"])
    ]
    assert len(set(h)) == 3


def _cert_text() -> str:
    return (CERTS / "paper-example-2.cert.json").read_text()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t[:-30], "not valid JSON"),
        (lambda t: t.replace('"auvform-certificate"', '"other"'), "not an auvform certificate"),
        (lambda t: t.replace('"version": 1', '"version": 7'), "unsupported version 7"),
        (lambda t: t.replace('"kind": "per-mode"', '"kind": "magic"'), "unknown kind 'magic'"),
        (lambda t: t.replace('"alpha": "0.25"', '"alpha": 0.25'), "exact decimal as a string"),
        (lambda t: t.replace('"alpha": "0.25"', '"alpha": "-1"'), "must be positive"),
        (lambda t: t.replace('"alpha": "0.25"', '"alpha": "abc"'), "not an exact decimal"),
        (lambda t: t.replace('"gammas": [', '"gammas": ["0.5", ', 1), "needs 1 rates"),
        (lambda t: t.replace('"fleet_hash": "sha256:', '"fleet_hash": "md5:'), "sha256"),
    ],
)
def test_malformed_certificates_are_one_line_errors(edit, message):
    text = edit(_cert_text())
    assert text != _cert_text()
    with pytest.raises(CertificateError) as exc:
        loads(text, "c.json")
    assert message in str(exc.value) and "\n" not in str(exc.value)
    assert str(exc.value).startswith("c.json")


# --------------------------------------------------------------------------- auvform verify


def test_verify_cli_exact_on_example_3():
    r = invoke("verify", CERTS / "paper-example-3.cert.json", CONFIGS / "paper-example-3.yaml")
    assert r.exit_code == 0, r.output
    assert "VERIFIED" in r.stdout and "time-varying delay 1..4 on degraded" in r.stdout


def test_verify_cli_json_without_fleet():
    r = invoke("verify", CERTS / "paper-example-3.cert.json", "-f", "json")
    assert r.exit_code == 0
    doc = json.loads(r.stdout)
    assert doc["verified"] and doc["method"] == "exact" and doc["hash_matches"]
    assert Fraction(doc["rate"]) < 1
    assert len(doc["records"][0]["checks"]) == 5


def test_verify_cli_lowered_gamma_exit_1(tmp_path):
    cert = json.loads((CERTS / "paper-example-3.cert.json").read_text())
    cert["records"][0]["gammas"] = ["0.995"]
    p = tmp_path / "low.cert.json"
    p.write_text(json.dumps(cert))
    r = invoke("verify", p)
    assert r.exit_code == 1
    assert "NOT VERIFIED" in r.stdout and "degraded@d=1" in r.stdout
    assert "exceeds the stated 0.9950000" in r.stdout


def test_verify_cli_changed_gain(tmp_path):
    fleet = tmp_path / "ex3.yaml"
    fleet.write_text((CONFIGS / "paper-example-3.yaml").read_text().replace("0.068", "0.07"))
    cert = CERTS / "paper-example-3.cert.json"
    r = invoke("verify", cert, fleet)
    assert r.exit_code == 1 and "made for a different fleet" in r.stdout
    r = invoke("verify", cert, fleet, "--ignore-hash")
    assert r.exit_code == 1 and "exceeds the stated" in r.stdout


@pytest.mark.parametrize("content", ["{not json", '{"format": "auvform-certificate"}', None])
def test_verify_cli_invalid_is_one_line_exit_2(tmp_path, content):
    p = tmp_path / "bad.cert.json"
    if content is not None:
        p.write_text(content)
    r = invoke("verify", p)
    assert r.exit_code == 2
    assert "Traceback" not in r.output
    assert len(r.stderr.strip().splitlines()) == 1 and str(p) in r.stderr


def test_verify_cli_invalid_fleet_exit_2(tmp_path):
    fleet = tmp_path / "f.yaml"
    fleet.write_text("version: 1\nfollowers: [\n")
    r = invoke("verify", CERTS / "paper-example-3.cert.json", fleet)
    assert r.exit_code == 2 and "Traceback" not in r.output


def test_verify_cli_escapes_control_characters(tmp_path):
    cert = json.loads((CERTS / "paper-example-2.cert.json").read_text())
    cert["records"][0]["modes"][0]["topology"] = "evil\x1b[31m"
    p = tmp_path / "evil.cert.json"
    p.write_text(json.dumps(cert))
    r = invoke("verify", p)
    assert r.exit_code == 1 and "\x1b" not in r.stdout and "\\x1b" in r.stdout


# --------------------------------------------------------------------------- certify and the gate


def test_save_certificate_json_then_verify(tmp_path):
    out = tmp_path / "ex2.cert.json"
    r = invoke(
        "certify", CONFIGS / "paper-example-2.yaml", "--no-simulate", "--save-certificate", out
    )
    assert r.exit_code == 0 and "wrote the certificate" in r.stderr
    assert read(out).records[0].kind == "per-mode"
    r = invoke("verify", out, CONFIGS / "paper-example-2.yaml")
    assert r.exit_code == 0


def test_save_certificate_needs_one_file(tmp_path):
    r = invoke("certify", CONFIGS, "--no-simulate", "--save-certificate", tmp_path / "x.json")
    assert r.exit_code == 2 and "--certificates" in r.stderr


def test_gate_reuses_stored_certificates_without_solving(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("the solver ran")

    monkeypatch.setattr(importlib.import_module("auvform.certification"), "certify", boom)
    r = invoke("certify", CONFIGS, "--certificates", CERTS, "-f", "json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert [x["certificate"] for x in doc["results"]] == ["reused"] * 3
    assert all(x["verdict"] == "certified" for x in doc["results"])
    assert doc["results"][2]["checks"][0]["method"] == "exact"


def test_gate_solves_writes_reuses_and_resolves(tmp_path):
    fleets = tmp_path / "fleets"
    fleets.mkdir()
    for stem in ("paper-example-1", "paper-example-2"):
        shutil.copy(CONFIGS / f"{stem}.yaml", fleets)
    store = tmp_path / "store"

    def run():
        r = invoke("certify", fleets, "--certificates", store, "--no-simulate", "-f", "json")
        assert r.exit_code == 0, r.output
        return [x["certificate"] for x in json.loads(r.stdout)["results"]]

    assert run() == ["solved", "solved"]
    assert sorted(p.name for p in store.iterdir()) == [
        "paper-example-1.cert.json",
        "paper-example-2.cert.json",
    ]
    assert run() == ["reused", "reused"]
    # a changed gain: the stored certificate no longer verifies, so it is solved again
    f = fleets / "paper-example-2.yaml"
    f.write_text(f.read_text().replace("beta: 0.92", "beta: 0.9"))
    assert run() == ["reused", "re-solved"]
    assert run() == ["reused", "reused"]
    # a corrupt store file is not fatal: re-solved and rewritten
    (store / "paper-example-1.cert.json").write_text("garbage")
    assert run() == ["re-solved", "reused"]


def test_gate_text_output_names_the_certificate():
    r = invoke("certify", CONFIGS / "paper-example-3.yaml", "--certificates", CERTS)
    text = " ".join(r.stdout.split())
    assert r.exit_code == 0 and "stored certificate" in text and "not re-solved" in text


def test_dwell_verdict_gets_a_dwell_certificate(tmp_path):
    fleet = ROOT / "examples" / "switching-with-dwell.yaml"
    out = tmp_path / "dwell.cert.json"
    r = invoke("certify", fleet, "--no-simulate", "--save-certificate", out)
    assert r.exit_code == 0 and "wrote the certificate" in r.stderr
    cert = read(out)
    assert [(x.kind, x.dwell) for x in cert.records] == [("dwell", 40)]
    r = invoke("verify", out, fleet, "-f", "json")
    assert r.exit_code == 0
    assert json.loads(r.stdout)["proves"][0]["claim"] == "switching among 2 topologies, dwell ≥ 40"


def test_gate_reuses_rejections_too(tmp_path, monkeypatch):
    fleets = tmp_path / "fleets"
    fleets.mkdir()
    shutil.copy(ROOT / "examples" / "theorem2-counterexample.yaml", fleets)
    store = tmp_path / "store"
    r = invoke("certify", fleets, "--certificates", store, "--no-simulate", "-f", "json")
    assert r.exit_code == 1 and json.loads(r.stdout)["results"][0]["certificate"] == "solved"
    assert read(store / "theorem2-counterexample.cert.json").verdict == "rejected"

    def boom(*a, **k):
        raise AssertionError("the solver ran")

    monkeypatch.setattr(importlib.import_module("auvform.certification"), "certify", boom)
    r = invoke("certify", fleets, "--certificates", store, "-f", "json")
    assert r.exit_code == 1
    res = json.loads(r.stdout)["results"][0]
    assert res["verdict"] == "rejected" and res["certificate"] == "reused"
    assert res["witness"]["growth"] > 1.019 and res["witness"]["kind"] == "product"
    assert res["witness"]["sequence"][0]["delay"] is not None
    # a verified proof of instability is no pass for a CI step (issue 23): exit 1 unless the
    # witness is what the caller stores and expects
    r = invoke("verify", store / "theorem2-counterexample.cert.json")
    assert r.exit_code == 1 and "VERIFIED  (a rejection)" in r.stdout and "disproves" in r.stdout
    assert "NOT stable" in r.stdout
    r = invoke("verify", store / "theorem2-counterexample.cert.json", "--expect", "rejected")
    assert r.exit_code == 0 and "VERIFIED  (a rejection)" in r.stdout
    r = invoke("verify", CERTS / "paper-example-3.cert.json", "--expect", "rejected", "-f", "json")
    doc = json.loads(r.stdout)
    assert r.exit_code == 1 and doc["verified"] and not doc["passed"] and "timings" not in doc
    r = invoke("verify", CERTS / "paper-example-3.cert.json", "--expect", "maybe")
    assert r.exit_code == 2 and "--expect" in r.stderr


def test_reader_refuses_a_witness_mixed_with_proofs():
    doc = json.loads((CERTS / "paper-example-3.cert.json").read_text())
    doc["records"].append(
        {
            "kind": "witness",
            "modes": [{"topology": "degraded", "delay": 1}],
            "d_max": 4,
            "gammas": ["1.5"],
            "matrices": [],
        }
    )
    with pytest.raises(CertificateError, match="exactly one witness"):
        loads(json.dumps(doc), "m.json")


def test_certificates_refuse_gain_overrides(tmp_path):
    r = invoke("certify", CONFIGS, "--certificates", tmp_path, "--alpha", "0.1")
    assert r.exit_code == 2 and "--certificates cannot be combined" in r.stderr


# --------------------------------------------------------------------------- fuzz


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-3, 10**6)
    | st.floats(allow_nan=False)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


def _paths(doc, prefix=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield (*prefix, k)
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:3]):
            yield (*prefix, i)
            yield from _paths(v, (*prefix, i))


_DOCS = {
    stem: json.loads((CERTS / f"{stem}.cert.json").read_text())
    for stem in ("paper-example-2", "paper-example-3")
}
_PATHS = [(stem, p) for stem, doc in _DOCS.items() for p in _paths(doc)]


@given(st.sampled_from(_PATHS), json_values)
@settings(max_examples=200)
def test_mutated_certificates_never_crash(where, value):
    """Any edit is either a one-line CertificateError or a certificate the verifier judges;
    what it still verifies, an independent floating-point look (spectra's modes) confirms."""
    import copy

    import numpy as np
    import scipy.linalg as sla

    from auvform.spectra import closed_loop_matrix, reduced_delay_matrix
    from auvform.verify import verify_certificate

    stem, path = where
    doc = copy.deepcopy(_DOCS[stem])
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    try:
        cert = loads(json.dumps(doc), "fuzz.json")
    except CertificateError as exc:
        assert "\n" not in str(exc)
        return
    fleet = load(CONFIGS / f"{stem}.yaml")
    v = verify_certificate(cert, fleet_data(fleet))
    if not v.verified:
        return
    g, top = fleet.gains, fleet.topologies[0]
    assert cert.records and all(
        r.kind in ("per-mode", "quadratic", "exact-schur") for r in cert.records
    )
    for r in cert.records:
        if r.kind == "exact-schur":  # no matrices: the modes themselves are Schur stable
            for m in r.modes:
                A = (
                    closed_loop_matrix(top.M, g.alpha, g.beta, g.T)
                    if m.delay is None
                    else reduced_delay_matrix(top, g.alpha, g.beta, g.T, m.delay, r.d_max)
                )
                assert np.max(np.abs(np.linalg.eigvals(A))) < float(r.gamma or 1)
            continue
        Ps = r.matrices if r.kind == "per-mode" else r.matrices * len(r.modes)
        gs = r.gammas if r.kind == "per-mode" else r.gammas * len(r.modes)
        for m, P, gamma in zip(r.modes, Ps, gs):
            A = (
                closed_loop_matrix(top.M, g.alpha, g.beta, g.T)
                if m.delay is None
                else reduced_delay_matrix(top, g.alpha, g.beta, g.T, m.delay, r.d_max)
            )
            Pf = P.to_float()
            Pf = (Pf + Pf.T) / 2
            assert np.linalg.eigvalsh(Pf)[0] > 0
            lam = sla.eigh(A.T @ Pf @ A, Pf, eigvals_only=True)[-1]
            assert lam**0.5 < float(gamma) * (1 + 1e-9) and gamma < 1


def test_certificates_must_be_a_folder(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = invoke("certify", CONFIGS / "paper-example-2.yaml", "--certificates", f)
    assert r.exit_code == 2 and "is not a folder" in r.stderr


def test_unwritable_certificate_is_reported_not_a_traceback(tmp_path):
    blocker = tmp_path / "blocker"
    blocker.write_text("x")  # a file where a folder should be
    out = blocker / "sub" / "ex2.cert.json"
    r = invoke(
        "certify", CONFIGS / "paper-example-2.yaml", "--no-simulate", "--save-certificate", out
    )
    # refused before any work (the output checks of `auvform certify`), in one line
    assert r.exit_code == 2 and "cannot write" in r.stderr and "Traceback" not in r.output
    assert len(r.stderr.strip().splitlines()) == 1


def test_relaxing_a_too_tight_rate_restores_a_true_statement():
    """A γ a hair below what P proves fails; the gate's relaxation states what holds, and the
    result is verified again from scratch."""
    import dataclasses

    from auvform.gate import _relaxed
    from auvform.verify import verify_certificate

    cert = read(CERTS / "paper-example-3.cert.json")
    g = cert.records[0].gammas[0]
    tight = dataclasses.replace(
        cert, records=(dataclasses.replace(cert.records[0], gammas=(g - Fraction(1, 10**5),)),)
    )
    vr = verify_certificate(tight)
    assert not vr.verified
    fixed = _relaxed(tight, vr)
    assert fixed is not None
    assert g - Fraction(1, 10**5) < fixed.records[0].gammas[0] <= g + Fraction(2, 10**7)
    assert verify_certificate(fixed).verified


def test_gate_reason_from_a_hostile_store_is_escaped(tmp_path):
    fleets = tmp_path / "fleets"
    fleets.mkdir()
    shutil.copy(CONFIGS / "paper-example-2.yaml", fleets)
    store = tmp_path / "store"
    store.mkdir()
    doc = json.loads((CERTS / "paper-example-2.cert.json").read_text())
    doc["records"][0]["modes"][0]["topology"] = "evil\x1b]0;owned\x07"
    (store / "paper-example-2.cert.json").write_text(json.dumps(doc))
    r = invoke("certify", fleets, "--certificates", store, "--no-simulate", "-f", "json")
    assert r.exit_code == 0
    check = json.loads(r.stdout)["results"][0]["checks"][-1]
    assert check["certificate"] == "re-solved"
    assert "\x1b" not in check["summary"] and "\\x1b]0;owned\\x07" in check["summary"]


def test_adapter_takes_records_certify_filled_itself():
    from types import SimpleNamespace

    from auvform.certbuild import certificate_from_result

    cert = read(CERTS / "paper-example-3.cert.json")
    fleet = load(CONFIGS / "paper-example-3.yaml")
    fake = SimpleNamespace(verdict="certified", certificate_records=cert.records)
    made = certificate_from_result(fake, fleet)
    assert made is not None and made.records == cert.records
    assert made.fleet_hash == cert.fleet_hash


# --------------------------------------------------------------------------- adapter (typed evidence)


def _certified(stem):
    from auvform.certification import CertifyOptions, certify

    fleet = load(CONFIGS / f"{stem}.yaml")
    return fleet, certify(fleet, CertifyOptions(simulate=False))


def test_exact_verdict_gets_an_exact_schur_record_that_verifies_alone():
    """Method "exact" (a fixed topology): the adapter states the exact Schur test, which the
    verifier recomputes itself; it proves the claim even without the per-mode P."""
    import dataclasses

    from auvform.certbuild import certificate_from_result
    from auvform.verify import verify_certificate

    fleet, result = _certified("paper-example-1")
    assert result.method == "exact"
    cert = certificate_from_result(result, fleet)
    assert cert is not None
    kinds = [r.kind for r in cert.records]
    assert "exact-schur" in kinds
    assert verify_certificate(cert, fleet_data(fleet)).verified
    alone = dataclasses.replace(
        cert, records=tuple(r for r in cert.records if r.kind == "exact-schur")
    )
    vr = verify_certificate(alone, fleet_data(fleet))
    assert vr.verified and alone.rate is None and cert.rate == cert.records[0].gammas[0]
    # the exact record is about the fleet's own gains: a changed gain breaks it
    data = fleet_data(fleet)
    unstable = dataclasses.replace(data, beta=data.beta * 40)
    assert not verify_certificate(alone, unstable, check_hash=False).verified


def test_a_decider_without_a_certificate_format_writes_nothing_and_says_so(tmp_path):
    """A verdict of the "components" decider keeps no whole-lift certificate: nothing written,
    one line why, no crash (the gate then re-solves)."""
    import dataclasses

    from auvform.gate import save_certificate

    fleet, result = _certified("paper-example-2")
    comp = dataclasses.replace(result, method="components", certificates=(), checks=())
    out = tmp_path / "c.cert.json"
    written, why = save_certificate(comp, fleet, out)
    assert not written and not out.exists()
    assert "components" in why and "no certificate can be written" in why


def test_rate_below_one_keeps_a_true_rate_below_one():
    from auvform.certificate import rate_below_one

    for x in (0.99999995, 0.9967530269699357, 0.5, 1 - 1e-13):
        r = rate_below_one(x)
        assert Fraction(x) <= r < 1
    assert rate_below_one(0.5) == Fraction(1, 2)


def test_dwell_evidence_alone_verifies():
    """The dwell decider's own multiple Lyapunov functions (one P per topology) become a dwell
    record that verifies on its own, with a rate below 1."""
    from auvform.certbuild import _scaled
    from auvform.certificate import CertificateRecord, ModeRef, rate_below_one
    from auvform.certification import CertifyOptions, certify
    from auvform.verify import verify_certificate

    fleet = load(ROOT / "examples" / "switching-with-dwell.yaml")
    result = certify(fleet, CertifyOptions(simulate=False))
    assert result.method == "dwell"
    (ev,) = result.certificates
    dc = ev.dwell
    rate = max([*dc.gammas, dc.switch ** (1 / dc.tau)])
    rec = CertificateRecord(
        "dwell",
        tuple(ModeRef(m.topology, m.delay) for m in ev.modes),
        None,
        (rate_below_one(rate),),
        _scaled(list(dc.Ps)),
        dc.tau,
    )
    data = fleet_data(fleet)
    from auvform.certificate import Certificate

    vr = verify_certificate(Certificate(data, fleet_hash(data), (rec,)), data)
    assert vr.verified, vr.problems
    # a dwell longer than the fleet's is not a proof for it
    longer = dataclasses_replace(rec, dwell=dc.tau + 1)
    assert not verify_certificate(Certificate(data, fleet_hash(data), (longer,)), data).verified


def dataclasses_replace(x, **k):
    import dataclasses

    return dataclasses.replace(x, **k)


def test_dwell_rejection_becomes_a_witness_that_verifies():
    """A DwellWitness (runs of at least the dwell) becomes a witness record, sample by sample;
    it disproves the fleet's dwell claim, and not a longer dwell (runs of 2 < 3)."""
    import dataclasses

    from auvform.certbuild import certificate_from_result
    from auvform.certification import CertifyOptions, DwellWitness, certify
    from auvform.config import loads as load_text
    from auvform.verify import verify_certificate

    text = (ROOT / "examples" / "switching-counterexample.yaml").read_text()
    fleet = load_text(text + "switching: {dwell: 2}\n", "dwell2.yaml")
    result = certify(fleet, CertifyOptions(simulate=False))
    assert result.verdict == "rejected" and isinstance(result.witness, DwellWitness)
    cert = certificate_from_result(result, fleet)
    assert cert is not None and cert.verdict == "rejected"
    (rec,) = cert.records
    assert len(rec.modes) == sum(r.samples for r in result.witness.runs)
    assert 1 < rec.gammas[0] <= result.witness.proven_growth
    data = fleet_data(fleet)
    assert verify_certificate(cert, data).verified
    longer = dataclasses.replace(data, dwell=3)
    assert not verify_certificate(cert, longer, check_hash=False).verified
