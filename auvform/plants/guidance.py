"""Guidance and autopilots for the underactuated REMUS 100, and the fleet simulated through them.

The paper's controller (9)/(17) runs at period T on the vehicles' sampled (and delayed) states,
exactly as on the double integrator, and gives each follower the acceleration u_i(k). A torpedo
cannot take an acceleration (it has a propeller, a rudder and stern planes), so u_i(k) becomes
the velocity reference of the next sample, the step of the paper's model (7):

    v_ref,i(k) = v_i(k) + T u_i(k)          (velocity-vector guidance, docs/remus.md §2)

and three autopilots make the vehicle's velocity follow it with the real actuators only:
surge speed U_d = |v_ref| on the propeller, course χ_d = atan2(v_ref,y, v_ref,x) (heading
ψ_d = χ_d − β, β the sideslip) on the rudder, flight-path angle from the vertical rate
ż_d = v_ref,z on the stern planes (with an integral trim for net buoyancy). The fins and the
propeller saturate and lag. Fed back through the sampled states, the vehicle's shortfall
ε(k) = (vehicle at k+1) − (step of (7) from its state at k) is a disturbance of the paper's
error system: z(k+1) = P z(k) + w(k) (docs/remus.md §3, `auvform.plants.bridge`).

Every array carries all vehicles of all runs in one batch: (R·n, ·) rows, one RK4 step for the
whole batch (docs/remus.md §4).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvform import progress
from auvform.config import FleetConfig
from auvform.plants.remus100 import _COS_LIMIT, PlantError, PresteroHull, Remus100, RemusParams
from auvform.plants.remus100 import params as load_params
from auvform.simulate import DIVERGED, SimulationResult, SimulationSpec, build_result, prepare

__all__ = ["Autopilot", "GuidedFleet", "batched_consensus", "rpm_for_speed", "simulate_guided"]

FLIP3 = np.array([1.0, 1.0, -1.0])  # paper channels (z up) <-> NED (z down)


@dataclass(frozen=True)
class Autopilot:
    """Gains of the three loops (docs/remus.md §2); natural frequencies in rad/s."""

    k_heading: float = 0.5  # 1/s: yaw-rate reference per radian of heading error
    r_max: float = math.radians(5.0)  # largest yaw-rate reference
    k_rate: float = 6.0  # 1/s: yaw-rate loop
    w_pitch: float = 1.0
    z_pitch: float = 0.9
    k_speed: float = 1.0  # 1/s: surge loop (commanded acceleration per m/s of speed error)
    k_trim: float = 0.2  # rad of pitch trim per metre of vertical-rate error
    trim_max: float = math.radians(15.0)
    gamma_max: float = math.radians(20.0)  # steepest commanded flight path
    u_start: float = 0.5  # m/s: below it the vehicle is starting up (see `GuidedFleet`)
    speed_floor: float = 0.8  # m/s: the slowest speed commanded after start-up
    floor_fraction: float = 0.8  # … or this fraction of the leader's speed, if less
    speed_min: float = 0.3  # m/s: never slower than this after start-up (fins need flow)
    horizon: float = 0.5  # s: v_ref = v + max(T, horizon)·u, the lead over the inner loops' lag
    crab_max: float = 0.7  # largest commanded course off the leader's course


def rpm_for_speed(p: RemusParams, model: Remus100, speed: np.ndarray) -> np.ndarray:
    """Shaft speed (rpm) whose thrust balances the straight-running drag at ``speed``."""
    s = np.asarray(speed, dtype=float)
    drag = model.straight_drag(s)
    h = p.hull
    if isinstance(h, PresteroHull):
        return np.asarray(1500.0 * np.sqrt(np.maximum(drag, 0.0) / 3.86))
    a = (1 - h.prop_t) * p.rho * h.prop_D**4 * h.KT_0
    b = (1 - h.prop_t) * p.rho * h.prop_D**4 * (h.KT_max - h.KT_0) / h.Ja_max * 0.944 * s / h.prop_D
    nr = (-b + np.sqrt(b * b + 4 * a * np.maximum(drag, 0.0))) / (2 * a)
    return np.asarray(60.0 * nr)


def rpm_for_thrust(p: RemusParams, thrust: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Shaft speed (rpm) giving ``thrust`` (N) at vehicle ``speed`` (the inverse of `thrust`)."""
    T = np.asarray(thrust, dtype=float)
    h = p.hull
    if isinstance(h, PresteroHull):
        return np.asarray(1500.0 * np.sign(T) * np.sqrt(np.abs(T) / 3.86))
    k = (1 - h.prop_t) * p.rho * h.prop_D**4
    a = k * h.KT_0
    b = k * (h.KT_max - h.KT_0) / h.Ja_max * 0.944 * np.asarray(speed) / h.prop_D
    fwd = (-b + np.sqrt(b * b + 4 * a * np.maximum(T, 0.0))) / (2 * a)
    rev = -np.sqrt(np.maximum(-T, 0.0) / a)
    return np.asarray(60.0 * np.where(T >= 0, fwd, rev))


def _clip(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return np.asarray(np.minimum(np.maximum(x, lo), hi))


def _ssa(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


class GuidedFleet:
    """The vehicles of every run as one batch: state (N, 17) = η, ν (6-DOF, roll included),
    [n, δ_s, δ_r], [θ_trim, –].

    Start-up: a vehicle slower than ``u_start`` (a follower starting at rest) is commanded at
    least the cruise speed and its trim integrator is frozen, so it first gathers the flow its
    fins need; the fins act from the start but deliver little until then.
    """

    def __init__(self, p: RemusParams, ap: Autopilot, fin_lag: float | None = None) -> None:
        self.p = p
        self.model = Remus100(p)
        self.ap = ap
        self.fin_lag = p.fin_lag if fin_lag is None else fin_lag
        self.fin_rate = p.fin_rate
        self.prop_lag = p.prop_lag
        self.u_hi = 0.95 * p.top_speed

    def initial(self, x: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """At rest at positions x (paper channels, z up), pointing along ``heading``."""
        N = x.shape[0]
        s = np.zeros((N, 17))
        s[:, 0:3] = x[:, :3] * FLIP3
        s[:, 5] = heading
        return s

    def measure(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities in the paper's channels (z up), (N, 3) each."""
        v = self.model.eta_dot(s[:, 0:6], s[:, 6:12])
        return s[:, 0:3] * FLIP3, v[:, 0:3] * FLIP3

    def reference_parts(self, vref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Commanded speed and course of a reference (held over the period: computed once)."""
        ap = self.ap
        return (
            _clip(np.sqrt((vref * vref).sum(axis=1)), ap.speed_min, self.u_hi),
            np.arctan2(vref[:, 1], vref[:, 0]),
        )

    def commands(
        self,
        s: np.ndarray,
        vref: np.ndarray,
        hull: np.ndarray | None = None,
        ref: tuple[np.ndarray, np.ndarray] | None = None,
        rates: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[np.ndarray, ...]:
        """(n_cmd, δs_cmd, δr_cmd, θ̇_trim, U_d, χ_d, ż_d) for the NED velocity reference.

        ``hull`` (h(η, ν)) and ``rates`` (η̇ and the speed |ν₁|) may pass what the caller has."""
        p, ap, model = self.p, self.ap, self.model
        eta, nu = s[:, 0:6], s[:, 6:12]
        th, psi = eta[:, 4], eta[:, 5]
        u, v, q, r = nu[:, 0], nu[:, 1], nu[:, 4], nu[:, 5]
        ed, U = (model.eta_dot(eta, nu), model.speed(nu)) if rates is None else rates
        starting = U < ap.u_start
        Ud, chi_d = self.reference_parts(vref) if ref is None else ref
        Ud = np.where(starting, np.maximum(Ud, 1.0), Ud)
        # surge: computed thrust = drag at U + M₁₁ k_speed (U_d − U), then the shaft speed for it
        drag = model.straight_drag(U)
        n_cmd = rpm_for_thrust(p, drag + model.M[0, 0] * ap.k_speed * (Ud - U), U)
        n_cmd = _clip(n_cmd, -p.n_max, p.n_max)
        beta = np.arctan2(v, np.maximum(u, 1e-3))
        e_psi = _ssa(psi - (chi_d - beta))
        zd = vref[:, 2]
        sg = _clip(zd / np.maximum(U, ap.u_start), -math.sin(ap.gamma_max), math.sin(ap.gamma_max))
        trim = s[:, 15]
        th_d = -np.arcsin(sg) + trim
        e_th = th - th_d
        if hull is None:
            hull = model.hull_forces(eta, nu)
        g = model.fin_gains(nu, floor=p.u_min)
        M = model.M
        r_d = _clip(-ap.k_heading * e_psi, -ap.r_max, ap.r_max)
        rdot = ap.k_rate * (r_d - r)
        qdot = -(ap.w_pitch**2) * e_th - 2 * ap.z_pitch * ap.w_pitch * q
        dr = (M[5, 5] * rdot - hull[:, 5]) / g[:, 3]
        ds = (M[4, 4] * qdot - hull[:, 4]) / g[:, 2]
        dm = p.delta_max
        dr = _clip(dr, -dm, dm)
        ds = _clip(ds, -dm, dm)
        trim_rate = np.where(starting, 0.0, ap.k_trim * (ed[:, 2] - zd))
        trim_rate = np.where(
            ((trim >= ap.trim_max) & (trim_rate > 0)) | ((trim <= -ap.trim_max) & (trim_rate < 0)),
            0.0,
            trim_rate,
        )
        return n_cmd, ds, dr, trim_rate, Ud, chi_d, zd

    def derivative(
        self, s: np.ndarray, vref: np.ndarray, ref: tuple[np.ndarray, np.ndarray] | None = None
    ) -> np.ndarray:
        return self.derivative_and_commands(s, vref, ref)[0]

    def derivative_and_commands(
        self, s: np.ndarray, vref: np.ndarray, ref: tuple[np.ndarray, np.ndarray] | None = None
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The state's derivative and the autopilots' commands (`commands`) behind it."""
        eta, nu = s[:, 0:6], s[:, 6:12]
        model = self.model
        trig = model.trig(eta)
        hull = model.hull_forces(eta, nu, trig)
        out = np.empty_like(s)
        ed = out[:, 0:6]
        ed[...] = model.eta_dot(eta, nu, trig)
        U = model.speed(nu)
        cmd = self.commands(s, vref, hull, ref, (ed, U))
        n_cmd, ds_c, dr_c, trim_rate = cmd[:4]
        n, ds, dr = s[:, 12], s[:, 13], s[:, 14]
        out[:, 6:12] = model.nu_dot_actuated(eta, nu, n, ds, dr, hull, U)
        out[:, 12] = (n_cmd - n) / self.prop_lag if self.prop_lag > 0 else 0.0
        if self.fin_lag > 0:  # the servo: first-order lag, rate limited
            fr = self.fin_rate
            out[:, 13] = _clip((ds_c - ds) / self.fin_lag, -fr, fr)
            out[:, 14] = _clip((dr_c - dr) / self.fin_lag, -fr, fr)
        else:
            out[:, 13:15] = 0.0
        out[:, 15] = trim_rate
        out[:, 16] = 0.0
        return out, cmd

    def step(
        self, s: np.ndarray, vref: np.ndarray, h: float, first: np.ndarray | None = None
    ) -> np.ndarray:
        """One RK4 step; ``first`` may pass the derivative at ``s`` (when both lags are > 0)."""
        if self.fin_lag <= 0:  # instantaneous fins: the state holds the current command
            _, ds_c, dr_c, *_ = self.commands(s, vref)
            s = s.copy()
            s[:, 13], s[:, 14] = ds_c, dr_c
        if self.prop_lag <= 0:
            s = s.copy()
            s[:, 12] = self.commands(s, vref)[0]
        ref = self.reference_parts(vref)
        reuse = first is not None and self.fin_lag > 0 and self.prop_lag > 0
        k1 = first if reuse and first is not None else self.derivative(s, vref, ref)
        k2 = self.derivative(s + 0.5 * h * k1, vref, ref)
        k3 = self.derivative(s + 0.5 * h * k2, vref, ref)
        k4 = self.derivative(s + h * k3, vref, ref)
        out = s + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        if np.any(np.abs(np.cos(out[:, 4])) < _COS_LIMIT):
            raise PlantError("pitch reached ±90°: the Euler-angle kinematics J(η) are singular")
        return np.asarray(out)


def shape_reference(vraw: np.ndarray, v0: np.ndarray, ap: Autopilot, u_hi: float) -> np.ndarray:
    """What a torpedo can be asked for: forward along the leader's course, bounded crab angle.

    ``vraw`` (R, n, 3) is v + T_h u in paper channels, ``v0`` (R, 3) the leader's (delayed)
    velocity. With ĉ the leader's horizontal course and ĉ⊥ its normal, the along-course part is
    clipped to [max(min(speed_floor, floor_fraction·|v₀|), speed_min), u_hi] and the cross part
    to ±tan(crab_max) times it: a follower ahead of its slot slows down instead of turning round,
    and one beside it closes at most at crab_max (docs/remus.md §2). The vertical part is kept.
    """
    c = v0[:, None, :2]
    norm = np.sqrt((c * c).sum(axis=2, keepdims=True))
    c = np.where(norm > 1e-6, c / np.maximum(norm, 1e-12), np.array([1.0, 0.0]))
    cp = np.concatenate([-c[..., 1:2], c[..., 0:1]], axis=2)
    along = (vraw[..., :2] * c).sum(axis=2)
    cross = (vraw[..., :2] * cp).sum(axis=2)
    lead = norm[..., 0]  # the leader's horizontal speed, (R, 1)
    floor = np.maximum(np.minimum(ap.speed_floor, ap.floor_fraction * lead), ap.speed_min)
    along = np.clip(along, floor, u_hi)
    lim = math.tan(ap.crab_max) * along
    cross = np.clip(cross, -lim, lim)
    out = np.empty_like(vraw)
    out[..., :2] = along[..., None] * c + cross[..., None] * cp
    out[..., 2] = vraw[..., 2]
    return out


def batched_consensus(
    links: np.ndarray,
    adj: np.ndarray,
    alpha: float,
    beta: float,
    T: float,
    x: np.ndarray,
    v: np.ndarray,
    xd: np.ndarray,
    vd: np.ndarray,
    x0d: np.ndarray,
    v0d: np.ndarray,
    d: np.ndarray,
) -> np.ndarray:
    """Controller (17) ((9) when d = 0) for R runs at once.

    ``links`` (R, n) and ``adj`` (R, n, n) are each run's current topology, ``x``/``v`` (R, n, c)
    the followers' shifted states x̃ = x − Δ at k, ``xd``/``vd`` at k − d, ``x0d``/``v0d`` (R, c)
    the leader's at k − d, ``d`` (R,) the delays. Equal to `auvform.control.consensus_input`
    run by run (tested).
    """
    b = links[:, :, None]
    deg = adj.sum(axis=2)[:, :, None]
    u = alpha * b * (x0d[:, None, :] - x) + beta * b * (v0d[:, None, :] - v)
    u += alpha * (np.einsum("rij,rjc->ric", adj, xd) - deg * x)
    u += beta * (np.einsum("rij,rjc->ric", adj, vd) - deg * v)
    u += (alpha * T * d)[:, None, None] * (b + deg) * vd
    return np.asarray(u)


@dataclass(frozen=True)
class Disturbances:
    """Ocean current and acoustic packet loss (docs/remus.md §5).

    ``current``: the mean earth-fixed current (paper channels: x, y, z up) in m/s. With
    ``current_walk`` = σ > 0 the current varies about it as a first-order Gauss–Markov process
    with a saturation (Fossen 2021, §10.3): ẋ = −x/τ + σ w per component (w white noise,
    τ = ``current_tau``), sampled exactly at the period T,

        x(k+1) = e^(−T/τ) x(k) + σ √(τ (1 − e^(−2T/τ)) / 2) ξ(k),      ξ ~ N(0, 1),

    and the current mean + x limited to ``current_max`` in horizontal speed (the state scaled
    back onto the limit, as a saturating integrator does) and in |vertical part|. The varying
    part is horizontal unless ``current_vertical``. Its stationary standard deviation is
    σ √(τ/2) per component. ``packet_loss``: probability that a link (leader or neighbour to a
    follower) drops a sample, the receiver then holding the last value it received.
    """

    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    current_walk: float = 0.0
    current_tau: float = 300.0
    current_max: float | None = None  # default: the mean's speed + 3 stationary deviations
    current_vertical: bool = False
    packet_loss: float = 0.0

    @property
    def active(self) -> bool:
        return any(self.current) or self.current_walk > 0 or self.packet_loss > 0

    @property
    def limit(self) -> float:
        """The saturation of the current's speed (m/s)."""
        if self.current_max is not None:
            return self.current_max
        mean = math.hypot(self.current[0], self.current[1])
        return min(5.0, mean + 3 * self.current_walk * math.sqrt(self.current_tau / 2))


def disturbances_from(sim: dict[str, Any] | None) -> Disturbances:
    """The ``current*`` and ``packet_loss`` keys of a ``simulation`` section, read defensively:
    ValueError naming the key on a bad value."""
    sim = sim or {}
    cur = sim.get("current", (0.0, 0.0, 0.0))
    if (
        not isinstance(cur, (list, tuple))
        or not 2 <= len(cur) <= 3
        or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in cur)
        or not all(math.isfinite(float(c)) and abs(float(c)) <= 5.0 for c in cur)
    ):
        raise ValueError(
            f"simulation.current: expected [vx, vy] or [vx, vy, vz] in m/s, got {cur!r}"
        )
    c3 = tuple(float(c) for c in cur) + (0.0,) * (3 - len(cur))

    def number(key: str, default: float, lo: float, hi: float, open_lo: bool = False) -> float:
        v = sim.get(key, default)
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(float(v))
            or not (lo < v <= hi if open_lo else lo <= v <= hi)
        ):
            side = "(" if open_lo else "["
            raise ValueError(
                f"simulation.{key}: expected a number in {side}{lo:g}, {hi:g}], got {v!r}"
            )
        return float(v)

    walk = number("current_walk", 0.0, 0.0, 1.0)
    tau = number("current_tau", 300.0, 0.0, 1e6, open_lo=True)
    cmax = None if "current_max" not in sim else number("current_max", 1.0, 0.0, 5.0, True)
    vert = sim.get("current_vertical", False)
    if not isinstance(vert, bool):
        raise ValueError(f"simulation.current_vertical: expected true or false, got {vert!r}")
    loss = sim.get("packet_loss", 0.0)
    if isinstance(loss, bool) or not isinstance(loss, (int, float)) or not 0 <= loss < 1:
        raise ValueError(f"simulation.packet_loss: expected a probability in [0, 1), got {loss!r}")
    return Disturbances((c3[0], c3[1], c3[2]), walk, tau, cmax, vert, float(loss))


@dataclass
class _ChunkTally:
    """Running totals of one chunk (mutable, internal to `guided_chunk`): the inner-loop shortfall
    ε, actuator peaks and saturation counts, and run 0's log."""

    log0: np.ndarray
    sat_k: np.ndarray  # (K, 3): vehicles commanded at each actuator's limit, per sample
    ex_max: float = 0.0
    ev_max: float = 0.0
    # Σ_k Σ_i ε² per run (not one running float): the totals are summed once over the runs in
    # run order (`simulate_guided`), so they do not depend on how the runs are cut into chunks
    # (a cluster's chunks give the same RMS as one local batch, bit for bit)
    ex_ss: np.ndarray | float = 0.0
    ev_ss: np.ndarray | float = 0.0
    n_eps: int = 0
    n_peak: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sat_count: np.ndarray = field(default_factory=lambda: np.zeros(3))
    samples: int = 0

    def actuators(
        self, k: int, fl: GuidedFleet, state: np.ndarray, cmd: Any, p: RemusParams, n: int
    ) -> None:
        """Sample k's applied actuators (peaks), saturated commands, and run 0's log row."""
        lim = np.array([p.n_max, p.delta_max, p.delta_max])
        applied = np.stack([state[:, 12], state[:, 13], state[:, 14]], axis=1)
        self.n_peak = np.maximum(self.n_peak, np.abs(applied).max(axis=0))
        at = (np.abs(np.stack(cmd[:3], axis=1)) >= lim * (1 - 1e-9)).sum(axis=0)
        self.sat_count += at
        self.sat_k[k] = at
        self.samples += state.shape[0]
        ed0 = fl.model.eta_dot(state[:n, 0:6], state[:n, 6:12])
        self.log0[k] = np.column_stack(
            [
                cmd[4][:n],
                fl.model.speed(state[:n, 6:12]),
                cmd[5][:n],
                np.arctan2(ed0[:, 1], ed0[:, 0]),
                cmd[6][:n],
                ed0[:, 2],
                state[:n, 12],
                state[:n, 13],
                state[:n, 14],
            ]
        )

    def shortfall(self, X: np.ndarray, V: np.ndarray, k: int, T: float, u: np.ndarray) -> None:
        """ε of sample k: the vehicles' step against the step of (7) under input u."""
        ex = X[k + 1] - (X[k] + T * V[k])
        ev = V[k + 1] - (V[k] + T * u)
        exn = np.sqrt((ex * ex).sum(axis=2))
        evn = np.sqrt((ev * ev).sum(axis=2))
        self.ex_max = max(self.ex_max, float(exn.max()))
        self.ev_max = max(self.ev_max, float(evn.max()))
        self.ex_ss = self.ex_ss + (exn * exn).sum(axis=1)  # (R,): one total per run
        self.ev_ss = self.ev_ss + (evn * evn).sum(axis=1)
        self.n_eps += exn.size


def _chunk_input(
    k: int,
    d: np.ndarray,
    tix: np.ndarray,
    fleet_arrays: tuple[np.ndarray, ...],
    X: np.ndarray,
    V: np.ndarray,
    gains: tuple[float, float, float],
    loss: tuple[float, list[Any], list[np.ndarray] | None],
) -> np.ndarray:
    """The consensus input (8) of sample k for every run: from the delayed states, or with packet
    loss from each receiver's held copies (``held``, updated in place of its two entries). The
    states are slot coordinates x̃ = x − Δ(k), ṽ = v − Δ̇(k) (`auvform.simulate`)."""
    links_all, adj_all, offsets, lx, lv, svel = fleet_arrays
    alpha, beta, T = gains
    packet_loss, drng, held = loss
    n = X.shape[2]
    ar = np.arange(X.shape[1])
    kd = np.maximum(k - d, 0)
    xd = X[kd, ar] - offsets[kd]
    vd = V[kd, ar] - svel[kd]
    x0d, v0d = lx[kd], lv[kd]
    if held is not None:
        src_x = np.concatenate([x0d[:, None, :], xd], axis=1)  # (R, n+1, 3)
        src_v = np.concatenate([v0d[:, None, :], vd], axis=1)
        if k == 0:
            held[0][:] = src_x[:, None]
            held[1][:] = src_v[:, None]
        else:
            keep = np.stack([r.uniform(size=(n, n + 1)) for r in drng]) < packet_loss
            upd = ~keep[..., None]
            held[0] = np.where(upd, src_x[:, None], held[0])
            held[1] = np.where(upd, src_v[:, None], held[1])
        return batched_consensus_held(
            links_all[tix], adj_all[tix], alpha, beta, T, X[k] - offsets[k], V[k] - svel[k],
            held[0], held[1], vd, d,
        )  # fmt: skip
    return batched_consensus(
        links_all[tix], adj_all[tix], alpha, beta, T, X[k] - offsets[k], V[k] - svel[k],
        xd, vd, x0d, v0d, d,
    )  # fmt: skip


def _advance(
    fl: GuidedFleet,
    state: np.ndarray,
    vref: np.ndarray,
    steps: tuple[float, int],
    dist: Disturbances,
    cur_rows: np.ndarray,
    first: np.ndarray | None = None,
) -> np.ndarray:
    """One sample period: ``substeps`` RK4 steps of length h, drifting with the water
    (``first``: the derivative at ``state``, reused by the first step).

    Raises
    ------
    PlantError
        When the plant leaves its model's domain.
    """
    h, substeps = steps
    for j in range(substeps):
        state = fl.step(state, vref, h, first if j == 0 else None)
        if dist.active:
            state[:, 0:3] += h * cur_rows  # drift with the water
    return state


def _walk_current(
    current: np.ndarray, dev: np.ndarray, dist: Disturbances, drng: list[Any], T: float
) -> None:
    """The Gauss–Markov current over one period (in place; NED, per run): the deviation ``dev``
    from the mean steps exactly, then mean + deviation is saturated (`Disturbances`). Three
    normals per run and period from the run's own generator, whether or not the vertical part
    is used, so the packet-loss draws that follow do not depend on it."""
    if dist.current_walk <= 0:
        return
    a = math.exp(-T / dist.current_tau)
    sd = dist.current_walk * math.sqrt(dist.current_tau * (1 - a * a) / 2)
    xi = np.stack([r.normal(size=3) for r in drng]) * FLIP3
    if not dist.current_vertical:
        xi[:, 2] = 0.0
    dev *= a
    dev += sd * xi
    mean = np.array(dist.current) * FLIP3
    total = mean + dev
    lim = dist.limit
    speed = np.hypot(total[:, 0], total[:, 1])
    over = speed > lim
    if over.any():
        total[over, :2] *= (lim / speed[over])[:, None]
    total[:, 2] = np.clip(total[:, 2], -lim, lim)
    dev[...] = total - mean
    current[...] = total


def _chunk_output(
    lo: int,
    err: np.ndarray,
    runs: tuple[np.ndarray, np.ndarray],
    X: np.ndarray,
    V: np.ndarray,
    tally: _ChunkTally,
    stop: tuple[str | None, int, float],
) -> dict[str, Any]:
    """The chunk's raw arrays; after an early stop (sample ``last``) the rest is NaN, and a
    pitch-limit stop marks the runs still alive as diverged."""
    diverged_at, alive = runs
    reason, last, T = stop
    K = X.shape[0] - 1
    if last < K:
        X[last + 1 :] = np.nan
        V[last + 1 :] = np.nan
        if reason and "pitch" in reason:
            diverged_at[alive] = (last + 1) * T
    return {
        "lo": lo,
        "err": err,
        "diverged_at": diverged_at,
        "X0": X[:, 0].copy(),
        "V0": V[:, 0].copy(),
        "log0": tally.log0,
        "eps": (tally.ex_max, tally.ex_ss, tally.ev_max, tally.ev_ss, tally.n_eps),
        "n_peak": tally.n_peak,
        "sat_count": tally.sat_count,
        "sat_k": tally.sat_k,
        "samples": tally.samples,
        "reason": reason,
    }


def guided_chunk(
    fleet: FleetConfig,
    spec: SimulationSpec,
    param_set: str,
    substeps: int,
    lag: float | None,
    autopilot: Autopilot | None,
    threshold: float,
    lo: int,
    hi: int,
    dist: Disturbances | None = None,
) -> dict[str, Any]:
    """Runs lo..hi−1 of ``spec`` as one batch; raw arrays for `simulate_guided` to assemble.

    A run's inputs (initial state, delays, topology, current walk, packet drops) depend only on
    its seed (spec.seed, run index), so a chunk computes exactly what the whole batch does for
    those runs, up to the rounding of batched sums.
    """
    p = load_params(param_set)
    ap = autopilot or Autopilot()
    dist = dist or Disturbances()
    fl = GuidedFleet(p, ap, fin_lag=lag)
    s = prepare(fleet, spec)
    g = fleet.gains
    n, K, T, R = fleet.followers, s.K, g.T, hi - lo
    alpha, beta = g.alpha, g.beta
    assert alpha is not None and beta is not None and T is not None
    offsets = s.offsets_at()[:, :, :3]  # (K+1, n, 3)
    svel, sacc = s.slot_velocity_at(), s.slot_acceleration()  # zero in the earth frame
    lx, lv = s.leader_x[:, :3], s.leader_v[:, :3]
    links_all = np.array([tp.leader_links for tp in fleet.topologies], dtype=float)
    adj_all = np.array([tp.adjacency for tp in fleet.topologies], dtype=float)
    fleet_arrays = (links_all, adj_all, offsets, lx, lv, svel)
    heading0 = float(s.leader_x[0, 4])
    state = fl.initial(s.x0[lo:hi][:, :, :3].reshape(R * n, 3), np.full(R * n, heading0))
    X = np.empty((K + 1, R, n, 3))
    V = np.empty((K + 1, R, n, 3))
    # disturbances, drawn from each run's own seed (independent of the chunking)
    drng = [np.random.default_rng([spec.seed, lo + r, 17]) for r in range(R)]
    current = np.tile(np.array(dist.current) * FLIP3, (R, 1))  # NED, per run
    current_dev = np.zeros((R, 3))  # the Gauss–Markov part
    x, v = fl.measure(state)
    v = v + np.repeat(current, n, axis=0) * FLIP3  # at rest in the water: moving with it
    X[0], V[0] = x.reshape(R, n, 3), v.reshape(R, n, 3)
    err = np.full((R, K + 1), threshold)
    alive = np.ones(R, dtype=bool)
    diverged_at = np.full(R, np.nan)

    def error(k: int) -> np.ndarray:
        e = X[k] - offsets[k] - lx[k]
        return np.asarray(np.sqrt((e * e).sum(axis=2)).max(axis=1))

    err[:, 0] = error(0)
    h = T / substeps
    delays = s.delays[lo:hi] if s.delays is not None else np.zeros((R, K), dtype=np.int64)
    topo = s.topology[lo:hi]
    # held copies per receiver of what each source sent: leader, then followers
    held = (
        [np.zeros((R, n, n + 1, 3)), np.zeros((R, n, n + 1, 3))] if dist.packet_loss > 0 else None
    )
    # run 0's log: U_d, U, χ_d, χ, ż_d, ż, n, δ_s, δ_r
    tally = _ChunkTally(np.full((K, n, 9), np.nan), np.zeros((K, 3)))
    reason = None
    last = K
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(K):
            # runs x simulated time: chunks run one after the other here (on a cluster, silent)
            progress.tick("REMUS 100 runs (simulated time)", lo * K + k * R, spec.runs * K)
            d = delays[:, k]
            u = _chunk_input(
                k, d, topo[:, k], fleet_arrays, X, V, (alpha, beta, T),
                (dist.packet_loss, drng, held),
            )  # fmt: skip
            vraw = V[k] + max(T, ap.horizon) * (u + sacc[k])  # the slot's own acceleration too
            vref_ned = shape_reference(vraw, lv[np.maximum(k - d, 0)], ap, fl.u_hi) * FLIP3
            # the autopilots steer through the water: the reference relative to the current
            vref = (vref_ned - current[:, None, :]).reshape(R * n, 3)
            cur_rows = np.repeat(current, n, axis=0)
            k1, cmd = fl.derivative_and_commands(state, vref, fl.reference_parts(vref))
            tally.actuators(k, fl, state, cmd, p, n)
            try:
                state = _advance(fl, state, vref, (h, substeps), dist, cur_rows, k1)
            except PlantError as exc:
                reason, last = str(exc), k
                break
            _walk_current(current, current_dev, dist, drng, T)
            x, v = fl.measure(state)
            v = v + np.repeat(current, n, axis=0) * FLIP3  # ground velocity
            X[k + 1], V[k + 1] = x.reshape(R, n, 3), v.reshape(R, n, 3)
            tally.shortfall(X, V, k, T, u)
            e = error(k + 1)
            bad = alive & ~(e < threshold)
            if bad.any():
                diverged_at[bad] = (k + 1) * T
                alive &= ~bad
            err[alive, k + 1] = e[alive]
            if not alive.any():
                reason, last = "the formation error passed the divergence threshold", k + 1
                break
    return _chunk_output(lo, err, (diverged_at, alive), X, V, tally, (reason, last, T))


def batched_consensus_held(
    links: np.ndarray,
    adj: np.ndarray,
    alpha: float,
    beta: float,
    T: float,
    x: np.ndarray,
    v: np.ndarray,
    held_x: np.ndarray,
    held_v: np.ndarray,
    own_vd: np.ndarray,
    d: np.ndarray,
) -> np.ndarray:
    """Controller (17) when each receiver i holds its own copy of what source j sent.

    ``held_x``/``held_v`` (R, n, n+1, c): receiver i's last received state of the leader
    (index 0) and of follower j (index j+1). Without drops every copy is the sent value and this
    equals `batched_consensus` (tested). The compensation term uses ``own_vd`` (R, n, c), the
    follower's own delayed velocity, which it does not receive over a link.
    """
    b = links[:, :, None]
    deg = adj.sum(axis=2)[:, :, None]
    x0h, v0h = held_x[:, :, 0, :], held_v[:, :, 0, :]
    xh, vh = held_x[:, :, 1:, :], held_v[:, :, 1:, :]
    u = alpha * b * (x0h - x) + beta * b * (v0h - v)
    u += alpha * (np.einsum("rij,rijc->ric", adj, xh) - deg * x)
    u += beta * (np.einsum("rij,rijc->ric", adj, vh) - deg * v)
    u += (alpha * T * d)[:, None, None] * (b + deg) * own_vd
    return np.asarray(u)


def _run_total(parts: Sequence[Mapping[str, Any]], j: int) -> float:
    """Σ over every run (in run order) of the per-run totals ``eps[j]`` of the chunks: one
    summation of the same array however the runs were chunked (a chunk that stopped before its
    first sample has the scalar 0)."""
    rows = [np.asarray(q["eps"][j], dtype=float) for q in parts if np.ndim(q["eps"][j]) > 0]
    return float(np.sum(np.concatenate(rows))) if rows else 0.0


def simulate_guided(
    fleet: FleetConfig,
    spec: SimulationSpec,
    param_set: str = "prestero",
    substeps: int = 4,
    lag: float | None = None,
    autopilot: Autopilot | None = None,
    threshold: float = DIVERGED,
    disturbances: Disturbances | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
) -> SimulationResult:
    """Every run of ``spec`` through the guidance layer and autopilots.

    Locally the runs are one batch (or chunks of ``chunk`` runs); with ``scheduler`` (a Dask
    distributed address) the chunks run on that cluster (`auvform.cluster`). ``disturbances``
    defaults to the file's ``simulation`` section (`disturbances_from`). ``meta`` holds the
    actuator use (peak, limit, saturated fraction; all real, none virtual), the inner-loop
    shortfall ε (peak and RMS of vehicle − step of (7)) and, for plots and the bridge, run 0's
    references, responses and states (keys starting with ``_``).
    """
    p = load_params(param_set)
    dist = (
        disturbances
        if disturbances is not None
        else disturbances_from(dict(fleet.simulation or {}))
    )
    R = spec.runs
    size = R if chunk is None else max(1, chunk)
    bounds = [(a, min(R, a + size)) for a in range(0, R, size)]
    args = (fleet, spec, param_set, substeps, lag, autopilot, threshold)
    if scheduler is not None:
        from auvform.cluster import map_chunks

        parts = map_chunks(scheduler, guided_chunk, args, bounds, dist)
    else:
        parts = [guided_chunk(*args, lo, hi, dist) for lo, hi in bounds]
    parts.sort(key=lambda q: int(q["lo"]))
    first = parts[0]
    err = np.concatenate([q["err"] for q in parts])
    diverged_at = np.concatenate([q["diverged_at"] for q in parts])
    s = prepare(fleet, spec)
    n, K = fleet.followers, s.K
    ang = np.zeros((K + 1, n, 2))
    traj_x = np.concatenate([first["X0"], ang], axis=2)
    traj_v = np.concatenate([first["V0"], ang], axis=2)
    ex_max = max(q["eps"][0] for q in parts)
    ev_max = max(q["eps"][2] for q in parts)
    cnt = max(1, sum(q["eps"][4] for q in parts))
    ex_rms = math.sqrt(_run_total(parts, 1) / cnt)
    ev_rms = math.sqrt(_run_total(parts, 3) / cnt)
    n_peak = np.max([q["n_peak"] for q in parts], axis=0)
    sat_count = np.sum([q["sat_count"] for q in parts], axis=0)
    sat_k = np.sum([q["sat_k"] for q in parts], axis=0) / (R * n)  # fraction of the vehicles
    samples = sum(int(q["samples"]) for q in parts)
    names = ("n", "delta_s", "delta_r")
    units = ("rpm", "deg", "deg")
    scale = (1.0, 180 / math.pi, 180 / math.pi)
    limits = (p.n_max, p.delta_max, p.delta_max)
    actuators: dict[str, Any] = {}
    for j, nm in enumerate(names):
        actuators[nm] = {
            "unit": units[j],
            "peak": float(n_peak[j] * scale[j]),
            "limit": float(limits[j] * scale[j]),
            "saturated_fraction": float(sat_count[j] / max(1, samples)),
        }
    meta: dict[str, Any] = {
        "plant": "remus100",
        "actuation": "real",
        "params": p.name,
        "params_source": p.source,
        "substeps": substeps,
        "actuators": actuators,
        "virtual_inputs": [],
        "tracking": {
            "position_peak": ex_max,
            "position_rms": ex_rms,
            "velocity_peak": ev_max,
            "velocity_rms": ev_rms,
            "unit": "m and m/s per sample period, vehicle − step of (7) from its sampled state",
        },
        "disturbances": {
            "current": list(dist.current),
            "current_walk": dist.current_walk,
            "current_tau": dist.current_tau,
            "current_max": dist.limit if dist.current_walk > 0 else None,
            "current_vertical": dist.current_vertical,
            "packet_loss": dist.packet_loss,
        },
        "chunks": len(bounds),
        "_log0": first["log0"],
        "_saturated_per_sample": sat_k,
        "_X0": first["X0"],
        "_V0": first["V0"],
    }
    if scheduler is not None:
        meta["scheduler"] = scheduler
    reasons = [q["reason"] for q in parts if q["reason"]]
    if reasons:
        meta["stopped"] = reasons[0]
    return build_result(s, traj_x, traj_v, err, diverged_at, meta)
