"""The switched-system deciders of the chain: switching, dwell time, the witness, undecided.

Run by `auvform.certification.deciders` (which lists them in `DECIDERS` and re-exports them) on
the chain's `Context` (`auvform.certification.context`), after the single-mode and
component deciders:

* `switched_certify`: certified when every switched system (one over every mode, or one per
  constant delay: `Context.groups`) has a verified common Lyapunov function, or a complete
  product bound, below one (docs/theory.md §3);
* `dwell`: topologies that switch no faster than every ``switching.dwell`` samples, certified
  by verified multiple Lyapunov functions, rejected by a proven dwell-respecting witness;
* `switched_reject`: a proven, replayed witness of the switched system that the file allows;
* `undecided`: inconclusive, with the bounds and what stopped the search.
"""

from __future__ import annotations

import math

import auvform.certification.messages as msg
from auvform.agemodel import respects_age
from auvform.certification.age import age_phrase, analysis_detail
from auvform.certification.context import Context, _Group
from auvform.certification.evidence import (
    CertificateEvidence,
    Check,
    DelayWitness,
    DwellWitness,
    ModeRef,
    Run,
    SwitchingWitness,
)
from auvform.certification.modes import respects_dwell
from auvform.certification.steps import Decision, Step
from auvform.effort import scaled
from auvform.switching import Witness as SwitchingWitnessRaw
from auvform.switching import dwell_time_bound, replay_growth

__all__ = ["dwell", "switched_certify", "switched_reject", "undecided"]


def _delay_witness(w: SwitchingWitnessRaw) -> DelayWitness:
    """A switched-system witness over the delay modes of one topology, as a delay sequence."""
    return DelayWitness(
        tuple(int(s.delay or 0) for s in w.sequence if isinstance(s, ModeRef)),
        w.growth,
        "lyapunov",
        None,
        w.proven_growth,
        w.replayed_growth,
    )


def _what(ctx: Context) -> str:
    if ctx.fleet.delay is None:
        return "alterable topology"
    if not ctx.varying_delay:
        return "alterable topology, constant delay"
    return "time-varying delay" if not ctx.switches_topology else "topology and delay"


def _per_mode_ok(ctx: Context) -> str:
    if ctx.fleet.delay is None:
        return "every topology is stable alone"
    return (
        "every constant delay is stable"
        if not ctx.switches_topology
        else "every mode is stable alone"
    )


def _switching_check(ctx: Context, grp: _Group) -> Check:
    sa = grp.analysis
    what = _what(ctx) if grp.name == "all" else f"{_what(ctx)} {grp.name}"
    holds = True if sa.verdict == "stable" else (False if sa.verdict == "unstable" else None)
    if (
        ctx.age is not None
    ):  # the age model's question is another check's (auvform.certification.age)
        what += " under every delay sequence (the arbitrary model, which covers the age model)"
    if sa.verdict == "stable":
        s = f"{what}: stable, JSR ≤ {sa.upper:.6f} ({sa.upper_method})"
    elif sa.verdict == "unstable" and sa.witness is not None:
        s = (
            f"{what}: unstable, the sequence {msg.fmt_modes(sa.witness.sequence)} grows "
            f"×{sa.witness.growth:.6f} per step"
        )
        seq = [int(r.delay or 0) for r in sa.witness.sequence if isinstance(r, ModeRef)]
        if not respects_age(seq, ctx.age):
            s += f" (it raises the delay by more than {ctx.age} per step: not an age-model signal)"
            holds = None
    else:
        s = f"{what}: undecided, {sa.lower:.6f} ≤ JSR ≤ {sa.upper:.6f}"
    return Check(
        "switching",
        holds,
        s,
        analysis_detail(sa),
        method=(
            sa.upper_method
            if sa.verdict == "stable"
            else (sa.witness.found_by if sa.witness is not None else "product search")
        ),
    )


def switched_certify(ctx: Context) -> Step:
    """Several modes: certified when every switched system has a verified common Lyapunov
    function (or a complete product bound) below one."""
    checks = tuple(_switching_check(ctx, grp) for grp in ctx.groups)
    if not all(grp.analysis.verdict == "stable" for grp in ctx.groups):
        return Step(checks)
    upper = max(grp.analysis.upper for grp in ctx.groups)
    certs = []
    kappa: float | None = 0.0
    for grp in ctx.groups:
        c = grp.analysis.certificate
        if c is None or not c.gamma < 1 - ctx.opt.tol:  # the bound came from products
            kappa = None
            continue
        if kappa is not None:
            kappa = max(kappa, math.sqrt(c.condition))
        certs.append(
            CertificateEvidence(
                grp.name,
                "quadratic",
                tuple(m.ref for m in grp.modes),
                tuple(m.matrix for m in grp.modes),
                quadratic=c,
            )
        )
    paper = ctx.paper + (" (not evidence for controller (17))" if ctx.fleet.delay else "")
    return Step(
        checks,
        Decision(
            "certified",
            f"{_what(ctx)}: stable under every switching sequence, JSR ≤ {upper:.6f} "
            f"({'; '.join(sorted({grp.analysis.upper_method for grp in ctx.groups}))}); {paper}",
            "switched system",
            rate=upper,
            kappa=kappa,
            gamma=upper if kappa is not None else None,
            certificates=tuple(certs),
        ),
    )


def dwell(ctx: Context) -> Step:
    """Topologies that switch no faster than every ``switching.dwell`` samples: certified by
    verified multiple Lyapunov functions, rejected by a proven dwell-respecting witness."""
    tau = ctx.dwell
    if tau is None or all(grp.analysis.verdict == "stable" for grp in ctx.groups):
        return Step()
    names = [t.name for t in ctx.fleet.topologies]
    results = []
    for grp in ctx.groups:
        by_top = [[m for m in grp.modes if m.topology.name == nm] for nm in names]
        mats = [[m.matrix for m in ms] for ms in by_top]
        solves = max(1, math.ceil(scaled(ctx.opt.sdp_solves)))  # a work budget: --effort
        dr = dwell_time_bound(mats, tau, sdp_solves=solves)
        results.append((grp, by_top, dr))
    certified = all(dr.certified for _, _, dr in results)
    smallest = [dr.smallest_certified for _, _, dr in results]
    small = None if any(s is None for s in smallest) else max(s for s in smallest if s is not None)
    method = ", ".join(sorted({dr.method for _, _, dr in results}))
    rejected = next(
        (
            (g, bt, dr)
            for g, bt, dr in results
            if dr.witness is not None
            and respects_age(
                [int(bt[gi][mi].delay or 0) for gi, mi, t in dr.witness for _ in range(t)],
                ctx.age,
            )
        ),
        None,
    )
    data = {
        "dwell": tau,
        "dwell_certified": True if certified else (False if rejected else None),
        "smallest_certified_dwell": small,
        "dwell_method": method,
    }
    summary = (
        f"switching no faster than {msg.every(tau)}: "
        + ("certified" if certified else ("refuted" if rejected else "undecided"))
        + f"; {'smallest certified dwell: ' + str(small) if small else 'no dwell time certified'}"
        + f" ({method})"
    )
    holds = True if certified else (False if rejected else None)
    check = Check("dwell", holds, summary, data, method=method)
    if certified:
        return Step(
            (check,),
            Decision(
                "certified",
                f"{_per_mode_ok(ctx)}; arbitrary switching is not proven stable, but switching no "
                f"faster than {msg.every(tau)} is (smallest certified dwell: {small})",
                "dwell",
                key="switching",
                certificates=tuple(
                    CertificateEvidence(
                        g.name,
                        "dwell",
                        tuple(m.ref for ms in bt for m in ms),
                        tuple(m.matrix for ms in bt for m in ms),
                        dwell=dr.certificate,
                    )
                    for g, bt, dr in results
                    if dr.certificate is not None
                ),
            ),
        )
    if rejected is not None:
        grp, by_top, dr = rejected
        assert dr.witness is not None and dr.witness_growth is not None
        runs = tuple(Run(by_top[gi][mi].ref, t) for gi, mi, t in dr.witness)
        flat = [m for ms in by_top for m in ms]
        index = {m.ref: i for i, m in enumerate(flat)}
        seq = [index[r.mode] for r in runs for _ in range(r.samples)]
        replay = replay_growth([m.full() for m in flat], seq)
        w = DwellWitness(runs, tau, dr.witness_growth, replay)
        return Step(
            (check,),
            Decision(
                "rejected",
                msg.dwell_rejection(w, _per_mode_ok(ctx)),
                "dwell",
                witness=w,
                key="switching",
            ),
        )
    return Step((check,))


def switched_reject(ctx: Context) -> Step:
    """A proven witness of the switched system, when the file allows it (dwell respected)."""
    for grp in ctx.groups:
        w = grp.analysis.witness
        if grp.analysis.verdict != "unstable" or w is None:
            continue
        seq = tuple(s for s in w.sequence if isinstance(s, ModeRef))
        if ctx.dwell is not None and not respects_dwell(seq, ctx.dwell):
            continue
        if not respects_age([int(s.delay or 0) for s in seq], ctx.age):
            continue  # a witness of the arbitrary model that the age model does not allow
        if ctx.fleet.delay is None:
            sw = SwitchingWitness(seq, w.growth, w.proven_growth, w.replayed_growth)
            text = msg.switching_rejection(sw, _per_mode_ok(ctx), ctx.paper)
            return Step(
                decision=Decision("rejected", text, "switched system", witness=sw, key="topologies")
            )
        if not ctx.switches_topology:
            dw = _delay_witness(w)
            text = msg.delay_rejection(dw, ctx.theorem_holds, False, _per_mode_ok(ctx))
            return Step(
                decision=Decision("rejected", text, "switched system", witness=dw, key="delay")
            )
        sw = SwitchingWitness(seq, w.growth, w.proven_growth, w.replayed_growth, with_delay=True)
        text = msg.switching_rejection(sw, _per_mode_ok(ctx), ctx.paper)
        return Step(
            decision=Decision("rejected", text, "switched system", witness=sw, key="topologies")
        )
    return Step()


def undecided(ctx: Context) -> Step:
    """Nothing settled it: inconclusive, with the bounds and what stopped the search."""
    upper = max(grp.analysis.upper for grp in ctx.groups)
    lower = max(grp.analysis.lower for grp in ctx.groups)
    notes = [n for grp in ctx.groups for n in grp.analysis.notes]
    what = _what(ctx)
    sa = ctx.age_analysis
    if sa is not None:  # the age model's bounds: closed walks below, either certificate above
        lower, upper = sa.lower, min(upper, sa.upper)
        what += f" ({age_phrase(sa.max_increase)})"
    text = (
        f"{_per_mode_ok(ctx)}, but stability under {what} is not proven either way: "
        f"{lower:.6f} ≤ JSR ≤ {upper:.6f}"
    )
    # the steps a budget stopped, each with the option that would run it (`auvform.effort`);
    # otherwise what the search found, without advice that could not change the verdict
    said = (list(sa.notes) if sa is not None else []) + notes
    knobs = [n for n in said if "needs --" in n]
    shown = knobs[:2] or said[:1]
    if shown:
        text += f" ({'; '.join(shown)})"
    if ctx.dwell is not None:
        text += f"; no certificate or dwell-respecting witness for dwell {ctx.dwell} was found"
    return Step(decision=Decision("inconclusive", text, "undecided"))
