"""Large fleets in the decider chain, on a sparse representation of the modes (docs/theory.md §8).

A fleet above `auvform.limits.MAX_FOLLOWERS` followers comes as `auvform.large.SparseTopology`
graphs; it runs through the same chain as a dense fleet (`auvform.certification.deciders`),
where the deciders that read dense modes step aside and these take over:

* `large_blocks` (no delay): singleton strongly connected components (λ = K_ii exactly) and
  directed blocks of at most 64 followers (their characteristic polynomial), exact either way;
* `large_enclosure` (no delay): the symmetric blocks (weighted Gershgorin and Collatz–Wielandt
  bounds, exact Rayleigh quotients, Lanczos with a banded Cholesky proof) and Gershgorin discs
  of the larger directed blocks; certifies one topology, rejects on a Rayleigh quotient;
* `large_components` (delay): one distinct component at a time
  (`auvform.certification.families`), as for a dense fleet;
* `large_undecided`: what stayed open, and why.

Every verdict carries its certificate record (`auvform.sparserecords`: ``enclosure``,
``components``, ``block-witness``; ``unreachable`` from the reachability decider), which
`auvform verify` re-checks from the fleet data in time linear in the edges, or proportional to
the Cholesky factor where only that proof decides (docs/certificates.md §4).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np

from auvform.certification.evidence import (
    CertificateEvidence,
    Check,
    EigenvalueWitness,
    ModeRef,
)
from auvform.certification.families import constant_components, sparse_parts, varying_components
from auvform.certification.steps import Decision, Step
from auvform.large import (
    LargeAnalysis,
    Structure,
    disc_stable,
    lambda_star,
    pieces_rate,
    point_stable,
    quadratic_root_moduli_of,
    structure,
    tight_enclosure,
)
from auvform.largeblocks import block_stable
from auvform.sparserecords import block_witness_record, enclosure_record
from auvform.structure import certified_block_rho
from auvform.topology import Topology

Context = Any
"""`auvform.certification.deciders.Context` (not imported: the chain imports this module)."""

__all__ = ["large_blocks", "large_components", "large_enclosure", "large_undecided"]

ITERATIONS = 30
"""Power and inverse iterations of the cheap enclosures (each O(edges)): work, never seconds."""


def delay_free(ctx: Context) -> bool:
    """No delay, or the delay 0..0 (whose one mode R_0 is P of (10))."""
    d = ctx.fleet.delay
    return d is None or d.max == 0


def _structures(ctx: Context) -> list[Structure]:
    """One `auvform.large.Structure` per topology, computed once per certification."""
    key = "large.structures"
    if key not in ctx.memo:
        real = delay_free(ctx)  # the symmetric enclosure serves the delay-free loop only
        ctx.memo[key] = [structure(t, ITERATIONS, real=real) for t in ctx.fleet.sparse]
    out: list[Structure] = ctx.memo[key]
    return out


def _open(ctx: Context, reason: str) -> None:
    ctx.memo.setdefault("large.open", []).append(reason)


def _mode(ctx: Context, name: str) -> ModeRef:
    return ModeRef(name, None if ctx.fleet.delay is None else 0)


def _evidence(rec: object, mode: ModeRef) -> tuple[CertificateEvidence, ...]:
    if rec is None:
        return ()
    kind = getattr(rec, "kind", "block-witness")
    return (CertificateEvidence(str(mode), kind, (mode,), (), record=rec),)  # type: ignore[arg-type]


def _rho(lam: complex, ctx: Context) -> float:
    g = ctx.g
    return float(quadratic_root_moduli_of(np.array([lam]), g.alpha, g.beta, g.T)[0])


def _block_topology(matrix: tuple[tuple[int, ...], ...], name: str) -> Topology:
    """The diagonal block M_c = K_c − A_cc as a topology (b = K_c − row sums of A_cc)."""
    M = np.array(matrix, dtype=float)
    A = -(M - np.diag(np.diag(M)))
    return Topology(name, M.sum(axis=1), A)


def large_blocks(ctx: Context) -> Step:
    """No delay: the eigenvalues of M = B + L known exactly, from singleton SCCs (λ = K_ii) and
    from directed blocks of at most 64 followers (χ_c, fraction-free Schur–Cohn); an unstable
    one is a proven eigenvalue of the fleet's P, so the topology is rejected with it."""
    if not ctx.fleet.sparse or not delay_free(ctx):
        return Step()
    g, one = ctx.g, Fraction(1)
    many = len(ctx.fleet.sparse) > 1
    checks: list[Check] = []
    for st in _structures(ctx):
        a = st.analysis
        pre = f"{a.name}: " if many else ""
        svals = a.singleton_values
        bad = next(
            (k for k in svals if not point_stable(Fraction(k), g.alpha, g.beta, g.T, one)), None
        )
        if svals:
            shown = ", ".join(map(str, svals[:8])) + (", …" if len(svals) > 8 else "")
            checks.append(
                Check(
                    pre + "singleton components",
                    bad is None,
                    f"{int(st.single.sum())} followers, λ = K_ii ∈ {{{shown}}}: "
                    + ("all stable" if bad is None else f"λ = {bad} unstable"),
                    {"values": list(svals[:64])},
                    method="exact",
                )
            )
        if bad is not None:
            i = int(np.flatnonzero(st.single & (st.Kd == bad))[0]) + 1
            rho = _rho(complex(bad), ctx)
            w = EigenvalueWitness(a.name, complex(bad), rho, "exact", (i,))
            rec = block_witness_record(
                [(a.name, _mode(ctx, a.name).delay)], _dmax(ctx), (i,), (), rho
            )
            text = (
                f"topology {a.name!r} is unstable: λ = {bad} of B + L has ρ(Q_λ) = {rho:.6f} ≥ 1 "
                f"(follower {i} is a strongly connected component on its own, so λ is an "
                "eigenvalue exactly)"
            )
            return Step(
                tuple(checks),
                Decision(
                    "rejected",
                    text,
                    "large blocks",
                    witness=w,
                    certificates=_evidence(rec, _mode(ctx, a.name)),
                ),
            )
        if not a.blocks:
            continue
        bad_b = next((b for b in a.blocks if not block_stable(b, g.alpha, g.beta, g.T, one)), None)
        checks.append(
            Check(
                pre + "directed blocks (exact)",
                bad_b is None,
                f"{sum(b.size * b.count for b in a.blocks)} followers in {len(a.blocks)} distinct "
                "strongly connected blocks of ≤ 64: "
                + ("all Schur stable" if bad_b is None else f"the block of {bad_b.size} unstable"),
                {"blocks": len(a.blocks)},
                method="exact",
            )
        )
        if bad_b is not None:
            lams = np.array(bad_b.eigenvalues)
            worst = complex(
                lams[int(np.argmax(quadratic_root_moduli_of(lams, g.alpha, g.beta, g.T)))]
            )
            enc = certified_block_rho(
                _block_topology(bad_b.matrix, a.name),
                g.alpha,
                g.beta,
                g.T,
                None,
                tuple(range(1, bad_b.size + 1)),
            )
            growth = enc[0] if enc is not None and enc[0] > 1 else _rho(worst, ctx)
            w = EigenvalueWitness(a.name, worst, _rho(worst, ctx), "exact", bad_b.followers)
            rec = block_witness_record(
                [(a.name, _mode(ctx, a.name).delay)], _dmax(ctx), bad_b.followers, (), growth
            )
            f = bad_b.followers
            text = (
                f"topology {a.name!r} is unstable: followers {', '.join(map(str, f[:6]))}"
                f"{', …' if len(f) > 6 else ''} form a strongly connected block whose factor of "
                "det(sI − P) has a root on or outside the unit circle (exact Schur–Cohn); its worst "
                f"eigenvalue λ ≈ {worst:.6g} of B + L gives ρ(Q_λ) ≈ {_rho(worst, ctx):.6f}"
            )
            return Step(
                tuple(checks),
                Decision(
                    "rejected",
                    text,
                    "large blocks",
                    witness=w,
                    certificates=_evidence(rec, _mode(ctx, a.name)),
                ),
            )
    return Step(tuple(checks))


def _dmax(ctx: Context) -> int | None:
    return None if ctx.fleet.delay is None else ctx.fleet.delay.max


def _symmetric(
    ctx: Context, st: Structure, star: Fraction | None
) -> tuple[LargeAnalysis, bool | None, tuple[Fraction, np.ndarray, str] | None, str]:
    """The symmetric blocks against the stable set (0, λ*): (the enclosure, inside (True) /
    outside (False) / undecided (None), a Rayleigh witness, how). The cheap bounds first, then
    a power-iteration Rayleigh quotient, then Lanczos and Cholesky (docs/theory.md §8.5)."""
    a = st.analysis
    assert a.real is not None
    if star is not None and Fraction(a.real.hi) < star:
        return a, True, None, a.real.hi_method
    rq, xi = st.rayleigh(ITERATIONS)
    if rq > 0 and (star is None or rq >= star):
        return a, False, (rq, xi, "rayleigh"), "rayleigh"
    tight, sb = tight_enclosure(st, star)
    if sb is not None and sb.rejected and sb.rayleigh is not None and sb.vector is not None:
        return a, False, (sb.rayleigh, sb.vector, "lanczos-rayleigh"), "lanczos-rayleigh"
    if sb is not None and sb.sigma_hi is not None and tight.real is not None:
        ok = star is not None and Fraction(tight.real.hi) < star
        return tight, True if ok else None, None, "cholesky"
    return a, None, None, "none" if sb is None else sb.detail


def large_enclosure(ctx: Context) -> Step:
    """No delay: every eigenvalue of M inside the stable set (0, λ*) of Q_λ (symmetric blocks)
    or inside S₁ (discs): certified, with the rate of the ladder (docs/theory.md §8.4), when the
    fleet has one topology; rejected when an exact Rayleigh quotient reaches λ*."""
    if not ctx.fleet.sparse or not delay_free(ctx):
        return Step()
    g, one = ctx.g, Fraction(1)
    star = lambda_star(g.alpha, g.beta, g.T)
    many = len(ctx.fleet.sparse) > 1
    checks: list[Check] = []
    decided: list[LargeAnalysis] = []
    for st in _structures(ctx):
        a = st.analysis
        pre = f"{a.name}: " if many else ""
        ok: bool | None = True
        if a.real is not None:
            a, ok, wit, how = _symmetric(ctx, st, star)
            real = a.real
            assert real is not None
            lam_text = "none" if star is None else f"{float(star):.6g}"
            checks.append(
                Check(
                    pre + "symmetric blocks",
                    ok,
                    f"{real.rows} followers, eigenvalues in [{real.lo:.6g}, {real.hi:.6g}] "
                    f"({real.lo_method} / {real.hi_method}); stable set (0, {lam_text})"
                    + (f"; Rayleigh quotient {float(wit[0]):.6g} is outside" if wit else ""),
                    {
                        "lo": real.lo,
                        "hi": real.hi,
                        "lambda_star": None if star is None else float(star),
                    },
                    method=how,
                )
            )
            if wit is not None:
                q, vec, proof = wit
                rho = _rho(complex(float(q)), ctx)
                rows = tuple(int(i) + 1 for i in np.flatnonzero(st.real_rows))
                rec = block_witness_record(
                    [(a.name, _mode(ctx, a.name).delay)],
                    _dmax(ctx),
                    rows,
                    tuple(int(x) for x in vec),
                    rho,
                )
                w = EigenvalueWitness(a.name, complex(float(q)), rho, proof, None)
                text = (
                    f"topology {a.name!r} is unstable: λ = {float(q):.6g} of B + L has ρ(Q_λ) ≥ 1 "
                    "(the Rayleigh quotient of an integer vector (exact) bounds λ_max below)"
                )
                return Step(
                    tuple(checks),
                    Decision(
                        "rejected",
                        text,
                        "large enclosure",
                        witness=w,
                        certificates=_evidence(rec, _mode(ctx, a.name)),
                    ),
                )
        if a.discs:
            inside = all(disc_stable(d, g.alpha, g.beta, g.T, one) for d in a.discs)
            checks.append(
                Check(
                    pre + "directed blocks",
                    True if inside else None,
                    f"{int(st.disc_rows.sum())} followers in {len(a.discs)} distinct Gershgorin discs "
                    + (
                        "inside the stable set" if inside else "not all shown inside the stable set"
                    ),
                    {"discs": len(a.discs)},
                    method="gershgorin",
                )
            )
            ok = ok and inside
        if ok:
            decided.append(a)
        else:
            _open(ctx, "enclosure")
    if many or len(decided) != len(ctx.fleet.sparse):
        return Step(tuple(checks))
    a = decided[0]
    rate = pieces_rate(a, g.alpha, g.beta, g.T)
    mode = _mode(ctx, a.name)
    rec = enclosure_record(a.name, a, rate, mode.delay)
    parts = sorted({c.method for c in checks if c.method and c.holds})
    text = (
        f"every eigenvalue of B + L ({ctx.fleet.followers} followers) is enclosed in the stable "
        f"set of Theorem 1's Q_λ "
        + (
            f"by the sparse bounds ({', '.join(parts)})"
            if parts
            else "(every strongly connected component a single follower or a directed block of "
            "at most 64, each decided exactly)"
        )
        + ("" if rate is None else f": ρ(P) ≤ {rate:.6f}")
    )
    return Step(
        tuple(checks),
        Decision(
            "certified", text, "large enclosure", rate=rate, certificates=_evidence(rec, mode)
        ),
    )


def large_components(ctx: Context) -> Step:
    """A delay: every topology decided one distinct strongly connected component at a time
    (`auvform.certification.families`); rejected when one topology's loop is (the fleet may
    stay in it), certified when the fleet has one topology and it is stable."""
    if not ctx.fleet.sparse or delay_free(ctx):
        return Step()
    many = len(ctx.fleet.sparse) > 1
    checks: list[Check] = []
    notes: list[str] = []
    certified: Step | None = None
    for st in _structures(ctx):
        parts = sparse_parts(st)
        if isinstance(parts, str):
            _open(ctx, f"delay: {parts}")
            continue
        name = st.analysis.name
        step = (
            varying_components(ctx, name, parts, "", many)
            if ctx.varying_delay
            else constant_components(ctx, name, parts, many)
        )
        checks.extend(step.checks)
        notes.extend(step.notes)
        if step.decision is None:
            _open(ctx, "delay: " + "; ".join(step.notes))
        elif step.decision.verdict == "rejected":
            return Step(tuple(checks), step.decision, tuple(notes))
        else:
            certified = step
    if certified is not None and not many and certified.decision is not None:
        return Step(tuple(checks), certified.decision, tuple(notes))
    return Step(tuple(checks), notes=tuple(notes))


def large_undecided(ctx: Context) -> Step:
    """Nothing settled a large fleet: inconclusive, saying what the sparse path did not decide."""
    if not ctx.fleet.sparse:
        return Step()
    dl = ctx.fleet.delay
    open_ = ctx.memo.get("large.open", [])
    many = len(ctx.fleet.sparse) > 1
    if not delay_free(ctx) and open_:
        assert dl is not None
        why = next((r for r in open_ if r.startswith("delay: ")), "delay: undecided")[7:]
        text = (
            "delay on a large fleet is decided one strongly connected component at a time, and "
            f"here {why}: the sparse path has no certificate for controller (17) with delay "
            f"{dl.min}..{dl.max}" + (" (time-varying)" if ctx.varying_delay else "")
        )
    elif many:
        text = (
            "switching among the topologies of a large fleet is not supported: each topology "
            "is decided on its own (the checks), not the switched system"
        )
    else:
        text = (
            "no sparse enclosure of the spectrum of B + L proves stability, and none proves "
            "instability (see the checks)"
        )
    return Step(decision=Decision("inconclusive", text, "undecided"))
