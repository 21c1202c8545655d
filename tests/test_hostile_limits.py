"""Every input limit of README "Input limits", at its edge (accepted) and one past it (refused).

The resource model itself (`simulation_bytes`) is checked against the measured peak memory of
small simulations run in a fresh interpreter.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from auvform import config as C
from auvform.config import ConfigError, OptionError, loads, simulation_bytes, simulation_work

from .conftest import ROOT


def fleet(
    n: int = 1,
    topologies: int = 1,
    T: float = 0.25,
    extra: str = "",
    simulation: str | None = None,
    delay: str | None = None,
) -> str:
    edges = [[i + 1, i] for i in range(1, n)]
    tops = "".join(
        f"  - name: t{j}\n    leader: [1]\n    edges: {edges}\n" for j in range(topologies)
    )
    text = (
        f"version: 1\nfollowers: {n}\ntopologies:\n{tops}gains: {{alpha: 0.2, beta: 0.9, T: {T}}}\n"
    )
    if delay:
        text += f"delay: {delay}\n"
    if simulation is not None:
        text += "simulation:\n" + textwrap.indent(simulation.strip("\n"), "  ") + "\n"
    return text + extra


def refused(text: str, key: str, fragment: str) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        loads(text, "f.yaml")
    e = info.value
    assert (e.key == key or e.key.startswith(key + "[")) and fragment in e.message, str(e)
    assert e.line is not None and "\n" not in str(e)
    return e


def test_file_bytes():
    base = fleet()
    pad = C.MAX_FILE_BYTES - len(base.encode()) - 2
    at_edge = base + "#" + "x" * pad + "\n"
    assert len(at_edge.encode()) == C.MAX_FILE_BYTES
    loads(at_edge)
    with pytest.raises(ConfigError, match="larger than"):
        loads(at_edge + "\n")


def test_nodes():
    base = fleet(simulation="path: line")
    doc = C._Doc("x")
    doc.value(C._compose(base, "x"), "")
    room = C.MAX_NODES - doc.visited - 1  # the witness list itself is one node
    at_edge = base + f"  witness: [{', '.join(['0'] * room)}]\n"
    loads(at_edge)
    past = base + f"  witness: [{', '.join(['0'] * (room + 1))}]\n"
    with pytest.raises(ConfigError, match="more than 50000 nodes"):
        loads(past)


@pytest.mark.parametrize(
    ("name", "edge", "past", "key"),
    [
        ("alpha", C.MAX_GAIN, C.MAX_GAIN * (1 + 1e-12), "gains.alpha"),
        ("beta", C.MAX_GAIN, C.MAX_GAIN * (1 + 1e-12), "gains.beta"),
        ("T", C.MAX_PERIOD, C.MAX_PERIOD * (1 + 1e-12), "gains.T"),
    ],
)
def test_gains(name, edge, past, key):
    def text(v: float) -> str:
        g = {"alpha": 0.2, "beta": 0.9, "T": 0.25, name: v}
        return fleet().replace(
            "gains: {alpha: 0.2, beta: 0.9, T: 0.25}",
            f"gains: {{alpha: {g['alpha']!r}, beta: {g['beta']!r}, T: {g['T']!r}}}",
        )

    assert getattr(loads(text(edge)).gains, name) == edge
    refused(text(past), key, "at most")
    assert getattr(loads(fleet()).with_gains(**{name: edge}).gains, name) == edge
    with pytest.raises(OptionError, match=f"--{name}"):
        loads(fleet()).with_gains(**{name: past})


def test_followers():
    assert loads(fleet(n=C.MAX_FOLLOWERS)).followers == C.MAX_FOLLOWERS
    refused(fleet(n=C.MAX_FOLLOWERS + 1), "followers", "at most 128")


def test_topologies():
    assert len(loads(fleet(n=2, topologies=C.MAX_TOPOLOGIES)).topologies) == C.MAX_TOPOLOGIES
    refused(fleet(n=2, topologies=C.MAX_TOPOLOGIES + 1), "topologies", "at most 16")


def test_delay_and_lifted_dimension():
    assert loads(fleet(n=4, delay=f"{{min: 0, max: {C.MAX_DELAY}}}")).delay.max == C.MAX_DELAY
    refused(fleet(n=4, delay=f"{{min: 0, max: {C.MAX_DELAY + 1}}}"), "delay.max", "at most 50")
    # 2 n (d + 1) with n = 64: d = 31 gives 4096 exactly
    assert 2 * 64 * (31 + 1) == C.MAX_LIFTED
    loads(fleet(n=64, delay="{min: 0, max: 31}"))
    refused(fleet(n=64, delay="{min: 0, max: 32}"), "delay.max", "dimension 4224")


def test_dwell():
    dwell = "switching: {{dwell: {}}}\n"
    assert loads(fleet(n=2, topologies=2, extra=dwell.format(C.MAX_DWELL))).switching.dwell == (
        C.MAX_DWELL
    )
    refused(
        fleet(n=2, topologies=2, extra=dwell.format(C.MAX_DWELL + 1)), "switching.dwell", "at most"
    )


def test_delay_schedule_length_from_an_option():
    ok = ",".join(["1"] * C.MAX_SCHEDULE)
    assert len(C.validate_simulation_option("--delay-schedule", ok)) == C.MAX_SCHEDULE
    with pytest.raises(OptionError, match="at most 250000 delays"):
        C.validate_simulation_option("--delay-schedule", ok + ",1")


def test_steps():
    edge = C.MAX_STEPS * 0.25  # T = 0.25 is exact in binary: duration / T is exact
    loads(fleet(simulation=f"path: line\nduration: {edge!r}"))
    e = refused(
        fleet(simulation=f"path: line\nduration: {edge + 0.25!r}"), "simulation.duration", "steps"
    )
    assert f"(at most {C.MAX_STEPS})" in e.message
    # the default duration of a path counts too: 359.08 s of paper-2d at a tiny T
    refused(fleet(T=1e-4, simulation="seed: 1"), "gains.T", "steps")


def test_runs():
    loads(fleet(simulation=f"path: line\nduration: 1\nruns: {C.MAX_RUNS}"))
    refused(
        fleet(simulation=f"path: line\nduration: 1\nruns: {C.MAX_RUNS + 1}"),
        "simulation.runs",
        "1..10000",
    )


def test_schedule_samples():
    sim = "path: line\nduration: 1\ntopology_schedule: [[t0, {}], [t1, {}]]"
    half = C.MAX_SCHEDULE // 2
    loads(fleet(n=2, topologies=2, simulation=sim.format(half, C.MAX_SCHEDULE - half)))
    refused(
        fleet(n=2, topologies=2, simulation=sim.format(half, C.MAX_SCHEDULE - half + 1)),
        "simulation.topology_schedule",
        "longer than 250000",
    )
    one = "path: line\nduration: 1\ntopology_schedule: [[t0, {}]]"
    loads(fleet(n=2, topologies=2, simulation=one.format(C.MAX_SCHEDULE)))
    refused(
        fleet(n=2, topologies=2, simulation=one.format(C.MAX_SCHEDULE + 1)),
        "simulation.topology_schedule[0]",
        "1..250000",
    )


def _edge_runs(n: int, K: int, cap_fn) -> int:
    lo, hi = 1, C.MAX_RUNS
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if cap_fn(mid):
            lo = mid
        else:
            hi = mid - 1
    return lo


def test_memory():
    n, K = 1, 40_000  # duration 10000 s at T = 0.25
    R = _edge_runs(n, K, lambda r: simulation_bytes(n, K, r) <= C.MAX_SIM_BYTES)
    assert 1 < R < C.MAX_RUNS and simulation_work(n, K, R + 1) <= C.MAX_SIM_WORK
    loads(fleet(n=n, simulation=f"path: line\nduration: 10000\nruns: {R}"))
    e = refused(
        fleet(n=n, simulation=f"path: line\nduration: 10000\nruns: {R + 1}"),
        "simulation.runs",
        "memory",
    )
    assert "lower the number of runs" in e.message
    # rotating offsets keep an array per run and follower: the same edge moves
    Rr = _edge_runs(
        n, K, lambda r: simulation_bytes(n, K, r, rotate_offsets=True) <= C.MAX_SIM_BYTES
    )
    assert Rr < R
    rot = "path: line\nduration: 10000\nrotate_offsets: true\nruns: {}"
    loads(fleet(n=n, simulation=rot.format(Rr)))
    refused(fleet(n=n, simulation=rot.format(Rr + 1)), "simulation.runs", "memory")


def test_work():
    n, R = 16, 1000
    per_step = simulation_work(n, 1, R)
    K = C.MAX_SIM_WORK // per_step
    assert simulation_work(n, K, R) <= C.MAX_SIM_WORK < simulation_work(n, K + 1, R)
    assert simulation_bytes(n, K + 1, R) <= C.MAX_SIM_BYTES  # memory is not what refuses it
    sim = "path: line\nduration: {}\nruns: " + str(R)
    loads(fleet(n=n, simulation=sim.format(K * 0.25)))
    refused(fleet(n=n, simulation=sim.format((K + 1) * 0.25)), "simulation.runs", "work")
    # one run that is too long blames the duration, not the runs
    K1 = C.MAX_SIM_WORK // simulation_work(128, 1, 1, 16)
    assert K1 < C.MAX_STEPS

    def big(k: int) -> str:
        return fleet(n=128, topologies=16, simulation=f"path: line\nduration: {k * 0.25}")

    loads(big(K1))
    refused(big(K1 + 1), "simulation.duration", "work")


@pytest.mark.parametrize(
    ("key", "edge", "past", "fragment"),
    [
        ("offsets", "[[1000000.0, -1000000.0]]", "[[1000000.5, 0]]", "at most"),
        ("speed", "1000.0", "1000.001", "at most"),
        ("seed", str(C.MAX_SEED), str(C.MAX_SEED + 1), "0..9223372036854775807"),
    ],
)
def test_simulation_values(key, edge, past, fragment):
    sim = "path: line\nduration: 10\n{}: {}"
    loads(fleet(simulation=sim.format(key, edge)))
    e = refused(fleet(simulation=sim.format(key, past)), "simulation." + key, fragment)
    assert e.key.startswith("simulation." + key)


def test_delay_schedules():
    sim = "path: line\nduration: 10\ndelay_schedule: {}"
    d = "{min: 0, max: 4}"
    loads(fleet(delay=d, simulation=sim.format(f"[{C.MAX_DELAY}]")))
    loads(fleet(delay=d, simulation=sim.format(f"'constant:{C.MAX_DELAY}'")))
    refused(
        fleet(delay=d, simulation=sim.format(f"[{C.MAX_DELAY + 1}]")),
        "simulation.delay_schedule[0]",
        "0..50",
    )
    refused(
        fleet(delay=d, simulation=sim.format(f"'constant:{C.MAX_DELAY + 1}'")),
        "simulation.delay_schedule",
        "0..50",
    )


def test_schema_constant_pattern_follows_max_delay():
    import re

    from auvform.schema import fleet_schema

    pattern = fleet_schema()["properties"]["simulation"]["properties"]["delay_schedule"]["anyOf"][
        0
    ]["pattern"]
    assert re.fullmatch(pattern, f"constant:{C.MAX_DELAY}")
    assert not re.fullmatch(pattern, f"constant:{C.MAX_DELAY + 1}")


PROBE = r"""
import json, sys, tracemalloc
from auvform.config import loads, simulation_bytes
from auvform.simulate import simulate, spec_from_fleet
out = []
for n, K, R, d, rot, m in json.loads(sys.argv[1]):
    edges = [[i + 1, i] for i in range(1, n)]
    tops = "".join(f"  - name: t{j}\n    leader: [1]\n    edges: {edges}\n" for j in range(m))
    text = f"version: 1\nfollowers: {n}\ntopologies:\n{tops}"
    text += "gains: {alpha: 0.25, beta: 0.92, T: 0.25}\n"
    if d:
        text += f"delay: {{min: 0, max: {d}}}\n"
    fleet = loads(text, "probe.yaml")
    spec = spec_from_fleet(fleet, duration=K * 0.25, runs=R, path="line", rotate_offsets=bool(rot))
    tracemalloc.start()  # NumPy reports its array buffers to tracemalloc
    simulate(fleet, spec).summary()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    est = simulation_bytes(n, K, R, delay_max=d, rotate_offsets=bool(rot), topologies=m)
    est -= 64 << 20
    out.append({"case": [n, K, R, d, rot, m], "allocated": peak, "arrays_estimate": est})
print(json.dumps(out))
"""


@pytest.mark.slow
def test_memory_estimate_bounds_the_measured_peak():
    """Peak allocation (tracemalloc) of real simulations vs the estimate's arrays (no allowance).

    Measured ratios 0.58-0.81: the estimate is an upper bound and not a loose one.
    """
    cases = [
        (4, 400, 200, 4, 0, 1),
        (4, 400, 100, 0, 1, 1),
        (24, 400, 20, 2, 0, 1),
        (6, 300, 80, 3, 0, 3),
    ]
    out = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(cases)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=True,
    )
    for m in json.loads(out.stdout):
        assert 0.4 * m["arrays_estimate"] < m["allocated"] <= m["arrays_estimate"], m
