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
(`simulation_spec`, `simulation_bytes`, the ``MAX_*`` constants; docs/limits.md), so
every command accepts or refuses a file for the same reason. Values that do not come from the
file (command-line options, `FleetConfig.with_gains`, `FleetConfig.with_delay`) go through the
same rules; their errors are `OptionError`, which names the option instead of a line.

The package's modules, each importing only those before it: `auvform.config.errors`
(`ConfigError`, `OptionError`), `~auvform.config.model` (`Gains`, `Delay`, `Switching`,
`SimulationSpec`), `~auvform.config.yamldoc` (the YAML layer), `~auvform.config.rules` (the
value rules), `~auvform.config.simrules` (the simulation section, the resource model),
`~auvform.config.fleet` (`FleetConfig`, `simulation_spec`) and `~auvform.config.loader`
(the sections, `loads`, `load`). This module re-exports their public names.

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
auvform.config.errors.ConfigError: f.yaml:1:1: topologies: required key missing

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

from auvform.config.errors import ConfigError, OptionError
from auvform.config.fleet import FleetConfig, simulation_spec
from auvform.config.loader import VEHICLE_PARAMS as VEHICLE_PARAMS
from auvform.config.loader import VEHICLE_PLANTS as VEHICLE_PLANTS
from auvform.config.loader import load, loads
from auvform.config.model import Delay, Gains, SimulationSpec, Switching
from auvform.config.rules import validate_delay_option, validate_gain_option
from auvform.config.simrules import _SIMULATION_KEYS as _SIMULATION_KEYS
from auvform.config.simrules import FRAMES as FRAMES
from auvform.config.simrules import MAX_CURRENT as MAX_CURRENT
from auvform.config.simrules import MAX_CURRENT_TAU as MAX_CURRENT_TAU
from auvform.config.simrules import (
    simulation_bytes,
    simulation_work,
    validate_simulation_option,
)
from auvform.config.yamldoc import REPORTED as REPORTED
from auvform.config.yamldoc import _compose as _compose
from auvform.config.yamldoc import _Doc as _Doc
from auvform.decimals import as_written, exact_decimal

# every bound of auvform.limits, as before the split (numpy-free, shared with the schema)
from auvform.limits import MAX_COORDINATE as MAX_COORDINATE
from auvform.limits import MAX_DELAY as MAX_DELAY
from auvform.limits import MAX_DWELL as MAX_DWELL
from auvform.limits import MAX_EDGE_FILE_BYTES as MAX_EDGE_FILE_BYTES
from auvform.limits import MAX_EDGES as MAX_EDGES
from auvform.limits import MAX_ERRORS as MAX_ERRORS
from auvform.limits import MAX_FILE_BYTES as MAX_FILE_BYTES
from auvform.limits import MAX_FOLLOWERS as MAX_FOLLOWERS
from auvform.limits import MAX_FOLLOWERS_SPARSE as MAX_FOLLOWERS_SPARSE
from auvform.limits import MAX_GAIN as MAX_GAIN
from auvform.limits import MAX_LIFTED as MAX_LIFTED
from auvform.limits import MAX_NAME as MAX_NAME
from auvform.limits import MAX_NODES as MAX_NODES
from auvform.limits import MAX_PERIOD as MAX_PERIOD
from auvform.limits import MAX_RUNS as MAX_RUNS
from auvform.limits import MAX_SCHEDULE as MAX_SCHEDULE
from auvform.limits import MAX_SEED as MAX_SEED
from auvform.limits import MAX_SIM_BYTES as MAX_SIM_BYTES
from auvform.limits import MAX_SIM_WORK as MAX_SIM_WORK
from auvform.limits import MAX_SPEED as MAX_SPEED
from auvform.limits import MAX_STEPS as MAX_STEPS
from auvform.limits import MAX_TOPOLOGIES as MAX_TOPOLOGIES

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
