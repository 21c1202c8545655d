"""The chain's shared, lazily computed state: `Context` (and the ρ of a mode it reads).

`auvform.certification.deciders` runs its deciders on one `Context`: the fleet, the complete
gains, the options, and what several deciders read (the modes, their ρ from the strongly
connected blocks, the exact Schur decisions, the switched systems), each computed once on
first use. Kept apart from the deciders so that deciders in their own modules
(`auvform.certification.switched`) import it without importing the chain; the chain re-exports
`Context`, `mode_rho` and `accurate_rho`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

import auvform.certification.messages as msg
from auvform.agemodel import AgeAnalysis, analyze_age
from auvform.certification.evidence import CertifyOptions, ModeRef
from auvform.certification.modes import Gains3, Mode, build_modes
from auvform.config import FleetConfig
from auvform.effort import scaled
from auvform.spectra import quadratic_root_moduli, reduced_delay_matrix, spectral_radius
from auvform.structure import (
    ExactDecision,
    component_topology,
    components,
    exact_constant_delay,
    exact_no_delay,
    flint_work,
)
from auvform.switching import SwitchingAnalysis, analyze_switching
from auvform.symmetry import fleet_symmetries
from auvform.theorems import theorem1, theorem2
from auvform.topology import Topology, eigenvalues

__all__ = ["FLINT_NEAR", "FLINT_WORK", "Context", "accurate_rho", "mode_rho"]

FLINT_NEAR = 1e-3
"""Modes with |ρ − 1| at most this get exact flint decisions of their large blocks."""
FLINT_WORK = 4 * 160.0**4
"""Most Σ N⁴ of flint blocks per fleet (about four 160-dimensional blocks, a few seconds)."""


@dataclass(frozen=True)
class _Group:
    """A set of modes analysed as one switched system (per constant delay, or all)."""

    name: str
    modes: tuple[Mode, ...]
    analysis: SwitchingAnalysis


class Context:
    """The fleet, complete gains, options, and everything deciders share (computed once)."""

    def __init__(self, fleet: FleetConfig, gains: Gains3, options: CertifyOptions) -> None:
        self.fleet = fleet
        self.g = gains
        self.opt = options
        self.memo: dict[str, Any] = {}  # what the deciders of large fleets share (sparse.py)

    @property
    def delay_values(self) -> tuple[int | None, ...]:
        return self.fleet.delay.values if self.fleet.delay else (None,)

    @property
    def switches_topology(self) -> bool:
        return len(self.fleet.topologies) > 1

    @property
    def varying_delay(self) -> bool:
        d = self.fleet.delay
        return d is not None and d.varying and d.max > d.min

    @property
    def dwell(self) -> int | None:
        s = self.fleet.switching
        return s.dwell if s is not None and self.switches_topology else None

    @cached_property
    def theorem_holds(self) -> bool:
        """The paper's Theorem 1 or 2 holds for every mode (False for a large fleet, where it
        is not evaluated: it needs every eigenvalue of B + L)."""
        g = self.g
        ok = not self.fleet.sparse
        for top in self.fleet.topologies:
            lam = eigenvalues(top)
            for d in self.delay_values:
                th = (
                    theorem1(lam, g.alpha, g.beta, g.T)
                    if d is None
                    else theorem2(lam, g.alpha, g.beta, g.T, d)
                )
                ok &= bool(th.holds)
        return ok

    @property
    def paper(self) -> str:
        which = 1 if self.fleet.delay is None else 2
        if self.fleet.sparse:
            return f"the paper's Theorem {which} is not evaluated on a large fleet"
        return msg.paper_clause(which, self.theorem_holds)

    @cached_property
    def exact_decisions(self) -> dict[ModeRef, ExactDecision | None]:
        """Exact Schur decision per mode from the component structure (None: too large).

        Blocks up to 24 dimensions always; flint's larger blocks (up to `FLINT_MAX_DIMENSION`)
        for the modes whose floating-point ρ is within `FLINT_NEAR` of 1, where floating point
        is least reliable, nearest first, while their Σ N⁴ fits `FLINT_WORK` (sizes only: the
        same answer on any machine)."""
        g = self.g
        refs = [(top, d) for top in self.fleet.topologies for d in self.delay_values]
        rho = self.rho
        budget = scaled(FLINT_WORK)
        use: set[int] = set()
        for k in sorted(range(len(refs)), key=lambda k: abs(rho[k] - 1)):
            w = flint_work(*refs[k])
            if abs(rho[k] - 1) <= FLINT_NEAR and w <= budget:
                use.add(k)
                budget -= w
        out: dict[ModeRef, ExactDecision | None] = {}
        for k, (top, d) in enumerate(refs):
            out[ModeRef(top.name, d)] = (
                exact_no_delay(top, g.alpha, g.beta, g.T, flint=k in use)
                if d is None
                else exact_constant_delay(top, g.alpha, g.beta, g.T, d, flint=k in use)
            )
        return out

    @property
    def exact(self) -> dict[ModeRef, bool | None]:
        """Exact Schur verdict per mode (None: too large)."""
        return {k: None if v is None else v.stable for k, v in self.exact_decisions.items()}

    @cached_property
    def modes(self) -> list[Mode]:
        return build_modes(self.fleet, self.g)

    @cached_property
    def rho(self) -> list[float]:
        """ρ of each mode (in `build_modes` order), from its strongly connected blocks; needs no
        dense lifted matrix."""
        return [mode_rho(t, self.g, d) for t in self.fleet.topologies for d in self.delay_values]

    @cached_property
    def groups(self) -> list[_Group]:
        """Switched systems: one over every mode, or one per delay when the delay is constant."""
        delay = self.fleet.delay
        if delay is not None and not self.varying_delay:
            parts = [(f"delay {d}", [m for m in self.modes if m.delay == d]) for d in delay.values]
        else:
            parts = [("all", list(self.modes))]
        rho = dict(zip([m.ref for m in self.modes], self.rho))
        out = []
        sym = fleet_symmetries(self.fleet)
        for name, group in parts:
            sa = analyze_switching(
                [m.matrix for m in group],
                [m.ref for m in group],
                tol=self.opt.tol,
                max_depth=self.opt.search_depth,
                max_work=self.opt.product_work,
                replay_matrices=[m.full() for m in group],
                quick=self.opt.quick,
                rhos=[rho[m.ref] for m in group],
                hints=self.opt.hints,
                symmetries=sym,
            )
            out.append(_Group(name, tuple(group), sa))
        return out

    @property
    def age(self) -> int | None:
        """The age model's max_increase when it constrains the delay sequences, else None."""
        d = self.fleet.delay
        return None if d is None else d.age

    @cached_property
    def age_analysis(self) -> AgeAnalysis | None:
        """The switched system on the walks of the age model's transition graph (topologies
        switching freely), or None under the arbitrary model (`auvform.agemodel`)."""
        if self.age is None:
            return None
        rho = dict(zip([m.ref for m in self.modes], self.rho))
        return analyze_age(
            [m.matrix for m in self.modes],
            [m.ref for m in self.modes],
            [int(m.delay or 0) for m in self.modes],
            self.age,
            tol=self.opt.tol,
            max_depth=self.opt.search_depth,
            max_work=self.opt.product_work,
            replay_matrices=[m.full() for m in self.modes],
            quick=self.opt.quick,
            rhos=[rho[m.ref] for m in self.modes],
            symmetries=fleet_symmetries(self.fleet),
        )


def mode_rho(top: Topology, g: Gains3, delay: int | None) -> float:
    """ρ of a mode from its strongly connected blocks (docs/theory.md §4): exact eigenvalues
    for singleton blocks, and the smallest lift (d_max = d) for a delay mode."""
    if delay is None:
        return accurate_rho(top, g)
    return max(
        spectral_radius(
            reduced_delay_matrix(component_topology(top, c), g.alpha, g.beta, g.T, delay, delay)
        )
        for c in components(top)
    )


def accurate_rho(top: Topology, g: Gains3) -> float:
    """ρ(P) of (10) from the eigenvalues of the strongly connected blocks of B + L.

    Singleton blocks give their eigenvalue K_ii exactly, so a defective M (a chain) does not
    smear it by ε^(1/n); ρ(P) = max over λ of the root moduli of Q_λ (docs/theory.md §4).
    """
    M = top.M
    lams: list[complex] = []
    for c in components(top):
        idx = np.array(c.followers) - 1
        block = M[np.ix_(idx, idx)]
        if c.size == 1:
            lams.append(complex(block[0, 0]))
        elif np.array_equal(block, block.T):
            lams.extend(complex(x) for x in np.linalg.eigvalsh(block))
        else:
            lams.extend(complex(x) for x in np.linalg.eigvals(block))
    return float(quadratic_root_moduli(np.array(lams), g.alpha, g.beta, g.T).max())


def _lam(z: complex) -> list[float]:
    return [round(float(z.real), 12), round(float(z.imag), 12)]
