"""Issue 14: a delay given in seconds (``delay: {min_s, max_s, varying}``), turned into samples
with T by d_min = ⌊min_s/T⌋, d_max = ⌈max_s/T⌉ in exact decimals, and derived again whenever T
changes (``--T``, `FleetConfig.with_gains`, a sweep at one T)."""

from __future__ import annotations

import json
import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.cli import app
from auvform.config import ConfigError, Delay, OptionError, exact_decimal, loads

runner = CliRunner()

HEAD = """version: 1
followers: 2
topologies:
  - leader: [1]
    edges: [[2, 1]]
"""


def fleet_text(delay: str, gains: str = "gains: {alpha: 0.2, beta: 0.9, T: 0.2}") -> str:
    return HEAD + gains + "\n" + delay + "\n"


def write(tmp_path, delay: str, **kw: str):
    p = tmp_path / "fleet.yaml"
    p.write_text(fleet_text(delay, **kw))
    return p


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


# --------------------------------------------------------------------------- the rounding


def test_exact_decimals_not_binary_floats():
    # in binary floating point 0.3 / 0.1 is 2.9999999999999996: the floor would lose a sample
    assert math.floor(0.3 / 0.1) == 2
    f = loads(
        fleet_text("delay: {min_s: 0.3, max_s: 0.3}", "gains: {alpha: 0.2, beta: 0.9, T: 0.1}")
    )
    assert (f.delay.min, f.delay.max) == (3, 3)
    assert f.delay.seconds == (Fraction(3, 10), Fraction(3, 10))
    assert f.delay.varying is True


def test_the_range_covers_both_roundings_of_every_delay():
    f = loads(fleet_text("delay: {min_s: 0.2, max_s: 0.8, varying: false}"))
    assert (f.delay.min, f.delay.max, f.delay.varying) == (1, 4, False)
    assert f.delay.describe(0.2) == "delay 0.2–0.8 s = 1..4 samples at T = 0.2 s"
    # at T = 0.3 s: 0.2 s is 0 or 1 samples, 0.8 s is 2 or 3
    assert Delay.from_seconds(Fraction("0.2"), Fraction("0.8"), 0.3) == Delay(
        0, 3, True, (Fraction("0.2"), Fraction("0.8"))
    )


millis = st.integers(min_value=0, max_value=20_000)


@given(millis, millis, st.integers(min_value=1, max_value=5_000))
def test_from_seconds_is_floor_and_ceil_in_integers(a, b, t):
    lo, hi = min(a, b), max(a, b)
    d = Delay.from_seconds(Fraction(lo, 1000), Fraction(hi, 1000), float(f"{t / 1000:g}"))
    assert d.min == lo // t  # integer floor of lo/t
    assert d.max == -(-hi // t)  # integer ceiling of hi/t


@given(millis, millis, st.integers(min_value=1, max_value=5_000), st.fractions(0, 1))
def test_every_delay_in_the_interval_lands_in_the_sample_range(a, b, t, u):
    lo, hi = Fraction(min(a, b), 1000), Fraction(max(a, b), 1000)
    T = Fraction(t, 1000)
    d = Delay.from_seconds(lo, hi, T)
    tau = lo + u * (hi - lo)  # any delay of the interval
    # a delay of tau seconds acts as floor(tau/T) or ceil(tau/T) samples: both are covered
    assert d.min <= math.floor(tau / T) <= math.ceil(tau / T) <= d.max
    # and the range is tight: its ends are reached by the interval's ends
    assert d.min == math.floor(lo / T) and d.max == math.ceil(hi / T)


def test_exact_decimal_of_floats_and_texts():
    assert exact_decimal(0.1) == Fraction(1, 10)
    assert exact_decimal("2.5e-1") == Fraction(1, 4)
    assert exact_decimal(Fraction(1, 3)) == Fraction(1, 3)


# --------------------------------------------------------------------------- file errors


@pytest.mark.parametrize(
    ("delay", "where", "fragment"),
    [
        ("delay: {min: 1, min_s: 0.2, max_s: 0.8}", "7:9: delay.min:", "not both"),
        ("delay: {min_s: 0.2}", "7:1: delay:", "'max_s' is required"),
        ("delay: {min_s: 0.9, max_s: 0.8}", "7:9: delay.min_s:", "greater than max_s"),
        ("delay: {min_s: -0.1, max_s: 0.8}", "7:9: delay.min_s:", "at least 0"),
        ("delay: {min_s: 0.1, max_s: 20}", "7:21: delay.max_s:", "more than 50 samples"),
        ("delay: {min_s: 0.1, max_s: '1'}", "7:21: delay.max_s:", "expected a number"),
    ],
)
def test_bad_delay_in_seconds_names_file_line_column(delay, where, fragment):
    with pytest.raises(ConfigError) as info:
        loads(fleet_text(delay), "f.yaml")
    assert str(info.value).startswith(f"f.yaml:{where}"), str(info.value)
    assert fragment in str(info.value)


def test_delay_in_seconds_needs_a_period():
    with pytest.raises(ConfigError, match=r"^f.yaml:7:9: delay.min_s: .*needs gains.T"):
        loads(fleet_text("delay: {min_s: 0.2, max_s: 0.8}", "gains: {alpha: 0.2}"), "f.yaml")


# --------------------------------------------------------------------------- T changes


def test_with_gains_derives_the_samples_again_and_blames_the_flag():
    f = loads(fleet_text("delay: {min_s: 0.2, max_s: 0.8}"))
    g = f.with_gains(T=0.1)
    assert (g.delay.min, g.delay.max) == (2, 8) and g.delay.seconds == f.delay.seconds
    assert g.sources["delay"] == "--T"
    assert f.with_gains(alpha=0.3).delay == f.delay  # T unchanged: the same samples
    with pytest.raises(OptionError, match=r"^--T: at T = 0.001 s the delay 0.2–0.8 s = 200..800"):
        f.with_gains(T=0.001)
    with pytest.raises(OptionError, match=r"^T: "):
        f.with_gains(T=0.001, sources={"T": "T"})


def test_a_delay_in_samples_does_not_move_with_T():
    f = loads(fleet_text("delay: {min: 1, max: 4}"))
    assert f.with_gains(T=0.1).delay == Delay(1, 4, True)


def test_with_delay_in_seconds_is_derived_at_the_fleets_T():
    f = loads(fleet_text("delay: {min: 1, max: 4}"))
    d = f.with_delay(Delay(0, 0, True, (Fraction("0.5"), Fraction("1.0"))))
    assert (d.delay.min, d.delay.max) == (2, 5)


# --------------------------------------------------------------------------- the CLI


def test_certify_says_the_rounding_in_text_and_json(tmp_path):
    p = write(tmp_path, "delay: {min_s: 0.2, max_s: 0.8, varying: true}")
    r = invoke("certify", p, "--no-simulate")
    assert r.exit_code == 0, r.output
    assert "delay 0.2–0.8 s = 1..4 samples at T = 0.2 s" in r.stdout
    r = invoke("certify", p, "--no-simulate", "-f", "json", "--T", "0.1")
    doc = json.loads(r.stdout)["results"][0]["delay"]
    assert (doc["min"], doc["max"], doc["min_s"], doc["max_s"], doc["T"]) == (2, 8, 0.2, 0.8, 0.1)
    assert "floor(min_s / T)" in doc["rounding"] and doc["text"].endswith("at T = 0.1 s")


def test_certify_T_too_small_for_the_delay_is_one_line_naming_the_flag(tmp_path):
    p = write(tmp_path, "delay: {min_s: 0.2, max_s: 0.8}")
    r = invoke("certify", p, "--no-simulate", "--T", "0.001")
    assert r.exit_code == 2
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error:")]
    assert len(errors) == 1 and errors[0].startswith("auvform: error: --T: at T = 0.001 s")


def test_sweep_over_several_T_refuses_and_one_T_is_derived(tmp_path):
    p = write(tmp_path, "delay: {min_s: 0.2, max_s: 0.8}")
    grid = ("--alpha", "0.1:0.2:2", "--beta", "0.8:1:2")
    # by default the file's own T (issue 26: it used to be refused, suggesting --T 0.1)
    r = invoke("sweep", p, *grid, "--no-certify", "-f", "json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["grid"]["T"] == [0.2, 0.2, 1] and (doc["delay"]["min"], doc["delay"]["max"]) == (
        1,
        4,
    )
    r = invoke("sweep", p, *grid, "--T", "0.1:0.5:3", "--no-certify")
    assert r.exit_code == 2
    assert "different sample range at each T" in r.stderr and "--T 0.2, the file's" in r.stderr
    r = invoke("sweep", p, *grid, "--T", "0.1", "--no-certify", "-f", "json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert (doc["delay"]["min"], doc["delay"]["max"]) == (2, 8)
    assert "auvform: delay 0.2–0.8 s = 2..8 samples at T = 0.1 s" in r.stderr


def test_schema_accepts_seconds_and_refuses_both_forms():
    jsonschema = pytest.importorskip("jsonschema")
    import yaml

    from auvform.schema import fleet_schema

    schema = fleet_schema()
    ok = yaml.safe_load(fleet_text("delay: {min_s: 0.2, max_s: 0.8, varying: false}"))
    jsonschema.validate(ok, schema)
    for bad in ("delay: {min: 1, max: 4, min_s: 0.2, max_s: 0.8}", "delay: {min: 1, min_s: 0.2}"):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(yaml.safe_load(fleet_text(bad)), schema)
        with pytest.raises(ConfigError):  # the loader refuses it too
            loads(fleet_text(bad))


def test_simulate_says_the_samples_it_ran(tmp_path):
    p = write(tmp_path, "delay: {min_s: 0.2, max_s: 0.8}")
    r = invoke("simulate", p, "--duration", "10", "-f", "json", "--T", "0.1")
    doc = json.loads(r.stdout)
    assert (doc["delay"]["min"], doc["delay"]["max"]) == (2, 8)
    assert "auvform: delay 0.2–0.8 s = 2..8 samples at T = 0.1 s" in r.stderr


def test_margins_fleet_holds_the_samples():
    from auvform.cli.margins import _margins_fleet

    f = loads(fleet_text("delay: {min_s: 0.2, max_s: 0.8}"))
    held, about = _margins_fleet(f)
    assert held.delay == Delay(1, 4, True) and held.delay.seconds is None
    assert held.with_gains(T=0.02).delay == Delay(1, 4, True)  # no longer moves with T
    assert about is not None and about["text"] == "delay 0.2–0.8 s = 1..4 samples at T = 0.2 s"
    g = loads(fleet_text("delay: {min: 1, max: 4}"))
    assert _margins_fleet(g) == (g, None)


@pytest.mark.slow
def test_margins_hold_the_samples_and_say_so(tmp_path):
    p = write(tmp_path, "delay: {min_s: 0.2, max_s: 0.8}")
    r = invoke("margins", p, "--steps", "0", "--max-delay", "4", "-f", "json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["delay_in_seconds"]["text"] == "delay 0.2–0.8 s = 1..4 samples at T = 0.2 s"
    assert "hold it at 1..4 samples" in r.stderr
    vary = doc["delay"][0]
    assert vary["d_min"] == 1 and vary["largest_s"] == pytest.approx(vary["largest"] * 0.2)
