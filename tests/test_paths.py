"""Leader paths of the paper (design notes §6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvform.paths import leader_path


def test_paper_2d_is_continuous_with_unit_speed():
    p = leader_path("paper-2d")
    t = np.linspace(0, p.duration, 20001)
    pos, vel = p.sample(t)
    step = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert step.max() < 1.01 * (t[1] - t[0])  # no jump (the paper's printed x = 110 + t jumps)
    np.testing.assert_allclose(np.linalg.norm(vel, axis=1), 1.0, atol=1e-12)
    # velocity is the derivative of position
    np.testing.assert_allclose(np.gradient(pos[:, 0], t)[1:-1], vel[1:-1, 0], atol=2e-3)
    assert abs(p.duration - (100 + 50 * math.pi + 102)) < 1e-9
    end, _ = p.sample([p.duration])
    assert end[0, 1] == pytest.approx(110.0)


def test_paper_3d_helix():
    p = leader_path("paper-3d")
    pos, vel = p.sample([0.0, 500.0, 1040.0])
    np.testing.assert_allclose(pos[1], [-100, 0, 55.5], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(vel[:, :2], axis=1), 100 * math.pi / 500, rtol=1e-12)
    ang = p.angles(np.linspace(0, 1040, 1000))
    assert np.all(np.diff(ang[:, 1]) > 0)  # heading unwrapped, turning left steadily


def test_waypoints_and_line():
    p = leader_path("waypoints", waypoints=[[0, 0], [10, 0], [10, 10]], speed=2.0)
    assert p.duration == pytest.approx(10.0)
    pos, vel = p.sample([2.5, 7.5])
    np.testing.assert_allclose(pos[:, :2], [[5, 0], [10, 5]])
    np.testing.assert_allclose(vel[:, :2], [[2, 0], [0, 2]])
    line = leader_path("line", speed=0.5, heading=math.pi / 2)
    pos, _ = line.sample([10.0])
    np.testing.assert_allclose(pos[0], [0, 5, 0], atol=1e-12)
    with pytest.raises(ValueError):
        leader_path("spiral")
