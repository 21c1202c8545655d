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

from auvform._version import __version__
from auvform.certification import CertifyOptions, CertifyResult, Check, certify
from auvform.config import ConfigError, Delay, FleetConfig, Gains, Switching, load, loads
from auvform.switching import QuadraticCertificate, SwitchingAnalysis, analyze_switching
from auvform.theorems import theorem1, theorem2
from auvform.topology import Topology, analyze_topology, eigenvalues, unreachable_followers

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
