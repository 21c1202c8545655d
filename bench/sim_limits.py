"""Calibrate the simulation resource model against real runs.

    python bench/sim_limits.py

For a few (followers, steps, runs, delay, rotating offsets, topologies) cases it runs
`auvform.simulate.simulate` in a fresh interpreter and prints the wall time, the time per work
unit of `auvform.config.simulation_work`, and the peak allocation (tracemalloc) against the
array part of `auvform.config.simulation_bytes` (the estimate without its 64 MiB allowance).
The resource limits of README "Input limits" rest on these two numbers: the memory ratio must
stay below 1, and MAX_SIM_WORK times the slowest time per unit is the longest simulation.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

PROBE = r"""
import json, sys, time, tracemalloc
from auvform.config import loads, simulation_bytes, simulation_work
from auvform.simulate import simulate, spec_from_fleet
n, K, R, d, rot, m = (int(x) for x in sys.argv[1:])
edges = [[i + 1, i] for i in range(1, n)]
tops = "".join(f"  - name: t{j}\n    leader: [1]\n    edges: {edges}\n" for j in range(m))
text = f"version: 1\nfollowers: {n}\ntopologies:\n{tops}gains: {{alpha: 0.25, beta: 0.92, T: 0.25}}\n"
if d:
    text += f"delay: {{min: 0, max: {d}}}\n"
fleet = loads(text, "probe.yaml")
spec = spec_from_fleet(fleet, duration=K * 0.25, runs=R, path="line", rotate_offsets=bool(rot))
t0 = time.perf_counter()
simulate(fleet, spec).summary()
dt = time.perf_counter() - t0
tracemalloc.start()
simulate(fleet, spec).summary()
peak = tracemalloc.get_traced_memory()[1]
est = simulation_bytes(n, K, R, delay_max=d, rotate_offsets=bool(rot)) - (64 << 20)
work = simulation_work(n, K, R, m)
print(json.dumps({"seconds": dt, "ns_per_unit": 1e9 * dt / work, "memory_ratio": peak / est}))
"""

CASES = [
    (4, 20000, 1, 0, 0, 1),
    (4, 5000, 500, 4, 0, 1),
    (4, 2000, 1000, 0, 0, 2),
    (4, 2000, 300, 0, 1, 1),
    (32, 2000, 100, 4, 0, 1),
    (16, 1000, 100, 0, 0, 16),
    (128, 500, 4, 0, 0, 4),
]


def main() -> None:
    print("n, steps, runs, d_max, rotate, m: seconds, ns per work unit, peak / estimate")
    for case in CASES:
        out = subprocess.run(
            [sys.executable, "-c", PROBE, *map(str, case)],
            capture_output=True,
            text=True,
            cwd=ROOT,
            check=True,
        )
        r = json.loads(out.stdout)
        print(
            f"{case}: {r['seconds']:.2f} s, {r['ns_per_unit']:.0f} ns/unit, "
            f"memory {r['memory_ratio']:.2f} of the estimate"
        )


if __name__ == "__main__":
    main()
