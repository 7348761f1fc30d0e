"""hasctl: control design for a hydraulic active suspension (quarter car).

The public API, re-exported here, follows the data flow: ``Parameters -> plant -> OperatingPoint ->
control.StateSpace -> Design -> evaluate -> report / sweep / export``.  The stages live in subpackages
(``model``, ``linear``, ``synthesis``, ``simulation``, ``studies``, ``report``, ``export``) whose imports
point one way only.

Examples
--------
>>> import hasctl
>>> params = hasctl.parameters.upgraded()
>>> plant = hasctl.HydraulicSuspension(params)
>>> G = plant.linearize(plant.equilibrium())
>>> G.nstates, G.ninputs
(12, 2)
>>> lqr = hasctl.registry.design("lqr", params)
>>> ev = hasctl.evaluate(lqr, hasctl.roads.bump(0.05, speed=60 / 3.6, duration=1.0))
>>> ev.ratios["body_acc_rms"] < 1.0 and ev.ratios["tyre_load_rms_rel"] < 1.2
True
"""

from .errors import SimulationError
from .model import (FullVehicle, HydraulicSuspension, IdealForceSuspension, PassiveSuspension, PassiveVehicle, faults,
                    parameters, roads)
from .model.operating import EquilibriumError, OperatingPoint
from .model.parameters import Parameters
from .linear.family import linear_family
from .linear.frequency import frequency_responses
from .linear.modes import modal_analysis
from .linear.reduction import reduce_model
from .linear.scaling import scale_model
from .linear.spectral import spectral_rms
from .synthesis.controllers import ConstantController, Controller, LinearController
from .synthesis.design import Design
from .synthesis.loopshaping import ncfmargin, ncfsyn
from . import synthesis, registry
from .simulation import metrics
from .simulation.closedloop import simulate
from .simulation.batch import simulate_many
from .simulation.openloop import simulate_open_loop
from .simulation.result import SimulationResult
from .studies.acceptance import ACCEPTANCE, Acceptance, Verdict
from .studies.evaluate import SCENARIOS, Evaluation, evaluate
from .report.sweep_page import sweep
from .report.size_page import size
from .report.build import report
from .identification import Identification, experiments, identify, load_record
from .export import export

import sys as _sys

# the stage modules users reach by their short names (``from hasctl.parameters import thesis``)
for _name, _mod in (("parameters", parameters), ("roads", roads), ("metrics", metrics), ("faults", faults)):
    _sys.modules.setdefault(f"{__name__}.{_name}", _mod)
del _sys, _name, _mod

__version__ = "0.1.0"

__all__ = ["parameters", "Parameters", "OperatingPoint", "EquilibriumError", "HydraulicSuspension",
           "PassiveSuspension", "IdealForceSuspension", "FullVehicle", "PassiveVehicle", "SimulationError", "simulate_open_loop",
           "linear_family", "frequency_responses", "spectral_rms", "modal_analysis", "reduce_model",
           "scale_model", "metrics", "roads", "faults", "registry", "synthesis", "simulate", "simulate_many", "SimulationResult",
           "Controller", "LinearController", "ConstantController", "ncfsyn", "ncfmargin", "Design", "evaluate",
           "Evaluation", "SCENARIOS", "ACCEPTANCE", "Acceptance", "Verdict", "report", "sweep", "size", "export",
           "identify", "Identification", "experiments", "load_record", "__version__"]
