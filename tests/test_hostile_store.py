"""The certificate store, edge files and outputs under attack (issue 23's failure classes).

In a real repository the store (``certify --certificates DIR``) and the edge files are
committed beside the fleet files, so whoever opens a pull request controls them. Every case
here must end in one line, exit 2 (or 1 where the input is valid and the answer "not proven"),
no traceback, in seconds and bounded memory, and nothing written outside the named outputs.
Each case runs in a subprocess with a time limit and an address-space cap (1 GiB), so a hang or
a memory blow-up fails the test instead of the machine.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from auvform.certificate import CertificateError, loads
from auvform.verify import MAX_VERIFY_WORK, verification_work, verify_certificate

from .conftest import CONFIGS, ROOT

CERTS = ROOT / "certs"
EX3 = CONFIGS / "paper-example-3.yaml"
LIMIT_S = 30  # generous for a loaded 2-core runner; the targets are < 10 s
MEMORY = 1 << 30


def _cap() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY * 3, MEMORY * 3))  # python + numpy mappings


def run(*args: object, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    """``auvform ARGS`` in a child with a time limit and an address-space cap."""
    return subprocess.run(
        [sys.executable, "-m", "auvform", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=LIMIT_S,
        preexec_fn=_cap,
        check=False,
    )


def one_line(r: subprocess.CompletedProcess[str], code: int, fragment: str) -> None:
    err = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error")]
    assert r.returncode == code, (r.returncode, r.stderr[-500:])
    assert "Traceback" not in r.stderr + r.stdout
    if code == 2:
        assert len(err) == 1 and fragment in err[0], r.stderr[-500:]
    else:
        assert fragment in r.stdout + r.stderr, (r.stdout[-500:], r.stderr[-500:])


def ex3_doc() -> dict:
    return json.loads((CERTS / "paper-example-3.cert.json").read_text())


def write_cert(path: Path, doc: dict) -> Path:
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- numbers


@pytest.mark.parametrize(
    ("where", "value", "message"),
    [
        ("gain", "1e999999999", "exponent out of range"),
        ("gamma", "1e-999999999", "exponent out of range"),
        ("gamma", "9" * 300, "number too long"),
    ],
)
def test_huge_decimals_are_refused_before_conversion(tmp_path, where, value, message):
    doc = ex3_doc()
    if where == "gain":
        doc["fleet"]["gains"]["alpha"] = value
    else:
        doc["records"][0]["gammas"] = [value]
    r = run("verify", write_cert(tmp_path / "x.cert.json", doc))
    one_line(r, 2, message)


def test_a_million_digit_integer_is_one_line(tmp_path):
    import re

    text = (CERTS / "paper-example-3.cert.json").read_text()
    text = re.sub(r'"denominator": [0-9]+', '"denominator": ' + "7" * 10**6, text, count=1)
    (tmp_path / "x.cert.json").write_text(text, encoding="utf-8")
    one_line(run("verify", tmp_path / "x.cert.json"), 2, "more than 40 digits")


@pytest.mark.parametrize("version", ["1.0", "true"])
def test_certificate_version_must_be_the_integer_1(version):
    text = (CERTS / "paper-example-3.cert.json").read_text()
    text = text.replace('"version": 1', f'"version": {version}', 1)
    with pytest.raises(CertificateError, match="unsupported version"):
        loads(text)


@pytest.mark.parametrize("version", ["1.0", "1e0"])
def test_fleet_version_must_be_the_integer_1(write, version):
    p = write(
        f"""
        version: {version}
        followers: 1
        topologies: [{{leader: [1], edges: []}}]
        gains: {{alpha: 0.25, beta: 0.92, T: 0.2}}
        """
    )
    one_line(run("certify", p, "--no-simulate"), 2, "version: expected the integer 1")


def test_scale_of_400_octaves_is_not_an_internal_error():
    doc = ex3_doc()
    N = len(doc["records"][0]["matrices"][0]["rows"])
    doc["records"][0]["scale"] = [400 if i % 2 else -400 for i in range(N)]
    vr = verify_certificate(loads(json.dumps(doc)))
    assert not vr.verified and vr.problems


# --------------------------------------------------------------------------- work bounded


def test_a_mode_listed_200000_times_is_refused_when_read():
    doc = ex3_doc()
    doc["records"][0]["modes"] = [{"topology": "degraded", "delay": 1}] * 200_000
    with pytest.raises(CertificateError, match="more than 816 modes"):
        loads(json.dumps(doc))
    doc["records"][0]["modes"] = [{"topology": "degraded", "delay": 1}] * 2
    with pytest.raises(CertificateError, match="listed twice"):
        loads(json.dumps(doc))


def _fleet_doc(followers: int, d_max: int) -> dict:
    """The embedded fleet of a certificate: a directed chain led at follower 1."""
    n = followers
    adj = [[1 if j == i - 1 else 0 for j in range(n)] for i in range(n)]
    return {
        "name": "chain",
        "followers": n,
        "topologies": [{"name": "chain", "leader_links": [1] + [0] * (n - 1), "adjacency": adj}],
        "gains": {"alpha": "0.068", "beta": "0.272", "T": "0.2"},
        "delay": {"min": 0, "max": d_max, "varying": True},
        "dwell": None,
    }


def _doc(fleet: dict, records: list[dict]) -> dict:
    from auvform.certificate import _fleet, _Reader, fleet_hash

    return {
        "format": "auvform-certificate",
        "version": 1,
        "fleet_hash": fleet_hash(_fleet(_Reader("t"), fleet)),
        "fleet": fleet,
        "records": records,
    }


def test_a_thousand_exact_schur_records_of_a_200_state_mode(tmp_path):
    """1,000 copies of one record on a 200×200 mode are checked once (was: over 120 s), and
    200-state records of every delay of a long lift are refused from their sizes alone, before
    any arithmetic."""
    import time

    fleet = _fleet_doc(20, 8)  # reduced lift n (d_max + 2) = 200
    rec = {"kind": "exact-schur", "modes": [{"topology": "chain", "delay": 8}], "d_max": 8}
    doc = _doc(fleet, [{**rec, "gammas": [], "matrices": []}] * 1000)
    t0 = time.perf_counter()
    r = run("verify", write_cert(tmp_path / "x.cert.json", doc))
    assert time.perf_counter() - t0 < LIMIT_S
    one_line(r, 1, "nothing in the certificate proves")  # one mode cannot cover varying delay
    many = [
        {**rec, "modes": [{"topology": "chain", "delay": d}], "gammas": [], "matrices": []}
        for d in range(9)
    ]
    big = loads(json.dumps(_doc(fleet, [dict(m, d_max=8) for m in many])))
    assert verification_work(big) > MAX_VERIFY_WORK  # nine 200-state modes: refused unread
    assert "too large to re-check" in verify_certificate(big).problems[0]


def test_a_period_of_1e_minus_400_is_decided_in_seconds(tmp_path):
    """T = 10⁻⁴⁰⁰ puts every root within 2⁻¹⁰⁰⁰ of 1: the ball isolation would need thousands
    of bits (found by bench/certfuzz.py: over 100 s); it gives up at its precision cap and the
    Schur–Cohn recursion decides, exactly, in milliseconds. The same record at T = 0.2 holds."""
    degraded = {  # the paper's degraded topology (Example 2): B + L has 4 distinct eigenvalues
        "name": "degraded",
        "leader_links": [1, 0, 0, 0],
        "adjacency": [[0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0]],
    }
    fleet = _fleet_doc(4, 0) | {"delay": None, "topologies": [degraded]}
    rec = {"kind": "exact-schur", "modes": [{"topology": "degraded", "delay": None}]}
    rec |= {"gammas": [], "matrices": [], "d_max": None}
    tiny = fleet | {"gains": {"alpha": "0.25", "beta": "0.92", "T": "1e-400"}}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = run("verify", write_cert(tmp_path / "tiny.cert.json", _doc(tiny, [rec])))
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    assert cpu < 8.0, cpu  # CPU seconds of the child (about 1 s, most of it imports), not load
    assert r.returncode == 0, (r.stdout, r.stderr)  # the roots 1 − O(T) are inside
    assert "VERIFIED" in r.stdout and "Traceback" not in r.stderr
    cert = loads(json.dumps(_doc(tiny, [rec])))
    small = loads(json.dumps(_doc(fleet, [rec])))
    assert verification_work(cert) > 100 * verification_work(small)  # the bits are counted


def test_repeated_records_are_checked_once():
    doc = ex3_doc()
    doc["records"] = doc["records"] * 50
    cert = loads(json.dumps(doc))
    one = loads(json.dumps(ex3_doc()))
    assert verification_work(cert) == verification_work(one)
    assert verify_certificate(cert).verified


@pytest.mark.parametrize(("tau", "modes_per_topology"), [(100_000, 1), (12, 2)])
def test_dwell_records_whose_products_explode_are_refused(tmp_path, tau, modes_per_topology):
    """τ = 100,000 (exact powers with entries 10⁵ times as long) and 2¹² = 4,096 products of
    τ modes: estimated before the work and refused (were: over 120 s)."""
    n = 4
    adj = [[0] * n for _ in range(n)]
    tops = [
        {"name": name, "leader_links": links, "adjacency": adj}
        for name, links in (("a", [1, 1, 1, 1]), ("b", [1, 1, 1, 0]))
    ]
    d_max = modes_per_topology - 1
    fleet = {
        "name": "d",
        "followers": n,
        "topologies": tops,
        "gains": {"alpha": "0.25", "beta": "0.92", "T": "0.2"},
        "delay": None if modes_per_topology == 1 else {"min": 0, "max": d_max, "varying": True},
        "dwell": tau,
    }
    N = 2 * n if modes_per_topology == 1 else n * (d_max + 2)
    eye = {"denominator": 1, "rows": [[int(i == j) for j in range(N)] for i in range(N)]}
    modes = [
        {"topology": t, "delay": None if modes_per_topology == 1 else d}
        for t in ("a", "b")
        for d in range(modes_per_topology)
    ]
    rec = {
        "kind": "dwell",
        "modes": modes,
        "d_max": None if modes_per_topology == 1 else d_max,
        "gammas": ["0.99"],
        "matrices": [eye, eye],
        "dwell": tau,
    }
    r = run("verify", write_cert(tmp_path / "x.cert.json", _doc(fleet, [rec])))
    one_line(r, 1, "too large to re-check")


# --------------------------------------------------------------------------- the store


def _store_with(tmp_path: Path, make) -> tuple[Path, Path]:
    store = tmp_path / "store"
    store.mkdir()
    fleet = tmp_path / "fleets" / "paper-example-2.yaml"
    fleet.parent.mkdir()
    fleet.write_text((CONFIGS / "paper-example-2.yaml").read_text(), encoding="utf-8")
    make(store / "paper-example-2.cert.json")
    return store, fleet


def test_a_fifo_in_the_store_neither_hangs_nor_is_written(tmp_path):
    store, fleet = _store_with(tmp_path, os.mkfifo)
    r = run("certify", fleet, "--no-simulate", "--certificates", store, "-f", "json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)["results"][0]
    assert res["verdict"] == "certified" and res["certificate"] == "re-solved"
    check = next(c for c in res["checks"] if c["name"] == "certificate")
    assert "FIFO" in check["summary"]
    assert (store / "paper-example-2.cert.json").is_fifo()  # not replaced by a write either


def test_a_store_link_to_dev_zero_is_refused_and_never_followed(tmp_path):
    store, fleet = _store_with(tmp_path, lambda p: p.symlink_to("/dev/zero"))
    r = run("certify", fleet, "--no-simulate", "--certificates", store, "-f", "json")
    res = json.loads(r.stdout)["results"][0]
    assert r.returncode == 0 and res["certificate"] == "re-solved"
    check = next(c for c in res["checks"] if c["name"] == "certificate")
    assert "symbolic link out of" in check["summary"]


def test_a_store_link_out_of_the_folder_does_not_overwrite_its_target(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    store, fleet = _store_with(tmp_path, lambda p: p.symlink_to("../victim.txt"))
    r = run("certify", fleet, "--no-simulate", "--certificates", store)
    assert r.returncode == 0, r.stderr
    assert victim.read_text() == "precious\n"
    stored = store / "paper-example-2.cert.json"
    assert not stored.is_symlink() and json.loads(stored.read_text())["format"]


def test_a_stored_witness_claiming_growth_below_one_does_not_reject_a_stable_fleet(tmp_path):
    """Issue 23: a witness record with a claimed growth of 0.5 for a stable fleet was verified
    ("VERIFIED (a rejection)") and made the gate say REJECTED."""
    doc = ex3_doc()
    doc["records"] = [
        {
            "kind": "witness",
            "modes": [{"topology": "degraded", "delay": 1}],
            "d_max": 4,
            "gammas": ["0.5"],
            "matrices": [],
        }
    ]
    store = tmp_path / "store"
    store.mkdir()
    write_cert(store / "paper-example-3.cert.json", doc)
    one_line(run("verify", store / "paper-example-3.cert.json"), 2, "growth above 1")
    r = run("certify", EX3, "--no-simulate", "--certificates", store, "-f", "json")
    res = json.loads(r.stdout)["results"][0]
    assert r.returncode == 0 and res["verdict"] == "certified", r.stderr


# --------------------------------------------------------------------------- edge files


def _large_fleet(folder: Path, topologies: list[str], n: int = 200) -> Path:
    tops = "\n".join(f"  - {{leader: [1], edges_file: {name}}}" for name in topologies)
    p = folder / "large.yaml"
    p.write_text(
        f"version: 1\nfollowers: {n}\ntopologies:\n{tops}\n"
        "gains: {alpha: 0.068, beta: 0.272, T: 0.2}\n",
        encoding="utf-8",
    )
    return p


def test_a_one_line_csv_is_refused_without_reading_the_line(tmp_path):
    (tmp_path / "e.csv").write_bytes(b"1,2," * 1000 + b"\n")  # 2,001 fields on 4 KB
    one_line(run("certify", _large_fleet(tmp_path, ["e.csv"]), "--no-simulate"), 2, "fields")
    (tmp_path / "e.csv").write_bytes(b"1,2," * ((16 << 20) // 4))  # 16 MiB, no newline
    one_line(run("certify", _large_fleet(tmp_path, ["e.csv"]), "--no-simulate"), 2, "longer")
    (tmp_path / "e.csv").write_bytes(b"1" * (16 << 20))  # one 16 MiB number
    one_line(run("certify", _large_fleet(tmp_path, ["e.csv"]), "--no-simulate"), 2, "line longer")


def test_a_zip_bomb_npz_is_refused_from_its_headers(tmp_path):
    """An .npz member that claims 10⁹ entries (a 4.6 MB archive reached 4.3 GB): refused from
    the zip directory and the .npy header, before any array is loaded."""
    header = np.lib.format.header_data_from_array_1_0(np.zeros(1, dtype=np.int64))
    header["shape"] = (10**9,)
    with zipfile.ZipFile(tmp_path / "e.npz", "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in ("i", "j"):
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array_header_1_0(fh, header)
                fh.write(b"\0" * (1 << 20))
    one_line(run("certify", _large_fleet(tmp_path, ["e.npz"]), "--no-simulate"), 2, "entries")


def test_sixteen_topologies_sharing_one_edge_file_are_counted_before_loading(tmp_path):
    n = 5000
    rows = [f"{i},{j}" for i in range(1, n + 1) for j in range(max(1, i - 140), i)]
    (tmp_path / "e.csv").write_text("\n".join(rows) + "\n")  # ~ 690,000 edges
    assert 10_000_000 / 16 < len(rows) < 10_000_000 / 2  # fine once, too many 16 times
    p = _large_fleet(tmp_path, ["e.csv"] * 16, n)
    one_line(run("certify", p, "--no-simulate"), 2, "edges together")


def test_matrix_market_rows_with_extra_numbers_are_refused(tmp_path):
    (tmp_path / "e.mtx").write_text(
        "%%MatrixMarket matrix coordinate integer general\n200 200 2\n2 1 7 8\n3 2 1 1\n"
    )
    one_line(run("certify", _large_fleet(tmp_path, ["e.mtx"]), "--no-simulate"), 2, "expected 3")


def test_sweep_delay_too_large_for_the_fleet_is_one_line(write):
    edges = [[i, i + 1] for i in range(1, 128)] + [[i + 1, i] for i in range(1, 128)]
    p = write(
        f"""
        version: 1
        followers: 128
        topologies: [{{leader: [1], edges: {edges}}}]
        gains: {{alpha: 0.068, beta: 0.272, T: 0.2}}
        """
    )
    one_line(run("sweep", p, "--delay", "0:50"), 2, "--delay: with 128 followers")
