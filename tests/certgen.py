"""Crafted certificate files: a seeded grammar of valid certificates and their mutations.

The fuzzer of issue 23 (tests/test_certfuzz.py, bench/certfuzz.py) feeds the verifier
(`auvform.certificate.read` + `auvform.verify.verify_certificate`, ``auvform verify`` and the
gate's store) documents made here, and tests/certjudge.py judges the verdicts independently.

The fleets and the seeds (auvform's own certificates and witnesses of them, and synthesized
ones) are tests/certpool.py's.

* **Cases** (`make_case`): a seed, 0–3 document mutations from `OPS` (records dropped, duplicated,
  reordered, swapped between fleets; kinds changed; modes dropped, duplicated, reordered,
  swapped between topologies; γ, growth, d_max, dwell, scale and matrix edits; numbers as
  huge/tiny/long decimals and p/q strings; fleet data edited with and without the hash
  updated; wrong types, deep nesting, huge arrays within the size cap), sometimes a text-level
  mutation (truncation, BOM, bytes that are not UTF-8, duplicate keys), and the fleet to verify
  against (its own data, the seed's fleet file, or another pool fleet, with or without the hash
  check). ``make_case(seeds, seed, i)`` is a pure function of its arguments.
"""

from __future__ import annotations

import copy
import json
import random
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from tests.certpool import BY_NAME, POOL, Seed, hash_of, safe_fraction

__all__ = ["BY_NAME", "OPS", "POOL", "Case", "Raw", "Seed", "make_case", "serialize"]

# --------------------------------------------------------------------------- raw JSON tokens


class Raw:
    """JSON text put into the document as it is (numbers JSON cannot round-trip, nesting)."""

    def __init__(self, text: str) -> None:
        self.text = text


def serialize(doc: Any) -> str:
    """``json.dumps`` (compact, by the C encoder) with every `Raw` replaced by its text."""
    raws: list[str] = []

    def default(v: Any) -> str:
        if not isinstance(v, Raw):
            raise TypeError(type(v).__name__)
        raws.append(v.text)
        return f"\x00RAW{len(raws) - 1}\x00"

    text = json.dumps(doc, default=default)
    for k, r in enumerate(raws):
        text = text.replace(f'"\\u0000RAW{k}\\u0000"', r, 1)
    return text


# --------------------------------------------------------------------------- value pools

NUMBER_TEXTS = (
    "1e999999999", "1e-999999999", "-1e999999999", "1e400", "1e-400", "1E+30", "0", "-0", "0.0",
    "1", "1.0", "0.5", "-0.5", "2", "1/0", "0/5", "3/-4", "-3/-4", "1/3", "22/7", "0x10", "1_0",
    "inf", "nan", "Infinity", " 0.5 ", "0.5\n", "+0.5", "١/٢", "½", "", "e", "1e", "--1",
    "0.5.5", "0.99999999999999999999999", "1.00000000000000000000001", "9" * 250,
    "0." + "9" * 199, "0." + "9" * 200, "1/" + "7" * 300, "1e-30", "1e30",
)  # fmt: skip
"""Strings where the format wants an exact decimal (γ, gains)."""


def huge_digits(rng: random.Random) -> str:
    return rng.choice(["9" * 4301, "1" + "0" * 10**5, "7" * 10**6])


def raw_number(rng: random.Random) -> Raw:
    """A JSON number token Python's json reads as inf, 0, a huge int or NaN."""
    return Raw(
        rng.choice(
            ["1e999999999", "-1e999999999", "1e-999999999", "NaN", "Infinity", "-Infinity",
             "1.5", "-0.0", "1e400", str(2**64 + 1), "-" + str(2**63), huge_digits(rng)]
        )
    )  # fmt: skip


def garbage(rng: random.Random) -> Any:
    """A value of the wrong type (or an odd one of the right type)."""
    k = rng.randrange(16)
    return [
        None, True, False, 0, -1, 1.5, "", "x", [], {}, [[]], {"a": 1}, 2**70,
        raw_number(rng), rng.choice(NUMBER_TEXTS), [None] * 3,
    ][k]  # fmt: skip


def scale_text(x: Any, rng: random.Random) -> str:
    """x (an exact decimal string) times 1 ± 10^−k."""
    try:
        v = safe_fraction(x)
    except (ValueError, ZeroDivisionError):
        v = Fraction(1, 2)
    k = rng.randint(1, 14)
    v *= 1 + rng.choice([-1, 1]) * Fraction(1, 10**k)
    return str(v) if rng.random() < 0.3 else _decimal(v, k + 12)


def _decimal(v: Fraction, digits: int) -> str:
    """v rounded to ``digits`` decimals, as decimal text."""
    q = round(v * 10**digits)
    s = str(abs(q)).rjust(digits + 1, "0")
    return ("-" if q < 0 else "") + s[:-digits] + "." + s[-digits:]


# --------------------------------------------------------------------------- mutations


@dataclass
class Ctx:
    rng: random.Random
    seeds: list[Seed]
    base: Seed
    hash_update: bool  # fleet edits recompute fleet_hash (the embedded data stays consistent)


def _records(doc: Any) -> list[Any]:
    recs = doc["records"]
    if not isinstance(recs, list) or not recs:
        raise LookupError("no records")
    return recs


def _rec(doc: Any, c: Ctx) -> dict[str, Any]:
    r = c.rng.choice(_records(doc))
    if not isinstance(r, dict):
        raise LookupError("not a record")
    return r


def _fleet_modes(doc: Any) -> list[dict[str, Any]]:
    f = doc["fleet"]
    delays = [None] if f["delay"] is None else list(range(f["delay"]["min"], f["delay"]["max"] + 1))
    return [{"topology": t["name"], "delay": d} for t in f["topologies"] for d in delays]


def _other(c: Ctx) -> Seed:
    return c.rng.choice(c.seeds)


def _rehash(doc: Any, c: Ctx) -> None:
    if c.hash_update:
        try:
            doc["fleet_hash"] = hash_of(doc["fleet"])
        except (TypeError, KeyError, ValueError, ZeroDivisionError, AttributeError):
            pass


# records -------------------------------------------------------------------------------


def op_rec_drop(doc: Any, c: Ctx) -> None:
    recs = _records(doc)
    del recs[c.rng.randrange(len(recs))]


def op_rec_dup(doc: Any, c: Ctx) -> None:
    recs = _records(doc)
    recs.insert(c.rng.randrange(len(recs) + 1), copy.deepcopy(c.rng.choice(recs)))


def op_rec_shuffle(doc: Any, c: Ctx) -> None:
    c.rng.shuffle(_records(doc))


def op_rec_foreign(doc: Any, c: Ctx) -> None:
    """A record of another seed (another fleet, or another proof of the same one)."""
    recs = doc["records"]
    other = _other(c).doc["records"]
    recs.insert(c.rng.randrange(len(recs) + 1), copy.deepcopy(c.rng.choice(other)))


def op_rec_swap_all(doc: Any, c: Ctx) -> None:
    doc["records"] = copy.deepcopy(_other(c).doc["records"])


def op_rec_clear(doc: Any, c: Ctx) -> None:
    doc["records"] = []


def op_rec_many(doc: Any, c: Ctx) -> None:
    r = _rec(doc, c)
    doc["records"] = [copy.deepcopy(r) for _ in range(c.rng.choice([2, 50, 999, 1000, 1001]))]


def op_kind(doc: Any, c: Ctx) -> None:
    from auvform.certificate import KINDS

    kinds = list(KINDS)
    extra = ["lyapunov-krasovskii", "product-bound", "Quadratic", "", None, 1, ["witness"]]
    _rec(doc, c)["kind"] = c.rng.choice(kinds * 3 + extra)


def op_exact_schur(doc: Any, c: Ctx) -> None:
    """Replace a record by an exact-schur record of its modes (or of every mode)."""
    r = _rec(doc, c)
    modes = r["modes"] if c.rng.random() < 0.5 else _fleet_modes(doc)
    g = [] if c.rng.random() < 0.6 else [c.rng.choice(["0.9999999", "1", "0.5", "0.99"])]
    r.update(kind="exact-schur", modes=modes, gammas=g, matrices=[])


# modes ----------------------------------------------------------------------------------


def _modes(doc: Any, c: Ctx) -> list[Any]:
    ms = _rec(doc, c)["modes"]
    if not isinstance(ms, list) or not ms:
        raise LookupError("no modes")
    return ms


def op_mode_drop(doc: Any, c: Ctx) -> None:
    ms = _modes(doc, c)
    del ms[c.rng.randrange(len(ms))]


def op_mode_dup(doc: Any, c: Ctx) -> None:
    ms = _modes(doc, c)
    ms.insert(c.rng.randrange(len(ms) + 1), copy.deepcopy(c.rng.choice(ms)))


def op_mode_shuffle(doc: Any, c: Ctx) -> None:
    ms = _modes(doc, c)
    if c.rng.random() < 0.5:
        ms.reverse()
    else:
        c.rng.shuffle(ms)


def op_mode_topology(doc: Any, c: Ctx) -> None:
    """A mode moved to another topology of the fleet (or one it does not have)."""
    m = c.rng.choice(_modes(doc, c))
    names = [t["name"] for t in doc["fleet"]["topologies"]]
    m["topology"] = c.rng.choice([*names, "nowhere", "ring", "star", "chain", ""])


def op_mode_delay(doc: Any, c: Ctx) -> None:
    m = c.rng.choice(_modes(doc, c))
    d = m.get("delay")
    m["delay"] = c.rng.choice(
        [None, 0, 1, 2, 3, 4, -1, 1000, 1001, 10**9, "1", 1.0, True]
        + ([d - 1, d + 1] if isinstance(d, int) else [])
    )


def op_mode_add(doc: Any, c: Ctx) -> None:
    ms = _modes(doc, c)
    ms.append(c.rng.choice(_fleet_modes(doc)))


def op_mode_foreign(doc: Any, c: Ctx) -> None:
    """The modes of another record of any seed (a witness sequence, a quadratic's set)."""
    _rec(doc, c)["modes"] = copy.deepcopy(c.rng.choice(_other(c).doc["records"])["modes"])


def op_mode_many(doc: Any, c: Ctx) -> None:
    r = _rec(doc, c)
    m = c.rng.choice(r["modes"])
    r["modes"] = [m] * c.rng.choice([3, 100, 1000, 1001, 20000, 200000])


def op_mode_period(doc: Any, c: Ctx) -> None:
    """A witness sequence repeated, rotated or cut (runs of one topology change length)."""
    ms = _modes(doc, c)
    k = c.rng.randrange(len(ms))
    how = c.rng.randrange(3)
    new = ms * c.rng.choice([2, 3]) if how == 0 else (ms[k:] + ms[:k] if how == 1 else ms[:k] or ms)
    _rec(doc, c)["modes"] = copy.deepcopy(new)


# numbers ----------------------------------------------------------------------------------


def op_gamma(doc: Any, c: Ctx) -> None:
    r = _rec(doc, c)
    gs = r["gammas"]
    if isinstance(gs, list) and gs and c.rng.random() < 0.6:
        j = c.rng.randrange(len(gs))
        gs[j] = scale_text(gs[j], c.rng)
    elif isinstance(gs, list) and gs and c.rng.random() < 0.7:
        gs[c.rng.randrange(len(gs))] = c.rng.choice(
            ["1", "0.9999999", "1.0000001", "0.5", "0.999", "1.001", "2", *NUMBER_TEXTS]
        )
    else:
        r["gammas"] = c.rng.choice([[], ["0.99", "0.99"], gs * 2 if isinstance(gs, list) else []])


def op_growth(doc: Any, c: Ctx) -> None:
    """A witness's growth claim below, at or above 1, or just above/below the stated one."""
    ws = [x for x in _records(doc) if isinstance(x, dict) and x.get("kind") == "witness"]
    r = c.rng.choice(ws) if ws else _rec(doc, c)
    g = r["gammas"][0] if isinstance(r.get("gammas"), list) and r["gammas"] else "1"
    r["gammas"] = [
        c.rng.choice(
            ["0.5", "0.9", "0.999999", "1", "1.0000001", "1/2", "0.0001", "1e-999999999",
             scale_text(g, c.rng), scale_text(g, c.rng), str(g)]
        )
    ]  # fmt: skip


def op_number_raw(doc: Any, c: Ctx) -> None:
    """A number where the format wants a string (or an odd JSON number token)."""
    r = _rec(doc, c)
    where = c.rng.choice(["gammas", "d_max", "dwell"])
    v = raw_number(c.rng) if c.rng.random() < 0.7 else c.rng.choice([0.5, 1, 0.99, 2])
    r[where] = [v] if where == "gammas" else v


def op_huge_digits(doc: Any, c: Ctx) -> None:
    """A string of up to 10⁶ digits as a γ, a gain or p/q."""
    t = huge_digits(c.rng)
    t = c.rng.choice([t, "0." + t, "1/" + t, t + "/" + t, "1e" + t[:12]])
    if c.rng.random() < 0.5:
        r = _rec(doc, c)
        r["gammas"] = [t] + (r["gammas"][1:] if isinstance(r.get("gammas"), list) else [])
    else:
        doc["fleet"]["gains"][c.rng.choice(["alpha", "beta", "T"])] = t
        _rehash(doc, c)


def op_d_max(doc: Any, c: Ctx) -> None:
    r = _rec(doc, c)
    d = r.get("d_max")
    r["d_max"] = c.rng.choice(
        [None, 0, 1, 2, 3, 4, 5, -1, 1000, 1001, "2", 2.0]
        + ([d - 1, d + 1, d + 1] if isinstance(d, int) else [])
    )


def op_dwell(doc: Any, c: Ctx) -> None:
    r = _rec(doc, c)
    d = r.get("dwell")
    r["dwell"] = c.rng.choice(
        [None, 0, 1, 2, 3, 7, 8, 9, 40, 41, 100000, 100001, 10**9, -1, "8", 8.0, True]
        + ([d - 1, d + 1, 2 * d] if isinstance(d, int) else [])
    )


def op_dwell_long(doc: Any, c: Ctx) -> None:
    """A dwell record's τ and the fleet's dwell raised together (the hash updated or not): the
    switch products A^τ outgrow the exact test and the rigorous floating-point one decides."""
    r = next((x for x in _records(doc) if isinstance(x, dict) and x.get("kind") == "dwell"), None)
    if r is None:
        raise LookupError("no dwell record")
    tau = c.rng.choice([9, 20, 50, 100, 200, 400, 1000, 3000])
    r["dwell"] = tau
    doc["fleet"]["dwell"] = tau + c.rng.choice([0, 0, 1, -1, 100])
    if c.rng.random() < 0.5:
        r["gammas"] = [scale_text(r["gammas"][0], c.rng)]
    _rehash(doc, c)


def op_scale(doc: Any, c: Ctx) -> None:
    """Scale exponents: uniform (the same form: still a proof), random, at and past ±400."""
    r = _rec(doc, c)
    mats = r.get("matrices") or [{"rows": [[0]]}]
    N = len(mats[0]["rows"])
    how = c.rng.randrange(5)
    e = c.rng.choice([0, 1, -3, 40, 400, -400])
    r["scale"] = (
        [e] * N
        if how == 0
        else [c.rng.randint(-400, 400) for _ in range(N)]
        if how == 1
        else [c.rng.choice([400, -400, 401, -401, 10**6]) for _ in range(N)]
        if how == 2
        else [e] * c.rng.choice([0, 1, N + 1])
        if how == 3
        else c.rng.choice([None, "1", [1.5] * N, [True] * N, {}])
    )


# matrices ---------------------------------------------------------------------------------


def _matrix(doc: Any, c: Ctx) -> dict[str, Any]:
    mats = _rec(doc, c)["matrices"]
    if not isinstance(mats, list) or not mats:
        raise LookupError("no matrices")
    return c.rng.choice(mats)


def op_matrix_entry(doc: Any, c: Ctx) -> None:
    """One entry (and its mirror, or not) moved by a little, a lot, or replaced."""
    M = _matrix(doc, c)
    rows = M["rows"]
    N = len(rows)
    i, j = c.rng.randrange(N), c.rng.randrange(N)
    x = rows[i][j]
    v = c.rng.choice(
        [x + 1, x - 1, x * 2, -x, 0, x + M["denominator"], x * 10**6, 2**53, 2**200]
        if isinstance(x, int) and isinstance(M.get("denominator"), int)
        else [0, 1]
    )
    rows[i][j] = v
    if c.rng.random() < 0.6:
        rows[j][i] = v


def op_matrix_odd(doc: Any, c: Ctx) -> None:
    M = _matrix(doc, c)
    rows = M["rows"]
    i, j = c.rng.randrange(len(rows)), c.rng.randrange(len(rows[0]))
    rows[i][j] = c.rng.choice([0.5, 1.0, "1", None, True, raw_number(c.rng), [1], -(2**70)])


def op_matrix_scale(doc: Any, c: Ctx) -> None:
    """Every numerator times k (k > 0: the same quadratic form), or the denominator edited."""
    M = _matrix(doc, c)
    if c.rng.random() < 0.5:
        k = c.rng.choice([2, 3, 10**20, -1, 0])
        M["rows"] = [[x * k for x in row] for row in M["rows"]]
    else:
        den = M["denominator"]
        M["denominator"] = c.rng.choice(
            [1, 0, -1, -den, den * 2, den // 2 or 1, 2**1000, 2**60 + 1, 1.0, "1", None, raw_number(c.rng)]
        )  # fmt: skip


def op_matrix_shape(doc: Any, c: Ctx) -> None:
    M = _matrix(doc, c)
    rows = M["rows"]
    how = c.rng.randrange(6)
    if how == 0:
        M["rows"] = [row[:-1] for row in rows[:-1]]  # one smaller
    elif how == 1:
        M["rows"] = [[*row, 0] for row in rows] + [[0] * (len(rows) + 1)]  # one larger
    elif how == 2:
        M["rows"] = [list(r) for r in zip(*rows)]  # transposed: the same form
    elif how == 3:
        M["rows"] = rows[:-1]  # not square
    elif how == 4:
        N = len(rows)
        M["rows"] = [[M["denominator"] if i == j else 0 for j in range(N)] for i in range(N)]
    else:
        M["rows"] = []


def op_matrix_tiny(doc: Any, c: Ctx) -> None:
    """P + 2^−k on one diagonal entry, k so large that the integer form of the inequalities
    has more than 2048·24/N bits: the verifier's rigorous floating-point path decides them."""
    M = _matrix(doc, c)
    rows, den = M["rows"], M["denominator"]
    N = len(rows)
    k = min(14_000, 49_152 // max(N, 1) + c.rng.choice([200, 2000]))
    f = 2**k
    new = [[x * f for x in row] for row in rows]
    i = c.rng.randrange(N)
    new[i][i] += c.rng.choice([1, -1, 3**50])
    M["rows"], M["denominator"] = new, den * f


def op_matrix_swap(doc: Any, c: Ctx) -> None:
    """Matrices reordered within a record, or taken from another record of any seed."""
    r = _rec(doc, c)
    mats = r["matrices"]
    if isinstance(mats, list) and len(mats) > 1 and c.rng.random() < 0.5:
        mats.reverse()
        return
    others = [x for s in c.seeds for x in s.doc["records"] if x.get("matrices")]
    if others:
        r["matrices"] = copy.deepcopy(c.rng.choice(others)["matrices"])


# fleet data --------------------------------------------------------------------------------


def op_fleet_gain(doc: Any, c: Ctx) -> None:
    g = doc["fleet"]["gains"]
    k = c.rng.choice(["alpha", "beta", "T"])
    g[k] = c.rng.choice([scale_text(g[k], c.rng), scale_text(g[k], c.rng), *NUMBER_TEXTS])
    _rehash(doc, c)


def op_fleet_topology(doc: Any, c: Ctx) -> None:
    f = doc["fleet"]
    t = c.rng.choice(f["topologies"])
    n = f["followers"]
    how = c.rng.randrange(6)
    if how == 0:
        i = c.rng.randrange(n)
        t["leader_links"][i] = 1 - t["leader_links"][i]
    elif how == 1:
        i, j = c.rng.randrange(n), c.rng.randrange(n)
        t["adjacency"][i][j] = 1 - t["adjacency"][i][j]
    elif how == 2:
        f["topologies"].reverse()
    elif how == 3 and len(f["topologies"]) > 1:
        f["topologies"].remove(t)
    elif how == 4:
        f["topologies"].append(copy.deepcopy(t) | {"name": t["name"] + "-copy"})
    else:  # renamed, and (or not) every mode that names it
        old, new = t["name"], c.rng.choice(["renamed", "star", "ring", "x" * 300, "a\x1b[31mb"])
        t["name"] = new
        if c.rng.random() < 0.7:
            for r in doc["records"]:
                for m in r["modes"]:
                    if m["topology"] == old:
                        m["topology"] = new
    _rehash(doc, c)


def op_fleet_swap_names(doc: Any, c: Ctx) -> None:
    """Two topologies trade names: every record's P now meets the other topology's modes."""
    tops = doc["fleet"]["topologies"]
    if len(tops) < 2:
        raise LookupError("one topology")
    i, j = c.rng.sample(range(len(tops)), 2)
    tops[i]["name"], tops[j]["name"] = tops[j]["name"], tops[i]["name"]
    _rehash(doc, c)


def op_fleet_delay(doc: Any, c: Ctx) -> None:
    f = doc["fleet"]
    d = f["delay"]
    choices: list[Any] = [None, {"min": 0, "max": 1, "varying": True}]
    if isinstance(d, dict):
        choices += [
            d | {"varying": not d["varying"]},
            d | {"min": d["min"] + 1},
            d | {"max": d["max"] + 1},
            d | {"max": d["max"] - 1},
            d | {"min": 0},
            d | {"max": 1000},
            d | {"varying": "yes"},
        ]
    f["delay"] = c.rng.choice(choices)
    _rehash(doc, c)


def op_fleet_dwell(doc: Any, c: Ctx) -> None:
    f = doc["fleet"]
    d = f["dwell"]
    f["dwell"] = c.rng.choice(
        [None, 1, 2, 3, 7, 8, 40, 0, -1, 10**6, 2.0]
        + ([d - 1, d + 1, d * 2] if isinstance(d, int) else [])
    )
    _rehash(doc, c)


def op_fleet_followers(doc: Any, c: Ctx) -> None:
    f = doc["fleet"]
    f["followers"] = c.rng.choice([f["followers"] + 1, f["followers"] - 1, 0, 1001, 2.0, "2"])
    _rehash(doc, c)


def op_extend(doc: Any, c: Ctx) -> None:
    """The fleet claims one more mode (a delay below the range, or a new topology: a copy of one
    with a link flipped), the hash updated, and the new mode appended to every record listing the
    old ones: an edit that adds a mode without a proof of it."""
    f = doc["fleet"]
    d = f["delay"]
    if isinstance(d, dict) and d["min"] > 0 and c.rng.random() < 0.6:
        d["min"] -= 1
        new = [{"topology": t["name"], "delay": d["min"]} for t in f["topologies"]]
    else:
        t = copy.deepcopy(c.rng.choice(f["topologies"]))
        n = f["followers"]
        i = c.rng.randrange(n)
        if c.rng.random() < 0.5:
            t["leader_links"][i] = 1 - t["leader_links"][i]
        else:
            j = c.rng.choice([k for k in range(n) if k != i] or [i])
            t["adjacency"][i][j] = 1 - t["adjacency"][i][j] if i != j else 0
        t["name"] = "extra"
        f["topologies"].append(t)
        delays = [None] if d is None else range(d["min"], d["max"] + 1)
        new = [{"topology": "extra", "delay": x} for x in delays]
    for r in _records(doc):
        if r.get("kind") in ("quadratic", "dwell", "exact-schur") and len(r["modes"]) > 1:
            r["modes"] = r["modes"] + new
        if r.get("kind") == "dwell" and any(m["topology"] == "extra" for m in new):
            r["matrices"] = r["matrices"] + [copy.deepcopy(r["matrices"][-1])]
    doc["fleet_hash"] = hash_of(f)


def op_fleet_swap(doc: Any, c: Ctx) -> None:
    """Another pool fleet's data (and its hash, or this one's)."""
    other = _other(c)
    doc["fleet"] = copy.deepcopy(other.doc["fleet"])
    if c.rng.random() < 0.5:
        doc["fleet_hash"] = other.doc["fleet_hash"]


def op_hash(doc: Any, c: Ctx) -> None:
    h = doc["fleet_hash"]
    doc["fleet_hash"] = c.rng.choice(
        [h.upper(), h[:-1] + "0", "sha256:", "md5:" + h[7:], None, 1, _other(c).doc["fleet_hash"]]
    )


# the document ---------------------------------------------------------------------------------


def op_top(doc: Any, c: Ctx) -> None:
    k = c.rng.randrange(8)
    if k == 0:
        doc["version"] = c.rng.choice([1.0, True, "1", 2, 0, None, raw_number(c.rng)])
    elif k == 1:
        doc["format"] = c.rng.choice(["auvform-certificate ", "AUVFORM-CERTIFICATE", None, 1])
    elif k == 2:
        del doc[c.rng.choice(list(doc))]
    elif k == 3:
        doc["extra"] = garbage(c.rng)
    elif k == 4:
        doc["created_by"] = c.rng.choice([None, 1, "x" * 10**5, "\x1b]8;;evil\x07"])
    elif k == 5:
        doc["rate"] = c.rng.choice(["0.1", "2", None, 5])
    elif k == 6:
        doc["fleet"]["name"] = c.rng.choice([None, 1, "\u202e\x07name", "n" * 10**5])
    else:
        _rec(doc, c)["extra"] = garbage(c.rng)


def _paths(v: Any, path: tuple[Any, ...] = (), out: list[tuple[Any, ...]] | None = None):
    out = [] if out is None else out
    if len(out) > 5000:
        return out
    out.append(path)
    if isinstance(v, dict):
        for k, x in v.items():
            _paths(x, (*path, k), out)
    elif isinstance(v, list):
        for i, x in enumerate(v[:64]):
            _paths(x, (*path, i), out)
    return out


def _set(doc: Any, path: tuple[Any, ...], value: Any) -> Any:
    if not path:
        return value
    node = doc
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return doc


def op_wrong_type(doc: Any, c: Ctx) -> Any:
    return _set(doc, c.rng.choice(_paths(doc)), garbage(c.rng))


def op_deep(doc: Any, c: Ctx) -> Any:
    k = c.rng.choice([100, 1000, 20000, 200000])
    v = Raw("[" * k + "]" * k) if c.rng.random() < 0.5 else Raw('{"a":' * k + "1" + "}" * k)
    return _set(doc, c.rng.choice(_paths(doc)), v)


def op_huge_array(doc: Any, c: Ctx) -> None:
    """Large, but inside the 64 MiB file cap."""
    r = _rec(doc, c)
    k = c.rng.randrange(5)
    if k == 0:
        r["matrices"] = [{"denominator": 1, "rows": Raw(_zeros(c.rng.choice([1200, 1201])))}]
    elif k == 1:
        r["gammas"] = ["0.5"] * c.rng.choice([10**4, 10**5])
    elif k == 2:
        r["matrices"] = [r["matrices"][0]] * 2000 if r.get("matrices") else [[]] * 10**5
    elif k == 3:
        r["modes"] = [{"topology": "t" * 1000, "delay": None}] * 10**4
    else:
        doc["fleet"]["topologies"] = [{"name": f"t{i}"} for i in range(10**5)]


def _zeros(N: int) -> str:
    row = "[" + ",".join(["0"] * N) + "]"
    return "[" + ",".join([row] * N) + "]"


Op = Callable[[Any, Ctx], Any]
OPS: dict[str, tuple[float, Op]] = {
    "rec-drop": (3, op_rec_drop),
    "rec-dup": (2, op_rec_dup),
    "rec-shuffle": (1, op_rec_shuffle),
    "rec-foreign": (4, op_rec_foreign),
    "rec-swap-all": (4, op_rec_swap_all),
    "rec-clear": (0.3, op_rec_clear),
    "rec-many": (0.5, op_rec_many),
    "kind": (4, op_kind),
    "exact-schur": (3, op_exact_schur),
    "mode-drop": (3, op_mode_drop),
    "mode-dup": (2, op_mode_dup),
    "mode-shuffle": (2, op_mode_shuffle),
    "mode-topology": (3, op_mode_topology),
    "mode-delay": (3, op_mode_delay),
    "mode-add": (2, op_mode_add),
    "mode-foreign": (3, op_mode_foreign),
    "mode-many": (0.3, op_mode_many),
    "mode-period": (2, op_mode_period),
    "gamma": (6, op_gamma),
    "growth": (6, op_growth),
    "number-raw": (1, op_number_raw),
    "huge-digits": (0.7, op_huge_digits),
    "d-max": (3, op_d_max),
    "dwell": (3, op_dwell),
    "dwell-long": (2, op_dwell_long),
    "scale": (2, op_scale),
    "matrix-entry": (4, op_matrix_entry),
    "matrix-odd": (0.5, op_matrix_odd),
    "matrix-scale": (2, op_matrix_scale),
    "matrix-shape": (2, op_matrix_shape),
    "matrix-swap": (3, op_matrix_swap),
    "matrix-tiny": (2, op_matrix_tiny),
    "fleet-gain": (4, op_fleet_gain),
    "fleet-topology": (3, op_fleet_topology),
    "fleet-swap-names": (2, op_fleet_swap_names),
    "fleet-delay": (3, op_fleet_delay),
    "fleet-dwell": (3, op_fleet_dwell),
    "fleet-followers": (0.5, op_fleet_followers),
    "fleet-swap": (3, op_fleet_swap),
    "extend": (4, op_extend),
    "hash": (0.7, op_hash),
    "top": (1, op_top),
    "wrong-type": (1.5, op_wrong_type),
    "deep": (0.3, op_deep),
    "huge-array": (0.3, op_huge_array),
}
_NAMES = list(OPS)
_WEIGHTS = [OPS[k][0] for k in _NAMES]


def _text_op(data: bytes, rng: random.Random) -> tuple[bytes, str]:
    k = rng.randrange(7)
    if k == 0:
        return data[: rng.randrange(len(data) + 1)], "text-truncate"
    if k == 1:
        return b"\xef\xbb\xbf" + data, "text-bom"
    if k == 2:
        i = rng.randrange(len(data) + 1)
        return data[:i] + rng.choice([b"\xff", b"\xc3", b"\x00", b"\xed\xa0\x80"]) + data[
            i:
        ], "text-bytes"
    if k == 3:  # a duplicate key: the last one wins in Python's json
        return data.replace(b'"kind": ', b'"kind": "witness", "kind": ', 1), "text-dup-key"
    if k == 4:
        return rng.choice([b"", b"null", b"[]", b"{}", b"1", b'"x"', b"version: 1\n"]), "text-tiny"
    if k == 5:
        return data.replace(b"\n", b"\r\n"), "text-crlf"
    return data + rng.choice([b" x", b"}", b"\n\n", b"\x00"]), "text-trailing"


# --------------------------------------------------------------------------- cases


@dataclass(frozen=True)
class Case:
    """One crafted certificate file and what to verify it against.

    ``target``: None (the certificate's own fleet data) or a pool fleet's name (its YAML file,
    as ``auvform verify CERT FLEET`` reads it); ``check_hash`` False is ``--ignore-hash``.
    """

    seed: int
    index: int
    base: str  # the seed's name
    ops: tuple[str, ...]
    data: bytes
    target: str | None
    check_hash: bool


RICH = ("/auvform", "/certs", "/dwell-record")
"""Seeds auvform wrote (as opposed to the synthesized ones)."""
_FAILS = (LookupError, TypeError, AttributeError, ValueError, ZeroDivisionError, StopIteration)


SEMANTIC = (
    "rec-drop", "rec-dup", "rec-foreign", "kind", "exact-schur", "mode-drop", "mode-shuffle",
    "mode-topology", "mode-delay", "mode-add", "mode-foreign", "mode-period", "gamma", "growth",
    "d-max", "dwell", "dwell-long", "scale", "matrix-entry", "matrix-scale", "matrix-swap",
    "fleet-gain", "fleet-topology", "fleet-swap-names", "fleet-delay", "fleet-dwell", "extend",
)  # fmt: skip
"""Edits that keep a file readable and plausible: half the cases are one of these on a seed
auvform wrote, verified against the fleet the edited file is about."""


FOR_KIND = {
    "growth": {"witness"}, "mode-period": {"witness"}, "mode-delay": {"witness", "per-mode"},
    "mode-topology": {"witness", "unreachable"}, "mode-foreign": {"witness", "exact-schur"},
    "dwell": {"dwell"}, "dwell-long": {"dwell"}, "fleet-dwell": {"dwell"},
    "matrix-swap": {"dwell", "per-mode"}, "extend": {"quadratic", "exact-schur", "dwell"},
    "gamma": {"quadratic", "per-mode", "dwell"}, "matrix-entry": {"quadratic", "per-mode"},
    "scale": {"quadratic"}, "mode-drop": {"quadratic", "exact-schur"},
    "fleet-gain": {"quadratic", "exact-schur"}, "fleet-topology": {"unreachable"},
    "kind": {"unreachable", "exact-schur"}, "mode-shuffle": {"per-mode"},
}  # fmt: skip
"""Edits made four times as likely on a seed holding one of these record kinds."""


def _kinds(doc: Any) -> frozenset[str]:
    return frozenset(str(r.get("kind")) for r in doc["records"] if isinstance(r, dict))


def make_case(seeds: list[Seed], seed: int, index: int) -> Case:
    """The ``index``-th case of ``seed``: deterministic (`random.Random` of a string).

    Half the cases are *semantic*: one edit from `SEMANTIC` on a seed auvform wrote (or, one in
    four, any seed), fleet edits with the hash updated, verified against the fleet the file now
    describes (its own data after a fleet edit, else the seed's fleet file, or another pool
    fleet with ``--ignore-hash``). The others draw up to three edits from all of `OPS`, a text
    mutation now and then, and any target.
    """
    rng = random.Random(f"certfuzz:{seed}:{index}")
    semantic = rng.random() < 0.5
    if semantic:  # a kind of proof first (each as likely), then a seed of that kind
        groups: dict[frozenset[str], list[Seed]] = {}
        for s in seeds:
            if s.name.endswith(RICH) or rng.random() < 0.25:
                groups.setdefault(_kinds(s.doc), []).append(s)
        base = rng.choice(groups[rng.choice(sorted(groups, key=sorted))])
    else:
        base = rng.choice(seeds)
    doc = copy.deepcopy(base.doc)
    c = Ctx(rng, seeds, base, hash_update=semantic or rng.random() < 0.6)
    names, weights = _NAMES, _WEIGHTS
    if semantic:
        kinds = _kinds(doc)
        names = SEMANTIC
        weights = [OPS[k][0] * (4 if kinds & FOR_KIND.get(k, set()) else 1) for k in SEMANTIC]
    ops: list[str] = []
    for _ in range(1 if semantic else rng.choice([0, 1, 1, 1, 1, 2, 2, 3])):
        for _attempt in range(6):  # an op that does not apply to this document: another one
            name = rng.choices(names, weights)[0]
            try:
                new = OPS[name][1](doc, c)
            except _FAILS:
                continue
            if new is not None:
                doc = new
            ops.append(name)
            break
    data = serialize(doc).encode("utf-8", "surrogatepass")
    if not semantic and rng.random() < 0.06:
        data, name = _text_op(data, rng)
        ops.append(name)
    u = rng.random()
    if semantic:
        fleet_edit = any(o.startswith("fleet-") or o in ("extend", "dwell-long") for o in ops)
        if fleet_edit or u < 0.3:
            target, check = None, True
        elif u < 0.8:
            target, check = base.fleet, True
        else:
            target, check = rng.choice(POOL).name, False
    elif u < 0.45:
        target, check = None, True
    elif u < 0.8:
        target, check = base.fleet, rng.random() < 0.85
    else:
        target, check = rng.choice(POOL).name, rng.random() < 0.6
    if target is not None and target not in {s.fleet for s in seeds}:
        target = base.fleet  # the quick pool: only fleets with seeds
    return Case(seed, index, base.name, tuple(ops), data, target, check)
