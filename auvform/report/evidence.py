"""JSON forms of the typed evidence (witnesses, mode references), with the keys of format 1."""

from __future__ import annotations

from typing import Any

from auvform.certification.evidence import (
    DelayWitness,
    DwellWitness,
    EigenvalueWitness,
    ModeRef,
    ProductWitness,
    SwitchingWitness,
    UnreachableWitness,
    Witness,
)

__all__ = ["mode_to_dict", "witness_steps", "witness_to_dict"]


def mode_to_dict(m: ModeRef) -> dict[str, Any]:
    return {"topology": m.topology, "delay": m.delay}


def witness_to_dict(w: Witness | None) -> dict[str, Any] | None:
    """The witness as JSON: ``kind`` first, the sequence in time order."""
    if w is None:
        return None
    if isinstance(w, UnreachableWitness):
        return {"kind": w.kind, "topology": w.topology, "followers": list(w.followers)}
    if isinstance(w, EigenvalueWitness):
        return {
            "kind": w.kind,
            "topology": w.topology,
            "lambda": [round(float(w.lam.real), 12), round(float(w.lam.imag), 12)],
            "rho": w.rho,
            "proof": w.proof,
            "component": list(w.component) if w.component else None,
        }
    if isinstance(w, DelayWitness):
        out: dict[str, Any] = {"kind": w.kind, "sequence": list(w.sequence), "proof": w.proof}
        if len(w.sequence) == 1:
            out["rho"] = w.growth
        else:
            out["growth"] = w.growth
        if w.topology is not None:
            out["topology"] = w.topology
        if w.proven_growth is not None:
            out["proven_growth"] = w.proven_growth
        if w.replayed_growth is not None:
            out["replayed_growth"] = w.replayed_growth
        return out
    if isinstance(w, SwitchingWitness):
        seq: list[Any] = (
            [mode_to_dict(s) for s in w.sequence]
            if w.with_delay
            else [s.topology for s in w.sequence]
        )
        return {
            "kind": w.kind,
            "sequence": seq,
            "growth": w.growth,
            "proven_growth": w.proven_growth,
            "replayed_growth": w.replayed_growth,
        }
    if isinstance(w, DwellWitness):
        return {
            "kind": w.kind,
            "dwell": w.dwell,
            "runs": [
                {"topology": r.mode.topology, "delay": r.mode.delay, "samples": r.samples}
                for r in w.runs
            ],
            "proven_growth": w.proven_growth,
            "replayed_growth": w.replayed_growth,
        }
    if isinstance(w, ProductWitness):
        return {
            "kind": w.kind,
            "sequence": [mode_to_dict(s) for s in w.sequence],
            "growth": w.proven_growth,
            "proven_growth": w.proven_growth,
            "certificate_file": w.certificate_file,
        }
    raise TypeError(f"unknown witness {type(w).__name__}")  # pragma: no cover


def witness_steps(w: Witness | None) -> list[Any] | None:
    """The witness as a schedule for `auvform simulate` (one entry per sample, or per switch)."""
    if isinstance(w, DelayWitness):
        return list(w.sequence)
    if isinstance(w, SwitchingWitness):
        return [mode_to_dict(s) if w.with_delay else s.topology for s in w.sequence]
    if isinstance(w, DwellWitness):
        return [mode_to_dict(s) if s.delay is not None else s.topology for s in w.steps()]
    return None
