"""Skyhook on the hydraulic actuator: the classical comfort baseline (Karnopp, Crosby & Harwood,
ASME J. Eng. Ind. 96, 1974), realised through the valve.

The desired force is ``F_des = -c_sky * v_body`` (a damper to the sky).  The valve tracks it with a
force loop and a flow feed-forward::

    u = k_v * susp_vel + k_f * (F_des - F)

``k_v = A / K_q`` opens the valve just enough for the piston's flow ``A * susp_vel`` (``K_q``: flow
gain per unit command at the operating point), so the cylinder follows the suspension instead of
locking it; ``k_f`` [1/N] closes the force error.  Measurements: ``body_vel`` (an integrated
accelerometer), ``susp_vel`` (differentiated travel) and ``actuator_force`` (two pressure sensors).

Examples
--------
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
>>> K = skyhook_controller(plant, dt=1e-3, c_sky=2000.0, force_gain=2e-4)
>>> K.measurements, round(K.info["flow_feedforward"], 2)
(('body_vel', 'susp_vel', 'actuator_force'), 2.88)
"""

from __future__ import annotations

import math

import numpy as np

from .controllers import LinearController
from ..model.operating import OperatingPoint
from ..model.hydraulic import HydraulicSuspension

__all__ = ["skyhook_controller", "flow_gain"]


def flow_gain(plant: HydraulicSuspension, op: OperatingPoint | None = None) -> float:
    """Valve flow gain per unit command at ``op`` [m^3/s], ``Cd w x_max (sqrt(2 dp_PA/rho) + sqrt(2 dp_AT/rho)) / 2``.

    At the balanced null both edges see half the supply: ``Cd w x_max sqrt((p_s - p_T) / rho)``.
    """
    op = plant.reference if op is None else op
    p = plant.params
    ps, pa = op.state("p_supply"), op.state("p_port_a")
    k = p.discharge_coefficient * p.valve_full_area / 2.0
    return k * (math.sqrt(2 * max(ps - pa, 0.0) / p.oil_density) +
                math.sqrt(2 * max(pa - p.return_pressure, 0.0) / p.oil_density))


def skyhook_controller(plant: HydraulicSuspension, *, dt: float, c_sky: float, force_gain: float,
            op: OperatingPoint | None = None, name: str = "skyhook") -> LinearController:
    """The skyhook valve law above as a static LinearController."""
    if "valve_command" not in plant.input_names:
        raise ValueError(f"skyhook needs the hydraulic plant, not {plant.name!r}")
    for key, v in (("c_sky", c_sky), ("force_gain", force_gain)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{key} must be a non-negative number, got {v!r}")
    op = plant.reference if op is None else op
    kv = plant.params.piston_area / flow_gain(plant, op)
    meas = ("body_vel", "susp_vel", "actuator_force")
    D = np.array([[-force_gain * c_sky, kv, -force_gain]])
    ctrl = LinearController.static_gain(D, dt=dt, measurements=meas, commands=("valve_command",),
                                        m0=np.array([op.output(n) for n in meas]), u0=op.u[[0]], name=name)
    ctrl.info = {"c_sky": c_sky, "force_gain": force_gain, "flow_feedforward": kv}
    return ctrl
