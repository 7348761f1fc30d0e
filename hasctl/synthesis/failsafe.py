"""Putting the supervisor (:mod:`hasctl.synthesis.supervisor`) on a controller: every shipped valve design
carries it; ``add_supervisor`` adds it to a controller of your own."""

from __future__ import annotations

import numpy as np

from .controllers import LinearController
from .supervisor import Supervised, supervision_for

__all__ = ["add_supervisor"]


def _with_signals(names, plant) -> tuple[str, ...]:
    """``names`` plus the supply pressure, the spool position and the pump speed where not measured."""
    extra = []
    if plant.has_supply and "p_supply" not in names:
        extra.append("p_supply")
    if plant.has_valve and "spool_pos" not in names and "spool" not in names:
        extra.append("spool_pos")
    if "pump_speed" in plant.output_names and "pump_speed" not in names:
        extra.append("pump_speed")
    return tuple(names) + tuple(extra)


def add_supervisor(controller, plant, *, safe_command: float = 0.0, **settings):
    """``controller`` with the supervisor (module docstring); a LinearController stays one (the fused
    engine and the C export run it), any other controller is wrapped in :class:`Supervised`.
    ``settings`` go to :func:`supervision_for` (thresholds, confirmation times).

    Examples
    --------
    >>> import hasctl
    >>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
    >>> K = add_supervisor(hasctl.synthesis.bryson_lqr(plant, dt=1e-3, limits={"body_acc": 1.0}), plant)
    >>> K.supervision.names[K.supervision.supply], K.supervision.supply_samples      # 20 samples to confirm
    ('p_supply', 20)
    """
    if "valve_command" not in tuple(controller.commands):
        raise ValueError(f"controller {controller.name!r} does not command the valve: nothing to supervise")
    meas = _with_signals(tuple(controller.measurements), plant)
    sup = supervision_for(plant, meas, dt=controller.dt, safe_command=safe_command, **settings)
    if not isinstance(controller, LinearController):
        return Supervised(controller, sup)
    k = len(meas) - len(controller.measurements)
    B = np.hstack([controller.B, np.zeros((controller.B.shape[0], k))])
    D = np.hstack([controller.D, np.zeros((controller.D.shape[0], k))])
    m0 = np.r_[controller.m0, [_reference_value(plant, n) for n in meas[len(controller.measurements):]]]
    info = dict(controller.info)
    info["supervisor"] = sup.describe()
    return LinearController(A=controller.A, B=B, C=controller.C, D=D, dt=controller.dt, measurements=meas,
                            commands=controller.commands, m0=m0, u0=controller.u0, name=controller.name,
                            lower=controller.lower, upper=controller.upper, E=controller.E, info=info,
                            supervision=sup)


def _reference_value(plant, name: str) -> float:
    ref = plant.reference
    return float(ref.output(name) if name in plant.output_names else ref.state(name))
