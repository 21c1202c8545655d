"""The bridge from the certified double-integrator loop to the vehicle run (docs/remus.md §3).

With the controller (9) on the vehicles' sampled states, the followers' errors E = x − x₀ − Δ,
F = v − v₀ (per channel, stacked over followers) obey exactly

    z(k+1) = P z(k) + w(k),     z = [E; F],  P = [[I, T I], [−αT M, I − βT M]]   (10)

where w(k) := z(k+1) − P z(k) is what the vehicle did differently from one step of (7) (its
inner-loop shortfall), plus the leader's acceleration where its path curves. Take Q ≻ 0 with
PᵀQP − Q = −I (`scipy.linalg.solve_discrete_lyapunov`), ρ_Q = ‖Q^½ P Q^-½‖₂ < 1 (the
contraction of P in the Q-norm, at least the spectral radius ρ(P)) and κ = √cond(Q). Then for
k ≥ k₀, by induction on ‖z‖_Q and the norm equivalence √λ_min ‖·‖ ≤ ‖·‖_Q ≤ √λ_max ‖·‖,

    ‖z(k)‖ ≤ κ (ρ_Q^(k−k₀) ‖z(k₀)‖ + sup_{k₀≤j<k} ‖w(j)‖ / (1 − ρ_Q)),

an input-to-state bound: the formation error (≤ ‖z‖) settles to within κ ε / (1 − ρ_Q) of the
formation, ε the inner loop's shortfall. With ρ(P) in place of ρ_Q the bound would not be
proven (P is not normal). Computed for a fixed topology without delay (Example 1); on the
final straight of the path (leader acceleration zero) w is the inner-loop shortfall alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import scipy.linalg

from auvform.config import FleetConfig
from auvform.plants.guidance import simulate_guided
from auvform.plants.remus100 import level_trim
from auvform.plants.remus100 import params as load_params
from auvform.simulate import SimulationResult, SimulationSpec, simulate, with_meta

__all__ = ["iss_bound", "render_rows", "run_guided"]


def _P(M: np.ndarray, alpha: float, beta: float, T: float) -> np.ndarray:
    n = M.shape[0]
    eye = np.eye(n)
    return np.block([[eye, T * eye], [-alpha * T * M, eye - beta * T * M]])


def iss_bound(
    M: np.ndarray,
    alpha: float,
    beta: float,
    T: float,
    E: np.ndarray,
    F: np.ndarray,
    k0: int,
) -> dict[str, Any]:
    """The bound above from the errors E, F (K+1, n, c) of one run, from sample k₀ on.

    Returns κ, ρ_Q, ρ(P), ε = sup‖w‖ over [k₀, K), the steady part κ ε / (1 − ρ_Q), the bound
    and the run's formation error at the last sample, and whether the run stays inside the bound
    at every sample k ≥ k₀.
    """
    P = _P(M, alpha, beta, T)
    Q = scipy.linalg.solve_discrete_lyapunov(P.T, np.eye(P.shape[0]))
    Q = 0.5 * (Q + Q.T)
    Lc = np.linalg.cholesky(Q)
    rho_q = float(np.linalg.norm(Lc.T @ P @ np.linalg.inv(Lc.T), 2))
    ev = np.linalg.eigvalsh(Q)
    kappa = float(math.sqrt(ev[-1] / ev[0]))
    rho = float(np.abs(np.linalg.eigvals(P)).max())
    Z = np.concatenate([E, F], axis=1)  # (K+1, 2n, c)
    W = Z[1:] - np.einsum("ij,kjc->kic", P, Z[:-1])
    K = Z.shape[0] - 1
    zn = np.sqrt((Z * Z).sum(axis=(1, 2)))
    wn = np.sqrt((W * W).sum(axis=(1, 2)))
    form = np.sqrt((E * E).sum(axis=2)).max(axis=1)  # largest follower position error
    inside = True
    bound_k = float(kappa * zn[k0])
    sup_w = 0.0
    for k in range(k0 + 1, K + 1):
        sup_w = max(sup_w, float(wn[k - 1]))
        bound_k = kappa * (rho_q ** (k - k0) * zn[k0] + sup_w / (1 - rho_q))
        if form[k] > bound_k * (1 + 1e-9) + 1e-12:
            inside = False
    return {
        "kappa": kappa,
        "rho_Q": rho_q,
        "spectral_radius": rho,
        "from_time": k0 * T,
        "epsilon": sup_w,
        "steady_bound": kappa * sup_w / (1 - rho_q),
        "bound_at_end": float(bound_k),
        "error_at_end": float(form[K]),
        "inside": inside,
    }


def _final_straight(leader_v: np.ndarray) -> int:
    """First sample after which the leader's velocity no longer changes (its final straight)."""
    dv = np.abs(np.diff(leader_v[:, :3], axis=0)).max(axis=1)
    moving = np.nonzero(dv > 1e-9)[0]
    return 0 if moving.size == 0 else int(moving[-1]) + 1


def run_guided(
    fleet: FleetConfig,
    spec: SimulationSpec,
    param_set: str = "prestero",
    substeps: int = 4,
    lag: float | None = None,
    scheduler: str | None = None,
) -> SimulationResult:
    """The fleet through the guidance layer, beside the double integrator (7) of the same spec.

    ``meta`` gains ``double_integrator`` (same file, seed and at-rest start), ``final_straight``
    (largest error from the leader's last turn on), ``bridge`` (the ISS bound, fixed topology
    without delay only) and ``diagnosis``.
    """
    chunk = None if scheduler is None else max(1, -(-spec.runs // 8))
    r = simulate_guided(
        fleet, spec, param_set, substeps=substeps, lag=lag, scheduler=scheduler, chunk=chunk
    )
    di = simulate(fleet, spec)
    dsum = di.summary()
    k0 = _final_straight(r.leader_velocity)
    last = r.error[:, k0:]
    meta: dict[str, Any] = {
        "double_integrator": {
            k: dsum[k]
            for k in ("converged", "final_error", "max_error_after_settling", "rms_error")
        },
        "final_straight": {
            "from_time": k0 * r.T,
            "max_error": float(last.max()),
            "final_error": float(r.error[:, -1].max()),
            "double_integrator_max_error": float(di.error[:, k0:].max()),
        },
    }
    g = fleet.gains
    if fleet.delay is None and len(fleet.topologies) == 1 and "stopped" not in r.meta:
        X, V = r.meta["_X0"], r.meta["_V0"]  # run 0
        offs = np.asarray(r.offsets)[None, :, :]
        E = X - offs - r.leader[:, None, :3]
        F = V - r.leader_velocity[:, None, :3]
        tp = fleet.topologies[0]
        A = np.asarray(tp.adjacency, dtype=float)
        M = np.diag(np.asarray(tp.leader_links, dtype=float)) + np.diag(A.sum(axis=1)) - A
        assert g.alpha is not None and g.beta is not None and g.T is not None
        meta["bridge"] = iss_bound(np.asarray(M, dtype=float), g.alpha, g.beta, g.T, E, F, k0)
    else:
        meta["bridge"] = None
    p = load_params(param_set)
    speed = np.linalg.norm(r.leader_velocity[:, :3], axis=1)
    warnings: list[str] = []
    slow = float(np.median(speed))
    if level_trim(p, slow) is None:
        warnings.append(
            f"the {p.name} vehicle cannot fly level at the leader's {slow:.2g} m/s: with W = "
            f"{p.W:g} N and B = {p.B:g} N no stern-plane angle within ±"
            f"{math.degrees(p.delta_max):.3g}° balances heave and pitch (docs/remus.md §1.2)"
        )
    if speed.max() > p.top_speed:
        warnings.append(
            f"the leader's speed reaches {speed.max():.2f} m/s, above the {p.name} vehicle's "
            f"top speed of {p.top_speed:.3g} m/s"
        )
    meta["warnings"] = warnings
    fs = meta["final_straight"]
    tr = r.meta["tracking"]
    if "stopped" in r.meta:
        meta["diagnosis"] = f"the run stopped: {r.meta['stopped']}"
    elif fs["max_error"] < 1.0:
        meta["diagnosis"] = (
            f"the fleet forms with real actuators: largest error {fs['max_error']:.3g} m on the "
            f"final straight (double integrator {fs['double_integrator_max_error']:.3g} m)"
        )
    elif warnings and "level" in warnings[0]:
        meta["diagnosis"] = (
            f"the fleet does not hold the formation within 1 m on the final straight (largest "
            f"error {fs['max_error']:.3g} m): {warnings[0]}"
        )
    else:
        meta["diagnosis"] = (
            f"the fleet does not hold the formation within 1 m on the final straight (largest "
            f"error {fs['max_error']:.3g} m): the inner loops fall short of one step of (7) by up "
            f"to {tr['velocity_peak']:.3g} m/s per sample"
        )
    return with_meta(r, **meta)


def render_rows(s: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Rows of the text report for a guided REMUS run (the CLI renders them)."""

    def m(x: float | None) -> str:
        return "–" if x is None else f"{x:.4g}"

    rows = [
        ("  plant", f"remus100 ({s['params']}), real actuators (propeller, rudder, stern planes)")
    ]
    for name, a in s.get("actuators", {}).items():
        rows.append(
            (
                f"  {name}",
                f"peak {a['peak']:.4g} {a['unit']} (limit {a['limit']:.4g}), "
                f"commanded at the limit {100 * a['saturated_fraction']:.1f} %",
            )
        )
    tr = s["tracking"]
    rows.append(
        (
            "  inner-loop shortfall",
            f"position peak {m(tr['position_peak'])} m rms {m(tr['position_rms'])} m; velocity "
            f"peak {m(tr['velocity_peak'])} m/s rms {m(tr['velocity_rms'])} m/s per sample",
        )
    )
    fs = s["final_straight"]
    rows.append(
        (
            "  final straight",
            f"from {fs['from_time']:.1f} s: largest error {m(fs['max_error'])} m, double "
            f"integrator {m(fs['double_integrator_max_error'])} m",
        )
    )
    di = s["double_integrator"]
    rows.append(("  double integrator (7)", f"final error {m(di['final_error'])} m"))
    b = s.get("bridge")
    if b:
        rows.append(
            (
                "  ISS bound",
                f"κ {b['kappa']:.3g}, ρ_Q {b['rho_Q']:.4f} (ρ(P) {b['spectral_radius']:.4f}), "
                f"ε {b['epsilon']:.3g}: steady bound κε/(1−ρ_Q) {b['steady_bound']:.3g} m, error at "
                f"end {b['error_at_end']:.3g} m {'inside' if b['inside'] else 'OUTSIDE'}",
            )
        )
    rows.append(("  reading", s.get("diagnosis", "")))
    return rows
