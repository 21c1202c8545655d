"""auvform: certify, tune and simulate leader-follower formation control of AUVs.

The public API is small; everything else lives in the submodules (`auvform.topology`,
`auvform.theorems`, `auvform.spectra`, `auvform.switching`, `auvform.certification`, …).

Example
-------
>>> import auvform
>>> fleet = auvform.loads('''
... version: 1
... followers: 4
... topologies:
...   - {leader: [1, 2, 3, 4], edges: [[1,2],[1,3],[1,4],[2,1],[2,3],[2,4],[3,1],[3,2],[3,4],[4,1],[4,2],[4,3]]}
... gains: {alpha: 0.25, beta: 0.92, T: 0.2}
... ''')
>>> auvform.certify(fleet, auvform.CertifyOptions(simulate=False)).verdict
'certified'
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from auvform._version import __version__

if TYPE_CHECKING:  # the names below, for type checkers; at run time they load on first use
    from auvform.certification import CertifyOptions, CertifyResult, Check, certify
    from auvform.config import ConfigError, Delay, FleetConfig, Gains, Switching, load, loads
    from auvform.switching import QuadraticCertificate, SwitchingAnalysis, analyze_switching
    from auvform.theorems import theorem1, theorem2
    from auvform.topology import Topology, analyze_topology, eigenvalues, unreachable_followers

# public name -> submodule; importing ``auvform`` loads none of them (PEP 562), so
# ``auvform --version`` and ``from auvform import __version__`` never pay for numpy or scipy
_LAZY = {
    "CertifyOptions": "certification",
    "CertifyResult": "certification",
    "Check": "certification",
    "certify": "certification",
    "ConfigError": "config",
    "Delay": "config",
    "FleetConfig": "config",
    "Gains": "config",
    "Switching": "config",
    "load": "config",
    "loads": "config",
    "QuadraticCertificate": "switching",
    "SwitchingAnalysis": "switching",
    "analyze_switching": "switching",
    "theorem1": "theorems",
    "theorem2": "theorems",
    "Topology": "topology",
    "analyze_topology": "topology",
    "eigenvalues": "topology",
    "unreachable_followers": "topology",
}


def __getattr__(name: str) -> Any:
    """Load a public name from its submodule on first access (PEP 562)."""
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'auvform' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"auvform.{mod}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "CertifyOptions",
    "CertifyResult",
    "Check",
    "ConfigError",
    "Delay",
    "FleetConfig",
    "Gains",
    "QuadraticCertificate",
    "Switching",
    "SwitchingAnalysis",
    "Topology",
    "__version__",
    "analyze_switching",
    "analyze_topology",
    "certify",
    "eigenvalues",
    "load",
    "loads",
    "theorem1",
    "theorem2",
    "unreachable_followers",
]
