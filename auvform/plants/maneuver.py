"""Open-loop maneuvers of one REMUS 100: a rudder or stern-plane step from steady running.

The vehicle starts at 1 m/s, runs ``settle`` seconds at the given shaft speed with the fins at
zero (steady straight running for a stable hull), then the fin steps to the given angle and is
held for ``duration`` seconds. Reported: the means over the last ``window`` seconds of the
speed, yaw rate, pitch and depth rate, and the turning radius U/|r| (docs/remus.md §1.3). The
propeller and fins are set directly (no lag), as in the step tests the parameter sets were
compared with.

Example
-------
>>> from auvform.plants.maneuver import maneuver
>>> r = maneuver("fossen", rpm=1525, rudder=10.0)
>>> round(r.speed, 2), round(r.yaw_rate, 1)
(2.53, 5.9)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvform.plants.remus100 import PlantError, Remus100, params

__all__ = ["ManeuverResult", "maneuver"]


@dataclass(frozen=True)
class ManeuverResult:
    """Steady response to a fin step (SI units, angles in degrees)."""

    params: str
    rpm: float
    rudder: float  # deg
    stern_plane: float  # deg
    duration: float  # s after the step
    speed: float  # m/s
    yaw_rate: float  # deg/s
    turning_radius: float | None  # m, None when not turning
    pitch: float  # deg
    depth_rate: float  # m/s, positive diving
    max_abs_pitch: float  # deg, over the whole run
    stopped: str | None = None

    def as_dict(self) -> dict[str, object]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def maneuver(
    param_set: str,
    rpm: float,
    rudder: float = 0.0,
    stern_plane: float = 0.0,
    duration: float = 60.0,
    settle: float = 60.0,
    h: float = 0.02,
    window: float = 5.0,
) -> ManeuverResult:
    """Simulate the step (RK4, step ``h``) and return the steady response."""
    p = params(param_set)
    if not 0 <= abs(rpm) <= p.n_max:
        raise ValueError(f"--rpm must be within ±{p.n_max:.0f} for the {p.name} set")
    for name, val in (("--rudder", rudder), ("--stern-plane", stern_plane)):
        if abs(math.radians(val)) > p.delta_max + 1e-12:
            raise ValueError(
                f"{name} {val}° is beyond the {p.name} fin limit ±{math.degrees(p.delta_max):.3g}°"
            )
    m = Remus100(p)
    eta = np.zeros((1, 5))
    nu = np.zeros((1, 5))
    nu[0, 0] = 1.0
    n = np.array([float(rpm)])
    steps_settle = round(settle / h)
    steps = steps_settle + round(duration / h)
    keep = max(1, round(window / h))
    rec = np.empty((steps, 5))
    stopped = None

    def f(e: np.ndarray, v: np.ndarray, ds: float, dr: float) -> tuple[np.ndarray, np.ndarray]:
        th = p.thrust(n, m.speed(v))
        return m.eta_dot(e, v), m.nu_dot_actuated(e, v, th, np.array([ds]), np.array([dr]))

    last = steps
    for k in range(steps):
        on = k >= steps_settle
        ds = math.radians(stern_plane) if on else 0.0
        dr = math.radians(rudder) if on else 0.0
        a1, b1 = f(eta, nu, ds, dr)
        a2, b2 = f(eta + h / 2 * a1, nu + h / 2 * b1, ds, dr)
        a3, b3 = f(eta + h / 2 * a2, nu + h / 2 * b2, ds, dr)
        a4, b4 = f(eta + h * a3, nu + h * b3, ds, dr)
        eta = eta + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        nu = nu + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
        if abs(math.cos(eta[0, 3])) < math.sin(math.radians(1.0)) or not np.all(np.isfinite(nu)):
            stopped = str(PlantError("pitch reached ±90°: the Euler-angle kinematics are singular"))
            last = k
            break
        ed = m.eta_dot(eta, nu)
        rec[k] = (m.speed(nu)[0], nu[0, 4], eta[0, 3], ed[0, 2], 0.0)
    tail = rec[max(0, last - keep) : last]
    U, r, th, zd = (float(x) for x in tail[:, :4].mean(axis=0))
    radius = U / abs(r) if abs(r) > 1e-4 else None
    return ManeuverResult(
        params=p.name,
        rpm=float(rpm),
        rudder=float(rudder),
        stern_plane=float(stern_plane),
        duration=float(duration),
        speed=U,
        yaw_rate=math.degrees(r),
        turning_radius=radius,
        pitch=math.degrees(th),
        depth_rate=zd,
        max_abs_pitch=float(np.degrees(np.abs(rec[:last, 2]).max())),
        stopped=stopped,
    )
