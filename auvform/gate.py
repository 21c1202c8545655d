"""The gate's fast path: re-verify a stored certificate instead of re-solving.

``auvform certify --certificates DIR`` looks for ``DIR/<stem>.cert.json`` per fleet file. If it
verifies against the file (`auvform.verify`: hash of the fleet data, then the inequalities in
exact arithmetic) the verdict is "certified" without any solve; otherwise the fleet is certified
as usual and, when certified, its new certificate is verified and written. The verdict never
depends on which path ran: a reused verdict rests on a proof re-checked from the file, and a
solved one on the usual verified certificate.

Example
-------
>>> certificate_path(Path("certs"), "configs/paper-example-3.yaml").as_posix()
'certs/paper-example-3.cert.json'
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from auvform.certificate import (
    Certificate,
    CertificateError,
    certificate_from_result,
    decimal_text,
    fleet_data,
    read,
    round_up,
    write,
)
from auvform.verify import VerifyResult, verify_certificate

if TYPE_CHECKING:  # pragma: no cover
    from auvform.certification import CertifyOptions, CertifyResult
    from auvform.config import FleetConfig

__all__ = ["GateOutcome", "certificate_path", "certify_with_store", "save_certificate"]


@dataclass(frozen=True, eq=False)
class GateOutcome:
    """One fleet through the gate: the result, and what happened to its certificate.

    ``status``: "reused" (the stored certificate verified, nothing solved), "solved" (none was
    stored) or "re-solved" (one was stored but did not verify; ``reason`` says why).
    """

    result: CertifyResult
    status: str
    path: Path
    written: bool
    reason: str = ""
    verify_seconds: float | None = None


def certificate_path(directory: Path, fleet_file: str) -> Path:
    """Where the certificate of ``fleet_file`` is stored: ``directory/<stem>.cert.json``."""
    return directory / f"{Path(fleet_file).stem}.cert.json"


def _describe(vr: VerifyResult) -> str:
    parts = [c.description for c, _ in vr.claims]
    return "; ".join(parts)


def _reused(fleet: FleetConfig, cert: Certificate, vr: VerifyResult, path: Path) -> CertifyResult:
    from auvform.certification import CertifyResult, Check, ModeRef, ProductWitness

    rejected = vr.verdict == "rejected"
    rate = None if vr.rate is None else decimal_text(vr.rate)
    summary = (
        f"stored {'witness' if rejected else 'certificate'} {path} verified "
        f"({vr.method} arithmetic)"
        + (f", {'growth ≥' if rejected else 'rate ≤'} {rate}" if rate else "")
        + "; not re-solved"
    )
    check = Check(
        "certificate",
        True,
        summary,
        {
            "certificate": "reused",
            "certificate_file": str(path),
            "method": vr.method,
            "rate": None if rejected else rate,
            "growth": rate if rejected else None,
        },
        method=f"stored certificate, {vr.method} arithmetic",
    )
    arith = "exactly" if vr.method == "exact" else "rigorously"
    witness = None
    if rejected:
        rec = vr.records[0]
        label = rec.checks[0].label if rec.checks else ""
        stored = cert.records[0]
        witness = ProductWitness(
            tuple(ModeRef(m.topology, m.delay) for m in stored.modes),
            float(vr.rate or 1),
            str(path),
        )
        grows = "never decays" if vr.rate == 1 else f"grows at least ×{rate} per step"
        message = (
            f"{_describe(vr)} is false: the stored witness ({label}, repeated, {grows}) "
            f"verified {arith} from the fleet data"
        )
    else:
        message = f"{_describe(vr)}: proven by the stored certificate (verified {arith} from the fleet data)"
    return CertifyResult(
        file=fleet.path,
        name=fleet.name,
        verdict="rejected" if rejected else "certified",
        checks=(check,),
        witness=witness,
        message=message,
        line=fleet.line_of("gains"),
        key="gains",
        rate=None if vr.rate is None or rejected else float(vr.rate),
        T=fleet.gains.T,
        method="stored certificate",
    )


def _relaxed(cert: Certificate, vr: VerifyResult) -> Certificate | None:
    """The certificate with each failing rate raised just above its floating-point estimate
    (then verified again like any other), or None if nothing can be raised below 1."""
    records = []
    changed = False
    for rec, rc in zip(cert.records, vr.records):
        relaxable = ("quadratic", "per-mode", "dwell", "path-dependent")
        if rc.verified or rec.kind not in relaxable or rc.problem:
            records.append(rec)
            continue
        est = {c.label: c.estimate for c in rc.checks if c.estimate is not None}
        if not est:
            return None
        if rec.kind == "per-mode":
            gammas = tuple(
                max(g, round_up(est[m.label] + 1e-7)) if m.label in est else g
                for m, g in zip(rec.modes, rec.gammas)
            )
        else:
            gammas = (max(rec.gammas[0], round_up(max(est.values()) + 1e-7)),)
        if not all(g < 1 for g in gammas):
            return None
        changed |= gammas != rec.gammas
        records.append(replace(rec, gammas=gammas))
    return replace(cert, records=tuple(records)) if changed else None


def save_certificate(result: CertifyResult, fleet: FleetConfig, path: Path) -> tuple[bool, str]:
    """Write the certificate of a certified or rejected result after verifying it; (written, why not)."""
    cert = certificate_from_result(result, fleet)
    if cert is None:
        if result.verdict not in ("certified", "rejected"):
            why = f"{result.verdict}: no certificate or witness to store"
        else:
            why = (
                f"{result.verdict} by the {result.method or 'unknown'} decider, for which no "
                "certificate can be written yet"
            )
        return False, why
    vr = verify_certificate(cert, fleet_data(fleet))
    if not vr.verified:  # rounding P to the grid can eat a razor-thin margin: state what holds
        relaxed = _relaxed(cert, vr)
        if relaxed is not None:
            cert, vr = relaxed, verify_certificate(relaxed, fleet_data(fleet))
    if not vr.verified and cert.verdict == "certified":
        # redundant records (a per-mode P beside the exact Schur test of the same mode): keep
        # those that verified, if they still cover every claim (verified again from scratch)
        kept = tuple(r for r, rc in zip(cert.records, vr.records) if rc.verified)
        if kept and len(kept) < len(cert.records):
            trimmed = replace(cert, records=kept)
            vt = verify_certificate(trimmed, fleet_data(fleet))
            if vt.verified:
                cert, vr = trimmed, vt
    if not vr.verified:
        return False, f"the certificate did not verify after rounding: {vr.problems[0]}"
    from auvform.safeio import UnsafeFileError

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(cert, path)  # atomic, and never through a symbolic link
    except UnsafeFileError as exc:
        return False, f"cannot write {path}: it {exc}"
    except OSError as exc:
        return False, f"cannot write {path}: {exc.strerror or type(exc).__name__}"
    return True, ""


def certify_with_store(
    fleet: FleetConfig, directory: Path, options: CertifyOptions | None = None
) -> GateOutcome:
    """Reuse ``directory``'s certificate for ``fleet`` if it verifies, else certify and store."""
    from auvform.certification import Check
    from auvform.certification import certify as run_certify

    path = certificate_path(directory, fleet.path)
    status, reason = "solved", "no stored certificate"
    if (path.exists() or path.is_symlink()) and fleet.gains.complete():
        status = "re-solved"
        t0 = time.perf_counter()
        try:
            stored = read(path, inside=directory)  # a regular file inside the store only
            vr = verify_certificate(stored, fleet_data(fleet))
        except CertificateError as exc:
            reason = str(exc)
        except Exception as exc:  # a verifier bug must not stop the gate: solve instead
            reason = f"the verifier failed ({type(exc).__name__}: {exc}); please report"
        else:
            seconds = time.perf_counter() - t0
            if vr.verified:
                return GateOutcome(
                    _reused(fleet, stored, vr, path), "reused", path, False, "", seconds
                )
            reason = vr.problems[0]
    # the reason may quote names from a stored file: no control characters reach a terminal
    reason = "".join(c if c.isprintable() else repr(c)[1:-1] for c in reason)
    result = run_certify(fleet, options)
    written, why = save_certificate(result, fleet, path)
    summary = (
        f"{'no stored certificate' if status == 'solved' else 'stored certificate stale: ' + reason}; "
        + ("solved and wrote " + str(path) if written else f"solved, nothing written ({why})")
    )
    check = Check(
        "certificate",
        None,
        summary,
        {
            "certificate": status,
            "certificate_file": str(path) if written else None,
            "reason": reason,
        },
    )
    return GateOutcome(
        replace(result, checks=(*result.checks, check)), status, path, written, reason
    )
