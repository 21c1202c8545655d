"""The fleets and seed certificates of the certificate fuzzer (tests/certgen.py, issue 23).

* **Fleets** (`POOL`): small fleets (1–3 followers, delay ≤ 3) whose true verdict the oracle
  decides, plus the shipped ``configs/`` and ``examples/`` files: stable and unstable, fixed,
  switched, with dwell, constant and time-varying delay, unreachable followers, and a fleet whose
  gains have more digits than a double holds (stable as a double reads them, unstable as written).
  Each is labelled with its true verdict; tests/test_certfuzz.py checks that the oracle agrees.
* **Seeds** (`make_seeds`): certificates written by auvform itself (``certify`` then
  `auvform.gate.save_certificate`, the code behind ``--save-certificate``; the committed
  ``certs/``; `auvform.certificate.dwell_record`) and synthesized ones with auvform's writer (an
  ``exact-schur`` record of every mode, an ``unreachable`` record of every topology, a
  ``witness`` of every mode with its growth), each as its JSON document.
* `hash_of`: the fleet hash of docs/certificates.md §2, written from the docs.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from tests.oracle import Spec, Topo, spec_from_yaml

ROOT = Path(__file__).resolve().parent.parent

# --------------------------------------------------------------------------- fleets

RING = Topo("ring", (1,), ((1, 2), (2, 1)))
STAR = Topo("star", (1, 2), ((2, 1),))
CHAIN = Topo("chain", (1,), ((2, 1),))
LONE = Topo("lone", (1,), ())
CHAIN3 = Topo("chain", (1,), ((2, 1), (3, 2)))
TRI = Topo("tri", (1, 2), ((3, 1), (3, 2), (1, 3)))
SOLO = Topo("solo", (1,), ())
PAPER = {"alpha": "0.25", "beta": "0.92", "T": "0.2"}  # configs/paper-example-1.yaml
CE = {"alpha": "0.67084", "beta": "0.81483", "T": "0.6959"}  # examples/switching-*.yaml
EX3 = {"alpha": "0.068", "beta": "0.272", "T": "0.2"}  # configs/paper-example-3.yaml
TH2 = {"alpha": "0.1728", "beta": "1.4487", "T": "0.5"}  # examples/theorem2-counterexample
D3 = {"alpha": "0.57", "beta": "1.0", "T": "0.7"}  # chain: ρ(Φ_3) > 1 > ρ(Φ_0..2)
# One follower, M = [1]: the constant term of det(sI − P) is 1 − T(β − αT), so ρ < 1 needs
# β > αT. As doubles read them (1.475, 0.3, 0.44250000000000006) β − αT = +6·10⁻¹⁷ (stable);
# as written β − αT = −3.1·10⁻¹⁷ (unstable). The "decimals are not read as written".
LONG = {"alpha": "1.47500000000000019", "beta": "0.44250000000000005", "T": "0.300000000000000016"}


@dataclass(frozen=True)
class Fleet:
    """A pool fleet: its oracle `Spec`, the YAML text of its file, its true verdict."""

    name: str
    spec: Spec
    yaml: str
    truth: str  # "stable" or "unstable": what tests/certjudge.py must find (tested)
    quick: bool  # in the CI profile
    solve: bool = True  # seed it with auvform certify (False: too slow, or inconclusive)


def _pool() -> tuple[Fleet, ...]:
    U, S = "unstable", "stable"
    small: list[tuple[str, int, tuple[Topo, ...], dict[str, str], dict[str, Any], str, bool]] = [
        ("fixed-stable", 2, (CHAIN,), PAPER, {}, S, True),
        ("fixed-unstable", 2, (CHAIN,), {"alpha": "3.5", "beta": "0.92", "T": "0.5"}, {}, U, True),
        ("unreachable-2", 2, (LONE,), PAPER, {}, U, True),
        ("switch-stable", 2, (RING, STAR), PAPER, {}, S, True),
        ("switch-unstable", 2, (RING, STAR), CE, {}, U, True),
        ("dwell-8", 2, (RING, STAR), CE, {"dwell": 8}, S, True),
        ("dwell-2", 2, (RING, STAR), CE, {"dwell": 2}, U, False),
        ("delay-const", 2, (CHAIN,), TH2, {"delay": (1, 3, False)}, S, True),
        ("delay-const-unstable", 2, (CHAIN,), D3, {"delay": (1, 3, False)}, U, False),
        ("delay-vary-stable", 2, (CHAIN,), EX3, {"delay": (0, 2, True)}, S, True),
        ("delay-vary-unstable", 2, (CHAIN,), D3, {"delay": (0, 3, True)}, U, True),
        ("delay-switch-stable", 2, (RING, STAR), EX3, {"delay": (0, 1, True)}, S, True),
        ("delay-switch-unstable", 2, (RING, STAR), CE, {"delay": (0, 1, True)}, U, False),
        ("three-delay", 3, (CHAIN3,), EX3, {"delay": (2, 2, False)}, S, False),
        ("three-switch", 3, (CHAIN3, TRI), PAPER, {}, S, False),
    ]
    out = []
    for name, n, tops, g, kw, truth, quick in small:
        spec = Spec(name, n, tops, g["alpha"], g["beta"], g["T"], **kw)
        out.append(Fleet(name, spec, spec.to_yaml(), truth, quick))
    long = Spec("long-decimals", 1, (SOLO,), LONG["alpha"], LONG["beta"], LONG["T"])
    out.append(Fleet("long-decimals", long, long.to_yaml(), "unstable", True, solve=False))
    files = [
        ("configs/paper-example-1.yaml", "stable", False, True),
        ("configs/paper-example-2.yaml", "stable", False, True),
        ("configs/paper-example-3.yaml", "stable", True, False),  # seeded from certs/
        ("examples/switching-counterexample.yaml", "unstable", True, True),
        ("examples/switching-with-dwell.yaml", "stable", False, True),
        ("examples/theorem2-counterexample.yaml", "unstable", False, True),
        ("examples/unreachable.yaml", "unstable", True, True),
        ("examples/paper-topologies-switching.yaml", "stable", False, True),
    ]
    for rel, truth, quick, solve in files:
        text = (ROOT / rel).read_text(encoding="utf-8")
        name = Path(rel).stem
        out.append(Fleet(name, spec_from_yaml(text, "file"), text, truth, quick, solve))
    return tuple(out)


POOL = _pool()
BY_NAME = {f.name: f for f in POOL}


# --------------------------------------------------------------------------- hashing (docs §2)

_DECIMAL = re.compile(r"\s*[-+]?(\d*\.?\d*)(?:[eE]([-+]?\d+))?\s*|\s*[-+]?\d+\s*/\s*[-+]?\d+\s*")


def safe_fraction(x: Any) -> Fraction:
    """``Fraction(str(x))`` for a text of at most 400 characters and |exponent| ≤ 400 (the
    generator's own arithmetic must not hang on the huge numbers it writes); else ValueError."""
    text = str(x)
    m = _DECIMAL.fullmatch(text) if len(text) <= 400 else None
    if m is None or (m.group(2) is not None and abs(int(m.group(2))) > 400):
        raise ValueError(f"not a small exact number: {text[:40]!r}")
    return Fraction(text.strip())


def canonical_fleet(fleet: Any) -> dict[str, Any]:
    """The hashed form of a certificate's ``fleet`` object (docs/certificates.md §2), written
    from the docs; raises (TypeError, KeyError, ValueError, ...) on a malformed object."""
    return {
        "hash": "auvform-fleet-v1",
        "followers": fleet["followers"],
        "topologies": [
            {"name": t["name"], "leader_links": t["leader_links"], "adjacency": t["adjacency"]}
            for t in fleet["topologies"]
        ],
        "gains": {k: str(safe_fraction(fleet["gains"][k])) for k in ("alpha", "beta", "T")},
        "delay": fleet["delay"],
        "dwell": fleet["dwell"],
    }


def hash_of(fleet: Any) -> str:
    text = json.dumps(canonical_fleet(fleet), sort_keys=True, separators=(",", ":"))
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------- seeds


@dataclass(frozen=True)
class Seed:
    """A certificate document and the pool fleet it was made for."""

    name: str
    fleet: str
    doc: dict[str, Any]


def _solved_seed(f: Fleet, tmp: Path) -> Seed | None:
    from auvform.certification import CertifyOptions, certify
    from auvform.config import ConfigError, loads
    from auvform.gate import save_certificate

    try:
        fleet = loads(f.yaml, f"{f.name}.yaml")
    except ConfigError:
        return None
    result = certify(fleet, CertifyOptions(simulate=False))
    path = tmp / f"{f.name}.cert.json"
    ok, _why = save_certificate(result, fleet, path)
    if not ok:
        return None
    return Seed(f"{f.name}/auvform", f.name, json.loads(path.read_text(encoding="utf-8")))


def double_read(spec: Spec) -> Any:
    """The `auvform.certificate.FleetData` of a fleet whose gains are read as doubles (what
    auvform made of a file before issue 23: ``Fraction(repr(float(text)))``)."""
    from auvform.certificate import FleetData, TopologyData

    n = spec.n
    tops = tuple(
        TopologyData(
            t.name,
            tuple(int(i + 1 in t.leader) for i in range(n)),
            tuple(tuple(int((i + 1, j + 1) in t.edges) for j in range(n)) for i in range(n)),
        )
        for t in spec.topologies
    )
    g = [Fraction(repr(float(x))) for x in (spec.alpha, spec.beta, spec.T)]
    return FleetData(n, tops, *g, spec.delay, spec.dwell, spec.name)


def _synthesized(f: Fleet) -> list[Seed]:
    """Crafted seeds from auvform's writer: an exact-schur record of every mode, a witness of
    every mode (growth: ρ rounded down to 7 decimals when ρ > 1, else 1), a dwell record."""
    from auvform.certificate import (
        KINDS,
        Certificate,
        CertificateRecord,
        ModeRef,
        dumps,
        dwell_record,
        fleet_data,
        fleet_hash,
    )
    from auvform.config import ConfigError, loads
    from tests.oracle import mode_truth

    try:
        fleet = loads(f.yaml, f"{f.name}.yaml")
        data = fleet_data(fleet)
    except ConfigError:  # refused as written (too many digits): the data a double reading made
        fleet, data = None, double_read(f.spec)
    d_max = None if data.delay is None else data.delay[1]
    delays: list[int | None] = (
        [None] if data.delay is None else list(range(data.delay[0], data.delay[1] + 1))
    )
    modes = [ModeRef(t.name, d) for t in data.topologies for d in delays]
    out = []

    def seed(name: str, *recs: CertificateRecord) -> None:
        cert = Certificate(data, fleet_hash(data), recs, "certgen")
        out.append(Seed(f"{f.name}/{name}", f.name, json.loads(dumps(cert))))

    seed("exact-schur", CertificateRecord("exact-schur", tuple(modes), d_max, ()))
    for k, t in enumerate(f.spec.topologies):
        if "unreachable" in KINDS:  # a topology with a follower cut off from the leader
            seed(
                f"unreachable-{k}",
                CertificateRecord("unreachable", (modes[k * len(delays)],), d_max, ()),
            )
        for d in delays:
            mt = mode_truth(f.spec, t, d)
            g = Fraction(int(mt.rho_lo * 10**7), 10**7) if mt.rho_lo > 1 else Fraction(1)
            seed(
                f"witness-{k}-{d}", CertificateRecord("witness", (ModeRef(t.name, d),), d_max, (g,))
            )
    if fleet is not None and data.dwell and data.delay is None and len(data.topologies) > 1:
        rec = dwell_record(fleet, data.dwell)
        if rec is not None:
            seed("dwell-record", rec)
    return out


def _repo_seeds() -> list[Seed]:
    out = []
    for p in sorted((ROOT / "certs").glob("*.cert.json")):
        stem = p.name.removesuffix(".cert.json")
        if stem in BY_NAME:
            out.append(Seed(f"{stem}/certs", stem, json.loads(p.read_text(encoding="utf-8"))))
    return out


def make_seeds(quick: bool, tmp: Path) -> list[Seed]:
    """Every seed of the (quick) pool: auvform's own certificates and witnesses, synthesized
    ones, and certs/*.cert.json."""
    tmp.mkdir(parents=True, exist_ok=True)
    seeds: list[Seed] = []
    for f in POOL:
        if quick and not f.quick:
            continue
        if f.solve and not (quick and f.name == "dwell-8"):
            s = _solved_seed(f, tmp)
            if s is not None:
                seeds.append(s)
        seeds += _synthesized(f)
    seeds += [s for s in _repo_seeds() if not quick or BY_NAME[s.fleet].quick]
    return seeds


def save_seeds(seeds: list[Seed], path: Path) -> None:
    doc = [{"name": s.name, "fleet": s.fleet, "doc": s.doc} for s in seeds]
    path.write_text(json.dumps(doc), encoding="utf-8")


def load_seeds(path: Path) -> list[Seed]:
    return [Seed(d["name"], d["fleet"], d["doc"]) for d in json.loads(path.read_text("utf-8"))]
