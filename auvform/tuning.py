"""The answer of `auvform sweep`: the grid's counts, the best certified gains, the file's gains.

Ranks the exactly feasible points, runs the full `certify` on the best ones
(`auvform.sweep.certify_best`), places the file's own gains in the ranking, and warns when the
best point lies on the edge of the grid (a wider grid may hold better gains).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["edge_warnings", "sweep_document"]


def edge_warnings(grid: Any, best: dict[str, Any] | None) -> list[str]:
    """A warning per axis on whose first or last value the best point lies (axes of one value
    are fixed by the user and never warned about)."""
    if not best:
        return []
    out = []
    for key, flag, axis in (
        ("alpha", "--alpha", grid.alpha),
        ("beta", "--beta", grid.beta),
        ("T", "--T", grid.T),
    ):
        if axis.size < 2:
            continue
        v = float(best[key])
        for end, name in ((float(axis[0]), "smallest"), (float(axis[-1]), "largest")):
            if abs(v - end) <= 1e-12 * max(1.0, abs(end)):
                out.append(
                    f"the best point has the {name} {key} of the grid ({key} = {end:g}): "
                    f"better gains may lie outside it; widen {flag}"
                )
    return out


def sweep_document(
    fleet: Any, result: Any, top: int, certify_best: bool, budget: Any, scheduler: str | None = None
) -> dict[str, Any]:
    """The JSON document of `auvform sweep` (without timing), as plain values; ``scheduler``
    certifies candidates on a Dask cluster (`auvform.sweep.certify_best`), same document."""
    from auvform.sweep import Grid, rank_of, ranked_candidates
    from auvform.sweep import certify_best as certify_best_points
    from auvform.sweep import sweep as run_sweep

    delayed = result.delay is not None
    doc: dict[str, Any] = {
        "file": fleet.path,
        "points": result.points,
        "feasible": result.feasible,
        "theorem_feasible": result.theorem_feasible,
        "disagreements": None if delayed else result.disagreements,
        "theorem_accepts_unstable": result.theorem_accepts_unstable if delayed else None,
        "theorem_rejects_stable": result.theorem_rejects_stable if delayed else None,
        "grid": result.grid.describe(),
        "delay": None
        if not delayed
        else {"min": result.delay.min, "max": result.delay.max, "varying": result.delay.varying},
        "extreme_eigenvalues_only": result.extreme_eigenvalues_only,
        "certification": certify_best,
        "ranking": result.ranking,
        "notes": list(result.notes),
    }
    if certify_best:
        ranked, best, notes = certify_best_points(
            fleet, result, top=top, budget=budget, scheduler=scheduler
        )
        doc["notes"] += notes
        if best is None and ranked:
            best = dict(ranked[0])
    else:
        ranked = ranked_candidates(result)
        best = dict(ranked[0]) if ranked else None
    doc["best"] = best
    doc["top"] = ranked[:top] + [c for c in ranked[top:] if "verdict" in c]
    doc["warnings"] = edge_warnings(result.grid, best)
    g = fleet.gains
    if g.complete():
        one = run_sweep(
            fleet, Grid(np.array([g.alpha]), np.array([g.beta]), np.array([g.T])), top=1
        )
        assert one.rho is not None and one.theorem is not None  # a one-point grid is kept
        rho_file = float(one.rho.ravel()[0])
        info: dict[str, Any] = {
            "alpha": g.alpha,
            "beta": g.beta,
            "T": g.T,
            "rho": rho_file,
            **({"rho_per_second": rho_file ** (1.0 / g.T)} if result.per_second else {}),
            "theorem": bool(one.theorem.ravel()[0]),
        }
        rank = rank_of(fleet, result, rho_file, float(g.T)) if rho_file < 1 else None
        if rank is not None:
            info["rank"] = rank
        doc["file_gains"] = info
    return doc
