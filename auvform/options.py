"""Parsing of command-line option values, in the project's words: errors name the flag and echo
the value (``--alpha: expected a positive number at most 1e+06, got 'abc'``).

Options arrive as strings (Typer's own messages for typed options read like a schema
validator's and do not echo the value), so every number, choice and list is parsed here. Pure
functions; no numpy, so ``auvform --help`` stays fast.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = [
    "OptionError",
    "parse_choice",
    "parse_delay_range",
    "parse_delay_schedule",
    "parse_integer",
    "parse_number",
    "parse_topology_schedule",
]


class OptionError(ValueError):
    """A bad option value; ``str()`` is ``--flag: message``."""

    def __init__(self, flag: str, message: str) -> None:
        self.flag = flag
        self.message = message
        super().__init__(f"{flag}: {message}")


def parse_number(
    text: str | None,
    flag: str,
    *,
    lo: float = 0.0,
    hi: float = math.inf,
    lo_inclusive: bool = False,
) -> float | None:
    """A finite number in (lo, hi] (or [lo, hi] with ``lo_inclusive``); None passes through."""
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    ok = math.isfinite(v) and (v >= lo if lo_inclusive else v > lo) and v <= hi
    if not ok:
        if lo == 0 and not lo_inclusive:
            want = "a positive number"
        elif lo == 0:
            want = "a number >= 0"
        else:
            want = f"a number {'>=' if lo_inclusive else '>'} {lo:g}"
        if math.isfinite(hi):
            want += f" at most {hi:g}"
        raise OptionError(flag, f"expected {want}, got {text!r}")
    return v


def parse_integer(text: str | None, flag: str, *, lo: int, hi: int) -> int | None:
    """An integer in [lo, hi]; None passes through."""
    if text is None:
        return None
    try:
        v = int(text.strip())
    except ValueError:
        raise OptionError(flag, f"expected an integer from {lo} to {hi}, got {text!r}") from None
    if not lo <= v <= hi:
        raise OptionError(flag, f"expected an integer from {lo} to {hi}, got {text!r}")
    return v


def parse_choice(text: str | None, flag: str, choices: Sequence[str]) -> str | None:
    """One of ``choices`` (case-insensitive); None passes through."""
    if text is None:
        return None
    v = text.strip().lower()
    if v not in choices:
        raise OptionError(flag, f"expected one of {', '.join(choices)}, got {text!r}")
    return v


def parse_delay_schedule(text: str, max_delay: int = 50) -> str | tuple[int, ...]:
    """``random``, ``max``, ``constant``, ``constant:D``, ``witness`` or a comma list ``3,4,2``."""
    flag = "--delay-schedule"
    v = text.strip()
    if v in ("random", "max", "constant", "witness"):
        return v
    if v.startswith("constant:"):
        d = parse_integer(v.split(":", 1)[1], flag, lo=0, hi=max_delay)
        return f"constant:{d}"
    items = [x.strip() for x in v.split(",") if x.strip()]
    if items and all(x.isdigit() for x in items):
        vals = tuple(int(x) for x in items)
        if max(vals) > max_delay:
            raise OptionError(flag, f"delays are at most {max_delay} samples, got {text!r}")
        return vals
    raise OptionError(
        flag,
        f"expected random, max, constant, constant:D, witness or a list like 3,4,2, got {text!r}",
    )


def parse_topology_schedule(text: str, names: Sequence[str]) -> str | tuple[tuple[str, int], ...]:
    """``random``, ``witness`` or ``name:samples,name:samples`` with names from the file."""
    flag = "--topology-schedule"
    v = text.strip()
    if v in ("random", "witness"):
        return v
    items: list[tuple[str, int]] = []
    for part in v.split(","):
        name, sep, samples = part.partition(":")
        name = name.strip()
        if not sep:
            raise OptionError(flag, f"expected random, witness or name:samples,..., got {text!r}")
        if name not in names:
            raise OptionError(
                flag, f"unknown topology {name!r} in {text!r} (known: {', '.join(names)})"
            )
        n = parse_integer(samples, flag, lo=1, hi=10**9)
        assert n is not None
        items.append((name, n))
    return tuple(items)


def parse_delay_range(text: str, max_delay: int = 50) -> tuple[int, int] | None:
    """``MIN:MAX`` samples (or one number), or ``none``."""
    flag = "--delay"
    if text.strip().lower() == "none":
        return None
    lo, _, hi = text.partition(":")
    try:
        lo_i, hi_i = int(lo), int(hi or lo)
    except ValueError:
        raise OptionError(flag, f"expected MIN:MAX samples or none, got {text!r}") from None
    if not 0 <= lo_i <= hi_i <= max_delay:
        raise OptionError(flag, f"need 0 <= MIN <= MAX <= {max_delay}, got {text!r}")
    return lo_i, hi_i
