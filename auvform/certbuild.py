"""Certificates from verdicts: the records a `auvform.certification.CertifyResult` rests on.

`auvform.certificate` reads and writes the file format and imports nothing of the solver; this
module turns a result's evidence into records (quadratic, per-mode, dwell, path-dependent,
exact-schur, witness, unreachable; the large fleets' records come ready-made from
`auvform.sparserecords`), which `auvform.gate.save_certificate` verifies before writing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from auvform.certificate import (
    GAMMA_DIGITS,
    Certificate,
    CertificateRecord,
    FleetData,
    ModeRef,
    RationalMatrix,
    fleet_data,
    fleet_hash,
    rate_below_one,
    round_up,
)

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from auvform.config import FleetConfig

__all__ = [
    "certificate_from_result",
    "dwell_record",
    "quadratic_record",
    "rate_above_one",
    "round_down",
]


def _all_modes(data: FleetData) -> list[ModeRef]:
    """Every mode of the fleet, topology-major then by delay (`auvform.certification.modes`)."""
    delays: Sequence[int | None] = (
        [None] if data.delay is None else list(range(data.delay[0], data.delay[1] + 1))
    )
    return [ModeRef(t.name, d) for t in data.topologies for d in delays]


def _scaled(mats: Sequence[np.ndarray]) -> tuple[RationalMatrix, ...]:
    """One common scale for the matrices of a record (a dwell record's P_i compare to each other)."""
    import numpy as np

    scale = max(float(np.max(np.abs(M))) for M in mats)
    return tuple(RationalMatrix.from_floats(M, scale) for M in mats)


def certificate_from_result(result: Any, fleet: FleetConfig) -> Certificate | None:
    """Adapter from a `auvform.certification.CertifyResult` to a certificate, or None.

    Each ``CertificateEvidence`` of the result becomes a record: ``quadratic`` (one P common to
    its modes), ``per-mode`` (collected into one record, a P and a rate per mode) and ``dwell``
    (`auvform.switching.DwellCertificate`: one P per topology; the record's rate is the larger
    of its per-topology rates and the τ-th root of its switch bound, docs/certificates.md,
    "dwell"). Modes proven Schur stable by the exact test (a holding ``exact`` check, method
    "exact" or "per-mode") become an ``exact-schur`` record, which the verifier recomputes
    itself. Evidence holding its record (``enclosure``, ``components``, ``block-witness``: large
    fleets and strongly connected components, built by `auvform.sparserecords`) gives that
    record; a rejection without one becomes a ``witness`` record (`_witness_certificate`). A result with a
    non-empty ``certificate_records`` attribute (a tuple of `CertificateRecord`) is taken as
    it is. Returns None if there is nothing to store (a bound from products, which keeps no
    quadratic function). A block-assembled P (`QuadraticCertificate.scale`) is stored as P̂
    with the exponents of D (``CertificateRecord.scale``).
    """
    direct = getattr(result, "certificate_records", None)
    if direct:  # certify filled the records itself
        data = fleet_data(fleet)
        return Certificate(data, fleet_hash(data), tuple(direct), _created_by())
    if getattr(result, "verdict", None) == "rejected":
        given = [e.record for e in getattr(result, "certificates", ()) if e.record is not None]
        if not given:
            return _witness_certificate(result, fleet)
        data = fleet_data(fleet)
        return Certificate(data, fleet_hash(data), (given[0],), _created_by())
    if getattr(result, "verdict", None) != "certified":
        return None
    data = fleet_data(fleet)
    d_max = None if data.delay is None else data.delay[1]
    records: list[CertificateRecord] = []
    singles: list[tuple[ModeRef, Any]] = []
    for ev in getattr(result, "certificates", ()):
        modes = tuple(ModeRef(m.topology, m.delay) for m in ev.modes)
        if ev.record is not None:  # built by the decider (`auvform.sparserecords`)
            records.append(ev.record)
        elif ev.kind == "quadratic" and ev.quadratic is not None:
            records.append(quadratic_record(ev.quadratic, modes, d_max))
        elif ev.kind == "path-dependent" and ev.graph is not None and ev.max_increase:
            records.append(
                CertificateRecord(
                    "path-dependent",
                    modes,
                    d_max,
                    (rate_below_one(ev.graph.gamma),),
                    _scaled(list(ev.graph.P)),  # one scale: the P_d are compared to each other
                    max_increase=int(ev.max_increase),
                )
            )
        elif ev.kind == "per-mode" and ev.quadratic is not None and len(modes) == 1:
            singles.append((modes[0], ev.quadratic))
        elif ev.kind == "dwell" and ev.dwell is not None:
            dc = ev.dwell
            tau = int(dc.tau)
            rate = max([*(float(g) for g in dc.gammas), float(dc.switch) ** (1.0 / tau)])
            if not rate < 1:
                return None
            rec = CertificateRecord(
                "dwell", modes, d_max, (rate_below_one(rate),), _scaled(list(dc.Ps)), tau
            )
            if data.delay is None and data.dwell:  # its own P_i may prove a better rate
                own = dwell_record(fleet, data.dwell)
                if own is not None and own.gammas[0] < rec.gammas[0]:
                    rec = own
            records.append(rec)
        else:  # a kind this format does not know: no partial certificate
            return None
    if singles:
        records.append(
            CertificateRecord(
                "per-mode",
                tuple(m for m, _ in singles),
                d_max,
                tuple(rate_below_one(c.gamma) for _, c in singles),
                tuple(_scaled([c.P])[0] for _, c in singles),
            )
        )
    exact = result.check("exact") if hasattr(result, "check") else None
    if exact is not None and exact.holds:
        by_label = {
            _label(m): m for m in _all_modes(data)
        }  # the labels of `auvform.certification.ModeRef`
        ex_modes = [
            by_label[str(lab)] for lab in exact.data.get("modes", []) if str(lab) in by_label
        ]
        if ex_modes:
            records.append(CertificateRecord("exact-schur", tuple(ex_modes), d_max, ()))
    dwell = result.check("dwell") if hasattr(result, "check") else None
    if not records and dwell is not None and dwell.holds and data.dwell and data.delay is None:
        fallback = dwell_record(fleet, data.dwell)
        if fallback is not None:
            records.append(fallback)
    if not records:
        return None
    return Certificate(data, fleet_hash(data), tuple(records), _created_by())


def _created_by() -> str:
    from auvform._version import __version__

    return f"auvform {__version__}"


def quadratic_record(c: Any, modes: tuple[ModeRef, ...], d_max: int | None) -> CertificateRecord:
    """A `auvform.switching.QuadraticCertificate` as a ``quadratic`` record."""
    import numpy as np

    stored, exps = c.P, None
    if c.scale is not None:  # P = D P̂ D: store P̂ and the exponents of D (d = 0.5·2^e)
        Ph = c.P / np.outer(c.scale, c.scale)
        stored, exps = (Ph + Ph.T) / 2, tuple(int(e) - 1 for e in np.frexp(c.scale)[1])
    rate = (rate_below_one(c.gamma),)
    return CertificateRecord("quadratic", modes, d_max, rate, _scaled([stored]), scale=exps)


def _label(m: ModeRef) -> str:
    """``str`` of the same mode as an `auvform.certification.ModeRef` ("t", or "t@d")."""
    return m.topology if m.delay is None else f"{m.topology}@{m.delay}"


def round_down(x: float, digits: int = GAMMA_DIGITS) -> Fraction:
    """The largest multiple of 10^−digits that is ≤ x."""
    q = 10**digits
    return Fraction(math.floor(Fraction(x) * q), q)


def rate_above_one(x: float) -> Fraction | None:
    """`round_down` with as few digits (7 to 15) as keep a growth x > 1 above 1, or None when
    x is too close to 1 (or below it) for any of them."""
    for digits in range(GAMMA_DIGITS, 16):
        r = round_down(x, digits)
        if r > 1:
            return r
    return None


def _witness_certificate(result: Any, fleet: FleetConfig) -> Certificate | None:
    """A rejection: an ``unreachable`` record, or the witness as a mode sequence (time order)
    with a growth g > 1 per step.

    ``unreachable``: the topology held, whose mode has the eigenvalue 1 exactly (the error of an
    unreachable follower never decays; `auvform.verify` proves det(A − I) = 0 and the missing
    path); ``eigenvalue``: the topology held, g = ρ rounded down; ``delay`` / ``switching`` /
    ``switching-delay``: the periodic sequence; ``dwell``: its runs, sample by sample;
    ``product``: a stored witness re-verified by the gate. For periodic sequences g is the
    proven growth per step (else the estimated one) rounded down with enough digits to stay
    above 1 (`rate_above_one`); a growth that does not is not stored (None).
    `auvform.verify` proves ρ(Π) ≥ g^k exactly.
    """
    from auvform.report.evidence import witness_to_dict

    typed = getattr(result, "witness", None)
    w = typed if isinstance(typed, Mapping) else witness_to_dict(typed)
    if not isinstance(w, Mapping):
        return None
    data = fleet_data(fleet)
    d_max = None if data.delay is None else data.delay[1]
    top0 = data.topologies[0].name

    def proven(*keys: str) -> Fraction | None:
        for k in ("proven_growth", *keys):
            if w.get(k) is not None:
                return rate_above_one(float(w[k]))
        return None

    kind = w.get("kind")
    growth: Fraction | None
    if kind == "unreachable":
        rec = CertificateRecord("unreachable", (ModeRef(str(w["topology"]), d_max),), d_max, ())
        return Certificate(data, fleet_hash(data), (rec,), _created_by())
    if kind == "eigenvalue":
        seq = [ModeRef(str(w["topology"]), d_max)]
        growth = rate_above_one(float(w["rho"]))
    elif kind == "delay":
        seq = [ModeRef(str(w.get("topology") or top0), int(d)) for d in w["sequence"]]
        growth = proven("growth", "rho")
    elif kind == "switching":
        seq = [ModeRef(str(t), None) for t in w["sequence"]]
        growth = proven("growth")
    elif kind in ("switching-delay", "product"):
        seq = [ModeRef(str(x["topology"]), x["delay"]) for x in w["sequence"]]
        growth = proven("growth")
    elif kind == "dwell":
        seq = [
            ModeRef(str(r["topology"]), r["delay"])
            for r in w["runs"]
            for _ in range(int(r["samples"]))
        ]
        growth = proven()
    else:
        return None
    if growth is None:
        return None
    rec = CertificateRecord("witness", tuple(seq), d_max, (growth,))
    return Certificate(data, fleet_hash(data), (rec,), _created_by())


def dwell_record(fleet: FleetConfig, tau: int) -> CertificateRecord | None:
    """Multiple Lyapunov functions for topology switching with dwell ≥ τ (no delay), or None.

    Per topology P_i solves (A_i/r)ᵀP_i(A_i/r) − P_i = −I for r between ρ(A_i) and 1; the rate
    is the larger of max_i ‖A_i‖_{P_i} and max_{i≠j} (gain of A_i^τ from P_i to P_j)^{1/τ}
    (docs/certificates.md, "dwell"), computed in floating point on the rounded P_i; the best of
    a few r is returned if its rate is below 1. `auvform.verify` then proves it.
    """
    import numpy as np
    import scipy.linalg as sla

    from auvform.spectra import closed_loop_matrix

    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    As = [closed_loop_matrix(t.M, g.alpha, g.beta, g.T) for t in fleet.topologies]
    rhos = [float(np.max(np.abs(np.linalg.eigvals(A)))) for A in As]
    if len(As) < 2 or any(not r < 1 for r in rhos):
        return None
    powers = [np.linalg.matrix_power(A, tau) for A in As]
    best: tuple[float, tuple[RationalMatrix, ...]] | None = None
    for f in (0.1, 0.3, 0.5, 0.7, 0.9):
        Ps = []
        for A, rho in zip(As, rhos):
            r = rho + f * (1.0 - rho)
            try:
                X = sla.solve_discrete_lyapunov((A / r).T, np.eye(A.shape[0]))
            except (np.linalg.LinAlgError, ValueError):
                break
            Ps.append((X + X.T) / 2.0)
        if len(Ps) != len(As) or not all(np.all(np.isfinite(P)) for P in Ps):
            continue
        Rs = _scaled(Ps)
        Pf = [R.to_float() for R in Rs]
        try:
            rate = 0.0
            for i, (A, Ak) in enumerate(zip(As, powers)):
                lam = sla.eigh(A.T @ Pf[i] @ A, Pf[i], eigvals_only=True)[-1]
                rate = max(rate, float(lam) ** 0.5)
                for j in range(len(As)):
                    if j != i:
                        mu = sla.eigh(Ak.T @ Pf[j] @ Ak, Pf[i], eigvals_only=True)[-1]
                        rate = max(rate, float(max(mu, 0.0)) ** (1.0 / (2 * tau)))
        except (np.linalg.LinAlgError, ValueError):
            continue
        if best is None or rate < best[0]:
            best = (rate, Rs)
    if best is None or not best[0] * (1 + 1e-9) < 1:
        return None
    modes = tuple(ModeRef(t.name, None) for t in fleet.topologies)
    gamma = round_up(best[0] * (1 + 1e-9) + 1e-9)
    if not gamma < 1:
        return None
    return CertificateRecord("dwell", modes, None, (gamma,), best[1], tau)
