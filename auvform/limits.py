"""Bounds of the fleet file format, without numpy: shared by the loader, the schema and the CLI.

`auvform.config` validates against the same values (a test checks they agree), so
``auvform schema`` and option parsing need not import the numerical loader.
"""

from __future__ import annotations

__all__ = [
    "MAX_COORDINATE",
    "MAX_DELAY",
    "MAX_DWELL",
    "MAX_EDGES",
    "MAX_EDGE_FILE_BYTES",
    "MAX_ERRORS",
    "MAX_FILE_BYTES",
    "MAX_FOLLOWERS",
    "MAX_FOLLOWERS_SPARSE",
    "MAX_GAIN",
    "MAX_LIFTED",
    "MAX_NAME",
    "MAX_NODES",
    "MAX_PERIOD",
    "MAX_RUNS",
    "MAX_SCHEDULE",
    "MAX_SEED",
    "MAX_SIM_BYTES",
    "MAX_SIM_WORK",
    "MAX_SPEED",
    "MAX_STEPS",
    "MAX_TOPOLOGIES",
]

MAX_FILE_BYTES = 1 << 20
"""Largest fleet file read (1 MiB)."""
MAX_NODES = 50_000
"""Largest number of YAML nodes visited (aliases count each time they are visited)."""
MAX_ERRORS = 20
"""Most problems of one fleet file reported in one run (the loader stops at the 20th)."""
MAX_GAIN = 1e6
"""Largest α or β accepted (anything larger overflows the closed-loop matrices long before)."""
MAX_PERIOD = 1e4
"""Largest sampling period T in seconds."""
MAX_FOLLOWERS = 128
"""Largest fleet (the lifted delay systems grow as 2 n (d_max + 1))."""
MAX_DELAY = 50
"""Largest delay in samples: the delay bound, and every delay of a simulation schedule."""
MAX_TOPOLOGIES = 16
"""Largest number of topologies in one alterable-topology file."""
MAX_LIFTED = 4096
"""Largest dimension 2 n (d_max + 1) of the lifted delay loop: one such matrix is 128 MiB.
Whether the analysis of all its modes fits is estimated per command, in work units
(`auvform.certification.modes.eig_work`, `auvform.sweep.grid_work`)."""
MAX_NAME = 200
"""Longest fleet or topology name, in characters."""
MAX_STEPS = 250_000
"""Most samples in one simulation (duration / T)."""
MAX_RUNS = 10_000
"""Most Monte-Carlo runs of one simulation."""
MAX_SCHEDULE = 250_000
"""Most samples in one repeating schedule (the sum of a topology schedule's samples)."""
MAX_SIM_BYTES = 2_000_000_000
"""Largest estimated resident memory of one simulation (`simulation_bytes`), ~2 GB."""
MAX_SIM_WORK = 100_000_000
"""Largest estimated work of one simulation (`simulation_work`; 37–740 ns per unit measured)."""
MAX_COORDINATE = 1e6
"""Largest absolute coordinate of an offset, initial position or waypoint, in metres."""
MAX_SPEED = 1e3
"""Largest leader speed in m/s."""
MAX_SEED = 2**63 - 1
"""Largest simulation seed."""
MAX_DWELL = 100_000
"""Largest ``switching.dwell``, in samples."""
MAX_FOLLOWERS_SPARSE = 1_000_000
"""Largest fleet whose every topology gives ``edges_file`` (the sparse path, auvform.large)."""
MAX_EDGES = 10_000_000
"""Most receive edges (or leader links) in one ``edges_file`` / ``leader_file``."""
MAX_EDGE_FILE_BYTES = 1 << 30
"""Largest ``edges_file`` / ``leader_file`` read (1 GiB)."""
