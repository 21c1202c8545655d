"""`FleetConfig`, a validated fleet, and the checks that span its sections.

`FleetConfig.with_gains` and `FleetConfig.with_delay` apply values from outside the file
through the file's rules; `simulation_spec` validates the simulation section against the fleet
(steps, memory, work). Part of `auvform.config`, which re-exports them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from auvform.config.errors import ConfigError, OptionError
from auvform.config.model import Delay, Gains, SimulationSpec, Switching
from auvform.config.rules import _rule_integer, validate_gain_option
from auvform.config.simrules import (
    _DISTURBANCE_KEYS,
    _OPTION_OF,
    _SIMULATION_KEYS,
    _SimError,
    _simulation_value,
    simulation_bytes,
    simulation_work,
)
from auvform.limits import MAX_DELAY, MAX_ERRORS, MAX_LIFTED, MAX_SIM_BYTES, MAX_SIM_WORK, MAX_STEPS
from auvform.paths import leader_path
from auvform.sparsetopology import SparseTopology
from auvform.topology import Topology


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
