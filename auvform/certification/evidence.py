"""Typed evidence of a verdict: verdicts, checks, witnesses, certificates, the result.

Everything a decider finds is one of these frozen dataclasses; the wording of messages is built
from them in `auvform.certification.messages`, and their JSON form in `auvform.report.evidence`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from auvform.graphcert import GraphCertificate
from auvform.spectra import settling_samples
from auvform.switching import DwellCertificate, QuadraticCertificate

__all__ = [
    "CertifyOptions",
    "CertifyResult",
    "Check",
    "DelayWitness",
    "DwellWitness",
    "EigenvalueWitness",
    "InputProblem",
    "ModeRef",
    "ProductWitness",
    "Run",
    "SwitchingWitness",
    "UnreachableWitness",
    "Verdict",
    "Witness",
]

Verdict = Literal["certified", "rejected", "inconclusive", "invalid"]


@dataclass(frozen=True)
class CertifyOptions:
    """How hard to try and how strict to be. Every budget counts work, never seconds.

    ``product_work`` bounds each product search in N³ units of matrix work, ``sdp_solves`` the
    SDP solves of a dwell bisection; ``simulation_steps`` fixes the confirming simulation's
    length (default: long enough to show the verdict, at most 20,000 steps). ``effort``
    multiplies every work budget (`auvform.effort`: ``--effort``); None keeps the factor of
    the caller's block (1 by default).
    """

    tol: float = 1e-9
    search_depth: int = 8
    product_work: float = 4e9
    sdp_solves: int = 6
    simulate: bool = True
    simulation_steps: int | None = None
    seed: int = 0
    quick: bool = False  # one permissive SDP question per mode set (screening in sweeps)
    effort: float | None = None
    hints: tuple[tuple[np.ndarray, np.ndarray | None], ...] = field(
        default=(), compare=False, repr=False
    )
    """Candidate quadratic forms (P, scale) (the functions of similar fleets,
    `auvform.certcache`) tried before any SDP on a switched system; verified on its modes like
    any other, never trusted."""


@dataclass(frozen=True)
class Check:
    """One check: its name, whether it holds (None: undecided), a summary and JSON-able data."""

    name: str
    holds: bool | None
    summary: str
    data: Mapping[str, Any] = field(default_factory=dict)
    paper: bool = False
    method: str | None = None


@dataclass(frozen=True)
class ModeRef:
    """A mode of the closed loop: a topology, and the delay (None without delay)."""

    topology: str
    delay: int | None = None

    def __str__(self) -> str:
        return self.topology if self.delay is None else f"{self.topology}@{self.delay}"


@dataclass(frozen=True)
class UnreachableWitness:
    """Followers of a topology with no path to the leader: their error never decays."""

    topology: str
    followers: tuple[int, ...]
    kind: Literal["unreachable"] = "unreachable"


@dataclass(frozen=True)
class EigenvalueWitness:
    """One topology unstable on its own (no delay): an eigenvalue λ of B + L with ρ(Q_λ) ≥ 1.

    ``proof`` says how instability is proven: "exact" (characteristic polynomial of the strongly
    connected component in rational arithmetic, Schur–Cohn) or "lyapunov" (a verified Lyapunov
    function of the second kind, `auvform.switching.prove_cycle_growth`).
    """

    topology: str
    lam: complex
    rho: float
    proof: str
    component: tuple[int, ...] | None = None
    kind: Literal["eigenvalue"] = "eigenvalue"


@dataclass(frozen=True)
class DelayWitness:
    """A delay sequence (repeated cyclically, time order) under which the loop of (17) grows."""

    sequence: tuple[int, ...]
    growth: float
    proof: str
    topology: str | None = None
    proven_growth: float | None = None
    replayed_growth: float | None = None
    kind: Literal["delay"] = "delay"


@dataclass(frozen=True)
class SwitchingWitness:
    """A periodic sequence of modes (time order) whose product grows: proven, and replayed."""

    sequence: tuple[ModeRef, ...]
    growth: float
    proven_growth: float
    replayed_growth: float
    with_delay: bool = False

    @property
    def kind(self) -> Literal["switching", "switching-delay"]:
        return "switching-delay" if self.with_delay else "switching"


@dataclass(frozen=True)
class Run:
    """``samples`` consecutive samples of one mode."""

    mode: ModeRef
    samples: int


@dataclass(frozen=True)
class DwellWitness:
    """A periodic schedule of runs, each at least ``dwell`` samples long, whose growth is proven."""

    runs: tuple[Run, ...]
    dwell: int
    proven_growth: float
    replayed_growth: float
    kind: Literal["dwell"] = "dwell"

    def steps(self) -> tuple[ModeRef, ...]:
        return tuple(r.mode for r in self.runs for _ in range(r.samples))


@dataclass(frozen=True)
class ProductWitness:
    """A stored witness re-verified from a certificate file (`auvform.gate`, docs/certificates.md):
    the product of one period of ``sequence`` (time order) has an eigenvalue of modulus at least
    ``proven_growth`` to the period, proven in exact arithmetic; not replayed by simulation."""

    sequence: tuple[ModeRef, ...]
    proven_growth: float
    certificate_file: str
    kind: Literal["product"] = "product"


Witness = (
    UnreachableWitness
    | EigenvalueWitness
    | DelayWitness
    | SwitchingWitness
    | DwellWitness
    | ProductWitness
)


@dataclass(frozen=True, eq=False)
class CertificateEvidence:
    """A verified certificate and the modes (analysis matrices) it was verified on.

    ``record``: for what a decider states in file form itself (a large fleet's enclosure, the
    components of a block-triangular family, a witness on one block: `auvform.sparserecords`),
    the `auvform.certificate.CertificateRecord`, verified by `auvform verify` like any other.
    ``path-dependent``: one function per delay node of the age model (``graph``, verified on
    `auvform.agemodel.age_problem` of these modes with ``max_increase``; docs/theory.md §10).
    """

    label: str
    kind: Literal[
        "quadratic",
        "per-mode",
        "dwell",
        "path-dependent",
        "enclosure",
        "components",
        "block-witness",
    ]
    modes: tuple[ModeRef, ...]
    matrices: tuple[np.ndarray, ...]
    quadratic: QuadraticCertificate | None = None
    dwell: DwellCertificate | None = None
    record: Any = None
    graph: GraphCertificate | None = None
    max_increase: int | None = None


@dataclass(frozen=True)
class InputProblem:
    """One problem of an invalid file: where (1-based line and column, or None), the key path,
    the message, and ``text``, the whole ``file:line:column: key: message`` line (escaped)."""

    file: str
    line: int | None
    column: int | None
    key: str
    message: str
    text: str


@dataclass(frozen=True, eq=False)
class CertifyResult:
    """The verdict for one fleet file, with every check and the evidence."""

    file: str
    name: str
    verdict: Verdict
    checks: tuple[Check, ...]
    witness: Witness | None
    message: str
    line: int | None = None
    key: str | None = None
    rate: float | None = None  # proven (or exact) contraction per sample
    kappa: float | None = None  # transient bound ‖z(k)‖ ≤ κ γ^k ‖z(0)‖, with γ = ``gamma``
    gamma: float | None = None  # the contraction per sample that goes with κ (≥ rate)
    T: float | None = None
    method: str | None = None  # the decider that settled the verdict
    certificates: tuple[CertificateEvidence, ...] = ()
    notes: tuple[str, ...] = ()
    column: int | None = None  # of ``line``, when known
    errors: tuple[InputProblem, ...] = ()  # an invalid file: every problem found (the first
    # is ``message``); ``errors_truncated``: the loader stopped at its limit (MAX_ERRORS)
    errors_truncated: bool = False
    delay_model: str | None = None  # `auvform.config.Delay.model`: what the verdict is about

    @property
    def settling_samples(self) -> float | None:
        """Samples for rate^k to fall to 2 % (the asymptotic rate alone)."""
        return None if self.rate is None else settling_samples(self.rate)

    @property
    def transient_samples(self) -> float | None:
        """Samples after which κ·rate^k ≤ 2 %: a proven bound on settling, transient included."""
        g = self.gamma
        if g is None or self.kappa is None or not g < 1:
            return None
        if g <= 0:
            return 1.0
        return float(max(0, math.ceil(math.log(0.02 / self.kappa) / math.log(g))))

    @property
    def settling_seconds(self) -> float | None:
        s = self.settling_samples
        return None if s is None or self.T is None else s * self.T

    def check(self, name: str) -> Check | None:
        return next((c for c in self.checks if c.name == name), None)

    @property
    def exit_code(self) -> int:
        return {"certified": 0, "invalid": 2}.get(self.verdict, 1)
