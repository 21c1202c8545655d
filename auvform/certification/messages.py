"""The wording of verdicts, in one place, built from the evidence."""

from __future__ import annotations

from collections.abc import Sequence

from auvform.certification.evidence import (
    DelayWitness,
    DwellWitness,
    EigenvalueWitness,
    ModeRef,
    SwitchingWitness,
    UnreachableWitness,
)

__all__ = [
    "delay_rejection",
    "dwell_rejection",
    "eigenvalue_rejection",
    "every",
    "fmt_modes",
    "paper_clause",
    "plural",
    "rho_text",
    "root_enclosure",
    "switching_rejection",
    "unreachable_rejection",
]


def plural(count: int, word: str) -> str:
    """'1 scenario', '3 scenarios'."""
    return f"{count} {word}{'' if count == 1 else 's'}"


def fmt_modes(seq: Sequence[object], limit: int = 8) -> str:
    """A sequence in time order, shortened after ``limit`` items."""
    parts = [str(s) for s in seq]
    return ", ".join(parts[:limit]) + (", …" if len(parts) > limit else "")


def paper_clause(theorem: int, holds: bool) -> str:
    return f"the paper's Theorem {theorem} {'holds' if holds else 'fails'}"


def unreachable_rejection(w: UnreachableWitness, paper: str) -> str:
    return (
        f"followers {', '.join(map(str, w.followers))} of topology {w.topology!r} receive nothing "
        f"that leads back to the leader, so their error never decays ({paper})"
    )


def eigenvalue_rejection(w: EigenvalueWitness, paper: str) -> str:
    how = (
        "exact rational arithmetic"
        if w.proof == "exact"
        else "a verified Lyapunov function of the second kind"
    )
    return (
        f"topology {w.topology!r} is unstable on its own: eigenvalue λ = "
        f"{w.lam.real:.4g}{w.lam.imag:+.4g}j of B + L gives ρ(P) = {w.rho:.6f}, proven by {how} "
        f"({paper})"
    )


def rho_text(rho: float) -> str:
    """ρ with six decimals, or enough to show how far it is from 1 when that is closer."""
    if rho != 1.0 and abs(rho - 1.0) < 5e-7:
        return f"{rho:.12f}"
    return f"{rho:.6f}"


def root_enclosure(enc: tuple[float, float]) -> str:
    """The certified enclosure of a spectral radius, as a clause."""
    lo, hi = enc
    tail = "growth is proven" if lo > 1 else "not shown above 1"
    return f"; certified root enclosure ρ ∈ [{lo:.15g}, {hi:.15g}] ({tail})"


def delay_rejection(w: DelayWitness, theorem_holds: bool, several_topologies: bool, ok: str) -> str:
    head = "the paper's Theorem 2 holds, but " if theorem_holds else (f"{ok}, but " if ok else "")
    if len(w.sequence) == 1:
        d = w.sequence[0]
        text = (
            f"the loop of controller (17) diverges with a constant delay of {d} "
            f"sample{'s' if d != 1 else ''} (ρ(Φ_{d}) = {rho_text(w.growth)})"
        )
    else:
        text = (
            f"the loop of controller (17) diverges when the delay follows "
            f"{fmt_modes(w.sequence)}, … (×{w.growth:.5f} per step)"
        )
    if several_topologies and w.topology is not None:
        text += f" on topology {w.topology!r}"
    return head + text


def switching_rejection(w: SwitchingWitness, ok: str, paper: str) -> str:
    if not w.with_delay:
        arrow = "→".join(str(s) for s in w.sequence[:8]) + ("→…" if len(w.sequence) > 8 else "")
        return (
            f"{ok} ({paper} for each), but switching {arrow}, repeated, diverges "
            f"(×{w.growth:.5f} per step, at least ×{w.proven_growth:.5f} proven)"
        )
    return (
        f"{ok}, but the (topology, delay) sequence {fmt_modes(w.sequence)}, repeated, diverges "
        f"(×{w.growth:.5f} per step, at least ×{w.proven_growth:.5f} proven)"
    )


def runs_text(runs: Sequence[tuple[ModeRef, int]], limit: int = 6) -> str:
    parts = [f"{m} ×{t}" for m, t in runs]
    return ", ".join(parts[:limit]) + (", …" if len(parts) > limit else "")


def every(samples: int) -> str:
    """``every 25 samples``, ``every sample``."""
    return "every sample" if samples == 1 else f"every {samples} samples"


def dwell_rejection(w: DwellWitness, ok: str) -> str:
    return (
        f"{ok}, but switching no faster than {every(w.dwell)} still diverges: the runs "
        f"{runs_text([(r.mode, r.samples) for r in w.runs])}, repeated, grow at least "
        f"×{w.proven_growth:.6f} per step"
    )
