"""Fleet files: YAML → validated, frozen dataclasses with line and column numbers.

The loader composes YAML nodes itself instead of calling ``yaml.safe_load``, because
PyYAML's YAML 1.1 defaults are traps for a configuration format (design notes §8):

* ``1e-3`` and ``25e-2`` resolve as strings; here every plain scalar that looks like a
  number is a number.
* duplicate keys silently overwrite; here they are an error.
* aliases can expand a tiny file into a huge tree; here the walk over the node graph is
  bounded, so an alias bomb is an error, not a hang.
* explicit tags (``!!python/object/apply``, ``!!set``, ``!!binary``, ``!!str``, ``!foo``, …)
  are an error: a fleet file holds plain scalars, sequences and mappings only, so what this
  loader reads is what any YAML reader reads.
* every node keeps its mark, so each error names ``file:line:column: key: message``; every
  independent problem of a file is reported in one run (`_Validator`, up to `MAX_ERRORS`).

The whole file is checked here, the ``simulation`` section and the resource limits included
(`simulation_spec`, `simulation_bytes`, the ``MAX_*`` constants; README "Input limits"), so
every command accepts or refuses a file for the same reason. Values that do not come from the
file (command-line options, `FleetConfig.with_gains`, `FleetConfig.with_delay`) go through the
same rules; their errors are `OptionError`, which names the option instead of a line.

Example
-------
>>> from auvform.config import loads
>>> fleet = loads('''
... version: 1
... followers: 2
... topologies:
...   - leader: [1]
...     edges: [[2, 1]]
... gains: {alpha: 25e-2, beta: 0.92, T: 0.2}
... ''', "inline.yaml")
>>> fleet.gains.alpha, fleet.topologies[0].name
(0.25, 'topology-1')
>>> loads("version: 1\\nfolowers: 2\\n", "f.yaml")
Traceback (most recent call last):
...
auvform.config.ConfigError: f.yaml:1:1: topologies: required key missing

Every independent problem of a file is found in one run (up to `MAX_ERRORS`), in file order:

>>> try:
...     loads("version: 1\\nfolowers: 2\\ngains: {alpha: '0.2'}\\n", "f.yaml")
... except ConfigError as e:
...     print("\\n".join(e.lines()))
f.yaml:1:1: topologies: required key missing
f.yaml:2:1: folowers: unknown key; did you mean 'followers'?
f.yaml:3:9: gains.alpha: expected a number, got a string ('0.2'): a quoted number is text in YAML; remove the quotes
"""

from __future__ import annotations

import contextlib
import difflib
import math
import numbers
import os
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from auvform.decimals import MAX_EXPONENT, as_written, exact_decimal, exponent_in_range
from auvform.limits import (  # the bounds live in auvform.limits (numpy-free, shared with the schema)
    MAX_COORDINATE,
    MAX_DELAY,
    MAX_DWELL,
    MAX_EDGE_FILE_BYTES,  # noqa: F401  (re-exported with every bound; auvform.edges checks it)
    MAX_EDGES,
    MAX_ERRORS,
    MAX_FILE_BYTES,
    MAX_FOLLOWERS,
    MAX_FOLLOWERS_SPARSE,
    MAX_GAIN,
    MAX_LIFTED,
    MAX_NAME,
    MAX_NODES,
    MAX_PERIOD,
    MAX_RUNS,
    MAX_SCHEDULE,
    MAX_SEED,
    MAX_SIM_BYTES,
    MAX_SIM_WORK,
    MAX_SPEED,
    MAX_STEPS,
    MAX_TOPOLOGIES,
)
from auvform.paths import PATHS, leader_path
from auvform.topology import Topology

if TYPE_CHECKING:
    from auvform.large import SparseTopology

__all__ = [
    "ConfigError",
    "Delay",
    "FleetConfig",
    "Gains",
    "OptionError",
    "SimulationSpec",
    "Switching",
    "as_written",
    "exact_decimal",
    "load",
    "loads",
    "simulation_bytes",
    "simulation_spec",
    "simulation_work",
    "validate_delay_option",
    "validate_gain_option",
    "validate_simulation_option",
]


def _escape(text: str) -> str:
    # imported here: auvform.report's package imports the certifier, which imports this module
    from auvform.report.escape import escape

    return escape(text)


class ConfigError(ValueError):
    """Invalid fleet file: carries the file, line and column (1-based, or None) and key path.

    The position is that of the key (``alpha:``) or list item (``[5, 1]``) concerned, or of
    the character YAML could not read. ``str(error)`` is ``file:line:column: key: message``
    (``file:line: …`` or ``file: …`` when less is known) with every part escaped
    (`auvform.report.escape.escape`), so it is always one printable line.
    """

    def __init__(
        self, file: str, line: int | None, key: str, message: str, column: int | None = None
    ) -> None:
        self.file = file
        self.line = line
        self.column = column if line is not None else None
        self.key = key
        self.message = message
        self.errors: tuple[ConfigError, ...] = (self,)
        self.truncated = False
        super().__init__(str(self))

    @classmethod
    def several(cls, errors: Sequence[ConfigError], truncated: bool = False) -> ConfigError:
        """The first of ``errors`` carrying all of them (``errors``, in file order of finding):
        what the loader raises when a file has more than one independent problem. ``str()``
        stays the first one's line; ``truncated`` says the loader stopped at `MAX_ERRORS`."""
        found: dict[int, ConfigError] = {}  # by identity: an aggregate lists itself first
        for many in errors:
            for e in many.errors:
                found.setdefault(id(e), e)
        flat = tuple(found.values())
        first = flat[0]  # a fresh error object of this load: it takes the list along
        first.errors = flat
        first.truncated = truncated or any(e.truncated for e in errors)
        return first

    def lines(self) -> list[str]:
        """Every problem as one ``file:line:column: key: message`` line (the first is
        ``str(self)``), and a last line when the loader stopped at `MAX_ERRORS`."""
        out = [str(e) for e in self.errors]
        if self.truncated:
            out.append(f"{_escape(self.file)}: stopped after {len(self.errors)} errors")
        return out

    @property
    def source(self) -> str:
        """Where the bad value came from: the file name, or an option such as ``--duration``."""
        return self.file

    def __str__(self) -> str:
        where = _escape(self.file)
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        key = f" {_escape(self.key)}:" if self.key else ""
        return f"{where}:{key} {_escape(self.message)}"


class OptionError(ConfigError):
    """Invalid value given outside the file: a command-line option or an API argument.

    ``source`` (and ``file``, for code that reads ConfigError fields) is the option's name,
    e.g. ``--duration``; ``str(error)`` is ``--duration: message``.
    """

    def __init__(self, option: str, message: str) -> None:
        self.option = option
        super().__init__(option, None, "", message)

    def __str__(self) -> str:
        return f"{_escape(self.option)}: {_escape(self.message)}"


@dataclass(frozen=True)
class Gains:
    """Controller gains of (9)/(17) and the sampling period T of (7); None = not given."""

    alpha: float | None = None
    beta: float | None = None
    T: float | None = None

    def complete(self) -> bool:
        return None not in (self.alpha, self.beta, self.T)


@dataclass(frozen=True)
class Delay:
    """Delay bound in samples: (d - 1) T < delay <= d T with d in [min, max] (17).

    ``seconds`` is set when the file gave the bound in seconds (``min_s``, ``max_s``, exact
    decimals): ``min`` and ``max`` are then derived at the fleet's T by `Delay.from_seconds`,
    and derived again whenever T changes (`FleetConfig.with_gains`).

    ``max_increase`` (the age model, `auvform.agemodel`): a time-varying delay grows by at most
    this many samples per sample, d(k+1) ≤ d(k) + max_increase, and may drop freely; a rate, so
    the same in seconds per second. None is the paper's arbitrary model (any jump).
    """

    min: int
    max: int
    varying: bool = True
    seconds: tuple[Fraction, Fraction] | None = None
    max_increase: int | None = None

    @property
    def age(self) -> int | None:
        """``max_increase`` where it constrains the delay sequences (varying, and below
        max − min), else None: the arbitrary model, or a constant delay."""
        m = self.max_increase
        return m if m is not None and self.varying and m < self.max - self.min else None

    @property
    def model(self) -> str:
        """The delay model decided: ``constant``, ``arbitrary`` or ``age, max increase m``."""
        if not self.varying or self.max == self.min:
            return "constant"
        return "arbitrary" if self.age is None else f"age, max increase {self.age}"

    @property
    def values(self) -> tuple[int, ...]:
        return tuple(range(self.min, self.max + 1))

    @classmethod
    def from_seconds(
        cls,
        min_s: Fraction,
        max_s: Fraction,
        T: float | Fraction,
        varying: bool = True,
        max_increase: int | None = None,
    ) -> Delay:
        """The sample range covering every delay in [min_s, max_s] seconds at period T.

        A delay of τ seconds reaches a controller sampled every T seconds after ⌊τ/T⌋ or ⌈τ/T⌉
        samples, depending on where τ falls between two sampling instants (both happen when
        τ/T is not an integer). So the samples that can occur are exactly
        d_min = ⌊min_s/T⌋ … d_max = ⌈max_s/T⌉: certifying that range covers every delay in
        [min_s, max_s] whatever the phase of the sampling clock (conservative: each bound is
        rounded outwards), and a witness inside it is a delay the vehicles can meet. Computed
        with fractions from the decimals (0.3 / 0.1 is 3, not 2.9999…); a float T is taken
        as the shortest decimal that reads as it (`exact_decimal`). See README "Delay in
        seconds".
        """
        t = exact_decimal(T)
        if not t > 0:
            raise ValueError("T must be positive")
        lo = math.floor(min_s / t)
        hi = math.ceil(max_s / t)
        return cls(lo, hi, varying, (min_s, max_s), max_increase)

    def describe(self, T: float | None) -> str:
        """``delay 0.2–0.8 s = 1..4 samples at T = 0.2 s`` (seconds given), else the samples."""
        if self.seconds is None:
            return f"delay {self.min}..{self.max} samples"
        lo, hi = (_decimal_text(x) for x in self.seconds)
        span = f"{lo} s" if lo == hi else f"{lo}–{hi} s"
        at = f" at T = {T:g} s" if T is not None else ""
        return f"delay {span} = {self.min}..{self.max} samples{at}"


def _decimal_text(x: Fraction) -> str:
    """A fraction of a decimal as its shortest decimal text (1/5 → 0.2)."""
    return f"{float(x):g}" if Fraction(f"{float(x):g}") == x else repr(float(x))


@dataclass(frozen=True)
class Switching:
    """Alterable topology: the minimum number of samples between topology changes."""

    dwell: int | None = None


@dataclass(frozen=True)
class SimulationSpec:
    """What to simulate (the file's ``simulation`` section plus CLI overrides), validated.

    Build it with `simulation_spec` (or `auvform.simulate.spec_from_fleet`), which checks every
    value and the resource limits; constructing it directly checks nothing.
    """

    path: str = "paper-2d"
    offsets: tuple[tuple[float, ...], ...] | None = None
    rotate_offsets: bool = False
    frame: str = "earth"  # "leader": offsets in the leader's path frame (simulate.prepare)
    seed: int = 0
    duration: float | None = None
    delay_schedule: str | tuple[int, ...] = "random"
    topology_schedule: str | tuple[tuple[str, int], ...] = "random"
    initial: tuple[tuple[float, ...], ...] | None = None
    runs: int = 1
    speed: float = 1.0
    waypoints: tuple[tuple[float, ...], ...] | None = None
    tolerance: float | None = None  # metres; default 2 % of the run's initial error
    witness: tuple[Any, ...] | None = None  # sequence for the "witness" schedules


@dataclass(frozen=True, eq=False)
class FleetConfig:
    """A validated fleet file.

    ``lines`` maps key paths (``"gains"``, ``"topologies[1]"``, ``"delay"``) to the line they
    start on and ``columns`` to their column, so reports can point at the key concerned.
    ``sources`` maps the key paths whose value was replaced after loading (`with_gains`,
    `with_delay`) to the option that gave it, so errors about them name the option.
    """

    path: str
    name: str
    followers: int
    topologies: tuple[Topology, ...]
    gains: Gains = field(default_factory=Gains)
    delay: Delay | None = None
    switching: Switching | None = None
    simulation: Mapping[str, Any] | None = None
    # the vehicle run a gate requires (`_Validator.vehicle`)
    vehicle: Mapping[str, Any] | None = None
    lines: Mapping[str, int] = field(default_factory=dict)
    columns: Mapping[str, int] = field(default_factory=dict)
    sources: Mapping[str, str] = field(default_factory=dict)
    # a large fleet (followers > MAX_FOLLOWERS, graphs in edges_file): its topologies, sparse;
    # ``topologies`` is then empty and only the commands of auvform.large take it
    sparse: tuple[SparseTopology, ...] = ()

    def line_of(self, key: str) -> int | None:
        return self.lines.get(key)

    def position_of(self, key: str) -> tuple[int | None, int | None]:
        """(line, column) of ``key``, or of its nearest enclosing key that has one."""
        while key:
            if key in self.lines:
                return self.lines[key], self.columns.get(key)
            key = _parent(key)
        return None, None

    def error(self, key: str, message: str) -> ConfigError:
        """An error about ``key``: at its position in the file, or naming the option that set it."""
        k = key
        while k:
            if k in self.sources:
                return OptionError(self.sources[k], message)
            k = _parent(k)
        line, column = self.position_of(key)
        return ConfigError(self.path, line, key, message, column)

    def with_gains(
        self,
        alpha: float | None = None,
        beta: float | None = None,
        T: float | None = None,
        *,
        sources: Mapping[str, str] | None = None,
    ) -> FleetConfig:
        """Return a copy with overrides applied (None keeps the file's value).

        The values go through the file's rules (`validate_gain_option`) and the copy through the
        loader's whole-fleet checks; the simulation's size at the new T is checked when a
        simulation is specified (`simulation_spec`, naming the option). Errors are
        `OptionError` naming ``sources[name]`` (default ``--alpha``, ``--beta``, ``--T``).
        """
        given = {"alpha": alpha, "beta": beta, "T": T}
        flags = {"alpha": "--alpha", "beta": "--beta", "T": "--T", **(sources or {})}
        checked = {
            k: validate_gain_option(flags[k], v) if v is not None else None
            for k, v in given.items()
        }
        g = self.gains
        new = replace(
            self,
            gains=Gains(
                checked["alpha"] if checked["alpha"] is not None else g.alpha,
                checked["beta"] if checked["beta"] is not None else g.beta,
                checked["T"] if checked["T"] is not None else g.T,
            ),
            sources={
                **self.sources,
                **{f"gains.{k}": flags[k] for k, v in checked.items() if v is not None},
            },
        )
        if checked["T"] is not None and self.delay is not None and self.delay.seconds:
            # a delay given in seconds is a different sample range at another T
            delay = _delay_at(self.delay, checked["T"], flags["T"])
            new = replace(new, delay=delay, sources={**new.sources, "delay": flags["T"]})
        _check_fleet(new, simulation=False)
        return new

    def with_delay(self, delay: Delay | None, *, source: str = "--delay") -> FleetConfig:
        """Return a copy with another delay bound (None: no delay), checked as the loader does.

        Errors (bad bound, lifted dimension over `MAX_LIFTED`) are `OptionError` naming ``source``.
        """
        if delay is not None:
            if not isinstance(delay, Delay):
                raise OptionError(source, f"expected a Delay, got {type(delay).__name__}")
            lo = _rule_integer(delay.min, 0, MAX_DELAY)
            hi = _rule_integer(delay.max, 0, MAX_DELAY)
            problem = lo[1] or hi[1]
            if problem:
                raise OptionError(source, problem)
            if not isinstance(delay.varying, bool):
                raise OptionError(source, "varying must be true or false")
            if delay.max_increase is not None:
                problem = _rule_integer(delay.max_increase, 1, MAX_DELAY)[1]
                if problem:
                    raise OptionError(source, f"max_increase {problem}")
            if delay.min > delay.max:
                raise OptionError(source, f"min ({delay.min}) is greater than max ({delay.max})")
            if delay.seconds is not None:
                if self.gains.T is None:
                    raise OptionError(source, "a delay in seconds needs the fleet's T")
                delay = _delay_at(delay, self.gains.T, source)
        new = replace(self, delay=delay, sources={**self.sources, "delay": source})
        _check_fleet(new, simulation=False)
        return new


def _delay_at(delay: Delay, T: float, source: str) -> Delay:
    """A delay given in seconds, as samples at period ``T`` (`Delay.from_seconds`); more than
    `MAX_DELAY` samples is an `OptionError` naming ``source`` (the option that changed T)."""
    assert delay.seconds is not None
    d = Delay.from_seconds(*delay.seconds, T, delay.varying, delay.max_increase)
    if d.max > MAX_DELAY:
        raise OptionError(
            source,
            f"at T = {T:g} s the {d.describe(None)} (at most {MAX_DELAY} samples): "
            "use a larger T or give the delay in samples",
        )
    return d


def _parent(key: str) -> str:
    return re.sub(r"(\.[^.\[]*|\[\d+\])$", "", key) if ("." in key or "[" in key) else ""


# --------------------------------------------------------------------------- rules
#
# Each rule returns (value, None) or (None, message); the file's validator and the option
# checks wrap the message in a ConfigError at a line or an OptionError naming the option, so a
# value is judged by the same code wherever it comes from.


def _did_you_mean(value: Any, known: Sequence[str]) -> str:
    """'; did you mean 'x'?' for the closest known name, or the list of known names."""
    close = difflib.get_close_matches(value, known, n=1) if isinstance(value, str) else []
    if close:
        return f"; did you mean '{close[0]}'?"
    return f" (known: {', '.join(known)})"


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, (int, float)):
        return f"a number ({value:g})" if abs(value) < 1e30 else "a number"
    if isinstance(value, str):
        return f"a string ({value[:30]!r})"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _rule_integer(
    value: Any, lo: int | None = None, hi: int | None = None
) -> tuple[Any, str | None]:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None, f"expected an integer, got {_kind(value)}"
    if isinstance(value, numbers.Integral):
        value = int(value)
    else:
        x = float(value)
        if not (math.isfinite(x) and x.is_integer()):
            return None, f"expected an integer, got {value!r}"
        value = int(x)
    if lo is not None and value < lo:
        return None, f"must be at least {lo}, got {value}"
    if hi is not None and value > hi:
        return None, f"must be at most {hi}, got {value}"
    return value, None


def _rule_number(
    value: Any, positive: bool = False, hi: float = math.inf, lo: float = -math.inf
) -> tuple[Any, str | None]:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None, f"expected a number, got {_kind(value)}"
    try:
        x = float(value)
    except OverflowError:
        return None, "number too large"
    if not math.isfinite(x):
        return None, f"must be finite, got {x}"
    if positive and x <= 0:
        return None, f"must be positive, got {x:.12g}"
    if x > hi:
        return None, f"must be at most {hi:g}, got {x:.12g}"
    if x < lo:
        return None, f"must be at least {lo:g}, got {x:.12g}"
    return x, None


def _quoted(result: tuple[Any, str | None], value: Any) -> tuple[Any, str | None]:
    """A rule's result, with a hint when the file quoted a number (``alpha: "0.25"`` is text)."""
    got, problem = result
    if problem and isinstance(value, str) and _FLOAT.match(value.strip()):
        problem += ": a quoted number is text in YAML; remove the quotes"
    return got, problem


def _rule_name(value: Any) -> tuple[Any, str | None]:
    from auvform.report.escape import is_clean

    if not isinstance(value, str) or not value:
        return None, f"expected a non-empty string, got {_kind(value)}"
    if len(value) > MAX_NAME:
        return None, f"names are at most {MAX_NAME} characters, got {len(value)}"
    if not is_clean(value) or value != value.strip():
        return None, (
            f"names must be printable text without control characters or surrounding "
            f"spaces, got {value!r}"
        )
    return value, None


_GAIN_CAPS = {"alpha": MAX_GAIN, "beta": MAX_GAIN, "T": MAX_PERIOD}


def _option_rule(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Call a rule of `auvform.options` (the one source of the option rules) and give its
    error as this module's `OptionError` (a `ConfigError`), same flag, same words."""
    from auvform import options

    try:
        return fn(*args, **kwargs)
    except options.OptionError as exc:
        raise OptionError(exc.flag, exc.message) from None


def validate_gain_option(option: str, value: Any) -> float:
    """Check a gain or period given as ``option`` (``--alpha``, ``--beta``, ``--T``).

    The rule is `auvform.options.parse_gain` (the CLI's, the file's bounds): a finite number
    in (0, MAX_GAIN] (α, β) or (0, MAX_PERIOD] (T). Returns it as a float.

    Raises
    ------
    OptionError
        Naming ``option``; also for a value that is not a number (a text, a boolean).
    """
    from auvform.options import parse_gain

    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise OptionError(option, f"expected a number, got {_kind(value)}")
    x = _option_rule(parse_gain, float(value), option)
    return float(x)


def validate_delay_option(option: str, text: str, varying: bool | None = None) -> Delay | None:
    """Parse a delay bound given as ``MIN:MAX`` (or ``D``, or ``none``) by ``option``.

    The rule is `auvform.options.parse_delay_range`, the file's ``delay`` section's (0 ≤ MIN ≤
    MAX ≤ MAX_DELAY). Whether it fits a fleet (the lifted dimension, `MAX_LIFTED`) is checked by
    `FleetConfig.with_delay`.
    """
    from auvform.options import parse_delay_range

    got = _option_rule(parse_delay_range, text, MAX_DELAY, option)
    if got is None:
        return None
    return Delay(got[0], got[1], True if varying is None else bool(varying))


# the simulation keys and the options that override them
_SIMULATION_KEYS = (
    "path",
    "offsets",
    "seed",
    "duration",
    "delay_schedule",
    "topology_schedule",
    "speed",
    "waypoints",
    "initial",
    "rotate_offsets",
    "frame",
    "runs",
    "tolerance",
    "witness",
    # disturbances of the REMUS 100 runs (auvform.plants.guidance.Disturbances)
    "current",
    "current_walk",
    "current_tau",
    "current_max",
    "current_vertical",
    "packet_loss",
)
_DISTURBANCE_KEYS = (
    "current",
    "current_walk",
    "current_tau",
    "current_max",
    "current_vertical",
    "packet_loss",
)
FRAMES = ("earth", "leader")
"""Frames of the formation offsets: fixed in the earth frame, or in the leader's path frame."""
MAX_CURRENT_TAU = 1e6
"""Longest correlation time of the Gauss–Markov current, in seconds."""
MAX_CURRENT = 5.0
"""Largest ocean-current component, in m/s."""
_OPTION_OF = {
    "path": "--path",
    "duration": "--duration",
    "seed": "--seed",
    "runs": "--runs",
    "tolerance": "--tolerance",
    "delay_schedule": "--delay-schedule",
    "topology_schedule": "--topology-schedule",
    "speed": "--speed",
    "rotate_offsets": "--rotate-offsets",
    "offsets": "--offsets",
    "initial": "--initial",
    "waypoints": "--waypoints",
    "witness": "the witness",
}
_KEY_OF = {v: k for k, v in _OPTION_OF.items()}
_CONSTANT = re.compile(r"constant:(-?\d{1,12})")
_DELAY_NAMES = ("random", "constant", "max", "witness")


class _SimError(Exception):
    """A simulation value is wrong: the message and the sub-key (``offsets[2]``) concerned."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key
        self.message = message


def _sim_number(key: str, v: Any, positive: bool = True, cap: float = math.inf) -> float:
    x, problem = _rule_number(v, positive=positive, hi=cap, lo=-cap if not positive else -math.inf)
    if problem:
        raise _SimError(key, problem)
    return float(x)


def _sim_int(key: str, v: Any, lo: int, hi: int) -> int:
    if isinstance(v, float) and v.is_integer() and math.isfinite(v):
        v = int(v)
    if isinstance(v, bool) or not isinstance(v, int):
        raise _SimError(key, f"expected an integer, got {_kind(v)}")
    if not lo <= v <= hi:
        raise _SimError(key, f"must be in {lo}..{hi}, got {v}")
    return v


def _sim_points(
    key: str, v: Any, count: int | None, least: int = 0
) -> tuple[tuple[float, ...], ...]:
    if not isinstance(v, (list, tuple)):
        raise _SimError(key, f"expected a list of points, got {_kind(v)}")
    if count is not None and len(v) != count:
        raise _SimError(key, f"expected {count} points (one per follower), got {len(v)}")
    if len(v) < least:
        raise _SimError(key, f"expected at least {least} points, got {len(v)}")
    out = []
    for i, p in enumerate(v):
        if not isinstance(p, (list, tuple)) or not 2 <= len(p) <= 3:
            raise _SimError(f"{key}[{i}]", "expected [x, y] or [x, y, z]")
        out.append(
            tuple(
                _sim_number(f"{key}[{i}][{j}]", x, positive=False, cap=MAX_COORDINATE)
                for j, x in enumerate(p)
            )
        )
    return tuple(out)


def _sim_delay_schedule(key: str, ds: Any) -> str | tuple[int, ...]:
    if isinstance(ds, str):
        if ds in _DELAY_NAMES:
            return ds
        m = _CONSTANT.fullmatch(ds)
        if m:
            _sim_int(key, int(m.group(1)), 0, MAX_DELAY)
            return f"constant:{int(m.group(1))}"
        raise _SimError(
            key,
            f"unknown schedule {ds!r} (random, constant, constant:D with D in 0..{MAX_DELAY}, "
            "max, witness, or a list of delays)",
        )
    if isinstance(ds, (list, tuple)) and ds:
        if len(ds) > MAX_SCHEDULE:
            raise _SimError(key, f"at most {MAX_SCHEDULE} delays, got {len(ds)}")
        return tuple(_sim_int(f"{key}[{i}]", d, 0, MAX_DELAY) for i, d in enumerate(ds))
    raise _SimError(key, f"expected a schedule name or a non-empty list of delays, got {_kind(ds)}")


def _sim_topology_schedule(
    key: str, ts: Any, names: Sequence[str] | None
) -> str | tuple[tuple[str, int], ...]:
    if isinstance(ts, str):
        if ts in ("random", "witness"):
            return ts
        raise _SimError(key, f"expected random, witness or a list of [name, samples], got {ts!r}")
    if not (isinstance(ts, (list, tuple)) and ts):
        raise _SimError(key, f"expected a schedule name or a non-empty list, got {_kind(ts)}")
    items = []
    total = 0
    for i, it in enumerate(ts):
        k = f"{key}[{i}]"
        if not (isinstance(it, (list, tuple)) and len(it) == 2):
            raise _SimError(k, "expected [topology name, samples]")
        name, samples = it
        if not isinstance(name, str) or (names is not None and name not in names):
            known = _did_you_mean(name, names) if names is not None else ""
            raise _SimError(k, f"unknown topology {name!r}{known}")
        s = _sim_int(k, samples, 1, MAX_SCHEDULE)
        total += s
        if total > MAX_SCHEDULE:
            raise _SimError(key, f"the schedule is longer than {MAX_SCHEDULE} samples")
        items.append((name, s))
    return tuple(items)


def _sim_witness(key: str, w: Any, names: Sequence[str] | None) -> tuple[Any, ...]:
    if not (isinstance(w, (list, tuple)) and w):
        raise _SimError(
            key,
            f"expected a non-empty list (delays, topology names or "
            f"{{delay, topology}} mappings), got {_kind(w)}",
        )
    if len(w) > MAX_SCHEDULE:
        raise _SimError(key, f"at most {MAX_SCHEDULE} entries, got {len(w)}")
    out: list[Any] = []
    for i, e in enumerate(w):
        k = f"{key}[{i}]"
        if isinstance(e, str):
            if names is not None and e not in names:
                raise _SimError(k, f"unknown topology {e!r} (known: {', '.join(names)})")
            out.append(e)
        elif isinstance(e, dict):
            extra = set(e) - {"delay", "topology"}
            if extra or not e:
                raise _SimError(
                    k, "a witness entry is a delay, a topology name or {delay: D, topology: NAME}"
                )
            entry: dict[str, Any] = {}
            if "delay" in e:
                entry["delay"] = _sim_int(f"{k}.delay", e["delay"], 0, MAX_DELAY)
            if "topology" in e:
                t = e["topology"]
                if not isinstance(t, str) or (names is not None and t not in names):
                    raise _SimError(f"{k}.topology", f"unknown topology {t!r}")
                entry["topology"] = t
            out.append(entry)
        else:
            out.append(_sim_int(k, e, 0, MAX_DELAY))
    return tuple(out)


def validate_simulation_option(option: str, value: Any) -> Any:
    """Check one simulation option the way the file's ``simulation`` section is checked.

    ``option`` is the flag (``--runs``, ``--duration``, ``--seed``, ``--tolerance``, ``--path``,
    ``--speed``, ``--delay-schedule``, ``--topology-schedule``) or the section's key name.
    Returns the value as the simulation uses it (``--delay-schedule 3,4`` → ``(3, 4)``,
    ``--topology-schedule a:5,b:5`` → ``(("a", 5), ("b", 5))``). Checks that need the fleet
    (topology names, the number of steps, memory) are made by `simulation_spec`.

    Raises
    ------
    OptionError
        Naming ``option``.
    """
    from auvform import options

    key = _KEY_OF.get(option, option.lstrip("-").replace("-", "_"))
    if key not in _SIMULATION_KEYS:
        raise OptionError(option, f"not a simulation option (known: {', '.join(_OPTION_OF)})")
    flag = _OPTION_OF.get(key)
    schedule = key in ("delay_schedule", "topology_schedule")
    if flag is not None and (isinstance(value, str) or not schedule):
        # the CLI's rule (auvform.options), which is also the file's
        try:
            return options.parse_simulation_option(flag, value, None, PATHS)
        except options.OptionError as exc:
            raise OptionError(option, exc.message) from None
        except KeyError:
            pass  # a key with no command-line rule: the file's rule below
    try:
        return _simulation_value(key, key, value, None, None)
    except _SimError as e:
        raise OptionError(option, e.message) from None


def _simulation_value(
    key: str, label: str, v: Any, n: int | None, names: Sequence[str] | None
) -> Any:
    """The rule of one simulation key; ``label`` is the key path used in messages."""
    if key == "path":
        if v not in PATHS:
            raise _SimError(label, f"unknown path {v!r}{_did_you_mean(v, PATHS)}")
        return v
    if key in ("offsets", "initial"):
        return _sim_points(label, v, n)
    if key == "waypoints":
        return _sim_points(label, v, None, least=2)
    if key == "duration":
        return _sim_number(label, v)
    if key == "speed":
        return _sim_number(label, v, cap=MAX_SPEED)
    if key == "tolerance":
        return _sim_number(label, v)
    if key == "seed":
        return _sim_int(label, v, 0, MAX_SEED)
    if key == "runs":
        return _sim_int(label, v, 1, MAX_RUNS)
    if key in ("rotate_offsets", "current_vertical"):
        if not isinstance(v, bool):
            raise _SimError(label, f"expected true or false, got {_kind(v)}")
        return v
    if key == "frame":
        if v not in FRAMES:
            raise _SimError(label, f"expected earth or leader, got {v!r}")
        return v
    if key == "delay_schedule":
        return _sim_delay_schedule(label, v)
    if key == "topology_schedule":
        return _sim_topology_schedule(label, v, names)
    if key == "witness":
        return _sim_witness(label, v, names)
    if key == "current":
        if not isinstance(v, (list, tuple)) or not 2 <= len(v) <= 3:
            raise _SimError(label, f"expected a list of 2 or 3 numbers (m/s), got {_kind(v)}")
        return tuple(
            _sim_number(f"{label}[{i}]", x, positive=False, cap=MAX_CURRENT)
            for i, x in enumerate(v)
        )
    if key == "current_walk":
        return _sim_unit_interval(label, v, closed=True)
    if key == "current_tau":
        return _sim_number(label, v, cap=MAX_CURRENT_TAU)
    if key == "current_max":
        return _sim_number(label, v, cap=MAX_CURRENT)
    if key == "packet_loss":
        return _sim_unit_interval(label, v, closed=False)
    raise _SimError(label, "unknown key")  # pragma: no cover


def _sim_unit_interval(label: str, v: Any, closed: bool) -> float:
    """A number in [0, 1] (``closed``) or [0, 1)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _SimError(label, f"expected a number, got {_kind(v)}")
    if not (0.0 <= v <= 1.0 if closed else 0.0 <= v < 1.0):
        raise _SimError(label, f"must be in [0, 1{']' if closed else ')'}, got {v}")
    return float(v)


# --------------------------------------------------------------------------- resource model


def simulation_bytes(
    followers: int,
    steps: int,
    runs: int,
    *,
    delay_max: int = 0,
    rotate_offsets: bool = False,
    topologies: int = 1,
) -> int:
    """Upper estimate of the resident memory of `auvform.simulate.simulate`, in bytes.

    Counted from the arrays the simulation keeps (float64 / int64, 8 bytes per entry), with
    K = steps, R = runs, n = followers, L = delay_max + 1, m = topologies, B = 3 R columns:

    * per (step, run): the error norms (kept, transposed and joined: 3 copies), the delay and
      topology schedules (2, plus a transient copy of the random delay draws): 6 K R;
    * per (step, follower), run 0 only: positions and velocities in five channels, errors and
      offsets over time: 40 K n;
    * rotating offsets: their increments for every run, 3 K n R;
    * per column, independent of K: the delay ring buffers and the 65-step history
      n (2 L + 65), the per-step products n (m + 4), the 64-step chunk of delay indices 384:
      B (n (2 L + 69 + m) + 384);
    * the leader path (25 K) and a fixed 64 MiB for the interpreter and libraries.

    Both halves of the runs advance at once in two threads, so every term is counted in full.
    tests/test_hostile_limits.py checks the estimate bounds the measured peak (tracemalloc);
    ``python bench/sim_limits.py`` prints the ratio.
    """
    K, R, n = int(steps) + 1, int(runs), int(followers)
    L, m = int(delay_max) + 1, max(1, int(topologies))
    per_step = 6 * R + 40 * n + 25 + (3 * n * R if rotate_offsets else 0)
    per_column = n * (2 * L + 69 + m) + 384
    return 8 * (K * per_step + 3 * R * per_column) + (64 << 20)


def simulation_work(followers: int, steps: int, runs: int, topologies: int = 1) -> int:
    """Work units of one simulation: K (R n c + 256), c = 1 + n/16, or 5 + m n/16 when switching.

    One unit is about the time of one follower-channel update of (7) and (17). A step costs 256
    units whatever its size (the Python loop's overhead); each (run, follower) costs 1 unit plus
    the neighbour product Σ_j a_ij (n/16 units), and with m > 1 topologies the m products and
    the gathers of each run's topology (5 + m n/16 units). ``python bench/sim_limits.py``
    measured 37–740 ns per unit on a loaded 2-core machine (the model over-counts large fleets).
    """
    n, m = int(followers), int(topologies)
    per_cell16 = 16 + n if m <= 1 else 80 + m * n
    return int(steps) * ((int(runs) * n * per_cell16) // 16 + 256)


def _default_path(fleet: FleetConfig) -> str:
    return "paper-2d" if fleet.delay is None else "paper-3d"


def simulation_spec(
    fleet: FleetConfig, overrides: Mapping[str, Any] | None = None
) -> SimulationSpec:
    """Validate ``fleet``'s simulation section with ``overrides`` applied, and its size.

    ``overrides`` maps section keys (``runs``, ``duration``, ``delay_schedule``, …) to values
    (None keeps the file's); errors about an overridden key are `OptionError` naming its flag
    (``--runs``), errors about the file's values are `ConfigError` at their line and column.
    With the sampling period known, the number of steps (`MAX_STEPS`), the estimated memory
    (`simulation_bytes`, `MAX_SIM_BYTES`) and work (`simulation_work`, `MAX_SIM_WORK`) are
    checked, naming the knob to turn.
    """
    sim = dict(fleet.simulation or {})
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    sim.update(given)

    def fail(key: str, message: str) -> ConfigError:
        top = re.split(r"[.\[]", key, maxsplit=1)[0]
        if top in given:
            return OptionError(_OPTION_OF.get(top, top), message)
        return fleet.error(f"simulation.{key}", message)

    n = fleet.followers
    names = [t.name for t in fleet.topologies]
    kw: dict[str, Any] = {}
    problems: list[ConfigError] = []  # each key on its own: every bad value in one run
    for key in _SIMULATION_KEYS:
        if key in sim:
            try:
                kw[key] = _simulation_value(key, key, sim[key], n, names)
            except _SimError as e:
                problems.append(fail(e.key, e.message))
    for key in sim:
        if key not in _SIMULATION_KEYS:
            problems.append(fail(key, f"unknown key (allowed: {', '.join(_SIMULATION_KEYS)})"))
    if problems:
        raise ConfigError.several(problems[:MAX_ERRORS], truncated=len(problems) > MAX_ERRORS)
    kw.setdefault("path", _default_path(fleet))
    if kw["path"] == "waypoints" and "waypoints" not in kw:
        raise fail("path", "path 'waypoints' needs simulation.waypoints (two points or more)")
    witness = kw.get("witness")
    if kw.get("delay_schedule") == "witness" and fleet.delay is not None:
        if not witness:
            raise fail("delay_schedule", "'witness' needs simulation.witness (a list of delays)")
        for i, w in enumerate(witness):
            if isinstance(w, str) or (isinstance(w, dict) and "delay" not in w):
                raise fail(f"witness[{i}]", "delay_schedule 'witness' needs a delay in every entry")
    if kw.get("topology_schedule") == "witness" and len(names) > 1:
        if not witness:
            raise fail("topology_schedule", "'witness' needs simulation.witness (topology names)")
        for i, w in enumerate(witness):
            if not (isinstance(w, str) or (isinstance(w, dict) and "topology" in w)):
                raise fail(
                    f"witness[{i}]", "topology_schedule 'witness' needs a topology in every entry"
                )
    for key in _DISTURBANCE_KEYS:  # validated above; the REMUS guidance reads them itself
        kw.pop(key, None)
    if "frame" in kw and "rotate_offsets" in kw:
        raise fail("frame", "give frame or rotate_offsets, not both (frame: leader rotates them)")
    if kw.get("frame") == "leader":
        kw["rotate_offsets"] = True  # the slots turn with the leader (and cost the same memory)
    spec = SimulationSpec(**kw)
    _check_size(fleet, spec, fail, given)
    return spec


def _schedule_delay_max(fleet: FleetConfig, spec: SimulationSpec) -> int:
    if fleet.delay is None:
        return 0
    ds = spec.delay_schedule
    d = fleet.delay.max
    if isinstance(ds, tuple):
        d = max(ds)
    elif ds.startswith("constant:"):
        d = int(ds.split(":", 1)[1])
    elif ds == "witness" and spec.witness:
        d = max(w["delay"] if isinstance(w, dict) else int(w) for w in spec.witness)
    return max(d, fleet.delay.max)


def _check_size(
    fleet: FleetConfig,
    spec: SimulationSpec,
    fail: Callable[[str, str], ConfigError],
    given: Mapping[str, Any],
) -> None:
    T = fleet.gains.T
    if T is None:
        return  # checked again once T is known (with_gains, or the simulate command)
    lp = leader_path(spec.path, speed=spec.speed, waypoints=spec.waypoints, duration=spec.duration)
    duration = lp.duration
    steps_f = duration / T if math.isfinite(duration) else math.inf

    def blame_time(message: str) -> ConfigError:
        if "duration" in (fleet.simulation or {}) or "duration" in given:
            return fail("duration", message + ": lower the duration or raise T")
        if "gains.T" in fleet.sources:
            return fleet.error("gains.T", message + ": raise T or set simulation.duration")
        if spec.path == "waypoints" and "waypoints" not in given:
            return fail("waypoints", message + ": shorten the waypoints, raise the speed or T")
        return fleet.error("gains.T", message + ": raise T or set simulation.duration")

    if not steps_f <= MAX_STEPS:
        raise blame_time(
            f"{duration:g} s at T = {T:g} s is {steps_f:.3g} steps (at most {MAX_STEPS})"
        )
    K = max(1, round(steps_f))
    n, R = fleet.followers, spec.runs
    d = _schedule_delay_max(fleet, spec)
    m = len(fleet.topologies)
    size = simulation_bytes(n, K, R, delay_max=d, rotate_offsets=spec.rotate_offsets, topologies=m)
    work = simulation_work(n, K, R, m)
    for what, value, cap, unit in (
        ("memory", size, MAX_SIM_BYTES, "bytes"),
        ("work", work, MAX_SIM_WORK, "units"),
    ):
        if value <= cap:
            continue
        message = (
            f"the simulation ({K} steps × {R} runs × {n} followers) needs an estimated "
            f"{value:.3g} {unit} of {what} (at most {cap:.3g})"
        )
        one = (
            simulation_bytes(n, K, 1, delay_max=d, rotate_offsets=spec.rotate_offsets, topologies=m)
            if what == "memory"
            else simulation_work(n, K, 1, m)
        )
        if R > 1 and one <= cap:
            raise fail("runs", message + ": lower the number of runs")
        raise blame_time(message)


def _check_fleet(fleet: FleetConfig, simulation: bool = True) -> None:
    """The checks that span sections, run on every fleet the loader or a with_* method builds.

    ``simulation=False`` (the with_* copies) leaves out the simulation section: its size under
    a new period or delay is a property of a simulation request, checked when one is made
    (`simulation_spec`, which names the option). A sweep over T must not fail because the
    file's simulation would be long at one of its points.
    """
    n = fleet.followers
    if fleet.sparse:  # auvform.large says what it cannot decide (delay); no dense simulation
        return
    if fleet.delay is not None and 2 * n * (fleet.delay.max + 1) > MAX_LIFTED:
        raise fleet.error(
            "delay.max",
            f"with {n} followers the lifted delay loop would have dimension "
            f"{2 * n * (fleet.delay.max + 1)} (at most {MAX_LIFTED}): lower delay.max",
        )
    if simulation and fleet.simulation is not None:
        simulation_spec(fleet)


# --------------------------------------------------------------------------- YAML layer

_INT = re.compile(r"^[-+]?[0-9]+$")
_FLOAT = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")
_INF = re.compile(r"^[-+]?\.(?:inf|Inf|INF)$")
_NAN = re.compile(r"^\.(?:nan|NaN|NAN)$")
_BOOL = {"true": True, "false": False, "yes": True, "no": False, "on": True, "off": False}
_NULL = {"", "~", "null", "Null", "NULL"}
_STD = "tag:yaml.org,2002:"
# markers the resolver gives to untagged nodes; any other tag on a node was written in the file
_PLAIN = "tag:auvform,2024:plain"
_QUOTED = "tag:auvform,2024:quoted"
_SEQ = "tag:auvform,2024:seq"
_MAP = "tag:auvform,2024:map"
_EXPLICIT = "!"


_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when available: 15× faster


class _Loader(_Base):  # type: ignore[valid-type, misc]
    """Safe loader whose resolver marks untagged nodes, so explicit tags can be refused.

    PyYAML calls ``resolve`` only for nodes without a tag (or with the non-specific ``!``,
    which libyaml reports as not implicit). libyaml also caps nesting at 1,000 levels, so deep
    nesting is a parse error, not a crash.
    """

    def resolve(self, kind: Any, value: Any, implicit: Any) -> str:
        if kind is yaml.ScalarNode:
            if implicit[0]:
                return _PLAIN
            return _QUOTED if implicit[1] else _EXPLICIT
        if not implicit:
            return _EXPLICIT
        return _SEQ if kind is yaml.SequenceNode else _MAP


def _tag_text(tag: str) -> str:
    return "!!" + tag[len(_STD) :] if tag.startswith(_STD) else tag


class _Reported:
    """The stand-in for a value whose problem is already recorded (`_Doc.reported`)."""

    def __repr__(self) -> str:
        return "<reported>"


REPORTED = _Reported()


class _Skip(Exception):
    """A check met a `REPORTED` value: its problem is told already; skip the check."""


class _Doc:
    """Walks a composed node graph into plain Python values, recording positions."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.lines: dict[str, int] = {}
        self.columns: dict[str, int] = {}
        self.texts: dict[str, str] = {}  # the text of each plain number, for exact decimals
        self.visited = 0
        self.errors: list[ConfigError] = []  # problems that do not stop the walk
        self.reported_keys: list[str] = []  # the keys of the values `reported` stands in for

    def error(self, node: yaml.Node, key: str, message: str) -> ConfigError:
        m = node.start_mark
        return ConfigError(self.file, m.line + 1, key, message, m.column + 1)

    def reported(self, node: yaml.Node, key: str, message: str) -> _Reported:
        """Record a bad number and stand in for it (`REPORTED`): the validator skips the checks
        that would read it, so it is reported once, beside the file's other problems."""
        self.errors.append(self.error(node, key, message))
        self.reported_keys.append(key)
        if len(self.errors) >= MAX_ERRORS:
            raise ConfigError.several(self.errors, truncated=True)
        return REPORTED

    def mark(self, key: str, node: yaml.Node) -> None:
        if key not in self.lines:
            self.lines[key] = node.start_mark.line + 1
            self.columns[key] = node.start_mark.column + 1

    def value(self, node: yaml.Node, key: str) -> Any:
        self.visited += 1
        if self.visited > MAX_NODES:
            raise self.error(
                node,
                key,
                f"document too large or alias expansion too deep (more than {MAX_NODES} nodes)",
            )
        self.mark(key, node)
        tag = node.tag or ""
        if tag not in (_PLAIN, _QUOTED, _SEQ, _MAP):
            raise self.error(
                node,
                key,
                f"explicit YAML tags are not allowed (got {_tag_text(tag)!r}): a fleet file "
                "holds plain values, lists and mappings only",
            )
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, key)
        if isinstance(node, yaml.SequenceNode):
            return [self.value(item, f"{key}[{i}]") for i, item in enumerate(node.value)]
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Any] = {}
            for knode, vnode in node.value:
                if not isinstance(knode, yaml.ScalarNode):
                    raise self.error(knode, key, "keys must be plain names, not lists or mappings")
                if knode.tag not in (_PLAIN, _QUOTED):
                    raise self.error(
                        knode,
                        key,
                        f"explicit YAML tags are not allowed (got {_tag_text(knode.tag)!r})",
                    )
                name = str(knode.value)
                child = f"{key}.{name}" if key else name
                if not name or name in out:  # recorded, and the value left out
                    self.errors.append(
                        self.error(
                            knode,
                            child,
                            f"duplicate key (first given on line {self.lines.get(child, '?')})"
                            if name
                            else "empty key",
                        )
                    )
                    if len(self.errors) >= MAX_ERRORS:
                        raise ConfigError.several(self.errors, truncated=True)
                    continue
                self.lines[child] = knode.start_mark.line + 1
                self.columns[child] = knode.start_mark.column + 1
                out[name] = self.value(vnode, child)
            return out
        raise self.error(node, key, "unsupported YAML node")  # pragma: no cover

    def scalar(self, node: yaml.ScalarNode, key: str) -> Any:
        text = node.value
        if node.tag == _QUOTED:
            return str(text)  # quoted or block: a string, never a number
        if text in _NULL:
            return None
        low = text.lower()
        if low in _BOOL:
            return _BOOL[low]
        if _INT.match(text):
            if len(text) > 30:
                return self.reported(node, key, "number too large")
            self.texts[key] = text
            return int(text)
        if _FLOAT.match(text) or _INF.match(text) or _NAN.match(text):
            if len(text) > 60:
                return self.reported(node, key, "number too long")
            if not exponent_in_range(text):
                return self.reported(node, key, f"exponent out of range (at most ±{MAX_EXPONENT})")
            problem = as_written(text) if _FLOAT.match(text) else None
            if problem:  # every number is used as written, or refused (`as_written`)
                return self.reported(node, key, problem)
            self.texts[key] = text
            if _NAN.match(text):
                return math.nan
            if _INF.match(text):
                return -math.inf if text.startswith("-") else math.inf
            return float(text)
        return str(text)


def _position(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of a character offset."""
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def _yaml_problem(text: str, exc: yaml.MarkedYAMLError) -> tuple[int | None, int | None, str]:
    """Translate a PyYAML/libyaml error into (line, column, message) a person can act on."""
    mark = exc.problem_mark or exc.context_mark
    problem = " ".join(str(exc.problem or exc.context or "invalid YAML").split())
    if mark is None:
        return None, None, f"invalid YAML: {problem}"
    line, col = mark.line + 1, mark.column + 1
    lines = text.splitlines()
    src = lines[mark.line] if 0 <= mark.line < len(lines) else ""
    ctx = exc.context_mark
    at = f"line {ctx.line + 1}, column {ctx.column + 1}" if ctx is not None else "above"
    # a tab in the indentation (or anywhere YAML cannot take it)
    if "tab" in problem or (0 <= mark.column < len(src) and src[mark.column] == "\t"):
        lead = len(src) - len(src.lstrip(" \t"))
        tab = src.find("\t", 0, lead) if "\t" in src[:lead] else mark.column
        return line, tab + 1, "tabs are not allowed for indentation; use spaces"
    if "\t" in src[: len(src) - len(src.lstrip(" \t"))]:
        return line, src.index("\t") + 1, "tabs are not allowed for indentation; use spaces"
    if problem.startswith("mapping values are not allowed"):
        return (
            line,
            col,
            (
                "invalid YAML: unexpected ':' (check this line's indentation against the line "
                "above, or quote a value that contains ': ')"
            ),
        )
    if problem.startswith("did not find expected key") or problem.startswith(
        "did not find expected '-' indicator"
    ):
        return (
            line,
            col,
            (
                "invalid YAML: bad indentation (this line is not aligned with the keys or "
                f"list items of the block that starts at {at})"
            ),
        )
    if problem.startswith("could not find expected ':'") and ctx is not None:
        return (
            ctx.line + 1,
            ctx.column + 1,
            ("invalid YAML: a key without ':' (or a line indented as if it continued a value)"),
        )
    if problem.startswith("did not find expected ',' or"):
        closer = "]" if "]" in problem else "}"
        return (
            line,
            col,
            f"invalid YAML: missing ',' or unclosed '{'[' if closer == ']' else '{'}' opened at {at}",
        )
    if "found unexpected end of stream" in problem and exc.context and "quoted" in exc.context:
        return line, col, f"invalid YAML: unclosed quote opened at {at}"
    if "cannot start any token" in problem and 0 <= mark.column < len(src):
        ch = src[mark.column]
        if ch in "@`":
            return line, col, f"invalid YAML: {ch!r} is reserved and cannot start a value; quote it"
        return line, col, f"invalid YAML: character {ch!r} cannot start a value; quote it"
    if problem.startswith("found undefined alias"):
        return line, col, "invalid YAML: alias (*name) used before any anchor (&name) defines it"
    return line, col, f"invalid YAML: {problem}"


def _compose(text: str, file: str) -> yaml.Node | None:
    # a cheap bound on the number of nodes before parsing anything: every scalar but the first
    # of a line is preceded by a separator
    if text.count(",") + text.count("\n") > 2 * MAX_NODES:
        raise ConfigError(file, None, "", f"too many values for a fleet file (over {MAX_NODES})")
    try:
        return yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        line, col, message = _yaml_problem(text, exc)
        raise ConfigError(file, line, "", message, col) from None
    except yaml.reader.ReaderError as exc:
        # a character YAML does not take anywhere (a control character). libyaml gives a byte
        # offset; the first occurrence of the character is the one it stopped at
        ch = exc.character if isinstance(exc.character, str) else chr(int(exc.character))
        at = text.find(ch)
        line, col = _position(text, at if at >= 0 else min(int(exc.position), len(text)))
        raise ConfigError(
            file,
            line,
            "",
            f"character {ch!r} is not allowed in YAML (write it as an escape in a double-quoted "
            "string)",
            col,
        ) from None
    except yaml.YAMLError as exc:
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise ConfigError(file, None, "", f"invalid YAML: {problem}") from None
    except RecursionError:
        raise ConfigError(file, None, "", "invalid YAML: nesting too deep") from None


# --------------------------------------------------------------------------- validation


_TOP_KEYS = (
    "version",
    "name",
    "followers",
    "topologies",
    "gains",
    "delay",
    "switching",
    "simulation",
    "vehicle",
)
VEHICLE_PLANTS = ("remus100",)
"""Plants a ``vehicle`` section may require (`auvform.certification.vehicle`)."""
VEHICLE_PARAMS = ("prestero", "prestero-neutral", "fossen")
"""Their parameter sets (`auvform.plants.remus_params`)."""


_GRAPH_KEYS = ("edges", "edges_file", "adjacency", "laplacian")


class _TooMany(Exception):
    """`MAX_ERRORS` problems found: the validation stops (not a ConfigError, so no guard of
    `_Validator.keep_going` swallows it)."""


class _Validator:
    """The checks of each section, collecting every independent problem of the file.

    A check that finds a problem raises a `ConfigError`; `keep_going` around an independent
    part (a key of a section, a topology, an edge) records it and goes on with the next part,
    so one run reports every mistake (up to `MAX_ERRORS`). What depends on a part that failed
    is not checked: a bad ``followers`` leaves the follower ids unchecked (they would all be
    wrong), a bad ``gains.T`` leaves a delay in seconds unchecked, and the checks spanning
    sections (`_check_fleet`) run only on a file otherwise valid. Each problem keeps its own
    position.
    """

    def __init__(self, doc: _Doc) -> None:
        self.doc = doc
        # edge files by resolved path: one read however many topologies name the file, and
        # their edges counted (with multiplicity) before any is read
        self.edge_files: dict[str, Any] = {}
        self.edges_announced = 0
        self.errors: list[ConfigError] = []
        self.typos: set[str] = set()  # keys suggested for an unknown key ("did you mean")
        for e in doc.errors:  # found while walking the YAML (duplicate keys)
            self.note(e)

    def note(self, error: ConfigError) -> None:
        """Record a problem; at `MAX_ERRORS` stop the validation (`_TooMany`)."""
        for e in error.errors:
            self.errors.append(e)
            if len(self.errors) >= MAX_ERRORS:
                raise _TooMany

    @contextlib.contextmanager
    def keep_going(self) -> Iterator[None]:
        """Run an independent check: its problem is recorded and the validation goes on (a
        value already reported by the YAML walk skips the check, `_Skip`)."""
        try:
            yield
        except ConfigError as exc:
            self.note(exc)
        except _Skip:
            pass

    def failed_since(self, count: int) -> bool:
        return len(self.errors) > count

    def collected(self, truncated: bool = False) -> ConfigError:
        """Every problem recorded, in the order of the file (this file's positions first, then
        those in edge files)."""
        here = self.doc.file

        def where(e: ConfigError) -> tuple[bool, int, int]:
            return (e.file != here, e.line or 0, e.column or 0)

        return ConfigError.several(sorted(self.errors, key=where), truncated)

    def run(self, data: Any, path: str) -> FleetConfig:
        """The validated fleet, or one `ConfigError` carrying every problem found."""
        try:
            fleet = self.fleet(data, path)
        except _TooMany:
            raise self.collected(truncated=True) from None
        except _Skip:
            fleet = None
        except ConfigError as exc:
            if not self.errors:
                raise
            self.note(exc)
            fleet = None
        if self.errors:
            raise self.collected()
        assert fleet is not None
        return fleet

    def position(self, key: str) -> tuple[int | None, int | None]:
        # the position of the key itself, or of its nearest parent that has one
        while key:
            if key in self.doc.lines:
                return self.doc.lines[key], self.doc.columns.get(key)
            key = _parent(key)
        return None, None

    def fail(self, key: str, message: str) -> ConfigError:
        line, col = self.position(key)
        return ConfigError(self.doc.file, line, key, message, col)

    def check(self, result: tuple[Any, str | None], key: str) -> Any:
        value, problem = result
        if problem:
            raise self.fail(key, problem)
        return value

    def mapping(self, value: Any, key: str, allowed: tuple[str, ...]) -> dict[str, Any]:
        """The mapping at ``key``; each unknown key is recorded as a problem and left out (the
        known keys are still checked)."""
        value = self.usable(value)
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {_kind(value)}")
        for k in value:
            if k not in allowed:
                close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.6)
                hint = f"did you mean '{close[0]}'?" if close else f"allowed: {', '.join(allowed)}"
                if close and close[0] not in value:
                    self.typos.add(f"{key}.{close[0]}" if key else close[0])
                self.note(self.fail(f"{key}.{k}" if key else k, f"unknown key; {hint}"))
        return {k: v for k, v in value.items() if k in allowed}

    def misspelt(self, section: str, keys: Sequence[str]) -> bool:
        """A misspelling of one of ``keys`` of ``section`` was reported (so their absence is
        not reported again)."""
        return any(f"{section}.{k}" in self.typos for k in keys)

    def missing(self, section: dict[str, Any], key: str) -> bool:
        """``key`` (a full key path) is absent from ``section`` and no misspelling of it was
        reported: a missing key, not the echo of a typo."""
        return key.rsplit(".", 1)[-1] not in section and key not in self.typos

    @staticmethod
    def usable(value: Any) -> Any:
        """``value``, or `_Skip` when it stands in for a problem already reported."""
        if value is REPORTED:
            raise _Skip
        return value

    def integer(self, value: Any, key: str, lo: int | None = None, hi: int | None = None) -> int:
        rule = _rule_integer(self.usable(value), lo, hi)
        return int(self.check(_quoted(rule, value), key))

    def positive(self, value: Any, key: str, hi: float = math.inf) -> float:
        rule = _rule_number(self.usable(value), positive=True, hi=hi)
        return float(self.check(_quoted(rule, value), key))

    def number(self, value: Any, key: str, lo: float = -math.inf, hi: float = math.inf) -> float:
        rule = _rule_number(self.usable(value), lo=lo, hi=hi)
        return float(self.check(_quoted(rule, value), key))

    def name(self, value: Any, key: str) -> str:
        return str(self.check(_rule_name(self.usable(value)), key))

    def boolean(self, value: Any, key: str) -> bool:
        value = self.usable(value)
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {_kind(value)}")
        return value

    def sequence(self, value: Any, key: str, length: int | None = None) -> list[Any]:
        value = self.usable(value)
        if not isinstance(value, list):
            raise self.fail(key, f"expected a list, got {_kind(value)}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} entries, got {len(value)}")
        return value

    def follower(self, value: Any, key: str, n: int) -> int:
        i = self.integer(value, key)
        if not 1 <= i <= n:
            raise self.fail(key, f"follower {i} does not exist (followers: {n})")
        return i

    def binary_matrix(self, value: Any, key: str, n: int) -> np.ndarray:
        rows = self.sequence(value, key, n)
        out = np.zeros((n, n))
        for i, row in enumerate(rows):
            with self.keep_going():
                row = self.sequence(row, f"{key}[{i}]", n)
                for j, v in enumerate(row):
                    k = f"{key}[{i}][{j}]"
                    with self.keep_going():
                        x = self.number(v, k)
                        if x not in (0.0, 1.0):
                            raise self.fail(k, f"entries must be 0 or 1, got {x:g}")
                        out[i, j] = x
        return out

    # ---------------------------------------------------------------- sections

    def fleet(self, data: Any, path: str) -> FleetConfig | None:
        """Every section checked; None when a problem was recorded (`run` raises them)."""
        top = self.mapping(data, "", _TOP_KEYS)
        for req in ("version", "followers", "topologies"):
            if self.missing(top, req):
                self.note(ConfigError(self.doc.file, 1, req, "required key missing", 1))
        with self.keep_going():
            if "version" in top:
                self.version(top["version"])
        name = Path(path).stem or "fleet"
        with self.keep_going():
            name = self.name(top.get("name", name), "name")
        tops: list[Any] | None = None
        with self.keep_going():
            if "topologies" in top:
                tops = self.sequence(top["topologies"], "topologies")
        n: int | None = None
        with self.keep_going():
            if "followers" in top:
                files = tops is None or (
                    bool(tops) and all(isinstance(t, dict) and "edges_file" in t for t in tops)
                )  # unknown topologies: no follower count refused for their sake
                cap = MAX_FOLLOWERS_SPARSE if files else MAX_FOLLOWERS
                n = self.integer(top["followers"], "followers", 1, cap)
        parsed = self.topologies(tops, n) if tops is not None and n is not None else None
        gains = Gains()
        with self.keep_going():
            if "gains" in top:
                gains = self.gains(top["gains"])
        g = top.get("gains")  # a delay in seconds needs gains.T: given but bad, it is not checked
        t_failed = "gains" in top and gains.T is None and (not isinstance(g, dict) or "T" in g)
        delay = None
        with self.keep_going():
            d = top.get("delay")
            in_seconds = isinstance(d, dict) and ("min_s" in d or "max_s" in d)
            if d is not None and not (t_failed and in_seconds):
                delay = self.delay(d, gains.T)
        switching = None
        with self.keep_going():
            if top.get("switching") is not None:
                switching = self.switching(top["switching"])
        simulation = top.get("simulation")
        with self.keep_going():
            if simulation is not None:
                simulation = self.mapping(simulation, "simulation", _SIMULATION_KEYS)
        vehicle = None
        with self.keep_going():
            if top.get("vehicle") is not None:
                vehicle = self.vehicle(top["vehicle"])
        if parsed is None or any(k.startswith("simulation") for k in self.doc.reported_keys):
            return None  # the checks spanning sections need the follower graph (and values)
        # a section that failed is left out of them (a bad gains.T or delay reads as none given:
        # the simulation's size and the lifted loop are then checked only as far as known)
        fleet = FleetConfig(
            path=path,
            name=name,
            followers=n,  # type: ignore[arg-type]  # parsed is None unless n is known
            topologies=tuple(t for t in parsed if isinstance(t, Topology)),
            gains=gains,
            delay=delay,
            switching=switching,
            simulation=simulation,
            vehicle=vehicle,
            lines=dict(self.doc.lines),
            columns=dict(self.doc.columns),
            sparse=tuple(t for t in parsed if not isinstance(t, Topology)),
        )
        with self.keep_going():
            _check_fleet(fleet)
        return None if self.errors else fleet

    def version(self, value: Any) -> None:
        if isinstance(value, float):  # 1.0 or 1e0: a version is an integer literal
            raise self.fail("version", f"expected the integer 1, got {value!r}")
        version = self.integer(value, "version")
        if version != 1:
            raise self.fail("version", f"unsupported version {version} (this auvform reads 1)")

    def topologies(self, tops: list[Any], n: int) -> list[Topology | SparseTopology] | None:
        """Each topology checked on its own; None when any had a problem."""
        if not tops:
            raise self.fail("topologies", "at least one topology is required")
        if len(tops) > MAX_TOPOLOGIES:
            raise self.fail("topologies", f"at most {MAX_TOPOLOGIES} topologies")
        before = len(self.errors)
        parsed: list[tuple[int, Topology | SparseTopology]] = []
        for i, t in enumerate(tops):
            with self.keep_going():
                one = self.topology(t, f"topologies[{i}]", n, i)
                if one is not None:
                    parsed.append((i, one))
        edges = sum(t.edges for _, t in parsed if not isinstance(t, Topology))
        if edges > MAX_EDGES:  # memory is linear in the edges of all topologies together
            raise self.fail("topologies", f"{edges} edges in all (at most {MAX_EDGES})")
        seen: dict[str, int] = {}
        for i, t in parsed:
            if not isinstance(t, Topology):
                continue
            if t.name in seen:
                self.note(
                    self.fail(
                        f"topologies[{i}].name",
                        f"duplicate topology name {t.name!r} (also topologies[{seen[t.name]}])",
                    )
                )
            else:
                seen[t.name] = i
        return None if self.failed_since(before) else [t for _, t in parsed]

    def topology(
        self, value: Any, key: str, n: int, index: int
    ) -> Topology | SparseTopology | None:
        """One topology (None when a problem was recorded in it)."""
        t = self.mapping(
            value,
            key,
            (
                "name",
                "leader",
                "leader_links",
                "leader_file",
                "edges",
                "edges_file",
                "adjacency",
                "laplacian",
            ),
        )
        before = len(self.errors)
        name = f"topology-{index + 1}"
        with self.keep_going():
            name = self.name(t.get("name", name), f"{key}.name")
        given = [k for k in ("leader", "leader_links", "leader_file") if k in t]
        if not given and self.misspelt(key, ("leader", "leader_links", "leader_file")):
            return None
        if len(given) != 1:
            raise self.fail(
                key,
                "give the leader links as exactly one of 'leader' (follower ids), "
                "'leader_links' (0/1 vector) or 'leader_file'"
                + (", not both" if len(given) > 1 else ""),
            )
        if not [k for k in _GRAPH_KEYS if k in t] and self.misspelt(key, _GRAPH_KEYS):
            return None
        if "edges_file" in t or "leader_file" in t or n > MAX_FOLLOWERS:
            found = self.file_topology(t, key, n, name)
            return None if self.failed_since(before) else found
        links = np.zeros(n)
        with self.keep_going():
            if "leader" in t:
                for i, v in enumerate(self.sequence(t["leader"], f"{key}.leader")):
                    with self.keep_going():
                        f = self.follower(v, f"{key}.leader[{i}]", n)
                        if links[f - 1]:
                            raise self.fail(f"{key}.leader[{i}]", f"follower {f} listed twice")
                        links[f - 1] = 1.0
            else:
                vec = self.sequence(t["leader_links"], f"{key}.leader_links", n)
                for i, v in enumerate(vec):
                    with self.keep_going():
                        x = self.number(v, f"{key}.leader_links[{i}]")
                        if x not in (0.0, 1.0):
                            raise self.fail(
                                f"{key}.leader_links[{i}]", f"must be 0 or 1, got {x:g}"
                            )
                        links[i] = x
        graph = [k for k in ("edges", "adjacency", "laplacian") if k in t]
        if len(graph) != 1:
            raise self.fail(
                key,
                "give the follower graph as exactly one of 'edges', 'adjacency', 'laplacian' "
                "or 'edges_file'" + (f" (got {', '.join(graph)})" if graph else ""),
            )
        adjacency = self.graph(t, graph[0], f"{key}.{graph[0]}", n)
        if self.failed_since(before):
            return None
        return Topology(name=name, leader_links=links, adjacency=adjacency)

    def graph(self, t: dict[str, Any], kind: str, gkey: str, n: int) -> np.ndarray:
        """The adjacency A of an inline follower graph (``edges``, ``adjacency`` or
        ``laplacian``), each edge or entry checked on its own."""
        if kind == "edges":
            adjacency = np.zeros((n, n))
            for e, pair in enumerate(self.sequence(t["edges"], gkey)):
                ekey = f"{gkey}[{e}]"
                with self.keep_going():
                    pair = self.sequence(pair, ekey)
                    if len(pair) != 2:
                        raise self.fail(
                            ekey, f"an edge is [receiver, sender], got {len(pair)} entries"
                        )
                    i = self.follower(pair[0], ekey, n)
                    j = self.follower(pair[1], ekey, n)
                    if i == j:
                        raise self.fail(ekey, f"self-loop: follower {i} cannot receive from itself")
                    if adjacency[i - 1, j - 1]:
                        raise self.fail(ekey, f"edge [{i}, {j}] listed twice")
                    adjacency[i - 1, j - 1] = 1.0
            return adjacency
        if kind == "adjacency":
            adjacency = self.binary_matrix(t["adjacency"], gkey, n)
            for i in range(n):
                if adjacency[i, i]:
                    self.note(
                        self.fail(
                            f"{gkey}[{i}][{i}]",
                            f"self-loop: follower {i + 1} cannot receive from itself",
                        )
                    )
            return adjacency
        rows = self.sequence(t["laplacian"], gkey, n)
        lap = np.zeros((n, n))
        for i, row in enumerate(rows):
            with self.keep_going():
                row = self.sequence(row, f"{gkey}[{i}]", n)
                for j, v in enumerate(row):
                    lap[i, j] = self.number(v, f"{gkey}[{i}][{j}]")
                    if i != j and lap[i, j] not in (0.0, -1.0):
                        raise self.fail(
                            f"{gkey}[{i}][{j}]",
                            f"off-diagonal entries must be 0 or -1 (L = D - A), got {lap[i, j]:g}",
                        )
                s = lap[i].sum()
                if s != 0.0:
                    raise self.fail(f"{gkey}[{i}]", f"row sums must be zero (L = D - A), got {s:g}")
        adjacency = -lap
        np.fill_diagonal(adjacency, 0.0)
        return adjacency

    def file_topology(
        self, t: dict[str, Any], key: str, n: int, name: str
    ) -> Topology | SparseTopology | None:
        """A topology with ``edges_file`` and/or ``leader_file`` (`auvform.edges`): a dense
        `Topology` up to `MAX_FOLLOWERS` followers, an `auvform.large.SparseTopology` above."""
        from auvform.edges import EdgeFileError, edge_count, read_edges, read_leader, resolve_beside

        def beside(k: str) -> Path:
            value = t[k]
            if not isinstance(value, str):
                raise self.fail(f"{key}.{k}", f"expected a file name, got {_kind(value)}")
            where = resolve_beside(self.doc.file, value)
            if isinstance(where, str):
                raise self.fail(f"{key}.{k}", where)
            return where

        def shown(p: Path) -> str:
            return p.as_posix()

        graph = [k for k in ("edges", "edges_file", "adjacency", "laplacian") if k in t]
        if graph != ["edges_file"] and (n > MAX_FOLLOWERS or len(graph) != 1):
            raise self.fail(
                key,
                "give the follower graph as exactly one of 'edges', 'adjacency', 'laplacian' "
                "or 'edges_file'"
                + (f" (got {', '.join(graph)})" if len(graph) != 1 else "")
                + (f"; above {MAX_FOLLOWERS} followers only 'edges_file'" if graph else ""),
            )
        try:
            if "leader_file" in t:
                p = beside("leader_file")
                leader = read_leader(p, n, shown(p))
            elif "leader" in t:
                ids = self.sequence(t["leader"], f"{key}.leader")
                links = np.zeros(n, dtype=bool)
                for i, v in enumerate(ids):
                    f = self.follower(v, f"{key}.leader[{i}]", n)
                    if links[f - 1]:
                        raise self.fail(f"{key}.leader[{i}]", f"follower {f} listed twice")
                    links[f - 1] = True
                leader = np.flatnonzero(links).astype(np.int32)
            else:
                vec = self.sequence(t["leader_links"], f"{key}.leader_links", n)
                for i, v in enumerate(vec):
                    if self.number(v, f"{key}.leader_links[{i}]") not in (0.0, 1.0):
                        raise self.fail(f"{key}.leader_links[{i}]", f"must be 0 or 1, got {v}")
                leader = np.flatnonzero(np.array(vec, dtype=float)).astype(np.int32)
            if "edges_file" in t:
                p = beside("edges_file")
                real = str(p.resolve())
                known = self.edge_files.get(real)  # the same file again: counted, read once
                if self.edges_announced > MAX_EDGES:  # told once, at the topology that passed it
                    raise _Skip
                self.edges_announced += edge_count(p, shown(p)) if known is None else known.size
                if self.edges_announced > MAX_EDGES:
                    raise self.fail(
                        f"{key}.edges_file",
                        f"the edge files of all topologies hold more than {MAX_EDGES} edges "
                        "together",
                    )
                if known is None:
                    known = self.edge_files[real] = read_edges(p, n, shown(p))
                edges = known
                ei, ej = edges.i, edges.j
        except EdgeFileError as exc:
            raise ConfigError(exc.file, exc.line, exc.key, exc.message) from None
        if "edges_file" not in t:  # a leader_file beside an inline graph (n <= MAX_FOLLOWERS)
            dense = self.topology(
                {k: v for k, v in t.items() if k != "leader_file"} | {"leader": [1]}, key, n, 0
            )
            if not isinstance(dense, Topology):  # its problems are recorded
                return None
            b = np.zeros(n)
            b[leader] = 1.0
            return Topology(name=name, leader_links=b, adjacency=dense.adjacency)
        if n <= MAX_FOLLOWERS:
            b = np.zeros(n)
            b[leader] = 1.0
            a = np.zeros((n, n))
            a[ei, ej] = 1.0
            return Topology(name=name, leader_links=b, adjacency=a)
        from auvform.large import SparseTopology

        return SparseTopology.from_arrays(name, n, leader, ei, ej)

    def gains(self, value: Any) -> Gains:
        g = self.mapping(value, "gains", ("alpha", "beta", "T"))
        out: dict[str, float | None] = {}
        for k in ("alpha", "beta", "T"):  # as written: numbers that a double cannot hold
            out[k] = None  # exactly were refused when read (`_Doc.scalar`)
            with self.keep_going():
                out[k] = self.positive(g[k], f"gains.{k}", _GAIN_CAPS[k]) if k in g else None
        return Gains(**out)

    def delay(self, value: Any, T: float | None) -> Delay:
        keys = ("min", "max", "varying", "min_s", "max_s", "max_increase")
        d = self.mapping(value, "delay", keys)
        if "min_s" in d or "max_s" in d:
            return self.delay_seconds(d, T)
        for req in ("min", "max"):
            if self.missing(d, f"delay.{req}"):
                raise self.fail("delay", f"'{req}' is required (samples), or min_s and max_s")
        lo = self.integer(d["min"], "delay.min", 0, MAX_DELAY)
        hi = self.integer(d["max"], "delay.max", 0, MAX_DELAY)
        if lo > hi:
            raise self.fail("delay.min", f"min ({lo}) is greater than max ({hi})")
        varying = self.boolean(d.get("varying", True), "delay.varying")
        return Delay(lo, hi, varying, max_increase=self.max_increase(d))

    def max_increase(self, d: dict[str, Any]) -> int | None:
        """``delay.max_increase``: samples per sample (seconds per second), at least 1."""
        if d.get("max_increase") is None:
            return None
        return self.integer(d["max_increase"], "delay.max_increase", 1, MAX_DELAY)

    def delay_seconds(self, d: dict[str, Any], T: float | None) -> Delay:
        """``delay: {min_s, max_s, varying}``: seconds, turned into samples at the file's T
        (`Delay.from_seconds`, exact decimals from the file's text)."""
        mixed = [k for k in ("min", "max") if k in d]
        if mixed:
            raise self.fail(
                f"delay.{mixed[0]}",
                "give the delay in samples (min, max) or in seconds (min_s, max_s), not both",
            )
        for req in ("min_s", "max_s"):
            if req not in d:
                raise self.fail("delay", f"'{req}' is required with a delay in seconds")
        secs = []
        for k in ("min_s", "max_s"):
            key = f"delay.{k}"
            x = self.number(d[k], key, lo=0.0, hi=MAX_DELAY * MAX_PERIOD)
            secs.append(exact_decimal(self.doc.texts.get(key, repr(x))))
        if secs[0] > secs[1]:
            raise self.fail(
                "delay.min_s", f"min_s ({d['min_s']}) is greater than max_s ({d['max_s']})"
            )
        varying = self.boolean(d.get("varying", True), "delay.varying")
        if T is None:
            raise self.fail(
                "delay.min_s",
                "a delay in seconds needs gains.T (the sampling period) to be turned into samples",
            )
        t = exact_decimal(self.doc.texts.get("gains.T", repr(T)))  # the period as written
        delay = Delay.from_seconds(secs[0], secs[1], t, varying, self.max_increase(d))
        if delay.max > MAX_DELAY:
            raise self.fail(
                "delay.max_s",
                f"{delay.describe(T)}: more than {MAX_DELAY} samples (use a larger T)",
            )
        return delay

    def vehicle(self, value: Any) -> dict[str, Any]:
        """``vehicle: {plant: remus100, params: SET, runs: N, tolerance: M}``: the vehicle run a
        gate requires; params default prestero-neutral, one run, the simulation's tolerance."""
        v = self.mapping(value, "vehicle", ("plant", "params", "runs", "tolerance"))
        if v.get("plant") not in VEHICLE_PLANTS:
            raise self.fail("vehicle.plant", f"expected one of {', '.join(VEHICLE_PLANTS)}")
        params = v.get("params", "prestero-neutral")
        if params not in VEHICLE_PARAMS:
            raise self.fail("vehicle.params", f"expected one of {', '.join(VEHICLE_PARAMS)}")
        out: dict[str, Any] = {"plant": v["plant"], "params": params, "runs": 1, "tolerance": None}
        if "runs" in v:
            out["runs"] = self.integer(v["runs"], "vehicle.runs", 1, MAX_RUNS)
        if "tolerance" in v:
            out["tolerance"] = self.positive(v["tolerance"], "vehicle.tolerance", hi=1e9)
        return out

    def switching(self, value: Any) -> Switching:
        s = self.mapping(value, "switching", ("dwell",))
        dwell = s.get("dwell")
        if dwell is not None:
            dwell = self.integer(dwell, "switching.dwell", 1, MAX_DWELL)
        return Switching(dwell)


# --------------------------------------------------------------------------- entry points


def loads(text: str | bytes, file: str = "<string>") -> FleetConfig:
    """Parse and validate a fleet document given as text (or UTF-8 bytes).

    Raises
    ------
    ConfigError
        With the file, line, column and key of the first problem found; its ``errors`` hold
        every independent problem of the file (up to `MAX_ERRORS`), each at its own position.
    """
    if isinstance(text, (bytes, bytearray, memoryview)):
        raw = bytes(text)
        if len(raw) > MAX_FILE_BYTES:
            raise ConfigError(file, None, "", f"file larger than {MAX_FILE_BYTES} bytes")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = raw[: exc.start].count(b"\n") + 1
            col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
            raise ConfigError(file, line, "", "not valid UTF-8 text", col) from None
    if not isinstance(text, str):
        raise TypeError(f"loads() takes str or bytes, not {type(text).__name__}")
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise ConfigError(file, None, "", f"file larger than {MAX_FILE_BYTES} bytes")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        line, col = _position(text, exc.start)
        raise ConfigError(
            file, line, "", "not valid Unicode text (a lone surrogate)", col
        ) from None
    if text.startswith("\ufeff"):
        text = text[1:]  # a UTF-8 byte-order mark
    if "\x00" in text:
        line, col = _position(text, text.index("\x00"))
        raise ConfigError(file, line, "", "binary data (NUL byte), not a YAML file", col)
    node = _compose(text, file)
    if node is None:
        raise ConfigError(file, 1, "", "empty file (expected a fleet mapping with 'version: 1')")
    doc = _Doc(file)
    try:
        data = doc.value(node, "")
    except RecursionError:
        raise ConfigError(file, None, "", "nesting too deep") from None
    if "!" in text:
        _no_tags(text, file, doc)
    if not isinstance(data, dict):
        raise ConfigError(file, 1, "", f"expected a mapping at the top level, got {_kind(data)}")
    return _Validator(doc).run(data, file)


def _no_tags(text: str, file: str, doc: _Doc) -> None:
    """Refuse the tags the resolver cannot see: libyaml reports a lone ``!`` on a plain scalar
    as untagged. The walk has refused every other tag already, with its key."""
    for token in yaml.scan(text, Loader=_Loader):
        if isinstance(token, yaml.TagToken):
            m = token.start_mark
            line, col = m.line + 1, m.column + 1
            # the key whose value starts here, for the message
            here = [k for k, ln in doc.lines.items() if ln == line and doc.columns[k] <= col]
            key = max(here, key=lambda k: (doc.columns[k], len(k)), default="")
            raise ConfigError(
                file,
                line,
                key,
                "explicit YAML tags are not allowed (got '!'): a fleet file holds plain values, "
                "lists and mappings only",
                col,
            )


def load(path: str | bytes | Path) -> FleetConfig:
    """Read, parse and validate a fleet file.

    Every failure (missing, unreadable, too large, not UTF-8, invalid) is a ConfigError.
    """
    name = os.fsdecode(path)
    if not name:
        raise ConfigError("''", None, "", "no file name given")
    if "\x00" in name:
        raise ConfigError(name, None, "", "invalid file name (NUL byte)")
    p = Path(name)
    try:
        if p.is_dir():
            raise ConfigError(name, None, "", "is a directory, not a fleet file")
        if p.exists() and not p.is_file():
            raise ConfigError(name, None, "", "not a regular file")
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except ConfigError:
        raise
    except FileNotFoundError:
        raise ConfigError(name, None, "", "no such file") from None
    except PermissionError:
        raise ConfigError(name, None, "", "permission denied") from None
    except OSError as exc:
        raise ConfigError(name, None, "", f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(name, None, "", f"file larger than {MAX_FILE_BYTES} bytes")
    return loads(raw, name)
