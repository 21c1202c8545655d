"""The values of a fleet besides its topologies: `Gains`, `Delay`, `Switching`, `SimulationSpec`.

Frozen dataclasses, checked by whoever builds them (the loader, `auvform.config.loader`, and
`auvform.config.fleet`); part of `auvform.config`, which re-exports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from auvform.decimals import exact_decimal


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
        as the shortest decimal that reads as it (`exact_decimal`). See docs/format.md "A delay in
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
