"""`auvform margins`: the searches, the closed-form box proof against ρ(P), and the command."""

from __future__ import annotations

import io
import json
import types

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rich.console import Console
from typer.testing import CliRunner

from auvform.cli import app
from auvform.config import Delay, load
from auvform.margins import _search_int, margins, theorem1_box_holds
from auvform.report.margins import margins_to_dict, render_margins
from auvform.spectra import closed_loop_matrix, spectral_radius

from .conftest import CONFIGS, topologies

EX1 = CONFIGS / "paper-example-1.yaml"


@given(st.integers(0, 60), st.integers(0, 10), st.integers(0, 60))
def test_search_int_finds_a_monotone_threshold(threshold, start, limit):
    limit = max(limit, start)
    calls = []

    def ok(n):
        calls.append(n)
        return n <= threshold

    good, bad = _search_int(ok, start, limit)
    if threshold < start:
        assert good is None and bad == start
    else:
        assert good == min(threshold, limit)
        assert bad == (threshold + 1 if threshold < limit else None)
    assert len(calls) <= 2 * (limit - start).bit_length() + 3


def _box_points(a, b, t, n=4):
    grid = [np.linspace(lo, hi, n) for lo, hi in (a, b, t)]
    pts = [(x, y, z) for x in grid[0] for y in grid[1] for z in grid[2]]
    t_star = min(max(b[1] / a[0], t[0]), t[1])
    return [*pts, (a[0], b[1], t_star), (a[1], b[0], t[1])]


@given(
    topologies(n_min=1, n_max=5, directed=False, reachable=True),
    st.floats(0.02, 1.0),
    st.floats(0.05, 2.0),
    st.floats(0.02, 0.6),
    st.floats(0.0, 0.6),
)
def test_theorem1_box_against_the_spectral_radius(top, alpha, beta, T, delta):
    lam = np.linalg.eigvalsh(top.M)
    box = [(x * (1 - delta), x * (1 + delta)) for x in (alpha, beta, T)]
    rhos = [spectral_radius(closed_loop_matrix(top.M, *p)) for p in _box_points(*box)]
    if theorem1_box_holds(float(lam.min()), float(lam.max()), *box):
        assert max(rhos) < 1 + 1e-9  # every point of the box sampled, worst points included
    else:
        assert max(rhos) > 1 - 1e-6  # exact: the worst point named in the proof is unstable


def _fake_certify(theta, d_star, base):
    """Certified iff every gain is within θ (relative) of the base and d_max <= d_star."""

    def certify(fleet, options=None):
        g = fleet.gains
        rel = max(abs(g.alpha / base[0] - 1), abs(g.beta / base[1] - 1), abs(g.T / base[2] - 1))
        d = fleet.delay.max if fleet.delay is not None else 0
        ok = rel <= theta + 1e-12 and d <= d_star
        return types.SimpleNamespace(verdict="certified" if ok else "rejected")

    return certify


@given(st.floats(0.0, 0.95), st.integers(0, 12))
def test_margins_bracket_the_true_margin(theta, d_star):
    fleet = load(EX1)
    base = (fleet.gains.alpha, fleet.gains.beta, fleet.gains.T)
    m = margins(fleet, steps=6, max_delay=10, certify=_fake_certify(theta, d_star, base))
    for g in m.gains:
        assert g.delta <= theta + 1e-12  # never claims more than holds
        if g.failed_delta is not None:
            assert g.failed_delta > theta and g.failed_delta - g.delta <= 0.5 / 2**6
        else:
            assert g.delta == 0.9  # the cap
    for d in m.delay:
        assert d.largest == min(d_star, 10) and d.d_min == 0


@pytest.mark.slow
def test_margins_command_example_1():
    r = CliRunner().invoke(
        app, ["margins", str(EX1), "--steps", "0", "--max-delay", "1", "-f", "json"]
    )
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["verdict"] == "certified"
    joint = next(g for g in doc["gains"] if g["name"] == "joint")
    assert 0 < joint["delta"] < 0.9 and joint["failed_verdict"] in ("rejected", "inconclusive")
    assert joint["whole_box_proven"] is True  # one undirected topology, no delay
    assert "Not proven" in doc["proven"]
    assert any("certified at all 8 corners" in s for s in doc["statements"])


def test_margins_text_names_method_and_limits():
    fleet = load(EX1)
    base = (fleet.gains.alpha, fleet.gains.beta, fleet.gains.T)
    m = margins(fleet, steps=2, max_delay=3, certify=_fake_certify(0.2, 2, base))
    buf = io.StringIO()
    render_margins(m, Console(file=buf, width=200))
    text = buf.getvalue()
    # the largest delay also in seconds: 2 samples of T = 0.2 s cover delays up to 0.4 s
    assert (
        "delay (time-varying) in [0, 2] samples (delays of 0–0.4 s at T = 0.2 s): certified" in text
    )
    assert "d_max = 3: rejected" in text
    doc = margins_to_dict(m)
    assert [(d["d_min_s"], d["largest_s"]) for d in doc["delay"]] == [(0.0, 0.4), (0.0, 0.4)]
    assert "method (gains): doubling" in text and "Not proven" in text


# ------------------------------------------------------------------ issue 26: margins in seconds


def test_empty_and_single_delay_ranges_are_worded_as_such():
    fleet = load(EX1)
    base = (fleet.gains.alpha, fleet.gains.beta, fleet.gains.T)
    m = margins(fleet, steps=0, max_delay=3, certify=_fake_certify(0.1, 0, base))
    text = "\n".join(margins_to_dict(m)["statements"])
    assert (
        "delay (time-varying): certified only without delay (d_max = 0); d_max = 1: rejected"
        in text
    )
    assert "[0, 0]" not in text and "0–0 s" not in text


def _small_delay_fleet(top, d_max):
    from auvform.config import Delay, FleetConfig, Gains

    return FleetConfig(
        path="t.yaml", name="t", followers=top.n, topologies=(top,),
        gains=Gains(0.1, 0.5, 0.2), delay=Delay(0, d_max, True),
    )  # fmt: skip


@pytest.mark.slow
@given(topologies(n_min=1, n_max=2, reachable=True), st.integers(1, 2))
def test_reused_certificates_never_certify_what_certify_rejects(top, d_max):
    """The quick path (certificates reused across points, block SDPs) against certify on small
    fleets: a point it certifies is never one certify rejects (a proven growth), and at the
    file's gains its verdict is certify's whenever it proves nothing itself."""
    from auvform.certification import CertifyOptions, certify

    fleet = _small_delay_fleet(top, d_max)
    m = margins(fleet, steps=1, max_delay=d_max + 1)
    quick = {p.how for p in m.points}
    assert quick <= {"reused", "solved", "lyapunov", "certify", "search"}
    for p in m.points:
        if p.verdict == "certified" and p.how != "certify":
            delay = None if p.delay is None else Delay(*p.delay)
            r = certify(fleet.with_gains(p.alpha, p.beta, p.T).with_delay(delay),
                        CertifyOptions(simulate=False))  # fmt: skip
            assert r.verdict != "rejected", p
    if m.points[0].how == "search":
        pytest.fail("the file's own gains must end in certify when nothing proves them")


@pytest.mark.slow
def test_quick_margins_state_what_certify_states_on_example_1():
    fleet = load(EX1)
    quick = margins(fleet, steps=1, max_delay=1)
    slow = margins(fleet, steps=1, max_delay=1, reuse=False)
    assert margins_to_dict(quick)["statements"] == margins_to_dict(slow)["statements"]
    assert quick.certify_calls < slow.certify_calls == len(slow.points)
    assert {p.how for p in slow.points} == {"certify"}


def test_margins_plot_draws_the_bars_and_points(tmp_path):
    out = tmp_path / "figs"
    r = CliRunner().invoke(
        app, ["margins", str(EX1), "--steps", "0", "--max-delay", "1", "--plot", str(out)]
    )
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in out.iterdir()) == ["margins.png", "margins.svg"]
    svg = (out / "margins.svg").read_text()
    for label in ("certified range", "point certified", "delay search limit", "α alone"):
        assert label in svg
