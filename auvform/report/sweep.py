"""Text rendering of `auvform sweep`'s document (rich): counts, the best points, the file's gains."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rich.console import Console
from rich.table import Table
from rich.text import Text

from auvform.report.escape import escape

__all__ = ["render_sweep"]


def render_sweep(doc: Mapping[str, Any], console: Console) -> None:
    g = doc["grid"]
    head = (
        f"sweep {escape(str(doc['file']))}: {doc['points']} points "
        f"(α {g['alpha'][0]:g}…{g['alpha'][1]:g} ×{g['alpha'][2]}, "
        f"β {g['beta'][0]:g}…{g['beta'][1]:g} ×{g['beta'][2]}, "
        f"T {g['T'][0]:g}…{g['T'][1]:g} ×{g['T'][2]})"
    )
    if doc["delay"]:
        d = doc["delay"]
        span = d.get("text") or f"delay {d['min']}–{d['max']}"  # "text": given in seconds
        head += f", {span} ({'varying' if d['varying'] else 'constant'})"
    console.print(Text(head, style="bold"))
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column("k", style="bold")
    t.add_column("v")
    t.add_row(
        "  exactly feasible",
        f"{doc['feasible']} ({100 * doc['feasible'] / max(1, doc['points']):.1f} %)",
    )
    t.add_row("  paper's theorem accepts", f"{doc['theorem_feasible']}")
    if doc["delay"] is None:
        t.add_row("  disagreements (theorem 1 vs spectrum)", str(doc["disagreements"]))
    else:
        t.add_row("  Theorem 2 accepts, loop unstable", str(doc["theorem_accepts_unstable"]))
        t.add_row("  Theorem 2 rejects, loop stable", str(doc["theorem_rejects_stable"]))
    tm = doc.get("timings")
    if tm:  # only with --timings: the rest of the report is the same in every run
        t.add_row(
            "  grid evaluation",
            f"{tm['grid_seconds']:.3f} s ({tm['microseconds_per_point']:.3g} µs per point)",
        )
    console.print(t)
    if doc["top"]:
        per_second = any("rho_per_second" in c for c in doc["top"])
        console.print(Text(f"best points, ranked {doc.get('ranking', 'by worst-case ρ')}:"))
        tb = Table()
        cols = ["rank", "α", "β", "T", "ρ"] + (["ρ^(1/T)"] if per_second else [])
        for col in (*cols, "verdict", "settling (s)"):
            tb.add_column(col)
        for c in doc["top"]:
            st = c.get("settling_time")
            cells = [str(c["rank"]), f"{c['alpha']:.4g}", f"{c['beta']:.4g}", f"{c['T']:.4g}",
                     f"{c['rho']:.6f}"]  # fmt: skip
            if per_second:
                cells.append(f"{c['rho_per_second']:.6f}")
            tb.add_row(*cells, c.get("verdict", "–"), "–" if st is None else f"{st:.1f}")
        console.print(tb)
    b = doc["best"]
    if b:
        console.print(
            f"best: α = {b['alpha']:.4g}, β = {b['beta']:.4g}, T = {b['T']:.4g}, ρ = {b['rho']:.6f}"
            + (
                f", {b['verdict']}"
                if "verdict" in b
                else ", not certified (--no-certify)"
                if not doc.get("certification", True)
                else ""
            )
        )
    for note in doc.get("notes", []):
        console.print(Text(f"note: {note}"))
    fg = doc.get("file_gains")
    if fg:
        console.print(
            f"file's gains: α = {fg['alpha']:g}, β = {fg['beta']:g}, T = {fg['T']:g}, "
            f"ρ = {fg['rho']:.6f}"
            + (f", rank {fg['rank']} of {doc['feasible']} feasible points" if "rank" in fg else "")
        )
