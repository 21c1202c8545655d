"""Delay decided one strongly connected component at a time, for dense and large fleets alike.

Every mode R_d of one topology is block triangular over the strongly connected components
(SCCs) of its receive graph, with the reduced lift of the component's own block (K_c kept
whole, A_cc) on the diagonal (docs/theory.md §4). Hence:

* a constant delay d is stable iff every component's R_d is (the spectrum of R_d is the union
  of the blocks'), and a component's unstable R_d is one of the fleet's;
* a time-varying delay is stable iff every component's family {R_d} is (the joint spectral
  radius of a block-triangular family is the largest of its diagonal-block families', Jungers
  2009, Prop. 1.5), and a product growing on one block grows on the fleet.

Identical components (the same K_c and A_cc in follower order) are decided once. A verdict
carries its certificate record (`auvform.sparserecords`): ``components`` (one sub-record per
distinct component, proven on the component's own modes) or ``block-witness`` (the sequence,
on the block of one component), which `auvform verify` re-checks from the fleet data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

import auvform.certification.messages as msg
from auvform.agemodel import respects_age
from auvform.certification.evidence import (
    CertificateEvidence,
    Check,
    DelayWitness,
    ModeRef,
)
from auvform.certification.steps import Decision, Step
from auvform.sparserecords import block_witness_record, components_record
from auvform.spectra import lifted_delay_matrix, reduced_delay_matrix, spectral_radius
from auvform.structure import certified_block_rho, component_topology, exact_constant_delay
from auvform.switching import analyze_switching
from auvform.topology import Topology, components

if TYPE_CHECKING:
    from auvform.large import Structure

Context = Any
"""`auvform.certification.deciders.Context` (not imported: the chain imports this module)."""

__all__ = ["Part", "constant_components", "dense_parts", "sparse_parts", "varying_components"]

SPARSE_PART_SIZE = 24
"""Largest strongly connected component of a large fleet decided on its own (followers)."""
SPARSE_PARTS = 64
"""Most distinct components of a large fleet's topology decided one by one."""
METHOD = "strongly connected components (block triangular family)"


@dataclass(frozen=True, eq=False)
class Part:
    """A distinct SCC: its followers (1-based, the first of its kind), its diagonal block as a
    topology (`auvform.structure.component_topology`), and how many SCCs share that block."""

    followers: tuple[int, ...]
    block: Topology
    count: int


def dense_parts(top: Topology) -> list[Part]:
    """The distinct SCC blocks of a dense topology, upstream first."""
    out: dict[tuple[bytes, bytes], Part] = {}
    for c in components(top):
        sub = component_topology(top, c)
        key = (sub.leader_links.tobytes(), sub.adjacency.tobytes())
        p = out.get(key)
        out[key] = (
            Part(c.followers, sub, 1) if p is None else Part(p.followers, p.block, p.count + 1)
        )
    return list(out.values())


def sparse_parts(st: Structure) -> list[Part] | str:
    """The distinct SCC blocks of a large topology (`auvform.large.Structure`), or why they are
    not decided one by one (a component above `SPARSE_PART_SIZE` followers, or more than
    `SPARSE_PARTS` distinct ones). Work: one pass over the followers and in-block edges."""
    label, Kd, ain = st.label, st.Kd, st.ain
    sizes = np.bincount(label)
    if sizes.max() > SPARSE_PART_SIZE:
        return (
            f"a strongly connected component of {int(sizes.max())} followers (at most "
            f"{SPARSE_PART_SIZE} are decided one by one on a large fleet)"
        )
    order = np.argsort(label, kind="stable")
    starts = np.concatenate([[0], np.cumsum(sizes)])
    out: dict[bytes, Part] = {}
    for c in np.unique(label[order]):
        members = order[starts[c] : starts[c + 1]]
        A = ain[members][:, members].toarray() if members.size > 1 else np.zeros((1, 1))
        K = Kd[members]
        key = np.concatenate([K, A.ravel()]).tobytes() + bytes(str(members.size), "ascii")
        p = out.get(key)
        if p is not None:
            out[key] = Part(p.followers, p.block, p.count + 1)
            continue
        if len(out) >= SPARSE_PARTS:
            return f"more than {SPARSE_PARTS} distinct strongly connected components"
        name = f"{st.top.name}[{','.join(str(int(i) + 1) for i in members)}]"
        block = Topology(name, K - A.sum(axis=1), A)
        out[key] = Part(tuple(int(i) + 1 for i in members), block, 1)
    return list(out.values())


def _label(p: Part) -> str:
    f = p.followers
    return "followers " + ",".join(map(str, f[:6])) + ("…" if len(f) > 6 else "")


def _evidence(name: str, record: Any, modes: Sequence[ModeRef]) -> tuple[CertificateEvidence, ...]:
    if record is None:
        return ()
    return (CertificateEvidence(name, record.kind, tuple(modes), (), record=record),)


def varying_components(
    ctx: Context, topology: str, parts: Sequence[Part], ok: str, several: bool
) -> Step:
    """Time-varying delay on one topology, decided per distinct component: certified (every
    family stable) or rejected (one grows); undecided leaves a note and no decision."""
    delay = ctx.fleet.delay
    assert delay is not None
    g = ctx.g
    worst: tuple[float, Part, Any] | None = None
    found: list[tuple[tuple[int, ...], Any]] = []
    for p in parts:
        sub = p.block
        mats = [reduced_delay_matrix(sub, g.alpha, g.beta, g.T, d, delay.max) for d in delay.values]
        sa = analyze_switching(
            mats,
            [ModeRef(topology, d) for d in delay.values],
            tol=ctx.opt.tol,
            max_depth=ctx.opt.search_depth,
            max_work=ctx.opt.product_work,
            replay_matrices=[
                lifted_delay_matrix(sub, g.alpha, g.beta, g.T, d, delay.max) for d in delay.values
            ],
            quick=ctx.opt.quick,
        )
        if sa.verdict == "unstable" and sa.witness is not None:
            w = sa.witness
            seq = tuple(s for s in w.sequence if isinstance(s, ModeRef))
            dw = DelayWitness(
                tuple(int(s.delay or 0) for s in seq),
                w.growth,
                "lyapunov",
                topology if several else None,
                w.proven_growth,
                w.replayed_growth,
            )
            if not respects_age(dw.sequence, ctx.age):
                # a witness of the arbitrary model that the file's age model does not allow
                return Step(
                    notes=(
                        f"component {_label(p)}: the delays {msg.fmt_modes(dw.sequence)} grow, "
                        f"but they rise by more than {ctx.age} per step, which the age model "
                        "does not allow",
                    )
                )
            text = msg.delay_rejection(dw, ctx.theorem_holds is True, several, ok)
            check = Check(
                "components",
                False,
                f"time-varying delay, component {_label(p)}: unstable, the delays "
                f"{msg.fmt_modes(dw.sequence)} grow ×{w.growth:.6f} per step",
                {"components": sum(q.count for q in parts), "distinct": len(parts)},
                method=METHOD,
            )
            rec = block_witness_record(
                [(s.topology, s.delay) for s in seq], delay.max, p.followers, (), w.proven_growth
            )
            return Step(
                (check,),
                Decision(
                    "rejected",
                    text,
                    "components",
                    witness=dw,
                    key="delay",
                    certificates=_evidence("witness", rec, seq),
                ),
            )
        if sa.verdict != "stable":
            return Step(
                notes=(f"component {_label(p)} undecided ({sa.lower:.6f} ≤ JSR ≤ {sa.upper:.6f})",)
            )
        c = sa.certificate
        found.append((p.followers, c if c is not None and c.gamma < 1 - ctx.opt.tol else None))
        if worst is None or sa.upper > worst[0]:
            worst = (sa.upper, p, sa)
    assert worst is not None
    modes = [ModeRef(topology, d) for d in delay.values]
    rec = components_record([(m.topology, m.delay) for m in modes], delay.max, found)
    count = sum(q.count for q in parts)
    check = Check(
        "components",
        True,
        f"time-varying delay: {count} strongly connected components ({len(parts)} distinct), "
        f"each stable; JSR ≤ {worst[0]:.6f} (component {_label(worst[1])}, "
        f"{worst[2].upper_method})",
        {"components": count, "distinct": len(parts), "upper": worst[0]},
        method=METHOD,
    )
    return Step(
        (check,),
        Decision(
            "certified",
            f"time-varying delay: stable under every delay sequence, JSR ≤ {worst[0]:.6f} "
            f"(block-triangular over {count} components, each with a verified certificate); "
            f"{ctx.paper} (not evidence for controller (17))",
            "components",
            rate=worst[0],
            certificates=_evidence("components", rec, modes),
        ),
    )


def constant_components(ctx: Context, topology: str, parts: Sequence[Part], several: bool) -> Step:
    """A constant unknown delay on one topology, every distinct component's R_d decided
    exactly for every d: certified, rejected (a component's R_d is unstable), or a note when a
    block is too large for exact arithmetic."""
    delay = ctx.fleet.delay
    assert delay is not None
    g = ctx.g
    count = sum(q.count for q in parts)
    for d in delay.values:
        for p in parts:
            dec = exact_constant_delay(p.block, g.alpha, g.beta, g.T, d)
            if dec is None:
                return Step(notes=(f"component {_label(p)} is too large for exact arithmetic",))
            if dec.stable:
                continue
            R = reduced_delay_matrix(p.block, g.alpha, g.beta, g.T, d, d)
            rho = spectral_radius(R)
            enc = certified_block_rho(
                p.block, g.alpha, g.beta, g.T, d, tuple(range(1, p.block.n + 1))
            )
            proven = enc[0] if enc is not None and enc[0] > 1 else None
            w = DelayWitness((d,), rho, "exact", topology if several else None, proven)
            check = Check(
                "components",
                False,
                f"constant delay {d}, component {_label(p)}: not Schur stable in exact "
                "rational arithmetic" + (msg.root_enclosure(enc) if enc is not None else ""),
                {"components": count, "distinct": len(parts), "delay": d},
                method="exact",
            )
            rec = block_witness_record(
                [(topology, d)], delay.max, p.followers, (), proven if proven else rho
            )
            return Step(
                (check,),
                Decision(
                    "rejected",
                    msg.delay_rejection(w, ctx.theorem_holds is True, several, "")
                    + f" (component {_label(p)} on its own, exact)",
                    "components",
                    witness=w,
                    key="delay",
                    certificates=_evidence("witness", rec, [ModeRef(topology, d)]),
                ),
            )
    modes = [ModeRef(topology, d) for d in delay.values]
    rec = components_record(
        [(m.topology, m.delay) for m in modes],
        delay.max,
        [(p.followers, "exact-schur") for p in parts],
    )
    rho = max(
        spectral_radius(reduced_delay_matrix(p.block, g.alpha, g.beta, g.T, d, d))
        for p in parts
        for d in delay.values
    )
    if not rho < 1 - ctx.opt.tol:  # never certified within tol of 1 (README)
        return Step(notes=(f"exactly stable, but ρ = {rho:.10f} is within {ctx.opt.tol:g} of 1",))
    check = Check(
        "components",
        True,
        f"constant delay {delay.min}..{delay.max}: {count} strongly connected components "
        f"({len(parts)} distinct), each Schur stable in exact rational arithmetic",
        {"components": count, "distinct": len(parts)},
        method="exact",
    )
    return Step(
        (check,),
        Decision(
            "certified",
            f"constant delay in [{delay.min}, {delay.max}]: every strongly connected component "
            f"({len(parts)} distinct of {count}) is Schur stable in exact arithmetic, "
            f"max ρ(Φ_d) = {msg.rho_text(rho)}; {ctx.paper} (not evidence for controller (17))",
            "components",
            rate=rho,
            certificates=_evidence("components", rec, modes),
        ),
    )
