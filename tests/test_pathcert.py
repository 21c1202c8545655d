"""The path-dependent certificate record (auvform.pathcert, auvform.certificate, auvform.verify):
written, read, re-checked exactly, covering only the delay sequences it was proven for."""

from __future__ import annotations

import functools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from auvform.agemodel import age_problem
from auvform.certificate import (
    Certificate,
    CertificateError,
    CertificateRecord,
    ModeRef,
    RationalMatrix,
    dumps,
    fleet_data,
    fleet_hash,
    loads,
)
from auvform.cli import app
from auvform.config import loads as load_fleet
from auvform.pathcert import covers_age, node_constraints, signal_allowed
from auvform.verify import claims, verify_certificate

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()

ONE = """version: 1
name: one
followers: 1
topologies:
  - name: solo
    leader: [1]
    edges: []
gains: {alpha: 0.2, beta: 0.9, T: 0.2}
delay: {min: 0, max: 3, varying: true, max_increase: 1}
"""


@functools.lru_cache(maxsize=1)
def _record_and_fleet():
    """A valid path-dependent record on a one-follower fleet: the same common quadratic function
    on every node (a path-dependent function like any other), rounded to the certificate grid."""
    from auvform.certification.modes import Gains3, build_modes
    from auvform.switching import sdp_certificate

    fleet = load_fleet(ONE, "one.yaml")
    modes = build_modes(fleet, Gains3(0.2, 0.9, 0.2))
    cert, _ = sdp_certificate([m.matrix for m in modes], [0.98])
    assert cert is not None and cert.gamma < 0.99
    P = cert.P / np.max(np.abs(cert.P))
    Ms = tuple(RationalMatrix.from_floats(P, 1.0) for _ in range(4))
    refs = tuple(ModeRef("solo", d) for d in range(4))
    rec = CertificateRecord("path-dependent", refs, 3, (0.99,), Ms, max_increase=1)  # type: ignore[arg-type]
    from fractions import Fraction

    rec = replace(rec, gammas=(Fraction(99, 100),))
    data = fleet_data(fleet)
    return Certificate(data, fleet_hash(data), (rec,), "test"), fleet


def test_record_round_trips_and_verifies_exactly():
    cert, fleet = _record_and_fleet()
    back = loads(dumps(cert))
    assert back.records[0].kind == "path-dependent" and back.records[0].max_increase == 1
    assert back.fleet.max_increase == 1
    vr = verify_certificate(back, fleet_data(fleet))
    assert vr.verified, vr.problems
    rc = vr.records[0]
    # 4 nodes P_d ≻ 0, and γ²P_d − AᵀP_{d'}A ≻ 0 for d' ≤ d + 1: 2 + 3 + 4 + 4 inequalities
    assert len(rc.checks) == 4 + 13 and rc.method == "exact"
    (cl,) = claims(back.fleet)
    assert cl.max_increase == 1 and "age model, max increase 1" in cl.description


def test_planted_errors_are_found():
    cert, fleet = _record_and_fleet()
    rec = cert.records[0]
    # one node's function shrunk: the inequalities into that node fail
    small = RationalMatrix(rec.matrices[2].denominator * 50, rec.matrices[2].rows)
    bad = replace(
        cert, records=(replace(rec, matrices=(*rec.matrices[:2], small, rec.matrices[3])),)
    )
    vr = verify_certificate(bad, fleet_data(fleet))
    assert not vr.verified and any("2→solo@d=3" in p or "→solo@d=2" in p for p in vr.problems)
    # a rate below what the functions prove
    from fractions import Fraction

    low = replace(cert, records=(replace(rec, gammas=(Fraction(1, 2),)),))
    assert not verify_certificate(low, fleet_data(fleet)).verified


def test_reading_refuses_malformed_records():
    cert, _fleet = _record_and_fleet()
    doc = json.loads(dumps(cert))
    for edit, message in (
        (lambda r: r.pop("max_increase"), "max_increase"),
        (lambda r: r.update(max_increase=0), "out of range"),
        (lambda r: r.update(matrices=r["matrices"][:3]), "needs 4 matrices"),
        (lambda r: r.update(kind="quadratic", matrices=r["matrices"][:1]), "max_increase"),
    ):
        d = json.loads(json.dumps(doc))
        edit(d["records"][0])
        with pytest.raises(CertificateError, match=message):
            loads(json.dumps(d))
    d = json.loads(json.dumps(doc))
    d["fleet"]["delay"]["max_increase"] = 3  # at least max − min: no age model to hash
    with pytest.raises(CertificateError, match="max_increase"):
        loads(json.dumps(d))


def test_hash_includes_the_model_and_is_unchanged_without_it():
    age = fleet_data(load_fleet(ONE))
    arb = fleet_data(load_fleet(ONE.replace(", max_increase: 1", "")))
    wide = fleet_data(load_fleet(ONE.replace("max_increase: 1", "max_increase: 3")))
    assert age.max_increase == 1 and arb.max_increase is None and wide.max_increase is None
    assert fleet_hash(age) != fleet_hash(arb) == fleet_hash(wide)  # no effect, same fleet
    from auvform.certificate import _canonical

    assert "max_increase" not in _canonical(arb)["delay"]  # old hashes stay valid


def test_record_does_not_cover_the_arbitrary_model():
    cert, _fleet = _record_and_fleet()
    arb = fleet_data(load_fleet(ONE.replace(", max_increase: 1", "")))
    vr = verify_certificate(cert, arb, check_hash=False)
    assert vr.records[0].verified  # the inequalities hold …
    assert not vr.verified and any("nothing in the certificate proves" in p for p in vr.problems)
    assert covers_age(1, 1, 0, 3) and not covers_age(1, None, 0, 3) and not covers_age(1, 2, 0, 3)
    assert covers_age(3, None, 0, 3)  # every transition an edge: the arbitrary model


def test_a_jumping_witness_does_not_refute_the_age_model():
    """A witness record whose delay rises by more than max_increase (cyclically) proves the
    arbitrary model unstable, never the age model."""
    from fractions import Fraction

    text = (ROOT / "examples/age-model.yaml").read_text()
    age = fleet_data(load_fleet(text))
    arb = fleet_data(load_fleet(text.replace(", max_increase: 1", "")))
    seq = tuple(ModeRef("pair", d) for d in (1, 4, 3))
    rec = CertificateRecord("witness", seq, 4, (Fraction(1008, 1000),))
    for data, verified in ((arb, True), (age, False)):
        vr = verify_certificate(Certificate(data, fleet_hash(data), (rec,)), data)
        assert vr.verified is verified, vr.problems
    assert signal_allowed([1, 2, 3, 4, 3], 1) and not signal_allowed([1, 4, 3], 1)


def test_two_derivations_of_the_inequalities_agree():
    """auvform.pathcert (the verifier's) and auvform.agemodel.age_problem (the solver's) list the
    same inequalities, written independently."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        lo = int(rng.integers(0, 3))
        ds = list(range(lo, lo + int(rng.integers(1, 6))))
        tops = ["a", "b"][: int(rng.integers(1, 3))]
        modes = [(t, d) for t in tops for d in ds]
        m = int(rng.integers(1, 4))
        p = age_problem([np.eye(1)] * len(modes), [d for _t, d in modes], m)
        mine = {(p.nodes[i], p.nodes[j], a) for i, j, a in p.constraints}
        assert mine == set(node_constraints(ds, modes, m))


@pytest.mark.slow
def test_cli_writes_and_verifies_a_solved_path_dependent_certificate(tmp_path):
    """End to end: a fleet without a common quadratic function, certified under the age model
    by one function per delay node, saved, re-checked by `auvform verify`; an edit fails."""
    fleet = tmp_path / "pair.yaml"
    fleet.write_text(
        "version: 1\nfollowers: 2\ntopologies:\n  - leader: [1, 2]\n    edges: [[1, 2], [2, 1]]\n"
        "gains: {alpha: 0.5038, beta: 2.5107, T: 0.2}\n"
        "delay: {min: 1, max: 4, varying: true, max_increase: 1}\n"
    )
    cert = tmp_path / "pair.cert.json"
    r = runner.invoke(
        app, ["certify", str(fleet), "--no-simulate", "--save-certificate", str(cert)]
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(cert.read_text())
    assert [x["kind"] for x in doc["records"]] == ["path-dependent"]
    assert runner.invoke(app, ["verify", str(cert), str(fleet)]).exit_code == 0
    doc["records"][0]["matrices"][1]["rows"][0][0] -= 10**9
    cert.write_text(json.dumps(doc))
    r = runner.invoke(app, ["verify", str(cert), str(fleet)])
    assert r.exit_code == 1 and "NOT VERIFIED" in r.output
