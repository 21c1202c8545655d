"""Figures (issue 26): the certified bound drawn where it holds, axes fitted to the data, empty
panels left out, every mark in a legend, delays in seconds where the file gave seconds."""

from __future__ import annotations

import numpy as np
import pytest

from auvform.certification import CertifyOptions, certify
from auvform.config import load
from auvform.plot import _fitted, _varies, constant_velocity_steps, error_bound, plot_simulation
from auvform.simulate import simulate, spec_from_fleet

from .conftest import CONFIGS

EX1 = CONFIGS / "paper-example-1.yaml"


@pytest.fixture(scope="module")
def ex1_run():
    fleet = load(EX1)
    r = simulate(fleet, spec_from_fleet(fleet, duration=150))
    v = certify(fleet, CertifyOptions(simulate=False))
    assert v.verdict == "certified" and v.kappa is not None and v.gamma is not None
    return fleet, r, (v.kappa, v.gamma)


def test_the_drawn_bound_lies_above_every_plotted_error(ex1_run):
    _, r, bound = ex1_run
    curve, label = error_bound(r, bound, delay=False)
    assert curve is not None and "κγᵏ‖z(0)‖" in label
    k = curve.size
    # paper-2d: the leader runs straight (constant velocity) for its first 100 s
    assert k - 1 == constant_velocity_steps(r) == round(100 / r.T)
    assert np.all(r.follower_error[:k].max(axis=1) <= curve * (1 + 1e-9))
    # the line drawn before (ρᵏ from the largest initial error) is crossed by a vehicle: it read
    # as a violated certificate; the bound needs κ and the whole initial state
    old = r.follower_error[0].max() * bound[1] ** np.arange(k)
    assert np.any(r.follower_error[:k].max(axis=1) > old)


def test_no_bound_where_the_certificate_says_nothing(ex1_run):
    _, r, bound = ex1_run
    assert error_bound(r, None, delay=False)[0] is None
    curve, why = error_bound(r, bound, delay=True)
    assert curve is None and "lifted" in why
    fleet = load(CONFIGS / "paper-example-3.yaml")  # a helix: the leader accelerates at once
    r3 = simulate(fleet, spec_from_fleet(fleet, duration=5))
    assert constant_velocity_steps(r3) == 0


def test_axes_fit_the_data_and_constant_channels_are_left_out(ex1_run, tmp_path):
    _, r, bound = ex1_run
    pts = np.concatenate([r.leader[:, :2], r.followers[:, :, :2].reshape(-1, 2)])
    lo, hi = _fitted(pts)
    span = pts.max(axis=0) - pts.min(axis=0)
    assert np.all(lo >= pts.min(axis=0) - 0.051 * span) and np.all(
        hi <= pts.max(axis=0) + 0.051 * span
    )
    assert not _varies(r.followers[:, :, 2], r.leader[:, 2])  # z of a 2-D path
    assert _varies(r.followers[:, :, 0])
    written = plot_simulation(r, tmp_path, bound, "ex1")
    svg = (tmp_path / "positions.svg").read_text()
    assert "z (m)" not in svg and "x (m)" in svg and "constant, not shown" in svg
    errors = (tmp_path / "errors.svg").read_text()
    assert "certified bound" in errors and "tolerance" in errors
    trajectory = (tmp_path / "trajectory.svg").read_text()
    assert "positions at t = " in trajectory  # the grey dots, explained
    assert {p.name for p in written} >= {"errors.png", "positions.png", "trajectory.png"}


def test_delays_in_seconds_label_the_schedule(tmp_path, write):
    text = (CONFIGS / "paper-example-3.yaml").read_text()
    text = text.replace("delay: {min: 1, max: 4, varying: true}", "delay: {min_s: 0.2, max_s: 0.8}")
    fleet = load(write(text))
    r = simulate(fleet, spec_from_fleet(fleet, duration=20))
    plot_simulation(r, tmp_path, None, "s", delay=True, delay_in_seconds=True)
    svg = (tmp_path / "schedule.svg").read_text()
    assert "4 (0.8 s)" in svg and "samples (seconds)" in svg
