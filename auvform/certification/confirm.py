"""The confirming simulation: the verdict replayed on the closed loop (7) + (9)/(17).

Scenarios: the witness (when rejected), every topology held with every constant delay, and
random delays and switching (topologies held for the dwell time, drawn by
`auvform.simulate.dwell_schedule`, the simulator's own; under the age model of a delay the
random delays rise by at most ``max_increase`` per sample, `auvform.agemodel.age_schedule`). A simulation confirms, it does not
certify, and it never overrules a proof: when the transient bound κ·rate^k (or the witness's
growth) says confirmation needs more steps than the simulation may take, the check says
"cannot confirm within N steps" and the verdict stands. Only a disagreement the simulation was
long enough to see is an internal inconsistency. A certified verdict's runs stop as soon as
every one of them has decayed (`_decayed`): the same judgement, made on fewer steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from auvform.certification.evidence import (
    CertifyOptions,
    CertifyResult,
    Check,
    DelayWitness,
    DwellWitness,
    EigenvalueWitness,
    SwitchingWitness,
    UnreachableWitness,
)
from auvform.certification.messages import fmt_modes, plural
from auvform.config import FleetConfig
from auvform.spectra import settling_samples

__all__ = ["MAX_STEPS", "Scenario", "confirm", "scenarios"]

MAX_STEPS = 20_000
"""Longest confirming simulation, in samples."""
SEEDS = 3


@dataclass(frozen=True)
class Scenario:
    """One confirming run pattern: delays and topology indices repeated cyclically (None: random)."""

    label: str
    delays: tuple[int, ...] | None
    topologies: tuple[int, ...] | None
    decisive: bool  # the witness replay, which must show the rejection


def scenarios(fleet: FleetConfig, result: CertifyResult) -> list[Scenario]:
    """The witness first (if any), then every topology held at every constant delay, then random."""
    names = [t.name for t in fleet.topologies]
    delay = fleet.delay
    dmax = (delay.max,) if delay else None
    out: list[Scenario] = []
    w = result.witness
    if isinstance(w, (UnreachableWitness, EigenvalueWitness)):
        out.append(
            Scenario(f"witness: topology {w.topology} held", dmax, (names.index(w.topology),), True)
        )
    elif isinstance(w, DelayWitness):
        topo = (names.index(w.topology),) if w.topology is not None else (0,)
        out.append(Scenario(f"witness: delay {fmt_modes(w.sequence)}", w.sequence, topo, True))
    elif isinstance(w, SwitchingWitness):
        tops = tuple(names.index(s.topology) for s in w.sequence)
        delays = (
            tuple(int(s.delay) for s in w.sequence if s.delay is not None) if w.with_delay else dmax
        )
        out.append(Scenario(f"witness: {fmt_modes(w.sequence)}", delays or dmax, tops, True))
    elif isinstance(w, DwellWitness):
        steps = w.steps()
        tops = tuple(names.index(s.topology) for s in steps)
        delays = tuple(int(s.delay or 0) for s in steps) if delay is not None else None
        label = f"witness: runs of ≥ {w.dwell} samples"
        out.append(Scenario(label, delays, tops, True))
    values: list[int | None] = list(delay.values) if delay else [None]
    for ti, name in enumerate(names):
        for d in values:
            label = (f"topology {name} held" if len(names) > 1 else "fixed topology") + (
                f", constant delay {d}" if d is not None else ""
            )
            out.append(Scenario(label, (d,) if d is not None else None, (ti,), False))
    if (delay is not None and delay.varying) or len(names) > 1:
        label = "random delays and switching" if len(names) > 1 else "random delays"
        if delay is not None and delay.age is not None:
            label += f" (age model, max increase {delay.age})"
        out.append(Scenario(label, None, None, False))
    return out


DECAYED = 0.05
"""A run decays when it ends below this fraction of its initial error, not growing."""


def _decayed(err: np.ndarray) -> bool:
    """Every run has decayed by now (the judgement `confirm` makes at the end of a run, made on
    the steps so far): not diverged, below `DECAYED` of its initial error, and not growing over
    the second half. A certified verdict's simulation ends there (checked every
    `auvform.simcore.STOP_EVERY` steps): the confirmation is exactly the one a simulation of
    this length gives. The planned length is for the other direction: a run whose error has not
    fallen yet is given the steps the transient bound κγ^k asks for before that counts as a
    disagreement, and such a run is never cut short."""
    from auvform.simulate import growth_of

    if not np.all(np.isfinite(err)):
        return False
    e0, e1 = err[:, 0], err[:, -1]
    if not np.all(e1 < DECAYED * np.maximum(e0, 1e-300)):
        return False
    return all(growth_of(e, floor=1e-9 * float(e[0])) < 1.0 for e in err)


def _steps_needed(result: CertifyResult) -> float:
    """Samples the verdict needs to show: the error down to 5 % (κ rate^k), or 30 e-foldings."""
    w = result.witness
    if result.verdict == "certified":
        # without a transient constant κ (an exact proof, a dwell certificate) the transient
        # is unbounded a priori: no simulation length is enough to contradict the proof
        g = result.gamma
        if result.rate is None or result.kappa is None or g is None or not g < 1:
            return math.inf
        kappa = max(result.kappa, 1.0)
        return max(4 * settling_samples(result.rate), math.log(0.05 / kappa) / math.log(g))
    growth = None
    if isinstance(w, (SwitchingWitness, DwellWitness)):
        growth = w.proven_growth
    elif isinstance(w, DelayWitness):
        growth = w.proven_growth or w.growth
    elif isinstance(w, EigenvalueWitness):
        growth = w.rho
    if growth is None:
        return 400.0
    return 30.0 / math.log(growth) if growth > 1 else math.inf


def confirm(fleet: FleetConfig, result: CertifyResult, opt: CertifyOptions) -> CertifyResult:
    """Simulate every scenario and check it agrees with the verdict (see the module docstring)."""
    from auvform.agemodel import age_schedule
    from auvform.simulate import dwell_schedule, growth_of, simulate_core

    if result.verdict == "invalid" or result.T is None:
        return result
    scen = scenarios(fleet, result)
    need = _steps_needed(result)
    if math.isfinite(need):
        steps = int(min(MAX_STEPS, max(400, math.ceil(need))))
    elif result.verdict == "certified":  # no bound on the transient: several settling times
        rate = result.rate if result.rate is not None and result.rate < 1 else 0.999
        steps = int(min(MAX_STEPS, max(400, 4 * settling_samples(rate))))
    else:
        steps = MAX_STEPS
    if opt.simulation_steps is not None:
        steps = opt.simulation_steps
    R = len(scen) * SEEDS
    rng = np.random.default_rng(opt.seed)
    n = fleet.followers
    m = len(fleet.topologies)
    dwell = fleet.switching.dwell if fleet.switching and fleet.switching.dwell else 1
    delays = np.empty((R, steps), dtype=np.int64) if fleet.delay is not None else None
    topo = np.empty((R, steps), dtype=np.int64)
    for s_i, sc in enumerate(scen):
        for j in range(SEEDS):
            r = s_i * SEEDS + j
            if delays is not None and fleet.delay is not None:
                if sc.delays is None and fleet.delay.age is not None:
                    delays[r] = age_schedule(
                        rng, fleet.delay.min, fleet.delay.max, steps, fleet.delay.age
                    )
                elif sc.delays is None:
                    delays[r] = rng.integers(fleet.delay.min, fleet.delay.max + 1, size=steps)
                else:
                    delays[r] = np.resize(np.array(sc.delays), steps)
            if m == 1:  # one topology: nothing to draw
                topo[r] = 0
            elif sc.topologies is None:
                topo[r] = dwell_schedule(rng, m, steps, dwell)
            else:
                topo[r] = np.resize(np.array(sc.topologies), steps)
    g = fleet.gains
    assert g.alpha is not None and g.beta is not None and g.T is not None
    t = np.arange(steps + 1) * g.T
    lx = (0.7 * t)[:, None]  # one axis; the leader at constant velocity as in (8)
    lv = np.full((steps + 1, 1), 0.7)
    x0 = rng.normal(0.0, 5.0, size=(R, n, 1))
    v0 = rng.normal(0.0, 1.0, size=(R, n, 1))
    core = simulate_core(
        np.array([tp.leader_links for tp in fleet.topologies]),
        np.array([tp.adjacency for tp in fleet.topologies]),
        g.alpha,
        g.beta,
        g.T,
        lx,
        lv,
        np.zeros((n, 1)),
        x0,
        v0,
        delays,
        topo if m > 1 else None,
        keep_run0=False,
        stop=_decayed if result.verdict == "certified" else None,
    )
    err, div = core["error"], core["diverged_at"]
    steps = err.shape[1] - 1  # fewer when every run had decayed (`_decayed`)
    rows: list[dict[str, Any]] = []
    agrees = True
    for s_i, sc in enumerate(scen):
        worst_growth, worst_ratio, first_div = 0.0, 0.0, None
        for j in range(SEEDS):
            r = s_i * SEEDS + j
            last = err.shape[1] - 1 if math.isnan(div[r]) else round(div[r] / g.T)
            e = err[r, : last + 1]
            worst_growth = max(worst_growth, growth_of(e, floor=1e-9 * float(e[0])))
            worst_ratio = max(worst_ratio, float(e[-1] / max(e[0], 1e-300)))
            if not math.isnan(div[r]):
                first_div = div[r] if first_div is None else min(first_div, div[r])
        decays = first_div is None and worst_growth < 1.0 and worst_ratio < DECAYED
        ok: bool | None
        if result.verdict == "certified":
            ok = decays
        elif result.verdict == "rejected" and sc.decisive:
            ok = not decays and (worst_growth > 1.0 or first_div is not None or worst_ratio > 0.1)
        else:
            ok = None
        if ok is False:
            agrees = False
        rows.append(
            {
                "scenario": sc.label,
                "growth_per_step": worst_growth,
                "final_over_initial": worst_ratio,
                "diverged_at": first_div,
                "decays": decays,
                "agrees": ok,
            }
        )
    return _judge(result, rows, agrees, steps >= need, steps, need, R, len(scen))


def _judge(
    result: CertifyResult,
    rows: list[dict[str, Any]],
    agrees: bool,
    long_enough: bool,
    steps: int,
    need: float,
    runs: int,
    count: int,
) -> CertifyResult:
    data = {
        "steps": steps,
        "runs": runs,
        "scenarios": rows,
        "steps_needed": None if not math.isfinite(need) else math.ceil(need),
    }
    head = f"{plural(count, 'scenario')} × {SEEDS} seeds, {steps} steps"
    if result.verdict not in ("certified", "rejected"):
        worst = max(rows, key=lambda r: float(r["growth_per_step"]))
        check = Check(
            "simulation",
            None,
            f"informative only: worst scenario {worst['scenario']}, growth "
            f"×{float(worst['growth_per_step']):.5f} per step",
            data,
        )
        return replace(result, checks=(*result.checks, check))
    if agrees:
        if result.verdict == "certified":
            summary = f"{head}: every run decays"
        else:
            dec = next(r for r in rows if r["agrees"] is not None)
            summary = (
                f"witness replayed: {dec['scenario']}, growth ×{float(dec['growth_per_step']):.5f} per step"
                + (
                    f", diverged at {float(dec['diverged_at']):.1f} s"
                    if dec["diverged_at"] is not None
                    else ""
                )
            )
        return replace(result, checks=(*result.checks, Check("simulation", True, summary, data)))
    if not long_enough:
        summary = (
            f"{head}: cannot confirm within the simulation bound — the "
            + (
                f"{'transient bound κ·rate^k' if result.verdict == 'certified' else 'witness growth'}"
                f" needs about {math.ceil(need)} steps"
                if math.isfinite(need)
                else (
                    "proof gives no transient constant κ, so no length is enough"
                    if result.verdict == "certified"
                    else "witness grows too slowly to show"
                )
            )
            + "; the proof stands"
        )
        check = Check("simulation", None, summary, data)
        return replace(result, checks=(*result.checks, check), notes=(*result.notes, summary))
    summary = (
        "a run does NOT decay although the loop is certified"
        if result.verdict == "certified"
        else "the witness does NOT show in simulation"
    )
    return replace(
        result,
        checks=(*result.checks, Check("simulation", False, summary, data)),
        verdict="inconclusive",
        message=(
            f"internal inconsistency, please report: the analysis says {result.verdict} but the "
            f"simulation disagrees ({summary}); {result.message}"
        ),
    )
