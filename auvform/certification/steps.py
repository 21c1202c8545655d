"""What a decider returns: the checks it adds, and maybe the settled verdict (`Decision`).

Kept apart from `auvform.certification.deciders` so that deciders in their own modules
(`auvform.certification.age`) build them without importing the chain.
"""

from __future__ import annotations

from dataclasses import dataclass

from auvform.certification.evidence import CertificateEvidence, Check, Verdict, Witness

__all__ = ["Decision", "Step"]


@dataclass(frozen=True)
class Decision:
    """A settled verdict, with the key of the file it points at."""

    verdict: Verdict
    message: str
    method: str
    witness: Witness | None = None
    rate: float | None = None
    kappa: float | None = None
    gamma: float | None = None  # the κ bound's contraction: ‖z(k)‖ ≤ κ γ^k ‖z(0)‖
    key: str = "gains"
    certificates: tuple[CertificateEvidence, ...] = ()


@dataclass(frozen=True)
class Step:
    """What one decider found: checks to report, notes, and maybe the decision."""

    checks: tuple[Check, ...] = ()
    decision: Decision | None = None
    notes: tuple[str, ...] = ()
