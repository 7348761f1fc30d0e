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
from .family import linear_family
from .frequency import frequency_responses
from .metrics import spectral_rms
from .modes import modal_analysis
from .reduction import reduce_model
from .scaling import scale_model
from .controllers import ConstantController, Controller, LinearController
from .result import SimulationResult
from . import metrics, registry, roads
from .closedloop import simulate
from .synthesis.loopshaping import ncfmargin, ncfsyn

__version__ = "0.1.0"

__all__ = ["parameters", "Parameters", "OperatingPoint", "EquilibriumError", "HydraulicSuspension",
           "PassiveSuspension", "IdealForceSuspension", "SimulationError", "simulate_open_loop",
           "linear_family", "frequency_responses", "spectral_rms", "modal_analysis", "reduce_model",
           "scale_model", "metrics", "roads", "registry", "simulate", "SimulationResult", "Controller",
           "LinearController", "ConstantController", "ncfsyn", "ncfmargin", "__version__"]
