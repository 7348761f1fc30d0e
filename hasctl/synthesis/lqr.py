"""Discrete-time LQR state feedback on the scaled linear model, weights by Bryson's rule.

The cost is ``sum_k  sum_i (y_i / ymax_i)^2 + (u / umax)^2`` over the outputs ``y_i`` named in
``limits`` (Bryson & Ho, *Applied Optimal Control*, 1975: weight = 1 / largest acceptable value^2).
The plant is linearised at ``op``, scaled (:func:`hasctl.scaling.scale_model`), discretised with a
zero-order hold at the control interval (python-control ``c2d``) and solved with python-control's
``dlqr``; the gain is mapped back to physical units, so the controller acts on the state deviation
``x - op.x`` in SI.

Examples
--------
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
>>> K = bryson_lqr(plant, dt=1e-3, limits={"body_acc": 1.0, "susp_travel": 0.04, "tyre_force_dyn": 1000.0})
>>> K.info["closed_loop_spectral_radius"] < 1.0
True
"""

from __future__ import annotations

import control
import numpy as np

from ..controllers import LinearController
from ..operating import OperatingPoint
from ..plant.base import Plant
from ..scaling import scale_model

__all__ = ["bryson_lqr"]


def bryson_lqr(plant: Plant, *, dt: float, limits: dict[str, float], command_limit: float = 1.0,
               op: OperatingPoint | None = None, name: str = "lqr") -> LinearController:
    """Full-state discrete LQR on ``valve_command`` with Bryson weights; returns a LinearController.

    ``limits`` maps plant output names to their largest acceptable deviation (SI).  The returned
    controller's ``info`` holds the gain, the closed-loop discrete poles and the weights.
    """
    op = plant.reference if op is None else op
    if "valve_command" not in plant.input_names:
        raise ValueError(f"the {plant.name} plant has no valve_command input to design an LQR for")
    for k, v in limits.items():
        if k not in plant.output_names:
            raise ValueError(f"limit on {k!r}, which is not an output of the {plant.name} plant "
                             f"(outputs: {', '.join(plant.output_names)})")
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"limit on {k!r} must be positive, got {v!r}")
    sm = scale_model(plant.linearize(op))
    G = sm.sys
    j = list(G.input_labels).index("valve_command")
    Gd = control.c2d(control.ss(G.A, G.B[:, [j]], np.eye(G.nstates), 0), dt, "zoh")
    rows = [list(G.output_labels).index(k) for k in limits]
    w = np.array([(sm.sy[r] / limits[k]) ** 2 for r, k in zip(rows, limits)])   # scaled-unit weights
    Cz = G.C[rows, :]
    Q = Cz.T @ np.diag(w) @ Cz
    Q = 0.5 * (Q + Q.T) + 1e-12 * np.trace(Q) * np.eye(G.nstates)     # regularise the null directions
    R = np.array([[(sm.su[j] / command_limit) ** 2]])
    Ks, _, poles = control.dlqr(Gd.A, Gd.B, Q, R)
    K = sm.state_feedback_to_physical(Ks)
    ctrl = LinearController.static_gain(-K, dt=dt, measurements=plant.state_names, commands=("valve_command",),
                                        m0=op.x, u0=op.u[[plant.input_index("valve_command")]], name=name)
    ctrl.info = {"gain": K, "closed_loop_poles": poles, "limits": dict(limits), "command_limit": command_limit,
                 "closed_loop_spectral_radius": float(np.max(np.abs(poles)))}
    return ctrl
