"""Fleet files: YAML → validated, frozen dataclasses with line numbers.

The loader composes YAML nodes itself instead of calling ``yaml.safe_load``, because
PyYAML's YAML 1.1 defaults are traps for a configuration format (design notes §8):

* ``1e-3`` and ``25e-2`` resolve as strings; here every plain scalar that looks like a
  number is a number.
* duplicate keys silently overwrite; here they are an error.
* aliases can expand a tiny file into a huge tree; here the walk over the node graph is
  bounded, so an alias bomb is an error, not a hang.
* every node keeps its mark, so each error names ``file:line: key: message``.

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
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from auvform.topology import Topology

__all__ = [
    "MAX_DELAY",
    "MAX_FILE_BYTES",
    "MAX_FOLLOWERS",
    "ConfigError",
    "Delay",
    "FleetConfig",
    "Gains",
    "Switching",
    "load",
    "loads",
]

MAX_FILE_BYTES = 1 << 20
"""Largest fleet file read (1 MiB)."""
MAX_NODES = 50_000
"""Largest number of YAML nodes visited (aliases count each time they are visited)."""
MAX_GAIN = 1e6
"""Largest α or β accepted (anything larger overflows the closed-loop matrices long before)."""
MAX_PERIOD = 1e4
"""Largest sampling period T in seconds."""
MAX_FOLLOWERS = 128
"""Largest fleet (the lifted delay systems grow as 2 n (d_max + 1))."""
MAX_DELAY = 50
"""Largest delay bound in samples."""
MAX_TOPOLOGIES = 16
"""Largest number of topologies in one alterable-topology file."""
MAX_LIFTED = 1200
"""Largest dimension 2 n (d_max + 1) of the lifted delay loop (its eigenvalues must stay cheap)."""


class ConfigError(ValueError):
    """Invalid fleet file: carries the file, line (1-based, or None) and key path."""

    def __init__(self, file: str, line: int | None, key: str, message: str) -> None:
        self.file = file
        self.line = line
        self.key = key
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else self.file
        key = f" {self.key}:" if self.key else ""
        return f"{where}:{key} {self.message}"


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
    """Delay bound in samples: (d - 1) T < delay <= d T with d in [min, max] (17)."""

    min: int
    max: int
    varying: bool = True

    @property
    def values(self) -> tuple[int, ...]:
        return tuple(range(self.min, self.max + 1))


@dataclass(frozen=True)
class Switching:
    """Alterable topology: the minimum number of samples between topology changes."""

    dwell: int | None = None


@dataclass(frozen=True, eq=False)
class FleetConfig:
    """A validated fleet file.

    ``lines`` maps key paths (``"gains"``, ``"topologies[1]"``, ``"delay"``) to the line they
    start on, so reports can point at the key concerned.
    """

    path: str
    name: str
    followers: int
    topologies: tuple[Topology, ...]
    gains: Gains = field(default_factory=Gains)
    delay: Delay | None = None
    switching: Switching | None = None
    simulation: Mapping[str, Any] | None = None
    lines: Mapping[str, int] = field(default_factory=dict)

    def line_of(self, key: str) -> int | None:
        return self.lines.get(key)

    def with_gains(
        self, alpha: float | None = None, beta: float | None = None, T: float | None = None
    ) -> FleetConfig:
        """Return a copy with CLI overrides applied (None keeps the file's value)."""
        g = self.gains
        return replace(
            self,
            gains=Gains(
                alpha if alpha is not None else g.alpha,
                beta if beta is not None else g.beta,
                T if T is not None else g.T,
            ),
        )

    def with_delay(self, delay: Delay | None) -> FleetConfig:
        return replace(self, delay=delay)


# --------------------------------------------------------------------------- YAML layer

_INT = re.compile(r"^[-+]?[0-9]+$")
_FLOAT = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")
_INF = re.compile(r"^[-+]?\.(?:inf|Inf|INF)$")
_NAN = re.compile(r"^\.(?:nan|NaN|NAN)$")
_BOOL = {"true": True, "false": False, "yes": True, "no": False, "on": True, "off": False}
_NULL = {"", "~", "null", "Null", "NULL"}
_STD = "tag:yaml.org,2002:"
_PLAIN = "tag:auvform,2024:plain"


_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when available: 15× faster


class _Loader(_Base):  # type: ignore[valid-type, misc]
    """Safe loader that leaves untagged plain scalars for auvform to resolve.

    libyaml also caps nesting at 1,000 levels, so deep nesting is a parse error, not a crash.
    """

    def resolve(self, kind: Any, value: Any, implicit: Any) -> str:
        if kind is yaml.ScalarNode and implicit[0]:
            return _PLAIN
        return super().resolve(kind, value, implicit)


class _Doc:
    """Walks a composed node graph into plain Python values, recording line numbers."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.lines: dict[str, int] = {}
        self.visited = 0

    def error(self, line: int | None, key: str, message: str) -> ConfigError:
        return ConfigError(self.file, line, key, message)

    def value(self, node: yaml.Node, key: str) -> Any:
        self.visited += 1
        if self.visited > MAX_NODES:
            raise self.error(
                node.start_mark.line + 1,
                key,
                f"document too large or alias expansion too deep (more than {MAX_NODES} nodes)",
            )
        line = node.start_mark.line + 1
        if key not in self.lines:
            self.lines[key] = line
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, key)
        if isinstance(node, yaml.SequenceNode):
            return [self.value(item, f"{key}[{i}]") for i, item in enumerate(node.value)]
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Any] = {}
            for knode, vnode in node.value:
                if not isinstance(knode, yaml.ScalarNode):
                    raise self.error(knode.start_mark.line + 1, key, "keys must be plain names")
                name = str(knode.value)
                child = f"{key}.{name}" if key else name
                if name in out:
                    raise self.error(
                        knode.start_mark.line + 1,
                        child,
                        f"duplicate key (first given on line {self.lines.get(child, '?')})",
                    )
                self.lines[child] = knode.start_mark.line + 1
                out[name] = self.value(vnode, child)
            return out
        raise self.error(line, key, "unsupported YAML node")  # pragma: no cover

    def scalar(self, node: yaml.ScalarNode, key: str) -> Any:
        text = node.value
        tag = node.tag or ""
        line = node.start_mark.line + 1
        if node.style in ("'", '"', "|", ">") or tag == _STD + "str":
            return str(text)  # quoted or explicitly tagged: a string, never a number
        if tag != _PLAIN and tag not in (
            _STD + "int",
            _STD + "float",
            _STD + "bool",
            _STD + "null",
        ):
            raise self.error(line, key, f"unsupported YAML tag {tag!r}")
        if text in _NULL:
            return None
        low = text.lower()
        if low in _BOOL:
            return _BOOL[low]
        if _INT.match(text):
            if len(text) > 30:
                raise self.error(line, key, "number too large")
            return int(text)
        if _FLOAT.match(text) or _INF.match(text) or _NAN.match(text):
            if len(text) > 60:
                raise self.error(line, key, "number too long")
            if _NAN.match(text):
                return math.nan
            if _INF.match(text):
                return -math.inf if text.startswith("-") else math.inf
            return float(text)
        return str(text)


def _compose(text: str, file: str) -> yaml.Node | None:
    # a cheap bound on the number of nodes before parsing anything: every scalar but the first
    # of a line is preceded by a separator
    if text.count(",") + text.count("\n") > 2 * MAX_NODES:
        raise ConfigError(file, None, "", f"too many values for a fleet file (over {MAX_NODES})")
    try:
        return yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = " ".join(str(exc.problem or exc.context or "invalid YAML").split())
        raise ConfigError(file, line, "", f"invalid YAML: {problem}") from None
    except yaml.YAMLError as exc:
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise ConfigError(file, None, "", f"invalid YAML: {problem}") from None
    except RecursionError:
        raise ConfigError(file, None, "", "invalid YAML: nesting too deep") from None


# --------------------------------------------------------------------------- validation


class _Validator:
    def __init__(self, doc: _Doc) -> None:
        self.doc = doc

    def line(self, key: str) -> int | None:
        # the line of the key itself, or of its nearest parent that has one
        while key:
            if key in self.doc.lines:
                return self.doc.lines[key]
            key = re.sub(r"(\.[^.\[]+|\[\d+\])$", "", key)
        return None

    def fail(self, key: str, message: str) -> ConfigError:
        return ConfigError(self.doc.file, self.line(key), key, message)

    def mapping(self, value: Any, key: str, allowed: tuple[str, ...]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {_kind(value)}")
        for k in value:
            if k not in allowed:
                raise self.fail(
                    f"{key}.{k}" if key else k,
                    f"unknown key (allowed: {', '.join(allowed)})",
                )
        return value

    def integer(self, value: Any, key: str, lo: int | None = None, hi: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected an integer, got {_kind(value)}")
        if isinstance(value, float):
            if not math.isfinite(value) or value != int(value):
                raise self.fail(key, f"expected an integer, got {value!r}")
            value = int(value)
        if lo is not None and value < lo:
            raise self.fail(key, f"must be at least {lo}, got {value}")
        if hi is not None and value > hi:
            raise self.fail(key, f"must be at most {hi}, got {value}")
        return value

    def positive(self, value: Any, key: str, hi: float = math.inf) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {_kind(value)}")
        try:
            value = float(value)
        except OverflowError:
            raise self.fail(key, "number too large") from None
        if not math.isfinite(value):
            raise self.fail(key, f"must be finite, got {value}")
        if value <= 0:
            raise self.fail(key, f"must be positive, got {value:g}")
        if value > hi:
            raise self.fail(key, f"must be at most {hi:g}, got {value:g}")
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {_kind(value)}")
        return value

    def sequence(self, value: Any, key: str, length: int | None = None) -> list[Any]:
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
            row = self.sequence(row, f"{key}[{i}]", n)
            for j, v in enumerate(row):
                k = f"{key}[{i}][{j}]"
                x = self.number(v, k)
                if x not in (0.0, 1.0):
                    raise self.fail(k, f"entries must be 0 or 1, got {x:g}")
                out[i, j] = x
        return out

    def number(self, value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {_kind(value)}")
        try:
            x = float(value)
        except OverflowError:
            raise self.fail(key, "number too large") from None
        if not math.isfinite(x):
            raise self.fail(key, f"must be finite, got {x}")
        return x

    # ---------------------------------------------------------------- sections

    def fleet(self, data: Any, path: str) -> FleetConfig:
        top = self.mapping(
            data,
            "",
            (
                "version",
                "name",
                "followers",
                "topologies",
                "gains",
                "delay",
                "switching",
                "simulation",
            ),
        )
        for req in ("version", "followers", "topologies"):
            if req not in top:
                raise ConfigError(self.doc.file, 1, req, "required key missing")
        version = self.integer(top["version"], "version")
        if version != 1:
            raise self.fail("version", f"unsupported version {version} (this auvform reads 1)")
        name = top.get("name", Path(path).stem)
        if not isinstance(name, str) or not name:
            raise self.fail("name", f"expected a non-empty string, got {_kind(name)}")
        n = self.integer(top["followers"], "followers", 1, MAX_FOLLOWERS)
        tops = self.sequence(top["topologies"], "topologies")
        if not tops:
            raise self.fail("topologies", "at least one topology is required")
        if len(tops) > MAX_TOPOLOGIES:
            raise self.fail("topologies", f"at most {MAX_TOPOLOGIES} topologies")
        topologies = tuple(self.topology(t, f"topologies[{i}]", n, i) for i, t in enumerate(tops))
        seen: dict[str, int] = {}
        for i, t in enumerate(topologies):
            if t.name in seen:
                raise self.fail(
                    f"topologies[{i}].name",
                    f"duplicate topology name {t.name!r} (also topologies[{seen[t.name]}])",
                )
            seen[t.name] = i
        gains = self.gains(top["gains"]) if "gains" in top else Gains()
        delay = self.delay(top["delay"]) if top.get("delay") is not None else None
        if delay is not None and 2 * n * (delay.max + 1) > MAX_LIFTED:
            raise self.fail(
                "delay.max",
                f"with {n} followers the lifted delay loop would have dimension "
                f"{2 * n * (delay.max + 1)} (at most {MAX_LIFTED}): lower delay.max",
            )
        switching = self.switching(top["switching"]) if top.get("switching") is not None else None
        simulation = top.get("simulation")
        if simulation is not None:
            simulation = self.mapping(simulation, "simulation", _SIMULATION_KEYS)
        return FleetConfig(
            path=path,
            name=name,
            followers=n,
            topologies=topologies,
            gains=gains,
            delay=delay,
            switching=switching,
            simulation=simulation,
            lines=dict(self.doc.lines),
        )

    def topology(self, value: Any, key: str, n: int, index: int) -> Topology:
        t = self.mapping(
            value, key, ("name", "leader", "leader_links", "edges", "adjacency", "laplacian")
        )
        name = t.get("name", f"topology-{index + 1}")
        if not isinstance(name, str) or not name:
            raise self.fail(f"{key}.name", f"expected a non-empty string, got {_kind(name)}")
        given = [k for k in ("leader", "leader_links") if k in t]
        if len(given) != 1:
            raise self.fail(
                key,
                "give the leader links as exactly one of 'leader' (follower ids) or "
                "'leader_links' (0/1 vector)" + (", not both" if len(given) > 1 else ""),
            )
        links = np.zeros(n)
        if "leader" in t:
            ids = self.sequence(t["leader"], f"{key}.leader")
            for i, v in enumerate(ids):
                f = self.follower(v, f"{key}.leader[{i}]", n)
                if links[f - 1]:
                    raise self.fail(f"{key}.leader[{i}]", f"follower {f} listed twice")
                links[f - 1] = 1.0
        else:
            vec = self.sequence(t["leader_links"], f"{key}.leader_links", n)
            for i, v in enumerate(vec):
                x = self.number(v, f"{key}.leader_links[{i}]")
                if x not in (0.0, 1.0):
                    raise self.fail(f"{key}.leader_links[{i}]", f"must be 0 or 1, got {x:g}")
                links[i] = x
        graph = [k for k in ("edges", "adjacency", "laplacian") if k in t]
        if len(graph) != 1:
            raise self.fail(
                key,
                "give the follower graph as exactly one of 'edges', 'adjacency' or 'laplacian'"
                + (f" (got {', '.join(graph)})" if graph else ""),
            )
        kind = graph[0]
        gkey = f"{key}.{kind}"
        if kind == "edges":
            adjacency = np.zeros((n, n))
            for e, pair in enumerate(self.sequence(t["edges"], gkey)):
                ekey = f"{gkey}[{e}]"
                pair = self.sequence(pair, ekey)
                if len(pair) != 2:
                    raise self.fail(ekey, f"an edge is [receiver, sender], got {len(pair)} entries")
                i = self.follower(pair[0], ekey, n)
                j = self.follower(pair[1], ekey, n)
                if i == j:
                    raise self.fail(ekey, f"self-loop: follower {i} cannot receive from itself")
                if adjacency[i - 1, j - 1]:
                    raise self.fail(ekey, f"edge [{i}, {j}] listed twice")
                adjacency[i - 1, j - 1] = 1.0
        elif kind == "adjacency":
            adjacency = self.binary_matrix(t["adjacency"], gkey, n)
            for i in range(n):
                if adjacency[i, i]:
                    raise self.fail(
                        f"{gkey}[{i}][{i}]",
                        f"self-loop: follower {i + 1} cannot receive from itself",
                    )
        else:
            rows = self.sequence(t["laplacian"], gkey, n)
            lap = np.zeros((n, n))
            for i, row in enumerate(rows):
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
        return Topology(name=name, leader_links=links, adjacency=adjacency)

    def gains(self, value: Any) -> Gains:
        g = self.mapping(value, "gains", ("alpha", "beta", "T"))
        caps = {"alpha": MAX_GAIN, "beta": MAX_GAIN, "T": MAX_PERIOD}
        return Gains(
            **{
                k: self.positive(g[k], f"gains.{k}", caps[k]) if k in g else None
                for k in ("alpha", "beta", "T")
            }
        )

    def delay(self, value: Any) -> Delay:
        d = self.mapping(value, "delay", ("min", "max", "varying"))
        for req in ("min", "max"):
            if req not in d:
                raise self.fail("delay", f"'{req}' is required (samples)")
        lo = self.integer(d["min"], "delay.min", 0, MAX_DELAY)
        hi = self.integer(d["max"], "delay.max", 0, MAX_DELAY)
        if lo > hi:
            raise self.fail("delay.min", f"min ({lo}) is greater than max ({hi})")
        varying = self.boolean(d.get("varying", True), "delay.varying")
        return Delay(lo, hi, varying)

    def switching(self, value: Any) -> Switching:
        s = self.mapping(value, "switching", ("dwell",))
        dwell = s.get("dwell")
        if dwell is not None:
            dwell = self.integer(dwell, "switching.dwell", 1, 100_000)
        return Switching(dwell)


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
    "runs",
    "tolerance",
    "witness",
)


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, (int, float)):
        return f"a number ({value:g})"
    if isinstance(value, str):
        return f"a string ({value[:30]!r})"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__  # pragma: no cover


# --------------------------------------------------------------------------- entry points


def loads(text: str, file: str = "<string>") -> FleetConfig:
    """Parse and validate a fleet document given as text.

    Raises
    ------
    ConfigError
        With the file, line and key of the first problem found.
    """
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise ConfigError(file, None, "", f"file larger than {MAX_FILE_BYTES} bytes")
    if "\x00" in text:
        raise ConfigError(file, None, "", "binary data (NUL byte), not a YAML file")
    node = _compose(text, file)
    if node is None:
        raise ConfigError(file, 1, "", "empty file (expected a fleet mapping with 'version: 1')")
    doc = _Doc(file)
    try:
        data = doc.value(node, "")
    except RecursionError:
        raise ConfigError(file, None, "", "nesting too deep") from None
    if not isinstance(data, dict):
        raise ConfigError(file, 1, "", f"expected a mapping at the top level, got {_kind(data)}")
    fleet = _Validator(doc).fleet(data, file)
    if fleet.simulation:
        # the simulation section's values are checked where they are interpreted
        from auvform.simulate import spec_from_fleet

        spec_from_fleet(fleet)
    return fleet


def load(path: str | Path) -> FleetConfig:
    """Read, parse and validate a fleet file.

    Every failure (missing, unreadable, too large, not UTF-8, invalid) is a ConfigError.
    """
    p = Path(path)
    name = str(path)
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
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ConfigError(name, line, "", "not valid UTF-8 text") from None
    return loads(text, name)
