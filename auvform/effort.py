"""One knob for every work budget: ``--effort N`` multiplies them all.

Every step auvform may skip is bounded by a work count estimated from sizes before the work
(never seconds, so a verdict is the same on any machine): the dense SDP (`auvform.switching`
``MAX_MARGIN_COST``, and ``MAX_SDP_COST`` where it bounds a solve), the structured solver
(``MAX_LMI_WORK``), the product search (``certify --product-work``) and the greedy and run
searches it paces, the rigorous growth proofs (``MAX_PROOF_WORK``), the mode eigenvalues
(``auvform.certification.modes.MAX_EIG_WORK``), the exact flint decisions (``FLINT_WORK``), the
Lyapunov–Krasovskii functional, the dwell-time SDPs and their solve count, the sparse
eigenvalue and exact-block budgets of large fleets (`auvform.sparseeig`, `auvform.largeblocks`),
the sweep's grid (``MAX_SWEEP_WORK``) and its certifying budget (``sweep --budget``). Each of
these is read through `scaled`, which multiplies it by the current factor: 1 unless a command
runs under ``--effort N`` (`effort`). Defaults are unchanged at effort 1.

Not scaled, because more work cannot buy them: memory bounds (the lifted modes' `MODE_MEMORY`,
the product search's width, the structured solver's Newton matrix, a sparse factorization's
entries), the search depth (a limit the user sets: ``--search-depth``), and the choice of
method by size (the dense SDP is asked only up to ``MAX_SDP_COST`` at effort 1 because above it
the structured solver is faster, not because of a budget).

A message that says a step was skipped names the factor that would run it, `needed`, and what
it would cost (`advice`: "needs --effort 4 (about 5.2e+09 work units)"); the tests follow that
advice and check that the step then runs.

The factor is a context variable, set from the options by `auvform.certification.certify`
(``CertifyOptions.effort``) and by the ``sweep`` and ``margins`` commands: deterministic (an
option, never a clock) and local to the thread and the call that set it.

Example
-------
>>> from auvform.effort import effort, needed, scaled
>>> scaled(1.5e9)
1500000000.0
>>> with effort(4):
...     scaled(1.5e9)
6000000000.0
>>> needed(5.2e9, 1.5e9)
4.0
"""

from __future__ import annotations

import contextvars
import math
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = [
    "MAX_EFFORT",
    "MIN_EFFORT",
    "advice",
    "count_advice",
    "effort",
    "factor",
    "needed",
    "scaled",
    "scaled_count",
]

MIN_EFFORT = 0.01
"""Smallest ``--effort``: a hundredth of every budget (a quick screen)."""
MAX_EFFORT = 1e6
"""Largest ``--effort``."""

_FACTOR: contextvars.ContextVar[float] = contextvars.ContextVar("auvform_effort", default=1.0)

_LADDER = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0)
"""The factors `needed` names, times powers of ten (round numbers a user types)."""


def factor() -> float:
    """The current effort factor (1 outside any `effort` block)."""
    return _FACTOR.get()


@contextmanager
def effort(value: float | None) -> Iterator[None]:
    """Run the block with every budget multiplied by ``value`` (None: leave the factor as it
    is, so a call inside a command's block inherits the command's ``--effort``)."""
    if value is None:
        yield
        return
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"an effort must be a positive number, got {value!r}")
    token = _FACTOR.set(float(value))
    try:
        yield
    finally:
        _FACTOR.reset(token)


def scaled(limit: float) -> float:
    """``limit`` (a budget at effort 1) times the current factor."""
    return float(limit) * _FACTOR.get()


def scaled_count(limit: int) -> int:
    """A budget counted in whole steps (solves, candidates) times the current factor, rounded
    up, at least 1."""
    return max(1, math.ceil(scaled(limit)))


def needed(cost: float, limit: float) -> float:
    """The smallest round factor (1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten) at which
    ``cost`` fits in ``limit`` (a budget at effort 1): ``limit × needed ≥ cost``; inf when no
    factor does (a budget of 0, or a cost beyond `MAX_EFFORT`)."""
    if not cost > 0:
        return 1.0
    if not (limit > 0 and math.isfinite(cost)) or cost > limit * MAX_EFFORT:
        return math.inf
    ratio = cost / limit
    if ratio <= 1.0:
        return 1.0
    p = math.floor(math.log10(ratio))
    for decade in (p - 1, p, p + 1):
        for step in _LADDER:
            f = float(f"{step * 10.0**decade:.6g}")
            if f * limit >= cost:
                return f
    return ratio  # pragma: no cover - the next decade always fits


def advice(cost: float, limit: float) -> str:
    """The phrase "needs --effort N (about C work units)": what runs a step of work ``cost``
    whose budget is ``limit`` at effort 1."""
    f = needed(cost, limit)
    if not math.isfinite(f):
        return f"cannot run at any --effort (about {cost:.1e} work units)"
    return f"needs --effort {f:g} (about {cost:.1e} work units)"


def count_advice(spent: int, what: str) -> str:
    """The note of a budget of whole steps (``what``: "SDP solves") used up after ``spent``
    (the scaled count, `scaled_count`): "work budget of 40 SDP solves used up; the next one
    needs --effort 1.5"."""
    f = needed(spent + 1, spent / factor())
    return f"work budget of {spent} {what} used up; the next one needs --effort {f:g}"
