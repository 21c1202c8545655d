"""The records of large fleets and of strongly connected components (auvform/verifysparse.py):
``enclosure``, ``components`` and ``block-witness`` written by certify, re-checked by the
verifier, and refused when edited; the verifier's own definiteness proof never overclaims."""

from __future__ import annotations

import json
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import auvform.verifysparse as vs
from auvform.certbuild import certificate_from_result
from auvform.certificate import (
    Certificate,
    dumps,
    fleet_data,
    fleet_hash,
    loads,
)
from auvform.certification import CertifyOptions, certify
from auvform.cli import app
from auvform.large import SparseTopology
from auvform.verify import verification_work, verify_certificate

from .sparsefleets import beta_for, ring, sparse_fleet, write_fleet

runner = CliRunner()
G = (0.25, 0.92, 0.2)


def tree(n: int, seed: int = 1) -> SparseTopology:
    """A random directed tree: follower k + 1 hears an earlier one; follower 1 the leader."""
    par = np.random.default_rng(seed).integers(0, np.arange(1, n))
    return SparseTopology.from_arrays("t", n, np.array([0]), np.arange(1, n), par)


def path(n: int) -> SparseTopology:
    k = np.arange(n - 1)
    return SparseTopology.from_arrays("p", n, np.array([0]), np.r_[k, k + 1], np.r_[k + 1, k])


def saved(fleet: Any) -> tuple[Any, Certificate]:
    """certify, the certificate it writes, through its JSON text (what the file holds)."""
    r = certify(fleet, CertifyOptions(simulate=False))
    cert = certificate_from_result(r, fleet)
    assert cert is not None, r.message
    return r, loads(dumps(cert), "c.json")


CASES = {
    # name: (fleet, verdict, record kind)
    "enclosure": (lambda: sparse_fleet(ring(400, 4), G), "certified", "enclosure"),
    "tree": (lambda: sparse_fleet(tree(300), G), "certified", "enclosure"),
    "rayleigh": (
        lambda: sparse_fleet(path(129), (0.25, beta_for(3.999), 0.2)),
        "rejected",
        "block-witness",
    ),
    "components": (
        lambda: sparse_fleet(tree(300), G, "delay: {min: 0, max: 3, varying: false}\n"),
        "certified",
        "components",
    ),
    "varying": (
        lambda: sparse_fleet(tree(300), G, "delay: {min: 0, max: 2, varying: true}\n"),
        "certified",
        "components",
    ),
    "block-witness": (
        lambda: sparse_fleet(
            tree(300), (0.9, 0.92, 0.5), "delay: {min: 0, max: 8, varying: false}\n"
        ),
        "rejected",
        "block-witness",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_each_record_kind_round_trips_and_verifies(name: str) -> None:
    make, verdict, kind = CASES[name]
    fleet = make()
    r, cert = saved(fleet)
    assert r.verdict == verdict and [x.kind for x in cert.records] == [kind], r.message
    assert "()" not in r.message and r.method in ("large enclosure", "large blocks", "components")
    v = verify_certificate(cert, fleet_data(fleet))
    assert v.verified and v.verdict == verdict, v.problems
    # the text is a fixed point: what was read writes the same file
    assert dumps(cert) == dumps(loads(dumps(cert)))


def _edited(cert: Certificate, **changes: Any) -> Certificate:
    return replace(cert, records=(replace(cert.records[0], **changes),))


def test_an_edited_enclosure_is_refused() -> None:
    fleet = CASES["enclosure"][0]()
    _, cert = saved(fleet)
    rec = cert.records[0]
    hi = rec.payload.hi
    assert hi.method == "weights" and len(hi.weights) == 400
    # weighted Gershgorin: any positive weights bound λ_max, but a wild vector bounds it badly
    bad = tuple(1 if k % 2 else 2**40 for k in range(400))
    edited = replace(rec.payload, hi=replace(hi, weights=bad))
    v = verify_certificate(_edited(cert, payload=edited), fleet_data(fleet))
    assert not v.verified
    # a stated rate below the true one is refused, too
    v = verify_certificate(_edited(cert, gammas=(Fraction(9, 10),)), fleet_data(fleet))
    assert not v.verified


def test_an_edited_rayleigh_vector_is_refused() -> None:
    fleet = CASES["rayleigh"][0]()
    _, cert = saved(fleet)
    p = cert.records[0].payload
    flat = replace(p, vector=tuple(1 for _ in p.vector))  # quotient ≈ 1/129: far below λ*
    v = verify_certificate(_edited(cert, payload=flat), fleet_data(fleet))
    assert not v.verified and "does not hold" in " ".join(v.problems)


def test_a_block_witness_on_a_stable_delay_is_refused() -> None:
    fleet = CASES["block-witness"][0]()
    _, cert = saved(fleet)
    rec = cert.records[0]
    (m,) = rec.modes
    assert m.delay == 2
    v = verify_certificate(_edited(cert, modes=(replace(m, delay=0),)), fleet_data(fleet))
    assert not v.verified


def test_components_must_cover_every_component_of_the_fleet() -> None:
    """The record's parts are per distinct component: a fleet with a component none of them
    is (a two-follower cycle) is not covered, even with its hash recomputed."""
    fleet = CASES["components"][0]()
    _, cert = saved(fleet)
    t = tree(300)
    coo = t.adjacency.tocoo()
    i, j = np.r_[coo.row, 1], np.r_[coo.col, int(coo.row[0])]  # 2 ↔ its parent: a 2-cycle
    other = sparse_fleet(
        SparseTopology.from_arrays("t", 300, np.array([0]), i, j),
        G,
        "delay: {min: 0, max: 3, varying: false}\n",
    )
    data = fleet_data(other)
    forged = replace(cert, fleet=data, fleet_hash=fleet_hash(data))
    v = verify_certificate(forged, data)
    assert not v.verified


def test_enclosure_work_is_linear_in_the_edges() -> None:
    """The verifier's work model (auvform.verify.verification_work) of an enclosure grows like
    the edges: a ring twice as long costs about twice as much."""
    works = []
    for n in (2000, 4000, 8000):
        _, cert = saved(sparse_fleet(ring(n, 4), G))
        works.append(verification_work(cert))
    assert 1.8 < works[1] / works[0] < 2.2 and 1.8 < works[2] / works[1] < 2.2, works


@settings(max_examples=25, deadline=None)
@given(
    st.integers(20, 80),
    st.integers(0, 10**6),
    st.sampled_from([(0.25, 0.92, 0.2), (0.3, 0.5, 0.3), (0.9, 0.92, 0.5)]),
    st.sampled_from(["", "delay: {min: 0, max: 2, varying: false}\n"]),
)
def test_what_certify_writes_for_a_sparse_fleet_verifies(
    n: int, seed: int, g: tuple[float, float, float], delay: str
) -> None:
    """Random trees and random undirected graphs on the sparse path: whenever certify decides
    and writes a record, the verifier re-checks it and reaches the same verdict."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        top = tree(n, seed)
    else:
        a = np.triu(rng.random((n, n)) < 3 / n, 1)
        a[np.arange(n - 1), np.arange(1, n)] = True  # connected
        i, j = np.nonzero(a | a.T)
        top = SparseTopology.from_arrays("u", n, rng.choice(n, 2, replace=False), i, j)
    fleet = sparse_fleet(top, g, delay)
    r = certify(fleet, CertifyOptions(simulate=False))
    if r.verdict == "inconclusive":
        return
    cert = certificate_from_result(r, fleet)
    if cert is None:
        return
    v = verify_certificate(loads(dumps(cert)), fleet_data(fleet))
    assert v.verified and v.verdict == r.verdict, (r.method, v.problems)


# ----------------------------------------------------------------------------- the proof


def ring_m(n: int) -> sp.csr_matrix:
    """An even ring with a leader link at every follower: M = 3I − A, spectrum [1, 5] exactly."""
    k = np.arange(n)
    A = sp.csr_matrix((np.ones(2 * n), (np.r_[k, k], np.r_[(k + 1) % n, (k - 1) % n])), (n, n))
    return (sp.diags(np.full(n, 3.0)) - A).tocsr()


@pytest.mark.parametrize("n", [8, 16, 64, 256])
def test_banded_definite_never_proves_an_indefinite_matrix(n: int) -> None:
    """H = M − (1 + μ)I has λ_min = −μ exactly, indefinite by less than the rounding of a
    Cholesky factorization, which may then complete: the verifier's proof must still fail.
    """
    M = ring_m(n)
    for e in range(38, 50):
        mu = 2.0**-e
        H = (M - sp.diags(np.full(n, 1.0 + mu))).tocsr()
        assert Fraction(float(H.diagonal()[0])) == 2 - Fraction(mu)  # H is exact
        ok, why = vs.banded_definite(H, 4)
        assert not ok, (n, e)
    ok, why = vs.banded_definite((M - sp.diags(np.full(n, 0.5))).tocsr(), 4)
    assert ok, why  # λ_min = 0.5: proven (the test is not vacuous)


def _quadratic_form(H: sp.csr_matrix, x: np.ndarray) -> Fraction:
    """xᵀHx in exact rational arithmetic (x and H as the doubles they are)."""
    coo = H.tocoo()
    q = [Fraction(float(v)) for v in x]
    return sum(
        (q[i] * Fraction(float(v)) * q[j] for i, j, v in zip(coo.row, coo.col, coo.data)),
        Fraction(0),
    )


def test_banded_definite_refuses_indefinite_matrices_that_floating_cholesky_factors() -> None:
    """Random banded H = A − λ̂_min I, proven indefinite exactly (xᵀHx < 0 for the rounded
    eigenvector x); on some of them LAPACK's Cholesky runs to completion (the case the proof
    exists for). The verifier must refuse every one. (Planted by hand once: factoring H
    without the shift s in `banded_definite` turned this red.)"""
    import scipy.linalg as sl

    completed = 0
    for seed in range(120):
        rng = np.random.default_rng(seed)
        n, b = int(rng.integers(10, 60)), int(rng.integers(1, 5))
        A = np.zeros((n, n))
        for d in range(1, b + 1):
            A[np.arange(n - d), np.arange(d, n)] = rng.standard_normal(n - d) * 10.0 ** rng.uniform(
                -2, 2, n - d
            )
        A = A + A.T + np.diag(rng.standard_normal(n))
        w, V = np.linalg.eigh(A)
        H = A - w[0] * np.eye(n)
        Hs = sp.csr_matrix(H)
        if not _quadratic_form(Hs, V[:, 0]) < 0:
            continue  # not proven indefinite
        try:
            sl.cholesky(H, lower=False)
        except np.linalg.LinAlgError:
            continue
        completed += 1
        ok, _ = vs.banded_definite(Hs, n)
        assert not ok, seed
    assert completed >= 3  # 8 of these 120 seeds


def test_cli_saves_and_verifies_a_large_fleet(tmp_path: Path) -> None:
    k = np.arange(600)
    f = write_fleet(
        tmp_path,
        "ring",
        600,
        np.r_[k, (k + 1) % 600],
        np.r_[(k + 1) % 600, k],
        np.arange(0, 600, 4),
        "gains: {alpha: 0.25, beta: 0.92, T: 0.2}\n",
    )
    out = tmp_path / "c.json"
    r = runner.invoke(
        app, ["certify", str(f), "-q", "--no-simulate", "--save-certificate", str(out)]
    )
    assert r.exit_code == 0, r.output
    assert json.loads(out.read_text())["records"][0]["kind"] == "enclosure"
    r = runner.invoke(app, ["verify", str(out), str(f), "--format", "json"])
    assert r.exit_code == 0, r.output


# ----------------------------------------------------------------------------- hostile files


def _doc(name: str) -> dict[str, Any]:
    fleet = CASES[name][0]()
    return json.loads(dumps(saved(fleet)[1]))


def _refused(doc: dict[str, Any], fragment: str) -> None:
    from auvform.certificate import CertificateError

    with pytest.raises(CertificateError) as e:
        loads(json.dumps(doc), "c.json")
    assert fragment in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_hostile_enclosure_payloads_are_refused_with_one_line() -> None:
    doc = _doc("enclosure")
    hi = doc["records"][0]["symmetric"]["hi"]
    for bad in (0, -3, 2**60, 1.5, "7"):
        hi["weights"][5] = bad
        _refused(doc, "records[0].symmetric.hi.weights")
    hi["weights"][5] = 1
    doc["records"][0]["blocks"] = "guess"
    _refused(doc, "records[0].blocks")


def test_hostile_block_witness_payloads_are_refused_with_one_line() -> None:
    doc = _doc("rayleigh")
    rec = doc["records"][0]
    rec["vector"] = rec["vector"][:-1]
    _refused(doc, "one entry per follower")
    doc = _doc("rayleigh")
    doc["records"][0]["followers"][3] = 10**6
    _refused(doc, "records[0].followers")
    doc = _doc("rayleigh")
    f = doc["records"][0]["followers"]
    f[2], f[3] = f[3], f[2]
    _refused(doc, "increasing order")


def test_components_do_not_nest() -> None:
    """A part holds a dense record kind; a components record inside one is refused before it
    is read, so no nesting depth reaches the reader (a file of 64 MB nests ~10⁶ deep)."""
    doc = _doc("components")
    rec = doc["records"][0]
    inner = json.loads(json.dumps(rec))
    for _ in range(3):
        inner = {**rec, "parts": [{"followers": [1], "record": inner}]}
    doc["records"][0] = inner
    _refused(doc, "records[0].parts[0].record.kind")


def test_a_deeply_nested_store_file_is_one_line(tmp_path: Path) -> None:
    doc = _doc("components")
    rec = doc["records"][0]
    text = json.dumps({**doc, "records": ["@"]})
    nest = '{"kind": "components", "parts": [{"followers": [1], "record": ' * 20000
    nest += json.dumps(rec) + "}]}" * 20000
    (tmp_path / "c.json").write_text(text.replace('"@"', nest))
    r = runner.invoke(app, ["verify", str(tmp_path / "c.json")])
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output
    assert r.output.count("\n") == 1, r.output


def test_every_record_kind_has_a_work_estimate() -> None:
    """auvform.verify._record_work knows every kind the reader accepts (a new kind without an
    estimate raises instead of passing as one determinant)."""
    from auvform.certificate import KINDS, CertificateRecord, ModeRef
    from auvform.verify import _record_work

    covered = set()
    for name in sorted(CASES):
        fleet = CASES[name][0]()
        _, cert = saved(fleet)
        for rec in cert.records:
            assert 0 < _record_work(rec, 2, cert.fleet) < float("inf")
            covered.add(rec.kind)
    assert covered == {"enclosure", "components", "block-witness"}
    m = (ModeRef("t", None),)
    for kind in sorted(set(KINDS) - covered):
        rec = CertificateRecord(kind, m, None, (Fraction(1, 2),), dwell=1, max_increase=1)
        assert 0 < _record_work(rec, 4) < float("inf"), kind
    with pytest.raises(ValueError, match="no work estimate"):
        _record_work(CertificateRecord("product-bound", m, None, ()), 4)
    with pytest.raises(ValueError, match="fleet data"):
        _record_work(cert.records[0], 4)
