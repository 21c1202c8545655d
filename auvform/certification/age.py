"""The decider of the age model of a delay (``delay.max_increase``, `auvform.agemodel`).

Where the file's delay grows by at most m samples per sample, the switched system is the one on
the walks of the transition graph d → d' (d' ≤ d + m), topologies switching freely
(`Context.age_analysis`). This decider certifies with a verified common quadratic function or
one quadratic function per delay node, and rejects with a proven closed walk whose every step,
the wrap included, raises the delay by at most m (and, with ``switching.dwell``, whose every
topology run lasts the dwell). When it settles nothing, the chain goes on: a certificate for
every delay sequence (the arbitrary model) covers the age model too, while the later deciders'
witnesses count only when the age model allows them (docs/theory.md §10).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Protocol

import auvform.certification.messages as msg
from auvform.certification.evidence import (
    CertificateEvidence,
    CertifyOptions,
    Check,
    DelayWitness,
    ModeRef,
    SwitchingWitness,
)
from auvform.certification.modes import Mode, respects_dwell
from auvform.certification.steps import Decision, Step
from auvform.graphcert import GraphCertificate

if TYPE_CHECKING:
    from auvform.agemodel import AgeAnalysis

__all__ = ["age_check", "age_model", "age_phrase", "analysis_detail"]


class AgeContext(Protocol):
    """What this decider reads of the chain's context (`auvform.certification.deciders.Context`,
    which mypy checks against this): a protocol, so that this module needs nothing of the chain
    that calls it."""

    @property
    def opt(self) -> CertifyOptions: ...

    @property
    def modes(self) -> list[Mode]: ...

    @property
    def age_analysis(self) -> AgeAnalysis | None: ...

    @property
    def switches_topology(self) -> bool: ...

    @property
    def dwell(self) -> int | None: ...

    @property
    def theorem_holds(self) -> bool: ...

    @property
    def paper(self) -> str: ...


def age_phrase(m: int) -> str:
    """``age model: the delay grows by at most 1 sample per sample``."""
    return f"age model: the delay grows by at most {m} sample{'s' if m != 1 else ''} per sample"


def _what(ctx: AgeContext) -> str:
    return "time-varying delay" if not ctx.switches_topology else "topology and delay"


def age_check(ctx: AgeContext, sa: AgeAnalysis) -> Check:
    """The ``switching`` check of the age model: its bounds, and how they were found."""
    what = f"{_what(ctx)} ({age_phrase(sa.max_increase)})"
    if sa.verdict == "stable":
        s = f"{what}: stable, JSR ≤ {sa.upper:.6f} ({sa.upper_method})"
    elif sa.verdict == "unstable" and sa.witness is not None:
        s = (
            f"{what}: unstable, the sequence {msg.fmt_modes(sa.witness.sequence)} grows "
            f"×{sa.witness.growth:.6f} per step"
        )
    else:
        s = f"{what}: undecided, {sa.lower:.6f} ≤ JSR ≤ {sa.upper:.6f}"
    return Check(
        "switching",
        True if sa.verdict == "stable" else (False if sa.verdict == "unstable" else None),
        s,
        {
            "delay_model": f"age, max increase {sa.max_increase}",
            "max_increase": sa.max_increase,
            **analysis_detail(sa),
        },
        method=(
            sa.upper_method
            if sa.verdict == "stable"
            else (sa.witness.found_by if sa.witness is not None else "product search on walks")
        ),
    )


def _certificate(ctx: AgeContext, sa: AgeAnalysis) -> CertificateEvidence | None:
    c = sa.certificate
    if c is None or not c.gamma < 1 - ctx.opt.tol:
        return None
    refs = tuple(m.ref for m in ctx.modes)
    mats = tuple(m.matrix for m in ctx.modes)
    if isinstance(c, GraphCertificate):
        return CertificateEvidence(
            "all", "path-dependent", refs, mats, graph=c, max_increase=sa.max_increase
        )
    return CertificateEvidence("all", "quadratic", refs, mats, quadratic=c)


def age_model(ctx: AgeContext) -> Step:
    """A time-varying delay under the age model: certified by a verified certificate on the
    allowed transitions, rejected by a proven closed walk the file allows; else the chain goes
    on (see the module docstring)."""
    sa = ctx.age_analysis
    if sa is None:
        return Step()
    check = age_check(ctx, sa)
    phrase = age_phrase(sa.max_increase)
    if sa.verdict == "stable":
        cert = _certificate(ctx, sa)
        kappa = None if cert is None or sa.certificate is None else sa.certificate.condition
        return Step(
            (check,),
            Decision(
                "certified",
                f"{_what(ctx)} ({phrase}): stable under every delay sequence the age model "
                f"allows, JSR ≤ {sa.upper:.6f} ({sa.upper_method}); {ctx.paper} (not evidence "
                "for controller (17))",
                "age model",
                rate=sa.upper,
                kappa=None if kappa is None else math.sqrt(kappa),
                gamma=sa.upper if kappa is not None else None,
                key="delay",
                certificates=() if cert is None else (cert,),
            ),
        )
    w = sa.witness
    if sa.verdict != "unstable" or w is None:
        return Step((check,))
    seq = tuple(s for s in w.sequence if isinstance(s, ModeRef))
    if ctx.dwell is not None and not respects_dwell(seq, ctx.dwell):
        return Step(
            (check,),
            notes=(
                "the age model's witness switches topology faster than the file's dwell "
                f"{ctx.dwell}; not a rejection",
            ),
        )
    allowed = (
        ""
        if len(seq) == 1
        else f" (every step, repeated, raises the delay by at most {sa.max_increase}, "
        "as the age model allows)"
    )
    ok = (
        "every constant delay is stable"
        if not ctx.switches_topology
        else "every mode is stable alone"
    )
    if not ctx.switches_topology:
        dw = DelayWitness(
            tuple(int(s.delay or 0) for s in seq),
            w.growth,
            "lyapunov",
            None,
            w.proven_growth,
            w.replayed_growth,
        )
        text = msg.delay_rejection(dw, ctx.theorem_holds, False, ok) + allowed
        return Step((check,), Decision("rejected", text, "age model", witness=dw, key="delay"))
    sw = SwitchingWitness(seq, w.growth, w.proven_growth, w.replayed_growth, with_delay=True)
    text = msg.switching_rejection(sw, ok, ctx.paper) + allowed
    return Step((check,), Decision("rejected", text, "age model", witness=sw, key="delay"))


def analysis_detail(sa: Any) -> dict[str, Any]:
    """The detail of a switching check (JSON ``checks[].detail``) from a switching analysis,
    arbitrary (`auvform.switching.SwitchingAnalysis`) or under the age model: bounds, method,
    search and solve counts. No wall-clock field: identical input, identical JSON (the
    analysis' ``seconds`` only reach the output through ``--timings``)."""
    return {
        "lower": sa.lower,
        "upper": sa.upper if math.isfinite(sa.upper) else None,
        "gamma": sa.gamma,
        "upper_method": sa.upper_method,
        "rho_per_mode": list(sa.rho),
        "search_depth": sa.search.depth,
        "products": sa.search.products,
        "stopped_by": sa.search.stopped_by,
        "sdp_solves": sa.solves,
        "notes": list(sa.notes),
    }
