"""The age model of a delay end to end: the ``delay.max_increase`` key (errors, warnings,
schema), the verdicts and what they say, and the schedules of ``simulate`` and of ``certify``'s
confirming runs."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from auvform.agemodel import respects_age
from auvform.certification import CertifyOptions, certify
from auvform.cli import app
from auvform.config import ConfigError, Delay, OptionError, load, loads
from auvform.lint import fleet_warnings

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()

HEAD = """version: 1
followers: 2
topologies:
  - leader: [1]
    edges: [[2, 1]]
gains: {alpha: 0.2, beta: 0.9, T: 0.2}
"""

# two followers whose age model (delay 0..2, max increase 1) is unstable by a climbing cycle
CLIMB = """version: 1
name: climb
followers: 2
topologies:
  - leader: [1]
    edges: [[2, 1]]
gains: {alpha: 0.9388, beta: 1.0765, T: 0.5}
delay: {min: 0, max: 2, varying: true, max_increase: 1}
"""


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def write(tmp_path, text, name="fleet.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_key_in_samples_and_in_seconds():
    d = loads(HEAD + "delay: {min: 1, max: 5, varying: true, max_increase: 1}\n").delay
    assert d is not None and (d.min, d.max, d.max_increase, d.age) == (1, 5, 1, 1)
    assert d.model == "age, max increase 1"
    s = loads(HEAD + "delay: {min_s: 0.2, max_s: 1.0, max_increase: 2}\n")
    assert s.delay is not None and (s.delay.min, s.delay.max, s.delay.age) == (1, 5, 2)
    # a rate (samples per sample = seconds per second): the same at another T
    t = s.with_gains(T=0.1)
    assert t.delay is not None and (t.delay.min, t.delay.max, t.delay.age) == (2, 10, 2)
    assert loads(HEAD + "delay: {min: 1, max: 5}\n").delay.model == "arbitrary"  # type: ignore[union-attr]


def test_models_without_effect():
    const = Delay(1, 5, varying=False, max_increase=1)
    assert const.age is None and const.model == "constant"
    wide = Delay(1, 5, max_increase=4)  # every jump up is at most max − min
    assert wide.age is None and wide.model == "arbitrary"
    assert Delay(1, 5, max_increase=3).age == 3


@pytest.mark.parametrize(
    "value, message",
    [
        ("0", "must be at least 1, got 0"),
        ("-2", "must be at least 1, got -2"),
        ("1.5", "expected an integer, got 1.5"),
        ("true", "expected an integer, got a boolean"),
        ("'1'", "expected an integer, got"),
        ("51", "must be at most 50, got 51"),
    ],
)
def test_bad_values_name_file_line_column(tmp_path, value, message):
    text = HEAD + f"delay: {{min: 1, max: 5,\n        max_increase: {value}}}\n"
    with pytest.raises(ConfigError) as exc:
        loads(text, "f.yaml")
    assert str(exc.value).startswith("f.yaml:8:9: delay.max_increase: ")
    assert message in str(exc.value)
    r = invoke("certify", write(tmp_path, text), "--no-simulate")
    assert r.exit_code == 2
    errors = [ln for ln in r.output.splitlines() if "delay.max_increase" in ln]
    assert errors and message in errors[0] and "Traceback" not in r.output


def test_bad_value_in_seconds_form(tmp_path):
    with pytest.raises(ConfigError, match=r"delay\.max_increase: must be at least 1"):
        loads(HEAD + "delay: {min_s: 0.2, max_s: 1.0, max_increase: 0}\n", "f.yaml")


def test_with_delay_checks_max_increase():
    fleet = loads(HEAD)
    with pytest.raises(OptionError, match="--delay: max_increase must be at least 1"):
        fleet.with_delay(Delay(1, 4, max_increase=0))
    assert fleet.with_delay(Delay(1, 4, max_increase=1)).delay.age == 1  # type: ignore[union-attr]


def test_warnings_when_it_has_no_effect(tmp_path):
    const = loads(HEAD + "delay: {min: 1, max: 5, varying: false, max_increase: 1}\n", "c.yaml")
    (w,) = fleet_warnings(const)
    assert w.startswith("c.yaml:7:41: delay.max_increase: ignored: the delay is constant")
    wide = loads(HEAD + "delay: {min: 1, max: 3, max_increase: 2}\n", "w.yaml")
    (w,) = fleet_warnings(wide)
    assert "every jump is allowed (the arbitrary model)" in w
    assert fleet_warnings(loads(HEAD + "delay: {min: 1, max: 5, max_increase: 1}\n")) == []
    p = write(tmp_path, HEAD + "delay: {min: 1, max: 5, varying: false, max_increase: 1}\n")
    r = invoke("certify", p, "--no-simulate", "-f", "json")
    doc = json.loads(r.stdout)
    assert any("delay.max_increase: ignored" in x for x in doc["warnings"])
    assert "delay.max_increase: ignored" in r.stderr


def test_schema_lists_the_key():
    jsonschema = pytest.importorskip("jsonschema")
    import yaml

    from auvform.schema import fleet_schema

    schema = fleet_schema()
    prop = schema["properties"]["delay"]["properties"]["max_increase"]
    assert prop["minimum"] == 1 and prop["type"] == "integer"
    jsonschema.validate(yaml.safe_load(HEAD + "delay: {min: 1, max: 5, max_increase: 1}"), schema)
    jsonschema.validate(
        yaml.safe_load(HEAD + "delay: {min_s: 0.2, max_s: 1, max_increase: 1}"), schema
    )
    for bad in ("0", "1.5", "true"):
        doc = yaml.safe_load(HEAD + f"delay: {{min: 1, max: 5, max_increase: {bad}}}")
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(doc, schema)


def test_format_table_lists_the_key():
    doc = (ROOT / "docs" / "format.md").read_text()
    table = doc[: doc.index("## The simulation section")]
    assert "`delay.max_increase`" in table


def test_climbing_witness_rejects_and_says_the_model(tmp_path):
    p = write(tmp_path, CLIMB)
    r = invoke("certify", p, "--no-simulate", "-f", "json")
    assert r.exit_code == 1, r.output
    res = json.loads(r.stdout)["results"][0]
    assert res["verdict"] == "rejected" and res["method"] == "age model"
    assert res["delay_model"] == "age, max increase 1"
    seq = res["witness"]["sequence"]
    assert len(set(seq)) > 1 and respects_age(seq, 1)
    assert "as the age model allows" in res["message"]
    sw = next(c for c in res["checks"] if c["name"] == "switching")
    assert sw["delay_model"] == "age, max increase 1" and sw["max_increase"] == 1
    text = invoke("certify", p, "--no-simulate").stdout
    assert "delay model: age (the delay grows by at most 1 sample per sample" in text


def test_confirming_runs_respect_the_model(monkeypatch):
    """certify's random confirming schedules rise by at most max_increase per sample."""
    import auvform.simulate as sim

    seen = {}
    real = sim.simulate_core

    def spy(*args, **kw):
        seen["delays"] = np.array(args[10])
        return real(*args, **kw)

    monkeypatch.setattr(sim, "simulate_core", spy)
    fleet = loads(CLIMB, "climb.yaml")
    r = certify(fleet, CertifyOptions(simulation_steps=400))
    assert r.verdict == "rejected"
    sim_check = r.check("simulation")
    assert sim_check is not None and sim_check.holds
    rows = [s["scenario"] for s in sim_check.data["scenarios"]]
    random_rows = [i for i, s in enumerate(rows) if s.startswith("random delays")]
    assert random_rows and "age model, max increase 1" in rows[random_rows[0]]
    d = seen["delays"]
    for i in random_rows:
        for j in range(3):  # SEEDS runs per scenario
            row = d[3 * i + j]
            assert respects_age(row.tolist(), 1, cyclic=False)
            assert len(set(row.tolist())) == 3  # every delay is met


def test_simulate_random_schedules_respect_the_model(tmp_path):
    from auvform.simulate import prepare, spec_from_fleet

    fleet = loads(HEAD + "delay: {min: 0, max: 6, max_increase: 1}\nsimulation: {runs: 7}\n")
    s = prepare(fleet, spec_from_fleet(fleet, duration=40.0))
    assert s.delays is not None and s.delays.shape[0] == 7
    for row in s.delays:
        assert respects_age(row.tolist(), 1, cyclic=False)
    arbitrary = loads(HEAD + "delay: {min: 0, max: 6}\nsimulation: {runs: 7}\n")
    a = prepare(arbitrary, spec_from_fleet(arbitrary, duration=40.0))
    assert a.delays is not None and max(np.diff(a.delays, axis=1).max(axis=1)) > 1


def test_simulate_warns_about_a_schedule_the_model_forbids(tmp_path):
    p = write(tmp_path, HEAD + "delay: {min: 0, max: 6, max_increase: 1}\n")
    r = invoke("simulate", p, "--delay-schedule", "1,4", "--duration", "5", "-f", "json")
    assert "rises from 1 to 4" in r.stderr and "max_increase 1" in r.stderr
    r = invoke("simulate", p, "--delay-schedule", "4,1,2,3", "--duration", "5", "-f", "json")
    assert "rises from" not in r.stderr


def test_theorem2_counterexample_stays_rejected():
    text = (ROOT / "examples/theorem2-counterexample.yaml").read_text()
    fleet = loads(text.replace("varying: true}", "varying: true, max_increase: 1}"))
    assert fleet.delay is not None and fleet.delay.age == 1
    r = certify(fleet, CertifyOptions(simulate=False))
    assert r.verdict == "rejected" and r.witness is not None
    assert r.witness.sequence == (3,)  # a constant delay: the age model allows it
    assert r.delay_model == "age, max increase 1"


@pytest.mark.slow
def test_paper_example_3_stays_certified():
    fleet = load(str(ROOT / "configs/paper-example-3.yaml"))
    assert fleet.delay is not None
    fleet = fleet.with_delay(Delay(1, 4, True, max_increase=1))
    r = certify(fleet, CertifyOptions(simulate=False))
    assert r.verdict == "certified" and r.method == "age model"
    assert r.rate is not None and r.rate < 1


EXAMPLE = ROOT / "examples/age-model.yaml"


def _example_modes():
    fleet = load(str(EXAMPLE))
    from auvform.certification.modes import Gains3, build_modes

    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    return fleet, build_modes(fleet, Gains3(g.alpha, g.beta, g.T))


def test_example_arbitrary_witness_jumps_and_no_short_allowed_walk_grows():
    """examples/age-model.yaml: the arbitrary model's witness rises by more than one sample per
    step; every closed walk of the age model up to 8 steps decays (brute force)."""
    from auvform.agemodel import is_closed_walk, transitions
    from auvform.switching import analyze_switching, proven_growth

    fleet, modes = _example_modes()
    assert fleet.delay is not None and fleet.delay.age == 1
    mats = [m.matrix for m in modes]
    delays = [int(m.delay or 0) for m in modes]
    free = analyze_switching(mats, delays, max_depth=4, use_sdp=False)
    assert free.witness is not None and free.verdict == "unstable"
    assert not respects_age(list(free.witness.sequence), 1)
    assert proven_growth(mats, list(free.witness.indices)) > 1
    allowed = transitions(delays, 1)
    best = 0.0
    for k in range(1, 9):
        for seq in itertools.product(range(len(mats)), repeat=k):
            if is_closed_walk(seq, allowed):
                P = np.eye(mats[0].shape[0])
                for s in seq:
                    P = mats[s] @ P
                best = max(best, float(np.max(np.abs(np.linalg.eigvals(P)))) ** (1 / k))
    assert 0.9965 < best < 0.9966  # barely above the slowest constant delay, and below one


@pytest.mark.slow
def test_example_verdicts_under_both_models(tmp_path):
    text = EXAMPLE.read_text()
    arbitrary = write(tmp_path, text.replace(", max_increase: 1", ""), "arbitrary.yaml")
    r = invoke("certify", arbitrary, "--no-simulate", "-f", "json")
    res = json.loads(r.stdout)["results"][0]
    assert res["verdict"] == "rejected" and res["delay_model"] == "arbitrary"
    assert not respects_age(res["witness"]["sequence"], 1)
    r = invoke("certify", EXAMPLE, "-f", "json")
    assert r.exit_code == 1
    res = json.loads(r.stdout)["results"][0]
    assert res["verdict"] == "inconclusive" and res["witness"] is None
    age = next(c for c in res["checks"] if c["name"] == "switching")
    assert age["delay_model"] == "age, max increase 1" and 0.9965 < age["lower"] < 1
    sim = next(c for c in res["checks"] if c["name"] == "simulation")
    rows = {row["scenario"]: row for row in sim["scenarios"]}
    assert all(row["growth_per_step"] < 1 for row in rows.values())  # every run shrinks
    assert "random delays (age model, max increase 1)" in rows


def test_margins_search_the_delay_under_the_files_age_model():
    """The time-varying delay margin is searched with the file's max_increase (age signals on a
    smaller range are among those on a larger one), the constant one without it."""
    from auvform.margins import _delay_margins, _Verdicts

    fleet = loads(HEAD + "delay: {min: 1, max: 3, max_increase: 1}\n")
    seen = []

    class Stub:
        def __init__(self, verdict):
            self.verdict = verdict

    def fake(f, _opts):
        seen.append(f.delay)
        return Stub("certified" if f.delay.max <= 5 else "inconclusive")

    out = _delay_margins(
        fleet, _Verdicts(fleet, fake, None, reuse=False, bound=100), (0.2, 0.9, 0.2), 8
    )
    varying, constant = out
    assert varying.max_increase == 1 and varying.largest == 5 and constant.max_increase is None
    assert all(d.max_increase == (1 if d.varying else None) for d in seen)
    from auvform.report.margins import statements

    class M:  # the fields `statements` reads
        delay, gains, T = out, (), 0.2

    lines = statements(M)  # type: ignore[arg-type]
    assert "age model: rising at most 1 per sample" in lines[0]
    assert "age model" not in lines[1]


def test_sweep_candidates_of_an_age_fleet_go_through_certify():
    """The sweep's own switched path rejects with arbitrary-model product witnesses, which the
    age model may not allow: an age-model fleet's candidates are certified by certify."""
    from auvform.sweep import _is_switched

    assert _is_switched(loads(HEAD + "delay: {min: 1, max: 4}\n"))
    assert not _is_switched(loads(HEAD + "delay: {min: 1, max: 4, max_increase: 1}\n"))
    # no effect (at least max − min): the arbitrary model, its fast path
    assert _is_switched(loads(HEAD + "delay: {min: 1, max: 4, max_increase: 3}\n"))


def test_sweep_keeps_the_age_model_of_a_delay_in_seconds(tmp_path):
    p = write(tmp_path, HEAD + "delay: {min_s: 0.2, max_s: 0.8, max_increase: 1}\n")
    grid = ("--alpha", "0.1:0.2:2", "--beta", "0.8:1:2", "--T", "0.2")
    r = invoke("sweep", p, *grid, "--no-certify", "-f", "json")
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["delay"]["max_increase"] == 1 and doc["delay"]["model"] == "age, max increase 1"


def test_large_fleets_reject_only_with_a_witness_the_age_model_allows(monkeypatch):
    """Fleets above 128 followers decide a time-varying delay by one scalar family per K_ii
    under the arbitrary model: its witness rejects an age-model fleet only when it rises by at
    most max_increase per step (cyclically)."""
    import types

    import auvform.large as large
    from auvform.certification.evidence import ModeRef
    from auvform.switching import Witness

    def family(seq):
        refs = tuple(ModeRef("t", d) for d in seq)
        w = Witness(refs, tuple(range(len(seq))), 1.01, 1.005, 1.01)
        return large._VaryingSingletons(False, 1.5, 1.01, 1, w, ("product search",))

    top, a = types.SimpleNamespace(name="t"), types.SimpleNamespace(singleton_values=[1])
    g = types.SimpleNamespace(alpha=0.2, beta=0.9, T=0.2)
    for seq, m, state in (
        ((1, 4, 3), None, "rejected"),
        ((1, 4, 3), 1, "inconclusive"),
        ((1, 2, 3, 4, 3), 1, "rejected"),
    ):
        monkeypatch.setattr(large, "_varying_singletons", lambda *args, s=seq: family(s))
        step = large._varying_delay_step(top, a, g, Delay(1, 4, True, max_increase=m), None, False)
        assert step.state == state, (seq, m)
