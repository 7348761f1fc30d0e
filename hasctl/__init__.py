"""hasctl: control design for a hydraulic active suspension (quarter car).

The public API, re-exported here, follows the data flow
``Parameters -> plant -> OperatingPoint -> control.StateSpace``.

Examples
--------
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
>>> G = plant.linearize(plant.equilibrium())
>>> G.nstates, G.ninputs
(12, 2)
"""

from . import parameters
from .operating import EquilibriumError, OperatingPoint
from .parameters import Parameters
from .errors import SimulationError
from .plant import HydraulicSuspension, IdealForceSuspension, PassiveSuspension
from .plant.openloop import simulate_open_loop

__version__ = "0.1.0"

__all__ = ["parameters", "Parameters", "OperatingPoint", "EquilibriumError", "HydraulicSuspension",
           "PassiveSuspension", "IdealForceSuspension", "SimulationError", "simulate_open_loop",
           "__version__"]
