"""A 5-DOF torpedo AUV (REMUS 100) and the feedback linearization (5) of the paper.

State σ = [η, ν]: η = [x, y, z, θ, ψ] in the earth-fixed NED frame (z down), ν = [u, v, w, q, r]
in the body frame; roll is ignored (φ = p = 0, which a symmetric hull keeps) and g(η) = 0 for a
neutrally buoyant hull with the centre of gravity at the centre of buoyancy (paper §2.3).

    η̇ = J(η) ν,        M ν̇ + C(ν) ν + D(ν) ν = τ = γ(ν) ũ,        ũ = [T_u, T_v, T_w, δ_s, δ_r]   (1)–(2)

* M = M_RB + M_A = diag(m − X_u̇, m − Y_v̇, m − Z_ẇ, I_yy − M_q̇, I_zz − N_ṙ).
* C(ν)ν: rigid-body and added-mass Coriolis/centripetal terms, including the Munk moments
  (Z_ẇ − X_u̇)uw in pitch and (X_u̇ − Y_v̇)uv in yaw; νᵀC(ν)ν = 0, so C does no work.
* D(ν)ν = −[X_uu|u|u, Y_vv|v|v, Z_ww|w|w, M_qq|q|q, N_rr|r|r] (quadratic drag, dissipative).
* γ(ν): propeller thrust T_u in surge; stern planes Z_uuδs u²δ_s (heave) and M_uuδs u²δ_s
  (pitch); rudder Y_uuδr u²δ_r (sway) and N_uuδr u²δ_r (yaw); T_v and T_w are **virtual**
  thrusters in sway and heave: a REMUS has none (three actuators: propeller, rudder, stern
  planes), the paper's full actuation assumes them, and every report labels them virtual.

Feedback linearization (5): with y = η, ÿ = J̇ν + J M⁻¹(γũ − Cν − Dν) = B(σ) + Γ(σ)ũ, so
ũ = Γ⁻¹(u − B) gives ÿ = u exactly (the double integrator (6)) wherever Γ is invertible. Γ is
singular when the fins have no flow (u = 0) and J when θ = ±90°. Fallback, documented and
counted: the inversion uses the fin effectiveness at max(|u|, u_min) (u_min per parameter set),
so below u_min the fins deliver less than demanded and the linearization is not exact; θ within
1° of ±90° stops the simulation with a clear error. Nothing ever returns NaN.

Parameter sets (select with ``params=``):

* ``prestero`` (default): T. Prestero, "Verification of a six-degree of freedom simulation model
  for the REMUS autonomous underwater vehicle", MSc thesis, MIT/WHOI, 2001 (values as collected
  in Fossen's MSS ``remus100.m``): m = 30.48 kg, L = 1.33 m, d = 0.191 m, fins ±13.6°.
  Thrust limit ±9 N is an assumption (about 2.3 m/s top speed with X_uu = −1.62 kg/m); the
  thesis gives 3.86 N at 1500 rpm (1.54 m/s).
* ``fossen``: Fossen's PythonVehicleSimulator ``remus100.py`` (Fossen, Handbook of Marine Craft
  Hydrodynamics and Motion Control, 2nd ed., Wiley 2021, §8.4.2): a prolate spheroid of
  L = 1.6 m, d = 0.19 m, ρ = 1026 kg/m³ (m ≈ 31 kg), added mass from Lamb's k-factors, axial drag
  C_d = 0.42, cross-flow drag C_d = 1.1 (Hoerner, assumed here for the quadratic coefficients),
  rudder 0.10×0.05 m² with C_L = 0.5 and stern planes 2×0.10×0.05 m² with C_L = 0.7 at x = −L/2,
  fins ±30° (the version read; earlier versions use ±15°), propeller thrust at 1525 rpm from the
  linear K_T(J_a) fit (about 41 N at 2.5 m/s). Drag and fin effectiveness differ from Prestero's
  by factors of 3–7.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["PARAMETER_SETS", "PlantError", "Remus100", "RemusParams", "check_params", "params"]


_COS_LIMIT = math.sin(math.radians(1.0))  # |cos θ| below this: within 1° of ±90° pitch


class PlantError(RuntimeError):
    """The plant left the region where its model is valid (e.g. pitch at ±90°)."""


@dataclass(frozen=True)
class RemusParams:
    """Rigid-body, hydrodynamic and actuator parameters (SI units, see ``UNITS``)."""

    name: str
    source: str
    rho: float  # water density
    m: float
    L: float
    d: float
    Iyy: float
    Izz: float
    X_udot: float
    Y_vdot: float
    Z_wdot: float
    M_qdot: float
    N_rdot: float
    X_uu: float
    Y_vv: float
    Z_ww: float
    M_qq: float
    N_rr: float
    Y_uudr: float
    N_uudr: float
    Z_uuds: float
    M_uuds: float
    delta_max: float  # fin limit (rad)
    thrust_static: float  # propeller thrust at full rpm and zero speed (N)
    thrust_slope: float  # change of full-rpm thrust per m/s of speed (N s/m), <= 0
    thrust_reverse: float  # largest braking thrust (N), >= 0
    top_speed: float  # m/s
    u_min: float  # fin effectiveness floor for the inversion (m/s)

    def thrust_limits(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) propeller thrust at surge speed u."""
        hi = np.maximum(self.thrust_static + self.thrust_slope * np.maximum(u, 0.0), 0.0)
        return np.full_like(hi, -self.thrust_reverse), hi


UNITS = {
    "rho": "kg/m^3",
    "m": "kg",
    "L": "m",
    "d": "m",
    "Iyy": "kg m^2",
    "Izz": "kg m^2",
    "X_udot": "kg",
    "Y_vdot": "kg",
    "Z_wdot": "kg",
    "M_qdot": "kg m^2",
    "N_rdot": "kg m^2",
    "X_uu": "kg/m",
    "Y_vv": "kg/m",
    "Z_ww": "kg/m",
    "M_qq": "kg m^2",
    "N_rr": "kg m^2",
    "Y_uudr": "kg/(m rad)",
    "N_uudr": "kg/rad",
    "Z_uuds": "kg/(m rad)",
    "M_uuds": "kg/rad",
    "delta_max": "rad",
    "thrust_static": "N",
    "thrust_slope": "N s/m",
    "thrust_reverse": "N",
    "top_speed": "m/s",
    "u_min": "m/s",
}


def _prestero() -> RemusParams:
    return RemusParams(
        name="prestero",
        source="Prestero, MIT/WHOI MSc thesis 2001 (as in Fossen's MSS remus100.m)",
        rho=1030.0,
        m=30.48,
        L=1.33,
        d=0.191,
        Iyy=3.45,
        Izz=3.45,
        X_udot=-0.93,
        Y_vdot=-35.5,
        Z_wdot=-35.5,
        M_qdot=-4.88,
        N_rdot=-4.88,
        X_uu=-1.62,
        Y_vv=-1310.0,
        Z_ww=-131.0,
        M_qq=-188.0,
        N_rr=-94.0,
        Y_uudr=9.64,
        N_uudr=-6.15,
        Z_uuds=-9.64,
        M_uuds=-6.15,
        delta_max=math.radians(13.6),
        thrust_static=9.0,
        thrust_slope=0.0,
        thrust_reverse=9.0,
        top_speed=2.3,
        u_min=0.3,
    )


def _fossen() -> RemusParams:
    rho, L, diam = 1026.0, 1.6, 0.19
    a, b = L / 2, diam / 2
    m = 4.0 / 3.0 * math.pi * rho * a * b * b  # spheroid of the displaced volume
    Iy = 0.2 * m * (a * a + b * b)
    e = math.sqrt(1 - (b / a) ** 2)
    log = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e * e) / (2 * e**3) * log
    k1 = alpha0 / (2 - alpha0)
    k2 = beta0 / (2 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2 - e * e) * (2 * e * e - (2 - e * e) * (beta0 - alpha0)))
    cd_axial, cd_cross = 0.42, 1.1
    q_r = 0.5 * rho * (0.10 * 0.05) * 0.5  # rudder: ½ρ A C_L
    q_s = 0.5 * rho * (2 * 0.10 * 0.05) * 0.7  # stern planes
    # propeller (1 − t) ρ D⁴ (K_T0 n² + (K_Tmax − K_T0)/J_max · (0.944 U/D) n) at 1525 rpm
    D_p, n_rps, t_p = 0.14, 1525 / 60, 0.1
    kt0, ktmax, jmax = 0.4566, 0.1798, 0.6632
    static = (1 - t_p) * rho * D_p**4 * kt0 * n_rps**2
    slope = (1 - t_p) * rho * D_p**4 * (ktmax - kt0) / jmax * (0.944 / D_p) * n_rps
    return RemusParams(
        name="fossen",
        source="Fossen, PythonVehicleSimulator remus100.py (Handbook 2021, §8.4.2)",
        rho=rho,
        m=m,
        L=L,
        d=diam,
        Iyy=Iy,
        Izz=Iy,
        X_udot=-m * k1,
        Y_vdot=-m * k2,
        Z_wdot=-m * k2,
        M_qdot=-kp * Iy,
        N_rdot=-kp * Iy,
        X_uu=-0.5 * rho * cd_axial * math.pi * b * b,
        Y_vv=-0.5 * rho * cd_cross * diam * L,
        Z_ww=-0.5 * rho * cd_cross * diam * L,
        M_qq=-0.5 * rho * cd_cross * diam * 2 * a**4 / 4,
        N_rr=-0.5 * rho * cd_cross * diam * 2 * a**4 / 4,
        Y_uudr=-q_r,
        N_uudr=(-a) * (-q_r),
        Z_uuds=-q_s,
        M_uuds=(-a) * (-q_s),
        delta_max=math.radians(30.0),
        thrust_static=static,
        thrust_slope=slope,
        thrust_reverse=static,
        top_speed=2.5,
        u_min=0.3,
    )


PARAMETER_SETS = {"prestero": _prestero, "fossen": _fossen}


def check_params(p: RemusParams) -> None:
    """Signs, units and physical plausibility; raises ValueError naming the parameter.

    * every field listed in ``UNITS`` with a finite value;
    * masses and inertias positive, added-mass derivatives and drag coefficients negative;
    * neutral buoyancy: m within 50–105 % of ρ·(cylinder volume π d² L / 4);
    * slender-body theory: −Y_v̇ and −Z_ẇ within a factor 2.5 of ρ π (d/2)² L;
    * inertia within a factor 3 of m L² / 12; fin limits within (0°, 45°].
    """
    for f in fields(p):
        if f.name in ("name", "source"):
            continue
        if f.name not in UNITS:
            raise ValueError(f"{p.name}: parameter {f.name} has no declared unit")
        if not math.isfinite(getattr(p, f.name)):
            raise ValueError(f"{p.name}: {f.name} is not finite")
    for k in ("rho", "m", "L", "d", "Iyy", "Izz", "top_speed", "u_min", "thrust_static"):
        if getattr(p, k) <= 0:
            raise ValueError(f"{p.name}: {k} must be positive ({UNITS[k]})")
    for k in (
        "X_udot",
        "Y_vdot",
        "Z_wdot",
        "M_qdot",
        "N_rdot",
        "X_uu",
        "Y_vv",
        "Z_ww",
        "M_qq",
        "N_rr",
    ):
        if getattr(p, k) >= 0:
            raise ValueError(f"{p.name}: {k} must be negative ({UNITS[k]})")
    for k in ("Y_uudr", "N_uudr", "Z_uuds", "M_uuds"):
        if getattr(p, k) == 0:
            raise ValueError(f"{p.name}: {k} must be non-zero ({UNITS[k]})")
    vol = math.pi * p.d**2 / 4 * p.L
    if not 0.5 <= p.m / (p.rho * vol) <= 1.05:
        raise ValueError(f"{p.name}: m = {p.m} kg is not near neutral buoyancy for L, d, rho")
    slender = p.rho * math.pi * (p.d / 2) ** 2 * p.L
    for k in ("Y_vdot", "Z_wdot"):
        ratio = -getattr(p, k) / slender
        if not 1 / 2.5 <= ratio <= 2.5:
            raise ValueError(f"{p.name}: {k} is {ratio:.2f}× the slender-body added mass")
    for k in ("Iyy", "Izz"):
        ratio = getattr(p, k) / (p.m * p.L**2 / 12)
        if not 1 / 3 <= ratio <= 3:
            raise ValueError(f"{p.name}: {k} is {ratio:.2f}× m L²/12")
    if not 0 < p.delta_max <= math.radians(45):
        raise ValueError(f"{p.name}: delta_max must be in (0, 45°]")
    if p.thrust_slope > 0 or p.thrust_reverse < 0:
        raise ValueError(f"{p.name}: thrust_slope must be <= 0 and thrust_reverse >= 0")


def params(name: str) -> RemusParams:
    """A checked parameter set by name (``prestero`` or ``fossen``)."""
    try:
        p = PARAMETER_SETS[name]()
    except KeyError:
        raise ValueError(
            f"unknown parameter set {name!r} (known: {', '.join(PARAMETER_SETS)})"
        ) from None
    check_params(p)
    return p


class Remus100:
    """The 5-DOF model, vectorized over vehicles: arrays are (n, 5)."""

    def __init__(self, p: RemusParams) -> None:
        self.p = p
        self.Mdiag = np.array(
            [p.m - p.X_udot, p.m - p.Y_vdot, p.m - p.Z_wdot, p.Iyy - p.M_qdot, p.Izz - p.N_rdot]
        )

    # ---------------------------------------------------------------- kinematics

    @staticmethod
    def _check_pitch(eta: np.ndarray) -> None:
        if np.any(np.abs(np.cos(eta[:, 3])) < math.sin(math.radians(1.0))):
            raise PlantError("pitch reached ±90°: the Euler-angle kinematics J(η) are singular")

    def J(self, eta: np.ndarray) -> np.ndarray:
        """η̇ = J(η) ν with φ = 0 (n, 5, 5)."""
        th, ps = eta[:, 3], eta[:, 4]
        ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
        J = np.zeros((eta.shape[0], 5, 5))
        J[:, 0, 0], J[:, 0, 1], J[:, 0, 2] = cp * ct, -sp, cp * st
        J[:, 1, 0], J[:, 1, 1], J[:, 1, 2] = sp * ct, cp, sp * st
        J[:, 2, 0], J[:, 2, 2] = -st, ct
        J[:, 3, 3] = 1.0
        J[:, 4, 4] = 1.0 / ct
        return J

    @staticmethod
    def eta_dot(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """J(η) ν written out (J is a rotation and a diagonal block: no matrix products)."""
        th, ps = eta[:, 3], eta[:, 4]
        ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
        u, v, w, q, r = nu.T
        out = np.empty_like(nu)
        out[:, 0] = cp * ct * u - sp * v + cp * st * w
        out[:, 1] = sp * ct * u + cp * v + sp * st * w
        out[:, 2] = -st * u + ct * w
        out[:, 3] = q
        out[:, 4] = r / ct
        return out

    @staticmethod
    def J_inverse_apply(eta: np.ndarray, y: np.ndarray) -> np.ndarray:
        """J(η)⁻¹ y: the transpose of the rotation block, and cos θ on the heading channel."""
        th, ps = eta[:, 3], eta[:, 4]
        ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
        a, b, c = y[:, 0], y[:, 1], y[:, 2]
        out = np.empty_like(y)
        out[:, 0] = cp * ct * a + sp * ct * b - st * c
        out[:, 1] = -sp * a + cp * b
        out[:, 2] = cp * st * a + sp * st * b + ct * c
        out[:, 3] = y[:, 3]
        out[:, 4] = y[:, 4] * ct
        return out

    def Jdot_nu(self, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """J̇(η, η̇) ν with θ̇ = q and ψ̇ = r / cos θ."""
        th, ps = eta[:, 3], eta[:, 4]
        ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
        u, v, w, q, r = nu.T
        thd, psd = q, r / ct
        out = np.zeros_like(nu)
        # d/dt of the rotation part, applied to [u, v, w]
        out[:, 0] = (
            (-sp * psd * ct - cp * st * thd) * u
            - cp * psd * v
            + (-sp * psd * st + cp * ct * thd) * w
        )
        out[:, 1] = (
            (cp * psd * ct - sp * st * thd) * u - sp * psd * v + (cp * psd * st + sp * ct * thd) * w
        )
        out[:, 2] = -ct * thd * u - st * thd * w
        out[:, 4] = r * st * thd / (ct * ct)
        return out

    # ---------------------------------------------------------------- kinetics

    def coriolis_damping(self, nu: np.ndarray) -> np.ndarray:
        """C(ν)ν + D(ν)ν (n, 5)."""
        p = self.p
        u, v, w, q, r = nu.T
        c = np.empty_like(nu)
        c[:, 0] = p.m * (q * w - r * v) - p.Z_wdot * w * q + p.Y_vdot * v * r
        c[:, 1] = p.m * r * u - p.X_udot * u * r
        c[:, 2] = -p.m * q * u + p.X_udot * u * q
        c[:, 3] = (p.Z_wdot - p.X_udot) * u * w
        c[:, 4] = (p.X_udot - p.Y_vdot) * u * v
        drag = np.array([p.X_uu, p.Y_vv, p.Z_ww, p.M_qq, p.N_rr])
        return c - drag * np.abs(nu) * nu

    def forces(self, nu: np.ndarray, ut: np.ndarray) -> np.ndarray:
        """τ = γ(ν) ũ with the true fin effectiveness u² (n, 5)."""
        p = self.p
        u2 = nu[:, 0] ** 2
        tau = np.empty_like(ut)
        tau[:, 0] = ut[:, 0]
        tau[:, 1] = ut[:, 1] + p.Y_uudr * u2 * ut[:, 4]
        tau[:, 2] = ut[:, 2] + p.Z_uuds * u2 * ut[:, 3]
        tau[:, 3] = p.M_uuds * u2 * ut[:, 3]
        tau[:, 4] = p.N_uudr * u2 * ut[:, 4]
        return tau

    def nu_dot(self, nu: np.ndarray, ut: np.ndarray) -> np.ndarray:
        return (self.forces(nu, ut) - self.coriolis_damping(nu)) / self.Mdiag

    def kinetic_energy(self, nu: np.ndarray) -> np.ndarray:
        return 0.5 * (self.Mdiag * nu * nu).sum(axis=1)

    # ---------------------------------------------------------------- linearization (5)

    def linearize(
        self, eta: np.ndarray, nu: np.ndarray, accel: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """ũ = Γ(σ)⁻¹(u − B(σ)) for the desired ÿ = ``accel`` (NED), and the low-speed mask.

        τ = M J⁻¹(ÿ − J̇ν) + C(ν)ν + D(ν)ν, then ũ = γ⁻¹ τ with the fin effectiveness evaluated
        at max(|u|, u_min) (the documented fallback where Γ would be singular). Written out with
        the trigonometry computed once (this runs four times per integration substep);
        `linearize_reference` is the same with explicit matrices.
        """
        p = self.p
        th, ps = eta[:, 3], eta[:, 4]
        ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
        if np.any(np.abs(ct) < _COS_LIMIT):
            raise PlantError("pitch reached ±90°: the Euler-angle kinematics J(η) are singular")
        u, v, w, q, r = nu.T
        psd = r / ct
        # ÿ − J̇ν (J̇ν as in `Jdot_nu`)
        a0 = accel[:, 0] - (
            (-sp * psd * ct - cp * st * q) * u - cp * psd * v + (-sp * psd * st + cp * ct * q) * w
        )
        a1 = accel[:, 1] - (
            (cp * psd * ct - sp * st * q) * u - sp * psd * v + (cp * psd * st + sp * ct * q) * w
        )
        a2 = accel[:, 2] - (-ct * q * u - st * q * w)
        a4 = accel[:, 4] - r * st * q / (ct * ct)
        # ν̇ = J⁻¹(…): transpose of the rotation, cos θ on the heading channel
        cd = self.coriolis_damping(nu)
        Md = self.Mdiag
        tau = np.empty_like(nu)
        tau[:, 0] = Md[0] * (cp * ct * a0 + sp * ct * a1 - st * a2) + cd[:, 0]
        tau[:, 1] = Md[1] * (-sp * a0 + cp * a1) + cd[:, 1]
        tau[:, 2] = Md[2] * (cp * st * a0 + sp * st * a1 + ct * a2) + cd[:, 2]
        tau[:, 3] = Md[3] * accel[:, 3] + cd[:, 3]
        tau[:, 4] = Md[4] * (a4 * ct) + cd[:, 4]
        speed = np.abs(u)
        low = speed < p.u_min
        u2 = np.maximum(speed, p.u_min) ** 2
        ut = np.empty_like(tau)
        ut[:, 3] = tau[:, 3] / (p.M_uuds * u2)  # δ_s
        ut[:, 4] = tau[:, 4] / (p.N_uudr * u2)  # δ_r
        ut[:, 0] = tau[:, 0]  # T_u
        ut[:, 1] = tau[:, 1] - p.Y_uudr * u2 * ut[:, 4]  # T_v (virtual)
        ut[:, 2] = tau[:, 2] - p.Z_uuds * u2 * ut[:, 3]  # T_w (virtual)
        return ut, low

    def linearize_reference(self, eta: np.ndarray, nu: np.ndarray, accel: np.ndarray) -> np.ndarray:
        """The same inversion with explicit matrices (J, J̇ν, γ): the test oracle for `linearize`."""
        p = self.p
        nud = np.linalg.solve(self.J(eta), (accel - self.Jdot_nu(eta, nu))[:, :, None])[:, :, 0]
        tau = self.Mdiag * nud + self.coriolis_damping(nu)
        u2 = np.maximum(np.abs(nu[:, 0]), p.u_min) ** 2
        out = np.empty_like(tau)
        for i in range(tau.shape[0]):
            g = np.zeros((5, 5))
            g[0, 0] = g[1, 1] = g[2, 2] = 1.0
            g[1, 4] = p.Y_uudr * u2[i]
            g[2, 3] = p.Z_uuds * u2[i]
            g[3, 3] = p.M_uuds * u2[i]
            g[4, 4] = p.N_uudr * u2[i]
            out[i] = np.linalg.solve(g, tau[i])
        return out

    def saturate(self, nu: np.ndarray, ut: np.ndarray) -> np.ndarray:
        """Fins within ±δ_max, propeller within its thrust envelope; T_v, T_w are virtual (free)."""
        p = self.p
        out = ut.copy()
        lo, hi = p.thrust_limits(nu[:, 0])
        out[:, 0] = np.clip(out[:, 0], lo, hi)
        out[:, 3:] = np.clip(out[:, 3:], -p.delta_max, p.delta_max)
        return out

    def limits(self, nu: np.ndarray) -> np.ndarray:
        """Upper magnitude limit per input (inf for the virtual T_v, T_w), (n, 5)."""
        p = self.p
        lo, hi = p.thrust_limits(nu[:, 0])
        lim = np.empty_like(nu)
        lim[:, 0] = np.maximum(hi, -lo)
        lim[:, 1:3] = np.inf
        lim[:, 3:] = p.delta_max
        return lim
