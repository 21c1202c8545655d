"""An independent judge of the verifier's verdicts on crafted certificates, and the harness.

**Truth** (`Judge.truth`): whether a fleet is stable, from tests/oracle.py's matrices (P of
(10) and the full lift Φ_d of (17), built from the decimals as written) and proofs checked
here, never by `auvform.verify`:

* *unstable* when some mode alone has ρ ≥ 1 (exact characteristic polynomial, Schur–Cohn), or
  some periodic sequence the fleet allows (delays in range, one delay value when it is
  constant, cyclic topology runs ≥ dwell) has ρ(Π) ≥ 1 exactly: candidate sequences are the
  witnesses of the seeds and of the crafted file, then the oracle's own beam search;
* *stable* when every claim is proven (`claims`, written from docs/certificates.md "Coverage"):
  a fixed mode by its exact Schur test; switching by a P with P ≻ 0 and P − RᵀPR ≻ 0 for every
  mode R of the claim, a dwell claim also by P_i per topology with P_i ≻ 0, P_i − AᵀP_iA ≻ 0
  and P_i − ΠᵀP_jΠ ≻ 0 for every product Π of τ' ≤ dwell modes (the proof of docs §4 with
  γ = 1, strict). Candidate matrices are those of the seeds and of the crafted file, parsed
  here; R is the reduced mode R_d = V⁺Φ_dV with ΦV = VR checked exactly (V embeds
  [E(k), F(k), E(k−1), …] into the full lift), so the oracle never uses auvform's builder.
* otherwise *unknown*.

**Proof** (`Judge.proves`, `Judge.rejection_proven`): do the crafted file's own records
(parsed here) prove what the verifier says, checked as above: every claim's modes listed in a
record that proves it (exact-schur: the mode's exact Schur test; per-mode, quadratic, dwell:
their matrices), or the rejection record's sequence allowed with ρ(Π) ≥ 1 (an unreachable
record: its mode has ρ ≥ 1 and a follower without a path to the leader).

A verified "certified" whose records do not prove it is **false** when the fleet is unstable
and **unproven** otherwise (a right answer for a wrong reason: a verifier bug all the same); a
verified "rejected" whose record does not replay is false when the fleet is stable, else
unproven.

**Harness** (`run`): worker processes (``python -m tests.certjudge worker SEEDS``) with
``RLIMIT_AS``; each job is (seed, index, mode), the worker regenerates the case
(`tests.certgen.make_case`) and runs it in-process (`auvform.certificate.read` +
`auvform.verify.verify_certificate`), through ``auvform verify`` or through ``auvform certify
--certificates STORE`` (typer's CliRunner in the worker). A job past its time bound is a hang:
the worker is killed and replaced.
"""

from __future__ import annotations

import itertools
import json
import os
import resource
import select
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import yaml
from flint import fmpq, fmpq_mat, fmpz_mat

from auvform.limits import MAX_ERRORS
from tests import certgen as G
from tests import certpool as P
from tests import oracle as O

MEMORY_LIMIT = 1 << 30
"""Address space of a worker (RLIMIT_AS): the issue's bound, < 1 GB."""
TIMEOUT = 10.0
"""CPU seconds per in-process or ``verify`` case (the issue's bound for every hostile input).
CPU, not wall time: the machine is shared, and a case that waits (a lock, a pipe) is caught by
`WALL_FACTOR`."""
GATE_TIMEOUT = 60.0
"""CPU seconds per gate case: a stale stored file makes ``certify`` solve the fleet."""
WALL_FACTOR = 20
"""A case is also a hang after this many times its CPU bound in wall time."""


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (Linux /proc; 0 where unavailable)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


# --------------------------------------------------------------------------- fleets as written


def spec_as_written(text: str, name: str = "fleet") -> O.Spec:
    """A fleet file read with YAML's BaseLoader: every scalar is its text, so the gains are
    the decimals as written (not the doubles PyYAML or auvform would make of them)."""
    d = yaml.load(text, Loader=yaml.BaseLoader)
    n = int(d["followers"])
    tops = []
    for k, t in enumerate(d["topologies"]):
        if "leader" in t:
            leader = tuple(int(i) for i in t["leader"])
        else:
            leader = tuple(i + 1 for i, b in enumerate(t["leader_links"]) if int(b))
        if "edges" in t:
            edges = tuple((int(i), int(j)) for i, j in t["edges"])
        elif "adjacency" in t:
            A = t["adjacency"]
            edges = tuple((i + 1, j + 1) for i in range(n) for j in range(n) if int(A[i][j]))
        else:
            Lp = t["laplacian"]
            edges = tuple(
                (i + 1, j + 1) for i in range(n) for j in range(n) if i != j and int(Lp[i][j])
            )
        tops.append(O.Topo(str(t.get("name", f"topology-{k + 1}")), leader, edges))
    g = d["gains"]
    dwell = (d.get("switching") or {}).get("dwell")
    delay = None
    if d.get("delay") not in (None, "null", "~"):
        dl = d["delay"]
        varying = str(dl.get("varying", "true")).lower() in ("true", "yes", "on")
        delay = (int(dl["min"]), int(dl["max"]), varying)
    return O.Spec(name, n, tuple(tops), g["alpha"], g["beta"], g["T"],
                  None if dwell is None else int(dwell), delay)  # fmt: skip


_POOL_SPECS: dict[str, O.Spec] = {}


def pool_spec(name: str) -> O.Spec:
    """A pool fleet as its file is written (`spec_as_written`)."""
    if name not in _POOL_SPECS:
        _POOL_SPECS[name] = spec_as_written(G.BY_NAME[name].yaml, name)
    return _POOL_SPECS[name]


def spec_of_doc(f: Any) -> O.Spec | None:
    """The ``fleet`` object of a certificate as an oracle Spec (parsed here, strictly), or None."""
    try:
        n = f["followers"]
        if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 8):
            return None
        tops = []
        for t in f["topologies"]:
            b, a = t["leader_links"], t["adjacency"]
            if len(b) != n or len(a) != n or any(len(r) != n for r in a):
                return None
            if any(x not in (0, 1) or isinstance(x, bool) for x in b + [y for r in a for y in r]):
                return None
            leader = tuple(i + 1 for i in range(n) if b[i])
            edges = tuple((i + 1, j + 1) for i in range(n) for j in range(n) if a[i][j])
            tops.append(O.Topo(str(t["name"]), leader, edges))
        gains = [str(P.safe_fraction(f["gains"][k])) for k in ("alpha", "beta", "T")]
        d = f["delay"]
        if isinstance(d, dict) and "max_increase" in d:
            return None  # the age model of a delay: claims this oracle does not model
        delay = None if d is None else (int(d["min"]), int(d["max"]), d["varying"] is True)
        dwell = f["dwell"]
        if dwell is not None and not isinstance(dwell, int):
            return None
    except (TypeError, KeyError, ValueError, ZeroDivisionError, AttributeError, OverflowError):
        return None
    return O.Spec("doc", n, tuple(tops), *gains, dwell=dwell, delay=delay)


def key_of(spec: O.Spec) -> tuple[Any, ...]:
    """What the truth depends on (not names of fleets; topology names matter to hints only)."""
    g = tuple(str(Fraction(x)) for x in (spec.alpha, spec.beta, spec.T))
    return (spec.n, spec.topologies, g, spec.effective_dwell, spec.delay)


# --------------------------------------------------------------------------- claims and modes


@dataclass(frozen=True)
class Claim:
    letters: tuple[O.Letter, ...]
    dwell: int  # 0: one fixed mode; 1: arbitrary switching; τ ≥ 2: topology runs ≥ τ


def claims(spec: O.Spec) -> list[Claim]:
    """What "certified" asserts, from docs/certificates.md ("Coverage")."""
    k = len(spec.topologies)
    tau = spec.effective_dwell

    def claim(ls: list[O.Letter]) -> Claim:
        return Claim(tuple(ls), 0 if len(ls) == 1 else (tau if k > 1 else 1))

    if spec.delay is None:
        return [claim([O.Letter(j, None) for j in range(k)])]
    if spec.constant_delay:
        return [claim([O.Letter(j, d) for j in range(k)]) for d in spec.delays]
    return [claim([O.Letter(j, d) for j in range(k) for d in spec.delays])]


def _embedding(n: int, L: int, T: fmpq) -> fmpq_mat:
    """V: r = [E(k), F(k), E(k−1), …, E(k−L)] ↦ z = [E(k), F(k), …, E(k−L), F(k−L)], with
    F(k−j) = (E(k−j+1) − E(k−j))/T (docs/certificates.md §3)."""
    V = fmpq_mat(2 * n * (L + 1), n * (L + 2))

    def rblock(j: int) -> int:  # the r block of E(k − j)
        return 0 if j == 0 else j + 1

    for i in range(n):
        V[i, i] = 1
        V[n + i, n + i] = 1
        for j in range(1, L + 1):
            V[2 * n * j + i, rblock(j) * n + i] = 1
            V[2 * n * j + n + i, rblock(j - 1) * n + i] += 1 / T
            V[2 * n * j + n + i, rblock(j) * n + i] += -1 / T
    return V


class Modes:
    """The oracle's matrices of one fleet: full-lift and reduced modes, exact, cached."""

    def __init__(self, spec: O.Spec) -> None:
        self.spec = spec
        self._red: dict[tuple[Any, ...], fmpq_mat] = {}
        self._truth: dict[O.Letter, O.ModeTruth] = {}

    def truth(self, x: O.Letter) -> O.ModeTruth:
        if 2 * self.spec.n * ((x.delay or 0) + 1) > 64:
            raise OracleLimit(f"mode {x} is too large for the oracle")
        if x not in self._truth:
            self._truth[x] = O.mode_truth(self.spec, self.spec.topologies[x.topology], x.delay)
        return self._truth[x]

    def lifted(self, x: O.Letter, L: int | None) -> fmpq_mat:
        """P of (10) without delay, else Φ_d of (17) on the full lift L ≥ d."""
        if (x, L, "full") not in self._red:
            t = self.spec.topologies[x.topology]
            M = (
                O.p_matrix(self.spec, t)
                if x.delay is None
                else O.phi_matrix(self.spec, t, x.delay, L)
            )
            self._red[(x, L, "full")] = M
        return self._red[(x, L, "full")]

    def reduced(self, x: O.Letter, L: int | None) -> fmpq_mat:
        """R_d on the lift L (P of (10) without delay), with Φ V = V R checked exactly."""
        if (x, L) not in self._red:
            t = self.spec.topologies[x.topology]
            if x.delay is None:
                R = O.p_matrix(self.spec, t)
            else:
                assert L is not None and x.delay <= L
                Phi = O.phi_matrix(self.spec, t, x.delay, L)
                V = _embedding(self.spec.n, L, O._q(self.spec.T))
                Vt = V.transpose()
                R = (Vt * V).inv() * (Vt * Phi * V)
                assert Phi * V == V * R, "the reduced lift is not invariant"
            self._red[(x, L)] = R
        return self._red[(x, L)]


# --------------------------------------------------------------------------- hints


@dataclass(frozen=True)
class Hint:
    """A candidate proof read from a certificate document (here, leniently): a quadratic or
    dwell family of matrices on the lift ``L``, or a witness sequence."""

    kind: str
    modes: tuple[tuple[str, int | None], ...]
    L: int | None
    mats: tuple[fmpq_mat, ...] = ()
    dwell: int = 1


def _pd(X: fmpq_mat) -> bool:
    """X ≻ 0 for a symmetric rational X, exactly: every leading principal minor of its integer
    form positive (Sylvester), each an exact flint determinant."""
    Z, _q = X.numer_denom()
    rows = Z.tolist()
    return all(fmpz_mat([r[:k] for r in rows[:k]]).det() > 0 for k in range(1, len(rows) + 1))


def hints_of(doc: Any) -> list[Hint]:
    out: list[Hint] = []
    try:
        unique = {json.dumps(r, sort_keys=True): r for r in list(doc["records"])[:2000]}
    except (TypeError, KeyError, ValueError):
        return out
    for r in list(unique.values())[:64]:
        try:
            kind = r["kind"]
            modes = tuple((str(m["topology"]), m["delay"]) for m in r["modes"])
            if len(modes) > 1000 or any(d is not None and not isinstance(d, int) for _, d in modes):
                continue
            L = r.get("d_max")
            L = L if isinstance(L, int) and not isinstance(L, bool) and 0 <= L <= 8 else None
            if kind in ("witness", "exact-schur", "unreachable"):
                out.append(Hint(kind, modes, L))
                continue
            if kind not in ("quadratic", "per-mode", "dwell"):
                continue
            mats = []
            for M in r["matrices"][:16]:
                den, rows = M["denominator"], M["rows"]
                N = len(rows)
                if not (isinstance(den, int) and den > 0 and 0 < N <= 40):
                    raise ValueError
                if any(len(row) != N or any(type(x) is not int for x in row) for row in rows):
                    raise ValueError
                X = fmpq_mat(rows) / den
                X = (X + X.transpose()) / 2
                sc = r.get("scale")
                if sc is not None:
                    if len(sc) != N or any(type(e) is not int or abs(e) > 400 for e in sc):
                        raise ValueError
                    D = fmpq_mat(N, N)
                    for i, e in enumerate(sc):
                        D[i, i] = fmpq(2) ** e
                    X = D * X * D
                mats.append(X)
            dwell = r.get("dwell") if kind == "dwell" else 1
            if not (isinstance(dwell, int) and 1 <= dwell <= MAX_PERIOD):
                continue
            out.append(Hint(kind, modes, L, tuple(mats), dwell))
        except (TypeError, KeyError, ValueError, AttributeError, ZeroDivisionError):
            continue
    return out


# --------------------------------------------------------------------------- truth


@dataclass(frozen=True)
class Truth:
    status: str  # "stable", "unstable", "unknown"
    reason: str


def allowed(spec: O.Spec, seq: Sequence[O.Letter]) -> bool:
    """Is the periodic sequence a signal the fleet allows (repeated forever)?"""
    if not seq:
        return False
    if spec.delay is None:
        if any(x.delay is not None for x in seq):
            return False
    else:
        lo, hi, _ = spec.delay
        if any(x.delay is None or not lo <= x.delay <= hi for x in seq):
            return False
        if spec.constant_delay and len({x.delay for x in seq}) > 1:
            return False
    return O.dwell_respected([x.topology for x in seq], spec.effective_dwell)


MAX_PERIOD = 5000
"""Longest sequence the oracle multiplies out exactly."""


class OracleLimit(Exception):
    """The oracle cannot decide this input within its own bounds (reported, never a verdict)."""


def grows(m: Modes, seq: Sequence[O.Letter]) -> bool:
    """ρ(Π) ≥ 1 exactly for the product of one period (time order), on the full lift
    (at most `MAX_PERIOD` samples: the entries of Π grow with its length). The lift is the
    largest delay of the sequence: states older than that are never read, so a longer lift only
    adds a nilpotent shift register and the same nonzero eigenvalues."""
    if len(seq) > MAX_PERIOD:
        raise OracleLimit(f"a period of {len(seq)} samples")
    L = max((x.delay for x in seq if x.delay is not None), default=None)
    N = m.lifted(seq[0], L).nrows()
    if N > 64:
        raise OracleLimit(f"a lift of dimension {N}")
    Pi = fmpq_mat(N, N)
    for i in range(N):
        Pi[i, i] = 1
    for x, k in O.runs_of(seq):
        Pi = m.lifted(x, L) ** k * Pi
    return not O.schur_stable(Pi.charpoly())


class Judge:
    """Truths of fleets (cached), with the candidate proofs of the seeds."""

    def __init__(self, seeds: list[P.Seed], search: bool = True) -> None:
        self.seed_hints = [h for s in seeds for h in hints_of(s.doc)]
        self.search = search
        self._cache: dict[tuple[Any, ...], Truth] = {}

    def letters(self, spec: O.Spec, h: Hint) -> list[O.Letter] | None:
        names = [t.name for t in spec.topologies]
        out = []
        for name, d in h.modes:
            if name not in names:
                return None
            out.append(O.Letter(names.index(name), d))
        return out

    def _quadratic(self, m: Modes, cl: Claim, h: Hint) -> bool:
        N = m.spec.n * (2 if m.spec.delay is None else (h.L or 0) + 2)
        if m.spec.delay is not None and (h.L is None or any(x.delay > h.L for x in cl.letters)):
            return False
        if m.spec.delay is None and h.L is not None:
            return False
        for Q in h.mats:
            if Q.nrows() != N or not _pd(Q):
                continue
            if all(_pd(Q - R.transpose() * Q * R) for R in (m.reduced(x, h.L) for x in cl.letters)):
                return True
        return False

    def _dwell(self, m: Modes, cl: Claim, h: Hint) -> bool:
        spec = m.spec
        seq = self.letters(spec, h)
        if h.kind != "dwell" or seq is None or h.dwell > cl.dwell or cl.dwell < 2:
            return False
        if (spec.delay is None) != (h.L is None) or (
            h.L is not None and any(x.delay > h.L for x in cl.letters)
        ):
            return False
        order = list(dict.fromkeys(x.topology for x in seq))
        if len(order) != len(h.mats):
            return False
        Qs = dict(zip(order, h.mats))
        sets: dict[int, list[fmpq_mat]] = {}
        for x in cl.letters:
            sets.setdefault(x.topology, []).append(m.reduced(x, h.L))
        if not set(sets) <= set(Qs):
            return False
        N = next(iter(sets.values()))[0].nrows()
        if any(Q.nrows() != N for Q in Qs.values()):
            return False
        for i, S in sets.items():
            Q = Qs[i]
            if not _pd(Q) or not all(_pd(Q - A.transpose() * Q * A) for A in S):
                return False
            if len(S) > 1 and len(S) ** h.dwell > 256:
                return False
            combos = itertools.product(S, repeat=h.dwell) if len(S) > 1 else [()]
            for combo in combos:
                Pi = S[0] ** h.dwell if not combo else combo[0]
                for A in combo[1:]:
                    Pi = A * Pi
                for j in sets:
                    if j != i and not _pd(Q - Pi.transpose() * Qs[j] * Pi):
                        return False
        return True

    def proves(self, spec: O.Spec, hints: Sequence[Hint]) -> str | None:
        """Do these records prove every claim of the fleet, as the oracle checks them (each
        claim's modes listed in a record that proves it; docs/certificates.md "Coverage")?
        None if they do, else the first claim they leave unproven."""
        m = Modes(spec)
        if len(claims(spec)) > 64 or len(O.letters(spec)) > 64:
            raise OracleLimit(f"{len(O.letters(spec))} modes")
        for cl in claims(spec):
            if not any(self._record_proves(m, cl, h) for h in hints):
                return f"no record proves {O.describe(spec, cl.letters)} (dwell {cl.dwell})"
        return None

    def _record_proves(self, m: Modes, cl: Claim, h: Hint) -> bool:
        seq = self.letters(m.spec, h)
        if seq is None or not set(cl.letters) <= set(seq):
            return False
        if cl.dwell == 0:  # one mode held forever
            (x,) = cl.letters
            if h.kind == "exact-schur":
                return m.truth(x).stable
            if h.kind == "per-mode":
                if len(h.mats) != len(seq):
                    return False
                return self._quadratic(
                    m, cl, Hint("quadratic", h.modes, h.L, (h.mats[seq.index(x)],))
                )
        if h.kind == "quadratic" or (
            h.kind == "dwell" and len({x.topology for x in cl.letters}) == 1
        ):
            return self._quadratic(m, cl, h)
        return h.kind == "dwell" and self._dwell(m, cl, h)

    def rejection_proven(self, spec: O.Spec, hints: Sequence[Hint]) -> bool:
        """Does the (one) rejection record show, as the oracle checks it, that the fleet is not
        stable: a witness sequence the fleet allows with ρ(Π) ≥ 1, or an unreachable record's
        mode with ρ ≥ 1 and a follower with no path to the leader?"""
        m = Modes(spec)
        for h in hints:
            seq = self.letters(spec, h)
            if seq is None:
                continue
            if h.kind == "witness" and allowed(spec, seq) and grows(m, seq):  # OracleLimit
                return True
            if h.kind == "unreachable" and len(seq) == 1 and allowed(spec, seq):
                # followers with no path to the leader receive only from each other: their
                # rows of M = B + L sum to zero, so every mode of the topology has the
                # eigenvalue 1 (E constant on them, F = 0, is an equilibrium at any delay)
                if O.unreachable(spec.n, spec.topologies[seq[0].topology]):
                    return True
        return False

    def truth(self, spec: O.Spec, extra: Sequence[Hint] = ()) -> Truth:
        """The fleet's true verdict (cached per fleet, unless ``extra`` hints decide it)."""
        key = key_of(spec)
        cached = self._cache.get(key)
        if cached is not None and cached.status != "unknown":
            return cached
        t = self._truth(spec, list(extra) + self.seed_hints, search=cached is None)
        if not extra or t.status != "unknown" or cached is None:
            self._cache[key] = t
        return t

    def _truth(self, spec: O.Spec, hints: list[Hint], search: bool) -> Truth:
        if spec.n * ((spec.delay[1] if spec.delay else 0) + 2) > 40 or len(spec.delays) > 8:
            return Truth("unknown", "too large for the oracle")
        m = Modes(spec)
        for x in O.letters(spec):
            mt = m.truth(x)
            if not mt.stable:
                return Truth("unstable", f"mode {mt.label} alone has ρ ≥ 1 (ρ ≈ {mt.rho_hi:.9f})")
        open_claims = [cl for cl in claims(spec) if cl.dwell != 0]
        proven = [
            any(
                (h.kind in ("quadratic", "dwell") and self._quadratic(m, cl, h))
                or self._dwell(m, cl, h)
                for h in hints
                if h.mats
            )
            for cl in open_claims
        ]
        if all(proven):
            return Truth("stable", "every claim proven by the oracle")
        for h in hints:
            if h.kind != "witness":
                continue
            seq = self.letters(spec, h)
            if seq is None or not allowed(spec, seq):
                continue
            try:
                if grows(m, seq):
                    return Truth("unstable", f"the sequence {O.describe(spec, seq)} has ρ ≥ 1")
            except OracleLimit:
                continue
        if search and self.search and spec.effective_dwell <= 64:  # runs of τ..2τ−1 samples
            r = O.search_witness(spec, width=24, depth=5, randoms=60)
            if r.witness is not None:
                return Truth("unstable", f"the oracle's search: {O.describe(spec, r.witness)}")
        return Truth("unknown", "neither proven stable nor a growing sequence found")


# --------------------------------------------------------------------------- the worker


def _target_data(name: str) -> Any:
    from auvform.certificate import fleet_data
    from auvform.config import loads

    return fleet_data(loads(G.BY_NAME[name].yaml, f"{name}.yaml"))


def _used(data: Any) -> dict[str, Any]:
    return {
        "followers": data.followers,
        "topologies": [[t.name, list(t.leader_links), [list(r) for r in t.adjacency]]
                       for t in data.topologies],
        "gains": [str(data.alpha), str(data.beta), str(data.T)],
        "delay": None if data.delay is None else list(data.delay),
        "dwell": data.dwell,
    }  # fmt: skip


def _inproc(case: G.Case, tmp: Path, target: str | None, check_hash: bool) -> dict[str, Any]:
    from auvform.certificate import CertificateError, dumps, loads, read
    from auvform.config import ConfigError
    from auvform.verify import verify_certificate

    path = tmp / "case.cert.json"
    path.write_bytes(case.data)
    try:
        data = None if target is None else _target_data(target)
    except ConfigError as exc:  # the fleet file itself is refused (verify: exit 2)
        return {"outcome": "invalid-fleet", "message": str(exc)[:300]}
    try:
        cert = read(path)
    except CertificateError as exc:
        msg = str(exc)
        return {"outcome": "invalid", "message": msg[:300], "lines": msg.count("\n") + 1}
    vr = verify_certificate(cert, data, check_hash=check_hash)
    out: dict[str, Any] = {"message": (vr.problems[0] if vr.problems else "")[:300]}
    if not vr.verified:
        out["outcome"] = "not-verified"
        return out
    out["outcome"] = "rejected" if vr.verdict == "rejected" else "verified"
    out["used"] = _used(cert.fleet if data is None else data)
    out["embedded"] = _used(cert.fleet)
    out["rate"] = None if vr.rate is None else str(vr.rate)
    out["roundtrip"] = loads(dumps(cert)) == cert
    return out


def _cli_verify(case: G.Case, tmp: Path) -> dict[str, Any]:
    from typer.testing import CliRunner

    from auvform.cli import app

    cert = tmp / "x.cert.json"
    cert.write_bytes(case.data)
    args = ["verify", str(cert)]
    if case.target is not None:
        fleet = tmp / f"{case.target}.yaml"
        fleet.write_text(G.BY_NAME[case.target].yaml, encoding="utf-8")
        args.append(str(fleet))
        if not case.check_hash:
            args.append("--ignore-hash")
    if case.index % 3 == 0:
        args += ["--format", "json"]
    if case.index % 4 == 1:
        args += ["--expect", "rejected"]
    r = CliRunner().invoke(app, args)
    return {
        "exit": r.exit_code,
        "exception": None if isinstance(r.exception, SystemExit) or r.exception is None
        else "".join(traceback.format_exception(r.exception))[-2000:],
        "stdout": r.stdout[-3000:],
        "stderr": r.stderr[-3000:],
        "args": args[1:],
        "inproc": _inproc(case, tmp, case.target, case.check_hash)["outcome"],
    }  # fmt: skip


def _cli_gate(case: G.Case, tmp: Path) -> dict[str, Any]:
    from typer.testing import CliRunner

    from auvform.cli import app

    target = case.target or G.BY_NAME[case.base.split("/")[0]].name
    store = tmp / "store"
    store.mkdir(exist_ok=True)
    for p in store.iterdir():
        p.unlink()
    (store / f"{target}.cert.json").write_bytes(case.data)
    fleet = tmp / f"{target}.yaml"
    fleet.write_text(G.BY_NAME[target].yaml, encoding="utf-8")
    args = ["certify", str(fleet), "--certificates", str(store), "--no-simulate", "-q"]
    r = CliRunner().invoke(app, [*args, "--format", "json"])
    verdict = status = None
    try:
        res = json.loads(r.stdout)["results"][0]
        verdict = res["verdict"]
        status = next(
            (c.get("data", c).get("certificate") for c in res["checks"] if c["name"] == "certificate"),
            None,
        )  # fmt: skip
    except (ValueError, KeyError, IndexError, TypeError):
        pass
    return {
        "exit": r.exit_code,
        "exception": None if isinstance(r.exception, SystemExit) or r.exception is None
        else "".join(traceback.format_exception(r.exception))[-2000:],
        "stdout": r.stdout[-1500:],
        "stderr": r.stderr[-3000:],
        "args": args[1:],
        "verdict": verdict,
        "status": status,
        "target": target,
        "inproc": _inproc(case, tmp, target, True)["outcome"],
    }  # fmt: skip


def worker(seeds_path: str) -> None:
    """Serve jobs from stdin, one JSON line each way; the protocol uses a private copy of fd 1."""
    proto = os.fdopen(os.dup(1), "w")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    seeds = P.load_seeds(Path(seeds_path))
    import auvform.cli
    import auvform.verify  # noqa: F401

    tmp = Path(tempfile.mkdtemp(prefix="certfuzz-worker-"))
    proto.write('{"ready": true}\n')
    proto.flush()
    for line in sys.stdin:
        job = json.loads(line)
        t0, c0 = time.perf_counter(), time.process_time()
        out: dict[str, Any]
        try:
            case = G.make_case(seeds, job["seed"], job["index"])
        except Exception:  # the generator's own bug, not auvform's
            out = {"outcome": "harness", "error": traceback.format_exc()[-3000:]}
            proto.write(json.dumps(out) + "\n")
            proto.flush()
            continue
        try:
            if job["mode"] == "inproc":
                out = _inproc(case, tmp, case.target, case.check_hash)
            elif job["mode"] == "verify-cli":
                out = _cli_verify(case, tmp)
            else:
                out = _cli_gate(case, tmp)
        except MemoryError:
            out = {"outcome": "memory"}
        except RecursionError as exc:
            out = {"outcome": "traceback", "error": f"RecursionError: {exc}"}
        except Exception:
            out = {"outcome": "traceback", "error": traceback.format_exc()[-3000:]}
        out["case"] = {"base": case.base, "ops": case.ops, "target": case.target,
                       "check_hash": case.check_hash}  # fmt: skip
        out["seconds"] = time.process_time() - c0
        out["wall"] = time.perf_counter() - t0
        out["rss_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        proto.write(json.dumps(out) + "\n")
        proto.flush()
        if out.get("outcome") == "memory":
            return


# --------------------------------------------------------------------------- the harness


class _Worker:
    def __init__(self, seeds_path: Path, root: Path, mem: int, log: Path) -> None:
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")

        def limit() -> None:
            resource.setrlimit(resource.RLIMIT_AS, (mem, mem))

        self.log = log.open("ab")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "tests.certjudge", "worker", str(seeds_path)],
            cwd=root,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.log,
            preexec_fn=limit,
            text=True,
        )
        self.job: dict[str, Any] | None = None
        self.deadline = time.monotonic() + 600  # imports on a loaded machine
        self.limit = TIMEOUT
        self.cpu0 = 0.0
        self.ready = False

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            if f is not None:
                f.close()
        self.log.close()


@dataclass
class Report:
    """What a run found: outcome counts, findings (kind, job, detail) and the measurements."""

    counts: Counter[str] = field(default_factory=Counter)
    findings: list[tuple[str, dict[str, Any], str]] = field(default_factory=list)
    max_seconds: dict[str, float] = field(default_factory=dict)
    sum_seconds: Counter[str] = field(default_factory=Counter)
    max_rss_kb: int = 0
    growth_le_one: Counter[str] = field(default_factory=Counter)
    seconds: float = 0.0


def run(
    seeds: list[P.Seed],
    jobs: list[dict[str, Any]],
    workdir: Path,
    judge: Judge,
    workers: int = 1,
    root: Path = P.ROOT,
    mem: int = MEMORY_LIMIT,
    progress: bool = False,
) -> Report:
    """Run every job (``{"seed", "index", "mode"}``) in workers, judge each result."""
    workdir.mkdir(parents=True, exist_ok=True)
    seeds_path = workdir / "seeds.json"
    P.save_seeds(seeds, seeds_path)
    log = workdir / "workers.log"
    rep = Report()
    todo = list(reversed(jobs))
    pool = [_Worker(seeds_path, root, mem, log) for _ in range(max(1, workers))]
    t0 = time.perf_counter()
    done = starts = 0
    try:
        while todo or any(w.job is not None for w in pool):
            for w in pool:
                if w.ready and w.job is None and todo:
                    w.job = todo.pop()
                    w.limit = GATE_TIMEOUT if w.job["mode"] == "gate" else TIMEOUT
                    w.cpu0 = _cpu_seconds(w.proc.pid)
                    w.deadline = time.monotonic() + WALL_FACTOR * w.limit
                    assert w.proc.stdin is not None
                    w.proc.stdin.write(json.dumps(w.job) + "\n")
                    w.proc.stdin.flush()
            live = [w.deadline for w in pool if w.job is not None or not w.ready]
            wait = max(0.0, min(live, default=time.monotonic() + 5.0) - time.monotonic())
            streams = {w.proc.stdout: w for w in pool if w.proc.stdout is not None}
            ready, _, _ = select.select(list(streams), [], [], min(wait, 0.5))
            now = time.monotonic()
            for i, w in enumerate(pool):
                assert w.proc.stdout is not None
                if w.proc.stdout in ready:
                    line = w.proc.stdout.readline()
                    if not line:  # the worker died (a crash, or RLIMIT_AS outside Python)
                        if w.job is not None:
                            _judge(rep, judge, seeds, w.job, {"outcome": "crash"})
                            done += 1
                        w.kill()
                        pool[i] = _Worker(seeds_path, root, mem, log)
                        continue
                    msg = json.loads(line)
                    if "ready" in msg:
                        w.ready = True
                        continue
                    assert w.job is not None
                    _judge(rep, judge, seeds, w.job, msg)
                    done += 1
                    w.job = None
                    if msg.get("outcome") == "memory":
                        w.kill()
                        pool[i] = _Worker(seeds_path, root, mem, log)
                elif (w.job is not None or not w.ready) and (
                    now > w.deadline
                    or (w.job is not None and _cpu_seconds(w.proc.pid) - w.cpu0 > w.limit)
                ):
                    if w.job is None:
                        starts += 1
                        if starts > 3:
                            raise RuntimeError(f"workers do not start: see {log}")
                    else:
                        _judge(rep, judge, seeds, w.job, {"outcome": "hang"})
                        done += 1
                    w.kill()
                    pool[i] = _Worker(seeds_path, root, mem, log)
            if progress and done and done % 500 == 0:
                print(f"  {done} jobs, {len(rep.findings)} findings", file=sys.stderr, flush=True)
    finally:
        for w in pool:
            w.kill()
    rep.seconds = time.perf_counter() - t0
    return rep


def _judge(
    rep: Report, judge: Judge, seeds: list[P.Seed], job: dict[str, Any], msg: dict[str, Any]
) -> None:
    mode = job["mode"]
    rep.counts[f"{mode}:cases"] += 1
    secs = float(msg.get("seconds", TIMEOUT if mode != "gate" else GATE_TIMEOUT))
    rep.max_seconds[mode] = max(rep.max_seconds.get(mode, 0.0), secs)
    rep.sum_seconds[mode] += secs
    rep.max_rss_kb = max(rep.max_rss_kb, int(msg.get("rss_kb", 0)))

    def find(kind: str, detail: str) -> None:
        rep.findings.append((kind, job, detail))
        rep.counts[f"{mode}:{kind}"] += 1

    outcome = msg.get("outcome")
    if outcome == "harness":
        raise RuntimeError(f"the fuzzer's own error on {job}:\n{msg['error']}")
    if outcome in ("hang", "memory", "crash", "traceback"):
        find(outcome, msg.get("error", outcome))
        return
    if mode == "inproc":
        rep.counts[f"inproc:{outcome}"] += 1
        if outcome == "invalid" and msg.get("lines", 1) != 1:
            find("multiline-error", msg["message"])
        if outcome in ("verified", "rejected"):
            _judge_verdict(rep, judge, G.make_case(seeds, job["seed"], job["index"]), msg, find)
        meta = msg["case"]
        pristine = not meta["ops"] and meta["check_hash"]
        if pristine and meta["target"] in (None, _fleet(meta["base"])):
            if meta["base"].endswith(G.RICH) and outcome not in ("verified", "rejected"):
                find("pristine-refused", f"{meta['base']}: {msg.get('message')}")
        return
    if mode == "verify-cli":
        _judge_cli(rep, msg, find)
        return
    _judge_gate(rep, judge, msg, find)


def _fleet(seed_name: str) -> str:
    return seed_name.split("/")[0]


def _judge_verdict(rep: Report, judge: Judge, case: G.Case, msg: dict[str, Any], find: Any) -> None:
    try:
        doc = json.loads(case.data.decode("utf-8-sig"))
    except (ValueError, UnicodeDecodeError):
        find("oracle-parse", "auvform verified a file Python's json cannot read")
        return
    if not msg.get("roundtrip", True):
        find("roundtrip", "loads(dumps(cert)) differs from cert")
    if case.target is None:
        spec = spec_of_doc(doc.get("fleet"))
        if spec is None:
            find("oracle-parse", "the oracle cannot read the fleet data auvform verified against")
            return
        mine = [spec.alpha, spec.beta, spec.T]
        if mine != msg["used"]["gains"] or spec.n != msg["used"]["followers"]:
            find(
                "reader-disagrees", f"gains {mine} as written, auvform read {msg['used']['gains']}"
            )
    else:
        spec = pool_spec(case.target)
    try:
        _judge_proof(rep, judge, spec, doc, msg["outcome"], find)
    except (OracleLimit, MemoryError, RecursionError) as exc:
        find("oracle-limit", f"the oracle cannot judge this case: {type(exc).__name__}: {exc}")


def _judge_proof(
    rep: Report, judge: Judge, spec: O.Spec, doc: Any, verdict: str, find: Any
) -> None:
    hints = hints_of(doc)
    if verdict == "rejected":
        g = None
        try:
            g = P.safe_fraction(doc["records"][0]["gammas"][0])
        except (KeyError, IndexError, TypeError, ValueError, ZeroDivisionError):
            pass
        if g is not None and g <= 1:
            rep.growth_le_one["< 1" if g < 1 else "= 1"] += 1
        if not judge.rejection_proven(spec, hints):
            truth = judge.truth(spec, hints)
            if truth.status == "stable":
                find("false-rejected", f"a stable fleet ({truth.reason}); growth claim {g}")
            else:
                find("unproven-rejected", f"the record does not replay for the oracle "
                     f"(ρ(Π) < 1 or not allowed; growth {g}); the fleet is {truth.status}")  # fmt: skip
    else:
        why = judge.proves(spec, hints)
        if why is not None:
            truth = judge.truth(spec, hints)
            if truth.status == "unstable":
                find("false-verified", truth.reason)
            else:
                find("unproven-verified", f"{why}; the fleet is {truth.status} ({truth.reason})")


def _bad_output(msg: dict[str, Any]) -> str | None:
    text = msg.get("stdout", "") + msg.get("stderr", "")
    if msg.get("exception"):
        return msg["exception"]
    if "Traceback" in text or "internal error" in text:
        return text[-1500:]
    return None


def _judge_cli(rep: Report, msg: dict[str, Any], find: Any) -> None:
    """``auvform verify``: 0 only for a proof of stability; 1 not verified or a verified
    rejection; 2 unreadable or invalid input; one stderr line at most."""
    bad = _bad_output(msg)
    if bad:
        find("traceback", bad)
        return
    table = {"invalid": 2, "invalid-fleet": 2, "not-verified": 1, "verified": 0, "rejected": 1}
    if "--expect" in msg["args"]:  # --expect rejected: 0 only for a verified witness
        table.update(verified=1, rejected=0)
    want = table.get(msg["inproc"])
    rep.counts[f"verify-cli:exit-{msg['exit']}"] += 1
    if want is not None and msg["exit"] != want:
        find("exit-code", f"exit {msg['exit']}, the table says {want} ({msg['inproc']}): "
             f"auvform verify {' '.join(msg['args'])}; stdout {msg['stdout'][:200]!r}")  # fmt: skip
    lines = [x for x in msg["stderr"].splitlines() if x.strip()]
    # an invalid fleet file gets every problem at once (docs/commands.md, "Errors"): one
    # distinct "auvform: error:" line each, at most MAX_ERRORS; anything else is one line
    every_problem = (
        msg["inproc"] == "invalid-fleet"
        and len(lines) <= MAX_ERRORS
        and len(set(lines)) == len(lines)
        and all(x.startswith("auvform: error: ") for x in lines)
    )
    if len(lines) > 1 and not every_problem:
        find("stderr-lines", f"{len(lines)} lines on stderr: {msg['stderr'][:300]!r}")


def _judge_gate(rep: Report, judge: Judge, msg: dict[str, Any], find: Any) -> None:
    bad = _bad_output(msg)
    if bad:
        find("traceback", bad)
        return
    verdict, status = msg["verdict"], msg["status"]
    rep.counts[f"gate:{status}"] += 1
    rep.counts[f"gate-verdict:{verdict}"] += 1
    want = {"certified": 0, "rejected": 1, "inconclusive": 1, "invalid": 2}.get(verdict or "")
    if want is None or msg["exit"] != want:
        find("exit-code", f"gate exit {msg['exit']} with verdict {verdict}")
    if msg["inproc"] == "invalid-fleet":
        if verdict != "invalid" or msg["exit"] != 2:
            find("exit-code", f"an invalid fleet file: gate verdict {verdict}, exit {msg['exit']}")
        return
    reused = status == "reused"
    if reused != (msg["inproc"] in ("verified", "rejected")):
        find("gate-disagrees", f"store status {status}, in-process verify says {msg['inproc']}")
    spec = pool_spec(msg["target"])
    if verdict in ("certified", "rejected"):
        truth = judge.truth(spec)
        if verdict == "certified" and truth.status == "unstable":
            find("false-verified", f"gate ({status}): {truth.reason}")
        if verdict == "rejected" and truth.status == "stable":
            find("false-rejected", f"gate ({status}): {truth.reason}")


def jobs_for(seed: int, count: int, cli_every: int, gate_every: int) -> list[dict[str, Any]]:
    out = []
    for i in range(count):
        out.append({"seed": seed, "index": i, "mode": "inproc"})
        if cli_every and i % cli_every == 0:
            out.append({"seed": seed, "index": i, "mode": "verify-cli"})
        if gate_every and i % gate_every == 0:
            out.append({"seed": seed, "index": i, "mode": "gate"})
    return out


def dump(rep: Report, seeds: list[P.Seed], out: Path, per_kind: int = 2) -> list[Path]:
    """Write the first ``per_kind`` cases of each kind of finding and set of mutations (at most
    200 in all): the certificate, the fleet file, what was run and found."""
    written: list[Path] = []
    seen: Counter[tuple[str, ...]] = Counter()
    for kind, job, detail in rep.findings:
        case = G.make_case(seeds, job["seed"], job["index"])
        sig = (kind, job["mode"], *sorted(set(case.ops)))
        seen[sig] += 1
        if seen[sig] > per_kind or len(written) >= 200:
            continue
        d = out / f"{kind}-{job['mode']}-{job['seed']}-{job['index']}"
        d.mkdir(parents=True, exist_ok=True)
        (d / "case.cert.json").write_bytes(case.data)
        target = case.target or _fleet(case.base)
        (d / f"{target}.yaml").write_text(G.BY_NAME[target].yaml, encoding="utf-8")
        info = {"kind": kind, "mode": job["mode"], "ops": case.ops, "base": case.base,
                "target": case.target, "check_hash": case.check_hash, "detail": detail}  # fmt: skip
        (d / "info.json").write_text(json.dumps(info, indent=1), encoding="utf-8")
        written.append(d)
    return written


def summary(rep: Report) -> list[str]:
    c = rep.counts

    def total(kind: str) -> int:
        return sum(v for k, v in c.items() if k.endswith(":" + kind))

    rows = [
        ("cases (in-process)", c["inproc:cases"]),
        ("  verified (certified)", c["inproc:verified"]),
        ("  verified (rejected)", c["inproc:rejected"]),
        ("  refused: invalid file", c["inproc:invalid"]),
        ("  refused: not verified", c["inproc:not-verified"]),
        ("cases through auvform verify", c["verify-cli:cases"]),
        ("cases through certify --certificates", c["gate:cases"]),
        ("  gate: stored file reused / re-solved / solved", " / ".join(
            str(c[f"gate:{k}"]) for k in ("reused", "re-solved", "solved"))),
        ("  gate verdicts: certified / rejected / inconclusive / invalid", " / ".join(
            str(c[f"gate-verdict:{k}"]) for k in ("certified", "rejected", "inconclusive", "invalid"))),
        ("false VERIFIED", total("false-verified")),
        ("false REJECTED", total("false-rejected")),
        ("verified, but the records prove nothing (oracle): certified / rejected",
         f"{total('unproven-verified')} / {total('unproven-rejected')}"),
        ("tracebacks", total("traceback")),
        ("hangs", total("hang")),
        ("memory (RLIMIT_AS) / crashes", f"{total('memory')} / {total('crash')}"),
        ("wrong exit codes", total("exit-code")),
        ("other findings", sum(1 for k, _, _ in rep.findings if k in
                               ("multiline-error", "stderr-lines", "gate-disagrees", "roundtrip",
                                "reader-disagrees", "oracle-parse", "oracle-limit", "pristine-refused"))),
        ("max CPU seconds of a case (in-process / verify / gate)", " / ".join(
            f"{rep.max_seconds.get(m, 0.0):.2f}" for m in ("inproc", "verify-cli", "gate"))),
        ("mean CPU seconds of a case (in-process / verify / gate)", " / ".join(
            f"{rep.sum_seconds[m] / max(1, c[m + ':cases']):.3f}" for m in ("inproc", "verify-cli", "gate"))),
        ("max RSS of a worker", f"{rep.max_rss_kb / 1024:.0f} MB"),
        ("verified witnesses claiming growth ≤ 1", dict(rep.growth_le_one) or 0),
        ("wall seconds", f"{rep.seconds:.0f}"),
    ]  # fmt: skip
    return [f"{k:56s} {v}" for k, v in rows]


if __name__ == "__main__" and len(sys.argv) > 2 and sys.argv[1] == "worker":
    worker(sys.argv[2])
