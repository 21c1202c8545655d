"""Parameter sets of the REMUS 100 plant, term by term from their sources (docs/remus.md §1).

* ``prestero``: T. Prestero, "Verification of a six-degree of freedom simulation model for the
  REMUS autonomous underwater vehicle", MSc thesis, MIT/WHOI, 2001: the combined nonlinear
  coefficients of its Appendix C tables (C.2 cross-flow drag, C.3 rolling resistance, C.4 body
  lift, C.5 added mass, C.6–C.8 added-mass cross terms, C.9 propeller, C.10 fins), W = 299 N,
  B = 306 N, z_g = 0.0196 m, I_xx = 0.177 kg m², fins ±13.6°, 3.86 N of thrust and −0.543 N m
  of propeller torque at 1500 rpm (both scaled with n|n| here, an assumption) and a ±9 N thrust
  limit (an assumption). ``prestero-neutral``: the same vehicle ballasted to B = W.
* ``fossen``: the component model of Fossen's PythonVehicleSimulator ``remus100`` and MSS
  ``remus100.m`` (Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed.,
  Wiley 2021, §8.4.2): prolate spheroid L = 1.6 m, d = 0.19 m, Lamb's k-factors (roll added
  inertia 0.3 I_x), linear damping from time constants (roll and pitch from damping ratios 0.3
  and 0.8 of the metacentric frequencies), the hull as a wing, strip-theory cross-flow drag,
  fins of 0.0133 m² at x = −L/2, a Wageningen-fit propeller (thrust K_T and torque K_Q, the
  torque scaled by 1/10 as in that model).

Both sets share the fin servo of the peer model (first-order lag 0.1 s) and carry a rate limit
and a stall angle (`RemusParams.fin_rate`, `RemusParams.fin_stall`, docs/remus.md §1.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

__all__ = [
    "PARAMETER_SETS",
    "UNITS",
    "FossenHull",
    "G",
    "PresteroHull",
    "RemusParams",
    "check_params",
    "params",
]

G = 9.81


@dataclass(frozen=True)
class PresteroHull:
    """Prestero's (2001) combined nonlinear maneuvering coefficients (SI units, his names).

    The equations of motion are the thesis' (4.1)–(4.6) with x_g = y_g = 0 (its appendix
    simulator REMUS.M); the p terms are the added-mass cross terms of Tables C.6 and C.8
    (Y_wp, Y_pq, Z_vp, Z_rp, M_vp, M_rp, N_wp, N_pq) and the rolling resistance K_pp of C.3.

    Fin signs, one convention for every parameter set (Fossen's): δ_r > 0 turns the vehicle to
    starboard (r > 0), δ_s > 0 pitches the nose down (a dive). The thesis' table gives
    Y_uuδr = 9.64 and N_uuδr = −6.15 for its own rudder angle, positive the other way (a
    positive thesis δ_r pushes the tail to starboard: a turn to port), so both are negated here;
    its stern-plane coefficients Z_uuδs = −9.64, M_uuδs = −6.15 already follow the convention.
    """

    X_uu: float = -1.62
    X_wq: float = -35.5
    X_qq: float = -1.93
    X_vr: float = 35.5
    X_rr: float = -1.93
    Y_vv: float = -1310.0
    Y_rr: float = 0.632
    Y_uv: float = -28.6
    Y_ur: float = 5.22
    Y_wp: float = 35.5
    Y_pq: float = 1.93
    Z_ww: float = -131.0
    Z_qq: float = -0.632
    Z_uw: float = -28.6
    Z_uq: float = -5.22
    Z_vp: float = -35.5
    Z_rp: float = 1.93
    K_pp: float = -0.130
    M_ww: float = 3.18
    M_qq: float = -188.0
    M_uw: float = 24.0
    M_uq: float = -2.0
    M_vp: float = -1.93
    M_rp: float = 4.86
    N_vv: float = -3.18
    N_rr: float = -94.0
    N_uv: float = -24.0
    N_ur: float = -2.0
    N_wp: float = -1.93
    N_pq: float = -4.86
    Y_uudr: float = -9.64  # thesis +9.64 for its δ_r (see above): negated, δ_r > 0 to starboard
    N_uudr: float = 6.15  # thesis −6.15
    Z_uuds: float = -9.64
    M_uuds: float = -6.15
    K_prop: float = -0.543  # N m at 1500 rpm (Table C.9)


@dataclass(frozen=True)
class FossenHull:
    """Fossen's (2021, §8.4.2) component model of the REMUS 100 hull and fins."""

    T_surge: float = 20.0  # linear-damping time constants (s) and roll, pitch damping ratios
    T_sway: float = 20.0
    T_heave: float = 20.0
    T_yaw: float = 1.0
    zeta_roll: float = 0.3
    zeta_pitch: float = 0.8
    cd_axial: float = 0.42  # Allen et al. (2000)
    oswald: float = 0.7  # Oswald efficiency of the hull as a wing
    cd_cross: float = 1.1977  # Hoerner's 2-D cross-flow drag coefficient at B/(2T) = 0.5
    strips: int = 20  # strip theory: 21 stations at −L/2 + i L/20, each of width L/20
    fin_area: float = 0.0133  # 2 × 0.00665 m² for the rudder and for the stern planes
    CL_rudder: float = 0.5
    CL_stern: float = 0.7
    prop_D: float = 0.14
    prop_t: float = 0.1  # thrust deduction
    KT_0: float = 0.4566  # Wageningen B-series fits (3 blades, blade-area ratio 0.718)
    KT_max: float = 0.1798
    KQ_0: float = 0.0700
    KQ_max: float = 0.0312
    Ja_max: float = 0.6632
    torque_scale: float = 0.1  # the model's propeller roll moment K_prop / 10


@dataclass(frozen=True)
class RemusParams:
    """Rigid body, added mass, hull model and actuators of one parameter set (SI units)."""

    name: str
    source: str
    hull: PresteroHull | FossenHull
    rho: float
    m: float
    L: float
    d: float
    W: float
    B: float
    zg: float
    Ixx: float
    Iyy: float
    Izz: float
    X_udot: float
    Y_vdot: float
    Z_wdot: float
    K_pdot: float
    M_qdot: float
    N_rdot: float
    Y_rdot: float
    Z_qdot: float
    M_wdot: float
    N_vdot: float
    delta_max: float  # fin limit (rad)
    n_max: float  # propeller limit (rpm), both directions
    fin_lag: float  # fin servo time constant (s)
    fin_rate: float  # fin servo rate limit (rad/s)
    fin_stall: float  # fin angle (rad) beyond which the lift grows no further
    prop_lag: float  # propeller time constant (s)
    top_speed: float  # m/s at n_max
    u_min: float  # fin effectiveness floor for the inversion (m/s)

    def thrust(self, n: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Propeller thrust (N) at shaft speed n (rpm) and vehicle speed (m/s)."""
        h = self.hull
        if isinstance(h, PresteroHull):
            s = n / 1500.0
            return 3.86 * s * np.abs(s)  # 3.86 N at 1500 rpm (thesis); n|n| scaling assumed
        nr = n / 60.0
        va = 0.944 * speed
        base = self.rho * h.prop_D**4 * h.KT_0 * np.abs(nr) * nr
        fwd = base + self.rho * h.prop_D**4 * (h.KT_max - h.KT_0) / h.Ja_max * (
            va / h.prop_D
        ) * np.abs(nr)
        return (1 - h.prop_t) * np.where(nr > 0, fwd, base)

    def torque(self, n: np.ndarray, speed: np.ndarray) -> np.ndarray:
        """Propeller roll moment on the hull (N m) at shaft speed n (rpm) and speed (m/s)."""
        h = self.hull
        if isinstance(h, PresteroHull):
            s = n / 1500.0
            return h.K_prop * s * np.abs(s)  # −0.543 N m at 1500 rpm; n|n| scaling assumed
        nr = n / 60.0
        va = 0.944 * speed
        base = self.rho * h.prop_D**5 * h.KQ_0 * np.abs(nr) * nr
        fwd = base + self.rho * h.prop_D**5 * (h.KQ_max - h.KQ_0) / h.Ja_max * (
            va / h.prop_D
        ) * np.abs(nr)
        return h.torque_scale * np.where(nr > 0, fwd, base)

    def propeller(self, n: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(`thrust`, `torque`) at once (the same advance-ratio terms)."""
        h = self.hull
        if isinstance(h, PresteroHull):
            s = n / 1500.0
            s2 = s * np.abs(s)
            return 3.86 * s2, h.K_prop * s2
        nr = n / 60.0
        an = np.abs(nr)
        base, adv = an * nr, (0.944 * speed / h.prop_D) * an / h.Ja_max
        fwd = nr > 0
        kt = h.KT_0 * base + np.where(fwd, (h.KT_max - h.KT_0) * adv, 0.0)
        kq = h.KQ_0 * base + np.where(fwd, (h.KQ_max - h.KQ_0) * adv, 0.0)
        d4 = self.rho * h.prop_D**4
        return (1 - h.prop_t) * d4 * kt, h.torque_scale * d4 * h.prop_D * kq

    def thrust_limits(self, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) propeller thrust at vehicle speed ``speed``."""
        s = np.asarray(speed, dtype=float)
        return self.thrust(np.full_like(s, -self.n_max), s), self.thrust(
            np.full_like(s, self.n_max), s
        )


UNITS = {
    "rho": "kg/m^3",
    "m": "kg",
    "L": "m",
    "d": "m",
    "W": "N",
    "B": "N",
    "zg": "m",
    "Ixx": "kg m^2",
    "Iyy": "kg m^2",
    "Izz": "kg m^2",
    "X_udot": "kg",
    "Y_vdot": "kg",
    "Z_wdot": "kg",
    "K_pdot": "kg m^2",
    "M_qdot": "kg m^2",
    "N_rdot": "kg m^2",
    "Y_rdot": "kg m",
    "Z_qdot": "kg m",
    "M_wdot": "kg m",
    "N_vdot": "kg m",
    "delta_max": "rad",
    "n_max": "rpm",
    "fin_lag": "s",
    "fin_rate": "rad/s",
    "fin_stall": "rad",
    "prop_lag": "s",
    "top_speed": "m/s",
    "u_min": "m/s",
}

FIN_STALL = math.radians(20.0)
"""Fin angle beyond which the lift no longer grows, both sets (rad); docs/remus.md §1.4."""


def servo_rate(delta_max: float, lag: float) -> float:
    """The fastest slew of a first-order fin servo within its limits: a reversal from one limit
    to the other starts at 2 δ_max / lag. Neither source gives a rate limit (docs/remus.md §1.4);
    this default makes the servo's own bound explicit and never binds."""
    return 2.0 * delta_max / lag


def _prestero() -> RemusParams:
    m = 30.48
    return RemusParams(
        name="prestero",
        source="Prestero, MIT/WHOI MSc thesis 2001 (combined nonlinear coefficients)",
        hull=PresteroHull(),
        rho=1030.0,
        m=m,
        L=1.33,
        d=0.191,
        W=299.0,
        B=306.0,
        zg=0.0196,
        Ixx=0.177,
        Iyy=3.45,
        Izz=3.45,
        X_udot=-0.93,
        Y_vdot=-35.5,
        Z_wdot=-35.5,
        K_pdot=-0.0704,
        M_qdot=-4.88,
        N_rdot=-4.88,
        Y_rdot=1.93,
        Z_qdot=-1.93,
        M_wdot=-1.93,
        N_vdot=1.93,
        delta_max=math.radians(13.6),
        n_max=1500.0 * math.sqrt(9.0 / 3.86),  # the ±9 N thrust limit (assumption)
        fin_lag=0.1,
        fin_rate=servo_rate(math.radians(13.6), 0.1),
        fin_stall=FIN_STALL,
        prop_lag=1.0,
        top_speed=math.sqrt(9.0 / 1.62),
        u_min=0.3,
    )


def _fossen() -> RemusParams:
    rho, L, diam = 1026.0, 1.6, 0.19
    a, b = L / 2, diam / 2
    m = 4.0 / 3.0 * math.pi * rho * a * b * b  # spheroid of the displaced volume
    Ix = 0.4 * m * b * b
    Iy = 0.2 * m * (a * a + b * b)
    e = math.sqrt(1 - (b / a) ** 2)
    log = math.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e * e) / (2 * e**3) * log
    k1 = alpha0 / (2 - alpha0)
    k2 = beta0 / (2 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2 - e * e) * (2 * e * e - (2 - e * e) * (beta0 - alpha0)))
    return RemusParams(
        name="fossen",
        source="Fossen, PythonVehicleSimulator remus100 / MSS remus100.m (Handbook 2021, §8.4.2)",
        hull=FossenHull(),
        rho=rho,
        m=m,
        L=L,
        d=diam,
        W=m * G,
        B=m * G,
        zg=0.02,
        Ixx=Ix,
        Iyy=Iy,
        Izz=Iy,
        X_udot=-m * k1,
        Y_vdot=-m * k2,
        Z_wdot=-m * k2,
        K_pdot=-0.3 * Ix,
        M_qdot=-kp * Iy,
        N_rdot=-kp * Iy,
        Y_rdot=0.0,
        Z_qdot=0.0,
        M_wdot=0.0,
        N_vdot=0.0,
        delta_max=math.radians(15.0),
        n_max=1525.0,
        fin_lag=0.1,
        fin_rate=servo_rate(math.radians(15.0), 0.1),
        fin_stall=FIN_STALL,
        prop_lag=1.0,
        top_speed=2.55,
        u_min=0.3,
    )


def _prestero_neutral() -> RemusParams:
    p = _prestero()
    return replace(
        p,
        name="prestero-neutral",
        source=p.source + ", ballasted to neutral buoyancy (B = W = 299 N)",
        B=p.W,
    )


PARAMETER_SETS = {"prestero": _prestero, "prestero-neutral": _prestero_neutral, "fossen": _fossen}


def check_params(p: RemusParams) -> None:
    """Signs, units and physical plausibility; raises ValueError naming the parameter.

    * every field listed in ``UNITS`` with a finite value;
    * masses, inertias, weights and limits positive; diagonal added mass negative;
    * near neutral buoyancy: |W − B| ≤ 5 % of W, and m within 50–105 % of ρ·(π d² L / 4);
    * the centre of gravity below the centre of buoyancy (0 < z_g < d/2): the hull rights itself
      in roll and pitch;
    * slender-body theory: −Y_v̇ and −Z_ẇ within a factor 2.5 of ρ π (d/2)² L;
    * pitch and yaw inertia within a factor 3 of m L² / 12, roll inertia within a factor 3 of a
      solid cylinder's m d² / 8; fin limits within (0°, 45°], the stall angle at or above them.
    """
    for f in fields(p):
        if f.name in ("name", "source", "hull"):
            continue
        if f.name not in UNITS:
            raise ValueError(f"{p.name}: parameter {f.name} has no declared unit")
        if not math.isfinite(getattr(p, f.name)):
            raise ValueError(f"{p.name}: {f.name} is not finite")
    for f in fields(p.hull):
        if not math.isfinite(getattr(p.hull, f.name)):
            raise ValueError(f"{p.name}: hull.{f.name} is not finite")
    for k in ("rho", "m", "L", "d", "W", "B", "Ixx", "Iyy", "Izz", "top_speed", "u_min", "n_max"):
        if getattr(p, k) <= 0:
            raise ValueError(f"{p.name}: {k} must be positive ({UNITS[k]})")
    if p.fin_rate <= 0:
        raise ValueError(f"{p.name}: fin_rate must be positive ({UNITS['fin_rate']})")
    for k in ("fin_lag", "prop_lag"):
        if getattr(p, k) < 0:
            raise ValueError(f"{p.name}: {k} must be >= 0 ({UNITS[k]})")
    for k in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot"):
        if getattr(p, k) >= 0:
            raise ValueError(f"{p.name}: {k} must be negative ({UNITS[k]})")
    if abs(p.W - p.B) > 0.05 * p.W:
        raise ValueError(f"{p.name}: W = {p.W} N and B = {p.B} N are not near neutral buoyancy")
    vol = math.pi * p.d**2 / 4 * p.L
    if not 0.5 <= p.m / (p.rho * vol) <= 1.05:
        raise ValueError(f"{p.name}: m = {p.m} kg is not near neutral buoyancy for L, d, rho")
    if not 0 < p.zg < p.d / 2:
        raise ValueError(
            f"{p.name}: zg must put the centre of gravity below the centre of buoyancy"
        )
    slender = p.rho * math.pi * (p.d / 2) ** 2 * p.L
    for k in ("Y_vdot", "Z_wdot"):
        ratio = -getattr(p, k) / slender
        if not 1 / 2.5 <= ratio <= 2.5:
            raise ValueError(f"{p.name}: {k} is {ratio:.2f}× the slender-body added mass")
    for k in ("Iyy", "Izz"):
        ratio = getattr(p, k) / (p.m * p.L**2 / 12)
        if not 1 / 3 <= ratio <= 3:
            raise ValueError(f"{p.name}: {k} is {ratio:.2f}× m L²/12")
    ratio = p.Ixx / (p.m * p.d**2 / 8)
    if not 1 / 3 <= ratio <= 3:
        raise ValueError(f"{p.name}: Ixx is {ratio:.2f}× m d²/8")
    if not 0 < p.delta_max <= math.radians(45):
        raise ValueError(f"{p.name}: delta_max must be in (0, 45°]")
    if not p.delta_max <= p.fin_stall <= math.radians(45):
        raise ValueError(f"{p.name}: fin_stall must be in [delta_max, 45°]")
    if isinstance(p.hull, PresteroHull):
        h = p.hull
        for k in ("X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr"):
            if getattr(h, k) >= 0:
                raise ValueError(f"{p.name}: hull.{k} must be negative (quadratic damping)")
        for k in ("Y_uudr", "N_uudr", "Z_uuds", "M_uuds"):
            if getattr(h, k) == 0:
                raise ValueError(f"{p.name}: hull.{k} must be non-zero")
        # a stern plane that pushes the tail up (Z < 0) must pitch the nose down (M < 0)
        if h.Z_uuds * h.M_uuds <= 0 or h.Y_uudr * h.N_uudr >= 0:
            raise ValueError(f"{p.name}: fin force and moment signs are inconsistent (fins aft)")


def params(name: str, **overrides: float) -> RemusParams:
    """A checked parameter set by name (``prestero``, ``prestero-neutral`` or ``fossen``),
    optionally modified."""
    try:
        p = PARAMETER_SETS[name]()
    except KeyError:
        raise ValueError(
            f"unknown parameter set {name!r} (known: {', '.join(PARAMETER_SETS)})"
        ) from None
    if overrides:
        p = replace(p, **overrides)  # type: ignore[arg-type]
    check_params(p)
    return p
