"""Parsing of command-line option values, in the project's words: errors name the flag and echo
the value (``--alpha: expected a positive number at most 1e+06, got 'abc'``).

Options arrive as strings (Typer's own messages for typed options read like a schema
validator's and do not echo the value), so every number, choice and list is parsed here. Pure
functions; no numpy, so ``auvform --help`` stays fast.

This module is the one source of the option rules: every command of `auvform.cli` calls it (the
commands' own options too: the bounds of ``--search-depth``, ``--top``, ``--steps``, ``--lag``,
``--rpm``, the choices of ``--plant`` and ``--params`` are here, not in the commands), and so do
`auvform.sweep.parse_range` (the grid axes) and `auvform.config.validate_gain_option`,
`~auvform.config.validate_delay_option` and `~auvform.config.validate_simulation_option` (the
Python API's checks of the same values), so an option value is accepted or refused for the same
reason, in the same words, wherever it comes from. The bounds of the values a fleet file also
holds are the file's (`auvform.limits`).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from auvform.decimals import MAX_EXPONENT, as_written, exponent_in_range
from auvform.limits import (
    MAX_DELAY,
    MAX_GAIN,
    MAX_PERIOD,
    MAX_RUNS,
    MAX_SCHEDULE,
    MAX_SEED,
    MAX_SPEED,
)

__all__ = [
    "ACTUATIONS",
    "MAX_DURATION",
    "MAX_TOLERANCE",
    "PLANTS",
    "REMUS_PARAMS",
    "ManeuverOptions",
    "OptionError",
    "parse_certify_search",
    "parse_choice",
    "parse_delay_range",
    "parse_delay_schedule",
    "parse_effort",
    "parse_gain",
    "parse_grid_axis",
    "parse_integer",
    "parse_maneuver_options",
    "parse_margins_options",
    "parse_number",
    "parse_plant_options",
    "parse_simulation_option",
    "parse_sweep_options",
    "parse_topology_schedule",
]

MAX_DURATION = 1e7
"""Largest ``--duration`` in seconds (the steps it makes are capped further, per T)."""
MAX_TOLERANCE = 1e9
"""Largest ``--tolerance`` in metres."""
PLANTS = ("double-integrator", "remus100")
"""``--plant``: the paper's model (7) or the REMUS 100 vehicle (`auvform.plants`)."""
ACTUATIONS = ("real", "full")
"""``--actuation`` of the REMUS 100: its real actuators, or the paper's linearization."""
REMUS_PARAMS = ("prestero", "prestero-neutral", "fossen")
"""``--params``: the REMUS 100 parameter sets (the keys of
`auvform.plants.remus100.PARAMETER_SETS`, not imported here: it needs numpy)."""


class OptionError(ValueError):
    """A bad option value; ``str()`` is ``--flag: message``."""

    def __init__(self, flag: str, message: str) -> None:
        self.flag = flag
        self.message = message
        super().__init__(f"{flag}: {message}")


def _given(value: Any) -> str:
    """The value as echoed in a message: a text quoted, a number as written (``repr``)."""
    return repr(value)


def parse_number(
    text: str | float | None,
    flag: str,
    *,
    lo: float = 0.0,
    hi: float = math.inf,
    lo_inclusive: bool = False,
) -> float | None:
    """A finite number in (lo, hi] (or [lo, hi] with ``lo_inclusive``), from a text or a number
    (not a boolean); None passes through."""
    if text is None:
        return None
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        v = math.nan
    else:
        try:
            v = float(text)
        except (ValueError, OverflowError):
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
        raise OptionError(flag, f"expected {want}, got {_given(text)}")
    return v


def parse_integer(text: str | float | None, flag: str, *, lo: int, hi: int) -> int | None:
    """An integer in [lo, hi], from a text or an integer (an integral float too, not a
    boolean); None passes through."""
    if text is None:
        return None
    problem = f"expected an integer from {lo} to {hi}, got {_given(text)}"
    if isinstance(text, str):
        if not re.fullmatch(r"\s*[-+]?\d{1,30}\s*", text):
            raise OptionError(flag, problem)
        v = int(text.strip())
    elif isinstance(text, bool):
        raise OptionError(flag, problem)
    elif isinstance(text, int):
        v = text
    elif isinstance(text, float) and math.isfinite(text) and text.is_integer():
        v = int(text)
    else:
        raise OptionError(flag, problem)
    if not lo <= v <= hi:
        raise OptionError(flag, problem)
    return v


def parse_choice(text: str | None, flag: str, choices: Sequence[str]) -> str | None:
    """One of ``choices`` (case-insensitive), with the closest one suggested; None passes."""
    if text is None:
        return None
    v = text.strip().lower() if isinstance(text, str) else text
    if v not in choices:
        close = difflib.get_close_matches(v, choices, n=1) if isinstance(v, str) else []
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise OptionError(flag, f"expected one of {', '.join(choices)}, got {_given(text)}{hint}")
    return str(v)


def parse_gain(value: str | float | None, flag: str) -> float | None:
    """``--alpha``, ``--beta`` (in (0, MAX_GAIN]) or ``--T`` (in (0, MAX_PERIOD] seconds): the
    rule of ``gains.alpha``, ``gains.beta``, ``gains.T`` in a fleet file."""
    hi = MAX_PERIOD if flag.lstrip("-") == "T" else MAX_GAIN
    if isinstance(value, str) and not exponent_in_range(value):
        raise OptionError(flag, f"exponent out of range (at most ±{MAX_EXPONENT}), got {value!r}")
    x = parse_number(value, flag, hi=hi)
    problem = as_written(value.strip()) if isinstance(value, str) else None
    if problem:  # the proofs must be about the number given (`auvform.decimals.as_written`)
        raise OptionError(flag, problem)
    return x


def parse_delay_schedule(text: str, max_delay: int = MAX_DELAY) -> str | tuple[int, ...]:
    """``random``, ``max``, ``constant``, ``constant:D``, ``witness`` or a comma list ``3,4,2``
    (at most `MAX_SCHEDULE` delays, each from 0 to ``max_delay``)."""
    flag = "--delay-schedule"
    v = text.strip()
    if v in ("random", "max", "constant", "witness"):
        return v
    if v.startswith("constant:"):
        d = parse_integer(v.split(":", 1)[1], flag, lo=0, hi=max_delay)
        return f"constant:{d}"
    items = [x.strip() for x in v.split(",") if x.strip()]
    if items and all(re.fullmatch(r"[-+]?\d{1,12}", x) for x in items):
        if len(items) > MAX_SCHEDULE:
            raise OptionError(flag, f"at most {MAX_SCHEDULE} delays, got {len(items)}")
        vals = tuple(int(x) for x in items)
        if not all(0 <= d <= max_delay for d in vals):
            raise OptionError(flag, f"expected delays from 0 to {max_delay} samples, got {text!r}")
        return vals
    raise OptionError(
        flag,
        f"expected random, max, constant, constant:D, witness or a list like 3,4,2, got {text!r}",
    )


def parse_topology_schedule(
    text: str, names: Sequence[str] | None = None
) -> str | tuple[tuple[str, int], ...]:
    """``random``, ``witness`` or ``name:samples,name:samples`` (names from the file when
    ``names`` is given; at most `MAX_SCHEDULE` samples in all)."""
    flag = "--topology-schedule"
    v = text.strip()
    if v in ("random", "witness"):
        return v
    items: list[tuple[str, int]] = []
    for part in v.split(","):
        name, sep, samples = part.partition(":")
        name = name.strip()
        if not sep or not re.fullmatch(r"\s*[-+]?\d{1,12}\s*", samples):
            raise OptionError(flag, f"expected random, witness or name:samples,..., got {text!r}")
        if names is not None and name not in names:
            raise OptionError(
                flag, f"unknown topology {name!r} in {text!r} (known: {', '.join(names)})"
            )
        n = parse_integer(samples, flag, lo=1, hi=MAX_SCHEDULE)
        assert n is not None
        items.append((name, n))
    if sum(n for _name, n in items) > MAX_SCHEDULE:
        raise OptionError(flag, f"the schedule is longer than {MAX_SCHEDULE} samples")
    return tuple(items)


def parse_delay_range(
    text: str, max_delay: int = MAX_DELAY, flag: str = "--delay"
) -> tuple[int, int] | None:
    """``MIN:MAX`` samples (or one number), or ``none``: the rule of the file's ``delay``
    section (0 ≤ MIN ≤ MAX ≤ `MAX_DELAY`)."""
    if text.strip().lower() == "none":
        return None
    m = re.fullmatch(r"\s*([-+]?\d{1,6})\s*(?::\s*([-+]?\d{1,6})\s*)?", text)
    if not m:
        raise OptionError(flag, f"expected MIN:MAX samples or none, got {text!r}")
    lo_i, hi_i = int(m.group(1)), int(m.group(2) if m.group(2) is not None else m.group(1))
    if not 0 <= lo_i <= hi_i <= max_delay:
        raise OptionError(flag, f"need 0 <= MIN <= MAX <= {max_delay}, got {text!r}")
    return lo_i, hi_i


def parse_simulation_option(
    flag: str, value: Any, names: Sequence[str] | None = None, paths: Sequence[str] = ()
) -> Any:
    """One of ``simulate``'s options, by the rule of the same key in a file's ``simulation``
    section: ``--runs`` (1..`MAX_RUNS`), ``--seed`` (0..`MAX_SEED`), ``--duration`` (seconds),
    ``--tolerance`` (metres), ``--speed`` (m/s, at most `MAX_SPEED`), ``--path`` (one of
    ``paths``), ``--delay-schedule`` and ``--topology-schedule`` (texts). None passes through.

    Raises
    ------
    OptionError
        Naming ``flag``; ``KeyError`` for a flag that is not a simulation option.
    """
    if value is None:
        return None
    if flag == "--runs":
        return parse_integer(value, flag, lo=1, hi=MAX_RUNS)
    if flag == "--seed":
        return parse_integer(value, flag, lo=0, hi=MAX_SEED)
    if flag == "--duration":
        return parse_number(value, flag, hi=MAX_DURATION)
    if flag == "--tolerance":
        return parse_number(value, flag, hi=MAX_TOLERANCE)
    if flag == "--speed":
        return parse_number(value, flag, hi=MAX_SPEED)
    if flag == "--path":
        return parse_choice(value, flag, paths)
    if flag == "--delay-schedule":
        return parse_delay_schedule(_text(value, flag))
    if flag == "--topology-schedule":
        return parse_topology_schedule(_text(value, flag), names)
    raise KeyError(flag)


def _text(value: Any, flag: str) -> str:
    if not isinstance(value, str):
        raise OptionError(flag, f"expected a text, got {_given(value)}")
    return value


def parse_grid_axis(text: str, flag: str) -> tuple[float, float, int]:
    """A grid axis of ``sweep`` (``--alpha``, ``--beta``, ``--T``): ``START:STOP:NUM`` (NUM
    points from START to STOP inclusive), ``START:STOP`` (NUM = 50) or a single value (NUM = 1),
    every value in (0, 1e6] and NUM from 1 to 10⁶. Returns ``(START, STOP, NUM)`` (STOP = START
    for a single value); `auvform.sweep.parse_range` makes the points."""
    parts = text.split(":")
    try:
        vals = [float(p) for p in parts[:2]]
        num = int(parts[2]) if len(parts) == 3 else (50 if len(parts) == 2 else 1)
    except ValueError:
        raise OptionError(flag, f"expected START:STOP:NUM or a number, got {text!r}") from None
    if len(parts) > 3 or not all(math.isfinite(v) for v in vals):
        raise OptionError(flag, f"expected START:STOP:NUM or a number, got {text!r}")
    if num < 1 or num > 10**6:
        raise OptionError(flag, f"NUM must be between 1 and 1000000, got {num}")
    if any(v <= 0 for v in vals):
        raise OptionError(flag, f"values must be positive, got {text!r}")
    if any(v > 1e6 for v in vals):
        raise OptionError(flag, f"values must be at most 1e6, got {text!r}")
    return vals[0], vals[-1], num


# --------------------------------------------------------------------------- the commands' own


def parse_certify_search(search_depth: str, product_work: str) -> tuple[int, float]:
    """``certify --search-depth`` (1..40 factors) and ``--product-work`` (at least 1e6 N³
    units of matrix work)."""
    depth = parse_integer(search_depth, "--search-depth", lo=1, hi=40)
    work = parse_number(product_work, "--product-work", lo=1e6, lo_inclusive=True)
    assert depth is not None and work is not None  # parsed from non-None texts
    return depth, work


def parse_effort(text: str | float) -> float:
    """``--effort`` of ``certify``, ``sweep`` and ``margins``: a factor on every work budget,
    from `auvform.effort.MIN_EFFORT` (0.01) to `~auvform.effort.MAX_EFFORT` (1e6). The bounds
    are restated here (`auvform.effort` is not imported: ``--help`` stays fast); a test checks
    they agree."""
    v = parse_number(text, "--effort", lo=0.01, hi=1e6, lo_inclusive=True)
    assert v is not None  # parsed from a non-None value
    return v


def parse_plant_options(
    plant: str,
    actuation: str,
    params: str | None,
    scheduler: str | None,
    lag: str | None,
    substeps: str,
) -> tuple[str, str, str, float | None, int]:
    """``simulate``'s plant: ``--plant`` (`PLANTS`), ``--actuation`` (`ACTUATIONS`),
    ``--params`` (`REMUS_PARAMS`; by default prestero-neutral with real actuators, prestero
    with full), ``--scheduler`` (tcp://HOST:PORT; not with full actuation), ``--lag`` (0..1000
    s) and ``--substeps`` (1..1000). Returns the plant, actuation, params, lag and substeps."""
    plant_v = parse_choice(plant, "--plant", PLANTS)
    actuation_v = parse_choice(actuation, "--actuation", ACTUATIONS)
    params_v = parse_choice(
        params or ("prestero-neutral" if actuation_v == "real" else "prestero"),
        "--params",
        REMUS_PARAMS,
    )
    if scheduler is not None and plant_v == "remus100" and actuation_v != "real":
        raise OptionError("--scheduler", "not with --actuation full (it simulates run 0 only)")
    if scheduler is not None:
        from auvform.cluster import ClusterError, parse_address

        try:
            parse_address(scheduler)
        except ClusterError as exc:
            raise OptionError("--scheduler", str(exc).split(": ", 1)[1]) from None
    lag_v = parse_number(lag, "--lag", hi=1e3, lo_inclusive=True)
    substeps_v = parse_integer(substeps, "--substeps", lo=1, hi=1000)
    # all parsed from non-None texts (params has a default above)
    assert plant_v is not None and actuation_v is not None
    assert params_v is not None and substeps_v is not None
    return plant_v, actuation_v, params_v, lag_v, substeps_v


@dataclass(frozen=True)
class ManeuverOptions:
    """``maneuver``'s options, parsed (`parse_maneuver_options`)."""

    params: str
    rpm: float
    duration: float
    settle: float
    rudder: float | None
    stern_plane: float | None
    zigzag: float | None
    fin_rate: float | None
    integrator: str
    step: float


def parse_maneuver_options(
    vehicle: str,
    params: str,
    rpm: str,
    duration: str,
    rudder: str | None,
    stern_plane: str | None,
    more: Mapping[str, str | None] | None = None,
) -> ManeuverOptions:
    """``maneuver``'s options: VEHICLE (remus100), ``--params`` (`REMUS_PARAMS`), ``--rpm``
    (0..5000), ``--duration`` and ``--settle`` (1..3600 s), ``--rudder`` and ``--stern-plane``
    (degrees, -90..90, either, both or neither), and in ``more``: ``--zigzag`` (the check
    angle, 0..90°; ``--rudder`` is then the zig-zag's rudder angle), ``--fin-rate`` (deg/s),
    ``--integrator`` (euler or rk4) and ``--step`` (0.001..0.1 s)."""
    more = more or {}
    parse_choice(vehicle, "VEHICLE", ("remus100",))
    params_v = parse_choice(params, "--params", REMUS_PARAMS)
    rpm_v = parse_number(rpm, "--rpm", hi=5000.0)
    dur_v = parse_number(duration, "--duration", lo=1.0, lo_inclusive=True, hi=3600.0)
    settle = more.get("settle")
    settle_v = 60.0 if settle is None else parse_number(settle, "--settle", lo=1.0, hi=3600.0)
    rud = None if rudder is None else parse_number(rudder, "--rudder", lo=-90.0, hi=90.0)
    sp = (
        None
        if stern_plane is None
        else parse_number(stern_plane, "--stern-plane", lo=-90.0, hi=90.0)
    )
    zz = more.get("zigzag")
    zz_v = None if zz is None else parse_number(zz, "--zigzag", hi=90.0)
    fr = more.get("fin_rate")
    fr_v = None if fr is None else parse_number(fr, "--fin-rate", hi=1e4)
    integ = more.get("integrator")
    integ_v = "euler" if integ is None else parse_choice(integ, "--integrator", ("euler", "rk4"))
    step = more.get("step")
    step_v = (
        0.02 if step is None else parse_number(step, "--step", lo=1e-3, hi=0.1, lo_inclusive=True)
    )
    assert params_v is not None and rpm_v is not None and dur_v is not None
    assert settle_v is not None and integ_v is not None and step_v is not None
    return ManeuverOptions(params_v, rpm_v, dur_v, settle_v, rud, sp, zz_v, fr_v, integ_v, step_v)


def parse_sweep_options(
    top: str, margin: str, budget: str, time_limit: str | None, delay: str | None
) -> tuple[int, float, int, float | None, tuple[int, int] | None]:
    """``sweep --top`` (1..100), ``--margin`` (0..0.5), ``--budget`` (1..100000 SDP solves),
    ``--time-limit`` (seconds) and ``--delay`` (`parse_delay_range`). Returns them in that
    order."""
    top_v = parse_integer(top, "--top", lo=1, hi=100)
    margin_v = parse_number(margin, "--margin", hi=0.5, lo_inclusive=True)
    budget_v = parse_integer(budget, "--budget", lo=1, hi=100_000)
    limit_v = None if time_limit is None else parse_number(time_limit, "--time-limit")
    delay_v = None if delay is None else parse_delay_range(delay)
    assert top_v is not None and margin_v is not None and budget_v is not None
    return top_v, margin_v, budget_v, limit_v, delay_v


def parse_margins_options(steps: str, max_delay: str) -> tuple[int, int]:
    """``margins --steps`` (0..20 bisection steps) and ``--max-delay`` (0..50 samples)."""
    steps_v = parse_integer(steps, "--steps", lo=0, hi=20)
    max_delay_v = parse_integer(max_delay, "--max-delay", lo=0, hi=50)
    assert steps_v is not None and max_delay_v is not None
    return steps_v, max_delay_v
