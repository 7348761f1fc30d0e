"""Controller synthesis on the exact linear models, and linear analysis of a design.

The procedures that return :class:`~hasctl.synthesis.design.Design` values: :func:`lqr`, :func:`scheduled_lqr`, :func:`lqg`,
:func:`hinf_ls`, :func:`mpc` (``preview=``), :func:`nmpc`, :func:`skyhook`, :func:`passive`,
:func:`valve_closed`, :func:`ideal_lqr` (:mod:`hasctl.synthesis.designs`).  Below them, the controller
builders (:func:`bryson_lqr`, :func:`hasctl.synthesis.kalman.lqg_controller`, ...) return controllers.
"""

from .analysis import closed_loop, discretize
from .controllers import ConstantController, Controller, LinearController
from .design import ConstraintUse, Design, DesignData, LoopShapes, ParetoSweep, RobustnessCheck
from .designs import MPC_TS, hinf_ls, ideal_lqr, lqg, lqr, mpc, nmpc, passive, scheduled_lqr, skyhook, valve_closed
from .lq import bryson_lqr

__all__ = ["bryson_lqr", "closed_loop", "discretize", "Design", "DesignData", "ParetoSweep", "LoopShapes",
           "ConstraintUse", "RobustnessCheck", "lqr", "scheduled_lqr", "lqg", "hinf_ls", "mpc", "nmpc", "skyhook", "passive",
           "valve_closed", "ideal_lqr", "MPC_TS", "Controller", "LinearController", "ConstantController"]
