"""Hostile input: tags, YAML mistakes, the simulation section, the Python API, escaping.

Every bad input gets one line naming its source (file:line:column, or the option), and text
from a file never reaches a terminal, a GitHub annotation or an XML report unescaped.
"""

from __future__ import annotations

import json
import math
import os
import unicodedata
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.certification import internal_error_result, invalid_result
from auvform.cli import app
from auvform.config import (
    MAX_DELAY,
    ConfigError,
    Delay,
    OptionError,
    load,
    loads,
    simulation_spec,
    validate_delay_option,
    validate_gain_option,
    validate_simulation_option,
)
from auvform.report.escape import escape, is_clean
from auvform.report.github import render_github
from auvform.report.junit import render_junit

from .conftest import CONFIGS

runner = CliRunner()
EX1 = (CONFIGS / "paper-example-1.yaml").read_text()  # no delay, one topology
EX3 = (CONFIGS / "paper-example-3.yaml").read_text()  # delay 1..4, simulation section last
SWITCH = """\
version: 1
followers: 2
topologies:
  - name: a
    leader: [1]
    edges: [[2, 1]]
  - name: b
    leader: [2]
    edges: [[1, 2]]
gains: {alpha: 0.2, beta: 0.9, T: 0.2}
simulation:
  path: line
"""


def err(text: str | bytes, file: str = "f.yaml") -> ConfigError:
    with pytest.raises(ConfigError) as info:
        loads(text, file)
    return info.value


def line_of(text: str, fragment: str) -> int:
    return next(i for i, t in enumerate(text.splitlines(), 1) if fragment in t)


# ----------------------------------------------------------------------------- tags


@pytest.mark.parametrize(
    ("change", "key", "tag"),
    [
        (("gains: {", "gains: !!python/object/apply:os.system {"), "gains", "!!python/object"),
        (("gains: {", "gains: !!set {"), "gains", "!!set"),
        (("gains: {", "gains: !!omap {"), "gains", "!!omap"),
        (("offsets: [", "offsets: !!binary ["), "simulation.offsets", "!!binary"),
        (("followers: 4", "followers: !!null 4"), "followers", "!!null"),
        (("followers: 4", "followers: !!int 4"), "followers", "!!int"),
        (("alpha: 0.25", "alpha: !!bool 0.25"), "gains.alpha", "!!bool"),
        (("alpha: 0.25", "alpha: !!float 0.25"), "gains.alpha", "!!float"),
        (("topologies:", "topologies: !!str"), "topologies", "!!str"),
        (("name: ideal", "name: !custom ideal"), "topologies[0].name", "!custom"),
        (("name: ideal", "name: ! ideal"), "topologies[0].name", "'!'"),
        (("leader: [", "leader: !!seq ["), "topologies[0].leader", "!!seq"),
        (("leader: [", "leader: ! ["), "topologies[0].leader", "'!'"),
        (("seed: 1", "!!str seed: 1"), "simulation", "!!str"),
    ],
)
def test_every_explicit_tag_is_an_error_with_its_position(change, key, tag):
    text = EX1.replace(*change)
    assert text != EX1
    e = err(text)
    assert "tags are not allowed" in e.message and tag in e.message, str(e)
    assert e.key == key
    assert e.line == line_of(text, change[1])
    assert e.column is not None and e.column >= 1


def test_explicit_tag_column_points_at_the_tagged_value():
    e = err(EX1.replace("followers: 4", "followers: !!null 4"))
    assert (e.line, e.column) == (line_of(EX1, "followers: 4"), len("followers: ") + 1)


# ----------------------------------------------------------------------------- YAML mistakes


def test_tab_indentation_has_its_own_message_and_column():
    text = EX1.replace("\nfollowers: 4", "\n\tfollowers: 4")
    e = err(text)
    assert e.message == "tabs are not allowed for indentation; use spaces"
    assert (e.line, e.column) == (line_of(text, "followers"), 1)
    e = err("a:\n  b: 1\n  \tc: 2\n")
    assert e.message.startswith("tabs") and (e.line, e.column) == (3, 3)


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("version: 1\nfollowers: 4\n topologies: []\n", 3, "indentation"),
        ("gains:\n  alpha: 1\n beta: 2\n", 3, "indentation"),
        ("version: 1\nfollowers: [1, 2\n", 3, "unclosed '['"),
        ("version: 1\nname: 'abc\n", 3, "unclosed quote"),
        ("version: 1\nname: @x\n", 2, "reserved"),
        ("version: 1\nname: *nope\n", 2, "alias"),
        ("version: 1\nfollowers: 4\njunk\n", 3, "without ':'"),
    ],
)
def test_yaml_errors_are_translated(text, line, fragment):
    e = err(text)
    assert fragment in e.message, str(e)
    assert e.line == line and e.column is not None, str(e)
    assert str(e).startswith(f"f.yaml:{e.line}:{e.column}: ")


@pytest.mark.parametrize(
    ("change", "key", "hint"),
    [
        (("followers:", "folowers:"), "folowers", "followers"),
        (("topologies:", "topology:"), "topology", "topologies"),
        (("alpha:", "alhpa:"), "gains.alhpa", "alpha"),
        (("offsets:", "offset:"), "simulation.offset", "offsets"),
        (("laplacian:", "laplacain:"), "topologies[0].laplacain", "laplacian"),
    ],
)
def test_unknown_keys_suggest_the_closest(change, key, hint):
    e = err(EX1.replace(*change))
    assert e.key == key and f"did you mean '{hint}'?" in e.message, str(e)
    assert e.line == line_of(EX1, change[0]) and e.column is not None


def test_far_unknown_key_lists_the_allowed_ones():
    e = err(EX1 + "zzzzzz: 1\n")
    assert "did you mean" not in e.message and "allowed: version" in e.message


def test_empty_key_has_a_line():
    e = err(EX1 + "'': 1\n")
    assert e.line == len(EX1.splitlines()) + 1 and "empty key" in e.message


def test_nul_and_utf8_errors_have_line_and_column():
    e = err("version: 1\nname: a\x00b\n")
    assert (e.line, e.column) == (2, 8)
    e = err(b"version: 1\nname: caf\xe9\n")
    assert (e.line, e.column, e.message) == (2, 10, "not valid UTF-8 text")


# ----------------------------------------------------------------------------- simulation section


@pytest.mark.parametrize(
    ("base", "extra", "key", "fragment"),
    [
        (EX1, "  witness: \n", "simulation.witness", "non-empty list"),
        (EX1, "  witness: [nope]\n", "simulation.witness[0]", "unknown topology"),
        (EX3, '  delay_schedule: "constant:-3"\n', "simulation.delay_schedule", "0..50"),
        (
            EX3,
            '  delay_schedule: "constant:abc"\n',
            "simulation.delay_schedule",
            "unknown schedule",
        ),
        (
            EX3,
            f'  delay_schedule: "constant:{MAX_DELAY + 1}"\n',
            "simulation.delay_schedule",
            "0..50",
        ),
        (
            EX3,
            "  delay_schedule: [100000000000000000000000000000]\n",
            "simulation.delay_schedule[0]",
            "0..50",
        ),
        (EX3, "  delay_schedule: [1000000000]\n", "simulation.delay_schedule[0]", "0..50"),
        (EX3, "  delay_schedule: [1, -1]\n", "simulation.delay_schedule[1]", "0..50"),
        (EX3, "  delay_schedule: []\n", "simulation.delay_schedule", "non-empty"),
        (EX3, "  delay_schedule: witness\n", "simulation.delay_schedule", "witness"),
        (
            EX3,
            "  delay_schedule: witness\n  witness: [degraded]\n",
            "simulation.witness[0]",
            "delay",
        ),
        (
            SWITCH,
            "  topology_schedule: [[a, 1000000000000]]\n",
            "simulation.topology_schedule[0]",
            "1..250000",
        ),
        (
            SWITCH,
            "  topology_schedule: [[c, 1]]\n",
            "simulation.topology_schedule[0]",
            "unknown topology",
        ),
        (
            SWITCH,
            "  topology_schedule: witness\n  witness: [1, 2]\n",
            "simulation.witness[0]",
            "topology",
        ),
        (
            EX1.replace("path: paper-2d", "path: waypoints"),
            "  waypoints: [[0, 0]]\n",
            "simulation.waypoints",
            "at least 2",
        ),
        (
            EX1.replace("path: paper-2d", "path: waypoints"),
            "",
            "simulation.path",
            "needs simulation.waypoints",
        ),
        (EX1, "  speed: 0\n", "simulation.speed", "positive"),
        (EX1, "  speed: 1e9\n", "simulation.speed", "at most"),
        (EX1, "  duration: .nan\n", "simulation.duration", "finite"),
        (EX1, "  duration: 1e9\n", "simulation.duration", "steps"),
        (EX1, "  duration: 1e300\n", "simulation.duration", "steps"),
        (EX1, "  runs: 0\n", "simulation.runs", "1..10000"),
        (EX1, "  runs: yes\n", "simulation.runs", "integer"),
        (SWITCH, "  seed: -1\n", "simulation.seed", "0.."),
        (EX1, "  tolerance: -1\n", "simulation.tolerance", "positive"),
        (EX1, "  rotate_offsets: 1\n", "simulation.rotate_offsets", "true or false"),
        (
            EX1,
            "  initial: [[0, 0], [0, 0], [0, 0], [1e300, 0]]\n",
            "simulation.initial[3][0]",
            "at most",
        ),
    ],
)
def test_simulation_section_checked_at_load_with_position(base, extra, key, fragment):
    text = base + extra
    e = err(text)
    assert e.key == key, str(e)
    assert fragment in e.message, str(e)
    assert e.line is not None and e.column is not None, str(e)


def test_small_period_is_refused_when_the_file_simulates():
    text = EX1.replace("T: 0.2", "T: 1e-9")
    e = err(text)
    assert e.key == "gains.T" and "steps" in e.message and "raise T" in e.message
    # without a simulation section the period only matters to the simulate command
    no_sim = text[: text.index("simulation:")]
    fleet = loads(no_sim)
    with pytest.raises(ConfigError, match="steps"):
        simulation_spec(fleet)


def test_every_command_refuses_a_bad_simulation_section_the_same_way(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text(EX3 + '  delay_schedule: "constant:-3"\n')
    msgs = set()
    for cmd in (
        ["certify", "--no-simulate"],
        ["topology"],
        ["simulate"],
        ["sweep", "--no-certify"],
    ):
        r = runner.invoke(app, [*cmd, str(p)])
        assert r.exit_code == 2, (cmd, r.output)
        lines = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error:")]
        assert len(lines) == 1, (cmd, r.stderr)
        msgs.add(lines[0])
    assert len(msgs) == 1
    assert f"{p}:{len(EX3.splitlines()) + 1}:3: simulation.delay_schedule:" in msgs.pop()


# ----------------------------------------------------------------------------- options


@pytest.mark.parametrize(
    ("option", "value", "fragment"),
    [
        # the CLI's rules and words (auvform.options): the value echoed, the bound said
        ("--delay-schedule", "constant:-1", "expected an integer from 0 to 50, got '-1'"),
        ("--delay-schedule", "-1,2", "expected delays from 0 to 50 samples, got '-1,2'"),
        ("--delay-schedule", "1,x", "expected random, max, constant"),
        ("--topology-schedule", "a:0", "expected an integer from 1 to 250000, got '0'"),
        ("--topology-schedule", "a:x", "name:samples"),
        ("--runs", 100_000, "expected an integer from 1 to 10000, got 100000"),
        ("--runs", 0, "from 1 to 10000"),
        ("--duration", -1.0, "expected a positive number at most 1e+07, got -1.0"),
        ("--duration", math.inf, "got inf"),
        ("--tolerance", math.nan, "got nan"),
        ("--seed", -3, "expected an integer from 0 to"),
        ("--path", "spiral", "expected one of paper-2d"),
        ("--path", "paper2d", "did you mean 'paper-2d'?"),
        ("--speed", 1e9, "at most"),
        ("runs", 0, "from 1 to 10000"),  # the key's name works too, and is the one named
    ],
)
def test_options_use_the_file_rules_and_name_the_flag(option, value, fragment):
    with pytest.raises(OptionError) as info:
        validate_simulation_option(option, value)
    e = info.value
    assert e.source == option and e.line is None
    assert str(e) == f"{option}: {e.message}" and fragment in e.message, str(e)


def test_valid_options_parse():
    assert validate_simulation_option("--delay-schedule", "3,4, 2") == (3, 4, 2)
    assert validate_simulation_option("--delay-schedule", "constant:3") == "constant:3"
    assert validate_simulation_option("--topology-schedule", "a:5,b:6") == (("a", 5), ("b", 6))
    assert validate_simulation_option("--runs", 10_000) == 10_000
    assert validate_simulation_option("--duration", 5) == 5.0
    assert validate_gain_option("--T", 0.5) == 0.5
    assert validate_delay_option("--delay", "1:4") == Delay(1, 4, True)
    assert validate_delay_option("--delay", "none") is None
    for bad in ("4:1", "1:51", "-1:2", "x"):
        with pytest.raises(OptionError, match="--delay"):
            validate_delay_option("--delay", bad)
    for v in (0, -1, math.nan, math.inf, 1e7, "1", True):
        with pytest.raises(OptionError, match="--alpha"):
            validate_gain_option("--alpha", v)


@pytest.mark.parametrize(
    ("args", "flag", "fragment"),
    [
        (["--delay-schedule", "constant:-1"], "--delay-schedule", "from 0 to 50"),
        (["--duration", "1e12"], "--duration", "at most"),
        (["--runs", "100000"], "--runs", "from 1 to 10000"),
        (["--runs", "10000"], "--runs", "memory"),
        (["--T", "1e-9"], "--T", "steps"),
        (["--alpha", "nan"], "--alpha", "'nan'"),
        (["--topology-schedule", "nope:3"], "--topology-schedule", "unknown topology"),
    ],
)
def test_simulate_command_names_the_flag(args, flag, fragment):
    r = runner.invoke(app, ["simulate", str(CONFIGS / "paper-example-3.yaml"), "-f", "json", *args])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error:")]
    assert len(lines) == 1 and lines[0].startswith(f"auvform: error: {flag}: "), r.stderr
    assert fragment in lines[0]
    doc = json.loads(r.stdout)
    assert doc["verdict"] == "invalid" and doc["message"].startswith(flag)


# ----------------------------------------------------------------------------- Python API


def test_with_gains_goes_through_the_file_rules():
    fleet = load(CONFIGS / "paper-example-1.yaml")
    for kw, flag in (
        ({"alpha": math.nan}, "--alpha"),
        ({"beta": -1.0}, "--beta"),
        ({"T": 1e5}, "--T"),
    ):
        with pytest.raises(OptionError) as info:
            fleet.with_gains(**kw)
        assert info.value.source == flag
    # a period the file's simulation section cannot run at: refused when simulating, naming --T
    tiny = fleet.with_gains(T=1e-9)
    with pytest.raises(OptionError, match="steps") as info:
        simulation_spec(tiny)
    assert info.value.source == "--T"
    with pytest.raises(OptionError, match=r"^alpha"):
        fleet.with_gains(alpha=math.inf, sources={"alpha": "alpha"})
    g = fleet.with_gains(alpha=0.3)
    assert g.gains.alpha == 0.3 and g.gains.beta == fleet.gains.beta


def test_with_delay_goes_through_the_loader_checks():
    fleet = load(CONFIGS / "paper-example-1.yaml")
    assert fleet.with_delay(Delay(1, 4)).delay == Delay(1, 4)
    assert fleet.with_delay(None).delay is None
    for bad in (Delay(3, 1), Delay(-1, 2), Delay(0, MAX_DELAY + 1), Delay(1, 2, "yes")):  # type: ignore[arg-type]
        with pytest.raises(OptionError, match=r"^--delay: "):
            fleet.with_delay(bad)
    big = loads("version: 1\nfollowers: 64\ntopologies:\n  - leader: [1]\n    edges: [[2, 1]]\n")
    with pytest.raises(OptionError, match="lifted delay loop") as info:
        big.with_delay(Delay(1, 40))
    assert info.value.source == "--delay"
    assert big.with_delay(Delay(1, 31)).delay.max == 31  # 2·64·32 = 4096, the cap itself


def test_loads_takes_bytes_and_load_refuses_an_empty_name():
    raw = (CONFIGS / "paper-example-1.yaml").read_bytes()
    assert loads(raw, "b.yaml").name == "paper-example-1"
    assert loads("\ufeff" + raw.decode()).followers == 4
    with pytest.raises(ConfigError, match="no file name"):
        load("")
    with pytest.raises(ConfigError, match="NUL"):
        load("a\x00b.yaml")
    with pytest.raises(ConfigError, match="no such file") as info:
        load(b"/nonexistent/caf\xe9.yaml")
    assert str(info.value).startswith("/nonexistent/caf\\xe9.yaml: ")
    assert load(os.fsencode(CONFIGS / "paper-example-1.yaml")).followers == 4
    with pytest.raises(TypeError):
        loads(3)  # type: ignore[arg-type]


def test_names_must_be_printable():
    for bad in ('"a\\x01b"', '"a\\x1b]0;x\\x07"', '"a\\nb"', "' padded '", '"\\u202e"', "''"):
        e = err(EX1.replace("name: ideal", f"name: {bad}"))
        assert e.key == "topologies[0].name", (bad, str(e))
        assert "printable" in e.message or "non-empty" in e.message, (bad, str(e))
    e = err(EX1.replace("name: paper-example-1", 'name: "fleet\\x1b[2J"'))
    assert e.key == "name" and "printable" in e.message
    e = err(EX1.replace("name: ideal", "name: " + "x" * 201))
    assert "at most 200" in e.message
    assert loads(EX1.replace("name: ideal", "name: " + "x" * 200)).topologies[0].name == "x" * 200
    ok = loads(EX1.replace("name: ideal", "name: Flotte Süd–Ost 北"))
    assert ok.topologies[0].name == "Flotte Süd–Ost 北"


# ----------------------------------------------------------------------------- escaping

HOSTILE = "k\x01\x1b]0;pwned\x07\n::error::injected \r\u2028\u202e\udce9\ufffe%"


def test_error_line_cannot_be_split_or_reach_the_terminal_raw():
    text = EX1 + '"k\\x01\\e]0;pwned\\a\\n::error::injected": 1\n'
    e = err(text, "dir/\udcff\x1b.yaml")
    s = str(e)
    assert "\n" not in s and "\x1b" not in s and "\x01" not in s and "\udcff" not in s
    assert (
        s.startswith("dir/\\xff\\x1b.yaml:") and "k\\x01\\x1b]0;pwned\\x07\\n::error::injected" in s
    )


@pytest.mark.parametrize("fmt", ["text", "json", "github", "junit"])
def test_no_format_lets_a_key_start_a_line(tmp_path, fmt):
    p = tmp_path / "f.yaml"
    p.write_text(EX1 + '"k\\x01\\e]0;pwned\\a\\n::error::injected": 1\n')
    r = runner.invoke(app, ["certify", str(p), "--no-simulate", "-f", fmt])
    assert r.exit_code == 2
    for stream in (r.stdout, r.stderr):
        assert "\x1b]" not in stream and "\x01" not in stream and "\x07" not in stream
        for ln in stream.splitlines():
            assert not ln.lstrip().startswith("::error::injected"), (fmt, ln)
    if fmt == "github":
        assert [ln[:13] for ln in r.stdout.splitlines()] == ["::error file="]
    if fmt == "junit":
        ET.fromstring(r.stdout.split("\n", 1)[1])
    if fmt == "json":
        json.loads(r.stdout)


def _xml_char(ch: str) -> bool:
    o = ord(ch)
    return o in (0x9, 0xA, 0xD) or 0x20 <= o <= 0xD7FF or 0xE000 <= o <= 0xFFFD or o >= 0x10000


@given(st.text(alphabet=st.characters(codec=None), max_size=60))
def test_escape_is_one_safe_xml_line_and_idempotent(s):
    e = escape(s)
    assert "\n" not in e and "\r" not in e
    assert all(_xml_char(c) for c in e)
    assert all(unicodedata.category(c) not in ("Cc", "Cs", "Zl", "Zp") for c in e)
    assert escape(e) == e and is_clean(e) and e.isprintable()
    if s.isascii() and s.isprintable():
        assert e == s


def test_escape_examples():
    assert escape("a\x01b") == "a\\x01b"
    assert escape("a\nb\tc\rd") == "a\\nb\\tc\\rd"
    assert escape("\x7f\x85\u2028\u202e") == "\\x7f\\x85\\u2028\\u202e"
    assert escape(b"caf\xe9.yaml") == "caf\\xe9.yaml"
    assert escape(os.fsdecode(b"caf\xe9.yaml")) == "caf\\xe9.yaml"
    assert escape(Path("a/b.yaml")) == "a/b.yaml"
    assert escape("Süd ✓ 北") == "Süd ✓ 北"
    assert escape("a\u00a0b\u200bc\U000e0001") == "a\\xa0b\\u200bc\\U000e0001"
    assert escape("C:\\fleet\\x.yaml") == "C:\\fleet\\x.yaml"


def _results(hostile: str):
    base = invalid_result(ConfigError(hostile, 3, hostile, hostile, 4))
    return [
        base,
        internal_error_result(hostile, RuntimeError(hostile)),
        replace(base, verdict="rejected", message=hostile, key=hostile),
        replace(base, verdict="certified", message=hostile),
    ]


@given(st.text(alphabet=st.characters(codec=None), max_size=40))
def test_junit_is_well_formed_for_any_text(s):
    doc = render_junit(_results(s + HOSTILE))
    root = ET.fromstring(doc.split("\n", 1)[1])
    assert root.get("tests") == "4"


@given(st.text(alphabet=st.characters(codec=None), max_size=40))
def test_github_annotations_stay_one_line_each(s):
    out = render_github(_results(s + HOSTILE))
    lines = out.split("\n")
    assert len(lines) == 3  # the certified one has no annotation
    for ln in lines:
        assert ln.startswith("::error file=") and "\r" not in ln
        props, _, _msg = ln[len("::error ") :].partition("::")
        assert "::" not in props and props.endswith(",title=auvform")
    assert sum(",line=3," in ln for ln in lines) == 2
    assert "%25" in out  # the % of the message is encoded


def test_junit_from_the_cli_with_hostile_file_names(tmp_path):
    names = [b"ctl\x01name.yaml", b"latin\xe9.yaml", b"esc\x1b[31m.yaml"]
    for raw in names:
        (tmp_path / os.fsdecode(raw)).write_bytes(EX1.encode() + b'"bad\\x01key": 1\n')
    r = runner.invoke(app, ["certify", str(tmp_path), "--no-simulate", "-f", "junit"])
    assert r.exit_code == 2
    root = ET.fromstring(r.stdout.split("\n", 1)[1])
    cases = root.findall("testcase")
    assert len(cases) == 3 and all(c.find("error") is not None for c in cases)
    got = sorted(c.get("name").rsplit("/", 1)[-1] for c in cases)
    assert got == sorted(["ctl\\x01name.yaml", "latin\\xe9.yaml", "esc\\x1b[31m.yaml"])


def test_file_names_are_not_rich_markup(tmp_path):
    d = tmp_path / "["
    d.mkdir()
    p = d / "red]\x1b[2J.yaml"  # the path holds "[/red]" and an escape sequence
    p.write_text(EX1)
    for cmd in (
        ["simulate", str(p), "--duration", "1"],
        ["sweep", str(p), "--alpha", "0.2:0.3:2", "--beta", "0.9:1:2", "--T", "0.1:0.2:2"],
        ["certify", str(p), "--no-simulate"],
        ["topology", str(p)],
    ):
        r = runner.invoke(app, [*cmd, "--no-certify"] if cmd[0] == "sweep" else cmd)
        assert r.exception is None or isinstance(r.exception, SystemExit), (cmd, r.exception)
        assert r.exit_code in (0, 1), (cmd, r.output)
        assert "[/red]" in r.stdout and "\x1b" not in r.stdout and "\\x1b[2J" in r.stdout


def test_raw_control_characters_and_lone_surrogates_have_a_position():
    e = err("version: 1\nname: éé\x1b[2J\n")
    assert (e.line, e.column) == (2, 9) and "not allowed in YAML" in e.message
    assert "\x1b" not in str(e) and "\\x1b" in str(e)
    e = err("version: 1\nname: a\udcffb\n")
    assert (e.line, e.column) == (2, 8) and "surrogate" in e.message


@given(st.text(alphabet=st.characters(codec=None), max_size=80))
def test_loads_any_text_is_a_fleet_or_one_clean_config_error(text):
    try:
        loads("version: 1\nfollowers: 2\nname: " + text, "f.yaml")
    except ConfigError as e:
        s = str(e)
        assert "\n" not in s and s.isprintable() and s.startswith("f.yaml:")
