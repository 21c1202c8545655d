"""The verdict as an ordered chain of small deciders.

Each decider looks at the fleet (through a shared, lazily computed `Context`), adds checks, and
either settles the verdict or passes on. The order puts cheap, exact answers first:

reachability → the paper's theorem (reported, never evidence) → the work bound on the modes'
eigenvalues → the constant-delay spectral radii of (17) (reported) → exact structure (strongly
connected components, rational arithmetic) → the memory bound → a single unstable mode (proven)
→ per-mode certificates → components → a Lyapunov–Krasovskii functional (varying delay, when
the lift's own SDP is out of reach) → the switched system → dwell time → the switched system's
witness → undecided. Every bound is estimated from sizes before the work, never timed.

A new certificate kind is one more decider in `DECIDERS`. No decider says "certified" without a
verified certificate or an exact proof, nor "rejected" without a proven, replayable witness
that the file allows (docs/theory.md §3–§5).

The chain's `Context` lives in `auvform.certification.context`, the switched-system deciders
(switching, dwell, the switched witness, undecided) in `auvform.certification.switched`; both
are re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

import auvform.certification.messages as msg
from auvform.certification.age import age_model
from auvform.certification.context import (  # the chain's state; re-exported
    Context,
    _lam,
    accurate_rho,
    mode_rho,
)
from auvform.certification.evidence import (
    CertificateEvidence,
    Check,
    DelayWitness,
    EigenvalueWitness,
    UnreachableWitness,
    Witness,
)
from auvform.certification.families import dense_parts, varying_components
from auvform.certification.modes import (
    MAX_EIG_WORK,
    MODE_MEMORY,
    Gains3,
    eig_work,
    mode_memory,
)
from auvform.certification.sparse import (
    large_blocks,
    large_components,
    large_enclosure,
    large_undecided,
)
from auvform.certification.steps import Decision, Step
from auvform.certification.switched import (  # the switched-system deciders; re-exported
    _per_mode_ok,
    _what,
    dwell,
    switched_certify,
    switched_reject,
    undecided,
)
from auvform.effort import advice, scaled
from auvform.exact import FLINT_MAX_DIMENSION, exact_mode_stable
from auvform.large import reachable_mask
from auvform.spectra import (
    paper_delay_matrix,
    quadratic_root_moduli,
    schur_cohn_stable,
    spectral_radius,
)
from auvform.structure import certified_block_rho, components
from auvform.switching import lyapunov_certificate, prove_cycle_growth
from auvform.theorems import failed_inequalities, theorem1, theorem2
from auvform.topology import Topology, eigenvalues, unreachable_followers

__all__ = ["COMPONENT_LIFT", "DECIDERS", "SPARSE", "Context", "Decision", "Step", "decide"]

COMPONENT_LIFT = 80
"""Reduced-lift dimension above which time-varying delay is decided component by component."""


# --------------------------------------------------------------------------- deciders


def reachability(ctx: Context) -> Step:
    """Followers with no path to the leader (graph search, not a tiny eigenvalue)."""
    if ctx.fleet.sparse:
        return _sparse_reachability(ctx)
    unreachable = {t.name: unreachable_followers(t) for t in ctx.fleet.topologies}
    bad = [(i, t) for i, t in enumerate(ctx.fleet.topologies) if unreachable[t.name]]
    summary = (
        "every follower has a path to the leader"
        if not bad
        else "; ".join(
            f"{t.name}: follower{'s' if len(unreachable[t.name]) > 1 else ''} "
            f"{', '.join(map(str, unreachable[t.name]))} cannot reach the leader"
            for _, t in bad
        )
    )
    check = Check(
        "reachability",
        not bad,
        summary,
        {"unreachable": {k: list(v) for k, v in unreachable.items()}},
        method="graph search",
    )
    if not bad:
        return Step((check,))
    i, t = bad[0]
    w = UnreachableWitness(t.name, tuple(unreachable[t.name]))
    return Step(
        (check,),
        Decision(
            "rejected",
            msg.unreachable_rejection(w, ctx.paper),
            "reachability",
            witness=w,
            key=f"topologies[{i}]",
        ),
    )


def _sparse_reachability(ctx: Context) -> Step:
    """`reachability` on a large fleet: breadth-first search on the sparse graph (O(edges))."""
    lost = {t.name: np.flatnonzero(~reachable_mask(t)) + 1 for t in ctx.fleet.sparse}
    bad = [(i, t.name) for i, t in enumerate(ctx.fleet.sparse) if lost[t.name].size]
    summary = (
        "every follower reaches the leader"
        if not bad
        else "; ".join(
            f"{name}: {lost[name].size} followers cannot reach the leader (first: "
            f"{', '.join(map(str, lost[name][:6].tolist()))})"
            for _, name in bad
        )
    )
    data = {
        "unreachable": {k: v[:20].tolist() for k, v in lost.items()},
        "unreachable_count": {k: int(v.size) for k, v in lost.items()},
    }
    check = Check("reachability", not bad, summary, data, method="graph search")
    if not bad:
        return Step((check,))
    i, name = bad[0]
    first = tuple(int(x) for x in lost[name][:20])
    w = UnreachableWitness(name, first)
    text = (
        f"{lost[name].size} followers of topology {name!r} (first "
        f"{', '.join(map(str, first[:6]))}) receive nothing that leads back to the leader, so "
        "their error never decays"
    )
    return Step(
        (check,), Decision("rejected", text, "reachability", witness=w, key=f"topologies[{i}]")
    )


def paper_theorem(ctx: Context) -> Step:
    """The paper's Theorem 1 or 2, and the spectral radius of the paper's own model (P or S).

    Reported beside the verdict, as the paper's; never evidence for controller (17).
    """
    fleet, g, tol = ctx.fleet, ctx.g, ctx.opt.tol
    per: list[dict[str, object]] = []
    spectral: list[dict[str, object]] = []
    all_hold, worst_rho, agrees, sc_agrees = True, 0.0, True, True
    for top in fleet.topologies:
        lam = eigenvalues(top)
        for d in ctx.delay_values:
            if d is None:
                th = theorem1(lam, g.alpha, g.beta, g.T)
                rho = accurate_rho(top, g)
                a_eff = g.alpha
            else:
                th = theorem2(lam, g.alpha, g.beta, g.T, d)
                rho = spectral_radius(paper_delay_matrix(top.M, g.alpha, g.beta, g.T, d))
                a_eff = g.alpha * (d + 1)
            holds = bool(th.holds)
            all_hold &= holds
            fails = failed_inequalities(th)
            entry: dict[str, object] = {"topology": top.name, "holds": holds}
            if d is not None:
                entry["delay"] = d
            entry["failed"] = [
                {"lambda": _lam(lam[i]), "inequalities": f} for i, f in enumerate(fails) if f
            ]
            per.append(entry)
            root_rho = float(quadratic_root_moduli(lam, a_eff, g.beta, g.T).max())
            sc = bool(schur_cohn_stable(lam, a_eff, g.beta, g.T).all())
            if abs(rho - 1.0) > 1e-6 and d is None:
                agrees &= holds == (rho < 1.0)
                sc_agrees &= sc == (rho < 1.0)
            worst_rho = max(worst_rho, rho)
            s_entry: dict[str, object] = {"topology": top.name, "rho": rho, "rho_roots": root_rho}
            if d is not None:
                s_entry["delay"] = d
            spectral.append(s_entry)
    delayed = fleet.delay is not None
    failing = [
        f"{e['topology']}" + (f" d={e['delay']}" if "delay" in e else "")
        for e in per
        if not e["holds"]
    ]
    summary = (
        f"paper's Theorem {'2' if delayed else '1'} {'(19)–(21)' if delayed else '(11)–(13)'} "
        + ("holds" if all_hold else "fails for " + ", ".join(failing[:6]))
    )
    theorem = Check(
        "theorem-2" if delayed else "theorem-1", all_hold, summary, {"per_mode": per}, paper=True
    )
    which = "ρ(S) of the paper's model (18)" if delayed else "ρ(P) of (10)"
    spec = Check(
        "spectral",
        worst_rho < 1.0 - tol,
        f"{which}: max {worst_rho:.6f}"
        + ("" if agrees else " — DISAGREES with the theorem (a bug, please report)"),
        {
            "rho": worst_rho,
            "per_mode": spectral,
            "agrees_with_theorem": agrees,
            "schur_cohn_agrees": sc_agrees,
        },
        paper=delayed,
        method="eigenvalues of the strongly connected blocks" if not delayed else "eigenvalues",
    )
    return Step((theorem, spec))


def exact_structure(ctx: Context) -> Step:
    """Exact per-mode verdicts from the strongly connected components (docs/theory.md §4).

    Rejects when a mode is exactly unstable; certifies when the fleet is one fixed set of
    modes (one topology; no delay or a constant unknown delay) and every mode is exactly stable.
    """
    exact = ctx.exact
    known = {k: v for k, v in exact.items() if v is not None}
    if not known:
        return Step()
    g = ctx.g
    tops = {t.name: t for t in ctx.fleet.topologies}
    for ref, stable in known.items():
        if stable:
            continue
        top = tops[ref.topology]
        if ref.delay is None:
            lam, rho, comp = _worst_eigenvalue(top, g)
            ew = EigenvalueWitness(top.name, lam, rho, "exact", comp)
            w: Witness = ew
            text = msg.eigenvalue_rejection(ew, ctx.paper)
            key = "gains"
        dec = ctx.exact_decisions[ref]
        bad = dec.unstable_component if dec is not None else None
        enc = (
            certified_block_rho(top, g.alpha, g.beta, g.T, ref.delay, bad)
            if bad is not None
            else None
        )
        if ref.delay is not None:
            rho = mode_rho(top, g, ref.delay)
            w = DelayWitness(
                (ref.delay,),
                rho,
                "exact",
                top.name if ctx.switches_topology else None,
                proven_growth=enc[0] if enc is not None and enc[0] > 1 else None,
            )
            text = msg.delay_rejection(w, ctx.theorem_holds, ctx.switches_topology, "")
            key = "delay"
        check = Check(
            "exact",
            False,
            f"mode {ref} is not Schur stable in exact rational arithmetic (characteristic "
            "polynomial of each strongly connected block, Schur–Cohn)"
            + (msg.root_enclosure(enc) if enc is not None else ""),
            {"modes": [str(ref)]}
            | ({"rho_enclosure": [enc[0], enc[1]]} if enc is not None else {}),
            method="exact",
        )
        return Step((check,), Decision("rejected", text, "exact", witness=w, key=key))
    single_set = not ctx.switches_topology and not ctx.varying_delay
    if not (single_set and len(known) == len(exact)):
        return Step()
    rate = max(ctx.rho)
    if not rate < 1 - ctx.opt.tol:
        return Step(notes=(f"exactly stable, but ρ = {rate:.10f} is within {ctx.opt.tol:g} of 1",))
    kappa, gamma, certs = _kappa_and_certificates(ctx)
    labels = ", ".join(str(r) for r in exact)
    check = Check(
        "exact",
        True,
        f"Schur stable in exact rational arithmetic (characteristic polynomial of each strongly "
        f"connected block, Schur–Cohn): {labels}",
        {"modes": [str(r) for r in exact], "components": len(components(ctx.fleet.topologies[0]))},
        method="exact",
    )
    delay = ctx.fleet.delay
    if delay is None:
        text = f"fixed topology: ρ = {msg.rho_text(rate)} < 1; {ctx.paper}"
    elif not ctx.theorem_holds:
        text = (
            f"the paper's Theorem 2 fails, yet the loop of controller (17) is stable for every "
            f"constant delay in [{delay.min}, {delay.max}] (max ρ(Φ_d) = {msg.rho_text(rate)})"
        )
    else:
        text = (
            f"constant delay in [{delay.min}, {delay.max}]: ρ = {msg.rho_text(rate)} < 1; {ctx.paper} "
            "(but it is not evidence for controller (17))"
        )
    return Step(
        (check,),
        Decision(
            "certified", text, "exact", rate=rate, kappa=kappa, gamma=gamma, certificates=certs
        ),
    )


def _kappa_and_certificates(
    ctx: Context,
) -> tuple[float | None, float | None, tuple[CertificateEvidence, ...]]:
    """Per-mode Lyapunov functions where floating point can verify them: κ = √cond(P), γ."""
    if mode_memory(ctx.fleet) > MODE_MEMORY // 8:
        return None, None, ()
    certs: list[CertificateEvidence] = []
    kappa, gamma = 0.0, 0.0
    for m in ctx.modes:
        if m.matrix.shape[0] > 400:
            return None, None, ()
        c = lyapunov_certificate(m.matrix)
        if c is None or not c.gamma < 1:
            return None, None, tuple(certs)
        kappa = max(kappa, math.sqrt(c.condition))
        gamma = max(gamma, c.gamma)
        certs.append(
            CertificateEvidence(str(m.ref), "per-mode", (m.ref,), (m.matrix,), quadratic=c)
        )
    return kappa, gamma, tuple(certs)


def _worst_eigenvalue(top: Topology, g: Gains3) -> tuple[complex, float, tuple[int, ...]]:
    M = top.M
    best: tuple[complex, float, tuple[int, ...]] = (0j, -1.0, ())
    for c in components(top):
        idx = np.array(c.followers) - 1
        block = M[np.ix_(idx, idx)]
        lams = (
            [complex(block[0, 0])]
            if c.size == 1
            else [complex(x) for x in np.linalg.eigvals(block)]
        )
        roots = quadratic_root_moduli(np.array(lams), g.alpha, g.beta, g.T)
        j = int(np.argmax(roots))
        if roots[j] > best[1]:
            best = (lams[j], float(roots[j]), c.followers)
    return best


def _too_large(ctx: Context, what: str, knob: str = "") -> Step:
    """Inconclusive before the work: ``what`` would exceed its bound (a size, not a time);
    ``knob`` is the option that would run it ("needs --effort 4 (…)"), if any."""
    return Step(
        decision=Decision(
            "inconclusive",
            f"{what}: skipped; " + (f"it {knob}, or " if knob else "") + "lower delay.max or "
            "the number of topologies",
            "resources",
            key="delay" if ctx.fleet.delay else "topologies",
        )
    )


def eigen_budget(ctx: Context) -> Step:
    """Refuse, before computing them, mode eigenvalues whose work would exceed the bound
    (estimated from sizes, `eig_work`: the same answer on any machine)."""
    work = eig_work(ctx.fleet)
    if work <= scaled(MAX_EIG_WORK):
        return Step()
    return _too_large(
        ctx,
        f"the eigenvalues of the {len(ctx.fleet.topologies)} × {len(ctx.delay_values)} modes "
        f"would cost {work:.1e} work units (at most {scaled(MAX_EIG_WORK):.1e}: Σ size³ over "
        "their strongly connected blocks)",
        advice(work, MAX_EIG_WORK),
    )


def resources(ctx: Context) -> Step:
    """Refuse, before building them, modes that would not fit in memory."""
    need = mode_memory(ctx.fleet)
    if need <= MODE_MEMORY:
        return Step()
    n = ctx.fleet.followers
    return _too_large(
        ctx,
        f"the {len(ctx.fleet.topologies)} × {len(ctx.delay_values)} lifted modes of dimension "
        f"{n * ((ctx.fleet.delay.max if ctx.fleet.delay else 0) + 2)} would need "
        f"{need / 2**30:.1f} GiB (at most {MODE_MEMORY / 2**30:.0f} GiB)",
    )


def lifted_delay(ctx: Context) -> Step:
    """The constant-delay spectral radii of the exact loop of (17), reported per delay."""
    if ctx.fleet.delay is None:
        return Step()
    refs = [(t.name, d) for t in ctx.fleet.topologies for d in ctx.delay_values]
    per_d: dict[str, float] = {}
    for (_name, d), r in zip(refs, ctx.rho):
        per_d[str(d)] = max(per_d.get(str(d), 0.0), r)
    return Step(
        (
            Check(
                "lifted-delay",
                all(r < 1 - ctx.opt.tol for r in ctx.rho),
                "exact loop of (17), constant delay: "
                + ", ".join(f"ρ(Φ_{d}) = {msg.rho_text(r)}" for d, r in per_d.items()),
                {
                    "rho": per_d,
                    "per_mode": [
                        {"topology": name, "delay": d, "rho": r}
                        for (name, d), r in zip(refs, ctx.rho)
                    ],
                    "dimension": 2 * ctx.fleet.followers * (ctx.fleet.delay.max + 1),
                },
                method="eigenvalues of the reduced lift",
            ),
        )
    )


def unstable_mode(ctx: Context) -> Step:
    """A single mode unstable on its own, proven (exactly, or by a verified Lyapunov function
    of the second kind); a floating-point ρ > 1 alone proves nothing."""
    tol = ctx.opt.tol
    worst = int(np.argmax(ctx.rho))
    r = ctx.rho[worst]
    if not r > 1 + tol:
        return Step()
    m = ctx.modes[worst]
    if ctx.exact.get(m.ref) is True:
        return Step()  # exactly stable: the floating-point ρ is an artefact
    proven = ctx.exact.get(m.ref) is False or prove_cycle_growth([m.matrix], [0], 1 + 0.5 * (r - 1))
    if not proven:
        return Step(
            notes=(
                f"floating point gives ρ = {r:.6f} > 1 for mode {m.ref}, but it could not be "
                "proven (numerically fragile)",
            )
        )
    proof = "exact" if ctx.exact.get(m.ref) is False else "lyapunov"
    if m.delay is None:
        lam, _rho, comp = _worst_eigenvalue(m.topology, ctx.g)
        ew = EigenvalueWitness(m.topology.name, lam, r, proof, comp)
        return Step(
            decision=Decision(
                "rejected", msg.eigenvalue_rejection(ew, ctx.paper), "unstable mode", witness=ew
            )
        )
    w = DelayWitness((m.delay,), r, proof, m.topology.name if ctx.switches_topology else None)
    return Step(
        decision=Decision(
            "rejected",
            msg.delay_rejection(w, ctx.theorem_holds, ctx.switches_topology, ""),
            "unstable mode",
            witness=w,
            key="delay",
        )
    )


def per_mode(ctx: Context) -> Step:
    """One fixed set of modes (one topology; no delay, or a constant unknown delay): a verified
    Lyapunov function per mode, or the exact Schur test where floating point cannot vouch."""
    if ctx.switches_topology or ctx.varying_delay:
        return Step()
    tol, g = ctx.opt.tol, ctx.g
    worst_rho = max(ctx.rho)
    if worst_rho > 1 + tol:  # `unstable_mode` could not prove it: say so, not "marginal"
        m = ctx.modes[int(np.argmax(ctx.rho))]
        return Step(
            decision=Decision(
                "inconclusive",
                f"not proven either way: floating point gives ρ = {worst_rho:.10f} > 1 for mode "
                f"{m.ref}, but neither a Lyapunov function of the second kind nor exact "
                f"arithmetic (dimension {m.matrix.shape[0]}, at most {FLINT_MAX_DIMENSION} "
                "per strongly connected block) proves its growth",
                "per-mode",
            )
        )
    if worst_rho >= 1 - tol:
        return Step(
            decision=Decision(
                "inconclusive",
                f"numerically marginal: ρ = {worst_rho:.10f} is within {tol:g} of 1",
                "per-mode",
            )
        )
    certs: list[CertificateEvidence] = []
    exact_modes: list[str] = []
    gammas: list[float] = []
    kappa = 0.0
    for m, r in zip(ctx.modes, ctx.rho):
        c = lyapunov_certificate(m.matrix)
        if c is not None and c.gamma < 1 - tol:
            certs.append(CertificateEvidence(str(m.ref), "per-mode", (m.ref,), (m.matrix,), c))
            gammas.append(c.gamma)
            kappa = max(kappa, math.sqrt(c.condition))
            continue
        exact = ctx.exact.get(m.ref)
        if exact is None:
            exact = exact_mode_stable(m.topology, g.alpha, g.beta, g.T, m.delay)
        if exact is None:
            return Step(
                decision=Decision(
                    "inconclusive",
                    f"ρ = {r:.6f} < 1 but no Lyapunov function verified below 1 and the mode is "
                    "too large for exact arithmetic (numerically fragile)",
                    "per-mode",
                )
            )
        if not exact:
            return Step(
                decision=Decision(
                    "inconclusive",
                    f"numerically fragile: floating point gives ρ = {r:.10f} < 1, but exact "
                    f"arithmetic finds a root of the characteristic polynomial of mode {m.ref} "
                    "on or outside the unit circle",
                    "per-mode",
                )
            )
        exact_modes.append(str(m.ref))
    delay = ctx.fleet.delay
    what = "fixed topology" if delay is None else f"constant delay in [{delay.min}, {delay.max}]"
    checks = []
    if gammas:
        checks.append(
            Check(
                "lyapunov",
                True,
                f"{what}: verified Lyapunov function per mode, ‖·‖_P ≤ {max(gammas):.6f}"
                + (f" ({len(gammas)} of {len(ctx.modes)} modes)" if exact_modes else ""),
                {"gamma": max(gammas), "modes": len(gammas)},
                method="discrete Lyapunov equation, verified by Cholesky",
            )
        )
    if exact_modes:
        checks.append(
            Check(
                "exact",
                True,
                "Schur stable in exact rational arithmetic (characteristic polynomial, "
                f"Schur–Cohn): {', '.join(exact_modes)}",
                {"modes": exact_modes},
                method="exact",
            )
        )
    text = f"{what}: ρ = {msg.rho_text(worst_rho)} < 1; {ctx.paper}" + (
        " (but it is not evidence for controller (17))" if delay is not None else ""
    )
    if delay is not None and not ctx.theorem_holds:
        text = (
            f"the paper's Theorem 2 fails, yet the loop of controller (17) is stable for every "
            f"constant delay in [{delay.min}, {delay.max}] (max ρ(Φ_d) = {msg.rho_text(worst_rho)})"
        )
    return Step(
        tuple(checks),
        Decision(
            "certified",
            text,
            "per-mode",
            rate=worst_rho,
            kappa=kappa if not exact_modes else None,
            gamma=max(gammas) if gammas and not exact_modes else None,
            certificates=tuple(certs),
        ),
    )


def component_families(ctx: Context) -> Step:
    """Time-varying delay on one topology with several strongly connected components: the
    family {R_d} is block triangular for one follower order, so its JSR is the largest JSR of
    the component families (docs/theory.md §4). Each distinct component is analysed alone, on
    a lift of size n_c(d_max + 2); a component's proven witness is a witness for the fleet
    (ρ of a block-triangular product is the largest ρ of its diagonal blocks). The verdict's
    certificate is a ``components`` or ``block-witness`` record
    (`auvform.certification.families`).

    Used when the whole reduced lift is larger than ``COMPONENT_LIFT`` (where one certificate
    on the whole lift is within reach, it is preferred)."""
    delay = ctx.fleet.delay
    if ctx.switches_topology or not ctx.varying_delay or delay is None:
        return Step()
    if ctx.fleet.followers * (delay.max + 2) <= COMPONENT_LIFT:
        return Step()
    top = ctx.fleet.topologies[0]
    parts = dense_parts(top)
    if sum(p.count for p in parts) == 1:
        return Step()
    step = varying_components(ctx, top.name, parts, _per_mode_ok(ctx), False)
    if step.decision is None:
        return Step(notes=tuple(f"{n}; analysing the whole fleet" for n in step.notes))
    return step


def krasovskii(ctx: Context) -> Step:
    """Time-varying delay where a common quadratic function on the whole lift is out of reach
    (`auvform.switching.sdp_cost` over ``MAX_SDP_COST``): a Lyapunov–Krasovskii functional,
    whose LMIs have the size of a few vehicle states whatever delay.max
    (`auvform.krasovskii`). It is a quadratic form on the reduced lift and is verified there,
    on the very modes, exactly like the lift's own certificate (docs/theory.md §3); when none
    verifies, the chain goes on."""
    from auvform.krasovskii import METHOD, krasovskii_certificate, krasovskii_cost
    from auvform.switching import MAX_SDP_COST, sdp_cost

    delay = ctx.fleet.delay
    if not ctx.varying_delay or delay is None:
        return Step()
    n, tops = ctx.fleet.followers, ctx.fleet.topologies
    lift = sdp_cost(n * (delay.max + 2), len(ctx.modes))
    cost = krasovskii_cost(n, delay.min, len(tops))
    # the lift's own SDP is asked up to MAX_SDP_COST (a choice of method: not scaled); the
    # functional's SDP is a budget (scaled by --effort, `auvform.effort`)
    if lift <= MAX_SDP_COST or cost > scaled(MAX_SDP_COST):
        return Step()
    lower = max(ctx.rho)
    targets = [1 - 1e-6] if ctx.opt.quick else [1 - 1e-6, lower + 0.5 * (1 - lower)]
    g = ctx.g
    cert, solves = krasovskii_certificate(
        tops, g.alpha, g.beta, g.T, delay.min, delay.max, targets, values=delay.values
    )
    if cert is None or not cert.gamma < 1 - ctx.opt.tol:
        return Step(
            notes=(
                f"no Lyapunov–Krasovskii functional for delay {delay.min}..{delay.max} was "
                f"verified ({solves} SDP solves of LMIs {(5 if delay.min == 0 else 6) * 2 * n} "
                "wide); analysing the lift",
            )
        )
    check = Check(
        "switching",
        True,
        f"{_what(ctx)}: stable, JSR ≤ {cert.gamma:.6f} ({METHOD})",
        {
            "upper": cert.gamma,
            "gamma": cert.gamma,
            "upper_method": METHOD,
            "rho_per_mode": list(ctx.rho),
            "sdp_solves": solves,
            "lmi_size": (5 if delay.min == 0 else 6) * 2 * n,
            "lift_sdp_cost": lift,
            "sdp_cost": cost,
        },
        method=METHOD,
    )
    paper = ctx.paper + " (not evidence for controller (17))"
    return Step(
        (check,),
        Decision(
            "certified",
            f"{_what(ctx)}: stable under every delay sequence, JSR ≤ {cert.gamma:.6f} "
            f"({METHOD}); {paper}",
            "krasovskii",
            rate=cert.gamma,
            kappa=math.sqrt(cert.condition),
            gamma=cert.gamma,
            certificates=(
                CertificateEvidence(
                    "all",
                    "quadratic",
                    tuple(m.ref for m in ctx.modes),
                    tuple(m.matrix for m in ctx.modes),
                    quadratic=cert,
                ),
            ),
        ),
    )


Decider = Callable[[Context], Step]

DECIDERS: tuple[Decider, ...] = (
    reachability,
    paper_theorem,
    eigen_budget,
    lifted_delay,
    exact_structure,
    resources,
    unstable_mode,
    per_mode,
    large_blocks,
    large_enclosure,
    component_families,
    large_components,
    krasovskii,
    age_model,
    switched_certify,
    dwell,
    switched_reject,
    large_undecided,
    undecided,
)
SPARSE: frozenset[Decider] = frozenset(
    {reachability, large_blocks, large_enclosure, large_components, large_undecided}
)
"""The deciders that take a large fleet (`auvform.certification.sparse`); the others read dense
modes and step aside for it, so one chain decides both (docs/theory.md §8)."""


@dataclass(frozen=True)
class Outcome:
    """The chain's result: every check in order, the decision, and the notes gathered."""

    checks: tuple[Check, ...]
    decision: Decision
    notes: tuple[str, ...] = field(default_factory=tuple)


def _fold_arbitrary_switching(checks: list[Check]) -> list[Check]:
    """A dwell certificate answers the file's question; the analysis of *arbitrary* switching
    (which the dwell time excludes) moves into the dwell check (``arbitrary_switching``), so a
    certified verdict shows no "switching: no" row beside it."""
    arbitrary = [c for c in checks if c.name == "switching"]
    out = []
    for c in checks:
        if c.name == "switching":
            continue
        if c.name == "dwell" and arbitrary:
            extra = "; ".join(f"arbitrary switching (not allowed): {a.summary}" for a in arbitrary)
            data = {**c.data, "arbitrary_switching": [dict(a.data) for a in arbitrary]}
            c = Check(c.name, c.holds, f"{c.summary}; {extra}", data, c.paper, c.method)
        out.append(c)
    return out


def decide(ctx: Context, deciders: Sequence[Decider] = DECIDERS) -> Outcome:
    """Run the deciders in order until one settles the verdict."""
    checks: list[Check] = []
    notes: list[str] = []
    for decider in deciders:
        if ctx.fleet.sparse and decider not in SPARSE:
            continue
        step = decider(ctx)
        checks.extend(step.checks)
        notes.extend(step.notes)
        if step.decision is not None:
            if step.decision.verdict == "certified" and step.decision.method == "dwell":
                checks = _fold_arbitrary_switching(checks)
            return Outcome(tuple(checks), step.decision, tuple(notes))
    raise AssertionError("the last decider always decides")  # pragma: no cover
