"""Certificate data of large fleets and of strongly connected components: what the records say.

`auvform.certificate` reads and writes certificate files; this module holds the parts that are
about the graph's structure rather than about one dense mode (docs/certificates.md §1, §4):

* `SparseTopologyData`: a topology of a large fleet (above `auvform.limits.MAX_FOLLOWERS`) as
  its leader links and receive edges, never as an n × n matrix, and its canonical hash part;
* the payloads of three record kinds: ``enclosure`` (`EnclosureProof`: every eigenvalue of
  B + L of one delay-free topology inside the stable set of Q_λ, by exact point, block and
  disc tests and proven bounds on the symmetric blocks), ``components`` (`ComponentsProof`:
  a record per distinct strongly connected component, which covers the whole topology because
  every mode is block triangular over them) and ``block-witness`` (`BlockWitnessProof`: a
  witness on the diagonal block of a union of components, or an exact Rayleigh quotient).

It imports nothing of auvform: the reader's checks come in as the ``rd`` argument (the
certificate reader), sub-records through the ``record`` callback.

Example
-------
>>> import numpy as np
>>> t = SparseTopologyData.from_edges("ring", 3, [0], [0, 1, 1, 2, 2, 0], [1, 0, 2, 1, 0, 2])
>>> t.leader_links, t.adjacency
((1, 0, 0), ((0, 1, 1), (1, 0, 1), (1, 1, 0)))
>>> topology_doc(t)["edges"]["i"]
[1, 1, 2, 2, 3, 3]
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property
from typing import Any

import numpy as np

__all__ = [
    "BLOCK_KINDS",
    "BlockWitnessProof",
    "BoundProof",
    "ComponentsProof",
    "EnclosureProof",
    "SparseTopologyData",
    "canonical_topology",
    "payload_doc",
    "read_payload",
    "read_topology",
    "topology_doc",
]

BLOCK_KINDS = ("quadratic", "per-mode", "exact-schur")
"""Record kinds a ``components`` part may hold (proven on the component's own modes)."""
MAX_WEIGHT = 2**53
"""Largest weight or Rayleigh vector entry a record may hold (a JSON reader keeps it exact)."""


# --------------------------------------------------------------------------- sparse topologies


@dataclass(frozen=True, eq=False)
class SparseTopologyData:
    """A topology as its leader links and receive edges i ← j (0-based, sorted, no repeats).

    ``leader`` lists the followers with b_i0 = 1; ``receivers[k] ← senders[k]`` is edge k,
    ordered by (receiver, sender). ``leader_links`` and ``adjacency`` give the dense form on
    demand, for the verifier's dense record kinds on fleets small enough to hold it.
    """

    name: str
    n: int
    leader: np.ndarray
    receivers: np.ndarray
    senders: np.ndarray

    @classmethod
    def from_edges(
        cls,
        name: str,
        n: int,
        leader: Sequence[int] | np.ndarray,
        receivers: Sequence[int] | np.ndarray,
        senders: Sequence[int] | np.ndarray,
    ) -> SparseTopologyData:
        """From 0-based arrays in any order (sorted and made read-only here; no repeats)."""
        lead = np.unique(np.asarray(leader, dtype=np.int64))
        i = np.asarray(receivers, dtype=np.int64)
        j = np.asarray(senders, dtype=np.int64)
        order = np.lexsort((j, i))
        i, j = i[order], j[order]
        for a in (lead, i, j):
            a.setflags(write=False)
        return cls(name, n, lead, i, j)

    @property
    def edges(self) -> int:
        return int(self.receivers.size)

    @cached_property
    def leader_links(self) -> tuple[int, ...]:
        b = np.zeros(self.n, dtype=np.int64)
        b[self.leader] = 1
        return tuple(int(x) for x in b)

    @cached_property
    def adjacency(self) -> tuple[tuple[int, ...], ...]:
        a = np.zeros((self.n, self.n), dtype=np.int64)
        a[self.receivers, self.senders] = 1
        return tuple(tuple(int(x) for x in row) for row in a)


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype="<i8").tobytes())
    return h.hexdigest()


def canonical_topology(t: SparseTopologyData) -> dict[str, Any]:
    """The hashed form: the name, and SHA-256 of the sorted 0-based leader list and of the
    sorted (receiver, sender) pairs, as little-endian int64 (docs/certificates.md §2)."""
    pairs = np.stack([t.receivers, t.senders], axis=1) if t.edges else np.zeros((0, 2))
    return {"name": t.name, "leader": _digest(t.leader), "edges": _digest(pairs)}


def topology_doc(t: SparseTopologyData) -> dict[str, Any]:
    """The JSON form: 1-based follower numbers, edges as two lists ``i`` (receiver), ``j``."""
    return {
        "name": t.name,
        "leader": (t.leader + 1).tolist(),
        "edges": {"i": (t.receivers + 1).tolist(), "j": (t.senders + 1).tolist()},
    }


def _ints(rd: Any, v: Any, where: str, lo: int, hi: int) -> np.ndarray:
    """A JSON list of integers in [lo, hi] as an int64 array (checked entry by entry)."""
    items = rd.seq(v, where)
    for x in items:
        if isinstance(x, bool) or not isinstance(x, int):
            raise rd.fail(where, f"expected integers, got {type(x).__name__}")
    a = np.array(items, dtype=np.int64) if items else np.zeros(0, dtype=np.int64)
    if a.size and (a.min() < lo or a.max() > hi):
        raise rd.fail(where, f"entries must lie in {lo}..{hi}")
    return a


def read_topology(rd: Any, t: Any, where: str, n: int, max_edges: int) -> SparseTopologyData:
    """A sparse topology of the fleet data (``leader`` and ``edges``), checked: followers in
    1..n, no self-loop, no edge or leader link twice, at most ``max_edges`` edges."""
    t = rd.obj(t, where, ("name", "leader", "edges"))
    name = rd.name(t["name"], f"{where}.name")
    lead = _ints(rd, t["leader"], f"{where}.leader", 1, n) - 1
    e = rd.obj(t["edges"], f"{where}.edges", ("i", "j"))
    i = _ints(rd, e["i"], f"{where}.edges.i", 1, n) - 1
    j = _ints(rd, e["j"], f"{where}.edges.j", 1, n) - 1
    if i.size != j.size:
        raise rd.fail(f"{where}.edges", "i and j must have the same length")
    if i.size > max_edges:
        raise rd.fail(f"{where}.edges", f"more than {max_edges} edges")
    if np.any(i == j):
        raise rd.fail(f"{where}.edges", "a follower cannot receive from itself")
    if np.unique(lead).size != lead.size:
        raise rd.fail(f"{where}.leader", "a follower listed twice")
    out = SparseTopologyData.from_edges(name, n, lead, i, j)
    if out.edges > 1 and np.any((np.diff(out.receivers) == 0) & (np.diff(out.senders) == 0)):
        raise rd.fail(f"{where}.edges", "an edge listed twice")
    return out


# --------------------------------------------------------------------------- payloads


@dataclass(frozen=True)
class BoundProof:
    """How an end of the symmetric blocks' spectrum is proven (docs/theory.md §8.2, §8.5).

    ``weights``: positive integers w, one per symmetric row in follower order; for the upper
    end λ_max ≤ max_i (|M|w)_i / w_i (weighted Gershgorin), for the lower end
    λ_min ≥ min_i (Mw)_i / w_i (Collatz–Wielandt). ``cholesky``: a dyadic σ with σI − M ≻ 0
    (upper end: λ_max < σ) or M − σI ≻ 0 (lower end: λ_min > σ), re-proven by a banded
    Cholesky factorization of bandwidth at most ``bandwidth`` (after reverse Cuthill–McKee).
    """

    method: str  # "weights" or "cholesky"
    weights: tuple[int, ...] = ()
    sigma: Fraction | None = None
    bandwidth: int | None = None


@dataclass(frozen=True)
class EnclosureProof:
    """An ``enclosure`` record's payload: the symmetric blocks' two ends (None: no symmetric
    block; ``lo`` None: no positive lower bound, the record then states no rate), and whether
    the directed blocks of at most 64 followers are decided by their characteristic polynomial
    (``"exact"``) or by Gershgorin discs (``"discs"``)."""

    hi: BoundProof | None
    lo: BoundProof | None
    blocks: str = "exact"


@dataclass(frozen=True)
class BlockWitnessProof:
    """A ``block-witness`` record's payload: ``followers`` (1-based, sorted), a union of strongly
    connected components whose diagonal block carries the witness; ``vector`` (one integer per
    follower listed) when the witness is an exact Rayleigh quotient of a symmetric block rather
    than a product of the block's own modes."""

    followers: tuple[int, ...]
    vector: tuple[int, ...] = ()


@dataclass(frozen=True)
class ComponentsProof:
    """A ``components`` record's payload: one (followers of a strongly connected component,
    record) pair per distinct component, the record proven on that component's own modes.
    In a decider's evidence the second element is a `auvform.certification.CertificateEvidence`
    (or the string ``"exact-schur"``); in a certificate it is a `CertificateRecord`."""

    parts: tuple[tuple[tuple[int, ...], Any], ...]


def _bound_doc(b: BoundProof | None, text: Callable[[Fraction], str]) -> dict[str, Any] | None:
    if b is None:
        return None
    if b.method == "weights":
        return {"method": "weights", "weights": list(b.weights)}
    assert b.sigma is not None
    return {"method": "cholesky", "sigma": text(b.sigma), "bandwidth": b.bandwidth}


def payload_doc(
    kind: str, payload: Any, text: Callable[[Fraction], str], record: Callable[[Any], Any]
) -> dict[str, Any]:
    """The JSON keys a record of ``kind`` adds for its payload (none for the dense kinds);
    ``text`` writes an exact number, ``record`` a sub-record."""
    if kind == "enclosure":
        p: EnclosureProof = payload
        return {
            "symmetric": {"hi": _bound_doc(p.hi, text), "lo": _bound_doc(p.lo, text)},
            "blocks": p.blocks,
        }
    if kind == "block-witness":
        w: BlockWitnessProof = payload
        return {"followers": list(w.followers), "vector": list(w.vector)}
    if kind == "components":
        c: ComponentsProof = payload
        return {"parts": [{"followers": list(f), "record": record(r)} for f, r in c.parts]}
    return {}


def _followers(rd: Any, v: Any, where: str, limit: int) -> tuple[int, ...]:
    items = rd.seq(v, where)
    if not 0 < len(items) <= limit:
        raise rd.fail(where, f"expected 1 to {limit} followers")
    out = tuple(rd.integer(x, where, 1, limit) for x in items)
    if any(b <= a for a, b in itertools.pairwise(out)):
        raise rd.fail(where, "followers must be listed in increasing order, once each")
    return out


def _bound(rd: Any, v: Any, where: str) -> BoundProof | None:
    if v is None:
        return None
    b = rd.obj(v, where, ("method",))
    if b["method"] == "weights":
        w = rd.obj(b, where, ("weights",))
        items = rd.seq(w["weights"], f"{where}.weights")
        weights = tuple(rd.integer(x, f"{where}.weights", 1, MAX_WEIGHT) for x in items)
        return BoundProof("weights", weights)
    if b["method"] == "cholesky":
        c = rd.obj(b, where, ("sigma", "bandwidth"))
        sigma = rd.number(c["sigma"], f"{where}.sigma")
        band = rd.integer(c["bandwidth"], f"{where}.bandwidth", 0, 10**7)
        return BoundProof("cholesky", sigma=sigma, bandwidth=band)
    raise rd.fail(f"{where}.method", "expected 'weights' or 'cholesky'")


def read_payload(
    rd: Any, r: Any, kind: str, where: str, followers: int, record: Callable[[Any, str], Any]
) -> Any:
    """The payload of a record of ``kind`` (None for the dense kinds), checked as read;
    ``record`` reads a sub-record (a ``components`` part) at a position."""
    if kind == "enclosure":
        e = rd.obj(r, where, ("symmetric", "blocks"))
        s = rd.obj(e["symmetric"], f"{where}.symmetric", ("hi", "lo"))
        if e["blocks"] not in ("exact", "discs"):
            raise rd.fail(f"{where}.blocks", "expected 'exact' or 'discs'")
        hi = _bound(rd, s["hi"], f"{where}.symmetric.hi")
        lo = _bound(rd, s["lo"], f"{where}.symmetric.lo")
        if hi is None and lo is not None:
            raise rd.fail(f"{where}.symmetric", "a lower end without an upper end")
        return EnclosureProof(hi, lo, str(e["blocks"]))
    if kind == "block-witness":
        b = rd.obj(r, where, ("followers", "vector"))
        f = _followers(rd, b["followers"], f"{where}.followers", followers)
        vec = tuple(
            rd.integer(x, f"{where}.vector", -MAX_WEIGHT, MAX_WEIGHT)
            for x in rd.seq(b["vector"], f"{where}.vector")
        )
        if vec and len(vec) != len(f):
            raise rd.fail(f"{where}.vector", "one entry per follower listed")
        return BlockWitnessProof(f, vec)
    if kind == "components":
        c = rd.obj(r, where, ("parts",))
        parts = []
        for k, part in enumerate(rd.seq(c["parts"], f"{where}.parts")):
            pw = f"{where}.parts[{k}]"
            part = rd.obj(part, pw, ("followers", "record"))
            inner = part["record"]
            # the kind first: a part never holds a components record, so nesting stops here
            if not isinstance(inner, dict) or inner.get("kind") not in BLOCK_KINDS:
                raise rd.fail(f"{pw}.record.kind", f"a part holds one of {', '.join(BLOCK_KINDS)}")
            sub = record(inner, f"{pw}.record")
            parts.append((_followers(rd, part["followers"], f"{pw}.followers", followers), sub))
        if not parts:
            raise rd.fail(f"{where}.parts", "at least one part")
        return ComponentsProof(tuple(parts))
    return None
