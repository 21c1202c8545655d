"""Certificate files: what a certified verdict rests on, in a form anyone can re-check.

A certificate is a versioned JSON document (docs/certificates.md) holding

* the fleet data it is about: followers, topologies (leader links and adjacency as 0/1),
  the gains α, β, T as exact decimals, the delay bound (with ``max_increase`` under the age
  model of a delay) and the dwell time;
* ``fleet_hash``: a SHA-256 of that data in a canonical form (topologies, gains, delay and its
  model, dwell; not comments, key order or number formatting of the YAML file);
* records, each a proof about a set of modes: ``quadratic`` (one P common to every mode),
  ``per-mode`` (one P_i per mode), ``dwell`` (one P_i per topology and a dwell time),
  ``path-dependent`` (one P_d per delay node of the age model, `auvform.pathcert`) or
  ``exact-schur`` (no matrices: the characteristic polynomial is re-derived exactly), each with
  the rate γ it proves. Matrices are exact rationals: integer numerators over one common
  denominator (the solver's floating-point P, scaled to max |entry| = 1 and rounded to a dyadic
  grid; the rounded matrix *is* the certificate, and it is what `auvform.verify` proves).

This module only reads and writes; `auvform.verify` checks. It never imports the solver.

Example
-------
>>> from auvform.config import loads
>>> fleet = loads('''
... version: 1
... followers: 2
... topologies: [{leader: [1], edges: [[2, 1]]}]
... gains: {alpha: 0.25, beta: 0.92, T: 0.2}
... ''', "two.yaml")
>>> data = fleet_data(fleet)
>>> data.alpha, data.T, fleet_hash(data).startswith("sha256:")
(Fraction(1, 4), Fraction(1, 5), True)
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from auvform.decimals import exponent_in_range

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from auvform.config import FleetConfig

__all__ = [
    "FORMAT",
    "KINDS",
    "VERSION",
    "Certificate",
    "CertificateError",
    "CertificateRecord",
    "FleetData",
    "ModeRef",
    "RationalMatrix",
    "TopologyData",
    "certificate_from_result",
    "decimal_text",
    "dumps",
    "fleet_data",
    "fleet_hash",
    "loads",
    "read",
    "write",
]

FORMAT = "auvform-certificate"
VERSION = 1
KINDS = (
    "quadratic",
    "per-mode",
    "dwell",
    "path-dependent",
    "exact-schur",
    "witness",
    "unreachable",
)
"""Record kinds this version reads. ``witness`` (a periodic sequence growing by g > 1 per step) and
``unreachable`` (a topology in which some follower has no path to the leader: its mode has the
eigenvalue 1 exactly, so the error never decays) are rejections; the others prove stability.
Reserved for later versions: ``lyapunov-krasovskii``, ``product-bound``."""
REJECTION_KINDS = ("witness", "unreachable")
"""The record kinds of a rejection; a rejection holds exactly one record."""
GRID_BITS = 40
"""Matrices are rounded to multiples of 2⁻⁴⁰ after scaling to max |entry| = 1: numerators stay
below 2⁵³, so any JSON reader keeps them exact."""
GAMMA_DIGITS = 7
"""A stated rate γ is the verified floating-point bound rounded *up* to this many decimals."""


class CertificateError(ValueError):
    """A certificate file that cannot be read: one line naming the file and what is wrong."""


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class TopologyData:
    """One topology as exact integers: ``leader_links`` b_i0 and ``adjacency`` a_ij (row = receiver)."""

    name: str
    leader_links: tuple[int, ...]
    adjacency: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class FleetData:
    """The part of a fleet file a verdict depends on, exactly (gains as the decimals written)."""

    followers: int
    topologies: tuple[TopologyData, ...]
    alpha: Fraction
    beta: Fraction
    T: Fraction
    delay: tuple[int, int, bool] | None  # (min, max, varying)
    dwell: int | None
    name: str = ""  # informational, not hashed
    max_increase: int | None = None  # the age model (`auvform.config.Delay.age`), hashed if set

    def topology(self, name: str) -> TopologyData | None:
        return next((t for t in self.topologies if t.name == name), None)


@dataclass(frozen=True)
class ModeRef:
    """A mode: a topology (by name) and a delay in samples (None: the delay-free loop (10))."""

    topology: str
    delay: int | None

    @property
    def label(self) -> str:
        return self.topology if self.delay is None else f"{self.topology}@d={self.delay}"


@dataclass(frozen=True)
class RationalMatrix:
    """An exact rational matrix: integer ``rows`` over one positive ``denominator``."""

    denominator: int
    rows: tuple[tuple[int, ...], ...]

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.rows), len(self.rows[0]) if self.rows else 0)

    def to_float(self) -> np.ndarray:
        import numpy as np

        return np.array(self.rows, dtype=float) / float(self.denominator)

    @classmethod
    def from_floats(cls, M: np.ndarray, scale: float, bits: int = GRID_BITS) -> RationalMatrix:
        """round(M / scale · 2^bits) / 2^bits, symmetrized exactly (for quadratic forms)."""
        import numpy as np

        X = np.rint(np.asarray(M, dtype=float) / scale * float(2**bits))
        X = np.rint((X + X.T) / 2.0)
        return cls(2**bits, tuple(tuple(int(v) for v in row) for row in X))


@dataclass(frozen=True)
class CertificateRecord:
    """One proof about a set of modes (docs/certificates.md, "Record kinds").

    ``gammas``: for ``per-mode`` one rate per mode; for ``quadratic`` and ``dwell`` one rate;
    for ``exact-schur`` none or one (then every root lies in |z| < γ). ``matrices``: one P for
    ``quadratic``, one per mode for ``per-mode``, one per topology (in order of first appearance
    in ``modes``) for ``dwell``, none for ``exact-schur``. ``d_max``: the reduced lift the
    matrices live on (None for delay-free modes).
    """

    kind: str
    modes: tuple[ModeRef, ...]
    d_max: int | None
    gammas: tuple[Fraction, ...]
    matrices: tuple[RationalMatrix, ...] = ()
    dwell: int | None = None
    scale: tuple[int, ...] | None = None
    """For a ``quadratic`` record whose P spans many orders of magnitude (a block-triangular
    assembly, `auvform.blockcert`): exponents e with P = D P̂ D, D = diag(2^e), and
    ``matrices`` holding P̂ (docs/certificates.md, "quadratic")."""
    max_increase: int | None = None
    """For a ``path-dependent`` record: the delay transitions d → d' ≤ d + max_increase its
    inequalities cover (`auvform.pathcert`); its ``matrices`` are one P per delay of its
    modes, in increasing order."""

    @property
    def gamma(self) -> Fraction | None:
        return max(self.gammas) if self.gammas else None

    @property
    def topologies(self) -> tuple[str, ...]:
        """Topology names in order of first appearance (the order of a dwell record's P_i)."""
        return tuple(dict.fromkeys(m.topology for m in self.modes))


@dataclass(frozen=True)
class Certificate:
    """A certificate file: the fleet data, its hash, and the records."""

    fleet: FleetData
    fleet_hash: str
    records: tuple[CertificateRecord, ...]
    created_by: str = ""

    @property
    def verdict(self) -> str:
        """ "rejected" for a witness or unreachable record, else "certified"."""
        rejection = any(r.kind in REJECTION_KINDS for r in self.records)
        return "rejected" if rejection else "certified"

    @property
    def rate(self) -> Fraction | None:
        """The rate proven for every mode: per mode the smallest γ of the records covering it,
        then the largest over the modes; None if some mode is covered only by a record without
        γ (an exact Schur test). For a witness: its growth per step (1 for an unreachable
        record: the error never decays)."""
        if self.verdict == "rejected":
            return self.records[0].gamma if self.records[0].kind == "witness" else Fraction(1)
        best: dict[ModeRef, Fraction | None] = {}
        for r in self.records:
            own = r.gammas if r.kind == "per-mode" else (r.gamma,) * len(r.modes)
            for m, g in zip(r.modes, own):
                cur = best.get(m)
                if g is not None and (cur is None or g < cur):
                    best[m] = g
                elif m not in best:
                    best[m] = None
        vals = [v for v in best.values() if v is not None]
        return None if not vals or len(vals) < len(best) else max(vals)


# --------------------------------------------------------------------------- fleet data, hash


def _exact(x: float) -> Fraction:
    """The decimal a float prints as: what the YAML file said when it said 0.068."""
    return Fraction(repr(float(x)))


def fleet_data(fleet: FleetConfig) -> FleetData:
    """The exact fleet data of a loaded fleet file (gains must be complete).

    Raises
    ------
    ValueError
        If a gain is missing or a link is not 0/1.
    """
    g = fleet.gains
    if g.alpha is None or g.beta is None or g.T is None:
        raise ValueError("the gains alpha, beta and T are needed for a certificate")
    tops = []
    for t in fleet.topologies:
        b = [float(x) for x in t.leader_links]
        a = [[float(x) for x in row] for row in t.adjacency]
        if any(x not in (0.0, 1.0) for x in b) or any(x not in (0.0, 1.0) for r in a for x in r):
            raise ValueError(f"topology {t.name!r}: links must be 0 or 1")
        tops.append(
            TopologyData(
                t.name, tuple(int(x) for x in b), tuple(tuple(int(x) for x in r) for r in a)
            )
        )
    d = fleet.delay
    return FleetData(
        followers=fleet.followers,
        topologies=tuple(tops),
        alpha=_exact(g.alpha),
        beta=_exact(g.beta),
        T=_exact(g.T),
        delay=None if d is None else (d.min, d.max, bool(d.varying)),
        dwell=fleet.switching.dwell if fleet.switching is not None else None,
        name=fleet.name,
        max_increase=None if d is None else d.age,
    )


def _canonical(data: FleetData) -> dict[str, Any]:
    return {
        "hash": "auvform-fleet-v1",
        "followers": data.followers,
        "topologies": [
            {"name": t.name, "leader_links": list(t.leader_links), "adjacency": list(t.adjacency)}
            for t in data.topologies
        ],
        # p/q: one spelling per number, whatever the file wrote (0.068, 6.8e-2, 0.0680)
        "gains": {"alpha": str(data.alpha), "beta": str(data.beta), "T": str(data.T)},
        "delay": None if data.delay is None else _delay_doc(data),
        "dwell": data.dwell,
    }


def _delay_doc(data: FleetData) -> dict[str, Any]:
    """The delay of the fleet data: min, max, varying, and max_increase under the age model
    (absent otherwise, so that a fleet without it hashes as before)."""
    assert data.delay is not None
    out: dict[str, Any] = {"min": data.delay[0], "max": data.delay[1], "varying": data.delay[2]}
    if data.max_increase is not None:
        out["max_increase"] = data.max_increase
    return out


def fleet_hash(data: FleetData) -> str:
    """SHA-256 of the canonical fleet data (sorted keys, no spaces, gains as p/q)."""
    text = json.dumps(_canonical(data), sort_keys=True, separators=(",", ":"))
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------- writing


def decimal_text(x: Fraction) -> str:
    """Exact decimal text of a Fraction whose denominator is 2^a 5^b, else ``p/q``."""
    den = x.denominator
    k2 = k5 = 0
    while den % 2 == 0:
        den //= 2
        k2 += 1
    while den % 5 == 0:
        den //= 5
        k5 += 1
    if den != 1:
        return str(x)
    k = max(k2, k5)
    v = x * 10**k
    assert v.denominator == 1
    sign, digits = ("-" if v < 0 else ""), str(abs(v.numerator)).rjust(k + 1, "0")
    if k == 0:
        return sign + digits
    text = (digits[:-k] + "." + digits[-k:]).rstrip("0").rstrip(".")
    return sign + text


def round_up(x: float, digits: int = GAMMA_DIGITS) -> Fraction:
    """The smallest multiple of 10^−digits that is ≥ x (exactly, from the float's value)."""
    q = 10**digits
    return Fraction(math.ceil(Fraction(x) * q), q)


def rate_below_one(x: float) -> Fraction:
    """`round_up` with as few digits (7 to 15) as keep a rate x < 1 below 1 (an SDP's rate can
    be 1 − 5·10⁻⁸: true, but it rounds to 1 on the 10⁻⁷ grid)."""
    for digits in range(GAMMA_DIGITS, 16):
        r = round_up(x, digits)
        if r < 1:
            return r
    return round_up(x)


def _matrix_doc(M: RationalMatrix) -> dict[str, Any]:
    return {"denominator": M.denominator, "rows": [list(r) for r in M.rows]}


def _record_doc(r: CertificateRecord) -> dict[str, Any]:
    return {
        "kind": r.kind,
        "modes": [{"topology": m.topology, "delay": m.delay} for m in r.modes],
        "d_max": r.d_max,
        "gammas": [decimal_text(g) for g in r.gammas],
        "dwell": r.dwell,
        "matrices": [_matrix_doc(M) for M in r.matrices],
        **({"scale": list(r.scale)} if r.scale is not None else {}),
        **({"max_increase": r.max_increase} if r.max_increase is not None else {}),
    }


def dumps(cert: Certificate) -> str:
    """The certificate as JSON text (docs/certificates.md)."""
    f = cert.fleet
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "created_by": cert.created_by,
        "fleet_hash": cert.fleet_hash,
        "rate": None if cert.rate is None else decimal_text(cert.rate),
        "fleet": {
            "name": f.name,
            "followers": f.followers,
            "topologies": [
                {
                    "name": t.name,
                    "leader_links": list(t.leader_links),
                    "adjacency": [list(r) for r in t.adjacency],
                }
                for t in f.topologies
            ],
            "gains": {
                "alpha": decimal_text(f.alpha),
                "beta": decimal_text(f.beta),
                "T": decimal_text(f.T),
            },
            "delay": None if f.delay is None else _delay_doc(f),
            "dwell": f.dwell,
        },
        "records": [_record_doc(r) for r in cert.records],
    }
    # matrices one row per line: readable diffs, still plain JSON
    return json.dumps(doc, indent=1) + "\n"


def write(cert: Certificate, path: str | Any) -> None:
    """Write the certificate to ``path`` (UTF-8 JSON), atomically: a temporary file in the same
    folder renamed over it, never following a symbolic link at ``path`` (`auvform.safeio`)."""
    from auvform.safeio import atomic_write

    atomic_write(path, dumps(cert).encode("utf-8"))


# --------------------------------------------------------------------------- reading


MAX_NUMBER_TEXT = 200
"""Longest decimal or p/q string (gains, rates) a certificate may hold."""
MAX_EXPONENT = 400
"""Largest decimal exponent of such a string (|e| in ``1.5e-7``)."""
MAX_INT_DIGITS = 40
"""Most digits of any JSON integer (numerators are below 2⁵³, denominators 2⁴⁰)."""
_DECIMAL = re.compile(r"^[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE]([+-]?[0-9]+))?$")
_RATIO = re.compile(r"^[+-]?[0-9]+/[0-9]+$")


def _json_int(text: str) -> int:
    """JSON integers with at most `MAX_INT_DIGITS` digits (checked before conversion)."""
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _TooLong(f"an integer with more than {MAX_INT_DIGITS} digits")
    return int(text)


def _json_constant(text: str) -> Any:
    raise _TooLong(f"{text} is not JSON")


class _TooLong(ValueError):
    """A JSON value refused while parsing (a message for the user)."""


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, message: str) -> CertificateError:
        return CertificateError(f"{self.source}: {where}: {message}")

    def obj(self, v: Any, where: str, keys: Iterable[str]) -> Mapping[str, Any]:
        if not isinstance(v, dict):
            raise self.fail(where, f"expected an object, got {type(v).__name__}")
        missing = [k for k in keys if k not in v]
        if missing:
            raise self.fail(where, f"missing key {missing[0]!r}")
        return v

    def seq(self, v: Any, where: str, length: int | None = None) -> list[Any]:
        if not isinstance(v, list):
            raise self.fail(where, f"expected a list, got {type(v).__name__}")
        if length is not None and len(v) != length:
            raise self.fail(where, f"expected {length} entries, got {len(v)}")
        return v

    def integer(self, v: Any, where: str, lo: int | None = None, hi: int | None = None) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(where, f"expected an integer, got {type(v).__name__}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.fail(where, f"{v} out of range")
        return v

    def opt_int(self, v: Any, where: str, lo: int = 0, hi: int | None = None) -> int | None:
        return None if v is None else self.integer(v, where, lo, hi)

    def number(self, v: Any, where: str, positive: bool = True) -> Fraction:
        """An exact decimal or ``p/q`` string; its length and exponent are checked *before* it
        is converted (``"1e-999999999"`` would be a billion-digit denominator)."""
        if not isinstance(v, str):
            raise self.fail(where, 'expected an exact decimal as a string, e.g. "0.068"')
        text = v.strip()
        if len(text) > MAX_NUMBER_TEXT:
            raise self.fail(where, f"number too long (more than {MAX_NUMBER_TEXT} characters)")
        m = _DECIMAL.match(text)
        if m is None and not _RATIO.match(text):
            raise self.fail(where, f"not an exact decimal or p/q: {text[:40]!r}")
        if m is not None and m.group(1) is not None and not exponent_in_range(text):
            raise self.fail(
                where, f"exponent out of range (at most ±{MAX_EXPONENT}): {text[:40]!r}"
            )
        try:
            x = Fraction(text)
        except (ValueError, ZeroDivisionError):
            raise self.fail(where, f"not an exact decimal or p/q: {text[:40]!r}") from None
        if positive and x <= 0:
            raise self.fail(where, f"must be positive, got {text[:40]!r}")
        return x

    def name(self, v: Any, where: str) -> str:
        if not isinstance(v, str) or not v or len(v) > 200:
            raise self.fail(where, "expected a non-empty name")
        return v


MAX_CERT_DIMENSION = 1200
MAX_RECORDS = 1000
MAX_RECORD_MODES = 816
"""Most modes of one record: every (topology, delay) pair a fleet file allows (16 × 51)."""
MAX_WITNESS_MODES = 1000
"""Longest witness sequence a record may hold."""


def _matrix(rd: _Reader, v: Any, where: str) -> RationalMatrix:
    m = rd.obj(v, where, ("denominator", "rows"))
    den = rd.integer(m["denominator"], f"{where}.denominator", 1)
    rows = rd.seq(m["rows"], f"{where}.rows")
    if not 0 < len(rows) <= MAX_CERT_DIMENSION:
        raise rd.fail(f"{where}.rows", f"expected 1 to {MAX_CERT_DIMENSION} rows")
    N = len(rows)
    out = []
    for i, row in enumerate(rows):
        row = rd.seq(row, f"{where}.rows[{i}]", N)
        out.append(tuple(rd.integer(x, f"{where}.rows[{i}]") for x in row))
    return RationalMatrix(den, tuple(out))


def _fleet(rd: _Reader, v: Any) -> FleetData:
    f = rd.obj(v, "fleet", ("followers", "topologies", "gains", "delay", "dwell"))
    n = rd.integer(f["followers"], "fleet.followers", 1, 1000)
    tops = []
    for i, t in enumerate(rd.seq(f["topologies"], "fleet.topologies")):
        w = f"fleet.topologies[{i}]"
        t = rd.obj(t, w, ("name", "leader_links", "adjacency"))
        b = tuple(
            rd.integer(x, f"{w}.leader_links", 0, 1)
            for x in rd.seq(t["leader_links"], f"{w}.leader_links", n)
        )
        a = tuple(
            tuple(rd.integer(x, f"{w}.adjacency", 0, 1) for x in rd.seq(r, f"{w}.adjacency", n))
            for r in rd.seq(t["adjacency"], f"{w}.adjacency", n)
        )
        if any(a[k][k] for k in range(n)):
            raise rd.fail(f"{w}.adjacency", "a follower cannot receive from itself")
        tops.append(TopologyData(rd.name(t["name"], f"{w}.name"), b, a))
    if not tops:
        raise rd.fail("fleet.topologies", "at least one topology")
    if len({t.name for t in tops}) != len(tops):
        raise rd.fail("fleet.topologies", "duplicate topology names")
    g = rd.obj(f["gains"], "fleet.gains", ("alpha", "beta", "T"))
    delay, increase = None, None
    if f["delay"] is not None:
        d = rd.obj(f["delay"], "fleet.delay", ("min", "max", "varying"))
        lo = rd.integer(d["min"], "fleet.delay.min", 0, 1000)
        hi = rd.integer(d["max"], "fleet.delay.max", lo, 1000)
        if not isinstance(d["varying"], bool):
            raise rd.fail("fleet.delay.varying", "expected true or false")
        delay = (lo, hi, d["varying"])
        increase = rd.opt_int(d.get("max_increase"), "fleet.delay.max_increase", 1, 1000)
        if increase is not None and not (d["varying"] and increase < hi - lo):
            raise rd.fail(
                "fleet.delay.max_increase",
                "only a time-varying delay with max_increase below max − min has one",
            )
    name = f.get("name", "")
    return FleetData(
        followers=n,
        topologies=tuple(tops),
        alpha=rd.number(g["alpha"], "fleet.gains.alpha"),
        beta=rd.number(g["beta"], "fleet.gains.beta"),
        T=rd.number(g["T"], "fleet.gains.T"),
        delay=delay,
        dwell=rd.opt_int(f["dwell"], "fleet.dwell", 1),
        name=name if isinstance(name, str) else "",
        max_increase=increase,
    )


def _record(rd: _Reader, v: Any, i: int) -> CertificateRecord:
    w = f"records[{i}]"
    r = rd.obj(v, w, ("kind", "modes", "d_max", "gammas", "matrices"))
    kind = r["kind"]
    if kind not in KINDS:
        raise rd.fail(
            f"{w}.kind",
            f"unknown kind {str(kind)[:40]!r} (this auvform reads {', '.join(KINDS)})",
        )
    raw_modes = rd.seq(r["modes"], f"{w}.modes")
    cap = MAX_WITNESS_MODES if kind == "witness" else MAX_RECORD_MODES
    if len(raw_modes) > cap:
        raise rd.fail(f"{w}.modes", f"more than {cap} modes in a {kind} record")
    modes = []
    for j, m in enumerate(raw_modes):
        m = rd.obj(m, f"{w}.modes[{j}]", ("topology", "delay"))
        modes.append(
            ModeRef(
                rd.name(m["topology"], f"{w}.modes[{j}].topology"),
                rd.opt_int(m["delay"], f"{w}.modes[{j}].delay", 0, 1000),
            )
        )
    if not modes:
        raise rd.fail(f"{w}.modes", "at least one mode")
    if kind != "witness":  # a set of modes; only a witness is a sequence (modes may repeat)
        seen: set[ModeRef] = set()
        for j, m in enumerate(modes):
            if m in seen:
                raise rd.fail(f"{w}.modes[{j}]", f"mode {m.label} listed twice")
            seen.add(m)
    d_max = rd.opt_int(r["d_max"], f"{w}.d_max", 0, 1000)
    gammas = tuple(
        rd.number(g, f"{w}.gammas[{j}]") for j, g in enumerate(rd.seq(r["gammas"], f"{w}.gammas"))
    )
    mats = tuple(
        _matrix(rd, M, f"{w}.matrices[{j}]")
        for j, M in enumerate(rd.seq(r["matrices"], f"{w}.matrices"))
    )
    dwell = rd.opt_int(r.get("dwell"), f"{w}.dwell", 1)
    scale = None
    if r.get("scale") is not None:
        if kind != "quadratic" or len(mats) != 1:
            raise rd.fail(f"{w}.scale", "only a quadratic record with one matrix has a scale")
        raw = rd.seq(r["scale"], f"{w}.scale", mats[0].shape[0])
        scale = tuple(rd.integer(e, f"{w}.scale[{j}]", -400, 400) for j, e in enumerate(raw))
    increase = rd.opt_int(r.get("max_increase"), f"{w}.max_increase", 1, 1000)
    if (increase is None) != (kind != "path-dependent"):
        raise rd.fail(f"{w}.max_increase", "exactly a path-dependent record has a max_increase")
    if kind == "path-dependent" and any(m.delay is None for m in modes):
        raise rd.fail(f"{w}.modes", "a path-dependent record's modes all have a delay")
    rec = CertificateRecord(kind, tuple(modes), d_max, gammas, mats, dwell, scale, increase)
    need = {
        "quadratic": (1, 1),
        "per-mode": (len(modes), len(modes)),
        "dwell": (len(rec.topologies), 1),
        "path-dependent": (len({m.delay for m in modes}), 1),
    }
    if kind in need:
        nm, ng = need[kind]
        if len(mats) != nm:
            raise rd.fail(f"{w}.matrices", f"a {kind} record needs {nm} matrices, got {len(mats)}")
        if len(gammas) != ng:
            raise rd.fail(f"{w}.gammas", f"a {kind} record needs {ng} rates, got {len(gammas)}")
    elif kind == "witness":
        if mats or len(gammas) != 1:
            raise rd.fail(w, "a witness record has no matrices and one growth rate")
        if not gammas[0] > 1:
            raise rd.fail(
                f"{w}.gammas[0]",
                f"a witness claims a growth above 1 per step, got {decimal_text(gammas[0])}",
            )
    elif kind == "unreachable":
        if mats or gammas or len(modes) != 1:
            raise rd.fail(w, "an unreachable record names one mode, with no matrices and no rate")
    elif mats or len(gammas) > 1:
        raise rd.fail(w, "an exact-schur record has no matrices and at most one rate")
    if kind == "dwell" and dwell is None:
        raise rd.fail(f"{w}.dwell", "a dwell record needs its dwell time")
    return rec


def loads(text: str, source: str = "<certificate>") -> Certificate:
    """Parse a certificate; raises `CertificateError` (one line) on anything malformed."""
    rd = _Reader(source)
    try:
        doc = json.loads(text, parse_int=_json_int, parse_constant=_json_constant)
    except json.JSONDecodeError as exc:
        raise CertificateError(
            f"{source}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}"
        ) from None
    except _TooLong as exc:
        raise CertificateError(f"{source}: {exc}") from None
    except (RecursionError, MemoryError):
        raise CertificateError(f"{source}: JSON nested too deeply") from None
    except ValueError as exc:  # e.g. a float literal Python cannot read
        raise CertificateError(f"{source}: not valid JSON: {str(exc)[:80]}") from None
    top = rd.obj(doc, "document", ("format", "version", "fleet", "fleet_hash", "records"))
    if top["format"] != FORMAT:
        raise rd.fail("format", f"expected {FORMAT!r}: not an auvform certificate")
    if type(top["version"]) is not int or top["version"] != VERSION:  # not true, not 1.0
        raise rd.fail("version", f"unsupported version {top['version']!r} (this auvform reads 1)")
    h = top["fleet_hash"]
    if not isinstance(h, str) or not h.startswith("sha256:"):
        raise rd.fail("fleet_hash", "expected 'sha256:<hex>'")
    recs = rd.seq(top["records"], "records")
    if len(recs) > MAX_RECORDS:
        raise rd.fail("records", f"at most {MAX_RECORDS} records")
    created = top.get("created_by", "")
    fleet = _fleet(rd, top["fleet"])
    records = tuple(_record(rd, r, i) for i, r in enumerate(recs))
    if any(r.kind in REJECTION_KINDS for r in records) and len(records) != 1:
        raise rd.fail("records", "a rejection holds exactly one witness or unreachable record")
    return Certificate(
        fleet=fleet,
        fleet_hash=h,
        records=records,
        created_by=created if isinstance(created, str) else "",
    )


MAX_FILE_BYTES = 64 << 20


def read(path: str | Any, inside: str | Any | None = None) -> Certificate:
    """Read a certificate file; `CertificateError` (one line) if unreadable or malformed.

    Only a regular file of at most `MAX_FILE_BYTES` is read (no FIFO, device or folder); with
    ``inside`` (the gate's store) a symbolic link that leads out of that folder is refused.
    """
    from pathlib import Path

    from auvform.safeio import UnsafeFileError, read_regular

    p = Path(path)
    try:
        raw = read_regular(p, MAX_FILE_BYTES, inside=inside)
        text = raw.decode("utf-8")
    except FileNotFoundError:
        raise CertificateError(f"{p}: no such file") from None
    except UnsafeFileError as exc:
        raise CertificateError(f"{p}: {exc}") from None
    except UnicodeDecodeError:
        raise CertificateError(f"{p}: not UTF-8 text") from None
    except OSError as exc:
        raise CertificateError(f"{p}: cannot read: {exc.strerror or type(exc).__name__}") from None
    return loads(text, str(p))


# --------------------------------------------------------------------------- from certify


def _all_modes(data: FleetData) -> list[ModeRef]:
    """Every mode of the fleet, topology-major then by delay (`auvform.certification.modes`)."""
    delays: Sequence[int | None] = (
        [None] if data.delay is None else list(range(data.delay[0], data.delay[1] + 1))
    )
    return [ModeRef(t.name, d) for t in data.topologies for d in delays]


def _scaled(mats: Sequence[np.ndarray]) -> tuple[RationalMatrix, ...]:
    """One common scale for the matrices of a record (a dwell record's P_i compare to each other)."""
    import numpy as np

    scale = max(float(np.max(np.abs(M))) for M in mats)
    return tuple(RationalMatrix.from_floats(M, scale) for M in mats)


def certificate_from_result(result: Any, fleet: FleetConfig) -> Certificate | None:
    """Adapter from a `auvform.certification.CertifyResult` to a certificate, or None.

    Each ``CertificateEvidence`` of the result becomes a record: ``quadratic`` (one P common to
    its modes), ``per-mode`` (collected into one record, a P and a rate per mode) and ``dwell``
    (`auvform.switching.DwellCertificate`: one P per topology; the record's rate is the larger
    of its per-topology rates and the τ-th root of its switch bound, docs/certificates.md,
    "dwell"). Modes proven Schur stable by the exact test (a holding ``exact`` check, method
    "exact" or "per-mode") become an ``exact-schur`` record, which the verifier recomputes
    itself. A rejection becomes a ``witness`` record (`_witness_certificate`). A result with a
    non-empty ``certificate_records`` attribute (a tuple of `CertificateRecord`) is taken as
    it is. Returns None if there is nothing to store (e.g. method "components", which keeps no
    whole-lift certificate). A block-assembled P (`QuadraticCertificate.scale`) is stored as P̂
    with the exponents of D (``CertificateRecord.scale``).
    """
    direct = getattr(result, "certificate_records", None)
    if direct:  # certify filled the records itself
        from auvform._version import __version__

        data = fleet_data(fleet)
        return Certificate(data, fleet_hash(data), tuple(direct), f"auvform {__version__}")
    if getattr(result, "verdict", None) == "rejected":
        return _witness_certificate(result, fleet)
    if getattr(result, "verdict", None) != "certified":
        return None
    import numpy as np

    from auvform._version import __version__

    data = fleet_data(fleet)
    d_max = None if data.delay is None else data.delay[1]
    records: list[CertificateRecord] = []
    singles: list[tuple[ModeRef, Any]] = []
    for ev in getattr(result, "certificates", ()):
        modes = tuple(ModeRef(m.topology, m.delay) for m in ev.modes)
        if ev.kind == "quadratic" and ev.quadratic is not None:
            c = ev.quadratic
            stored, exps = c.P, None
            if c.scale is not None:  # P = D P̂ D: store P̂ and the exponents of D (d = 0.5·2^e)
                Ph = c.P / np.outer(c.scale, c.scale)
                stored, exps = (Ph + Ph.T) / 2, tuple(int(e) - 1 for e in np.frexp(c.scale)[1])
            records.append(
                CertificateRecord(
                    "quadratic",
                    modes,
                    d_max,
                    (rate_below_one(c.gamma),),
                    _scaled([stored]),
                    scale=exps,
                )
            )
        elif ev.kind == "path-dependent" and ev.graph is not None and ev.max_increase:
            records.append(
                CertificateRecord(
                    "path-dependent",
                    modes,
                    d_max,
                    (rate_below_one(ev.graph.gamma),),
                    _scaled(list(ev.graph.P)),  # one scale: the P_d are compared to each other
                    max_increase=int(ev.max_increase),
                )
            )
        elif ev.kind == "per-mode" and ev.quadratic is not None and len(modes) == 1:
            singles.append((modes[0], ev.quadratic))
        elif ev.kind == "dwell" and ev.dwell is not None:
            dc = ev.dwell
            tau = int(dc.tau)
            rate = max([*(float(g) for g in dc.gammas), float(dc.switch) ** (1.0 / tau)])
            if not rate < 1:
                return None
            rec = CertificateRecord(
                "dwell", modes, d_max, (rate_below_one(rate),), _scaled(list(dc.Ps)), tau
            )
            if data.delay is None and data.dwell:  # its own P_i may prove a better rate
                own = dwell_record(fleet, data.dwell)
                if own is not None and own.gammas[0] < rec.gammas[0]:
                    rec = own
            records.append(rec)
        else:  # a kind this format does not know: no partial certificate
            return None
    if singles:
        records.append(
            CertificateRecord(
                "per-mode",
                tuple(m for m, _ in singles),
                d_max,
                tuple(rate_below_one(c.gamma) for _, c in singles),
                tuple(_scaled([c.P])[0] for _, c in singles),
            )
        )
    exact = result.check("exact") if hasattr(result, "check") else None
    if exact is not None and exact.holds:
        by_label = {
            _label(m): m for m in _all_modes(data)
        }  # the labels of `auvform.certification.ModeRef`
        ex_modes = [
            by_label[str(lab)] for lab in exact.data.get("modes", []) if str(lab) in by_label
        ]
        if ex_modes:
            records.append(CertificateRecord("exact-schur", tuple(ex_modes), d_max, ()))
    dwell = result.check("dwell") if hasattr(result, "check") else None
    if not records and dwell is not None and dwell.holds and data.dwell and data.delay is None:
        fallback = dwell_record(fleet, data.dwell)
        if fallback is not None:
            records.append(fallback)
    if not records:
        return None
    return Certificate(data, fleet_hash(data), tuple(records), f"auvform {__version__}")


def _label(m: ModeRef) -> str:
    """``str`` of the same mode as an `auvform.certification.ModeRef` ("t", or "t@d")."""
    return m.topology if m.delay is None else f"{m.topology}@{m.delay}"


def round_down(x: float, digits: int = GAMMA_DIGITS) -> Fraction:
    """The largest multiple of 10^−digits that is ≤ x."""
    q = 10**digits
    return Fraction(math.floor(Fraction(x) * q), q)


def rate_above_one(x: float) -> Fraction | None:
    """`round_down` with as few digits (7 to 15) as keep a growth x > 1 above 1, or None when
    x is too close to 1 (or below it) for any of them."""
    for digits in range(GAMMA_DIGITS, 16):
        r = round_down(x, digits)
        if r > 1:
            return r
    return None


def _witness_certificate(result: Any, fleet: FleetConfig) -> Certificate | None:
    """A rejection: an ``unreachable`` record, or the witness as a mode sequence (time order)
    with a growth g > 1 per step.

    ``unreachable``: the topology held, whose mode has the eigenvalue 1 exactly (the error of an
    unreachable follower never decays; `auvform.verify` proves det(A − I) = 0 and the missing
    path); ``eigenvalue``: the topology held, g = ρ rounded down; ``delay`` / ``switching`` /
    ``switching-delay``: the periodic sequence; ``dwell``: its runs, sample by sample;
    ``product``: a stored witness re-verified by the gate. For periodic sequences g is the
    proven growth per step (else the estimated one) rounded down with enough digits to stay
    above 1 (`rate_above_one`); a growth that does not is not stored (None).
    `auvform.verify` proves ρ(Π) ≥ g^k exactly.
    """
    from auvform._version import __version__
    from auvform.report.evidence import witness_to_dict

    typed = getattr(result, "witness", None)
    w = typed if isinstance(typed, Mapping) else witness_to_dict(typed)
    if not isinstance(w, Mapping):
        return None
    data = fleet_data(fleet)
    d_max = None if data.delay is None else data.delay[1]
    top0 = data.topologies[0].name

    def proven(*keys: str) -> Fraction | None:
        for k in ("proven_growth", *keys):
            if w.get(k) is not None:
                return rate_above_one(float(w[k]))
        return None

    kind = w.get("kind")
    growth: Fraction | None
    if kind == "unreachable":
        rec = CertificateRecord("unreachable", (ModeRef(str(w["topology"]), d_max),), d_max, ())
        return Certificate(data, fleet_hash(data), (rec,), f"auvform {__version__}")
    if kind == "eigenvalue":
        seq = [ModeRef(str(w["topology"]), d_max)]
        growth = rate_above_one(float(w["rho"]))
    elif kind == "delay":
        seq = [ModeRef(str(w.get("topology") or top0), int(d)) for d in w["sequence"]]
        growth = proven("growth", "rho")
    elif kind == "switching":
        seq = [ModeRef(str(t), None) for t in w["sequence"]]
        growth = proven("growth")
    elif kind in ("switching-delay", "product"):
        seq = [ModeRef(str(x["topology"]), x["delay"]) for x in w["sequence"]]
        growth = proven("growth")
    elif kind == "dwell":
        seq = [
            ModeRef(str(r["topology"]), r["delay"])
            for r in w["runs"]
            for _ in range(int(r["samples"]))
        ]
        growth = proven()
    else:
        return None
    if growth is None:
        return None
    rec = CertificateRecord("witness", tuple(seq), d_max, (growth,))
    return Certificate(data, fleet_hash(data), (rec,), f"auvform {__version__}")


def dwell_record(fleet: FleetConfig, tau: int) -> CertificateRecord | None:
    """Multiple Lyapunov functions for topology switching with dwell ≥ τ (no delay), or None.

    Per topology P_i solves (A_i/r)ᵀP_i(A_i/r) − P_i = −I for r between ρ(A_i) and 1; the rate
    is the larger of max_i ‖A_i‖_{P_i} and max_{i≠j} (gain of A_i^τ from P_i to P_j)^{1/τ}
    (docs/certificates.md, "dwell"), computed in floating point on the rounded P_i; the best of
    a few r is returned if its rate is below 1. `auvform.verify` then proves it.
    """
    import numpy as np
    import scipy.linalg as sla

    from auvform.spectra import closed_loop_matrix

    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    As = [closed_loop_matrix(t.M, g.alpha, g.beta, g.T) for t in fleet.topologies]
    rhos = [float(np.max(np.abs(np.linalg.eigvals(A)))) for A in As]
    if len(As) < 2 or any(not r < 1 for r in rhos):
        return None
    powers = [np.linalg.matrix_power(A, tau) for A in As]
    best: tuple[float, tuple[RationalMatrix, ...]] | None = None
    for f in (0.1, 0.3, 0.5, 0.7, 0.9):
        Ps = []
        for A, rho in zip(As, rhos):
            r = rho + f * (1.0 - rho)
            try:
                X = sla.solve_discrete_lyapunov((A / r).T, np.eye(A.shape[0]))
            except (np.linalg.LinAlgError, ValueError):
                break
            Ps.append((X + X.T) / 2.0)
        if len(Ps) != len(As) or not all(np.all(np.isfinite(P)) for P in Ps):
            continue
        Rs = _scaled(Ps)
        Pf = [R.to_float() for R in Rs]
        try:
            rate = 0.0
            for i, (A, Ak) in enumerate(zip(As, powers)):
                lam = sla.eigh(A.T @ Pf[i] @ A, Pf[i], eigvals_only=True)[-1]
                rate = max(rate, float(lam) ** 0.5)
                for j in range(len(As)):
                    if j != i:
                        mu = sla.eigh(Ak.T @ Pf[j] @ Ak, Pf[i], eigvals_only=True)[-1]
                        rate = max(rate, float(max(mu, 0.0)) ** (1.0 / (2 * tau)))
        except (np.linalg.LinAlgError, ValueError):
            continue
        if best is None or rate < best[0]:
            best = (rate, Rs)
    if best is None or not best[0] * (1 + 1e-9) < 1:
        return None
    modes = tuple(ModeRef(t.name, None) for t in fleet.topologies)
    gamma = round_up(best[0] * (1 + 1e-9) + 1e-9)
    if not gamma < 1:
        return None
    return CertificateRecord("dwell", modes, None, (gamma,), best[1], tau)
