"""`auvform topology`, `simulate` and `sweep` output for large fleets (auvform.large)."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table
from rich.text import Text

from auvform.report.escape import escape
from auvform.report.text import topology_table


def _titled_table(
    console: Console, fleet: Any, line: str, columns: tuple[str, ...], justify: Any
) -> Table:
    """Print the fleet's title and one summary line; return a table with these columns."""
    console.print(Text(f"{escape(fleet.path)}  ({escape(fleet.name)})", style="bold"))
    console.print(line)
    table = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    for col in columns:
        table.add_column(col, justify=justify)
    return table


__all__ = ["LARGE_SIM_WORK", "large_simulation", "large_sweep", "large_topology"]


def large_topology(fleet: Any, fmt: str, console: Console, write: Callable[[str], None]) -> int:
    """Print the analysis of every sparse topology of ``fleet``; the exit code (1: some follower
    cannot reach the leader)."""
    from auvform.large import enclose, topology_summary
    from auvform.report.json import jsonable

    analyses = [enclose(t) for t in fleet.sparse]
    docs = [topology_summary(a) for a in analyses]
    if fmt == "json":
        doc = {
            "file": fleet.path,
            "name": fleet.name,
            "followers": fleet.followers,
            "topologies": docs,
        }
        write(json.dumps(jsonable(doc), indent=2))
    else:
        console.print(Text(escape(fleet.path), style="bold"))
        for d in docs:
            table = topology_table(d["name"])
            table.add_row("followers", str(d["followers"]))
            table.add_row("edges (i ← j)", str(d["edges"]))
            table.add_row("leader links", str(d["leader_links"]))
            table.add_row("follower graph", "undirected" if d["undirected"] else "directed")
            table.add_row(
                "components",
                f"{d['components']} strongly connected (largest {d['largest_component']})",
            )
            table.add_row(
                "reachability",
                Text("every follower reaches the leader", style="green")
                if d["reachable"]
                else Text(
                    f"{d['unreachable_count']} followers cannot reach the leader (first: "
                    + ", ".join(map(str, d["unreachable"][:10]))
                    + ")",
                    style="red",
                ),
            )
            enc = d["enclosure"]
            parts = []
            if enc["singleton_eigenvalues"]:
                parts.append(
                    "exact λ = K_ii ∈ {"
                    + ", ".join(map(str, enc["singleton_eigenvalues"][:10]))
                    + ("…" if len(enc["singleton_eigenvalues"]) > 10 else "")
                    + "}"
                )
            if enc["real"] is not None:
                r = enc["real"]
                parts.append(
                    f"real λ ∈ [{r['lo']:.6g}, {r['hi']:.6g}] ({' / '.join(r['method'])}, "
                    f"{r['followers']} followers)"
                )
            if enc["discs"]:
                parts.append(
                    f"{len(enc['discs'])} Gershgorin discs: "
                    + ", ".join(f"|λ − {c['centre']}| ≤ {c['radius']}" for c in enc["discs"][:6])
                    + ("…" if len(enc["discs"]) > 6 else "")
                )
            table.add_row("eig(B + L) in", "; ".join(parts) or "none")
            console.print(table)
            console.print()
    return 0 if all(d["reachable"] for d in docs) else 1


LARGE_SIM_WORK = 5_000_000_000
"""Largest steps × (edges + followers) of one large-fleet simulation (a few tens of seconds)."""


def large_simulation(
    fleet: Any,
    overrides: dict[str, Any],
    fmt: str,
    console: Console,
    write: Callable[[str], None],
    draw: Callable[[Any], list[str]] | None = None,
) -> int:
    """`auvform simulate` on a large fleet: one axis of the error system by CSR products, sampled
    (`auvform.large.simulate_large`); the exit code (0 converged). ``draw`` (``--plot``) gets the
    `auvform.large.LargeSimulation` and returns the figures it wrote (listed in the JSON).
    Raises NotImplementedError with a one-line message for what the sparse path does not do,
    ValueError for a run beyond its limits."""
    from auvform.certification import complete_gains
    from auvform.large import simulate_large
    from auvform.limits import MAX_STEPS
    from auvform.report.json import jsonable

    if len(fleet.sparse) != 1:
        raise NotImplementedError("simulating several topologies of a large fleet")
    if overrides.get("runs") not in (None, 1):
        raise NotImplementedError("--runs: a large fleet is simulated once (one run)")
    g = complete_gains(fleet)
    sim = dict(fleet.simulation or {})
    duration = overrides.get("duration") or sim.get("duration") or 300.0
    seed = overrides.get("seed")
    seed = int(sim.get("seed", 0) if seed is None else seed)
    steps = max(1, round(float(duration) / g.T))
    top = fleet.sparse[0]
    work = steps * (top.edges + top.n) * (2 if fleet.delay is not None else 1)
    if steps > MAX_STEPS or work > LARGE_SIM_WORK:
        raise ValueError(
            f"--duration: {float(duration):g} s at T = {g.T:g} s is {steps} steps on "
            f"{top.n} followers and {top.edges} edges ({work:.3g} work units, at most "
            f"{LARGE_SIM_WORK:.3g}; at most {MAX_STEPS} steps): lower the duration or raise T"
        )
    d = fleet.delay
    delay = (0, 0, False) if d is None else (d.min, d.max, bool(d.varying))
    r = simulate_large(
        top,
        g.alpha,
        g.beta,
        g.T,
        steps,
        seed=seed,
        delay=delay,
        tolerance=overrides.get("tolerance"),
    )
    status = "DIVERGED" if r.diverged else ("converged" if r.converged else "not converged")
    doc = {
        "file": fleet.path,
        "name": fleet.name,
        "followers": r.n,
        "edges": top.edges,
        "steps": r.steps,
        "T": r.T,
        "delay": r.delay,
        "seed": seed,
        "model": "one axis of the error system (docs/theory.md §2), leader at constant "
        "velocity (8), sparse products",
        "status": status,
        "converged": r.converged,
        "tolerance_m": r.tolerance,
        "initial_max_error_m": float(r.max_error[0]),
        "final_max_error_m": r.final_error,
        "samples": {
            "every_steps": r.stride,
            "t": r.times.tolist(),
            "max_error_m": r.max_error.tolist(),
            "rms_error_m": r.rms_error.tolist(),
            "followers": list(r.followers),
            "errors_m": r.trajectories.tolist(),
        },
    }
    if draw is not None:
        doc["figures"] = draw(r)
    if fmt == "json":
        write(json.dumps(jsonable(doc), indent=2))
    else:
        table = _titled_table(
            console,
            fleet,
            f"  {r.n} followers, {top.edges} edges, {r.steps} steps of T = {r.T:g} s, delay "
            f"{r.delay}, seed {seed} (one axis of the error system, sampled every {r.stride} steps)",
            ("  t (s)", "max |e| (m)", "rms e (m)"),
            "right",
        )
        picks = sorted({int(x) for x in np.linspace(0, r.times.size - 1, min(11, r.times.size))})
        for k in picks:
            table.add_row(f"{r.times[k]:.1f}", f"{r.max_error[k]:.4g}", f"{r.rms_error[k]:.4g}")
        console.print(table)
        console.print(
            f"  {status}: largest error {r.max_error[0]:.4g} m → {r.final_error:.4g} m "
            f"(tolerance {r.tolerance:.4g} m)"
        )
    return 0 if r.converged else 1


def large_sweep(
    fleet: Any,
    axes: tuple[np.ndarray, np.ndarray, np.ndarray],
    top: int,
    fmt: str,
    console: Console,
    write: Callable[[str], None],
) -> int:
    """`auvform sweep` on a large fleet without delay: the enclosure computed once, the grid
    evaluated on it (`auvform.large.sweep_large`); exit 0 if the best point is certified."""
    from auvform.large import enclose, sweep_large
    from auvform.report.json import jsonable

    if len(fleet.sparse) != 1:
        raise ValueError("sweeping several topologies of a large fleet is not supported")
    a = enclose(fleet.sparse[0])
    s = sweep_large(a, *axes, top=top)
    feasible = float(np.mean(s.rho < 1))
    doc = {
        "file": fleet.path,
        "name": fleet.name,
        "followers": a.n,
        "edges": a.edges,
        "grid": {"alpha": s.alpha.tolist(), "beta": s.beta.tolist(), "T": s.T.tolist()},
        "points": int(s.rho.size),
        "stable_fraction_estimate": feasible,
        "rho_over_enclosure": "exact endpoints (§8.1)" if s.exact else "disc boundaries sampled",
        "best": list(s.best),
        "method": "sparse enclosure (docs/theory.md §8)",
    }
    if fmt == "json":
        write(json.dumps(jsonable(doc), indent=2))
    else:
        table = _titled_table(
            console,
            fleet,
            f"  {a.n} followers: {s.rho.size} grid points evaluated on the sparse enclosure "
            f"({doc['rho_over_enclosure']}); ρ < 1 at {100 * feasible:.1f} % of them",
            ("  α", "β", "T", "ρ estimate", "verdict", "proven rate"),
            "left",
        )
        for b in s.best:
            table.add_row(
                f"  {b['alpha']:g}",
                f"{b['beta']:g}",
                f"{b['T']:g}",
                f"{b['rho_estimate']:.6f}",
                b["verdict"],
                "—" if b["rate"] is None else f"{b['rate']:.6f}",
            )
        console.print(table)
    return 0 if s.best and s.best[0]["verdict"] == "certified" else 1
