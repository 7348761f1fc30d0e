"""The supply monitor: every shipped valve design falls back to a safe valve when the supply fails.

Safe state.  In the seed's parallel configuration (chapter 3) the cylinder works beside the spring and
the damper; when it pushes with zero force the car rides on them alone.  With a closed-centre valve
at null the cylinder is locked (the ``valve-closed`` design, stiffer than the passive car).  Once the
supply has no pressure, the centred spool and the pilot-operated bypass (``Parameters.bypass_area``)
float the cylinder and the car is the passive car, plus the valve's orifice damping.
:class:`SupplyMonitor` wraps a controller: it measures the supply pressure and, when it stays below
``threshold`` of the relief setting for ``confirm`` seconds, latches the safe command
(``safe_command``); it reports the time it tripped in ``info["tripped_at"]``.  A
:class:`~hasctl.synthesis.controllers.LinearController` carries the same monitor in its own step
(``monitor``), so the fused loop and the C export run it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .controllers import SupplyLatch

__all__ = ["SupplyMonitor", "add_supply_monitor", "MONITOR_THRESHOLD", "MONITOR_CONFIRM"]

#: the supply monitor trips below this fraction of the relief setting (gauge) ...
MONITOR_THRESHOLD = 0.28
#: ... held for this long [s]
MONITOR_CONFIRM = 0.02


@dataclass
class SupplyMonitor:
    """Wraps a controller: on lost supply pressure it latches the valve's safe state (see the module).

    It measures everything the wrapped controller does plus ``p_supply``; while healthy it returns
    the wrapped controller's command unchanged.  ``threshold`` is a fraction of the relief setting
    (gauge pressure), ``confirm`` the time the pressure must stay below it [s].
    """

    inner: object
    relief_pressure: float
    return_pressure: float
    threshold: float = MONITOR_THRESHOLD
    confirm: float = MONITOR_CONFIRM
    safe_command: float = 0.0

    def __post_init__(self):
        if not 0 < self.threshold < 1:
            raise ValueError(f"SupplyMonitor.threshold {self.threshold!r} must be in (0, 1)")
        if not (math.isfinite(self.confirm) and self.confirm >= 0):
            raise ValueError(f"SupplyMonitor.confirm {self.confirm!r} s must be non-negative")
        inner_meas = tuple(self.inner.measurements)
        self._extra = "p_supply" not in inner_meas
        self.measurements = inner_meas + (("p_supply",) if self._extra else ())
        self._ip = self.measurements.index("p_supply")
        self.commands = tuple(self.inner.commands)
        self.dt = self.inner.dt
        self.name = self.inner.name
        if not hasattr(self.inner, "info"):
            self.inner.info = {}
        self.inner.info.update(supply_monitor={"threshold": self.threshold, "confirm_s": self.confirm,
                                               "safe_command": self.safe_command})
        self.u0 = getattr(self.inner, "u0", np.zeros(len(self.commands)))
        self._latch = SupplyLatch(self.return_pressure + self.threshold * self.relief_pressure,
                                  max(1, int(round(self.confirm / self.dt))))
        self.reset()

    @property
    def info(self) -> dict:
        """The wrapped controller's ``info`` (it keeps counting its solves and fallbacks), plus the
        monitor's settings and ``tripped_at``."""
        return self.inner.info

    @property
    def wants_road(self) -> bool:
        """True when the wrapped controller previews the road (it then gets :meth:`set_road`)."""
        return bool(getattr(self.inner, "wants_road", False))

    def set_road(self, road) -> None:
        self.inner.set_road(road)

    def reset(self) -> None:
        self.inner.reset()
        self._latch.reset()
        self.info["tripped_at"] = None

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        m = np.asarray(m, float)
        tripped = self._latch.update(t, m[self._ip] if np.isfinite(m).all() else np.nan)   # any failed sensor
        self.info["tripped_at"] = self._latch.tripped_at
        inner_m = m[:-1] if self._extra else m
        if tripped and not np.isfinite(inner_m).all():
            return np.full(len(self.commands), self.safe_command)      # a NaN never reaches the inner law
        u = np.asarray(self.inner.step(t, inner_m), float)   # keeps the inner state consistent
        return np.full_like(u, self.safe_command) if tripped else u


def add_supply_monitor(controller, plant, *, threshold: float = MONITOR_THRESHOLD, confirm: float = MONITOR_CONFIRM,
                       safe_command: float = 0.0):
    """``controller`` with the supply monitor (module docstring); a LinearController stays one (the
    fused engine runs it), any other controller is wrapped in :class:`SupplyMonitor`.

    Examples
    --------
    >>> import hasctl
    >>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
    >>> K = add_supply_monitor(hasctl.synthesis.bryson_lqr(plant, dt=1e-3, limits={"body_acc": 1.0}), plant)
    >>> K.measurements[K.monitor[0]], K.monitor[2]          # watches the supply, 20 samples to confirm
    ('p_supply', 20)
    """
    from ..synthesis.controllers import LinearController

    p = plant.params
    if "valve_command" not in tuple(controller.commands):
        raise ValueError(f"controller {controller.name!r} does not command the valve: nothing to monitor")
    if not isinstance(controller, LinearController):
        return SupplyMonitor(controller, relief_pressure=p.relief_cracking_pressure,
                             return_pressure=p.return_pressure, threshold=threshold, confirm=confirm,
                             safe_command=safe_command)
    if not 0 < threshold < 1:
        raise ValueError(f"threshold {threshold!r} must be in (0, 1) (a fraction of the relief setting)")
    meas = tuple(controller.measurements)
    B, D, m0 = controller.B, controller.D, controller.m0
    if "p_supply" not in meas:
        meas = meas + ("p_supply",)
        B = np.hstack([B, np.zeros((B.shape[0], 1))])
        D = np.hstack([D, np.zeros((D.shape[0], 1))])
        m0 = np.r_[m0, plant.reference.output("p_supply")]
    samples = max(1, int(round(confirm / controller.dt)))
    mon = (meas.index("p_supply"), p.return_pressure + threshold * p.relief_cracking_pressure, samples,
           float(safe_command))
    info = dict(controller.info)
    info["supply_monitor"] = {"threshold": threshold, "confirm_s": confirm, "safe_command": safe_command}
    return LinearController(A=controller.A, B=B, C=controller.C, D=D, dt=controller.dt, measurements=meas,
                            commands=controller.commands, m0=m0, u0=controller.u0, name=controller.name,
                            lower=controller.lower, upper=controller.upper, E=controller.E, info=info,
                            monitor=mon)
