"""Plants the consensus controllers drive.

* `double_integrator`: the feedback-linearized model (6) (and, in `auvform.simulate`, its Euler
  discretization (7), the paper's model).
* `remus100`: a 5-DOF torpedo AUV with feedback linearization (5), actuator limits and lag.
* `closed_loop`: the consensus controller at period T (zero-order hold) around a continuous
  plant integrated with RK4 substeps.
"""

from auvform.plants.closed_loop import PLANTS, RemusPlant, make_plant, simulate_plant
from auvform.plants.double_integrator import DoubleIntegrator
from auvform.plants.remus100 import PARAMETER_SETS, PlantError, Remus100, RemusParams, params

__all__ = [
    "PARAMETER_SETS",
    "PLANTS",
    "DoubleIntegrator",
    "PlantError",
    "Remus100",
    "RemusParams",
    "RemusPlant",
    "make_plant",
    "params",
    "simulate_plant",
]
