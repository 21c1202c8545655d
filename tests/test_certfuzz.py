"""Grammar-based fuzzing of certificate files (issue 23): crafted certificates against stable and
unstable fleets, judged by an oracle independent of `auvform.verify`.

The cases come from tests/certgen.py (auvform's own certificates and witnesses of the small
fleets of tests/certpool.py, mutated: records, modes, numbers, sizes, kinds, fleet data with and
without the hash), the verdicts are judged by tests/certjudge.py (exact single modes, products
on the full lift, the file's own matrices re-checked on the oracle's reduced lift). A case
fails on a false VERIFIED (a proof of stability for an unstable fleet), a false REJECTED (a
proof of instability for a stable fleet), a verified file whose records do not prove what it
says, a traceback, a hang (CPU time over the bound), memory over RLIMIT_AS = 1 GiB, a wrong
exit code of ``auvform verify`` (0 only for a proof of what ``--expect`` says, by default
stability; 1 not verified or the other verdict; 2 invalid input) or of the gate, or more than
one line on stderr.

The CI profile runs 1,000 cases in-process (every 20th also through ``auvform verify``, every
100th through ``auvform certify --certificates``); it catches, by hand-planted bugs in a copy of
the verifier, a witness growth ≤ 1 accepted, the last mode of a quadratic record left
unchecked, and a dwell record covering a shorter dwell. ``AUVFORM_CERTFUZZ_CASES=10000`` runs
the long profile on the whole pool; bench/certfuzz.py prints its counts.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from tests import certgen as G
from tests import certjudge as J
from tests import certpool as P

CASES = int(os.environ.get("AUVFORM_CERTFUZZ_CASES", "0"))
LONG = CASES > 0


@pytest.fixture(scope="module")
def seeds(tmp_path_factory: pytest.TempPathFactory) -> list[P.Seed]:
    return P.make_seeds(not LONG, tmp_path_factory.mktemp("seeds"))


@pytest.fixture(scope="module")
def judge(seeds: list[P.Seed]) -> J.Judge:
    return J.Judge(seeds)


# --------------------------------------------------------------------------- the oracle itself


def test_the_oracle_decides_every_pool_fleet_as_labelled(seeds, judge):
    for f in G.POOL:
        if f.quick or LONG:
            assert judge.truth(J.pool_spec(f.name)).status == f.truth, f.name


def test_the_oracles_reduced_modes_are_auvforms(seeds):
    """Two builders written apart (R = V⁺ΦV from tests/oracle.py's full lift, and
    `auvform.verify.mode_matrix`) agree exactly: a bug in either shows up here."""
    from auvform.certificate import fleet_data
    from auvform.config import loads
    from auvform.verify import mode_matrix

    for name in ("delay-vary-stable", "delay-switch-stable", "paper-example-3", "dwell-8"):
        f = G.BY_NAME[name]
        spec = J.pool_spec(name)
        data = fleet_data(loads(f.yaml, f"{name}.yaml"))
        m = J.Modes(spec)
        L = None if spec.delay is None else spec.delay[1]
        from tests.oracle import letters

        for x in letters(spec):
            mine = m.reduced(x, L)
            theirs = mode_matrix(data, spec.topologies[x.topology].name, x.delay, L)
            assert mine == theirs, (name, x)


def test_the_judges_positive_definiteness_is_the_oracles():
    """Leading minors by flint determinants (`certjudge._pd`) against tests/oracle.py's Gaussian
    elimination, on random symmetric matrices at and around singularity."""
    import random

    from flint import fmpq, fmpq_mat

    from tests.oracle import exact_positive_definite

    rng = random.Random(3)
    seen = set()
    for _ in range(300):
        n = rng.randint(1, 6)
        A = fmpq_mat(
            [[fmpq(rng.randint(-5, 5), rng.randint(1, 4)) for _ in range(n)] for _ in range(n)]
        )
        S = A.transpose() * A
        for i in range(n):
            S[i, i] -= fmpq(rng.randint(0, 8), rng.randint(1, 3))
        seen.add(J._pd(S))
        assert J._pd(S) == exact_positive_definite(S)
    assert seen == {True, False}


def test_the_hash_is_the_documented_one(seeds):
    for s in seeds:
        assert P.hash_of(s.doc["fleet"]) == s.doc["fleet_hash"], s.name


def test_the_judge_flags_false_verdicts(seeds, judge):
    """A verifier that said "verified" for an unstable fleet, or "rejected" for a stable one, is
    caught (the judge, not the verifier, is under test: its inputs are made up)."""
    by = {s.name: s for s in seeds}
    bogus = json.loads(json.dumps(by["switch-stable/auvform"].doc))
    rows = bogus["records"][0]["matrices"][0]["rows"]
    rows[0][0] = -rows[0][0]  # P no longer positive definite: no proof of a true statement
    for seed_name, doc, outcome, kind in (
        ("switch-unstable/exact-schur", None, "verified", "false-verified"),
        ("long-decimals/exact-schur", None, "verified", "false-verified"),
        ("switch-stable/auvform", bogus, "verified", "unproven-verified"),
        ("fixed-stable/witness-0-None", None, "rejected", "false-rejected"),
        ("delay-switch-stable/auvform", None, "rejected", "false-rejected"),
        ("switch-unstable/witness-0-None", None, "rejected", "unproven-rejected"),
        ("switch-stable/auvform", None, "verified", None),
        ("switch-unstable/auvform", None, "rejected", None),
    ):
        s = by[seed_name]
        data = json.dumps(doc or s.doc).encode()
        case = G.Case(0, 0, s.name, ("made-up",), data, s.fleet, True)
        rep = J.Report()
        msg = {"outcome": outcome, "used": {"gains": [], "followers": 0}, "roundtrip": True}
        J._judge_verdict(
            rep, judge, case, msg, lambda k, d, rep=rep: rep.findings.append((k, {}, d))
        )
        assert [k for k, _, _ in rep.findings] == ([kind] if kind else []), (
            seed_name,
            rep.findings,
        )


def test_the_generator_is_deterministic(seeds):
    for i in (0, 7, 123):
        assert G.make_case(seeds, 5, i) == G.make_case(seeds, 5, i)
    assert G.make_case(seeds, 5, 1).data != G.make_case(seeds, 6, 1).data


# --------------------------------------------------------------------------- the fuzz run


def _run(seeds, judge, tmp_path, count: int, cli_every: int, gate_every: int) -> J.Report:
    jobs = J.jobs_for(20261218, count, cli_every, gate_every)
    return J.run(seeds, jobs, tmp_path / "run", judge, workers=2)


def _explain(rep: J.Report, seeds, out: Path) -> str:
    dirs = J.dump(rep, seeds, out)
    lines = [*J.summary(rep), f"{len(rep.findings)} findings; first cases in {out}:"]
    for (kind, job, detail), _ in zip(rep.findings[:12], range(12)):
        case = G.make_case(seeds, job["seed"], job["index"])
        lines.append(
            f"  {kind} [{job['mode']} #{job['index']}] {case.base} {list(case.ops)} "
            f"target={case.target} hash={case.check_hash}: {detail[:200]}"
        )
    lines += [f"  {d}" for d in dirs[:12]]
    return "\n".join(lines)


def test_crafted_certificates_get_true_verdicts(seeds, judge, tmp_path):
    count = CASES or 1000
    rep = _run(seeds, judge, tmp_path, count, 10 if LONG else 20, 20 if LONG else 100)
    c = rep.counts
    assert c["inproc:cases"] == count
    # the grammar reaches every answer: refused as invalid, not verified, and both verdicts
    for outcome in ("invalid", "not-verified", "verified", "rejected"):
        assert c[f"inproc:{outcome}"] > 0, (outcome, dict(c))
    assert not rep.findings, _explain(rep, seeds, tmp_path / "findings")


@pytest.mark.skipif(not LONG, reason="set AUVFORM_CERTFUZZ_CASES for the long run")
def test_long_profile_is_on():
    assert CASES >= 1
