"""Grammar-based fuzzing of every command: generated fleet files, mutated and hostile.

Hypothesis builds fleet documents from the file format's grammar (valid-ish sections with
values drawn from valid, boundary and hostile pools), renders them as YAML in block or flow
style, then mutates the text (explicit tags, control characters and fake workflow commands in
keys and names, tabs, truncation, bytes that are not UTF-8, aliases, huge numbers). Each file
goes through ``certify`` (in a random output format), ``topology``, ``simulate`` (a tiny
duration), ``sweep`` (a 2×2×2 grid) via typer's CliRunner. A run fails on:

* an exception other than SystemExit, a traceback, or "internal error" anywhere in the output
  (the CLI turns crashes into an "inconclusive (internal error)" verdict, which must not hide
  one here);
* an exit code outside {0, 1, 2}, or 2 without exactly one ``auvform: error:`` line;
* malformed JSON or JUnit XML, a GitHub line that is not an ``::error`` command;
* a control character (other than a newline) in stdout or stderr.

The CI profile runs a few dozen files. Set ``AUVFORM_FUZZ_EXAMPLES=10000`` for a long run.
"""

from __future__ import annotations

import json
import os
import random
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.cli import app
from auvform.config import _SIMULATION_KEYS, MAX_DELAY
from auvform.limits import MAX_ERRORS

runner = CliRunner()
EXAMPLES = int(os.environ.get("AUVFORM_FUZZ_EXAMPLES", "0"))
BIG = EXAMPLES > 0
FUZZ = settings(
    max_examples=EXAMPLES or 10,
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
)
CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")


@dataclass(frozen=True)
class Raw:
    """Text put into the YAML as it is (tags, YAML 1.1 words, odd numbers)."""

    text: str


def render(v: Any) -> str:
    """A value in YAML flow style; strings double-quoted with JSON escapes (valid YAML)."""
    if isinstance(v, Raw):
        return v.text
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if v != v:
            return ".nan"
        if v in (float("inf"), float("-inf")):
            return "-.inf" if v < 0 else ".inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(render(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{render_key(k)}: {render(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))  # pragma: no cover


def render_key(k: Any) -> str:
    return k if isinstance(k, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k) else render(k)


def render_doc(doc: dict[str, Any], block: bool) -> str:
    lines = []
    for k, v in doc.items():
        if block and isinstance(v, dict) and v:
            lines.append(f"{render_key(k)}:")
            lines += [f"  {render_key(kk)}: {render(vv)}" for kk, vv in v.items()]
        elif block and isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            lines.append(f"{render_key(k)}:")
            for item in v:
                first = True
                for kk, vv in item.items():
                    lines.append(("  - " if first else "    ") + f"{render_key(kk)}: {render(vv)}")
                    first = False
                if first:
                    lines.append("  - {}")
        else:
            lines.append(f"{render_key(k)}: {render(v)}")
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- value pools

hostile_text = st.one_of(
    st.sampled_from(
        [
            "k\x01\x1b]0;pwned\x07\n::error::injected",
            "\n::warning file=x::y",
            "a\rb",
            "\u202eevil",
            "tab\there",
            "",
            " padded ",
            "%0A::error::x",
            "x" * 300,
        ]
    ),
    st.text(max_size=12),
)
tags = st.sampled_from(
    [
        "!!python/object/apply:os.system",
        "!!set",
        "!!omap",
        "!!binary",
        "!!str",
        "!!null",
        "!!bool",
        "!!int",
        "!!float",
        "!custom",
        "!",
        "!!map",
        "!!seq",
    ]
)
odd_numbers = st.sampled_from(
    [
        Raw("1e400"),
        Raw("-1e400"),
        Raw("9" * 40),
        Raw("0x10"),
        Raw("0o17"),
        Raw("1_000"),
        Raw("yes"),
        Raw("off"),
        Raw("~"),
        Raw(".NaN"),
        Raw("1e-400"),
        Raw("+.inf"),
        10**29,
        -(10**18),
        1e300,
        -0.0,
        5e-324,
    ]
)
small_float = st.floats(min_value=-5, max_value=5, allow_nan=False)
any_value = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 60),
    small_float,
    st.floats(allow_nan=True, allow_infinity=True),
    odd_numbers,
    hostile_text,
    st.lists(st.integers(-2, 6), max_size=4),
    st.just({}),
)


class Dice:
    """Uniform coin flips from Hypothesis' seeded Random, scaled by the document's hostility."""

    def __init__(self, rnd: random.Random, hostility: float) -> None:
        self.rnd = rnd
        self.hostility = hostility

    def __call__(self, p: float) -> bool:
        return self.rnd.random() < p

    def bad(self, p: float) -> bool:
        return self.rnd.random() < p * self.hostility


def pick(draw, dice: Dice, good, bad=any_value, p_bad: float = 0.15):
    return draw(bad) if dice.bad(p_bad) else draw(good)


@st.composite
def topology(draw, dice: Dice, n: int, index: int) -> dict[str, Any]:
    t: dict[str, Any] = {}
    if draw(st.booleans()):
        t["name"] = pick(
            draw, dice, st.sampled_from([f"t{index}", "ring", "star", "Süd"]), hostile_text
        )
    ids = st.integers(1, n)
    if dice(0.8):
        t["leader"] = pick(draw, dice, st.lists(ids, min_size=1, max_size=n, unique=True))
    else:
        t["leader_links"] = pick(
            draw, dice, st.lists(st.sampled_from([0, 1]), min_size=n, max_size=n)
        )
    form = draw(st.sampled_from(["edges", "edges", "adjacency", "laplacian"]))
    if form == "edges":
        pairs = st.lists(
            st.tuples(ids, ids).filter(lambda p: p[0] != p[1]).map(list),
            max_size=6,
            unique_by=tuple,
        )
        t["edges"] = pick(draw, dice, pairs)
    else:
        rows = [[0] * n for _ in range(n)]
        for i in range(n):
            for j in range(n):
                if i != j and draw(st.booleans()):
                    rows[i][j] = 1
        if form == "laplacian":
            rows = [
                [(sum(r) if i == j else -x) for j, x in enumerate(r)] for i, r in enumerate(rows)
            ]
        t[form] = pick(draw, dice, st.just(rows))
    if dice.bad(0.05):
        t[draw(st.sampled_from(["edgez", "leaders", "name2"]))] = 1
    return t


@st.composite
def simulation(draw, dice: Dice, n: int, names: list[str]) -> dict[str, Any]:
    point = st.lists(small_float.map(lambda x: round(x * 10, 2)), min_size=2, max_size=3)
    entry = st.one_of(
        st.integers(0, 4),
        st.sampled_from(names),
        st.fixed_dictionaries({"delay": st.integers(0, 4), "topology": st.sampled_from(names)}),
    )
    good = {
        "path": st.sampled_from(["paper-2d", "paper-3d", "line"]),
        "offsets": st.lists(point, min_size=n, max_size=n),
        "initial": st.lists(point, min_size=n, max_size=n),
        "waypoints": st.lists(point, min_size=2, max_size=4),
        "seed": st.integers(0, 2**63 - 1),
        "duration": st.floats(0.1, 5),
        "speed": st.floats(0.1, 3),
        "runs": st.integers(1, 3),
        "tolerance": st.floats(0.01, 5),
        "rotate_offsets": st.booleans(),
        "delay_schedule": st.one_of(
            st.sampled_from(["random", "max", "constant", "constant:2"]),
            st.lists(st.integers(0, 4), min_size=1, max_size=4),
        ),
        "topology_schedule": st.one_of(
            st.just("random"),
            st.lists(
                st.tuples(st.sampled_from(names), st.integers(1, 5)).map(list),
                min_size=1,
                max_size=3,
            ),
        ),
        "witness": st.lists(entry, min_size=1, max_size=4),
        "current": st.lists(st.floats(-1, 1), min_size=2, max_size=3),
        "current_walk": st.floats(0, 1),
        "packet_loss": st.floats(0, 0.9),
    }
    bad = {
        "path": st.sampled_from(["waypoints", "spiral", ""]),
        "offsets": st.lists(point, max_size=n + 1),
        "initial": st.just([[1e300, 0]] * n),
        "waypoints": st.lists(point, max_size=1),
        "seed": st.sampled_from([-1, 2**64, 1.5]),
        "duration": st.sampled_from([1e9, 1e12, 1e300, 0.0, -1.0, 5e5]),
        "speed": st.sampled_from([0.0, 1e9, 1e-300]),
        "runs": st.sampled_from([0, 10_001, 100_000, 10_000]),
        "tolerance": st.sampled_from([0.0, -1.0]),
        "rotate_offsets": st.sampled_from([1, "yes"]),
        "delay_schedule": st.one_of(
            st.sampled_from(
                ["witness", "constant:-3", "constant:abc", f"constant:{MAX_DELAY + 1}", "bogus"]
            ),
            st.lists(st.integers(-1, MAX_DELAY + 2), max_size=4),
            st.sampled_from([[10**29], [10**9], []]),
        ),
        "topology_schedule": st.one_of(
            st.sampled_from(["witness", "bogus", []]),
            st.lists(
                st.tuples(st.sampled_from([*names, "nope"]), st.sampled_from([0, 10**12])).map(
                    list
                ),
                max_size=3,
            ),
        ),
        "witness": st.one_of(
            st.none(),
            st.lists(st.one_of(st.integers(-1, 60), st.sampled_from(["nope", ""])), max_size=4),
        ),
        "current": st.one_of(st.lists(st.floats(-10, 10), max_size=5), st.sampled_from([1, "x"])),
        "current_walk": st.sampled_from([-0.1, 1.5, "x"]),
        "packet_loss": st.sampled_from([1.0, -0.1, 2, "x"]),
    }
    keys = draw(st.lists(st.sampled_from(_SIMULATION_KEYS), unique=True, max_size=5))
    sim = {k: pick(draw, dice, good[k], st.one_of(bad[k], any_value), 0.2) for k in keys}
    if sim.get("path") == "waypoints" and "waypoints" not in sim and not dice.bad(0.5):
        sim["waypoints"] = draw(good["waypoints"])
    if dice.bad(0.05):
        sim["duraton"] = 1
    return sim


@st.composite
def fleet_doc(draw) -> dict[str, Any]:
    hostility = draw(st.sampled_from([0.0, 0.0, 0.5, 1.0, 3.0]))
    dice = Dice(draw(st.randoms(use_true_random=False)), hostility)
    n = draw(st.integers(1, 5))
    m = draw(st.integers(1, 3))
    doc: dict[str, Any] = {}
    doc["version"] = pick(draw, dice, st.just(1), st.sampled_from([2, "1", None, 1.0]), 0.05)
    if draw(st.booleans()):
        doc["name"] = pick(draw, dice, st.sampled_from(["fleet", "Flotte Süd"]), hostile_text, 0.3)
    doc["followers"] = pick(
        draw, dice, st.just(n), st.sampled_from([0, 129, -1, "four", 2.5, None, 10**29, True]), 0.08
    )
    tops = [draw(topology(dice, n, i)) for i in range(m)]
    doc["topologies"] = pick(draw, dice, st.just(tops), st.sampled_from([[], "ring", None]), 0.04)
    names = [t.get("name", f"topology-{i + 1}") for i, t in enumerate(tops)]
    names = [x for x in names if isinstance(x, str)] or ["topology-1"]
    if dice(0.9):
        gain = st.floats(0.05, 2.0).map(lambda x: round(x, 4))
        doc["gains"] = {
            k: pick(draw, dice, g, p_bad=0.08)
            for k, g in (
                ("alpha", gain),
                ("beta", gain),
                ("T", st.floats(0.05, 0.7).map(lambda x: round(x, 3))),
            )
            if dice(0.95)
        }
    if dice(0.35):
        lo = draw(st.integers(0, 3))
        doc["delay"] = {
            "min": pick(draw, dice, st.just(lo), p_bad=0.05),
            "max": pick(
                draw, dice, st.integers(lo, 4), st.sampled_from([MAX_DELAY + 1, 40, -1, 2.5]), 0.05
            ),
        }
        if draw(st.booleans()):
            doc["delay"]["varying"] = pick(draw, dice, st.booleans(), p_bad=0.05)
    if m > 1 and dice(0.4):
        doc["switching"] = {
            "dwell": pick(draw, dice, st.integers(1, 50), st.sampled_from([0, 10**6, None]), 0.1)
        }
    if dice(0.7):
        doc["simulation"] = draw(simulation(dice, n, names))
    if dice.bad(0.05):
        doc[draw(st.sampled_from(["folowers", "gainz", "Version"]))] = 1
    if dice.bad(0.08):
        doc[draw(hostile_text)] = 1
    items = list(doc.items())
    draw(st.randoms(use_true_random=False)).shuffle(items)
    return dict(items)


def mutate(text: str, rnd: random.Random, tag: str, hostile: str) -> bytes:
    lines = text.splitlines()
    op = rnd.randrange(12)
    at = rnd.randrange(len(lines)) if lines else 0
    if op == 0 and lines:  # an explicit tag before a value
        ln = lines[at]
        k = ln.find(": ")
        if k >= 0:
            lines[at] = ln[: k + 2] + tag + " " + ln[k + 2 :]
    elif op == 1 and lines:  # a tab in the indentation
        lines[at] = "\t" + lines[at]
    elif op == 2:  # truncated
        return text[: rnd.randrange(len(text) + 1)].encode()
    elif op == 3 and lines:  # a hostile key
        lines.insert(at, f"{json.dumps(hostile)}: 1")
    elif op == 4:  # bytes that are not UTF-8
        raw = text.encode()
        k = rnd.randrange(len(raw) + 1)
        return raw[:k] + b"\xff\xe9" + raw[k:]
    elif op == 5 and lines:  # duplicated line
        lines.insert(at, lines[at])
    elif op == 6:  # a small alias expansion
        lines.append("x0: &a [1, 2, 3]")
        lines.append("x1: [*a, *a, *a, *undefined]" if rnd.random() < 0.3 else "x1: [*a, *a, *a]")
    elif op == 7 and lines:  # re-indented
        lines[at] = " " * rnd.randrange(1, 4) + lines[at]
    elif op == 8 and lines:  # a random character
        ln = lines[at]
        k = rnd.randrange(len(ln) + 1)
        lines[at] = ln[:k] + rnd.choice(":-[]{}#&*!|>'\"%@`,?\\\x00\x7f\u2028") + ln[k:]
    elif op == 9:  # a document marker, or a second document
        lines.insert(at, rnd.choice(["---", "...", "%YAML 1.1", "--- !!set"]))
    elif op == 10:  # the tagged top level
        lines.insert(0, tag)
    # op 11: unchanged
    return ("\n".join(lines) + "\n").encode()


@st.composite
def fleet_file(draw) -> bytes:
    doc = draw(fleet_doc())
    text = render_doc(doc, block=draw(st.booleans()))
    if draw(st.sampled_from([False, False, True])):
        rnd = draw(st.randoms(use_true_random=False))
        for _ in range(draw(st.integers(1, 2))):
            text_b = mutate(text, rnd, draw(tags), draw(hostile_text))
            try:
                text = text_b.decode("utf-8")
            except UnicodeDecodeError:
                return text_b
    return text.encode("utf-8", "surrogatepass")


# ----------------------------------------------------------------------------- the oracle


def check(r, what: str, fmt: str = "text") -> None:
    out = r.stdout + r.stderr
    assert r.exception is None or isinstance(r.exception, SystemExit), (
        what,
        repr(r.exception),
        out[-2000:],
    )
    assert r.exit_code in (0, 1, 2), (what, r.exit_code, out[-2000:])
    assert "Traceback" not in out, (what, out[-2000:])
    assert "internal error" not in out.lower(), (what, out[-2000:])
    assert not CONTROL.search(out), (what, CONTROL.search(out), out[-2000:])
    for ln in out.splitlines():
        assert not ln.lstrip().startswith("::") or (
            fmt == "github" and ln.startswith("::error ")
        ), (what, ln)
    if r.exit_code == 2:
        errors = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error:")]
        # every problem of an invalid file at once (docs/commands.md, "Errors"), none twice
        assert 1 <= len(errors) <= MAX_ERRORS, (what, r.stderr[-2000:])
        assert len(set(errors)) == len(errors), (what, r.stderr[-2000:])
    if fmt == "json":
        json.loads(r.stdout)
    elif fmt == "junit":
        assert r.stdout.startswith('<?xml version="1.0" encoding="utf-8"?>\n'), (
            what,
            r.stdout[:200],
        )
        ET.fromstring(r.stdout.split("\n", 1)[1])
    elif fmt == "github":
        for ln in r.stdout.splitlines():
            assert ln == "" or ln.startswith("::error file="), (what, ln)


@st.composite
def cli_options(draw) -> dict[str, list[str]]:
    """Extra options for simulate and sweep: mostly none, sometimes odd or out of range."""
    sim: list[str] = []
    if draw(st.booleans()):
        flag, values = draw(
            st.sampled_from(
                [
                    ("--delay-schedule", ["constant:-1", "3,4", "max", "x", "1,-2", "constant:51"]),
                    ("--topology-schedule", ["nope:3", "random", "a:0", "t0:2,t1:2"]),
                    ("--runs", ["2", "100000", "10000"]),
                    ("--T", ["1e-9", "0.2", "1e5"]),
                    ("--alpha", ["nan", "-1", "0.3"]),
                    ("--path", ["line", "spiral", "waypoints"]),
                    ("--tolerance", ["0.5"]),
                ]
            )
        )
        sim += [flag, draw(st.sampled_from(values))]
    sweep: list[str] = []
    if draw(st.booleans()):
        flag, values = draw(
            st.sampled_from(
                [
                    ("--T", ["1e-4:2e-4:2", "0:1:2", "1e5:2e5:2", "0.3"]),
                    ("--delay", ["none", "1:2", "1:60", "0:8", "x"]),
                    ("--alpha", ["nan:1:2", "0.1:0.2:3", "1e7"]),
                ]
            )
        )
        sweep += [flag, draw(st.sampled_from(values))]
    return {"simulate": sim, "sweep": sweep}


def run_all(
    path: Path, fmt: str, sweep_certify: bool, opts: dict[str, list[str]] | None = None
) -> None:
    p = str(path)
    extra = opts or {"simulate": [], "sweep": []}
    r = runner.invoke(
        app,
        ["certify", p, "--no-simulate", "--product-work", "1e8", "--search-depth", "3", "-f", fmt],
    )
    check(r, f"certify -f {fmt}", fmt)
    r = runner.invoke(app, ["topology", p, "-f", "json"])
    check(r, "topology -f json", "json")
    r = runner.invoke(app, ["topology", p])
    check(r, "topology")
    r = runner.invoke(app, ["simulate", p, "--duration", "0.6", "-f", "json"])
    check(r, "simulate -f json", "json")
    sim = ["simulate", p, "--duration", "0.6", "--runs", "2", *extra["simulate"]]
    check(runner.invoke(app, sim), " ".join(sim[2:]))
    grid = ["--alpha", "0.1:0.3:2", "--beta", "0.5:0.9:2", "--T", "0.1:0.2:2", "--top", "1"]
    cert = ["--certify", "--budget", "1"] if sweep_certify else ["--no-certify"]
    args = ["sweep", p, *grid, *cert, *extra["sweep"], "-f", "json"]
    check(runner.invoke(app, args), " ".join(args[2:]), "json")


@pytest.mark.slow
@FUZZ
@given(
    fleet_file(), st.sampled_from(["text", "json", "github", "junit"]), st.booleans(), cli_options()
)
def test_generated_files_through_every_command(tmp_path_factory, data, fmt, sweep_certify, opts):
    path = tmp_path_factory.mktemp("fuzz") / "fleet.yaml"
    path.write_bytes(data)
    run_all(path, fmt, sweep_certify and not BIG, opts)


@settings(
    max_examples=EXAMPLES // 10 or 3,
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
)
@given(
    st.binary(min_size=1, max_size=8).filter(
        lambda b: b"/" not in b and b"\x00" not in b and b not in (b".", b"..")
    ),
    st.booleans(),
)
def test_hostile_file_names(tmp_path_factory, stem, valid):
    d = tmp_path_factory.mktemp("names")
    path = d / os.fsdecode(stem + b".yaml")
    good = (Path(__file__).parent.parent / "configs" / "paper-example-2.yaml").read_bytes()
    try:
        path.write_bytes(good if valid else b"version: 1\nfollowers: 9\n")
    except OSError:
        return
    for fmt in ("text", "json", "github", "junit"):
        r = runner.invoke(app, ["certify", str(path), "--no-simulate", "-f", fmt])
        check(r, f"certify -f {fmt}", fmt)
        assert r.exit_code == (0 if valid else 2), r.output
    for fmt in ("text", "json"):
        check(runner.invoke(app, ["topology", str(path), "-f", fmt]), f"topology -f {fmt}", fmt)


def test_schema_command():
    r = runner.invoke(app, ["schema"])
    check(r, "schema", "json")
    assert r.exit_code == 0


@pytest.mark.slow
def test_the_generator_reaches_valid_and_invalid_files():
    """The grammar must produce files every command accepts, not only errors."""
    from auvform.config import ConfigError, loads

    ok = bad = 0

    @settings(
        max_examples=60, deadline=None, database=None, suppress_health_check=list(HealthCheck)
    )
    @given(fleet_file())
    def count(data):
        nonlocal ok, bad
        try:
            loads(data, "g.yaml")
            ok += 1
        except ConfigError:
            bad += 1

    count()
    assert ok >= 5 and bad >= 5, (ok, bad)


@pytest.mark.skipif(not BIG, reason="set AUVFORM_FUZZ_EXAMPLES for the long run")
def test_big_profile_is_on():
    assert EXAMPLES >= 1
