"""`auvform topology` for large fleets: counts, components, reachability and the enclosure."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from rich.console import Console
from rich.table import Table
from rich.text import Text

from auvform.report.escape import escape

__all__ = ["large_topology"]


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
            table = Table(
                title=Text(f"topology '{escape(d['name'])}'"),
                title_justify="left",
                box=None,
                show_header=False,
            )
            table.add_column("key", style="bold")
            table.add_column("value")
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
