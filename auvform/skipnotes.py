"""What a skipped or stopped step says: the knob that would run it and its cost.

`auvform.switching` and `auvform.agemodel` stop steps on work budgets (`auvform.effort`); the
notes here name, for each, the option that goes on (``--effort N`` with the work it would
cost, or ``--search-depth K``), and say so when the bound is one of memory that no option
raises (the structured solver's Newton matrix, `LMI_MEMORY`; a product search's width). A note
never advises an option that would not run the step.
"""

from __future__ import annotations

from typing import Any

from auvform.effort import advice, scaled

__all__ = ["LMI_MEMORY", "lmi_memory", "lmi_skip_note", "search_note"]

LMI_MEMORY = 1 << 30
"""Largest Newton matrix of the structured solver on a common function, in bytes (its K·m
unknowns squared, m = N(N + 1)/2: about 150 dimensions). A memory bound, not a work budget:
``--effort`` does not raise it (`auvform.effort`)."""


def lmi_memory(N: int) -> float:
    """Bytes of the Newton matrix of one round of `auvform.lmi.solve.solve_graph` on a common
    function of an N-dimensional state (one node: m = N(N + 1)/2 unknowns and the margin)."""
    m = N * (N + 1) // 2 + 1
    return 8.0 * float(m) ** 2


def lmi_skip_note(N: int, modes: int, cost: float, limit: float) -> str:
    """The note of a common quadratic function skipped by the structured solver: its memory
    (whatever the effort) or its work per round ``cost`` against ``limit`` (at effort 1)."""
    what = f"a common quadratic Lyapunov function on the {N}-dimensional state with {modes} modes"
    mem = lmi_memory(N)
    if mem > LMI_MEMORY:  # memory: no effort reaches it
        return (
            f"{what} would need {mem / 2**30:.1f} GiB for the structured solver's Newton matrix "
            f"(at most {LMI_MEMORY / 2**30:.0f} GiB, whatever the effort), so it was skipped; "
            "only product bounds were used"
        )
    return (
        f"{what} would cost {cost:.1e} work units per round of the structured solver (at most "
        f"{scaled(limit):.1e}), so it was skipped; only product bounds were used; it "
        + advice(cost, limit)
    )


def search_note(deep: Any, base_work: float, what: str = "the product search") -> str | None:
    """The note of a product search (`auvform.switching.ProductSearch`) that did not settle
    the bound: stopped by its work budget (``base_work`` at effort 1: the effort of the next
    depth), by its width (memory: no option), or at its depth limit (``--search-depth``, and
    the effort if the next depth would not fit either); None otherwise."""
    cost = deep.work + deep.next_work
    if deep.stopped_by == "work":
        return (
            f"{what} stopped at depth {deep.depth} because of its work budget, not because the "
            f"mathematics settled it; depth {deep.depth + 1} " + advice(cost, base_work)
        )
    if deep.stopped_by == "width":
        return (
            f"{what} stopped at depth {deep.depth} because of its width limit (a memory bound: "
            "no option raises it), not because the mathematics settled it"
        )
    if deep.stopped_by == "depth" and deep.complete and deep.depth < 40:
        more = "" if cost <= scaled(base_work) else " " + advice(cost, base_work)
        return (
            f"{what} reached its depth limit {deep.depth}; depth {deep.depth + 1} needs "
            f"--search-depth {deep.depth + 1}" + more.replace(" needs ", " and ", 1)
        )
    return None
