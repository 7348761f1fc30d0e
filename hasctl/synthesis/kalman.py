"""LQG: the LQR gain with a Kalman filter on realistic measurements.

Sensors (:data:`SENSORS`, standard deviation per 1 kHz sample): a body accelerometer (``body_acc``,
0.05 m/s^2), a suspension travel sensor (``susp_travel``, 0.2 mm), two chamber pressure transducers
(``p_a``, ``p_b``, 20 kPa: 0.1 % of a 20 MPa range) and the valve's spool position LVDT
(``spool_pos``, 0.5 % of the stroke).  The process noise is the road: its velocity is white with
the ISO 8608 class's PSD at the design speed (held over a sample, variance ``S / 2 dt``), plus a small
valve-command disturbance.

The LQR gain and the filter's model come from :func:`hasctl.synthesis.lq.lq_design` (scaled,
residualised, discretised); the filter is python-control's ``dlqe`` (SLICOT; scipy's solver when SLICOT's
reordering fails), designed for
:data:`FILTER_NOISE`, which trusts the accelerometer and the pressure sensors less than their noise
alone would allow (they also see the unmodelled dynamics above 100 Hz).  The controller is the
*current* estimator (it uses the measurement of the same sample)::

    x^_k = xbar_k + M (y_k - C xbar_k),   u_k = -K x^_k,   xbar_k+1 = Phi x^_k + Gamma u_k(applied)

so as a :class:`~hasctl.synthesis.controllers.LinearController`: ``A = Phi (I - M C)``, ``B = Phi M``,
``C = -K (I - M C)``, ``D = -K M``, ``E = Gamma`` (the applied, clipped command keeps the estimate
right while the valve saturates).  The controller state is kept in scaled units.

Examples
--------
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
>>> K = lqg_controller(plant, dt=1e-3, limits={"body_acc": 1.0, "susp_travel": 0.04, "tyre_force_dyn": 1000.0})
>>> K.nstates, K.measurements
(7, ('body_acc', 'susp_travel', 'p_a', 'p_b', 'spool_pos'))
"""

from __future__ import annotations

import control
import numpy as np

from .controllers import LinearController
from ..model.operating import OperatingPoint
from ..model.plant import Plant
from ..model.roads import velocity_psd
from ..linear.reduction import residualize
from .lq import lq_design

__all__ = ["SENSORS", "FILTER_NOISE", "lqg_controller"]

#: measurement noise of the sensors, standard deviation per sample (SI): what the simulation adds
SENSORS = {"body_acc": 0.05, "susp_travel": 2e-4, "p_a": 2e4, "p_b": 2e4, "spool_pos": 5e-3}
#: the noise the filter is designed for: the accelerometer and the pressures are trusted 10x less than
#: their sensors deserve, because they also carry the oil-column and line dynamics above 100 Hz that
#: the residualised design model leaves out.  Trusting them fully (``SENSORS``) gives a filter that is
#: unstable with the full plant (spectral radius 1.28) or limit-cycles on the nonlinear one
#: (tests/test_designs.py::test_lqg_small_amplitude_matches_linear_and_cvodes).
FILTER_NOISE = {"body_acc": 0.5, "susp_travel": 2e-4, "p_a": 2e5, "p_b": 2e5, "spool_pos": 5e-3}


def lqg_controller(plant: Plant, *, dt: float, limits: dict[str, float], command_limit: float = 1.0,
        sensors: dict[str, float] | None = None, road_class: str = "C", speed: float = 60 / 3.6,
        command_noise: float = 0.01, op: OperatingPoint | None = None, name: str = "lqg",
        filter_model: str = "residualized") -> LinearController:
    """LQR (Bryson ``limits``) plus a Kalman filter designed for ``sensors`` (name -> noise std,
    default :data:`FILTER_NOISE`); ``info["sensor_noise"]`` is what a simulation should add
    (:data:`SENSORS` for the default sensors)."""
    actual = dict(SENSORS) if sensors is None else dict(sensors)
    sensors = dict(FILTER_NOISE if sensors is None else sensors)
    op = plant.reference if op is None else op
    d = lq_design(plant, dt=dt, limits=limits, command_limit=command_limit, op=op)
    sm = d.scaled
    if filter_model not in ("residualized", "full"):
        raise ValueError(f"filter_model {filter_model!r} is not one of 'residualized', 'full'")
    full = sm.sys if filter_model == "full" else residualize(sm.sys).sys
    jc, jr0 = list(full.input_labels).index(d.command), list(full.input_labels).index("road_velocity")
    G = control.c2d(control.ss(full.A, full.B[:, [jc, jr0]], full.C, full.D[:, [jc, jr0]],
                               states=list(full.state_labels), inputs=[d.command, "road_velocity"],
                               outputs=list(full.output_labels)), dt, "zoh")
    names = list(sensors)
    for n in names:
        if n not in G.output_labels:
            raise ValueError(f"sensor {n!r} is not an output of the {plant.name} plant")
        if not (np.isfinite(sensors[n]) and sensors[n] > 0):
            raise ValueError(f"sensor noise for {n!r} must be positive, got {sensors[n]!r}")
    rows = [list(G.output_labels).index(n) for n in names]
    Cm, Dm = G.C[rows], G.D[rows]
    if np.any(np.abs(Dm[:, 0]) > 1e-12 * max(1.0, np.abs(Cm).max())):
        raise ValueError("a sensor sees the command directly on the design model: not supported")
    sy = sm.sy[[list(sm.physical.output_labels).index(n) for n in names]]
    j = plant.input_index(d.command)
    jr = plant.input_index("road_velocity")
    Phi, Gam, Gr = G.A, G.B[:, [0]], G.B[:, [1]]
    # process noise: road velocity (held white) and a command disturbance, in scaled units
    s_road = velocity_psd(road_class, speed=speed) / (2 * dt) / sm.su[jr] ** 2
    Gw = np.hstack([Gr, Gam])
    Qn = np.diag([s_road, (command_noise / sm.su[j]) ** 2])
    Rn = np.diag((np.array([sensors[n] for n in names]) / sy) ** 2)
    try:
        _, P, _ = control.dlqe(Phi, Gw, Cm, Qn, Rn)
    except Exception:  # slycot's Schur reordering can fail on the stiff full model (as in lq.dlqr)
        _, P, _ = control.dlqe(Phi, Gw, Cm, Qn, Rn, method="scipy")
    M = P @ Cm.T @ np.linalg.inv(Cm @ P @ Cm.T + Rn)
    K = np.zeros((1, full.nstates))
    for col, name_ in enumerate(d.states):
        K[0, list(full.state_labels).index(name_)] = d.gain[0, col]
    I = np.eye(Phi.shape[0])
    A_c, B_c = Phi @ (I - M @ Cm), Phi @ M
    C_c, D_c = -K @ (I - M @ Cm), -K @ M
    su = sm.su[j]
    lim = (-1.0, 1.0) if d.command == "valve_command" else (-np.inf, np.inf)
    # the filter from scaled sensors to the scaled command, in SI through the model's scales; the applied
    # command feeds the estimate back through Gam (scaled state per SI command: Gam / su)
    phys = sm.controller_to_physical(control.ss(A_c, B_c, C_c, D_c, dt), inputs=list(names), outputs=[d.command])
    ctrl = LinearController(A=phys.A, B=phys.B, C=phys.C, D=phys.D, E=Gam / su, dt=dt,
                            measurements=tuple(names), commands=(d.command,),
                            m0=np.array([op.output(n) for n in names]), u0=op.u[[j]], name=name,
                            lower=lim[0], upper=lim[1])
    ctrl.info = {"limits": dict(limits), "command_limit": command_limit, "sensor_noise": actual,
                 "filter_noise": sensors, "filter_model": filter_model,
                 "estimator_poles": np.linalg.eigvals(A_c), "design_states": list(d.states),
                 "road_class": road_class, "design_speed": speed}
    # the innovation test's model: the measurement predicted from the controller state (the predicted
    # state, scaled), in SI deviations, and the innovation's standard deviation the filter expects
    S = Cm @ P @ Cm.T + Rn
    ctrl.info["innovation"] = {"H": sy[:, None] * Cm, "std": sy * np.sqrt(np.diag(S))}
    return ctrl
