"""The passive quarter car (seed 5.2) and the ideal-force active quarter car (seed 5.3).

Both use :class:`~hasctl.model.quarter_car.QuarterCar` with the hydraulic car's body mass,
``Parameters.body_mass`` (the sprung mass plus the cylinder's piston and rod, which a passive damper's
piston and rod stand in for): the passive reference and the hydraulic car carry the same body, so no
ratio to passive is flattered by a lighter reference.  The seed's own passive car (5.2) is the same
model with ``piston_mass=0``.  The ideal-force car has an actuator force input between the masses, the
benchmark against which any actuator's designs are measured.

Examples
--------
>>> from hasctl import PassiveSuspension
>>> from hasctl.parameters import thesis
>>> plant = PassiveSuspension(thesis())
>>> op = plant.equilibrium()
>>> abs(op.state("spring_ext") + (290 + 2.5) * 9.81 / 16812) < 1e-12      # static deflection m g / k
True
"""

from __future__ import annotations

import numpy as np

from .plant import Plant
from .quarter_car import MECH_STATES, QuarterCar

__all__ = ["PassiveSuspension", "IdealForceSuspension"]

_MECH_OUTPUTS = (
    ("body_acc", "body_acc", True),
    ("susp_travel", "spring_ext", True),
    ("tyre_force_dyn", "tyre_force", True),
    ("actuator_force", "actuator_force", True),
    ("susp_vel", "susp_vel", True),
    ("body_vel", "body_vel", True),
)
_MECH_SCALE = (0.1, 0.01, 1.0, 1.0)
_MECH_RATE = (1.0, 1.0, 10.0, 10.0)


class _MechanicalPlant(Plant):
    _outputs = _MECH_OUTPUTS
    state_names = MECH_STATES
    state_scale = _MECH_SCALE
    rate_scale = _MECH_RATE

    def _car(self) -> QuarterCar:
        return QuarterCar(self.params, body_mass=self.params.body_mass, tyre_contact=self.tyre_contact)

    def _force(self, u):
        return 0.0

    def _model(self, x, u):
        m = self._car().equations(x, self._force(u), u[self.input_names.index("road_velocity")])
        m["signals"]["actuator_force"] = self._force(u) + 0 * x[0]
        m["sources"]["actuator"] = self._force(u) * m["signals"]["susp_vel"]
        return m

    def _initial_guess(self, u):
        force = float(u[0]) if "actuator_force" in self.input_names else 0.0
        s, t = self._car().static_state(force)
        return np.array([s, t, 0.0, 0.0])


class PassiveSuspension(_MechanicalPlant):
    """Seed 5.2: spring and damper between body and wheel, no actuator.

    States ``spring_ext, tyre_ext, v_body, v_wheel``; input ``road_velocity`` [m/s]; outputs
    ``body_acc, susp_travel, tyre_force_dyn, actuator_force`` (identically 0), ``susp_vel, body_vel``.
    """

    name = "passive"
    input_names = ("road_velocity",)


class IdealForceSuspension(_MechanicalPlant):
    """Seed 5.3: the passive car plus an ideal force ``actuator_force`` [N] between the masses.

    Positive force pushes the body up and the wheel down.  Its actuator power is a source.
    """

    name = "ideal-force"
    input_names = ("actuator_force", "road_velocity")

    def _force(self, u):
        return u[0]
