"""The ``simulation`` section: the rule of each key, its options, and the resource model.

`validate_simulation_option` checks one value given by an option the way the file's section
is checked; `simulation_bytes` and `simulation_work` estimate a run's memory and work (the
limits `MAX_SIM_BYTES`, `MAX_SIM_WORK`). The checks that need the fleet are
`auvform.config.fleet.simulation_spec`'s. Part of `auvform.config`, which re-exports them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

from auvform.config.errors import OptionError
from auvform.config.rules import _did_you_mean, _kind, _rule_number
from auvform.limits import MAX_COORDINATE, MAX_DELAY, MAX_RUNS, MAX_SCHEDULE, MAX_SEED, MAX_SPEED
from auvform.paths import PATHS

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
