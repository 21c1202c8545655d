"""The vehicle run a gate can require: a certified fleet must also hold formation on the vehicle.

A fleet file's ``vehicle:`` section (``plant: remus100``, ``params``, ``runs``, ``tolerance``) or
``certify --plant remus100`` asks the gate for it. The certificate is about the paper's loop
(7) + (9)/(17); whether REMUS 100 vehicles flown by the guidance layer hold the formation is a
simulation (`auvform.plants.bridge.run_guided`, judged per segment of the leader's path by
`auvform.plants.verdict`), which confirms but proves nothing. So:

* certified, and the vehicle run held the formation in every segment: still certified, with a
  holding ``vehicle`` check;
* certified, but the run broke it: **inconclusive** (exit 1): the certificate stands for (7),
  and the gate cannot say the fleet flies; the message names the segment and why;
* certified, on a large fleet (no vehicle run there): **inconclusive** (exit 1), saying so;
* any other verdict: unchanged (no vehicle run: the loop itself is not certified).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from auvform.certification.evidence import CertifyResult, Check
from auvform.config import FleetConfig

__all__ = ["VehicleRequirement", "requirement", "vehicle_check"]


@dataclass(frozen=True)
class VehicleRequirement:
    """The vehicle run to require: plant, parameter set, runs and tolerance (None: the
    simulation's own, 2 % of the initial error unless the file says)."""

    plant: str = "remus100"
    params: str = "prestero-neutral"
    runs: int = 1
    tolerance: float | None = None


def requirement(
    fleet: FleetConfig, plant: str | None, params: str | None
) -> VehicleRequirement | None:
    """The requirement of the file's ``vehicle:`` section, or of ``--plant``/``--params`` (the
    options win); None when neither asks for one."""
    sec = dict(fleet.vehicle or {})
    if plant is None and not sec:
        return None
    return VehicleRequirement(
        plant=plant or sec.get("plant", "remus100"),
        params=params or sec.get("params", "prestero-neutral"),
        runs=int(sec.get("runs", 1)),
        tolerance=sec.get("tolerance"),
    )


def vehicle_check(
    fleet: FleetConfig, result: CertifyResult, req: VehicleRequirement
) -> CertifyResult:
    """``result`` with the required vehicle run as a check (module docstring)."""
    if result.verdict != "certified":
        return result
    if fleet.sparse:  # a large fleet: no vehicle is flown (the run needs every vehicle's state)
        summary = (
            f"not run: the {req.plant} vehicle run flies every follower's 6-DOF state, which a "
            f"large fleet ({fleet.followers} followers) does not do (docs/large.md)"
        )
        check = Check("vehicle", None, summary, {"plant": req.plant}, method="simulation")
        message = (
            f"certified for the paper's model (7), but the required {req.plant} vehicle run is "
            "not supported on a large fleet"
        )
        return replace(
            result, verdict="inconclusive", message=message, checks=(*result.checks, check)
        )
    from auvform.plants.bridge import run_guided
    from auvform.simulate import spec_from_fleet

    spec = spec_from_fleet(fleet, runs=req.runs, tolerance=req.tolerance)
    r = run_guided(fleet, spec, req.params)
    s = r.summary()
    held = bool(s.get("formation_held")) and "stopped" not in s
    data: dict[str, Any] = {
        "plant": req.plant,
        "params": req.params,
        "runs": req.runs,
        "tolerance": s["tolerance"],
        "held": held,
        "segments": s.get("segments", []),
    }
    if held:
        summary = (
            f"the {req.plant} vehicles ({req.params}) held the formation in every segment of "
            f"the leader's path within {s['tolerance']:.3g} m ({req.runs} run"
            f"{'s' if req.runs != 1 else ''}; a simulation, not a proof)"
        )
        check = Check("vehicle", True, summary, data, method="simulation")
        return replace(result, checks=(*result.checks, check))
    why = s.get("broken_segments") or [s.get("diagnosis", "the run stopped")]
    summary = f"the {req.plant} vehicles ({req.params}) broke the formation: {why[0]}"
    check = Check("vehicle", False, summary, data, method="simulation")
    message = (
        f"certified for the paper's model (7), but the required vehicle run broke the "
        f"formation: {why[0]}"
    )
    return replace(result, verdict="inconclusive", message=message, checks=(*result.checks, check))
