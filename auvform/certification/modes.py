"""The modes of a fleet's closed loop, built lazily and only within the memory bound.

A mode is one topology with no delay (P of (10), dimension 2n) or one (topology, delay d) pair
(the reduced lift R_d of controller (17), dimension n(d_max + 2); docs/theory.md §2). The full
lift Φ_d (dimension 2n(d_max + 1)) is built only when a witness is replayed on it.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from auvform.certification.evidence import ModeRef
from auvform.config import FleetConfig
from auvform.spectra import closed_loop_matrix, lifted_delay_matrix, reduced_delay_matrix
from auvform.topology import Topology

__all__ = [
    "MAX_EIG_WORK",
    "MODE_MEMORY",
    "Gains3",
    "Mode",
    "build_modes",
    "eig_work",
    "mode_memory",
    "respects_dwell",
]

MODE_MEMORY = 1 << 30
"""Largest memory the analysis matrices of all modes may take together (1 GiB)."""

MAX_EIG_WORK = 2e10
"""Largest `eig_work` of one certification: about 20–60 s of dense eigenvalues on this 2-core
machine (64 followers with delay 0..10 cost 1.6e9). A count, never a clock."""


@dataclass(frozen=True)
class Gains3:
    """Complete gains α, β of (9)/(17) and the sampling period T of (7)."""

    alpha: float
    beta: float
    T: float


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode: its topology, delay, and analysis matrix (P, or the reduced lift)."""

    topology: Topology
    delay: int | None
    d_max: int | None
    matrix: np.ndarray
    gains: Gains3

    @property
    def ref(self) -> ModeRef:
        return ModeRef(self.topology.name, self.delay)

    def full(self) -> np.ndarray:
        """P, or the full lift Φ_d of (17), on which witnesses are replayed."""
        if self.delay is None:
            return self.matrix
        g = self.gains
        return lifted_delay_matrix(self.topology, g.alpha, g.beta, g.T, self.delay, self.d_max)


def mode_memory(fleet: FleetConfig) -> int:
    """Bytes the analysis matrices of every mode need (8 bytes a number)."""
    n = fleet.followers
    if fleet.delay is None:
        return len(fleet.topologies) * (2 * n) ** 2 * 8
    N = n * (fleet.delay.max + 2)
    return len(fleet.topologies) * len(fleet.delay.values) * N * N * 8


def eig_work(fleet: FleetConfig) -> float:
    """Work of the dense eigenvalues every mode needs, Σ size³ over the strongly connected
    blocks (docs/theory.md §4) of every mode, the smallest lift of each delay d being
    n_c (d + 2) (a block of n_c followers without delay: 2 n_c).

    >>> from auvform.config import loads
    >>> top = "topologies: [{leader: [1], edges: [[2, 1], [3, 2]]}]"
    >>> chain = "\\n".join(["version: 1", "followers: 3", top, ""])
    >>> eig_work(loads(chain + "delay: {min: 0, max: 1}"))  # 3 singletons: 3·2³ + 3·3³
    105.0
    >>> eig_work(loads(chain))
    24.0
    """
    from auvform.structure import components

    total = 0.0
    values = fleet.delay.values if fleet.delay is not None else (None,)
    for top in fleet.topologies:
        sizes = [c.size for c in components(top)]
        for d in values:
            per = 2 if d is None else d + 2
            total += sum(float(k * per) ** 3 for k in sizes)
    return total


def build_modes(fleet: FleetConfig, g: Gains3) -> list[Mode]:
    """Every mode, topology-major then by delay."""
    out = []
    for top in fleet.topologies:
        if fleet.delay is None:
            P = closed_loop_matrix(top.M, g.alpha, g.beta, g.T)
            out.append(Mode(top, None, None, P, g))
        else:
            dm = fleet.delay.max
            for d in fleet.delay.values:
                R = reduced_delay_matrix(top, g.alpha, g.beta, g.T, d, dm)
                out.append(Mode(top, d, dm, R, g))
    return out


def respects_dwell(seq: Sequence[ModeRef], dwell: int) -> bool:
    """Every run of one topology, counted cyclically, lasts at least ``dwell`` samples."""
    tops = [s.topology for s in seq]
    if len(set(tops)) <= 1:
        return True
    k = next(i for i in range(len(tops)) if tops[i] != tops[i - 1])
    rot = tops[k:] + tops[:k]  # starts at a switch
    run = 1
    for a, b in itertools.pairwise(rot):
        if a == b:
            run += 1
        else:
            if run < dwell:
                return False
            run = 1
    return run >= dwell
