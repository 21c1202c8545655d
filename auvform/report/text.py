"""Human-readable rendering with rich: a table per file, the verdict first.

Text from outside (file names, topology names, messages) is passed through
`auvform.report.escape.escape` and given to rich as `Text`, never as markup.
"""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Console
from rich.table import Table
from rich.text import Text

from auvform.certification import CertifyResult
from auvform.report.escape import escape
from auvform.topology import TopologyAnalysis

__all__ = ["render_result", "render_text", "render_topology"]

_STYLE = {
    "certified": "bold green",
    "rejected": "bold red",
    "inconclusive": "bold yellow",
    "invalid": "bold magenta",
}


def _mark(holds: bool | None) -> Text:
    if holds is None:
        return Text("undecided", style="yellow")
    return Text("yes", style="green") if holds else Text("no", style="red")


def _message_lines(r: CertifyResult) -> list[str]:
    """The message, or for an invalid file every problem found (each its own line)."""
    if r.verdict != "invalid" or len(r.errors) <= 1:
        return [r.message]
    lines = [p.text for p in r.errors]
    if r.errors_truncated:
        lines.append(f"stopped after {len(r.errors)} errors")
    return lines


def render_text(results: Sequence[CertifyResult], console: Console) -> None:
    for r in results:
        render_result(r, console)


def delay_model_text(model: str) -> str:
    """``age, max increase 1`` → what it allows, in words (`auvform.config.Delay.model`)."""
    if model.startswith("age, max increase "):
        m = int(model.rsplit(" ", 1)[1])
        return (
            f"age (the delay grows by at most {m} sample{'s' if m != 1 else ''} per sample "
            "and may drop freely)"
        )
    return f"{model} (the delay may jump anywhere in its range at every sample)"


def render_result(r: CertifyResult, console: Console, about: Sequence[str] = ()) -> None:
    """One file's verdict, message, checks (yes, no, undecided) and proven convergence rate;
    ``about`` are lines about the input printed under the message (a delay given in seconds
    and the samples it became)."""
    title = Text.assemble(
        (r.verdict.upper(), _STYLE.get(r.verdict, "bold")), "  ", (escape(r.file), "bold")
    )
    if r.name:
        title.append(f"  ({escape(r.name)})", style="dim")
    console.print(title)
    for line in _message_lines(r):
        console.print(Text("  " + escape(line)))
    if r.delay_model is not None and r.delay_model != "constant":
        console.print(Text(f"  delay model: {delay_model_text(r.delay_model)}", style="dim"))
    for line in about:
        console.print(Text("  " + escape(line), style="dim"))
    if r.checks:
        table = Table(show_header=True, header_style="bold", box=None, pad_edge=False)
        table.add_column("  check", no_wrap=True)
        table.add_column("holds", no_wrap=True)
        table.add_column("detail")
        for c in r.checks:
            name = f"  {c.name}" + (" (paper)" if c.paper else "")
            detail = Text(escape(c.summary))
            if c.method and c.method.lower() not in c.summary.lower():
                detail.append(f" [{escape(c.method)}]", style="dim")
            table.add_row(Text(name), _mark(c.holds), detail)
        console.print(table)
    if r.rate is not None and r.settling_samples is not None:
        secs = r.settling_seconds
        console.print(
            f"  convergence: rate {r.rate:.6f} per sample, error to 2 % in about "
            f"{r.settling_samples:.0f} samples" + (f" ({secs:.1f} s)" if secs is not None else "")
        )
    console.print()


def topology_table(name: str) -> Table:
    """The key/value table of one topology, titled with its (escaped) name."""
    table = Table(
        title=Text(f"topology '{escape(name)}'"),
        title_justify="left",
        box=None,
        show_header=False,
    )
    table.add_column("key", style="bold")
    table.add_column("value")
    return table


def render_topology(file: str, analyses: Sequence[TopologyAnalysis], console: Console) -> None:
    console.print(Text(escape(file), style="bold"))
    for a in analyses:
        table = topology_table(a.name)
        table.add_row("followers", str(a.followers))
        table.add_row("leader links", ", ".join(map(str, a.leader)) or "none")
        table.add_row("edges (i ← j)", ", ".join(f"{i}←{j}" for i, j in a.edges) or "none")
        table.add_row("follower graph", "undirected" if a.undirected else "directed")
        table.add_row(
            "reachability",
            Text("every follower reaches the leader", style="green")
            if a.reachable
            else Text(
                f"followers {', '.join(map(str, a.unreachable))} cannot reach the leader",
                style="red",
            ),
        )
        table.add_row(
            "eig(B + L)",
            ", ".join(
                f"{z.real:.6g}" if abs(z.imag) < 1e-12 else f"{z.real:.6g}{z.imag:+.6g}j"
                for z in a.eigenvalues
            ),
        )
        console.print(table)
        console.print()
