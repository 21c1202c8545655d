"""Lyapunov functions on a graph for the age model: the problem, its solve and its verification.

A *graph problem* has nodes k with unknown P_k ≻ 0 and constraints (i, j, a) meaning

    Aₐᵀ P_j Aₐ ⪯ γ² P_i,        i.e. ‖L_jᵀ Aₐ L_i⁻ᵀ‖₂ ≤ γ  for P_k = L_k L_kᵀ,

one per edge i → j of a labelled graph whose label a is the mode applied along it. When every
signal a system allows is the label sequence of a walk in the graph (the graph is
*path-complete* for the signals, Ahmadi, Jungers, Parrilo and Roozbehani 2014), V = xᵀP_v x along
the walk shrinks by γ² at every step, so every allowed product of t modes has ‖Π‖ ≤ κ γ^t with
κ² = max_k λ_max(P_k) / min_k λ_min(P_k) (docs/theory.md §3 "Quadratic functions on a graph",
§10). `auvform.agemodel.age_problem` builds the graph of the age model of a delay.

The solver is never evidence. `graph_certificate` asks the structured interior point of
`auvform.lmi.solve` (`solve_graph`: the one place a solver is called), and every candidate is
checked by `verify_graph_certificate` (`auvform.lmi.graphcert`): Cholesky of every P_k, the norm
of every constraint with a first-order rounding margin, and a rigorous floating-point proof of
γ²P_i − AᵀP_jA ≻ 0 for every constraint, covering every matrix within
`auvform.lmi.graphcert.MODE_REL_ERROR` of A entrywise (so the exact rational modes too).

Example
-------
>>> import numpy as np
>>> A = np.array([[0.5, 1.0], [0.0, 0.5]])
>>> problem = GraphProblem(nodes=("only",), constraints=((0, 0, 0),), matrices=(A,))
>>> cert = verify_graph_certificate([np.array([[1.0, 0.0], [0.0, 16.0]])], problem)
>>> cert is not None and cert.proven and 0.5 < cert.gamma < 1
True
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from auvform import progress
from auvform.effort import scaled
from auvform.lmi import GraphCertificate, LyapunovGraph
from auvform.switching import MAX_LMI_WORK

__all__ = [
    "MAX_GRAPH_WORK",
    "GraphCertificate",
    "GraphProblem",
    "GraphWork",
    "graph_certificate",
    "graph_round_work",
    "verify_graph_certificate",
]

MAX_GRAPH_WORK = MAX_LMI_WORK
"""Largest work of one `graph_certificate` (the structured solver's rounds, in
`auvform.lmi.ipm.iteration_work` units, as for a common function in `auvform.switching`): no
round is started whose worst case would not fit. A count, never a clock."""


@dataclass(frozen=True, eq=False)
class GraphProblem:
    """Nodes with unknown P_k and constraints (i, j, a): ``matrices[a]``ᵀ P_j ``matrices[a]``
    ⪯ γ² P_i. ``nodes`` are labels (e.g. the delay a node remembers)."""

    nodes: tuple[Hashable, ...]
    constraints: tuple[tuple[int, int, int], ...]
    matrices: tuple[np.ndarray, ...]

    @property
    def dimension(self) -> int:
        return int(self.matrices[0].shape[0])

    def graph(self) -> LyapunovGraph:
        """The same problem as a `auvform.lmi.LyapunovGraph` (the edges carry the matrices)."""
        return LyapunovGraph(
            len(self.nodes),
            tuple((i, j, np.asarray(self.matrices[a], float)) for i, j, a in self.constraints),
        )


def graph_round_work(problem: GraphProblem) -> float:
    """Worst-case work of one whole round of the structured solver on ``problem``."""
    from auvform.lmi.ipm import iteration_work
    from auvform.lmi.solve import MAX_ITERATIONS

    K, N, E = len(problem.nodes), problem.dimension, len(problem.constraints)
    return float(iteration_work(K, N, E)) * MAX_ITERATIONS


def verify_graph_certificate(
    P: Sequence[np.ndarray], problem: GraphProblem, method: str = "given"
) -> GraphCertificate | None:
    """Check candidate node functions independently of how they were found
    (`auvform.lmi.graphcert.verify_graph_certificate` on the problem's edges).

    Returns None unless every P_k is finite, of the problem's size and positive definite, and
    there is one per node. ``gamma`` is proven (``proven``) or the floating-point estimate
    plus its first-order margin, never below one unproven (inf instead)."""
    from auvform.lmi import verify_graph_certificate as verify

    N = problem.dimension
    if len(P) != len(problem.nodes):
        return None
    mats = [np.asarray(X, dtype=float) for X in P]
    if any(X.shape != (N, N) or not np.all(np.isfinite(X)) for X in mats):
        return None
    return verify(mats, problem.graph().edges, method)


@dataclass
class GraphWork:
    """Counts the solver rounds spent (work units, not seconds)."""

    solves: int = 0


METHOD = "path-dependent lmi (structured interior point)"


def graph_certificate(
    problem: GraphProblem,
    work: GraphWork | None = None,
    start: Sequence[np.ndarray] | None = None,
    target: float | None = None,
) -> GraphCertificate | None:
    """The best node functions found and verified: the structured solver's re-centred margin
    rounds (`auvform.lmi.solve.solve_graph`, from ``start`` when given), each round's functions
    verified on the problem itself, stopping once one is proven below ``target`` (default:
    below one). None when no round fits in `MAX_GRAPH_WORK` or none came back positive
    definite; otherwise the best proven candidate (below one: a certificate), else the best
    estimate (at least one: only a bound)."""
    from auvform.lmi import solve_graph

    if graph_round_work(problem) > scaled(MAX_GRAPH_WORK):  # --effort (`auvform.effort`)
        return None
    graph = problem.graph()
    best: list[GraphCertificate] = []

    def check(Ps: tuple[np.ndarray, ...]) -> float:
        c = verify_graph_certificate(Ps, problem, METHOD)
        if c is None:
            return math.inf
        if not best or (c.proven, -c.gamma) > (best[0].proven, -best[0].gamma):
            best[:] = [c]
        return c.gamma if c.proven else math.inf

    progress.tick_item("structured LMI solves (graph)", 1.0, [1.0])
    stop = 1.0 if target is None else min(1.0, target)
    run = solve_graph(
        graph, start=start, check=check, stop_below=stop, max_work=scaled(MAX_GRAPH_WORK)
    )
    if work is not None:
        work.solves += len(run.rounds)
    return best[0] if best else None
