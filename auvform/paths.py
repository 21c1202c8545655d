"""Leader paths: position and velocity of AUV_0 in the earth-fixed frame, z up.

* ``paper-2d`` (Examples 1–2): straight, two half-circles of radius 25, straight, as in the paper
  but with the arcs lasting 25π ≈ 78.54 s (not 78.4 s) and a continuous last segment
  x = 110 + (t − t₂), where the paper prints x = 110 + t (design notes §6).
* ``paper-3d`` (Example 3): the helix x = 100 cos(πt/500), y = 100 sin(πt/500), z = 0.111 t.
* ``line``: constant velocity from a start point (the leader of (8)).
* ``waypoints``: straight legs between points at a constant speed.

Example
-------
>>> from auvform.paths import leader_path
>>> p = leader_path("paper-2d")
>>> pos, vel = p.sample([0.0, 100.0])
>>> pos[1].round(6).tolist(), round(p.duration, 2)
([110.0, 10.0, 0.0], 359.08)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

PathFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""A path: sample times → (positions, velocities), each (len(t), 3)."""

__all__ = ["PATHS", "LeaderPath", "leader_path"]

PATHS = ("paper-2d", "paper-3d", "line", "waypoints")


@dataclass(frozen=True, eq=False)
class LeaderPath:
    """A leader path: ``sample(t)`` returns positions and velocities, shape (len(t), 3)."""

    name: str
    duration: float
    dims: int  # 2 for planar paths, 3 otherwise
    _fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        return self._fn(tt)

    def angles(self, t: ArrayLike) -> np.ndarray:
        """Pitch θ and heading ψ (unwrapped) from the velocity direction, shape (len(t), 2)."""
        _, v = self.sample(t)
        horiz = np.hypot(v[:, 0], v[:, 1])
        theta = np.arctan2(v[:, 2], horiz)
        psi = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
        return np.stack([theta, psi], axis=1)


def _paper_2d(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r = 25.0
    t1 = 100.0
    t2 = t1 + math.pi * r
    t3 = t2 + math.pi * r
    pos = np.zeros((t.size, 3))
    vel = np.zeros((t.size, 3))
    s0 = t < t1
    pos[s0, 0], pos[s0, 1] = 10.0 + t[s0], 10.0
    vel[s0, 0] = 1.0
    s1 = (t >= t1) & (t < t2)
    a = math.pi - (t[s1] - t1) / r
    pos[s1, 0], pos[s1, 1] = 110.0 + r * np.sin(a), 35.0 + r * np.cos(a)
    vel[s1, 0], vel[s1, 1] = -np.cos(a), np.sin(a)
    s2 = (t >= t2) & (t < t3)
    b = math.pi + (t[s2] - t2) / r
    pos[s2, 0], pos[s2, 1] = 110.0 + r * np.sin(b), 85.0 + r * np.cos(b)
    vel[s2, 0], vel[s2, 1] = np.cos(b), -np.sin(b)
    s3 = t >= t3
    pos[s3, 0], pos[s3, 1] = 110.0 + (t[s3] - t3), 110.0
    vel[s3, 0] = 1.0
    return pos, vel


def _paper_3d(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    w = math.pi / 500.0
    pos = np.stack([100 * np.cos(w * t), 100 * np.sin(w * t), 0.111 * t], axis=1)
    vel = np.stack(
        [-100 * w * np.sin(w * t), 100 * w * np.cos(w * t), np.full_like(t, 0.111)], axis=1
    )
    return pos, vel


def _line(start: Sequence[float], velocity: Sequence[float]) -> PathFn:
    p0 = np.zeros(3)
    p0[: len(start)] = start
    v0 = np.zeros(3)
    v0[: len(velocity)] = velocity

    def fn(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return p0 + t[:, None] * v0, np.broadcast_to(v0, (t.size, 3)).copy()

    return fn


def _waypoints(points: Sequence[Sequence[float]], speed: float) -> tuple[PathFn, float]:
    P = np.zeros((len(points), 3))
    for i, p in enumerate(points):
        P[i, : len(p)] = p
    legs = np.diff(P, axis=0)
    lengths = np.linalg.norm(legs, axis=1)
    keep = lengths > 0
    legs, lengths, starts = legs[keep], lengths[keep], P[:-1][keep]
    times = np.concatenate([[0.0], np.cumsum(lengths / speed)])

    def fn(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if legs.shape[0] == 0:
            return np.broadcast_to(P[0], (t.size, 3)).copy(), np.zeros((t.size, 3))
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, legs.shape[0] - 1)
        u = legs[i] / lengths[i, None]
        tau = np.clip(t - times[i], 0.0, lengths[i] / speed)
        pos = starts[i] + u * (tau * speed)[:, None]
        vel = u * speed
        vel[t >= times[-1]] = 0.0
        return pos, vel

    return fn, float(times[-1])


def leader_path(
    name: str,
    *,
    speed: float = 1.0,
    waypoints: Sequence[Sequence[float]] | None = None,
    start: Sequence[float] = (0.0, 0.0, 0.0),
    heading: float = 0.0,
    duration: float | None = None,
) -> LeaderPath:
    """Build a named leader path (see the module docstring)."""
    if name == "paper-2d":
        return LeaderPath(name, duration or 100.0 + 50.0 * math.pi + 102.0, 2, _paper_2d)
    if name == "paper-3d":
        return LeaderPath(name, duration or 1040.0, 3, _paper_3d)
    if name == "line":
        v = (speed * math.cos(heading), speed * math.sin(heading), 0.0)
        return LeaderPath(name, duration or 300.0, 2, _line(start, v))
    if name == "waypoints":
        if not waypoints or len(waypoints) < 2:
            raise ValueError("waypoints needs at least two points")
        fn, total = _waypoints(waypoints, speed)
        dims = 3 if any(len(p) > 2 and p[2] != 0 for p in waypoints) else 2
        return LeaderPath(name, duration or total, dims, fn)
    raise ValueError(f"unknown path {name!r} (known: {', '.join(PATHS)})")
