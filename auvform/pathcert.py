"""The ``path-dependent`` certificate record: one quadratic function per delay node of the age
model, re-checked without the solver (`auvform.verify` supplies the exact modes and the exact
positive-definiteness test; this module derives, from the fleet's own data, which inequalities
must hold). Pure Python: no numpy, no solver, nothing of `auvform.agemodel`.

The record (docs/certificates.md) holds the modes (topology, delay), the lift d_max, one rate γ,
``max_increase`` m and one matrix P_d per delay d of the modes, in increasing order of d. It
proves, for every topology switching and every delay sequence with d(k+1) ≤ d(k) + m:

* P_d ≻ 0 for every node d;
* γ² P_d − Aᵀ P_{d'} A ≻ 0 for every node d and every mode A = (σ, d') with d' ≤ d + m.

Then V(k) = z(k)ᵀ P_{d(k−1)} z(k) falls by γ² at every step (docs/theory.md §10), so ‖z(k)‖ ≤ κ
γ^k ‖z(0)‖: the record proves the claim "time-varying delay under the age model with max
increase m_f" for every m_f ≤ m (fewer sequences), and the arbitrary model's claim only when
m ≥ d_max − d_min (then every transition is an edge).

Example
-------
>>> node_constraints([1, 2, 3], [("t", 1), ("t", 2), ("t", 3)], 1)[:3]
[(1, 1, 0), (1, 2, 1), (2, 1, 0)]
>>> signal_allowed([1, 2, 3, 1], 1), signal_allowed([1, 3], 1)
(True, False)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

__all__ = [
    "KIND",
    "PathCheck",
    "check_path_dependent",
    "covers_age",
    "node_constraints",
    "signal_allowed",
]

KIND = "path-dependent"


def node_constraints(
    nodes: Sequence[int], modes: Sequence[tuple[str, int]], max_increase: int
) -> list[tuple[int, int, int]]:
    """(d, d', a) for every node d and every mode a = (σ, d') with d' ≤ d + max_increase: the
    inequality γ² P_d − A_aᵀ P_{d'} A_a ≻ 0. Every node d' must be a delay of ``nodes``."""
    return [
        (d, d2, a) for d in nodes for a, (_top, d2) in enumerate(modes) if d2 <= d + max_increase
    ]


def signal_allowed(delays: Sequence[int], max_increase: int | None) -> bool:
    """A periodic delay sequence (repeated, so the wrap counts) that never rises by more than
    ``max_increase`` per step; None allows every sequence."""
    if max_increase is None or len(delays) < 2:
        return True
    return all(delays[i] <= delays[i - 1] + max_increase for i in range(len(delays)))


def covers_age(
    record_increase: int | None, claim_increase: int | None, d_min: int, d_max: int
) -> bool:
    """Does a record proven for transitions with max increase ``record_increase`` cover a claim
    about sequences with ``claim_increase`` (None: arbitrary)? Yes when the record's graph holds
    every transition the claim allows."""
    if record_increase is None:
        return True  # not a path-dependent record: the caller decides
    if record_increase >= d_max - d_min:
        return True  # every transition is an edge
    return claim_increase is not None and claim_increase <= record_increase


@dataclass(frozen=True)
class PathCheck:
    """One inequality of a path-dependent record."""

    label: str
    condition: str
    holds: bool
    method: str
    detail: str
    A: Any = None  # the mode, for an estimate beside a failure
    P: Any = None
    Q: Any = None


def check_path_dependent(
    nodes: Sequence[int],
    matrices: Sequence[Any],
    gamma: Fraction,
    modes: Sequence[tuple[str, int]],
    max_increase: int,
    mode: Callable[[int], Any],
    pd: Callable[..., tuple[bool, str, str]],
) -> tuple[list[PathCheck], str | None]:
    """Every inequality of the record, checked with ``pd(c, P, Q, A)`` (c·P − AᵀQA ≻ 0, or P ≻ 0
    with Q = A = None) on ``mode(a)``, the exact matrix of mode a. ``nodes`` are the record's
    delays (increasing, one per matrix); returns the checks and why the record cannot be checked
    at all (None when it was)."""
    delays = sorted({d for _t, d in modes})
    if list(nodes) != delays:
        return [], f"its nodes {list(nodes)} are not the delays {delays} of its modes"
    if len(matrices) != len(nodes):
        return [], f"{len(matrices)} matrices for {len(nodes)} delay nodes"
    if max_increase < 1:
        return [], "max_increase must be at least 1"
    P = dict(zip(nodes, matrices))
    out: list[PathCheck] = []
    for d in nodes:
        ok, method, detail = pd(Fraction(1), P[d])
        out.append(PathCheck(f"P of delay node {d}", "P ≻ 0", ok, method, detail))
    cache: dict[int, Any] = {}
    c = gamma * gamma
    for d, d2, a in node_constraints(nodes, modes, max_increase):
        A = cache.get(a)
        if A is None:
            A = cache[a] = mode(a)
        ok, method, detail = pd(c, P[d], P[d2], A)
        top, _ = modes[a]
        out.append(
            PathCheck(
                f"{d}→{top}@d={d2}",
                "γ²P_d − AᵀP_d′A ≻ 0",
                ok,
                method,
                detail,
                A,
                P[d],
                P[d2],
            )
        )
    return out, None
