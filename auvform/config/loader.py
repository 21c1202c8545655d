"""The fleet file's sections, checked (`_Validator`), and the entry points `loads` and `load`.

Every independent problem of a file is collected (up to `MAX_ERRORS`) and raised as one
`ConfigError` (`ConfigError.several`). Part of `auvform.config`, which re-exports the entry
points.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from auvform.config.errors import ConfigError
from auvform.config.fleet import FleetConfig, _check_fleet, _parent
from auvform.config.model import Delay, Gains, Switching
from auvform.config.rules import _GAIN_CAPS, _kind, _quoted, _rule_integer, _rule_name, _rule_number
from auvform.config.simrules import _SIMULATION_KEYS
from auvform.config.yamldoc import REPORTED, _compose, _Doc, _Loader, _position, _Skip
from auvform.decimals import exact_decimal
from auvform.limits import (
    MAX_DELAY,
    MAX_DWELL,
    MAX_EDGES,
    MAX_ERRORS,
    MAX_FILE_BYTES,
    MAX_FOLLOWERS,
    MAX_FOLLOWERS_SPARSE,
    MAX_PERIOD,
    MAX_RUNS,
    MAX_TOPOLOGIES,
)
from auvform.sparsetopology import SparseTopology
from auvform.topology import Topology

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
        `Topology` up to `MAX_FOLLOWERS` followers, an `auvform.sparsetopology.SparseTopology` above."""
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
