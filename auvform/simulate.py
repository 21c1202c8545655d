"""Closed-loop simulation of the fleet: dynamics (7), controller (9) or (17), formation offsets.

Every vehicle is a double integrator per channel (the paper's feedback-linearized model (6),
discretized by (7)); the channels are [x, y, z, θ, ψ]. The leader follows a path
(`auvform.paths`); its pitch θ and unwrapped heading ψ come from the path's direction. Each
follower i holds the offset Δ_i from the leader in position (Remark 1) and zero offset in the
angles. The offsets are fixed in the earth frame (``frame: earth``), or given in the leader's
path frame (``frame: leader``: x along its horizontal course, y to its left, z up), so that the
slots Δ_i(k) = R(ψ₀(k)) Δ_i turn with the leader. In the leader frame the controller runs in slot
coordinates, x̃_i = x_i − Δ_i(k) and ṽ_i = v_i − Δ̇_i(k) with the slot velocity
Δ̇_i(k) = (Δ_i(k+1) − Δ_i(k))/T, and each vehicle adds the slot's acceleration
(Δ̇_i(k+1) − Δ̇_i(k))/T to its input: then x̃, ṽ obey (7) under (17) exactly, the error system the
certificate is about is unchanged, and the rotating slots are a time-varying reference the
vehicles track (docs/remus.md §3.1). ``rotate_offsets`` (the older switch) rotates the positions
only.

Controller (17) at step k with delay d = d(k) and topology σ(k) (the links that deliver at k):

    u_i(k) = α b_i0 (x_0(k−d) − x̃_i(k)) + β b_i0 (v_0(k−d) − v_i(k))
             + α Σ_j a_ij (x̃_j(k−d) − x̃_i(k)) + β Σ_j a_ij (v_j(k−d) − v_i(k))
             + α d T (b_i0 + Σ_j a_ij) v_i(k−d),            x̃_i = x_i − Δ_i,

which is controller (9) when d = 0. Before k = 0 every state equals its initial value
(design notes §3). Runs are vectorized: all Monte-Carlo runs advance together, each with its
own seeded initial state, delay draws and topology schedule. A run whose error passes the
divergence threshold is frozen there (no overflow) and its time is reported.

Simulation confirms; it does not certify (design notes §9).

Example
-------
>>> from auvform.config import load
>>> from auvform.simulate import simulate, spec_from_fleet
>>> fleet = load("configs/paper-example-1.yaml")
>>> r = simulate(fleet, spec_from_fleet(fleet))
>>> bool(r.converged.all()), bool(r.final_error[0] < 0.05)
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from auvform.config import ConfigError, FleetConfig, SimulationSpec, simulation_spec
from auvform.paths import leader_path
from auvform.simcore import DIVERGED, simulate_core

__all__ = [
    "DIVERGED",
    "Setup",
    "SimulationResult",
    "SimulationSpec",
    "build_result",
    "growth_of",
    "prepare",
    "simulate",
    "simulate_core",
    "spec_from_fleet",
]

CHANNELS = ("x", "y", "z", "theta", "psi")
GROWING = 1.0005  # error growth per step over a run's second half that reads as diverging


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Trajectories of run 0, error norms and metrics of every run."""

    t: np.ndarray  # (K+1,)
    leader: np.ndarray  # (K+1, 5) [x, y, z, θ, ψ]
    followers: np.ndarray  # (K+1, n, 5), run 0
    leader_velocity: np.ndarray  # (K+1, 5)
    follower_velocity: np.ndarray  # (K+1, n, 5), run 0
    follower_error: np.ndarray  # (K+1, n) position error of each follower, run 0
    error: np.ndarray  # (R, K+1) largest follower position error, every run
    delays: np.ndarray | None  # (K,) run 0
    topology: np.ndarray  # (K,) topology index, run 0
    topology_names: tuple[str, ...]
    diverged_at: np.ndarray  # (R,) seconds, NaN if not diverged
    tolerance: np.ndarray  # (R,)
    T: float
    offsets: np.ndarray  # (n, 3)
    path: str
    dims: int
    meta: Mapping[str, Any] = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return int(self.error.shape[0])

    @cached_property  # the summary reads it several times
    def final_error(self) -> np.ndarray:
        return np.array([self.error[r, self._last(r)] for r in range(self.runs)])

    def _last(self, r: int) -> int:
        if math.isnan(self.diverged_at[r]):
            return int(self.error.shape[1]) - 1
        return round(float(self.diverged_at[r]) / self.T)

    @cached_property  # the summary reads it several times
    def diverged(self) -> np.ndarray:
        return np.asarray(~np.isnan(self.diverged_at), dtype=bool)

    @cached_property  # the summary reads it several times
    def growing(self) -> np.ndarray:
        """Runs whose error grows over the second half (by more than `GROWING` per step) and
        ends outside the tolerance band: diverging, even if they never reached `DIVERGED`."""
        return np.asarray(
            ~self.diverged & (self.growth > GROWING) & (self.final_error > self.tolerance),
            dtype=bool,
        )

    @cached_property  # the summary reads it several times
    def converged(self) -> np.ndarray:
        """Runs that stay inside the tolerance band from their settling time to the end and
        whose error does not grow."""
        return np.asarray(
            ~self.diverged & ~self.growing & ~np.isnan(self.settling_time), dtype=bool
        )

    @cached_property  # the summary reads it several times
    def settling_time(self) -> np.ndarray:
        """Time of the LAST entry into the tolerance band: from then on the largest follower
        error stays within it to the end of the run (NaN if it ends outside, or diverged).

        The first entry would call a run settled that leaves the band again (the arcs of
        ``paper-2d``, a slowly growing delay instability)."""
        inside = self.error <= self.tolerance[:, None]
        K1 = self.error.shape[1]
        out = np.full(self.runs, np.nan)
        for r in range(self.runs):
            if self.diverged[r] or not inside[r, -1]:
                continue
            outside = np.nonzero(~inside[r])[0]
            first_in = 0 if outside.size == 0 else int(outside[-1]) + 1
            if first_in < K1:
                out[r] = first_in * self.T
        return out

    @cached_property  # the summary reads it several times
    def max_error_after_settling(self) -> np.ndarray:
        out = np.full(self.runs, np.nan)
        st = self.settling_time
        for r in range(self.runs):
            if not math.isnan(st[r]):
                out[r] = float(self.error[r, round(st[r] / self.T) :].max())
        return out

    @cached_property  # the summary reads it several times
    def rms_error(self) -> np.ndarray:
        out = np.empty(self.runs)
        for r in range(self.runs):
            e = self.error[r, : self._last(r) + 1]
            out[r] = float(np.sqrt(np.mean(e * e)))
        return out

    @cached_property  # the summary reads it several times
    def growth(self) -> np.ndarray:
        """Average growth per step of the error over the second half of each run (or until divergence)."""
        return np.array([growth_of(self.error[r, : self._last(r) + 1]) for r in range(self.runs)])

    def summary(self) -> dict[str, Any]:
        """The JSON document of `auvform simulate` (metres and seconds)."""

        def stat(x: np.ndarray) -> dict[str, float | None]:
            x = x[~np.isnan(x)]
            if x.size == 0:
                return {"min": None, "median": None, "max": None}
            return {"min": float(x.min()), "median": float(np.median(x)), "max": float(x.max())}

        fe = self.final_error
        st = self.settling_time
        div = self.diverged_at
        out: dict[str, Any] = {
            "converged": bool(self.converged.all()),
            "final_error": float(fe.max()),
            "max_error_after_settling": _nan_none(np.nanmax(self.max_error_after_settling))
            if not np.isnan(self.max_error_after_settling).all()
            else None,
            "settling_time": _nan_none(np.nanmax(st)) if not np.isnan(st).all() else None,
            "rms_error": float(self.rms_error.max()),
            "diverged_at": _nan_none(np.nanmin(div)) if self.diverged.any() else None,
            "growing": bool(self.growing.any()),
            "growth_per_step": _finite_or_none(float(self.growth.max())),
            "runs": self.runs,
            "converged_runs": int(self.converged.sum()),
            "diverged_runs": int(self.diverged.sum()),
            "growing_runs": int(self.growing.sum()),
            "tolerance": float(self.tolerance.max()),
            "path": self.path,
            "duration": float(self.t[-1]),
            "steps": int(self.t.size - 1),
            "T": self.T,
        }
        if self.runs > 1:
            out["spread"] = {
                "final_error": stat(fe),
                "settling_time": stat(st),
                "rms_error": stat(self.rms_error),
            }
        out.update({k: v for k, v in self.meta.items() if not k.startswith("_")})
        return out


def growth_of(error: np.ndarray, floor: float = 0.0) -> float:
    """Average growth per step of an error sequence over its second half: exp(Δ log e / Δk).

    Samples after the error first falls to ``floor`` (rounding level) are ignored, so a loop
    that has converged to machine precision does not read as noise.
    """
    below = np.nonzero(error <= floor)[0]
    if below.size:
        error = error[: max(int(below[0]), 2)]
    last = error.size - 1
    first = last // 2
    a, b = float(error[first]), float(error[last])
    if last == first or a <= 0 or b <= 0:
        return 0.0 if b == 0 else math.inf
    return math.exp((math.log(b) - math.log(a)) / (last - first))


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _nan_none(x: float) -> float | None:
    return None if x is None or math.isnan(x) else float(x)


# --------------------------------------------------------------------------- from a fleet file


def spec_from_fleet(fleet: FleetConfig, **overrides: Any) -> SimulationSpec:
    """Validate the file's ``simulation`` section with ``overrides`` applied (None keeps the file's).

    The rules and the resource limits live in `auvform.config.simulation_spec`; errors about an
    override name its option (``--runs``), errors about the file give its line and column.
    """
    return simulation_spec(fleet, overrides)


def _default_initial(path: str, rng: np.random.Generator, n: int, start: np.ndarray) -> np.ndarray:
    if path == "paper-2d":
        return np.column_stack([rng.uniform(0, 10, n), rng.uniform(0, 10, n), np.zeros(n)])
    if path == "paper-3d":
        return np.column_stack(
            [rng.uniform(90, 100, n), rng.uniform(0, 10, n), rng.uniform(0, 1, n)]
        )
    return start + np.column_stack([rng.uniform(-10, 10, n), rng.uniform(-10, 10, n), np.zeros(n)])


def _delay_rows(
    spec: SimulationSpec, fleet: FleetConfig, rngs: Sequence[np.random.Generator], K: int
) -> np.ndarray | None:
    if fleet.delay is None:
        return None
    lo, hi = fleet.delay.min, fleet.delay.max
    ds = spec.delay_schedule
    R = len(rngs)
    if isinstance(ds, tuple):
        row = np.resize(np.array(ds, dtype=np.int64), K)
        return np.tile(row, (R, 1))
    if ds == "witness":
        if not spec.witness:
            raise ValueError("delay_schedule 'witness' needs a witness sequence")
        seq = [w["delay"] if isinstance(w, dict) else int(w) for w in spec.witness]
        return np.tile(np.resize(np.array(seq, dtype=np.int64), K), (R, 1))
    if ds == "max":
        return np.full((R, K), hi, dtype=np.int64)
    if ds.startswith("constant"):
        d = int(ds.split(":", 1)[1]) if ":" in ds else hi
        return np.full((R, K), d, dtype=np.int64)
    if fleet.delay.varying and fleet.delay.age is not None:  # the age model (auvform.agemodel)
        from auvform.agemodel import age_schedules

        return age_schedules(rngs, lo, hi, K, fleet.delay.age)
    out = np.empty((R, K), dtype=np.int64)  # filled row by row: no list of rows to copy
    for r, rng in enumerate(rngs):
        if not fleet.delay.varying:  # constant unknown delay: each run draws one value
            out[r] = rng.integers(lo, hi + 1)
        else:
            out[r] = rng.integers(lo, hi + 1, size=K)
    return out


def _topology_rows(
    spec: SimulationSpec, fleet: FleetConfig, rngs: Sequence[np.random.Generator], K: int
) -> np.ndarray:
    names = [t.name for t in fleet.topologies]
    m = len(names)
    R = len(rngs)
    ts = spec.topology_schedule
    if m == 1:
        return np.zeros((R, K), dtype=np.int64)
    if isinstance(ts, tuple):
        row = np.concatenate([np.full(s, names.index(nm)) for nm, s in ts])
        return np.tile(np.resize(row, K), (R, 1)).astype(np.int64)
    if ts == "witness":
        if not spec.witness:
            raise ValueError("topology_schedule 'witness' needs a witness sequence")
        seq = [names.index(w["topology"] if isinstance(w, dict) else w) for w in spec.witness]
        return np.tile(np.resize(np.array(seq, dtype=np.int64), K), (R, 1))
    dwell = fleet.switching.dwell if fleet.switching and fleet.switching.dwell else 1
    return np.array([dwell_schedule(rng, m, K, dwell) for rng in rngs], dtype=np.int64)


def dwell_schedule(rng: np.random.Generator, m: int, K: int, dwell: int) -> np.ndarray:
    """K topology indices in [0, m), each drawn topology held for dwell … 2·dwell samples."""
    row = np.empty(K, dtype=np.int64)
    k = 0
    while k < K:
        hold = dwell + int(rng.integers(0, dwell + 1))
        row[k : k + hold] = rng.integers(0, m)
        k += hold
    return row


@dataclass(frozen=True, eq=False)
class Setup:
    """Everything a closed-loop run needs, built once from the file and the spec."""

    fleet: FleetConfig
    spec: SimulationSpec
    K: int
    t: np.ndarray  # (K+1,)
    leader_x: np.ndarray  # (K+1, 5) [x, y, z, θ, ψ]
    leader_v: np.ndarray  # (K+1, 5)
    offsets: np.ndarray  # (n, 5) or (K+1, n, 5) when rotating with the heading
    offsets_xyz: np.ndarray  # (n, 3) as given
    slot_velocity: np.ndarray | None  # (K+1, n, 3) in the leader frame, else None
    x0: np.ndarray  # (R, n, 5)
    delays: np.ndarray | None  # (R, K)
    topology: np.ndarray  # (R, K)
    dims: int

    def offsets_at(self) -> np.ndarray:
        """Offsets over time, (K+1, n, 5)."""
        n = self.fleet.followers
        o = self.offsets
        return o if o.ndim == 3 else np.broadcast_to(o, (self.K + 1, n, 5))

    def slot_velocity_at(self) -> np.ndarray:
        """Δ̇_i(k), (K+1, n, 3): zero unless the offsets are in the leader frame."""
        if self.slot_velocity is None:
            return np.zeros((self.K + 1, self.fleet.followers, 3))
        return self.slot_velocity

    def slot_acceleration(self) -> np.ndarray:
        """(Δ̇_i(k+1) − Δ̇_i(k))/T, (K, n, 3): the feed-forward of the leader frame (zero else)."""
        sv = self.slot_velocity_at()
        T = float(self.fleet.gains.T or 1.0)
        return np.asarray(np.diff(sv, axis=0) / T)


def prepare(fleet: FleetConfig, spec: SimulationSpec, runs: tuple[int, int] | None = None) -> Setup:
    """Leader path, offsets, seeded initial states and schedules for ``spec.runs`` runs, or for
    the runs lo..hi−1 of ``runs`` only (each run's draws come from its own seed (spec.seed,
    run index), so they are the same rows as in the whole setup)."""
    g = fleet.gains
    if not g.complete():
        missing = next(k for k in ("alpha", "beta", "T") if getattr(g, k) is None)
        raise ConfigError(fleet.path, fleet.line_of("gains") or 1, f"gains.{missing}", "missing")
    assert g.alpha is not None and g.beta is not None and g.T is not None
    n = fleet.followers
    lp = leader_path(spec.path, speed=spec.speed, waypoints=spec.waypoints, duration=spec.duration)
    K = max(1, round(lp.duration / g.T))
    t = np.arange(K + 1) * g.T
    pos, vel = lp.sample(t)
    ang = lp.angles(t)
    ang_v = np.gradient(ang, g.T, axis=0) if K > 1 else np.zeros_like(ang)
    leader_x = np.column_stack([pos, ang])
    leader_v = np.column_stack([vel, ang_v])
    # formation offsets Δ_i (Remark 1), positions only
    offs = np.zeros((n, 3))
    if spec.offsets is not None:
        for i, o in enumerate(spec.offsets):
            offs[i, : len(o)] = o
    if spec.rotate_offsets:
        psi = ang[:, 1]
        cs, sn = np.cos(psi)[:, None], np.sin(psi)[:, None]
        offsets = np.zeros((K + 1, n, 5))
        offsets[:, :, 0] = cs * offs[None, :, 0] - sn * offs[None, :, 1]
        offsets[:, :, 1] = sn * offs[None, :, 0] + cs * offs[None, :, 1]
        offsets[:, :, 2] = offs[None, :, 2]
    else:
        offsets = np.zeros((n, 5))
        offsets[:, :3] = offs
    slot_velocity = None
    if spec.frame == "leader":
        slot_velocity = np.empty((K + 1, n, 3))
        slot_velocity[:K] = np.diff(offsets[:, :, :3], axis=0) / g.T
        slot_velocity[K] = slot_velocity[K - 1]
    lo, hi = (0, spec.runs) if runs is None else runs
    R = hi - lo
    rngs = [np.random.default_rng([spec.seed, r]) for r in range(lo, hi)]
    x0 = np.zeros((R, n, 5))
    for r, rng in enumerate(rngs):
        if spec.initial is not None and r + lo == 0:
            for i, p in enumerate(spec.initial):
                x0[r, i, : len(p)] = p
        else:
            x0[r, :, :3] = _default_initial(spec.path, rng, n, pos[0])
    return Setup(
        fleet=fleet,
        spec=spec,
        K=K,
        t=t,
        leader_x=leader_x,
        leader_v=leader_v,
        offsets=offsets,
        offsets_xyz=offs,
        slot_velocity=slot_velocity,
        x0=x0,
        delays=_delay_rows(spec, fleet, rngs, K),
        topology=_topology_rows(spec, fleet, rngs, K),
        dims=lp.dims,
    )


def build_result(
    s: Setup,
    traj_x: np.ndarray,
    traj_v: np.ndarray,
    error: np.ndarray,
    diverged_at: np.ndarray,
    meta: Mapping[str, Any] | None = None,
) -> SimulationResult:
    """A `SimulationResult` from run 0's trajectories and every run's error norms."""
    fe = traj_x[:, :, :3] - s.offsets_at()[:, :, :3] - s.leader_x[:, None, :3]
    R = error.shape[0]
    tol = (
        np.full(R, s.spec.tolerance)
        if s.spec.tolerance is not None
        else np.maximum(0.02 * error[:, 0], 1e-3)
    )
    return SimulationResult(
        t=s.t,
        leader=s.leader_x,
        followers=traj_x,
        leader_velocity=s.leader_v,
        follower_velocity=traj_v,
        follower_error=np.sqrt((fe * fe).sum(axis=2)),
        error=error,
        delays=None if s.delays is None else s.delays[0],
        topology=s.topology[0],
        topology_names=tuple(tp.name for tp in s.fleet.topologies),
        diverged_at=diverged_at,
        tolerance=tol,
        T=float(s.fleet.gains.T or 0.0),
        offsets=s.offsets_xyz,
        path=s.spec.path,
        dims=s.dims,
        meta=dict(meta or {}),
    )


def simulate(
    fleet: FleetConfig,
    spec: SimulationSpec,
    threshold: float = DIVERGED,
    v0: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
    angles: bool = True,
    scheduler: str | None = None,
) -> SimulationResult:
    """Simulate the double-integrator fleet (7) with its gains under ``spec``.

    ``v0`` (n, 5) overrides the followers' initial velocities (zero by default) for every run;
    ``progress(steps, total)`` is called as the runs advance. ``angles=False`` skips run 0's
    angle channels θ, ψ (their trajectories are NaN): no metric reads them, only figures and
    saved trajectories do, and on their own they cost a fifth of a 1,000-run simulation (one
    run of per-step overhead).

    ``scheduler`` (a Dask distributed address, `auvform.cluster`): the runs in chunks of
    consecutive runs, one per worker thread, each chunk's inputs drawn on its worker from the
    runs' own seeds; the core's results do not depend on how the runs are cut
    (`auvform.simcore`), so the result is the same as here, bit for bit.
    """
    if scheduler is not None:
        from auvform.cluster import chunk_bounds, ordered_map

        parts = list(
            ordered_map(
                _position_chunk,
                lambda k: chunk_bounds(spec.runs, k),
                (fleet, spec, threshold, v0),
                scheduler=scheduler,
            )
        )
        s = prepare(fleet, spec, (0, 1))
        core = {
            "error": np.concatenate([p["error"] for p in parts]),
            "diverged_at": np.concatenate([p["diverged_at"] for p in parts]),
            "traj_x": parts[0]["traj_x"],
            "traj_v": parts[0]["traj_v"],
        }
    else:
        s = prepare(fleet, spec)
        core = _positions(fleet, s, threshold, v0, progress)
    return _with_angles(fleet, s, core, threshold, v0, angles)


def _position_chunk(
    shared: tuple[FleetConfig, SimulationSpec, float, np.ndarray | None], b: tuple[int, int]
) -> dict[str, np.ndarray]:
    """The position channels of runs b[0]..b[1]−1 (a task of `simulate` on a cluster)."""
    fleet, spec, threshold, v0 = shared
    return _positions(fleet, prepare(fleet, spec, b), threshold, v0, None)


def _positions(
    fleet: FleetConfig,
    s: Setup,
    threshold: float,
    v0: np.ndarray | None,
    progress: Callable[[int, int], None] | None,
) -> dict[str, np.ndarray]:
    """The position channels of every run of ``s`` (`simulate_core`); run 0's trajectories
    when ``s`` starts at run 0."""
    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    n, R = fleet.followers, s.x0.shape[0]
    V0 = np.zeros((R, n, 5)) if v0 is None else np.broadcast_to(v0, (R, n, 5)).copy()
    links = np.array([tp.leader_links for tp in fleet.topologies])
    adj = np.array([tp.adjacency for tp in fleet.topologies])
    offsets, X0 = s.offsets[..., :3], s.x0[..., :3]
    if s.slot_velocity is not None:
        # the leader frame: (7) + (17) in slot coordinates x̃ = x − Δ(k), ṽ = v − Δ̇(k), exactly
        # the paper's loop with zero offsets (the module docstring); back to x, v afterwards
        offsets = np.zeros((n, 3))
        X0 = X0 - s.offsets[0, :, :3]
        V0[..., :3] -= s.slot_velocity[0]
    core = simulate_core(
        links,
        adj,
        g.alpha,
        g.beta,
        g.T,
        s.leader_x[:, :3],
        s.leader_v[:, :3],
        offsets,
        X0,
        V0[..., :3],
        s.delays,
        s.topology if len(fleet.topologies) > 1 else None,
        threshold=threshold,
        progress=None if progress is None else (lambda k: progress(k, s.K)),
    )
    if s.slot_velocity is not None and "traj_x" in core:
        core["traj_x"] = core["traj_x"] + s.offsets[:, :, :3]
        core["traj_v"] = core["traj_v"] + s.slot_velocity
    return core


def _with_angles(
    fleet: FleetConfig,
    s: Setup,
    core: dict[str, np.ndarray],
    threshold: float,
    v0: np.ndarray | None,
    angles: bool,
) -> SimulationResult:
    """The result, with run 0's angle channels (zero offsets) when ``angles``: simulated apart
    from the positions (in a third thread beside the positions' two, this one-run loop of
    per-step overhead slows them)."""
    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    n = fleet.followers
    V0 = np.zeros((1, n, 5)) if v0 is None else np.broadcast_to(v0, (1, n, 5)).copy()
    links = np.array([tp.leader_links for tp in fleet.topologies])
    adj = np.array([tp.adjacency for tp in fleet.topologies])
    topo_arg = s.topology if len(fleet.topologies) > 1 else None
    delays = s.delays
    if not angles:
        nan = np.full((s.K + 1, n, 2), np.nan)
        traj_x = np.concatenate([core["traj_x"], nan], axis=2)
        traj_v = np.concatenate([core["traj_v"], nan], axis=2)
        return build_result(s, traj_x, traj_v, core["error"], core["diverged_at"])
    ang_core = simulate_core(
        links,
        adj,
        g.alpha,
        g.beta,
        g.T,
        s.leader_x[:, 3:],
        s.leader_v[:, 3:],
        np.zeros((n, 2)),
        s.x0[:1, :, 3:],
        V0[:1, :, 3:],
        None if delays is None else delays[:1],
        None if topo_arg is None else topo_arg[:1],
        threshold=threshold,
    )
    traj_x = np.concatenate([core["traj_x"], ang_core["traj_x"]], axis=2)
    traj_v = np.concatenate([core["traj_v"], ang_core["traj_v"]], axis=2)
    return build_result(s, traj_x, traj_v, core["error"], core["diverged_at"])


def with_meta(result: SimulationResult, **meta: Any) -> SimulationResult:
    return replace(result, meta={**result.meta, **meta})
