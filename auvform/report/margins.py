"""Rendering of `auvform margins`: each margin as a certified statement with its method, and
what is and is not proven."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

from rich.console import Console
from rich.text import Text

from auvform.config import exact_decimal
from auvform.margins import DelayMargin, GainMargin, Margins
from auvform.report.escape import escape

__all__ = ["margins_to_dict", "points_line", "render_margins", "seconds", "statements"]

_SYMBOL = {"alpha": "α", "beta": "β", "T": "T"}


def _gain_statement(m: Margins, g: GainMargin) -> str:
    pct = f"{100 * g.delta:.3g} %"
    if g.name == "joint":
        head = (
            f"jointly ±{pct}: certified at all 8 corners of α {m.alpha:g} ± {m.alpha * g.delta:.4g}, "
            f"β {m.beta:g} ± {m.beta * g.delta:.4g}, T {m.T:g} ± {m.T * g.delta:.4g}"
        )
    else:
        x = {"alpha": m.alpha, "beta": m.beta, "T": m.T}[g.name]
        head = (
            f"{_SYMBOL[g.name]} alone ±{pct} ({x:g} ± {x * g.delta:.4g}): certified at "
            f"{x * (1 - g.delta):.4g} and {x * (1 + g.delta):.4g}"
        )
    if g.delta == 0:
        head = f"{_SYMBOL.get(g.name, 'jointly')}: no margin certified (not certified at ±1/64)"
    tail = []
    if g.failed_delta is not None and g.failed_at is not None:
        a, b, t = g.failed_at
        tail.append(
            f"{g.failed_verdict} at ±{100 * g.failed_delta:.3g} % (α = {a:.4g}, β = {b:.4g}, "
            f"T = {t:.4g})"
        )
    elif g.delta > 0:
        tail.append("the search cap")
    if g.whole_box_proven:
        tail.append("whole box proven by Theorem 1's closed form")
    return head + ("; " + "; ".join(tail) if tail else "")


def seconds(samples: int | None, T: float) -> float | None:
    """``samples`` periods of T in seconds, from exact decimals (4 × 0.2 is 0.8, not
    0.8000000000000002): a delay bound of d samples covers the delays up to d T seconds
    (`auvform.config.Delay.from_seconds`: τ ≤ d T ⇔ ⌈τ/T⌉ ≤ d)."""
    if samples is None:
        return None
    return float(samples * exact_decimal(T))


def _delay_range(d: DelayMargin, largest: int, T: float) -> str:
    """``in [1, 6] samples (delays of 0.2–1.2 s at T = 0.2 s)``, with the words for the
    ranges of one value: no delay at all, or exactly d samples."""
    lo, hi = seconds(d.d_min, T), seconds(largest, T)
    assert lo is not None and hi is not None
    if d.d_min == largest:
        return f"of exactly {largest} sample{'s' if largest > 1 else ''} ({hi:g} s at T = {T:g} s)"
    return f"in [{d.d_min}, {largest}] samples (delays of {lo:g}–{hi:g} s at T = {T:g} s)"


def statements(m: Margins) -> list[str]:
    """One line per margin, each a statement about certified points."""
    out = []
    for d in m.delay:
        kind = "time-varying" if d.varying else "constant"
        if d.varying and d.max_increase is not None:
            kind += f", age model: rising at most {d.max_increase} per sample"
        if d.largest is None:
            s = f"delay ({kind}) in [{d.d_min}, d_max]: not certified even at d_max = {d.first_failed}"
        else:
            smaller = "" if d.largest == d.d_min else " (so is every smaller d_max)"
            s = f"delay ({kind}) {_delay_range(d, d.largest, m.T)}: certified{smaller}"
            if d.largest == 0:
                s = f"delay ({kind}): certified only without delay (d_max = 0)"
            if d.first_failed is not None:
                s += f"; d_max = {d.first_failed}: {d.failed_verdict}"
            else:
                s += f"; searched up to {d.limit}"
        out.append(s)
    out += [_gain_statement(m, g) for g in m.gains]
    return out


def _proof_note(m: Margins) -> str:
    note = (
        "Proven: each statement holds at the points named and at every point tested on the way "
        "(each by a certificate verified on that point's own modes, or by certify). Not proven: "
        "points between them; the certified region of a delayed or switched loop need not be "
        "convex."
    )
    if m.budget_spent:
        note += f" The SDP budget ({m.solves} solves) ran out: some points are inconclusive for it."
    if any(g.whole_box_proven for g in m.gains):
        note += (
            " Where marked, the whole box is proven: one undirected topology without delay, "
            "where Theorem 1 is exact and closed-form (design notes §2)."
        )
    return note


_HOW = (
    ("reused", "by a certificate of an earlier point"),
    ("solved", "by a new SDP per block"),
    ("lyapunov", "by a Lyapunov function per mode"),
    ("certify", "by certify"),
    ("search", "left without a certificate"),
)


def points_line(m: Margins) -> str:
    """``140 points: 49 by a certificate of an earlier point, 81 by a new SDP per block, …;
    105 SDP solves``: how the points were decided."""
    counts = [(sum(p.how == k for p in m.points), words) for k, words in _HOW]
    parts = ", ".join(f"{n} {words}" for n, words in counts if n)
    return f"{len(m.points)} points: {parts}; {m.solves} SDP solves"


def margins_to_dict(m: Margins) -> dict[str, Any]:
    doc = asdict(m)
    for entry, d in zip(doc["delay"], m.delay):  # the delay margins also in seconds
        entry["d_min_s"] = seconds(d.d_min, m.T)
        entry["largest_s"] = seconds(d.largest, m.T)
    doc["statements"] = statements(m)
    doc["proven"] = _proof_note(m)
    return doc


def render_margins(m: Margins, console: Console, about: Sequence[str] = ()) -> None:
    """The margins as statements; ``about`` are lines about the input (a delay given in
    seconds and how it is held), printed under the heading."""
    style = "bold green" if m.verdict == "certified" else "bold red"
    console.print(
        Text.assemble(
            ("MARGINS", "bold"),
            "  ",
            (escape(m.file), "bold"),
            f"  ({m.name})" if m.name else "",
            f"  gains α = {m.alpha:g}, β = {m.beta:g}, T = {m.T:g}: ",
            (m.verdict, style),
        )
    )
    for line in about:
        console.print(Text("  " + escape(line), style="dim"))
    for s in statements(m):
        console.print(Text("  " + s))
    console.print(Text(f"  method (delay): {m.method_delay}", style="dim"))
    console.print(Text(f"  method (gains): {m.method_gains}", style="dim"))
    console.print(Text(f"  method (points): {m.method_points}; {points_line(m)}", style="dim"))
    console.print(Text("  " + _proof_note(m)))
