"""Bounds of the fleet file format, without numpy: shared by the loader, the schema and the CLI.

`auvform.config` validates against the same values (a test checks they agree), so
``auvform schema`` and option parsing need not import the numerical loader.
"""

from __future__ import annotations

__all__ = [
    "MAX_DELAY",
    "MAX_FILE_BYTES",
    "MAX_FOLLOWERS",
    "MAX_GAIN",
    "MAX_LIFTED",
    "MAX_NODES",
    "MAX_PERIOD",
    "MAX_TOPOLOGIES",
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
